//! One planned segment: a path, a time law, a duration and a payload.

use std::sync::Arc;

use crate::control::CascadePd;
use crate::dynamics::Payload;
use crate::error::{check_positive, Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, DOF};
use crate::reference::RefSample;

use super::optimal::{optimal_profile, OptimalBounds, Profile};
use super::shaper::{path_frequency, Shaper, ShaperKind};
use super::taut::TautChoice;
use super::verify::LevelChoice;
use super::{DurationRule, Path, PlannerOptions, TimeLaw};

/// One planned pick-and-place segment: a path, a time law and a duration.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub(super) path: Path,
    pub(super) law: TimeLaw,
    pub(super) duration: f64,
    pub(super) payload: Payload,
    pub(super) samples: usize,
    /// The time law of rules `optimal`, `taut` and `level` (then `law` is unused).
    pub(super) profile: Option<Arc<Profile>>,
    /// The rule that chose the duration.
    pub(super) rule: DurationRule,
    /// What rule `taut` chose and verified.
    pub(super) taut: Option<TautChoice>,
    /// What the closed-loop verification of rule `level` chose.
    pub(super) level: Option<LevelChoice>,
}

impl Segment {
    /// Plans the segment from `a` to `b` carrying `payload`: the path, then
    /// the shortest duration on the grid `opts.grid` allowed by `opts.rule`.
    ///
    /// The search: the duration `n * grid` is checked at `opts.samples + 1`
    /// equally spaced times. The sampled Z acceleration scales as `1 / T^2`
    /// and each sampled tension as `T_static + T_dyn / T^2`, so with the same
    /// sample fractions the check is monotone in `T` and the result is the
    /// shortest passing duration on the grid. Rule `az` starts from the grid
    /// point at or above the closed-form bound `sqrt(g_min / az_min)` (`g_min`
    /// the sampled minimum at `T = 1 s`) and steps until `n` passes and
    /// `n - 1` fails; rule `tension` doubles `n` from 1 until a candidate
    /// passes, then bisects between the last failing and the first passing `n`.
    ///
    /// ```
    /// use cspr_core::model::PoseVector;
    /// use cspr_core::{Robot, trajectory::{PlannerOptions, Segment}};
    /// let robot = Robot::paper();
    /// let a = PoseVector::new(0.2, 0.23, 0.3, (-7f64).to_radians());
    /// let b = PoseVector::new(0.7, 0.72, 0.42, 10f64.to_radians());
    /// let seg = Segment::plan(&robot, &a, &b, 0.0.into(), &PlannerOptions::default()).unwrap();
    /// assert!((seg.sample(seg.duration()).q - b).amax() < 1e-12);
    /// ```
    pub fn plan(
        robot: &Robot,
        a: &PoseVector,
        b: &PoseVector,
        payload: Payload,
        opts: &PlannerOptions,
    ) -> Result<Segment> {
        Segment::plan_with(robot, a, b, payload, opts, None)
    }

