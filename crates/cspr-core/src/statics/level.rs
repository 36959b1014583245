//! The level statics of the paper's robot: the eight cable tensions that
//! hold the end-effector level (roll = pitch = 0) at a pose
//! `Q = (x, y, z, delta)` (docs/workspace.md).
//!
//! At a level pose `R = R_z(delta)` the eight cables form the 6x8 wrench
//! matrix `W`, column `j` = `(u_j ; (R b_j) x u_j)`, with `u_j` the unit
//! vector from the attachment to the exit (docs/model.md), and hold the
//! external wrench `w` (gravity on the end-effector plus payload, a point
//! mass at the centre) when `W T + w = 0`. Six equations, eight cables: a
//! redundancy of two, which the shared drums do not leave free.
//!
//! **The drum-given split.** Both cables of pair `i` are wound on drum `i`
//! and get the rest length it sets. At a level pose they are parallel and
//! equally long, and a translation or a yaw of the end-effector changes
//! their lengths equally; only roll and pitch stretch them differently. So
//! the stretches the drums and small displacements `dx` can give are `e =
//! P eps - W^T dx` (`P` the 8x4 pair incidence), the tensions `T = K e`
//! with `K = diag(EA_j / L_j)`, and every such `T` has the form `K W^T
//! lambda`. The one of this form with `W T + w = 0` is
//!
//! `T = -K W^T (W K W^T)^-1 w`,
//!
//! the minimiser of the complementary energy `sum T_j^2 L_j / EA_j` under
//! `W T + w = 0`, with no sign constraint. It is exact in the limit of
//! stiff cables: the elastic equilibrium's tensions tend to it, the gap
//! shrinking like `1 / EA`. Where it has a negative entry the real robot
//! has a slack cable and tilts ([`Robot::elastic_equilibrium`] says how
//! far).
//!
//! **The best split** ([`Robot::level_capacity`]) is the largest smallest
//! tension over every `T` with `W T + w = 0`: what eight independent
//! winches could choose.
//!
//! ```
//! use cspr_core::{model::PoseVector, Payload, Robot};
//! let robot = Robot::paper();
//! let q = PoseVector::new(0.6, 0.6, 0.6, 0.0);
//! let split = robot.level_split(&q, Payload::NONE).unwrap();
//! // The pair sums are the 4-DOF pair tensions (9.81 N / 4 per pair here).
//! let pair_sum = split[0][0] + split[0][1];
//! assert!((pair_sum - robot.static_pair_tensions(&q, Payload::NONE).unwrap()[0]).abs() < 1e-12);
//! assert!(robot.level_margin(&q, Payload::NONE).unwrap() > 0.5);
//! ```

use nalgebra::{DMatrixView, Matrix3, SMatrix, SVector, Vector3, Vector6};

use crate::dynamics::Payload;
use crate::error::{Error, Result};
use crate::limits::MIN_CABLE_LENGTH;
use crate::model::robot::{Robot, CABLES, PAIRS};
use crate::model::sizes::{PairVector, PoseVector};
use crate::statics::distribution::{max_min_margin, Problem};

/// Rows of a wrench (force and moment), and the degrees of freedom of the
/// end-effector as a rigid body.
pub const WRENCH: usize = 6;

/// The 6x8 wrench matrix of the eight cables at a level pose.
pub type WrenchMatrix = SMatrix<f64, WRENCH, CABLES>;

/// Eight cable values by pair, then `[upper, lower]` (the layout of the
/// elastic plant's cable tensions).
pub type LevelSplit = [[f64; 2]; PAIRS];

/// Smallest reciprocal condition (smallest over largest eigenvalue) of
/// `W K W^T` that still counts as invertible.
pub const LEVEL_RCOND_MIN: f64 = 1e-12;

/// The geometry of the eight cables at a level pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelStatics {
    /// The wrench matrix `W`, column `j` = `(u_j ; (R b_j) x u_j)`; force
    /// rows unitless, moment rows in m.
    pub wrench_matrix: WrenchMatrix,
    /// Cable lengths `L_j` at the pose, m.
    pub lengths: SVector<f64, CABLES>,
    /// The external wrench `w` of gravity on end-effector and payload
    /// about the end-effector centre, N and N m.
    pub wrench: Vector6<f64>,
}

