//! The eight elastic, tension-only cables: geometry and tension law.
//!
//! Cable `j` (0..8) is pair `j / 2`, upper for even `j`, lower for odd `j`.
//! Its rest length comes from drum `i = j / 2`: `s_j = L0_i + r_i alpha_i`.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, CABLES};

/// `"upper"` or `"lower"` for cable `j`.
pub fn side(j: usize) -> &'static str {
    if j % 2 == 0 {
        "upper"
    } else {
        "lower"
    }
}

/// Tension of one cable, N: with stiffness `k` = EA / s (N/m), damping
/// `c` = CA / s (N s/m), stretch `e` (m) and stretch rate `ed` (m/s),
/// `T = k e + clamp(c ed, -k e, k e)` if `e > 0`, else 0 (slack).
///
/// The damping never pushes and never more than doubles the spring force:
/// `0 <= T <= 2 k e`, continuous where the cable goes slack or taut.
///
/// ```
/// use cspr_core::elastic::cables::tension;
/// assert_eq!(tension(1e4, 10.0, 1e-3, 5.0), 20.0); // clamped at 2 k e
/// assert_eq!(tension(1e4, 10.0, -1e-3, 5.0), 0.0); // slack
/// assert_eq!(tension(1e4, 10.0, 1e-3, -0.5), 5.0);
/// ```
#[inline(always)]
pub fn tension(k: f64, c: f64, e: f64, ed: f64) -> f64 {
    let spring = k * e;
    // `clamp(c ed, -spring, spring)`, written as selects (no branch, no
    // panic when a slack cable's spring is negative; discarded then).
    let d = c * ed;
    let d = if d < -spring {
        -spring
    } else if d > spring {
        spring
    } else {
        d
    };
    if e > 0.0 {
        spring + d
    } else {
        0.0
    }
}

/// The fixed data of the eight cables, copied out of a [`Robot`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableSet {
    /// Frame exits f_j, world frame, m.
    pub exit: [Vector3<f64>; CABLES],
    /// Attachments b_j, EE frame, m.
    pub attach: [Vector3<f64>; CABLES],
    /// Home length L0 of each cable's pair, m.
    pub home_length: [f64; CABLES],
    /// EA, N.
    pub ea: [f64; CABLES],
    /// CA, N s.
    pub ca: [f64; CABLES],
    /// Drum radius r of each pair, m.
    pub radius: PairVector,
}

/// Geometry and tension of one cable at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableState {
    /// Attachment offset R b_j, world axes, m.
    pub lever: Vector3<f64>,
    /// Unit vector from the attachment to the exit.
    pub unit: Vector3<f64>,
    /// Length |f_j - a_j|, m.
    pub length: f64,
    /// Rest length s_j, m.
    pub rest: f64,
    /// Stretch e_j = length - s_j, m.
    pub stretch: f64,
    /// Stiffness k_j = EA / s_j, N/m.
    pub stiffness: f64,
    /// Tension T_j, N.
    pub tension: f64,
}

impl CableSet {
    /// The cables of `robot` with its [`Robot::cable_elasticity`].
    pub fn new(robot: &Robot) -> Self {
        let e = robot.cable_elasticity();
        let (exit, attach) = robot.cable_anchors();
        CableSet {
            exit,
            attach,
            home_length: std::array::from_fn(|j| robot.home_lengths()[j / 2]),
            ea: e.ea.values(),
            ca: e.ca.values(),
            radius: robot.drum_radius(),
        }
    }

    /// The error of a rest length `rest` of cable `j` that is not positive.
    #[cold]
    fn wound_past_exit(j: usize, rest: f64) -> Error {
        Error::invalid(
            format!("rest length of cable {j} (pair {} {})", j / 2, side(j)),
            rest,
            "must be > 0: the drum has wound the cable past its frame exit",
        )
    }

