//! The step of [`CascadePd`], written once over [`Lane`]: at `f64` it is
//! [`CascadePd::compute`], at [`F64x4`] it is four controllers (of four
//! runs) evaluated at once, one per lane, bit for bit the four scalar
//! steps.
//!
//! What the scalar code decides by a branch, the lanes decide by a mask:
//! the pivot of each column of the 4x4 elimination is chosen by selects,
//! the modes (feedforward, damping, mass model) are masks, and the checks
//! (a cable too short, a reciprocal condition number of A(Q*) below
//! [`MIN_RCOND`]) give the lanes that failed, whose other results are
//! meaningless; [`CascadePd::compute`] on that lane's values gives its
//! error, the one the scalar path returns. The other lanes' results are
//! not touched, since every lane operation reads only its own lane.
//!
//! The controllers of the lanes share the geometry of one robot
//! ([`Cascade::matches`]: exits, attachments, home lengths, drum radii,
//! as the model errors of a batch leave them); everything else (masses,
//! drum inertia and friction, gravity, gains and modes) is per lane.

use crate::error::{Error, Result};
use crate::kinematics::{each_pair, structure_dot_tr_mul_from, structure_from, Cables};
use crate::limits::{MIN_CABLE_LENGTH, MIN_RCOND};
use crate::math::{F64x4, Lane, Mask4};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, StructureMatrix, DOF, PAIRS};
use crate::reference::RefSample;

use super::{CascadePd, ControlOutput, Damping, Feedforward, MassModel};

/// Columns of the right-hand side of the elimination: the wrench and the
/// four columns of the identity (for A(Q*)^-1 and its condition number).
const COLUMNS: usize = 1 + DOF;

/// Everything of a [`CascadePd`] that its step reads besides the
/// geometry, per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cascade<T: Lane> {
    /// End-effector mass of the controller's model, kg.
    mass: T,
    /// End-effector inertia about Z of the controller's model, kg m^2.
    inertia_z: T,
    /// Gravity of the controller's model, m/s^2.
    gravity: T,
    /// Drum radii r_i (as the geometry's), m.
    radius: PairVector<T>,
    /// Drum inertia J_i, kg m^2.
    inertia: PairVector<T>,
    /// Drum friction nu_i, N m s/rad.
    friction: PairVector<T>,
    /// Proportional gains, N m/rad.
    kp: PairVector<T>,
    /// Derivative gains, N m s/rad.
    kd: PairVector<T>,
    /// Feedforward `full` (else `paper`).
    full: T::Mask,
    /// Damping `error` (else `measured`).
    error_damping: T::Mask,
    /// Mass model `known` (else `nominal`).
    known_mass: T::Mask,
}

/// The inputs of one step: the reference sample and the measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepInput<T: Lane> {
    /// Q*.
    pub q: PoseVector<T>,
    /// Q*'.
    pub qd: PoseVector<T>,
    /// Q*''.
    pub qdd: PoseVector<T>,
    /// Payload mass of the reference, kg.
    pub payload_mass: T,
    /// Payload inertia about Z of the reference, kg m^2.
    pub payload_inertia_z: T,
    /// Measured drum angles, rad.
    pub alpha: PairVector<T>,
    /// Measured drum rates, rad/s.
    pub alpha_d: PairVector<T>,
}

/// What one step computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepOutput<T: Lane> {
    /// tau = tau_ff + tau_fb, N m.
    pub tau: PairVector<T>,
    /// Feedforward part, N m.
    pub tau_ff: PairVector<T>,
    /// Feedback part, N m.
    pub tau_fb: PairVector<T>,
    /// alpha* = IK(Q*), rad.
    pub alpha_ref: PairVector<T>,
    /// Reciprocal condition number of A(Q*) in the 1-norm (0 when singular).
    pub rcond: T,
    /// The lanes whose step failed: a cable shorter than
    /// [`MIN_CABLE_LENGTH`], or `rcond` below [`MIN_RCOND`].
    pub failed: T::Mask,
}

