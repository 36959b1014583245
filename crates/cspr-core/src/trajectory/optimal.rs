//! Time-optimal time laws along a segment's path: reachability analysis
//! (TOPP-RA, Pham and Pham 2018) under pair-tension and drum-torque bounds.
//!
//! Along the path `Q(s)`, `Q' = Q_s s'` and `Q'' = Q_ss s'^2 + Q_s s''`, so
//! the reference pair tensions of EE inverse dynamics,
//! `T = A(Q)^-1 (M Q'' - w_g)`, are linear in `x = s'^2` and `u = s''`:
//! `T = a(s) u + b(s) x + c(s)` (`c` is the static tension). The drum
//! torques `tau = r T - J alpha'' - nu alpha'` add terms linear in `u` and
//! `x` (drum inertia, and `dA/ds` in `alpha''`) and one in `sqrt(x)`
//! (friction); the friction term is taken at the speed of the previous
//! pass ([`FRICTION_PASSES`] passes, the first without it).
//!
//! On the grid `s_i = i S / N` (`N = samples`), `x_{i+1} = x_i + 2 ds u_i`.
//! The backward pass computes the controllable sets `K_i = [lo_i, hi_i]`
//! from `K_N = {0}` (rest at the end); each is the projection on `x` of the
//! stage's constraints in `(u, x)`, computed exactly by eliminating `u`
//! (Fourier-Motzkin: with two variables this is a handful of pairs, no LP
//! solver needed). The forward pass from `x_0 = 0` takes the largest `u`
//! that keeps `x_{i+1}` in `K_{i+1}`. `u` is constant on each interval, so
//! `s(t)` is piecewise quadratic and the reference acceleration jumps
//! (bang-bang); the bounds hold at both ends of every interval, with that
//! interval's `u` (the "interpolation" discretisation of TOPP-RA), so the
//! switch of `u` at a grid point does not break them there.
//!
//! **Eight cables** ([`OptimalBounds::cables`], rule `level`). In the rigid
//! 6-DOF level motion along `Q(s)` the cables supply the wrench
//! `w = (m (a + g e_z); I_z delta'' e_z)` (payload in `m` and `I_z`), affine
//! in `(u, x)` through `Q'' = Q_s u + Q_ss x`, and the drums split it as
//! `T = S(Q) w` ([`Robot::level_split_map`]). So the eight cable tensions
//! are `a u + b x + c` too, computed once per grid point, and they take the
//! place of the four pair rows.

use nalgebra::SVector;

use crate::dynamics::Payload;
use crate::error::{Error, Result};
use crate::model::robot::{Robot, CABLES};
use crate::model::sizes::{PairVector, PoseVector, DOF, PAIRS};

use super::shaper::Shaper;
use super::Path;

/// Passes of the time-optimal search with drum torque bounds: the first
/// without the friction term, each later one with it at the previous
/// pass's speed.
pub const FRICTION_PASSES: usize = 3;

/// Relative slack allowed in the exact elimination, for round-off.
const EPS: f64 = 1e-12;

/// Entries of one sample of an unsmoothed time law: `s`, `s'`, `s''` and
/// `int_0^t s` (not a size of the robot).
const LAW_TERMS: usize = 4;

/// A time law `s(t)` on a grid of `s`: `x = s'^2` at the grid points and
/// `u = s''` constant on each interval, optionally smoothed by a moving
/// average of `s(t)` over a window.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    s: Vec<f64>,
    sd: Vec<f64>,
    u: Vec<f64>,
    t: Vec<f64>,
    /// `int_0^{t_k} s dt` at the grid points.
    integral: Vec<f64>,
    /// Smoothing window, s (0: none).
    window: f64,
    /// Uniform slow-down factor of the unsmoothed law (>= 1; 1: none).
    stretch: f64,
    /// Input shaper applied last ([`super::shaper`]).
    shaper: Shaper,
}

