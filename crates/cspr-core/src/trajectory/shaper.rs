//! Input shapers of the time law `s(t)`: ZV, ZVD and EI.
//!
//! A shaper is a short train of impulses `(A_j, t_j)` with `sum A_j = 1`;
//! the shaped law is the convolution `s_sh(t) = sum_j A_j s(t - t_j)`. It
//! shapes the path variable, not the four axes separately, so the pose
//! `Q(s_sh(t))` stays on the path: each `s(t - t_j)` lies in `[0, S]` and
//! the weights are positive and sum to one, so `s_sh` does too, and it is
//! non-decreasing where `s` is. The shaped law is rest to rest over the
//! unshaped duration plus the shaper's length (its last impulse time).
//!
//! The impulses are those of an undamped oscillator at the design
//! frequency `f` (period `P = 1 / f`; the cables' damping is small):
//! - ZV: `(1/2, 1/2)` at `(0, P/2)`;
//! - ZVD: `(1/4, 1/2, 1/4)` at `(0, P/2, P)`;
//! - EI with a tolerated vibration `V` ([`EI_TOLERANCE`]):
//!   `((1+V)/4, (1-V)/2, (1+V)/4)` at `(0, P/2, P)`.
//!
//! ZV and ZVD leave no residual vibration at `f` (ZVD also a zero slope
//! there, robust to a frequency error); EI leaves `V` at `f` and stays
//! below `V` over a wider band around it.
//!
//! **Design frequency** ([`Robot::drum_visible_frequency`], [`path_frequency`]): the lowest
//! drum-visible natural frequency along the segment. A mode is
//! drum-visible when its coupling to the drums (the norm of the drum
//! forces `K_de phi` that its mass-normalised shape `phi` produces) is at
//! least [`DRUM_VISIBLE`] of the best-coupled mode's: a mode the drums can
//! neither see nor move (the slack-cable pendulum) is left out.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::dynamics::Payload;
use crate::error::{check_positive, Result};
use crate::model::robot::Robot;

use super::Path;

/// The tolerated residual vibration of the EI shaper at its design
/// frequency (5 %).
pub const EI_TOLERANCE: f64 = 0.05;

/// A mode is drum-visible when its coupling to the drums is at least this
/// fraction of the best-coupled mode's (1 %).
pub const DRUM_VISIBLE: f64 = 0.01;

/// Poses along a segment's path (equally spaced in `s`, ends included) at
/// which the natural frequencies are computed for the shaper.
pub const SHAPER_POSES: usize = 5;

/// Most impulses of a shaper.
pub const MAX_IMPULSES: usize = 3;

/// The input shaper of the time law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ShaperKind {
    /// No shaping.
    #[default]
    None,
    /// Zero vibration: two impulses over half a period.
    Zv,
    /// Zero vibration and derivative: three impulses over one period.
    Zvd,
    /// Extra insensitive (5 % tolerated): three impulses over one period.
    Ei,
}

/// A train of at most [`MAX_IMPULSES`] impulses: amplitudes (sum 1) and
/// times (s, the first 0, ascending).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaper {
    /// Which shaper.
    pub kind: ShaperKind,
    /// Design frequency, Hz (0 for [`ShaperKind::None`]).
    pub frequency: f64,
    amplitudes: [f64; MAX_IMPULSES],
    times: [f64; MAX_IMPULSES],
    n: usize,
}

impl Default for Shaper {
    fn default() -> Self {
        Shaper::NONE
    }
}

impl Shaper {
    /// No shaping: one unit impulse at 0.
    pub const NONE: Shaper = Shaper {
        kind: ShaperKind::None,
        frequency: 0.0,
        amplitudes: [1.0, 0.0, 0.0],
        times: [0.0; MAX_IMPULSES],
        n: 1,
    };