impl Cascade<f64> {
    /// The parameters of `c`.
    #[inline(always)]
    pub(crate) fn of(c: &CascadePd) -> Self {
        let m = &c.model;
        Cascade {
            mass: m.mass(),
            inertia_z: m.inertia_z(),
            gravity: m.gravity(),
            radius: m.radius,
            inertia: m.inertia,
            friction: m.friction,
            kp: c.gains.kp,
            kd: c.gains.kd,
            full: c.feedforward == Feedforward::Full,
            error_damping: c.damping == Damping::Error,
            known_mass: c.mass == MassModel::Known,
        }
    }

    /// Whether a controller with these parameters and the geometry of
    /// `model` can share the lanes of controllers on the geometry of
    /// `geometry`: the same exits, attachments, home lengths and drum
    /// radii, bit for bit.
    pub(crate) fn matches(model: &Robot, geometry: &Robot) -> bool {
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        (0..PAIRS).all(|i| {
            same(model.exits[i].as_slice(), geometry.exits[i].as_slice())
                && same(model.attach[i].as_slice(), geometry.attach[i].as_slice())
        }) && same(
            model.home_lengths.as_slice(),
            geometry.home_lengths.as_slice(),
        ) && same(model.radius.as_slice(), geometry.radius.as_slice())
    }
}

impl Default for Cascade<F64x4> {
    fn default() -> Self {
        let z = F64x4::splat(0.0);
        let v = PairVector::repeat(z);
        Cascade {
            mass: z,
            inertia_z: z,
            gravity: z,
            radius: PairVector::repeat(F64x4::splat(1.0)),
            inertia: v,
            friction: v,
            kp: v,
            kd: v,
            full: Mask4::default(),
            error_damping: Mask4::default(),
            known_mass: Mask4::default(),
        }
    }
}

impl Cascade<F64x4> {
    /// Sets lane `l` to the parameters `c`.
    pub(crate) fn set_lane(&mut self, l: usize, c: &Cascade<f64>) {
        self.mass.set_lane(l, c.mass);
        self.inertia_z.set_lane(l, c.inertia_z);
        self.gravity.set_lane(l, c.gravity);
        for i in 0..PAIRS {
            self.radius[i].set_lane(l, c.radius[i]);
            self.inertia[i].set_lane(l, c.inertia[i]);
            self.friction[i].set_lane(l, c.friction[i]);
            self.kp[i].set_lane(l, c.kp[i]);
            self.kd[i].set_lane(l, c.kd[i]);
        }
        self.full.set(l, c.full);
        self.error_damping.set(l, c.error_damping);
        self.known_mass.set(l, c.known_mass);
    }
}

impl StepInput<f64> {
    /// The inputs of reference sample `r` and measurement `alpha`,
    /// `alpha_d`.
    #[inline(always)]
    pub(crate) fn of(r: &RefSample, alpha: &PairVector, alpha_d: &PairVector) -> Self {
        StepInput {
            q: r.q,
            qd: r.qd,
            qdd: r.qdd,
            payload_mass: r.payload.mass,
            payload_inertia_z: r.payload.inertia_z,
            alpha: *alpha,
            alpha_d: *alpha_d,
        }
    }
}

impl Default for StepInput<F64x4> {
    fn default() -> Self {
        let p = PoseVector::repeat(F64x4::splat(0.0));
        let v = PairVector::repeat(F64x4::splat(0.0));
        StepInput {
            q: p,
            qd: p,
            qdd: p,
            payload_mass: F64x4::splat(0.0),
            payload_inertia_z: F64x4::splat(0.0),
            alpha: v,
            alpha_d: v,
        }
    }
}

impl StepInput<F64x4> {
    /// Sets lane `l` to the inputs `x`.
    pub(crate) fn set_lane(&mut self, l: usize, x: &StepInput<f64>) {
        for i in 0..DOF {
            self.q[i].set_lane(l, x.q[i]);
            self.qd[i].set_lane(l, x.qd[i]);
            self.qdd[i].set_lane(l, x.qdd[i]);
        }
        self.payload_mass.set_lane(l, x.payload_mass);
        self.payload_inertia_z.set_lane(l, x.payload_inertia_z);
        for i in 0..PAIRS {
            self.alpha[i].set_lane(l, x.alpha[i]);
            self.alpha_d[i].set_lane(l, x.alpha_d[i]);
        }
    }
}