/// Eight cable values as four pairs of `[upper, lower]`.
#[inline]
pub fn by_pair(t: &SVector<f64, CABLES>) -> LevelSplit {
    std::array::from_fn(|i| [t[2 * i], t[2 * i + 1]])
}

impl Robot {
    /// The level statics at `q` holding `payload`: the wrench matrix, the
    /// cable lengths and the gravity wrench.
    ///
    /// Errors: a non-finite pose or one outside the frame
    /// ([`Error::OutsideFrame`]), a bad payload, a cable shorter than
    /// [`MIN_CABLE_LENGTH`] ([`Error::ZeroLengthCable`]).
    pub fn level_statics(&self, q: &PoseVector, payload: Payload) -> Result<LevelStatics> {
        self.check_pose("q", q)?;
        payload.validate()?;
        let (exits, attach) = self.cable_anchors();
        let (s, c) = q.w.sin_cos();
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let p = q.xyz();
        let mut w = WrenchMatrix::zeros();
        let mut lengths = SVector::<f64, CABLES>::zeros();
        for j in 0..CABLES {
            let rb = r * attach[j];
            let l = exits[j] - p - rb;
            let len = l.norm();
            if len.is_nan() || len < MIN_CABLE_LENGTH {
                return Err(Error::ZeroLengthCable {
                    pair: j / 2,
                    length: len,
                    min: MIN_CABLE_LENGTH,
                    q: (*q).into(),
                });
            }
            let u = l / len;
            w.fixed_view_mut::<3, 1>(0, j).copy_from(&u);
            w.fixed_view_mut::<3, 1>(3, j).copy_from(&rb.cross(&u));
            lengths[j] = len;
        }
        let m = self.mass() + payload.mass;
        let f = Vector3::new(0.0, 0.0, -m * self.gravity());
        let wrench = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
        Ok(LevelStatics {
            wrench_matrix: w,
            lengths,
            wrench,
        })
    }

    /// The drum-given split of the eight cable tensions at the level pose
    /// `q` holding `payload`, N, by pair then `[upper, lower]`: `T = -K W^T
    /// (W K W^T)^-1 w` with `K = diag(EA_j / L_j)` (EA from
    /// [`Robot::cable_elasticity`]), the minimiser of `sum T_j^2 L_j /
    /// EA_j` under `W T + w = 0`, no sign constraint (module docs). A
    /// negative entry is a cable the level pose would need to push.
    ///
    /// Errors: those of [`Robot::level_statics`], and [`Error::Singular`]
    /// where `W K W^T` is singular (reciprocal condition below
    /// [`LEVEL_RCOND_MIN`]).
    pub fn level_split(&self, q: &PoseVector, payload: Payload) -> Result<LevelSplit> {
        Ok(by_pair(&self.level_split_vector(q, payload)?))
    }