    /// [`Segment::plan`] with the controller that rule `taut` verifies in
    /// closed loop (default: [`CascadePd::new`] of the default
    /// [`crate::ControllerConfig`] on `robot`). The other rules ignore it.
    pub fn plan_with(
        robot: &Robot,
        a: &PoseVector,
        b: &PoseVector,
        payload: Payload,
        opts: &PlannerOptions,
        controller: Option<&CascadePd>,
    ) -> Result<Segment> {
        robot.check_pose("a", a)?;
        robot.check_pose("b", b)?;
        payload.validate()?;
        let path = Path::new(a, b, opts)?;
        path.check_inside(robot, opts.samples)?;
        let mut seg = Segment {
            path,
            law: opts.time_law,
            duration: opts.max_duration,
            payload,
            samples: opts.samples,
            profile: None,
            rule: opts.rule,
            taut: None,
            level: None,
        };
        match opts.rule {
            DurationRule::Optimal => {
                let floor = |_: usize, _: &PairVector| PairVector::repeat(opts.tension_min);
                let prof = optimal_profile(
                    robot,
                    &seg.path,
                    payload,
                    opts.samples,
                    &OptimalBounds::of(opts, &floor),
                )?;
                let prof = seg.shape(robot, prof, opts)?;
                return seg.with_profile(prof, opts);
            }
            DurationRule::Level => {
                let floor = |_: usize, _: &PairVector| PairVector::repeat(opts.tension_min);
                let bounds = OptimalBounds {
                    cables: Some(opts.tension_min),
                    ..OptimalBounds::of(opts, &floor)
                };
                // Name the segment in the refusal.
                let prof = optimal_profile(robot, &seg.path, payload, opts.samples, &bounds)
                    .map_err(|e| {
                        e.explained(|reason| {
                            format!(
                                "rule `level` on the segment from {:?} to {:?} (payload {} kg): {reason}",
                                <[f64; DOF]>::from(*a),
                                <[f64; DOF]>::from(*b),
                                payload.mass
                            )
                        })
                    })?;
                let prof = seg.shape(robot, prof, opts)?;
                let seg = seg.with_profile(prof, opts)?;
                if opts.verify == super::Verify::None {
                    return Ok(seg);
                }
                let own;
                let c = match controller {
                    Some(c) => c,
                    None => {
                        own = CascadePd::new(robot, &crate::ControllerConfig::default())?;
                        &own
                    }
                };
                return super::verify::search(robot, &seg, Payload::NONE, opts, c, 0);
            }
            DurationRule::Taut => {
                let own;
                let c = match controller {
                    Some(c) => c,
                    None => {
                        own = CascadePd::new(robot, &crate::ControllerConfig::default())?;
                        &own
                    }
                };
                let (prof, choice) = super::taut::taut_profile(robot, &seg, opts, c)?;
                seg.taut = Some(choice);
                return seg.with_profile(prof, opts);
            }
            DurationRule::Az | DurationRule::Tension => {}
        }
        if opts.rule == DurationRule::Tension {
            seg.check_static_tension(robot, opts.tension_min)?;
        }
        let n_max = (opts.max_duration / opts.grid + 1e-9).floor() as u64;
        let g_min = {
            seg.duration = 1.0;
            seg.min_az().1
        };
        let mut passes = |n: u64| -> Result<bool> {
            // Each candidate samples the whole segment: ask for Ctrl-C once each.
            crate::interrupt::check("planning")?;
            seg.duration = n as f64 * opts.grid;
            Ok(match opts.rule {
                DurationRule::Tension => seg.min_tension(robot)?.2 >= opts.tension_min,
                _ => seg.min_az().1 >= opts.az_min,
            })
        };
        let too_long = || {
            Error::invalid(
                "planner.max_duration",
                opts.max_duration,
                format!(
                    "no duration up to it keeps the bound of rule `{}` on the segment from {:?} to {:?}",
                    match opts.rule {
                        DurationRule::Tension => format!("tension: T >= {} N", opts.tension_min),
                        _ => format!("az: az >= {} m/s^2", opts.az_min),
                    },
                    <[f64; DOF]>::from(*a),
                    <[f64; DOF]>::from(*b)
                ),
            )
        };
        let n = match opts.rule {
            // The sampled Z acceleration is g_i / T^2 with g_i its value at
            // T = 1 s, so the bound holds from T* = sqrt(min g / az_min) on.
            // The grid point at or above T* is the answer up to round-off;
            // stepping from it checks that and keeps the grid-shortest result.
            DurationRule::Az | DurationRule::Optimal | DurationRule::Taut | DurationRule::Level => {
                let guess = if g_min < 0.0 {
                    ((g_min / opts.az_min).sqrt() / opts.grid).ceil() as u64
                } else {
                    1
                };
                let mut n = guess.clamp(1, n_max.max(1));
                if passes(n)? {
                    while n > 1 && passes(n - 1)? {
                        n -= 1;
                    }
                } else {
                    loop {
                        if n >= n_max {
                            return Err(too_long());
                        }
                        n += 1;
                        if passes(n)? {
                            break;
                        }
                    }
                }
                n
            }
            // No closed form: double from 1, then bisect.
            DurationRule::Tension => {
                let (mut lo, mut hi) = (0, 1);
                while !passes(hi)? {
                    if hi >= n_max {
                        return Err(too_long());
                    }
                    lo = hi;
                    hi = (2 * hi).min(n_max);
                }
                while hi - lo > 1 {
                    let mid = lo + (hi - lo) / 2;
                    if passes(mid)? {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                hi
            }
        };
        seg.duration = n as f64 * opts.grid;
        Ok(seg)
    }

    /// `profile` shaped by `opts.shaper` at the lowest drum-visible
    /// natural frequency along this segment's path ([`super::shaper`]).
    fn shape(&self, robot: &Robot, profile: Profile, opts: &PlannerOptions) -> Result<Profile> {
        if opts.shaper == ShaperKind::None {
            return Ok(profile);
        }
        let f = path_frequency(robot, &self.path, self.payload)?;
        Ok(profile.shaped(Shaper::new(opts.shaper, f)?))
    }

    /// This segment timed by `profile`, refused beyond `opts.max_duration`.
    pub(super) fn with_profile(
        mut self,
        profile: Profile,
        opts: &PlannerOptions,
    ) -> Result<Segment> {
        if profile.duration() > opts.max_duration {
            return Err(Error::invalid(
                "planner.max_duration",
                opts.max_duration,
                format!(
                    "rule `{:?}` needs {:.3} s on the segment from {:?} to {:?}",
                    opts.rule,
                    profile.duration(),
                    <[f64; DOF]>::from(self.path.a),
                    <[f64; DOF]>::from(self.path.b)
                ),
            ));
        }
        self.duration = profile.duration();
        self.profile = Some(Arc::new(profile));
        Ok(self)
    }

    /// The rule that chose the duration.
    pub fn rule(&self) -> DurationRule {
        self.rule
    }

    /// The time law of rules `optimal`, `taut` and `level`.
    pub fn profile(&self) -> Option<&Profile> {
        self.profile.as_deref()
    }

    /// What rule `taut` chose: floor cap, smoothing window and the verified
    /// closed-loop minimum tension of the segment alone, from rest.
    pub fn taut_choice(&self) -> Option<&TautChoice> {
        self.taut.as_ref()
    }

    /// What the closed-loop verification of rule `level` chose: the plant,
    /// the slow-down factor and the segment's own closed-loop minimum.
    pub fn level_choice(&self) -> Option<&LevelChoice> {
        self.level.as_ref()
    }

    /// The geometric path at `s` (m, clamped to `[0, S]`): `(Q, dQ/ds, d2Q/ds2)`.
    pub fn path_at(&self, s: f64) -> super::PathPoint {
        self.path.eval(s)
    }

    /// Path length S, m.
    pub fn length(&self) -> f64 {
        self.path.length
    }

    /// A segment on `path` with a given duration (s), for callers that
    /// choose the time themselves. The feasibility report samples it at
    /// `samples + 1` times.
    pub fn with_duration(
        path: Path,
        law: TimeLaw,
        duration: f64,
        payload: Payload,
        samples: usize,
    ) -> Result<Segment> {
        check_positive("duration", duration)?;
        payload.validate()?;
        if samples < 2 {
            return Err(Error::invalid("samples", samples, "must be >= 2"));
        }
        Ok(Segment {
            path,
            law,
            duration,
            payload,
            samples,
            profile: None,
            rule: DurationRule::Az,
            taut: None,
            level: None,
        })
    }

    /// Duration T, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The time law.
    pub fn time_law(&self) -> TimeLaw {
        self.law
    }

    /// The payload carried along the segment.
    pub fn payload(&self) -> Payload {
        self.payload
    }

    /// Reference at time `t` (s) from the start of the segment, with
    /// analytic derivatives. Before 0 the start pose `a` is held at rest,
    /// after `T` the end pose `b`; on `[0, T]` the formula holds, so at
    /// `t = T` with the cubic law `qdd` is the limit from inside.
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        let rest = |q| RefSample {
            q,
            payload: self.payload,
            ..Default::default()
        };
        if t < 0.0 {
            return rest(self.path.a);
        }
        if t > self.duration {
            return rest(self.path.b);
        }
        let big_s = self.path.length;
        let [s, sd, sdd] = match &self.profile {
            Some(prof) => prof.eval(t),
            None => {
                let [sig, sig_d, sig_dd] = self.law.eval(t / self.duration);
                [
                    big_s * sig,
                    big_s * sig_d / self.duration,
                    big_s * sig_dd / (self.duration * self.duration),
                ]
            }
        };
        let p = self.path.eval(s);
        RefSample {
            q: p.q,
            qd: p.dq * sd,
            qdd: p.ddq * (sd * sd) + p.dq * sdd,
            payload: self.payload,
            segment: 0,
        }
    }

    /// The `samples + 1` check times `t_i = i T / samples`, s.
    fn check_times(&self) -> impl Iterator<Item = f64> + '_ {
        let n = self.samples;
        (0..=n).map(move |i| self.duration * (i as f64 / n as f64))
    }