impl Profile {
    /// The profile of `x = s'^2` on the grid `s` (same length, `x >= 0`,
    /// `x_0 = x_N = 0`). Errors when an inner interval has zero speed at
    /// both ends (the motion would stop).
    fn new(s: Vec<f64>, x: &[f64]) -> Result<Profile> {
        let n = s.len() - 1;
        let sd: Vec<f64> = x.iter().map(|v| v.max(0.0).sqrt()).collect();
        let mut u = Vec::with_capacity(n);
        let mut t = Vec::with_capacity(n + 1);
        let mut integral = Vec::with_capacity(n + 1);
        t.push(0.0);
        integral.push(0.0);
        for k in 0..n {
            let ds = s[k + 1] - s[k];
            let v = sd[k] + sd[k + 1];
            if v <= 0.0 {
                return Err(Error::invalid(
                    "planner.rule",
                    "optimal",
                    format!("the time-optimal law stops at s = {:.6} m", s[k]),
                ));
            }
            let dt = 2.0 * ds / v;
            let uk = (sd[k + 1] - sd[k]) / dt;
            u.push(uk);
            integral.push(integral[k] + s[k] * dt + sd[k] * dt * dt / 2.0 + uk * dt.powi(3) / 6.0);
            t.push(t[k] + dt);
        }
        Ok(Profile {
            s,
            sd,
            u,
            t,
            integral,
            window: 0.0,
            stretch: 1.0,
            shaper: Shaper::NONE,
        })
    }

    /// The same law smoothed by a moving average of `s(t)` over `window`
    /// seconds (>= 0): `s_w(t) = (1/w) int_{t-w}^{t} s`. It is rest to rest
    /// over `duration + window`, with `s_w''` continuous for `w > 0`.
    pub fn smoothed(&self, window: f64) -> Profile {
        Profile {
            window: window.max(0.0),
            ..self.clone()
        }
    }

    /// The same law slowed down uniformly by `factor` (>= 1, clamped):
    /// `s_c(t) = s(t / c)`, before smoothing and shaping. Every reference
    /// tension `T_static + T_dyn` becomes `T_static + T_dyn / c^2`, so a
    /// bound that holds at rest and at `c = 1` holds for every `c >= 1`.
    pub fn stretched(&self, factor: f64) -> Profile {
        Profile {
            stretch: factor.max(1.0),
            ..self.clone()
        }
    }

    /// The same law convolved with the impulses of `shaper`
    /// ([`super::shaper`]): `s_sh(t) = sum_j A_j s(t - t_j)`, after
    /// stretching and smoothing; it lasts `shaper.length()` s longer.
    pub fn shaped(&self, shaper: Shaper) -> Profile {
        Profile {
            shaper,
            ..self.clone()
        }
    }

    /// The uniform slow-down factor (1: none).
    pub fn stretch(&self) -> f64 {
        self.stretch
    }

    /// The input shaper ([`Shaper::NONE`]: none).
    pub fn shaper(&self) -> &Shaper {
        &self.shaper
    }

    /// Duration of the unsmoothed, unstretched law, s.
    pub fn base_duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Duration, s: the unsmoothed one times the stretch, plus the window
    /// and the shaper's length.
    pub fn duration(&self) -> f64 {
        self.base_duration() * self.stretch + self.window + self.shaper.length()
    }

    /// The smoothing window, s.
    pub fn window(&self) -> f64 {
        self.window
    }