    /// [`Robot::level_split`] as one vector of the eight cables in the
    /// order pair 1 upper, pair 1 lower, pair 2 upper, ...
    pub fn level_split_vector(
        &self,
        q: &PoseVector,
        payload: Payload,
    ) -> Result<SVector<f64, CABLES>> {
        let st = self.level_statics(q, payload)?;
        let (wk, g) = self.level_stiffness(q, &st)?;
        let lambda = g.solve(&st.wrench);
        let t = -(wk.transpose() * lambda);
        if !t.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "level split (the payload's weight overflows)",
                q: (*q).into(),
            });
        }
        Ok(t)
    }

    /// The drum-given split map at the level pose `q`: the 8x6 matrix
    /// `S = K W^T (W K W^T)^-1` (unitless force columns, 1/m moment
    /// columns) whose product `S w` with the wrench `w` (N, N m) that the
    /// cables must supply to the end-effector is the eight cable
    /// tensions, N, in the order of [`Robot::level_split_vector`]. It does
    /// not depend on the payload: at rest `w` is minus the gravity wrench
    /// and `S w` the level split; in a rigid level motion `w = (m (a + g
    /// e_z); I_z delta'' e_z)` with the payload's mass and inertia in `m`
    /// and `I_z`.
    ///
    /// Errors: those of [`Robot::level_statics`] (a pose outside the frame
    /// or non-finite, a cable shorter than [`MIN_CABLE_LENGTH`]) and
    /// [`Error::Singular`] as for [`Robot::level_split`].
    pub fn level_split_map(&self, q: &PoseVector) -> Result<SMatrix<f64, CABLES, WRENCH>> {
        let st = self.level_statics(q, Payload::NONE)?;
        let (wk, g) = self.level_stiffness(q, &st)?;
        // S^T = G^-1 (W K): G is symmetric.
        let st_t = g.solve(&wk);
        let s = st_t.transpose();
        if !s.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteResult {
                what: "level split map",
                q: (*q).into(),
            });
        }
        Ok(s)
    }

    /// `W K` and the Cholesky factor of the stiffness matrix `W K W^T`
    /// (`K = diag(EA / L)`) of the level geometry `st` at `q`: an
    /// [`Error::Singular`] where its condition falls below
    /// [`LEVEL_RCOND_MIN`]. The split and its map both solve with it.
    fn level_stiffness(
        &self,
        q: &PoseVector,
        st: &LevelStatics,
    ) -> Result<(
        SMatrix<f64, WRENCH, CABLES>,
        nalgebra::Cholesky<f64, nalgebra::Const<WRENCH>>,
    )> {
        let ea = self.cable_elasticity().ea.values();
        let k = SVector::<f64, CABLES>::from_fn(|j, _| ea[j] / st.lengths[j]);
        let wk = st.wrench_matrix * SMatrix::<f64, CABLES, CABLES>::from_diagonal(&k);
        let g = wk * st.wrench_matrix.transpose();
        let singular = || Error::Singular {
            what: "level stiffness matrix W K W^T",
            q: (*q).into(),
        };
        let eig = g.symmetric_eigenvalues();
        if eig.iter().any(|e| e.is_nan()) || eig.min() <= LEVEL_RCOND_MIN * eig.max() {
            return Err(singular());
        }
        Ok((wk, g.cholesky().ok_or_else(singular)?))
    }

    /// The wrench (N, N m) the cables supply to the end-effector in a rigid
    /// level motion with acceleration `qdd` (m/s^2 and rad/s^2) under the
    /// gravity `g` (m/s^2), payload included: `w = (m (a + g e_z); I_z
    /// delta'' e_z)` with `m` and `I_z` from [`Robot::mass_diagonal`]. It
    /// is linear in `(qdd, g)`, so `g = 0` gives the acceleration part.
    pub fn level_wrench(&self, payload: Payload, qdd: &PoseVector, g: f64) -> Vector6<f64> {
        let m = self.mass_diagonal(payload);
        Vector6::new(
            m[0] * qdd.x,
            m[1] * qdd.y,
            m[2] * (qdd.z + g),
            0.0,
            0.0,
            m[3] * qdd.w,
        )
    }

    /// The smallest entry of [`Robot::level_split`], N: `> 0` when the
    /// pose can be held level with every cable taut.
    pub fn level_margin(&self, q: &PoseVector, payload: Payload) -> Result<f64> {
        Ok(self.level_split_vector(q, payload)?.min())
    }

    /// The best split's smallest tension at the level pose `q`, N: the
    /// largest `t` such that some `T` with `W T + w = 0` has every `T_j >=
    /// t` (a linear program). What eight independent winches could hold;
    /// always `>=` [`Robot::level_margin`].
    ///
    /// Errors: those of [`Robot::level_statics`], and
    /// [`Error::SolverFailed`] when the solver does not finish
    /// ([`max_min_margin`] with every cable's bounds `[0, inf)`).
    pub fn level_capacity(&self, q: &PoseVector, payload: Payload) -> Result<f64> {
        let st = self.level_statics(q, payload)?;
        let (f_min, f_max) = ([0.0; CABLES], [f64::INFINITY; CABLES]);
        let w = DMatrixView::from_slice(st.wrench_matrix.as_slice(), WRENCH, CABLES);
        let capacity = max_min_margin(&Problem::new(w, st.wrench.as_slice(), &f_min, &f_max)?)?;
        // The pair sums bound every split, so an unbounded answer is the
        // solver losing the scale of a weight far beyond any payload.
        if !capacity.is_finite() {
            return Err(Error::NonFiniteResult {
                what: "level capacity (the payload's weight is beyond the solver's range)",
                q: (*q).into(),
            });
        }
        Ok(capacity)
    }

    /// The static 4-DOF pair tensions at `q` holding `payload`, N:
    /// `A(q)^-1 (0, 0, m g, 0)` (docs/model.md). Each equals the sum of its
    /// pair's two entries of any split with `W T + w = 0`.
    pub fn static_pair_tensions(&self, q: &PoseVector, payload: Payload) -> Result<PairVector> {
        crate::statics::workspace::static_tensions(self, q, payload)
    }
}