impl StepOutput<F64x4> {
    /// The controller output of lane `l` for its reference sample `r`.
    pub(crate) fn lane(&self, l: usize, r: &RefSample) -> ControlOutput {
        let v = |x: &PairVector<F64x4>| x.map(|x| x.lane(l));
        ControlOutput {
            tau: v(&self.tau),
            tau_ff: v(&self.tau_ff),
            tau_fb: v(&self.tau_fb),
            alpha_ref: v(&self.alpha_ref),
            reference: *r,
        }
    }
}

/// The error of a failed step at pose `q` (cable geometry `c`): a cable
/// too short, else A(Q*) ill-conditioned with reciprocal condition
/// number `rcond`.
#[cold]
#[inline(never)]
pub(crate) fn step_error(geometry: &Robot, q: &PoseVector, c: &Cables, rcond: f64) -> Error {
    match geometry.check_cable_lengths(q, c) {
        Err(e) => e,
        Ok(()) => Error::IllConditioned {
            what: "structure matrix",
            q: (*q).into(),
            rcond,
            threshold: MIN_RCOND,
        },
    }
}

/// The cascade PD step (the formulas of [`CascadePd`]) of the controllers
/// `p` on the geometry of `geometry`, for inputs `x`; with the cable
/// geometry of Q*, which the error of a failed lane reads.
#[inline(always)]
pub(crate) fn step<T: Lane>(
    geometry: &Robot,
    p: &Cascade<T>,
    x: &StepInput<T>,
) -> (StepOutput<T>, Cables<T>) {
    let v = |f: &dyn Fn(usize) -> T| PairVector::new(f(0), f(1), f(2), f(3));
    let c = geometry.cables(&x.q);
    let min_length = T::splat(MIN_CABLE_LENGTH);
    let l = &c.length;
    let short =
        l[0].lt(min_length) | l[1].lt(min_length) | l[2].lt(min_length) | l[3].lt(min_length);
    let a = structure_from(&c);
    // The controller's inverse dynamics at the reference (as
    // `Robot::inverse_dynamics_from`): the wrench M_hat Q*'' - w_g_hat,
    // the tensions T = A^-1 wrench, and with them A^-1 for the check.
    let zero = T::zero();
    let payload_mass = T::select(p.known_mass, x.payload_mass, zero);
    let payload_inertia_z = T::select(p.known_mass, x.payload_inertia_z, zero);
    let m = p.mass + payload_mass;
    let md = PoseVector::new(m, m, m, p.inertia_z + payload_inertia_z);
    let wg = PoseVector::new(zero, zero, -(p.mass + payload_mass) * p.gravity, zero);
    let (one, w) = (T::one(), |i: usize| md[i] * x.qdd[i] - wg[i]);
    let rhs: [[T; COLUMNS]; DOF] = [
        [w(0), one, zero, zero, zero],
        [w(1), zero, one, zero, zero],
        [w(2), zero, zero, one, zero],
        [w(3), zero, zero, zero, one],
    ];
    let (solved, solvable) = solve4_columns(&a, &rhs);
    let inverse = StructureMatrix::from(each_pair(|j| {
        [
            solved[0][1 + j],
            solved[1][1 + j],
            solved[2][1 + j],
            solved[3][1 + j],
        ]
    }));
    let rcond = rcond(&a, &inverse, solvable);
    let ill = rcond.lt(T::splat(MIN_RCOND));
    let tension = v(&|i| solved[i][0]);
    let r = &p.radius;
    // alpha*' = -A^T Q*' / r, alpha*'' = -(A^T Q*'' + A'^T Q*') / r.
    let alpha_d_ref = v(&|i| -(column_dot(&a, i, &x.qd) / r[i]));
    let velocity = structure_dot_tr_mul_from(&c, &x.qd);
    let alpha_dd_ref = v(&|i| -((column_dot(&a, i, &x.qdd) + velocity[i]) / r[i]));
    // Feedforward `paper`: r T; `full`: r T - J alpha*'' - nu alpha*'.
    let tau_ff = v(&|i| {
        let paper = r[i] * tension[i];
        let full = paper - p.inertia[i] * alpha_dd_ref[i] - p.friction[i] * alpha_d_ref[i];
        T::select(p.full, full, paper)
    });
    let alpha_ref = geometry.motor_angles_from(&c);
    let tau_fb = v(&|i| {
        let prop = -(p.kp[i] * (alpha_ref[i] - x.alpha[i]));
        let measured = p.kd[i] * x.alpha_d[i];
        let error = -(p.kd[i] * (alpha_d_ref[i] - x.alpha_d[i]));
        prop + T::select(p.error_damping, error, measured)
    });
    let out = StepOutput {
        tau: v(&|i| tau_ff[i] + tau_fb[i]),
        tau_ff,
        tau_fb,
        alpha_ref,
        rcond,
        failed: short | ill,
    };
    (out, c)
}