    /// Path length S, m.
    pub fn length(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// `(s, s', s'', int_0^t s)` of the unsmoothed law at `t` (rest outside `[0, T]`).
    #[inline]
    fn raw(&self, t: f64) -> [f64; LAW_TERMS] {
        let big_t = self.base_duration();
        if t <= 0.0 {
            return [0.0; LAW_TERMS];
        }
        if t >= big_t {
            let big_s = self.length();
            let i_end = self.integral[self.integral.len() - 1];
            return [big_s, 0.0, 0.0, i_end + big_s * (t - big_t)];
        }
        let k = (self.t.partition_point(|&tk| tk <= t).max(1) - 1).min(self.u.len() - 1);
        let tau = t - self.t[k];
        let (s0, v0, u) = (self.s[k], self.sd[k], self.u[k]);
        [
            s0 + v0 * tau + u * tau * tau / 2.0,
            v0 + u * tau,
            u,
            self.integral[k] + s0 * tau + v0 * tau * tau / 2.0 + u * tau.powi(3) / 6.0,
        ]
    }

    /// [`Profile::raw`] of the law slowed down by the stretch `c`:
    /// `(s(t/c), s'(t/c)/c, s''(t/c)/c^2, c int_0^{t/c} s)`.
    #[inline]
    fn slowed(&self, t: f64) -> [f64; LAW_TERMS] {
        let c = self.stretch;
        if c == 1.0 {
            return self.raw(t);
        }
        let [s, sd, sdd, i] = self.raw(t / c);
        [s, sd / c, sdd / (c * c), c * i]
    }

    /// `(s, s', s'')` at time `t` (s), clamped to rest outside the law.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 3] {
        if self.shaper.kind == super::shaper::ShaperKind::None {
            return self.smooth(t);
        }
        self.shaper.apply(t, |t| self.smooth(t))
    }

    /// `(s, s', s'')` of the stretched and smoothed law, before shaping.
    #[inline]
    fn smooth(&self, t: f64) -> [f64; 3] {
        let w = self.window;
        if w <= 0.0 {
            let [s, sd, sdd, _] = self.slowed(t);
            return [s, sd, sdd];
        }
        let (now, then) = (self.slowed(t), self.slowed(t - w));
        [
            ((now[3] - then[3]) / w).clamp(0.0, self.length()),
            (now[0] - then[0]) / w,
            (now[1] - then[1]) / w,
        ]
    }
}

/// Bounds of a time-optimal search.
#[derive(Clone, Copy)]
pub struct OptimalBounds<'a> {
    /// Lowest pair tension at each grid point, N: `floor(i, c)` with `c`
    /// the static tensions there.
    pub floor: &'a dyn Fn(usize, &PairVector) -> PairVector,
    /// Highest pair tension, N (may be infinite).
    pub tension_max: f64,
    /// Highest |drum torque|, N m (`None`: unbounded).
    pub torque_max: Option<f64>,
    /// `Some(floor)`: bound the eight cable tensions of the rigid level
    /// motion (the drum-given split) in `[floor, tension_max]`, N, instead
    /// of the pair tensions (then `floor` above is not used). Default
    /// `None`.
    pub cables: Option<f64>,
}

impl<'a> OptimalBounds<'a> {
    /// The bounds of `opts` (`tension_max`, `torque_max`) with `floor`.
    pub fn of(
        opts: &super::PlannerOptions,
        floor: &'a dyn Fn(usize, &PairVector) -> PairVector,
    ) -> Self {
        OptimalBounds {
            floor,
            tension_max: opts.tension_max.unwrap_or(f64::INFINITY),
            torque_max: opts.torque_max,
            cables: None,
        }
    }
}

impl std::fmt::Debug for OptimalBounds<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OptimalBounds")
            .field("tension_max", &self.tension_max)
            .field("torque_max", &self.torque_max)
            .field("cables", &self.cables)
            .finish_non_exhaustive()
    }
}

/// The linear coefficients of the tensions and torques at one grid point.
#[derive(Debug, Clone, Copy)]
struct Stage {
    q: PoseVector,
    /// Tension `a u + b x + c`.
    ta: PairVector,
    tb: PairVector,
    tc: PairVector,
    /// Torque `a u + b x + c + f sqrt(x)`.
    qa: PairVector,
    qb: PairVector,
    qc: PairVector,
    qf: PairVector,
    /// The eight cable tensions of the rigid level motion, `a u + b x + c`
    /// (only with [`OptimalBounds::cables`]).
    cable: Option<CableStage>,
}