/// Cells of the scan that brackets the edges of a level yaw range (as
/// [`YAW_BRACKETS`](super::workspace::YAW_BRACKETS) for the pair statics).
pub const LEVEL_YAW_BRACKETS: usize = 256;

/// The yaw intervals `(lo, hi)` (rad, ascending) within `search` where the
/// level margin at position `xyz` (m) is `>= tension_min` (N) with every
/// payload of `payloads`. The edges are bracketed on a scan of
/// [`LEVEL_YAW_BRACKETS`] cells and bisected to full double precision; a
/// singular yaw counts as not level.
///
/// Errors: a non-finite `tension_min` or search, an empty search, a
/// position outside the frame.
pub fn level_yaw_range(
    robot: &Robot,
    xyz: [f64; 3],
    payloads: &[Payload],
    tension_min: f64,
    search: (f64, f64),
) -> Result<Vec<(f64, f64)>> {
    crate::error::check_finite("tension_min", tension_min)?;
    let bounds = super::workspace::StaticBounds {
        search,
        ..Default::default()
    };
    bounds.validate()?;
    let pose = |d: f64| PoseVector::new(xyz[0], xyz[1], xyz[2], d);
    robot.check_pose("xyz", &pose(search.0))?;
    let ok = |d: f64| -> Result<bool> {
        for p in payloads {
            match robot.level_margin(&pose(d), *p) {
                Ok(m) if m >= tension_min => {}
                Ok(_) | Err(Error::Singular { .. }) => return Ok(false),
                Err(e) => return Err(e),
            }
        }
        Ok(true)
    };
    super::workspace::feasible_intervals(search, LEVEL_YAW_BRACKETS, ok)
}

/// The level statics on a grid of positions at one yaw: see [`level_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct LevelMap {
    /// Grid x values, m.
    pub x: Vec<f64>,
    /// Grid y values, m.
    pub y: Vec<f64>,
    /// Grid z values, m.
    pub z: Vec<f64>,
    /// The yaw of every pose, rad.
    pub delta: f64,
    /// [`Robot::level_margin`] at each point, N, in `x`-major order
    /// (`index = (i * y.len() + j) * z.len() + k`, as
    /// [`WorkspaceMap`](super::workspace::WorkspaceMap)).
    pub margin: Vec<f64>,
    /// [`Robot::level_capacity`] at each point, N (same order); empty when
    /// not asked for.
    pub capacity: Vec<f64>,
}

impl LevelMap {
    /// Share of the grid points where the margin is `>= tension_min` (N).
    pub fn level_fraction(&self, tension_min: f64) -> f64 {
        fraction(&self.margin, tension_min)
    }

    /// Share of the grid points where the best split's smallest tension is
    /// `>= tension_min` (N); NaN when the capacity was not computed.
    pub fn capacity_fraction(&self, tension_min: f64) -> f64 {
        fraction(&self.capacity, tension_min)
    }
}

fn fraction(v: &[f64], t: f64) -> f64 {
    v.iter().filter(|&&m| m >= t).count() as f64 / v.len() as f64
}