    /// The net force and moment about the EE centre (world axes) of the
    /// eight cables, and their tensions, at the state of
    /// [`CableSet::cable`] (drum angles and rates of the four pairs): the
    /// sums over [`CableSet::cable`] of `T u` and `lever x T u`, computed
    /// for the eight cables at once (a loop the compiler vectorises), with
    /// one division for `1 / length` and one for `1 / rest` per cable.
    /// Errors as [`CableSet::cable`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn wrench(
        &self,
        p: &Vector3<f64>,
        r: &Matrix3<f64>,
        v: &Vector3<f64>,
        omega: &Vector3<f64>,
        alpha: &PairVector,
        alpha_d: &PairVector,
    ) -> Result<(Vector3<f64>, Vector3<f64>, [f64; CABLES])> {
        let rest: [f64; CABLES] =
            std::array::from_fn(|j| self.home_length[j] + self.radius[j / 2] * alpha[j / 2]);
        if let Some(j) = rest.iter().position(|&s| s <= 0.0) {
            return Err(Self::wound_past_exit(j, rest[j]));
        }
        let mut tension_of = [0.0; CABLES];
        let mut f = [[0.0; CABLES]; 3];
        let mut m = [[0.0; CABLES]; 3];
        for j in 0..CABLES {
            let lever = r * self.attach[j];
            let l = self.exit[j] - p - lever;
            let length = l.norm();
            let inv_length = 1.0 / length;
            let w = v + omega.cross(&lever);
            let length_d = -l.dot(&w) * inv_length;
            let inv_rest = 1.0 / rest[j];
            let rad_d = self.radius[j / 2] * alpha_d[j / 2];
            let t = tension(
                self.ea[j] * inv_rest,
                self.ca[j] * inv_rest,
                length - rest[j],
                length_d - rad_d,
            );
            let fj = l * (t * inv_length);
            let mj = lever.cross(&fj);
            tension_of[j] = t;
            for a in 0..3 {
                f[a][j] = fj[a];
                m[a][j] = mj[a];
            }
        }
        let sum = |x: &[f64; CABLES]| x.iter().fold(0.0, |s, v| s + v);
        Ok((
            Vector3::new(sum(&f[0]), sum(&f[1]), sum(&f[2])),
            Vector3::new(sum(&m[0]), sum(&m[1]), sum(&m[2])),
            tension_of,
        ))
    }

    /// Cable `j` at position `p`, rotation `r`, velocity `v`, angular
    /// velocity `omega` (world), drum angle `alpha` and rate `alpha_d` of its
    /// pair. Errors when the rest length is not positive (the drum has wound
    /// the cable past its exit).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn cable(
        &self,
        j: usize,
        p: &Vector3<f64>,
        r: &Matrix3<f64>,
        v: &Vector3<f64>,
        omega: &Vector3<f64>,
        alpha: f64,
        alpha_d: f64,
    ) -> Result<CableState> {
        let rad = self.radius[j / 2];
        let rest = self.home_length[j] + rad * alpha;
        if rest <= 0.0 {
            return Err(Self::wound_past_exit(j, rest));
        }
        let lever = r * self.attach[j];
        let l = self.exit[j] - p - lever;
        let length = l.norm();
        let unit = l / length;
        let length_d = -unit.dot(&(v + omega.cross(&lever)));
        let inv_rest = 1.0 / rest;
        let k = self.ea[j] * inv_rest;
        let stretch = length - rest;
        let t = tension(k, self.ca[j] * inv_rest, stretch, length_d - rad * alpha_d);
        Ok(CableState {
            lever,
            unit,
            length,
            rest,
            stretch,
            stiffness: k,
            tension: t,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    #[test]
    fn tension_is_continuous_and_never_pushes() {
        let (k, c) = (1e4, 3.0);
        for ed in [-10.0, -0.1, 0.0, 0.1, 10.0] {
            assert_eq!(tension(k, c, 0.0, ed), 0.0);
            let small = tension(k, c, 1e-12, ed);
            assert!((0.0..=2.0 * k * 1e-12 + 1e-300).contains(&small), "{small}");
            for e in [1e-6, 1e-3] {
                let t = tension(k, c, e, ed);
                assert!(t >= 0.0 && t <= 2.0 * k * e);
            }
        }
        assert_eq!(tension(k, c, 1e-3, 1.0), k * 1e-3 + c);
    }

    #[test]
    fn home_cables_are_unstretched_at_zero_drum_angles() {
        let robot = Robot::paper();
        let set = CableSet::new(&robot);
        let home = robot.home();
        let z = Vector3::zeros();
        for j in 0..8 {
            let c = set
                .cable(j, &home.xyz(), &Matrix3::identity(), &z, &z, 0.0, 0.0)
                .unwrap();
            assert!(c.stretch.abs() < 1e-12, "{j}: {c:?}");
            assert_eq!(c.tension, 0.0);
        }
    }

    #[test]
    fn wrench_is_the_sum_over_the_cables() {
        let robot = Robot::paper();
        let set = CableSet::new(&robot);
        let r = crate::elastic::body::exp_rotation(&Vector3::new(0.03, -0.02, 0.4));
        let p = Vector3::new(0.55, 0.62, 0.58);
        let v = Vector3::new(0.2, -0.1, 0.3);
        let omega = Vector3::new(0.5, -0.4, 0.9);
        let alpha_d = Vector4::new(1.0, -2.0, 0.5, 3.0);
        // Drum angles that stretch some cables and leave others slack.
        let base = robot.motor_angles(&Vector4::new(p.x, p.y, p.z, 0.4));
        for da in [0.0, -0.02, 0.02] {
            let alpha = base + Vector4::new(da, -da, 0.5 * da, -0.01);
            let (f, m, t) = set.wrench(&p, &r, &v, &omega, &alpha, &alpha_d).unwrap();
            let (mut f1, mut m1) = (Vector3::zeros(), Vector3::zeros());
            for (j, &tj) in t.iter().enumerate() {
                let i = j / 2;
                let c = set
                    .cable(j, &p, &r, &v, &omega, alpha[i], alpha_d[i])
                    .unwrap();
                assert!(
                    (tj - c.tension).abs() <= 1e-12 * c.tension.abs().max(1.0),
                    "{j}"
                );
                f1 += c.unit * c.tension;
                m1 += c.lever.cross(&(c.unit * c.tension));
            }
            assert!((f - f1).amax() <= 1e-12 * f1.amax().max(1.0), "{f} {f1}");
            assert!((m - m1).amax() <= 1e-12 * m1.amax().max(1.0), "{m} {m1}");
            assert!(t.iter().any(|&x| x > 0.0), "{t:?}");
            assert!(t.contains(&0.0) || da == 0.0, "{t:?}");
        }
        // A cable wound past its exit is refused, naming it.
        let alpha = Vector4::new(-1e3, 0.0, 0.0, 0.0);
        let e = set
            .wrench(&p, &r, &v, &omega, &alpha, &alpha_d)
            .unwrap_err();
        assert!(e.to_string().contains("cable 0 (pair 0 upper)"), "{e}");
    }
}