/// The cable tensions `a u + b x + c` of the level motion at one grid point, N.
#[derive(Debug, Clone, Copy)]
struct CableStage {
    a: SVector<f64, CABLES>,
    b: SVector<f64, CABLES>,
    c: SVector<f64, CABLES>,
}

/// The cable tensions of the rigid level motion at the path point `p`
/// holding `payload`: `S(Q) w` with `w` affine in `(u, x)`.
fn cable_stage(robot: &Robot, p: &super::PathPoint, payload: Payload) -> Result<CableStage> {
    let s = robot.level_split_map(&p.q)?;
    let w = |acc: &PoseVector, g: f64| robot.level_wrench(payload, acc, g);
    Ok(CableStage {
        a: s * w(&p.dq, 0.0),
        b: s * w(&p.ddq, 0.0),
        c: s * w(&PoseVector::zeros(), robot.gravity()),
    })
}

fn stage(robot: &Robot, path: &Path, s: f64, payload: Payload, cables: bool) -> Result<Stage> {
    let p = path.eval(s);
    let z = PoseVector::zeros();
    let id = |qd: &PoseVector, qdd: &PoseVector| {
        robot.inverse_dynamics_with_tension(&p.q, qd, qdd, payload)
    };
    // Tension and torque are affine in Q'' at Q' = 0; the Q'-terms of the
    // torque (friction, linear; dA/dt, quadratic) come from +-Q_s.
    let (tau_c, t_c) = id(&z, &z)?;
    let (tau_a, t_a) = id(&z, &p.dq)?;
    let (tau_b, t_b) = id(&z, &p.ddq)?;
    let (tau_p, _) = id(&p.dq, &z)?;
    let (tau_m, _) = id(&(-p.dq), &z)?;
    let quad = (tau_p + tau_m) / 2.0 - tau_c;
    let cable = if cables {
        Some(cable_stage(robot, &p, payload)?)
    } else {
        None
    };
    Ok(Stage {
        q: p.q,
        ta: t_a - t_c,
        tb: t_b - t_c,
        tc: t_c,
        qa: tau_a - tau_c,
        qb: tau_b - tau_c + quad,
        qc: tau_c,
        qf: (tau_p - tau_m) / 2.0,
        cable,
    })
}

/// Most constraints at one grid point: eight cable floors and ceilings and
/// eight drum torque rows.
const POINT_ROWS: usize = 3 * CABLES;

/// Constraints `alpha u + beta x <= gamma` of one stage, at most
/// `2 POINT_ROWS` (at both ends of the interval).
struct Rows {
    n: usize,
    r: [[f64; 3]; 2 * POINT_ROWS],
}

impl Rows {
    fn push(&mut self, alpha: f64, beta: f64, gamma: f64) {
        self.r[self.n] = [alpha, beta, gamma];
        self.n += 1;
    }
    fn rows(&self) -> &[[f64; 3]] {
        &self.r[..self.n]
    }
}

impl Rows {
    fn new() -> Self {
        Rows {
            n: 0,
            r: [[0.0; 3]; 2 * POINT_ROWS],
        }
    }

    /// Adds the bounds of grid point `st` on `(u, x')` with `x' = x + 2 ds u`
    /// (`ds = 0`: the stage's own point; `ds > 0`: the end of its interval,
    /// reached with the same `u`).
    fn add(
        &mut self,
        st: &Stage,
        floor: &PairVector,
        b: &OptimalBounds<'_>,
        friction_speed: f64,
        ds: f64,
    ) {
        let mut push = |alpha: f64, beta: f64, gamma: f64| {
            self.push(alpha + 2.0 * ds * beta, beta, gamma);
        };
        if let (Some(c), Some(lo)) = (&st.cable, b.cables) {
            for j in 0..CABLES {
                push(-c.a[j], -c.b[j], c.c[j] - lo);
                if b.tension_max.is_finite() {
                    push(c.a[j], c.b[j], b.tension_max - c.c[j]);
                }
            }
        }
        for i in 0..PAIRS {
            // floor <= a u + b x + c <= max.
            if b.cables.is_none() {
                push(-st.ta[i], -st.tb[i], st.tc[i] - floor[i]);
                if b.tension_max.is_finite() {
                    push(st.ta[i], st.tb[i], b.tension_max - st.tc[i]);
                }
            }
            if let Some(m) = b.torque_max {
                let c = st.qc[i] + st.qf[i] * friction_speed;
                push(st.qa[i], st.qb[i], m - c);
                push(-st.qa[i], -st.qb[i], m + c);
            }
        }
    }
}