    /// Lowest reference Z acceleration over the check times: `(t, az)`.
    pub fn min_az(&self) -> (f64, f64) {
        self.check_times()
            .map(|t| (t, self.sample(t).qdd.z))
            .fold((0.0, f64::INFINITY), |m, x| if x.1 < m.1 { x } else { m })
    }

    /// Lowest pair tension of the reference motion over the check times,
    /// by inverse dynamics with the payload: `(t, pair, tension)`.
    pub fn min_tension(&self, robot: &Robot) -> Result<(f64, usize, f64)> {
        let mut best = (0.0, 0, f64::INFINITY);
        for t in self.check_times() {
            let r = self.sample(t);
            let (_, tension) =
                robot.inverse_dynamics_with_tension(&r.q, &r.qd, &r.qdd, self.payload)?;
            let (i, v) = crate::dynamics::min_tension(&tension);
            if v < best.2 {
                best = (t, i, v);
            }
        }
        Ok(best)
    }

    /// Lowest [`Robot::level_margin`] of the reference poses at the check
    /// times, held at rest with the segment's payload: `(t, q, margin)`.
    pub fn min_level_margin(&self, robot: &Robot) -> Result<(f64, PoseVector, f64)> {
        let mut best = (0.0, self.path.a, f64::INFINITY);
        for t in self.check_times() {
            let q = self.sample(t).q;
            let m = robot.level_margin(&q, self.payload)?;
            if m < best.2 {
                best = (t, q, m);
            }
        }
        Ok(best)
    }