/// The step of four controllers, one per lane, compiled for the
/// instruction-set level in use ([`crate::math::simd`]): each copy is a
/// function of its own with the whole step inlined in it, as the lane
/// plant step (`batch::lanes::lane_step`).
#[inline]
pub(crate) fn step_lanes(
    geometry: &Robot,
    p: &Cascade<F64x4>,
    x: &StepInput<F64x4>,
) -> StepOutput<F64x4> {
    #[cfg(target_arch = "x86_64")]
    if crate::math::simd::use_v3() {
        // SAFETY: `use_v3` is true only when the CPU supports x86-64-v3.
        return unsafe { step_lanes_v3(geometry, p, x) };
    }
    step_lanes_baseline(geometry, p, x)
}

#[inline(never)]
fn step_lanes_baseline(
    geometry: &Robot,
    p: &Cascade<F64x4>,
    x: &StepInput<F64x4>,
) -> StepOutput<F64x4> {
    step(geometry, p, x).0
}

/// # Safety
///
/// The CPU must support x86-64-v3.
#[cfg(target_arch = "x86_64")]
#[target_feature(
    enable = "avx,avx2,fma,bmi1,bmi2,f16c,lzcnt,movbe,popcnt,sse3,ssse3,sse4.1,sse4.2"
)]
#[inline(never)]
unsafe fn step_lanes_v3(
    geometry: &Robot,
    p: &Cascade<F64x4>,
    x: &StepInput<F64x4>,
) -> StepOutput<F64x4> {
    step(geometry, p, x).0
}

/// Entry `j` of `A^T v`, summed as nalgebra's `tr_mul` sums it (the dot
/// product of four entries: `(a0 v0 + a2 v2) + (a1 v1 + a3 v3)`).
#[inline(always)]
fn column_dot<T: Lane>(a: &StructureMatrix<T>, j: usize, v: &PoseVector<T>) -> T {
    let mut s = a[(0, j)] * v[0];
    let mut t = a[(1, j)] * v[1];
    s += a[(2, j)] * v[2];
    t += a[(3, j)] * v[3];
    s + t
}

/// Reciprocal condition number in the 1-norm, `1 / (|a|_1 |a^-1|_1)`,
/// from the inverse `inv` (meaningful where `solvable`); 0 where it is
/// not finite or `a` is singular. As `crate::kinematics::rcond`.
#[inline(always)]
fn rcond<T: Lane>(a: &StructureMatrix<T>, inv: &StructureMatrix<T>, solvable: T::Mask) -> T {
    let r = T::one() / (norm1(a) * norm1(inv));
    let finite = r.lt(T::splat(f64::INFINITY)) & r.gt(T::splat(f64::NEG_INFINITY));
    T::select(solvable & finite, r, T::zero())
}

/// The 1-norm of `m`, the largest column sum of magnitudes, as
/// `crate::kinematics::rcond` takes it.
#[inline(always)]
fn norm1<T: Lane>(m: &StructureMatrix<T>) -> T {
    let (c0, c1) = (column_sum(m, 0), column_sum(m, 1));
    let (c2, c3) = (column_sum(m, 2), column_sum(m, 3));
    c0.max(c1).max(c2.max(c3))
}

/// `|m_0j| + |m_1j| + |m_2j| + |m_3j|`.
#[inline(always)]
fn column_sum<T: Lane>(m: &StructureMatrix<T>, j: usize) -> T {
    m[(0, j)].abs() + m[(1, j)].abs() + m[(2, j)].abs() + m[(3, j)].abs()
}