/// The interval of `u` allowed by `rows` at `x`: `(lo, hi)`.
fn u_range(rows: &[[f64; 3]], x: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for &[a, b, g] in rows {
        let rhs = g - b * x;
        if a > 0.0 {
            hi = hi.min(rhs / a);
        } else if a < 0.0 {
            lo = lo.max(rhs / a);
        }
    }
    (lo, hi)
}

/// The `x >= 0` for which some `u` satisfies `rows` and puts
/// `x + 2 ds u` in `[next_lo, next_hi]`: the exact projection on `x`
/// (Fourier-Motzkin elimination of `u`). `None` when empty.
fn controllable(rows: &[[f64; 3]], ds: f64, next: (f64, f64)) -> Option<(f64, f64)> {
    let mut all = [[0.0; 3]; 2 * POINT_ROWS + 2];
    let n = rows.len();
    all[..n].copy_from_slice(rows);
    // x + 2 ds u <= next_hi and -(x + 2 ds u) <= -next_lo.
    all[n] = [2.0 * ds, 1.0, next.1];
    all[n + 1] = [-2.0 * ds, -1.0, -next.0];
    let all = &all[..n + 2];
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    // e x <= f, where e and f are sums of products of size `mag`.
    let mut bound = |e: f64, f: f64, mag: f64| -> bool {
        if e.abs() <= EPS * mag {
            f >= -EPS * mag.max(f.abs())
        } else {
            if e > 0.0 {
                hi = hi.min(f / e);
            } else {
                lo = lo.max(f / e);
            }
            true
        }
    };
    for &[a, b, g] in all {
        if a == 0.0 && !bound(b, g, b.abs() + g.abs()) {
            return None;
        }
    }
    for &[ap, bp, gp] in all.iter().filter(|r| r[0] < 0.0) {
        for &[aq, bq, gq] in all.iter().filter(|r| r[0] > 0.0) {
            let mag = (aq * bp).abs() + (ap * bq).abs();
            if !bound(aq * bp - ap * bq, aq * gp - ap * gq, mag) {
                return None;
            }
        }
    }
    if lo <= hi + EPS * (1.0 + hi.abs()) {
        Some((lo, hi.max(lo)))
    } else {
        None
    }
}

/// The time-optimal law on `path` with `payload` on `samples` intervals
/// of `s`, under `bounds`.
///
/// Errors: [`Error::InvalidArgument`] naming `planner.tension_min` with the
/// path variable, pose and pair where no speed keeps the bounds (for
/// example a static tension below the floor).
pub fn optimal_profile(
    robot: &Robot,
    path: &Path,
    payload: Payload,
    samples: usize,
    bounds: &OptimalBounds<'_>,
) -> Result<Profile> {
    let n = samples;
    let big_s = path.length();
    let s: Vec<f64> = (0..=n).map(|i| big_s * (i as f64 / n as f64)).collect();
    let stages = s
        .iter()
        .enumerate()
        .map(|(k, &si)| {
            crate::interrupt::poll(k, "planning")?;
            stage(robot, path, si, payload, bounds.cables.is_some())
        })
        .collect::<Result<Vec<_>>>()?;
    let floors: Vec<PairVector> = stages
        .iter()
        .enumerate()
        .map(|(i, st)| (bounds.floor)(i, &st.tc))
        .collect();
    let passes = if bounds.torque_max.is_some() {
        FRICTION_PASSES
    } else {
        1
    };
    let mut speed = vec![0.0; n + 1];
    let mut profile = None;
    for _ in 0..passes {
        crate::interrupt::check("planning")?;
        let x = reachability(&s, &stages, &floors, bounds, &speed)?;
        speed = x.iter().map(|v| v.max(0.0).sqrt()).collect();
        profile = Some(Profile::new(s.clone(), &x)?);
    }
    Ok(profile.expect("at least one pass"))
}

