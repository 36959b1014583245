//! The time law `sigma(tau)` of a segment.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The time law `sigma(tau)` that maps normalised time `tau = t / T` to the
/// normalised path variable `s / S`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum TimeLaw {
    /// The paper's cubic Bezier with control values `(0, 0, 1, 1)`:
    /// `sigma = 3 tau^2 - 2 tau^3`. Starts and ends at rest
    /// (`sigma' = 0`), never moves backward, peak speed `1.5 S / T` at mid
    /// time; `sigma'' = 6 - 12 tau` is `+-6` at the ends, so the
    /// acceleration jumps at segment boundaries (the reference is C2 inside
    /// a segment, C1 across segments).
    #[default]
    Cubic,
    /// Quintic `sigma = 10 tau^3 - 15 tau^4 + 6 tau^5`: zero velocity and
    /// acceleration at both ends (C2 across segments), peak speed
    /// `1.875 S / T`.
    Quintic,
}

impl TimeLaw {
    /// `(sigma, dsigma/dtau, d2sigma/dtau2)` at `tau` in `[0, 1]`.
    #[inline]
    pub fn eval(self, tau: f64) -> [f64; 3] {
        match self {
            TimeLaw::Cubic => [
                tau * tau * (3.0 - 2.0 * tau),
                6.0 * tau * (1.0 - tau),
                6.0 - 12.0 * tau,
            ],
            TimeLaw::Quintic => quintic_step(tau),
        }
    }
}

/// `h(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5` and its first two derivatives:
/// 0 and 1 at the ends with zero first and second derivatives there.
#[inline]
pub(crate) fn quintic_step(tau: f64) -> [f64; 3] {
    let t2 = tau * tau;
    [
        t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
        30.0 * t2 * (1.0 - tau) * (1.0 - tau),
        60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)),
    ]
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_laws_match_their_definitions() {
        // Cubic: the Bezier with control values (0, 0, 1, 1) by de Casteljau.
        let bezier = |t: f64| {
            let lerp = |p: f64, q: f64| p + t * (q - p);
            let c = [0.0, 0.0, 1.0, 1.0];
            let l1 = [lerp(c[0], c[1]), lerp(c[1], c[2]), lerp(c[2], c[3])];
            let l2 = [lerp(l1[0], l1[1]), lerp(l1[1], l1[2])];
            lerp(l2[0], l2[1])
        };
        let h = 1e-6;
        for law in [TimeLaw::Cubic, TimeLaw::Quintic] {
            for i in 0..=100 {
                let t = i as f64 / 100.0;
                let [s, sd, sdd] = law.eval(t);
                if law == TimeLaw::Cubic {
                    assert!((s - bezier(t)).abs() < 1e-15);
                }
                let fd = (law.eval(t + h)[0] - law.eval(t - h)[0]) / (2.0 * h);
                let fdd = (law.eval(t + h)[1] - law.eval(t - h)[1]) / (2.0 * h);
                assert!((fd - sd).abs() < 1e-8 && (fdd - sdd).abs() < 1e-7);
                assert!(sd >= 0.0);
            }
            assert_eq!(law.eval(0.0)[..2], [0.0, 0.0]);
            assert_eq!(law.eval(1.0)[..2], [1.0, 0.0]);
        }
        assert_eq!(TimeLaw::Quintic.eval(0.0)[2], 0.0);
        assert_eq!(TimeLaw::Quintic.eval(1.0)[2], 0.0);
        assert_eq!(TimeLaw::Cubic.eval(0.0)[2], 6.0);
    }
}