/// Solves `a X = B` for the columns of `B` (given by rows) by Gaussian
/// elimination with partial pivoting, as
/// `crate::math::linalg::solve4_columns` does for one run, with the
/// lanes where it could (no pivot zero or not a number).
#[inline(always)]
fn solve4_columns<T: Lane>(
    a: &StructureMatrix<T>,
    b: &[[T; COLUMNS]; DOF],
) -> ([[T; COLUMNS]; DOF], T::Mask) {
    let row = |i: usize| [a[(i, 0)], a[(i, 1)], a[(i, 2)], a[(i, 3)]];
    let mut m: [[T; DOF]; DOF] = [row(0), row(1), row(2), row(3)];
    let mut r = *b;
    let mut inv_pivot = [T::zero(); DOF];
    let ok = eliminate::<T, 0>(&mut m, &mut r, &mut inv_pivot)
        & eliminate::<T, 1>(&mut m, &mut r, &mut inv_pivot)
        & eliminate::<T, 2>(&mut m, &mut r, &mut inv_pivot)
        & eliminate::<T, 3>(&mut m, &mut r, &mut inv_pivot);
    let mut x = [[T::zero(); COLUMNS]; DOF];
    for i in (0..DOF).rev() {
        let mut v = r[i];
        for k in i + 1..DOF {
            let (f, xk) = (m[i][k], x[k]);
            for (v, xk) in v.iter_mut().zip(&xk) {
                *v -= f * *xk;
            }
        }
        for v in &mut v {
            *v *= inv_pivot[i];
        }
        x[i] = v;
    }
    (x, ok)
}

/// Column `J` of the elimination: the first row of largest magnitude in
/// column `J` (at or below row `J`) is the pivot, swapped into row `J` by
/// selects (no branch on the lanes' values), and column `J` is eliminated
/// below it. The lanes where the pivot is not zero or NaN.
#[inline(always)]
fn eliminate<T: Lane, const J: usize>(
    m: &mut [[T; DOF]; DOF],
    r: &mut [[T; COLUMNS]; DOF],
    inv_pivot: &mut [T; DOF],
) -> T::Mask {
    // `chosen[i]`: row i is the pivot row (i > J); none set keeps row J.
    let mut chosen = [T::none(); DOF];
    let mut best = m[J][J].abs();
    for i in J + 1..DOF {
        let v = m[i][J].abs();
        let better = v.gt(best);
        best = T::select(better, v, best);
        for c in chosen.iter_mut().take(i).skip(J + 1) {
            *c = *c & !better;
        }
        chosen[i] = better;
    }
    // The columns before J are not read again: only J.. are swapped.
    let (mj, rj) = (m[J], r[J]);
    for i in J + 1..DOF {
        let s = chosen[i];
        for k in J..DOF {
            let (top, row) = (m[J][k], m[i][k]);
            m[J][k] = T::select(s, row, top);
            m[i][k] = T::select(s, mj[k], row);
        }
        for k in 0..COLUMNS {
            let (top, row) = (r[J][k], r[i][k]);
            r[J][k] = T::select(s, row, top);
            r[i][k] = T::select(s, rj[k], row);
        }
    }
    let pivot = m[J][J];
    // Neither zero nor NaN.
    let ok = pivot.lt(T::zero()) | pivot.gt(T::zero());
    inv_pivot[J] = T::one() / pivot;
    let (row, rhs) = (m[J], r[J]);
    for i in J + 1..DOF {
        let f = m[i][J] * inv_pivot[J];
        for k in J + 1..DOF {
            m[i][k] -= f * row[k];
        }
        for (v, p) in r[i].iter_mut().zip(&rhs) {
            *v -= f * *p;
        }
    }
    ok
}