/// Backward and forward passes: `x_i` at every grid point.
fn reachability(
    s: &[f64],
    stages: &[Stage],
    floors: &[PairVector],
    bounds: &OptimalBounds<'_>,
    speed: &[f64],
) -> Result<Vec<f64>> {
    let n = s.len() - 1;
    // Stage i bounds (u_i, x_i) at s_i and (u_i, x_{i+1}) at s_{i+1}: the
    // constant u of the interval keeps the bounds at both of its ends.
    let rows = |i: usize| {
        let mut r = Rows::new();
        r.add(&stages[i], &floors[i], bounds, speed[i], 0.0);
        if i < n {
            let ds = s[i + 1] - s[i];
            r.add(&stages[i + 1], &floors[i + 1], bounds, speed[i + 1], ds);
        }
        r
    };
    // The end: at rest, and the end pose must hold statically.
    let end = rows(n);
    if controllable(end.rows(), 0.0, (0.0, 0.0)).is_none() {
        return Err(infeasible(s[n], &stages[n], &floors[n], bounds));
    }
    let mut k = vec![(0.0, 0.0); n + 1];
    for i in (0..n).rev() {
        let r = rows(i);
        k[i] = controllable(r.rows(), s[i + 1] - s[i], k[i + 1])
            .ok_or_else(|| infeasible(s[i], &stages[i], &floors[i], bounds))?;
    }
    if k[0].0 > 0.0 {
        return Err(infeasible(s[0], &stages[0], &floors[0], bounds));
    }
    let mut x = vec![0.0; n + 1];
    for i in 0..n {
        let ds = s[i + 1] - s[i];
        let r = rows(i);
        let (_, hi) = u_range(r.rows(), x[i]);
        // The largest u whose next x stays controllable.
        let u = ((k[i + 1].1 - x[i]) / (2.0 * ds)).min(hi);
        x[i + 1] = (x[i] + 2.0 * ds * u).clamp(k[i + 1].0, k[i + 1].1).max(0.0);
    }
    x[n] = 0.0;
    Ok(x)
}