    /// The shaper `kind` designed for `frequency` (Hz, finite and > 0;
    /// not used for [`ShaperKind::None`]).
    pub fn new(kind: ShaperKind, frequency: f64) -> Result<Shaper> {
        if kind == ShaperKind::None {
            return Ok(Shaper::NONE);
        }
        let half = 0.5 / check_positive("shaper frequency", frequency)?;
        let v = EI_TOLERANCE;
        let (amplitudes, times, n) = match kind {
            ShaperKind::None => unreachable!("returned above"),
            ShaperKind::Zv => ([0.5, 0.5, 0.0], [0.0, half, 0.0], 2),
            ShaperKind::Zvd => ([0.25, 0.5, 0.25], [0.0, half, 2.0 * half], 3),
            ShaperKind::Ei => (
                [(1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0],
                [0.0, half, 2.0 * half],
                3,
            ),
        };
        Ok(Shaper {
            kind,
            frequency,
            amplitudes,
            times,
            n,
        })
    }

    /// The impulses `(A_j, t_j)`.
    pub fn impulses(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.amplitudes[..self.n]
            .iter()
            .copied()
            .zip(self.times[..self.n].iter().copied())
    }

    /// The shaper's length (its last impulse time), s: what it adds to the
    /// duration.
    pub fn length(&self) -> f64 {
        self.times[self.n - 1]
    }

    /// `sum_j A_j f(t - t_j)` of the three components `(s, s', s'')`.
    #[inline]
    pub fn apply(&self, t: f64, f: impl Fn(f64) -> [f64; 3]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (a, tj) in self.impulses() {
            let v = f(t - tj);
            for (o, x) in out.iter_mut().zip(v) {
                *o += a * x;
            }
        }
        out
    }

    /// The residual vibration of an undamped oscillator at `frequency`
    /// (Hz) after a shaped step, relative to the unshaped step:
    /// `|sum_j A_j exp(i w t_j)|`.
    pub fn residual(&self, frequency: f64) -> f64 {
        let w = std::f64::consts::TAU * frequency;
        let (c, s) = self.impulses().fold((0.0, 0.0), |(c, s), (a, t)| {
            (c + a * (w * t).cos(), s + a * (w * t).sin())
        });
        c.hypot(s)
    }
}

impl Robot {
    /// The lowest drum-visible natural frequency (Hz) of the end-effector
    /// at the elastic equilibrium of `q` with `payload`: the lowest of the
    /// six modes of [`Robot::natural_frequencies`] whose drum coupling is
    /// at least [`DRUM_VISIBLE`] of the best-coupled mode's (module docs).
    pub fn drum_visible_frequency(
        &self,
        q: &crate::model::sizes::PoseVector,
        payload: Payload,
    ) -> Result<f64> {
        let (f, coupling) = crate::elastic::modes::mode_coupling(self, q, payload)?;
        let best = coupling.max();
        Ok((0..6)
            .filter(|&i| coupling[i] >= DRUM_VISIBLE * best)
            .map(|i| f[i])
            .fold(f64::INFINITY, f64::min))
    }
}

/// The lowest drum-visible natural frequency along `path` with `payload`,
/// Hz: the minimum over [`SHAPER_POSES`] poses equally spaced in `s`.
pub fn path_frequency(robot: &Robot, path: &Path, payload: Payload) -> Result<f64> {
    let mut low = f64::INFINITY;
    for i in 0..SHAPER_POSES {
        let s = path.length() * i as f64 / (SHAPER_POSES - 1) as f64;
        low = low.min(robot.drum_visible_frequency(&path.eval(s).q, payload)?);
    }
    Ok(low)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::testing::*;

    fn all() -> [ShaperKind; 3] {
        [ShaperKind::Zv, ShaperKind::Zvd, ShaperKind::Ei]
    }

    #[test]
    fn impulses_sum_to_one_and_cancel_the_design_frequency() {
        for kind in all() {
            let sh = Shaper::new(kind, 17.0).unwrap();
            let sum: f64 = sh.impulses().map(|(a, _)| a).sum();
            assert!((sum - 1.0).abs() < 1e-15, "{kind:?} {sum}");
            assert!(sh.impulses().all(|(a, _)| a > 0.0));
            let r = sh.residual(17.0);
            match kind {
                ShaperKind::Ei => assert!(r <= EI_TOLERANCE + 1e-12, "{r}"),
                _ => assert!(r < 1e-12, "{kind:?} {r}"),
            }
        }
        // ZVD and EI over one period (59 ms at 17 Hz), ZV over half.
        let zvd = Shaper::new(ShaperKind::Zvd, 17.0).unwrap();
        assert!((zvd.length() - 0.0588).abs() < 1e-4, "{}", zvd.length());
        assert!((Shaper::new(ShaperKind::Zv, 17.0).unwrap().length() - 0.0294).abs() < 1e-4);
        // ZVD is robust: at +-10 % of the design frequency it leaves less than ZV.
        let zv = Shaper::new(ShaperKind::Zv, 17.0).unwrap();
        for f in [15.3, 18.7] {
            assert!(zvd.residual(f) < zv.residual(f), "{f}");
        }
        assert_eq!(Shaper::new(ShaperKind::None, 17.0).unwrap().length(), 0.0);
        assert!(Shaper::new(ShaperKind::Zv, 0.0).is_err());
        assert!(Shaper::new(ShaperKind::Zv, f64::NAN).is_err());
    }

    /// Residual amplitude of `x'' = w^2 (u(t) - x)` from rest after the
    /// input `u` has settled at `t_end`, by RK4 at step `h`, relative to
    /// the step height `big_u`.
    fn residual_by_integration(u: impl Fn(f64) -> f64, f: f64, t_end: f64, big_u: f64) -> f64 {
        let w = std::f64::consts::TAU * f;
        let h = 1e-5;
        let d = |t: f64, x: [f64; 2]| [x[1], w * w * (u(t) - x[0])];
        let mut x = [0.0, 0.0];
        let mut t = 0.0;
        while t < t_end {
            let k1 = d(t, x);
            let k2 = d(
                t + h / 2.0,
                [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]],
            );
            let k3 = d(
                t + h / 2.0,
                [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]],
            );
            let k4 = d(t + h, [x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
        }
        // Amplitude of the free oscillation about big_u.
        ((x[0] - big_u).powi(2) + (x[1] / w).powi(2)).sqrt() / big_u
    }

    #[test]
    fn a_shaped_step_leaves_no_residual_vibration() {
        let f = 17.0;
        let step = |t: f64| if t >= 0.0 { 1.0 } else { 0.0 };
        let unshaped = residual_by_integration(step, f, 0.2, 1.0);
        assert!((unshaped - 1.0).abs() < 1e-6, "{unshaped}");
        for kind in all() {
            let sh = Shaper::new(kind, f).unwrap();
            let u = |t: f64| sh.apply(t, |t| [step(t), 0.0, 0.0])[0];
            let r = residual_by_integration(u, f, 0.2, 1.0);
            eprintln!("{kind:?}: residual of the shaped step {r:.3e}");
            // Round-off of the integration (the step lands between steps).
            let tol = 2.0 * std::f64::consts::TAU * f * 1e-5;
            match kind {
                ShaperKind::Ei => assert!(r <= EI_TOLERANCE + tol, "{r}"),
                _ => assert!(r < tol, "{kind:?} {r}"),
            }
        }
    }

    #[test]
    fn shaping_keeps_the_path_and_grows_the_duration_by_the_shaper() {
        let robot = Robot::paper();
        let (a, b) = (v(0.5, 0.55, 0.5, 0.0), v(0.7, 0.65, 0.55, 0.0));
        let o = PlannerOptions {
            rule: DurationRule::Level,
            tension_min: 0.2,
            ..opts()
        };
        let plain = Segment::plan(&robot, &a, &b, Payload::point(0.1), &o).unwrap();
        let f = path_frequency(&robot, &plain.path, Payload::point(0.1)).unwrap();
        eprintln!("lowest drum-visible frequency along the move: {f:.3} Hz");
        assert!(f > 10.0 && f < 30.0, "{f}");
        for kind in all() {
            let shaped = Segment::plan(
                &robot,
                &a,
                &b,
                Payload::point(0.1),
                &PlannerOptions { shaper: kind, ..o },
            )
            .unwrap();
            let sh = shaped.profile().unwrap().shaper();
            assert_eq!(sh.kind, kind);
            assert!((sh.frequency - f).abs() < 1e-12);
            assert!(
                (shaped.duration() - plain.duration() - sh.length()).abs() < 1e-12,
                "{} {} {}",
                shaped.duration(),
                plain.duration(),
                sh.length()
            );
            // On the path: s in [0, S], non-decreasing, each pose a path pose;
            // and s_sh is the weighted sum of the unshaped law.
            let prof = shaped.profile().unwrap();
            let base = plain.profile().unwrap();
            let mut last = 0.0;
            for i in 0..=2000 {
                let t = shaped.duration() * i as f64 / 2000.0;
                let [s, sd, sdd] = prof.eval(t);
                assert!((0.0..=plain.length() + 1e-12).contains(&s));
                assert!(s >= last - 1e-12 && sd >= -1e-12);
                last = s;
                let want = sh.apply(t, |t| base.eval(t));
                assert!((s - want[0]).abs() < 1e-12 && (sd - want[1]).abs() < 1e-12);
                assert!((sdd - want[2]).abs() < 1e-9);
                let q = shaped.sample(t).q;
                assert!((q - plain.path_at(s).q).amax() < 1e-12);
            }
            let end = shaped.sample(shaped.duration());
            assert!((end.q - b).amax() < 1e-12 && end.qd.amax() < 1e-9);
        }
    }
}