impl CascadePd {
    /// [`CascadePd::compute`] without the dispatch: the step at `f64`.
    #[inline(always)]
    pub(crate) fn compute_scalar(
        &self,
        r: &RefSample,
        alpha: &PairVector,
        alpha_d: &PairVector,
    ) -> Result<ControlOutput> {
        let x = StepInput::of(r, alpha, alpha_d);
        let (out, c) = step(&self.model, &Cascade::of(self), &x);
        if out.failed {
            return Err(step_error(&self.model, &r.q, &c, out.rcond));
        }
        Ok(ControlOutput {
            tau: out.tau,
            tau_ff: out.tau_ff,
            tau_fb: out.tau_fb,
            alpha_ref: out.alpha_ref,
            reference: *r,
        })
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::control::Gains;
    use crate::dynamics::Payload;

    /// A controller of the paper robot with the model scaled by `scale`
    /// (end-effector mass, drum inertia, drum friction), gains `kp`, `kd`
    /// and the modes chosen by the bits of `modes`.
    fn controller(scale: [f64; 3], kp: [f64; 4], kd: [f64; 4], modes: u8) -> CascadePd {
        let mut p = Robot::paper().params().clone();
        p.end_effector.mass *= scale[0];
        for d in p.drums.iter_mut() {
            d.inertia *= scale[1];
            d.friction *= scale[2];
        }
        let gains = Gains {
            kp: PairVector::from(kp),
            kd: PairVector::from(kd),
        };
        let pick = |bit: u8| modes & (1 << bit) != 0;
        CascadePd::with_gains(
            &Robot::new(p).unwrap(),
            gains,
            if pick(0) {
                Feedforward::Full
            } else {
                Feedforward::Paper
            },
            if pick(1) {
                Damping::Error
            } else {
                Damping::Measured
            },
            if pick(2) {
                MassModel::Nominal
            } else {
                MassModel::Known
            },
        )
        .unwrap()
    }

    /// One lane's draw: the controller and the inputs.
    fn lane() -> impl Strategy<Value = (CascadePd, RefSample, PairVector, PairVector)> {
        let scale = proptest::array::uniform3(0.8..1.2f64);
        let gains = (
            proptest::array::uniform4(10.0..100.0f64),
            proptest::array::uniform4(0.0..0.5f64),
        );
        let pose = (0.2..1.0f64, 0.2..1.0f64, 0.1..0.9f64, -0.6..0.6f64);
        let rates = proptest::array::uniform4(-2.0..2.0f64);
        let accels = proptest::array::uniform4(-20.0..20.0f64);
        let payload = (0.0..0.4f64, 0.0..1e-3f64);
        let measured = (
            proptest::array::uniform4(-5.0..5.0f64),
            proptest::array::uniform4(-50.0..50.0f64),
        );
        (
            (scale, gains, 0u8..8),
            (pose, rates, accels, payload),
            measured,
        )
            .prop_map(
                |((scale, (kp, kd), modes), ((x, y, z, w), qd, qdd, (m, iz)), (a, ad))| {
                    let r = RefSample {
                        q: PoseVector::new(x, y, z, w),
                        qd: PoseVector::from(qd),
                        qdd: PoseVector::from(qdd),
                        payload: Payload {
                            mass: m,
                            inertia_z: iz,
                        },
                        segment: 0,
                    };
                    (
                        controller(scale, kp, kd, modes),
                        r,
                        PairVector::from(a),
                        PairVector::from(ad),
                    )
                },
            )
    }

    /// Poses where the step fails: every cable horizontal (A(Q*)
    /// ill-conditioned), and pair 0's attachment on its exit (a cable of
    /// zero length).
    const FAILING: [[f64; 4]; 2] = [[0.6, 0.6, 1.1, 0.0], [0.05, 0.1, 1.1, 0.0]];

    fn bits(v: &PairVector) -> [u64; 4] {
        v.map(f64::to_bits).into()
    }

    proptest! {
        #[test]
        fn lanes_equal_the_scalar_controller_bit_for_bit(
            draws in proptest::array::uniform4(lane()),
            failing in proptest::option::of((0usize..4, 0usize..2)),
        ) {
            let mut draws = draws;
            if let Some((l, k)) = failing {
                draws[l].1.q = PoseVector::from(FAILING[k]);
            }
            let robot = Robot::paper();
            let mut params = Cascade::<F64x4>::default();
            let mut inputs = StepInput::<F64x4>::default();
            for (l, (c, r, a, ad)) in draws.iter().enumerate() {
                prop_assert!(Cascade::matches(c.model(), &robot));
                params.set_lane(l, &Cascade::of(c));
                inputs.set_lane(l, &StepInput::of(r, a, ad));
            }
            // At the level in use, and inlined here (baseline).
            let dispatched = step_lanes(&robot, &params, &inputs);
            let inlined = step(&robot, &params, &inputs).0;
            for out in [dispatched, inlined] {
                for (l, (c, r, a, ad)) in draws.iter().enumerate() {
                    match c.compute(r, a, ad) {
                        Ok(s) => {
                            prop_assert!(!out.failed.get(l), "lane {l} failed");
                            let o = out.lane(l, r);
                            for (x, y) in [
                                (o.tau, s.tau),
                                (o.tau_ff, s.tau_ff),
                                (o.tau_fb, s.tau_fb),
                                (o.alpha_ref, s.alpha_ref),
                            ] {
                                prop_assert_eq!(bits(&x), bits(&y), "lane {}", l);
                            }
                            prop_assert_eq!(o.reference, s.reference);
                            // And the scalar step is the formulas of
                            // `Robot::inverse_dynamics_from` and eq (6), bit
                            // for bit.
                            let model = c.model();
                            let payload = match c.mass_model() {
                                MassModel::Known => r.payload,
                                MassModel::Nominal => Payload::NONE,
                            };
                            let (tau, tension) = model
                                .inverse_dynamics_with_tension(&r.q, &r.qd, &r.qdd, payload)
                                .unwrap();
                            let ff = match c.feedforward_mode() {
                                Feedforward::Full => tau,
                                Feedforward::Paper => model.drum_radius().component_mul(&tension),
                            };
                            prop_assert_eq!(bits(&s.tau_ff), bits(&ff));
                            prop_assert_eq!(bits(&s.alpha_ref), bits(&model.motor_angles(&r.q)));
                        }
                        Err(e) => {
                            prop_assert!(out.failed.get(l), "lane {l}: {e}");
                            prop_assert_eq!(failing.map(|f| f.0), Some(l));
                            let expected = if failing.unwrap().1 == 0 {
                                matches!(e, Error::IllConditioned { ref q, rcond, .. }
                                    if *q == FAILING[0] && rcond.to_bits() == out.rcond.lane(l).to_bits())
                            } else {
                                matches!(e, Error::ZeroLengthCable { pair: 0, .. })
                            };
                            prop_assert!(expected, "lane {l}: {e:?}");
                        }
                    }
                }
                if let Some((l, _)) = failing {
                    prop_assert!(out.failed.get(l));
                }
            }
        }
    }

    #[test]
    fn the_scalar_step_is_the_inverse_dynamics_of_the_model() {
        // The feedforward `full` is Robot::inverse_dynamics of the
        // controller's model, bit for bit (the formulas written once in
        // `Robot::inverse_dynamics_from` and here).
        let c = controller([1.1, 0.9, 1.2], [50.0; 4], [0.2; 4], 1);
        let r = RefSample {
            q: PoseVector::new(0.4, 0.7, 0.45, 0.2),
            qd: PoseVector::new(0.3, -0.2, 0.5, 0.7),
            qdd: PoseVector::new(1.0, -3.0, 2.0, 5.0),
            payload: Payload::point(0.2),
            segment: 0,
        };
        let id = c
            .model()
            .inverse_dynamics(&r.q, &r.qd, &r.qdd, r.payload)
            .unwrap();
        assert_eq!(bits(&c.feedforward(&r).unwrap()), bits(&id));
        let e = c
            .model()
            .holding_torques(&PoseVector::from(FAILING[0]), Payload::NONE);
        let mut singular = r;
        singular.q = PoseVector::from(FAILING[0]);
        assert_eq!(c.feedforward(&singular).unwrap_err(), e.unwrap_err());
    }

    #[test]
    fn another_geometry_does_not_share_the_lanes() {
        let mut p = Robot::paper().params().clone();
        p.drums[2].radius *= 1.01;
        let other = Robot::new(p).unwrap();
        let paper = Robot::paper();
        assert!(Cascade::matches(&paper, &paper));
        assert!(!Cascade::matches(&other, &paper));
    }
}