    /// Errors when the static tension somewhere on the path (the limit of a
    /// slow motion) is below `tension_min`: then no duration keeps it.
    fn check_static_tension(&self, robot: &Robot, tension_min: f64) -> Result<()> {
        let n = self.samples;
        for i in 0..=n {
            let q = self.path.eval(self.path.length * i as f64 / n as f64).q;
            let (_, tension) = robot.inverse_dynamics_with_tension(
                &q,
                &PoseVector::zeros(),
                &PoseVector::zeros(),
                self.payload,
            )?;
            let (pair, v) = crate::dynamics::min_tension(&tension);
            if v < tension_min {
                return Err(Error::invalid(
                    "planner.tension_min",
                    tension_min,
                    format!(
                        "the static tension of pair {} is {v:.4} N at path pose {:?} (payload {} kg): no duration keeps it",
                        pair + 1,
                        <[f64; DOF]>::from(q),
                        self.payload.mass
                    ),
                ));
            }
        }
        Ok(())
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::testing::*;
    use proptest::prelude::*;
    #[test]
    fn reference_derivatives_match_finite_differences() {
        for law in [TimeLaw::Cubic, TimeLaw::Quintic] {
            let seg = paper_segment(law);
            let h = 1e-6;
            for i in 1..400 {
                let t = seg.duration() * i as f64 / 400.0;
                let r = seg.sample(t);
                let (p, m) = (seg.sample(t + h), seg.sample(t - h));
                let fd = (p.q - m.q) / (2.0 * h);
                let fdd = (p.qd - m.qd) / (2.0 * h);
                assert!(
                    (fd - r.qd).amax() < 1e-8,
                    "{law:?} t = {t}: {:?}",
                    fd - r.qd
                );
                assert!(
                    (fdd - r.qdd).amax() < 1e-6,
                    "{law:?} t = {t}: {:?}",
                    fdd - r.qdd
                );
            }
        }
    }

    #[test]
    fn reference_is_c2_across_blend_junctions() {
        // At each corner time, q, q', q'' from both sides agree up to O(eps).
        for law in [TimeLaw::Cubic, TimeLaw::Quintic] {
            let seg = paper_segment(law);
            let path = seg.path();
            for c in path.corners().unwrap() {
                // Invert s(t) = c.s by bisection on the monotone time law.
                let (mut lo, mut hi) = (0.0, seg.duration());
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if path.length() * law.eval(mid / seg.duration())[0] < c.s {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let eps = 1e-9;
                let (l, r) = (seg.sample(lo - eps), seg.sample(hi + eps));
                assert!((l.q - r.q).amax() < 1e-8);
                assert!((l.qd - r.qd).amax() < 1e-7, "{:?}", l.qd - r.qd);
                assert!((l.qdd - r.qdd).amax() < 1e-6, "{:?}", l.qdd - r.qdd);
            }
        }
    }

    #[test]
    fn az_duration_is_the_shortest_on_the_grid() {
        for law in [TimeLaw::Cubic, TimeLaw::Quintic] {
            let seg = paper_segment(law);
            let o = opts();
            let (_, az) = seg.min_az();
            assert!(az >= o.az_min, "{az}");
            let shorter = Segment::with_duration(
                seg.path().clone(),
                law,
                seg.duration() - o.grid,
                seg.payload(),
                o.samples,
            )
            .unwrap();
            assert!(shorter.min_az().1 < o.az_min);
            // Independent of the search: az = g(tau) / T^2, so with g_min the
            // sampled minimum at T = 1 s, T* = sqrt(g_min / az_min).
            let unit =
                Segment::with_duration(seg.path().clone(), law, 1.0, seg.payload(), o.samples)
                    .unwrap();
            let t_star = (unit.min_az().1 / o.az_min).sqrt();
            let expected = (t_star / o.grid).ceil() * o.grid;
            assert!(
                (seg.duration() - expected).abs() < 1e-12,
                "{} vs {expected}",
                seg.duration()
            );
        }
    }

    #[test]
    fn tension_duration_keeps_the_minimum() {
        let robot = Robot::paper();
        let a = v(0.6, 0.6, 0.6, 0.0);
        let b = v(0.45, 0.5, 0.4, 0.1);
        let o = PlannerOptions {
            rule: DurationRule::Tension,
            tension_min: 1.0,
            ..opts()
        };
        let p = Payload::point(0.2);
        let seg = Segment::plan(&robot, &a, &b, p, &o).unwrap();
        let (_, _, tmin) = seg.min_tension(&robot).unwrap();
        assert!(tmin >= 1.0, "{tmin}");
        let shorter = Segment::with_duration(
            seg.path().clone(),
            o.time_law,
            seg.duration() - o.grid,
            p,
            o.samples,
        )
        .unwrap();
        assert!(shorter.min_tension(&robot).unwrap().2 < 1.0);
        // The sampled tensions are those of inverse dynamics along the reference.
        let r = seg.sample(0.37 * seg.duration());
        let (tau, t) = robot
            .inverse_dynamics_with_tension(&r.q, &r.qd, &r.qdd, p)
            .unwrap();
        let back = robot.cable_tensions(&r.q, &r.qd, &tau, p).unwrap();
        assert!((back - t).amax() < 1e-9);
        // A bound above the static tension somewhere cannot be met.
        let o_hi = PlannerOptions {
            tension_min: 4.0,
            ..o
        };
        assert!(matches!(
            Segment::plan(&robot, &a, &b, p, &o_hi),
            Err(Error::InvalidArgument { ref field, .. }) if field == "planner.tension_min"
        ));
    }

    #[test]
    fn degenerate_inputs_give_errors() {
        let robot = Robot::paper();
        let o = opts();
        let a = v(0.3, 0.3, 0.3, 0.0);
        // a = b in position, even with a yaw change.
        assert!(matches!(
            Segment::plan(&robot, &a, &v(0.3, 0.3, 0.3, 0.5), Payload::NONE, &o),
            Err(Error::InvalidArgument { ref field, .. }) if field == "b"
        ));
        // Non-finite numbers.
        assert!(matches!(
            Segment::plan(&robot, &v(f64::NAN, 0.3, 0.3, 0.0), &a, Payload::NONE, &o),
            Err(Error::NonFinite { ref field, .. }) if field == "a.x"
        ));
        assert!(matches!(
            Path::new(&a, &v(0.5, 0.5, f64::INFINITY, 0.0), &o),
            Err(Error::NonFinite { ref field, .. }) if field == "b[2]"
        ));
        // Outside the frame, at an end or at the top of the path.
        assert!(matches!(
            Segment::plan(&robot, &a, &v(1.3, 0.5, 0.3, 0.0), Payload::NONE, &o),
            Err(Error::OutsideFrame { ref field, .. }) if field == "b"
        ));
        assert!(matches!(
            Segment::plan(&robot, &v(0.3, 0.3, 1.1, 0.0), &v(0.6, 0.6, 1.1, 0.0), Payload::NONE, &o),
            Err(Error::OutsideFrame { ref field, .. }) if field.starts_with("path point")
        ));
        // Bad options and payloads.
        for (bad, name) in [
            (PlannerOptions { h0: -0.1, ..o }, "planner.h0"),
            (PlannerOptions { b1: 0.0, ..o }, "planner.b1"),
            (PlannerOptions { b2: f64::NAN, ..o }, "planner.b2"),
            (PlannerOptions { az_min: 1.0, ..o }, "planner.az_min"),
            (PlannerOptions { grid: 0.0, ..o }, "planner.grid"),
            (PlannerOptions { samples: 1, ..o }, "planner.samples"),
            (
                PlannerOptions {
                    max_duration: 1e-4,
                    ..o
                },
                "planner.max_duration",
            ),
        ] {
            let e =
                Segment::plan(&robot, &a, &v(0.6, 0.6, 0.3, 0.0), Payload::NONE, &bad).unwrap_err();
            assert!(e.to_string().contains(name), "{e}");
        }
        assert!(
            Segment::plan(&robot, &a, &v(0.6, 0.6, 0.3, 0.0), Payload::point(-1.0), &o).is_err()
        );
        // A duration bound that no time up to max_duration meets.
        let tight = PlannerOptions {
            max_duration: 0.5,
            ..o
        };
        assert!(matches!(
            Segment::plan(&robot, &a, &v(0.9, 0.9, 0.3, 0.0), Payload::NONE, &tight),
            Err(Error::InvalidArgument { ref field, .. }) if field == "planner.max_duration"
        ));
    }

    #[test]
    fn short_and_vertical_moves_are_documented_paths() {
        let robot = Robot::paper();
        let o = opts();
        // Shorter than b0 + b2: scaled blends, no straight piece, still C2.
        let a = v(0.5, 0.5, 0.3, 0.0);
        let b = v(0.55, 0.5, 0.3, 0.1);
        let seg = Segment::plan(&robot, &a, &b, Payload::NONE, &o).unwrap();
        assert!((seg.path().blend_scale() - 0.25).abs() < 1e-12);
        let c = seg.path().corners().unwrap();
        assert_eq!(c[1].plane, c[2].plane);
        assert!((seg.sample(seg.duration()).q - b).amax() < 1e-12);
        // Same horizontal position: a straight vertical line a -> b.
        let up = v(0.5, 0.5, 0.6, 0.2);
        let seg = Segment::plan(&robot, &a, &up, Payload::NONE, &o).unwrap();
        assert!(seg.path().corners().is_none());
        assert!((seg.path().length() - 0.3).abs() < 1e-15);
        for i in 0..=50 {
            let r = seg.sample(seg.duration() * i as f64 / 50.0);
            assert_eq!((r.q.x, r.q.y), (0.5, 0.5));
            assert!(r.qd.iter().chain(r.qdd.iter()).all(|x| x.is_finite()));
        }
        assert!(seg.min_az().1 >= o.az_min);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        #[test]
        fn random_az_durations_are_grid_shortest(
            xa in 0.2..1.0f64, ya in 0.2..1.0f64, za in 0.1..0.6f64,
            xb in 0.2..1.0f64, yb in 0.2..1.0f64, zb in 0.1..0.6f64,
            quintic in proptest::bool::ANY,
        ) {
            let (a, b) = (v(xa, ya, za, 0.1), v(xb, yb, zb, -0.1));
            prop_assume!((b - a).xyz().norm() > 1e-3);
            let law = if quintic { TimeLaw::Quintic } else { TimeLaw::Cubic };
            let o = PlannerOptions { time_law: law, samples: 400, ..opts() };
            let seg = Segment::plan(&Robot::paper(), &a, &b, Payload::NONE, &o).unwrap();
            prop_assert!(seg.min_az().1 >= o.az_min);
            let shorter = Segment::with_duration(
                seg.path().clone(), law, seg.duration() - o.grid, Payload::NONE, o.samples,
            ).unwrap();
            prop_assert!(shorter.min_az().1 < o.az_min);
        }
    }
}