/// The level margin (and with `capacity`, the best split's) on the grid
/// `x * y * z` (m) at yaw `delta` (rad) holding `payload`, in parallel over
/// the points (each point's value does not depend on the thread count).
///
/// Errors: an empty grid or one of more than
/// [`MAX_WORKSPACE_POINTS`](super::workspace::MAX_WORKSPACE_POINTS) points
/// ([`Error::InvalidArgument`]), a point outside the frame or non-finite,
/// a bad payload, a point where the split does not exist
/// ([`Error::Singular`], e.g. on the plane where every cable is
/// horizontal), a failed LP.
pub fn level_map(
    robot: &Robot,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    delta: f64,
    payload: Payload,
    capacity: bool,
) -> Result<LevelMap> {
    use rayon::prelude::*;
    let n = super::workspace::grid_size(x, y, z)?;
    let pose = |k: usize| {
        let (i, rest) = (k / (y.len() * z.len()), k % (y.len() * z.len()));
        PoseVector::new(x[i], y[rest / z.len()], z[rest % z.len()], delta)
    };
    let eval = |k: usize, f: fn(&Robot, &PoseVector, Payload) -> Result<f64>| {
        crate::interrupt::poll(k, "level_map")?;
        f(robot, &pose(k), payload)
    };
    let margin = (0..n)
        .into_par_iter()
        .map(|k| eval(k, Robot::level_margin))
        .collect::<Result<Vec<_>>>()?;
    let capacity = if capacity {
        (0..n)
            .into_par_iter()
            .map(|k| eval(k, Robot::level_capacity))
            .collect::<Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    Ok(LevelMap {
        x: x.to_vec(),
        y: y.to_vec(),
        z: z.to_vec(),
        delta,
        margin,
        capacity,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::elasticity::CableElasticity;
    use nalgebra::Vector4;
    use proptest::prelude::*;

    /// Poses well inside the frame, any yaw of the search.
    fn pose() -> impl Strategy<Value = Vector4<f64>> {
        (0.15..1.05f64, 0.15..1.05f64, 0.15..1.0f64, -0.7..0.7f64)
            .prop_map(|(x, y, z, d)| Vector4::new(x, y, z, d))
    }

    /// The complementary energy `sum T_j^2 L_j / EA_j`.
    fn energy(robot: &Robot, st: &LevelStatics, t: &SVector<f64, CABLES>) -> f64 {
        let ea = robot.cable_elasticity().ea.values();
        (0..CABLES)
            .map(|j| t[j] * t[j] * st.lengths[j] / ea[j])
            .sum()
    }

    proptest! {
        #[test]
        fn split_holds_the_wrench_and_is_the_least_weighted_norm(
            q in pose(), payload in 0.0..0.5f64, ea in prop::array::uniform8(2e3..5e4f64),
        ) {
            let robot = Robot::paper()
                .with_cable_elasticity(CableElasticity {
                    ea: crate::model::elasticity::PerCable::Each(ea),
                    ca: crate::model::elasticity::PerCable::All(0.0),
                })
                .unwrap();
            let p = Payload::point(payload);
            let st = robot.level_statics(&q, p).unwrap();
            let t = robot.level_split_vector(&q, p).unwrap();
            let res = st.wrench_matrix * t + st.wrench;
            prop_assert!(res.amax() < 1e-12 * st.wrench.norm(), "{res}");
            // Along the null space of W the weighted norm only grows: its
            // slope there is zero and its curvature positive.
            let svd = st.wrench_matrix.transpose().svd(false, false);
            prop_assert!(svd.singular_values.min() > 1e-6);
            let full = nalgebra::SVD::new(
                SMatrix::<f64, CABLES, CABLES>::from_fn(|i, j| {
                    if j < WRENCH { st.wrench_matrix[(j, i)] } else { 0.0 }
                }),
                true,
                false,
            );
            let u = full.u.unwrap();
            let e0 = energy(&robot, &st, &t);
            let mut nulls = 0;
            for k in 0..CABLES {
                if full.singular_values[k] > 1e-9 {
                    continue;
                }
                nulls += 1;
                let n = u.column(k).into_owned();
                prop_assert!((st.wrench_matrix * n).amax() < 1e-12);
                for eps in [1e-3, -1e-3, 0.1, -0.1] {
                    let e1 = energy(&robot, &st, &(t + n * eps));
                    prop_assert!(e1 > e0, "eps {eps}: {e1} <= {e0}");
                }
                let slope = (0..CABLES)
                    .map(|j| 2.0 * t[j] * n[j] * st.lengths[j] / robot.cable_elasticity().ea.values()[j])
                    .sum::<f64>();
                prop_assert!(slope.abs() < 1e-12 * e0.sqrt().max(1.0), "slope {slope}");
            }
            prop_assert_eq!(nulls, CABLES - WRENCH);
        }

        #[test]
        fn pair_sums_are_the_pair_tensions_at_any_yaw(q in pose(), payload in 0.0..0.5f64) {
            let robot = Robot::paper();
            let p = Payload::point(payload);
            let split = robot.level_split(&q, p).unwrap();
            let pairs = robot.static_pair_tensions(&q, p).unwrap();
            for i in 0..PAIRS {
                let sum = split[i][0] + split[i][1];
                prop_assert!((sum - pairs[i]).abs() < 1e-11 * pairs.amax(), "{i}: {sum} vs {}", pairs[i]);
            }
        }

        #[test]
        fn the_best_split_is_at_least_the_drum_split(q in pose(), payload in 0.0..0.5f64) {
            let robot = Robot::paper();
            let p = Payload::point(payload);
            let margin = robot.level_margin(&q, p).unwrap();
            let cap = robot.level_capacity(&q, p).unwrap();
            // The LP is solved to 1e-10; its optimum can only be higher.
            prop_assert!(cap >= margin - 1e-8, "{cap} < {margin}");
            // Each pair's two cables share its pair tension, so neither can
            // exceed half of the smallest one.
            let pairs = robot.static_pair_tensions(&q, p).unwrap();
            prop_assert!(cap <= 0.5 * pairs.min() + 1e-8, "{cap} > {}", 0.5 * pairs.min());
        }
    }

    #[test]
    fn split_map_gives_the_split_at_rest_and_the_pair_tensions_in_motion() {
        let robot = Robot::paper();
        let p = Payload {
            mass: 0.2,
            inertia_z: 1e-3,
        };
        for q in [
            Vector4::new(0.6, 0.6, 0.6, 0.0),
            Vector4::new(0.3, 0.8, 0.3, 0.2),
            Vector4::new(0.9, 0.25, 0.45, -0.3),
        ] {
            let s = robot.level_split_map(&q).unwrap();
            // At rest: minus the gravity wrench gives the level split.
            let st = robot.level_statics(&q, p).unwrap();
            let rest = s * (-st.wrench);
            let split = robot.level_split_vector(&q, p).unwrap();
            assert!(
                (rest - split).amax() < 1e-12 * split.amax(),
                "{rest} {split}"
            );
            // In a level motion the pair sums are the 4-DOF pair tensions
            // of EE inverse dynamics, A^-1 (M Q'' - w_g).
            let qdd = Vector4::new(0.7, -1.1, 2.3, 4.0);
            let w = robot.level_wrench(p, &qdd, robot.gravity());
            let t = s * w;
            // The wrench is supplied exactly.
            assert!((st.wrench_matrix * t - w).amax() < 1e-12 * w.amax());
            let (_, pairs) = robot
                .inverse_dynamics_with_tension(&q, &Vector4::zeros(), &qdd, p)
                .unwrap();
            for i in 0..PAIRS {
                let sum = t[2 * i] + t[2 * i + 1];
                assert!(
                    (sum - pairs[i]).abs() < 1e-11 * pairs.amax(),
                    "{i}: {sum} {}",
                    pairs[i]
                );
            }
        }
        assert!(matches!(
            robot.level_split_map(&Vector4::new(0.5, 0.6, 1.1, 0.1)),
            Err(Error::Singular { .. })
        ));
        assert!(matches!(
            robot.level_split_map(&Vector4::new(0.5, f64::NAN, 0.5, 0.1)),
            Err(Error::NonFinite { ref field, .. }) if field == "q.y"
        ));
    }

    #[test]
    fn the_elastic_equilibrium_tends_to_the_split_like_one_over_ea() {
        let q = Vector4::new(0.45, 0.7, 0.3, 0.0);
        let p = Payload::point(0.15);
        let mut gaps = Vec::new();
        for ea in [1e4, 1e5, 1e6] {
            let robot = Robot::paper()
                .with_cable_elasticity(CableElasticity::uniform(ea, 0.0))
                .unwrap();
            let split = robot.level_split_vector(&q, p).unwrap();
            let eq = robot.elastic_equilibrium(&q, p).unwrap();
            let elastic: Vec<f64> = eq.tensions.iter().flatten().copied().collect();
            let gap = (0..CABLES)
                .map(|j| (split[j] - elastic[j]).abs())
                .fold(0.0, f64::max);
            if ea == 1e4 {
                // The issue's figures: the weakest cable, 0.279 N in the split
                // against 0.287 N in the elastic equilibrium.
                let weakest = elastic.iter().copied().fold(f64::INFINITY, f64::min);
                assert!((split.min() - 0.279).abs() < 5e-4, "{}", split.min());
                assert!((weakest - 0.287).abs() < 5e-4, "{weakest}");
            }
            gaps.push(gap);
        }
        for k in 1..gaps.len() {
            let ratio = gaps[k - 1] / gaps[k];
            assert!((8.0..12.5).contains(&ratio), "{gaps:?}");
        }
    }

    #[test]
    fn bad_poses_and_payloads_are_typed_errors() {
        let robot = Robot::paper();
        let ok = Payload::NONE;
        assert!(matches!(
            robot.level_split(&Vector4::new(f64::NAN, 0.6, 0.6, 0.0), ok),
            Err(Error::NonFinite { ref field, .. }) if field == "q.x"
        ));
        assert!(matches!(
            robot.level_margin(&Vector4::new(0.6, 1.3, 0.6, 0.0), ok),
            Err(Error::OutsideFrame { .. })
        ));
        assert!(matches!(
            robot.level_capacity(&Vector4::new(0.6, 0.6, 0.6, f64::INFINITY), ok),
            Err(Error::NonFinite { ref field, .. }) if field == "q.delta"
        ));
        assert!(matches!(
            robot.level_split(&robot.home(), Payload::point(-1.0)),
            Err(Error::Negative { .. })
        ));
        // At z = H - h/2 every cable is horizontal: nothing holds gravity.
        let flat = Vector4::new(0.5, 0.6, 1.1, 0.1);
        assert!(matches!(
            robot.level_split(&flat, ok),
            Err(Error::Singular { what, .. }) if what.contains("W K W^T")
        ));
    }

    #[test]
    fn paper_waypoints_at_rest_the_issue_figures() {
        use crate::scenario::Scenario;
        // Each waypoint with every payload held there (before and after a
        // pick-up or release): the weakest cable over both.
        let robot = Robot::paper();
        let s = Scenario::paper();
        let n = s.moves.len();
        let mut slack = Vec::new();
        let mut spare = Vec::new();
        let mut unholdable = 0;
        let mut worst = f64::INFINITY;
        // The distinct waypoints: Q0 and the ten of the objects.
        for i in 0..n {
            let w = if i == 0 { &s.start } else { &s.moves[i - 1].to };
            let payloads = [
                if i == 0 {
                    Payload::NONE
                } else {
                    s.moves[i - 1].payload
                },
                s.moves[i].payload,
            ];
            let margin = payloads
                .iter()
                .map(|p| robot.level_margin(&w.q, *p).unwrap())
                .fold(f64::INFINITY, f64::min);
            let capacity = payloads
                .iter()
                .map(|p| robot.level_capacity(&w.q, *p).unwrap())
                .fold(f64::INFINITY, f64::min);
            assert!(capacity >= margin - 1e-8);
            worst = worst.min(margin);
            if margin < 0.0 {
                slack.push(w.name.as_str());
            }
            if margin >= 0.5 {
                spare.push(w.name.as_str());
            }
            if capacity < 0.0 {
                unholdable += 1;
            }
        }
        assert_eq!(slack, ["1a", "1b", "2a", "3a", "4a", "4b", "5a", "5b"]);
        assert!((worst + 2.76).abs() < 5e-3, "{worst}");
        assert_eq!(spare, ["Q0"]);
        // Even the best split (eight independent winches) fails at six.
        assert_eq!(unholdable, 6);
    }
}