/// The error for a grid point where no speed keeps the bounds.
fn infeasible(s: f64, st: &Stage, floor: &PairVector, b: &OptimalBounds<'_>) -> Error {
    if let (Some(c), Some(lo)) = (&st.cable, b.cables) {
        // The cable with the lowest static margin.
        let (j, margin) = (0..CABLES)
            .map(|j| (j, (c.c[j] - lo).min(b.tension_max - c.c[j])))
            .fold((0, f64::INFINITY), |m, x| if x.1 < m.1 { x } else { m });
        let torque = b.torque_max.map_or(String::new(), |m| {
            format!(
                "; largest static drum torque {:.4} N m (torque_max {m} N m)",
                st.qc.amax()
            )
        });
        return Error::invalid(
            "planner.tension_min",
            lo,
            format!(
                "no time law keeps the 8 cable tensions of the level motion in [{lo}, {}] N at s = {s:.6} m, pose {:?}: cable {} (pair {} {}) has static level tension {:.4} N (margin {margin:.4} N){torque}",
                b.tension_max,
                <[f64; DOF]>::from(st.q),
                j + 1,
                j / 2 + 1,
                if j % 2 == 0 { "upper" } else { "lower" },
                c.c[j]
            ),
        );
    }
    // The pair with the lowest static margin.
    let (pair, margin) = (0..PAIRS)
        .map(|i| (i, (st.tc[i] - floor[i]).min(b.tension_max - st.tc[i])))
        .fold((0, f64::INFINITY), |m, x| if x.1 < m.1 { x } else { m });
    Error::invalid(
        "planner.tension_min",
        format!("{:?}", <[f64; PAIRS]>::from(*floor)),
        format!(
            "no time law keeps the tension bounds at s = {s:.6} m, pose {:?}: pair {} has static tension {:.4} N (margin {margin:.4} N)",
            <[f64; DOF]>::from(st.q),
            pair + 1,
            st.tc[pair]
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::testing::*;

    fn floor_of(v: f64) -> impl Fn(usize, &Vector4<f64>) -> Vector4<f64> {
        move |_, _| Vector4::repeat(v)
    }

    #[test]
    fn profile_is_consistent_and_keeps_the_bounds() {
        let robot = Robot::paper();
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        let floor = floor_of(0.5);
        let bounds = OptimalBounds {
            floor: &floor,
            tension_max: 12.0,
            torque_max: None,
            cables: None,
        };
        let p = Payload::point(0.1);
        let prof = optimal_profile(&robot, &path, p, 400, &bounds).unwrap();
        assert!(
            prof.duration() > 0.3 && prof.duration() < 3.0,
            "{}",
            prof.duration()
        );
        // s(t) hits the grid points at their times; s' and s'' are its derivatives.
        for k in 0..prof.t.len() {
            let [sk, sdk, _] = prof.eval(prof.t[k]);
            assert!((sk - prof.s[k]).abs() < 1e-12, "{k}");
            assert!((sdk - prof.sd[k]).abs() < 1e-9, "{k}");
        }
        let h = 1e-7;
        for i in 1..200 {
            let t = prof.duration() * i as f64 / 200.0;
            let [_, sd, _] = prof.eval(t);
            let fd = (prof.eval(t + h)[0] - prof.eval(t - h)[0]) / (2.0 * h);
            assert!((fd - sd).abs() < 1e-6);
        }
        // At every grid point the tensions of (u_i, x_i) are in bounds (collocation).
        for k in 0..prof.u.len() {
            let st = stage(&robot, &path, prof.s[k], p, false).unwrap();
            let t = st.ta * prof.u[k] + st.tb * prof.sd[k].powi(2) + st.tc;
            assert!(
                t.min() >= 0.5 - 1e-7 && t.max() <= 12.0 + 1e-7,
                "{k}: {t:?}"
            );
        }
        // And the coefficients are those of inverse dynamics.
        let mid = prof.duration() * 0.37;
        let [s, sd, sdd] = prof.eval(mid);
        let q = path.eval(s);
        let (_, t) = robot
            .inverse_dynamics_with_tension(&q.q, &(q.dq * sd), &(q.ddq * sd * sd + q.dq * sdd), p)
            .unwrap();
        let st = stage(&robot, &path, s, p, false).unwrap();
        assert!((st.ta * sdd + st.tb * sd * sd + st.tc - t).amax() < 1e-9);
        // Bang-bang: on most intervals some pair sits at a bound at one end.
        let active = (0..prof.u.len())
            .filter(|&k| {
                [k, k + 1].iter().any(|&j| {
                    let st = stage(&robot, &path, prof.s[j], p, false).unwrap();
                    let t = st.ta * prof.u[k] + st.tb * prof.sd[j].powi(2) + st.tc;
                    (t.min() - 0.5).abs() < 1e-6 || (t.max() - 12.0).abs() < 1e-6
                })
            })
            .count();
        assert!(active > prof.u.len() * 3 / 4, "{active}");
    }

    #[test]
    fn a_looser_bound_is_faster_and_converges_with_the_grid() {
        let robot = Robot::paper();
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        let dur = |floor: f64, n: usize| {
            let f = floor_of(floor);
            let b = OptimalBounds {
                floor: &f,
                tension_max: 20.0,
                torque_max: None,
                cables: None,
            };
            optimal_profile(&robot, &path, Payload::NONE, n, &b)
                .unwrap()
                .duration()
        };
        assert!(dur(0.0, 400) < dur(0.5, 400));
        // The discretisation error shrinks as the grid is refined.
        let (d1, d2, d3) = (dur(0.5, 250), dur(0.5, 500), dur(0.5, 2000));
        assert!((d2 - d3).abs() < (d1 - d3).abs());
        assert!((d2 - d3).abs() / d3 < 3e-3, "{d1} {d2} {d3}");
    }

    #[test]
    fn torque_bound_is_kept_with_drum_terms() {
        let robot = Robot::paper();
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        let f = floor_of(0.0);
        let free = OptimalBounds {
            floor: &f,
            tension_max: f64::INFINITY,
            torque_max: None,
            cables: None,
        };
        let p = Payload::point(0.2);
        let fast = optimal_profile(&robot, &path, p, 400, &free).unwrap();
        let max_tau = |prof: &Profile| {
            (0..=2000)
                .map(|i| {
                    let [s, sd, sdd] = prof.eval(prof.duration() * i as f64 / 2000.0);
                    let q = path.eval(s);
                    robot
                        .inverse_dynamics(&q.q, &(q.dq * sd), &(q.ddq * sd * sd + q.dq * sdd), p)
                        .unwrap()
                        .amax()
                })
                .fold(0.0, f64::max)
        };
        let limit = 0.7 * max_tau(&fast);
        let bounded = OptimalBounds {
            torque_max: Some(limit),
            ..free
        };
        let slow = optimal_profile(&robot, &path, p, 400, &bounded).unwrap();
        assert!(slow.duration() > fast.duration());
        // Sampled between grid points the bound holds to the discretisation.
        assert!(
            max_tau(&slow) < limit * 1.02,
            "{} vs {limit}",
            max_tau(&slow)
        );
    }

    #[test]
    fn an_unreachable_floor_names_where() {
        let robot = Robot::paper();
        let a = v(0.6, 0.6, 0.6, 0.0);
        let b = v(0.16, 0.86, 0.25, (-9f64).to_radians());
        let path = Path::new(&a, &b, &opts()).unwrap();
        let f = floor_of(0.5);
        let bounds = OptimalBounds {
            floor: &f,
            tension_max: f64::INFINITY,
            torque_max: None,
            cables: None,
        };
        let e = optimal_profile(&robot, &path, Payload::NONE, 200, &bounds)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s = ") && e.contains("pose") && e.contains("pair"),
            "{e}"
        );
    }

    #[test]
    fn smoothing_keeps_rest_to_rest_and_continuity() {
        let robot = Robot::paper();
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        let f = floor_of(0.0);
        let bounds = OptimalBounds {
            floor: &f,
            tension_max: 20.0,
            torque_max: None,
            cables: None,
        };
        let raw = optimal_profile(&robot, &path, Payload::NONE, 300, &bounds).unwrap();
        let sm = raw.smoothed(0.05);
        assert!((sm.duration() - raw.duration() - 0.05).abs() < 1e-15);
        assert_eq!(sm.eval(0.0), [0.0, 0.0, 0.0]);
        let end = sm.eval(sm.duration());
        assert!((end[0] - path.length()).abs() < 1e-12 && end[1].abs() < 1e-12);
        // s'' is continuous: no jump larger than its slope allows.
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for i in 1..2000 {
            let t = sm.duration() * i as f64 / 2000.0;
            worst = worst.max((sm.eval(t + h)[2] - sm.eval(t)[2]).abs());
        }
        assert!(worst < 1e-2, "{worst}");
        // s' and s'' are the derivatives of s.
        for i in 1..100 {
            let t = sm.duration() * i as f64 / 100.0;
            let [_, sd, sdd] = sm.eval(t);
            let fd = (sm.eval(t + h)[0] - sm.eval(t - h)[0]) / (2.0 * h);
            let fdd = (sm.eval(t + h)[1] - sm.eval(t - h)[1]) / (2.0 * h);
            assert!((fd - sd).abs() < 1e-6 && (fdd - sdd).abs() < 1e-3, "{t}");
        }
    }
}
