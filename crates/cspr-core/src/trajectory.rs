//! Pick-and-place trajectories (section 4 of the paper).
//!
//! A segment from pose `a` to pose `b` (`[x, y, z, delta]`) lies in the
//! vertical plane through them. In plane coordinates `(u, z)`, with `u` the
//! horizontal distance from `a` along `e = (b - a)_xy / |(b - a)_xy|`, the
//! path is: a vertical rise from `a`, a quintic blend (28) to a horizontal
//! line at height `z_top`, the straight line, a quintic blend down, and a
//! vertical descent to `b`:
//!
//! ```text
//!   z_top        P2 ______________________ P3            z_top = max(z_a + h0, z_b + h1) + b1
//!               .'                         '.
//!   z_top-b1  P1     <-b0->       <-b2->     P4          P1 = (0,      z_top - b1)
//!             |                               |          P2 = (b0,     z_top)
//!             |  rise >= h0        descent    |          P3 = (D - b2, z_top)
//!             |                    >= h1      |          P4 = (D,      z_top - b1)
//!             a (0, z_a)                      |
//!                                             b (D, z_b)
//! ```
//!
//! `h0` and `h1` are the minimum vertical clearances above `a` and `b`, `b0`
//! and `b2` the horizontal extents of the two blends and `b1` their common
//! height. The side with the higher clearance point rises (or descends)
//! exactly `h0` (`h1`); the other side's vertical piece is longer, so the
//! definition holds for `z_a != z_b`. Details, degenerate cases and the time
//! laws: `docs/trajectory.md`.
//!
//! The path variable `s` is arc length on the straight pieces; on a blend it
//! is the quintic's own parameter scaled so that its range equals the
//! blend's arc length (the path speed `|dP/ds|` is 1 at both blend ends;
//! inside, it stays within 0.9989..1.0014 for the default geometry). So `s`
//! is the arc length at every corner point and at the end. `delta` is linear
//! in `s` (29).
//!
//! `Q*`, `Q*'`, `Q*''` are analytic: `q' = P'(s) s'`,
//! `q'' = P''(s) s'^2 + P'(s) s''` with `s(t) = S sigma(t / T)`.

use std::fmt;

use nalgebra::{Vector2, Vector4};
use serde::{Deserialize, Serialize};

use crate::dynamics::Payload;
use crate::error::{
    check_all_finite, check_finite, check_non_negative, check_positive, Error, Result,
};
use crate::reference::{RefSample, Reference};
use crate::robot::Robot;

/// Horizontal (and vertical) distance below which two positions count as the
/// same, m. Below it in the horizontal, a segment is a straight (vertical)
/// line from `a` to `b`; below it in both, planning fails.
pub const SAME_POSITION: f64 = 1e-9;

/// The time law `sigma(tau)` that maps normalised time `tau = t / T` to the
/// normalised path variable `s / S`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
fn quintic_step(tau: f64) -> [f64; 3] {
    let t2 = tau * tau;
    [
        t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
        30.0 * t2 * (1.0 - tau) * (1.0 - tau),
        60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)),
    ]
}

/// How a segment's duration is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DurationRule {
    /// The paper's: the shortest time for which the reference Z
    /// acceleration stays `>= az_min`.
    #[default]
    Az,
    /// The shortest time for which every pair tension of the planned
    /// motion (inverse dynamics with the payload) stays `>= tension_min`.
    Tension,
}

/// Options of the pick-and-place planner.
///
/// ```
/// let o: cspr_core::trajectory::PlannerOptions = toml::from_str("h0 = 0.05\ntime_law = \"quintic\"").unwrap();
/// assert_eq!(o.h0, 0.05);
/// assert_eq!(o.b1, 0.1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerOptions {
    /// Minimum vertical rise above `a` before the first blend, m. Default 0.1.
    pub h0: f64,
    /// Minimum vertical descent to `b` after the second blend, m. Default 0.1.
    pub h1: f64,
    /// Horizontal extent of the first blend, m. Default 0.1.
    pub b0: f64,
    /// Height of both blends, m. Default 0.1.
    pub b1: f64,
    /// Horizontal extent of the second blend, m. Default 0.1.
    pub b2: f64,
    /// Time law. Default `cubic`.
    pub time_law: TimeLaw,
    /// Duration rule. Default `az`.
    pub rule: DurationRule,
    /// Lowest reference Z acceleration allowed by rule `az`, m/s^2 (< 0). Default -0.8 * 9.81.
    pub az_min: f64,
    /// Lowest pair tension allowed by rule `tension`, N. Default 0.
    pub tension_min: f64,
    /// Durations are multiples of this, s. Default 1e-3.
    pub grid: f64,
    /// A candidate duration is checked at `samples + 1` equally spaced
    /// times of the segment (the same fractions `t / T` for every
    /// candidate), and so is the feasibility report. Default 1000.
    pub samples: usize,
    /// Longest duration tried, s; planning fails beyond. Default 60.
    pub max_duration: f64,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        PlannerOptions {
            h0: 0.1,
            h1: 0.1,
            b0: 0.1,
            b1: 0.1,
            b2: 0.1,
            time_law: TimeLaw::Cubic,
            rule: DurationRule::Az,
            az_min: -0.8 * 9.81,
            tension_min: 0.0,
            grid: 1e-3,
            samples: 1000,
            max_duration: 60.0,
        }
    }
}

impl PlannerOptions {
    /// Checks every option; errors name the option as `planner.<name>`.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("planner.h0", self.h0)?;
        check_non_negative("planner.h1", self.h1)?;
        check_positive("planner.b0", self.b0)?;
        check_positive("planner.b1", self.b1)?;
        check_positive("planner.b2", self.b2)?;
        if check_finite("planner.az_min", self.az_min)? >= 0.0 {
            return Err(Error::invalid(
                "planner.az_min",
                self.az_min,
                "must be < 0 (a motion that starts and ends at rest decelerates)",
            ));
        }
        check_finite("planner.tension_min", self.tension_min)?;
        check_positive("planner.grid", self.grid)?;
        if self.samples < 2 {
            return Err(Error::invalid(
                "planner.samples",
                self.samples,
                "must be >= 2",
            ));
        }
        if check_positive("planner.max_duration", self.max_duration)? < self.grid {
            return Err(Error::invalid(
                "planner.max_duration",
                self.max_duration,
                format!("must be >= planner.grid = {}", self.grid),
            ));
        }
        Ok(())
    }
}

/// A point of the path and its derivatives with respect to the path
/// variable `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Pose `[x, y, z, delta]`, m and rad.
    pub q: Vector4<f64>,
    /// `dq/ds`, 1 and rad/m.
    pub dq: Vector4<f64>,
    /// `d2q/ds2`, 1/m and rad/m^2.
    pub ddq: Vector4<f64>,
}

/// One piece of the planar path `(u, z)`, starting at path variable `s0`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// `p0 + dir (s - s0)`, `|dir| = 1`.
    Line {
        s0: f64,
        p0: Vector2<f64>,
        dir: Vector2<f64>,
    },
    /// Quintic Hermite from `(p0, t0)` to `(p1, t1)` with zero second
    /// derivatives at both ends, over `s - s0` in `[0, sigma]`.
    Blend {
        s0: f64,
        p0: Vector2<f64>,
        p1: Vector2<f64>,
        t0: Vector2<f64>,
        t1: Vector2<f64>,
        sigma: f64,
    },
}

/// Quintic Hermite blend at `tau` in `[0, 1]`: position and first two
/// derivatives with respect to `tau`. `h01` is [`quintic_step`]; `h10` and
/// `h11` carry the end tangents.
fn blend_tau(
    p0: &Vector2<f64>,
    p1: &Vector2<f64>,
    t0: &Vector2<f64>,
    t1: &Vector2<f64>,
    sigma: f64,
    tau: f64,
) -> [Vector2<f64>; 3] {
    let [h, hd, hdd] = quintic_step(tau);
    let t2 = tau * tau;
    let t3 = t2 * tau;
    // h10 = tau - 6 tau^3 + 8 tau^4 - 3 tau^5; h11 = -4 tau^3 + 7 tau^4 - 3 tau^5.
    let h10 = [
        tau + t3 * (-6.0 + tau * (8.0 - 3.0 * tau)),
        1.0 + t2 * (-18.0 + tau * (32.0 - 15.0 * tau)),
        tau * (-36.0 + tau * (96.0 - 60.0 * tau)),
    ];
    let h11 = [
        t3 * (-4.0 + tau * (7.0 - 3.0 * tau)),
        t2 * (-12.0 + tau * (28.0 - 15.0 * tau)),
        tau * (-24.0 + tau * (84.0 - 60.0 * tau)),
    ];
    let d = p1 - p0;
    [
        p0 + d * h + (t0 * h10[0] + t1 * h11[0]) * sigma,
        d * hd + (t0 * h10[1] + t1 * h11[1]) * sigma,
        d * hdd + (t0 * h10[2] + t1 * h11[2]) * sigma,
    ]
}

/// Arc length of a blend with parameter range `sigma` (composite 5-point
/// Gauss-Legendre over 16 panels; the integrand is a smooth, non-vanishing
/// speed, so this is accurate to ~1e-13 relative).
fn blend_length(
    p0: &Vector2<f64>,
    p1: &Vector2<f64>,
    t0: &Vector2<f64>,
    t1: &Vector2<f64>,
    sigma: f64,
) -> f64 {
    const X: [f64; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683,
        0.0,
        0.538_469_310_105_683,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.236_926_885_056_189,
        0.478_628_670_499_366,
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
    ];
    const PANELS: usize = 16;
    let half = 0.5 / PANELS as f64;
    let mut sum = 0.0;
    for k in 0..PANELS {
        let mid = (2 * k + 1) as f64 * half;
        for (x, w) in X.iter().zip(W) {
            sum += w * blend_tau(p0, p1, t0, t1, sigma, mid + half * x)[1].norm();
        }
    }
    sum * half
}

/// The parameter range of a blend that equals its own arc length, found by
/// bisection of `L(sigma) - sigma` on `[chord, 4 chord]`: `L >= chord`, and
/// for large `sigma` the length grows like ~0.6 sigma.
fn blend_sigma(p0: &Vector2<f64>, p1: &Vector2<f64>, t0: &Vector2<f64>, t1: &Vector2<f64>) -> f64 {
    let chord = (p1 - p0).norm();
    let (mut lo, mut hi) = (chord, 4.0 * chord);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if blend_length(p0, p1, t0, t1, mid) > mid {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl Piece {
    fn start(&self) -> f64 {
        match *self {
            Piece::Line { s0, .. } | Piece::Blend { s0, .. } => s0,
        }
    }

    /// Planar point and derivatives with respect to `s`.
    fn eval(&self, s: f64) -> [Vector2<f64>; 3] {
        match *self {
            Piece::Line { s0, p0, dir } => [p0 + dir * (s - s0), dir, Vector2::zeros()],
            Piece::Blend {
                s0,
                p0,
                p1,
                t0,
                t1,
                sigma,
            } => {
                let tau = ((s - s0) / sigma).clamp(0.0, 1.0);
                let [p, d, dd] = blend_tau(&p0, &p1, &t0, &t1, sigma, tau);
                [p, d / sigma, dd / (sigma * sigma)]
            }
        }
    }
}

/// A corner point of the path (the ends of the blends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// Path variable at the corner, m.
    pub s: f64,
    /// Plane coordinates `(u, z)`, m.
    pub plane: [f64; 2],
    /// Pose at the corner.
    pub q: Vector4<f64>,
}

/// The geometric path of one pick-and-place segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    a: Vector4<f64>,
    b: Vector4<f64>,
    /// Horizontal unit vector from `a` towards `b` ((1, 0) for a vertical move).
    e: Vector2<f64>,
    /// Non-empty pieces in order of `s`.
    pieces: Vec<Piece>,
    length: f64,
    /// Path variable and plane point of P1..P4; `None` for a straight move.
    corners: Option<[(f64, Vector2<f64>); 4]>,
    /// Factor applied to `b0, b1, b2` (1, or less when the move is short).
    blend_scale: f64,
}

impl Path {
    /// Builds the path from `a` to `b` with the geometry options
    /// `h0, h1, b0, b1, b2` of `opts`.
    ///
    /// Behaviour on short moves (documented in `docs/trajectory.md`):
    /// - horizontal distance `D < b0 + b2`: `b0, b1, b2` are all scaled by
    ///   `D / (b0 + b2)` (the blends keep their shape, the straight piece
    ///   vanishes);
    /// - `D <= SAME_POSITION`: a straight line from `a` to `b` (a vertical move);
    /// - the positions of `a` and `b` coincide: [`Error::InvalidArgument`].
    ///
    /// Errors also on non-finite poses and invalid options.
    pub fn new(a: &Vector4<f64>, b: &Vector4<f64>, opts: &PlannerOptions) -> Result<Path> {
        check_all_finite("a", a.as_slice())?;
        check_all_finite("b", b.as_slice())?;
        opts.validate()?;
        let dxy = Vector2::new(b.x - a.x, b.y - a.y);
        let dist = dxy.norm();
        let dz = b.z - a.z;
        if dist <= SAME_POSITION && dz.abs() <= SAME_POSITION {
            return Err(Error::invalid(
                "b",
                format!("{:?}", <[f64; 4]>::from(*b)),
                format!(
                    "its position coincides with a = {:?}: nothing to plan",
                    <[f64; 4]>::from(*a)
                ),
            ));
        }
        if dist <= SAME_POSITION {
            let d = Vector2::new(dist, dz);
            let length = d.norm();
            return Ok(Path {
                a: *a,
                b: *b,
                e: if dist > 0.0 {
                    dxy / dist
                } else {
                    Vector2::new(1.0, 0.0)
                },
                pieces: vec![Piece::Line {
                    s0: 0.0,
                    p0: Vector2::new(0.0, a.z),
                    dir: d / length,
                }],
                length,
                corners: None,
                blend_scale: 0.0,
            });
        }
        let e = dxy / dist;
        let scale = (dist / (opts.b0 + opts.b2)).min(1.0);
        let (b0, b1, b2) = (opts.b0 * scale, opts.b1 * scale, opts.b2 * scale);
        let z_top = (a.z + opts.h0).max(b.z + opts.h1) + b1;
        let p1 = Vector2::new(0.0, z_top - b1);
        let p2 = Vector2::new(b0, z_top);
        // On the scaled (short) path P3 = P2 exactly.
        let p3 = Vector2::new(if scale < 1.0 { b0 } else { dist - b2 }, z_top);
        let p4 = Vector2::new(dist, z_top - b1);
        let (up, right, down) = (
            Vector2::new(0.0, 1.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(0.0, -1.0),
        );
        let sig_up = blend_sigma(&p1, &p2, &up, &right);
        let sig_dn = blend_sigma(&p3, &p4, &right, &down);
        let lens = [p1.y - a.z, sig_up, p3.x - p2.x, sig_dn, p4.y - b.z];
        let mut s = [0.0; 5];
        for k in 1..5 {
            s[k] = s[k - 1] + lens[k - 1];
        }
        let all = [
            Piece::Line {
                s0: s[0],
                p0: Vector2::new(0.0, a.z),
                dir: up,
            },
            Piece::Blend {
                s0: s[1],
                p0: p1,
                p1: p2,
                t0: up,
                t1: right,
                sigma: sig_up,
            },
            Piece::Line {
                s0: s[2],
                p0: p2,
                dir: right,
            },
            Piece::Blend {
                s0: s[3],
                p0: p3,
                p1: p4,
                t0: right,
                t1: down,
                sigma: sig_dn,
            },
            Piece::Line {
                s0: s[4],
                p0: p4,
                dir: down,
            },
        ];
        let pieces = all
            .iter()
            .zip(lens)
            .filter(|(_, l)| *l > 0.0)
            .map(|(p, _)| *p)
            .collect();
        Ok(Path {
            a: *a,
            b: *b,
            e,
            pieces,
            length: s[4] + lens[4],
            corners: Some([(s[1], p1), (s[2], p2), (s[3], p3), (s[4], p4)]),
            blend_scale: scale,
        })
    }

    /// Start pose `a`.
    pub fn start(&self) -> Vector4<f64> {
        self.a
    }

    /// End pose `b`.
    pub fn end(&self) -> Vector4<f64> {
        self.b
    }

    /// Total length `S` of the path variable, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Horizontal unit vector `e` from `a` towards `b` (`[1, 0]` for a vertical move).
    pub fn direction(&self) -> [f64; 2] {
        self.e.into()
    }

    /// The factor applied to `b0, b1, b2`: 1 unless the move is shorter
    /// than `b0 + b2` horizontally; 0 for a straight vertical move.
    pub fn blend_scale(&self) -> f64 {
        self.blend_scale
    }

    /// The corner points P1..P4, `None` for a straight vertical move.
    pub fn corners(&self) -> Option<[Corner; 4]> {
        self.corners.map(|c| {
            c.map(|(s, p)| Corner {
                s,
                plane: p.into(),
                q: self.eval(s).q,
            })
        })
    }

    /// Pose and derivatives at path variable `s`, clamped to `[0, S]`.
    pub fn eval(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.length);
        let k = self.pieces.partition_point(|p| p.start() <= s).max(1) - 1;
        let [p, d, dd] = self.pieces[k].eval(s);
        let (a, e) = (&self.a, &self.e);
        let ddelta = (self.b.w - a.w) / self.length;
        PathPoint {
            q: Vector4::new(a.x + p.x * e.x, a.y + p.x * e.y, p.y, a.w + s * ddelta),
            dq: Vector4::new(d.x * e.x, d.x * e.y, d.y, ddelta),
            ddq: Vector4::new(dd.x * e.x, dd.x * e.y, dd.y, 0.0),
        }
    }

    /// Checks that the path stays inside the robot's frame, at the corners
    /// and at `n + 1` equally spaced values of `s`.
    fn check_inside(&self, robot: &Robot, n: usize) -> Result<()> {
        let corners = self.corners.iter().flatten().map(|c| c.0);
        let grid = (0..=n).map(|i| self.length * i as f64 / n as f64);
        for s in corners.chain(grid) {
            robot.check_pose(&format!("path point at s = {s:.4} m"), &self.eval(s).q)?;
        }
        Ok(())
    }
}

/// One planned pick-and-place segment: a path, a time law and a duration.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    path: Path,
    law: TimeLaw,
    duration: f64,
    payload: Payload,
    samples: usize,
}

impl Segment {
    /// Plans the segment from `a` to `b` carrying `payload`: the path, then
    /// the shortest duration on the grid `opts.grid` allowed by `opts.rule`.
    ///
    /// The search: the duration `n * grid` is checked at `opts.samples + 1`
    /// equally spaced times; `n` doubles from 1 until a candidate passes,
    /// then bisection between the last failing and the first passing `n`.
    /// The sampled Z acceleration scales as `1 / T^2` and each sampled
    /// tension as `T_static + T_dyn / T^2`, so with the same sample fractions
    /// the check is monotone in `T` and the result is the shortest passing
    /// duration on the grid.
    ///
    /// ```
    /// use nalgebra::Vector4;
    /// use cspr_core::{Robot, trajectory::{PlannerOptions, Segment}};
    /// let robot = Robot::paper();
    /// let a = Vector4::new(0.2, 0.23, 0.3, (-7f64).to_radians());
    /// let b = Vector4::new(0.7, 0.72, 0.42, 10f64.to_radians());
    /// let seg = Segment::plan(&robot, &a, &b, 0.0.into(), &PlannerOptions::default()).unwrap();
    /// assert!((seg.sample(seg.duration()).q - b).amax() < 1e-12);
    /// ```
    pub fn plan(
        robot: &Robot,
        a: &Vector4<f64>,
        b: &Vector4<f64>,
        payload: Payload,
        opts: &PlannerOptions,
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
        };
        if opts.rule == DurationRule::Tension {
            seg.check_static_tension(robot, opts.tension_min)?;
        }
        let n_max = (opts.max_duration / opts.grid + 1e-9).floor() as u64;
        let mut passes = |n: u64| -> Result<bool> {
            seg.duration = n as f64 * opts.grid;
            Ok(match opts.rule {
                DurationRule::Az => seg.min_az().1 >= opts.az_min,
                DurationRule::Tension => seg.min_tension(robot)?.2 >= opts.tension_min,
            })
        };
        let (mut lo, mut hi) = (0, 1);
        while !passes(hi)? {
            if hi >= n_max {
                return Err(Error::invalid(
                    "planner.max_duration",
                    opts.max_duration,
                    format!(
                        "no duration up to it keeps the bound of rule `{}` on the segment from {:?} to {:?}",
                        match opts.rule {
                            DurationRule::Az => format!("az: az >= {} m/s^2", opts.az_min),
                            DurationRule::Tension => format!("tension: T >= {} N", opts.tension_min),
                        },
                        <[f64; 4]>::from(*a),
                        <[f64; 4]>::from(*b)
                    ),
                ));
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
        seg.duration = hi as f64 * opts.grid;
        Ok(seg)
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
    /// analytic derivatives. Before 0 and after `T` the end pose is held at
    /// rest; on `[0, T]` the formula holds, so at `t = T` with the cubic law
    /// `qdd` is the limit from inside.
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
        let [sig, sig_d, sig_dd] = self.law.eval(t / self.duration);
        let sd = big_s * sig_d / self.duration;
        let sdd = big_s * sig_dd / (self.duration * self.duration);
        let p = self.path.eval(big_s * sig);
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

    /// Errors when the static tension somewhere on the path (the limit of a
    /// slow motion) is below `tension_min`: then no duration keeps it.
    fn check_static_tension(&self, robot: &Robot, tension_min: f64) -> Result<()> {
        let n = self.samples;
        for i in 0..=n {
            let q = self.path.eval(self.path.length * i as f64 / n as f64).q;
            let (_, tension) = robot.inverse_dynamics_with_tension(
                &q,
                &Vector4::zeros(),
                &Vector4::zeros(),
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
                        <[f64; 4]>::from(q),
                        self.payload.mass
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Plans one pick-and-place segment: [`Segment::plan`].
pub fn plan_pick_place(
    robot: &Robot,
    a: &Vector4<f64>,
    b: &Vector4<f64>,
    payload: Payload,
    opts: &PlannerOptions,
) -> Result<Segment> {
    Segment::plan(robot, a, b, payload, opts)
}

/// A sequence of segments that join end to start, with waypoint names.
///
/// Implements [`Reference`]: segment `k` covers `[t_k, t_k + T_k)`; after
/// the last segment the final pose is held at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    segments: Vec<Segment>,
    starts: Vec<f64>,
    names: Vec<String>,
    duration: f64,
}

impl Plan {
    /// Joins `segments`; `names` (one per waypoint, `segments.len() + 1`)
    /// default to `w0, w1, ...`. Errors on an empty list, a wrong number of
    /// names, or a segment that does not start where the previous one ends
    /// (within 1e-9).
    pub fn new(segments: Vec<Segment>, names: Option<Vec<String>>) -> Result<Plan> {
        if segments.is_empty() {
            return Err(Error::invalid(
                "segments",
                "[]",
                "a plan needs at least one segment",
            ));
        }
        let names =
            names.unwrap_or_else(|| (0..=segments.len()).map(|i| format!("w{i}")).collect());
        if names.len() != segments.len() + 1 {
            return Err(Error::invalid(
                "names",
                names.len(),
                format!("needs one name per waypoint ({})", segments.len() + 1),
            ));
        }
        for k in 1..segments.len() {
            let gap = (segments[k].path.a - segments[k - 1].path.b).amax();
            if gap > 1e-9 {
                return Err(Error::invalid(
                    format!("segments[{k}]"),
                    format!("{:?}", <[f64; 4]>::from(segments[k].path.a)),
                    format!(
                        "starts {gap:.3e} away from where segment {} ends, {:?}",
                        k - 1,
                        <[f64; 4]>::from(segments[k - 1].path.b)
                    ),
                ));
            }
        }
        let mut starts = Vec::with_capacity(segments.len());
        let mut t = 0.0;
        for s in &segments {
            starts.push(t);
            t += s.duration;
        }
        Ok(Plan {
            segments,
            starts,
            names,
            duration: t,
        })
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Start time of each segment, s.
    pub fn start_times(&self) -> &[f64] {
        &self.starts
    }

    /// Waypoint names, `segments().len() + 1`.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Waypoint poses: the start of each segment and the end of the last.
    pub fn waypoints(&self) -> Vec<Vector4<f64>> {
        let mut w: Vec<_> = self.segments.iter().map(|s| s.path.a).collect();
        w.push(self.segments[self.segments.len() - 1].path.b);
        w
    }

    /// Static tensions at every waypoint and the lowest reference tension
    /// of every segment (inverse dynamics at the segment's check times).
    ///
    /// The payload at a waypoint is the one held there at rest: the heavier
    /// of the payloads of the segments that arrive and leave (an object is
    /// held from the start of its segment to its end).
    pub fn feasibility(&self, robot: &Robot) -> Result<Feasibility> {
        let n = self.segments.len();
        let mut waypoints = Vec::with_capacity(n + 1);
        for (i, q) in self.waypoints().into_iter().enumerate() {
            let adjacent = [i.checked_sub(1), (i < n).then_some(i)];
            let payload = adjacent
                .iter()
                .flatten()
                .map(|&k| self.segments[k].payload)
                .fold(Payload::NONE, |m, p| if p.mass > m.mass { p } else { m });
            let (_, tension) = robot.inverse_dynamics_with_tension(
                &q,
                &Vector4::zeros(),
                &Vector4::zeros(),
                payload,
            )?;
            waypoints.push(WaypointReport {
                index: i,
                name: self.names[i].clone(),
                q,
                payload,
                tension,
            });
        }
        let mut segments = Vec::with_capacity(n);
        for (k, s) in self.segments.iter().enumerate() {
            let (t, pair, min_tension) = s.min_tension(robot)?;
            let (t_az, min_az) = s.min_az();
            segments.push(SegmentReport {
                index: k,
                from: self.names[k].clone(),
                to: self.names[k + 1].clone(),
                duration: s.duration,
                payload: s.payload,
                min_tension,
                min_pair: pair,
                min_time: self.starts[k] + t,
                min_az,
                min_az_time: self.starts[k] + t_az,
            });
        }
        Ok(Feasibility {
            waypoints,
            segments,
        })
    }
}

impl Reference for Plan {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn sample(&self, t: f64) -> RefSample {
        let last = self.segments.len() - 1;
        if t >= self.duration {
            let s = &self.segments[last];
            return RefSample {
                q: s.path.b,
                payload: s.payload,
                segment: last,
                ..Default::default()
            };
        }
        let k = self.starts.partition_point(|&s| s <= t).max(1) - 1;
        let mut r = self.segments[k].sample(t - self.starts[k]);
        r.segment = k;
        r
    }

    fn segments(&self) -> usize {
        self.segments.len()
    }
}

/// Static tensions at one waypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointReport {
    /// Waypoint index.
    pub index: usize,
    /// Waypoint name.
    pub name: String,
    /// Pose, m and rad.
    pub q: Vector4<f64>,
    /// Payload held there.
    pub payload: Payload,
    /// Static pair tensions, N.
    pub tension: Vector4<f64>,
}

impl WaypointReport {
    /// `true` when every pair tension is > 0.
    pub fn feasible(&self) -> bool {
        self.tension.iter().all(|&t| t > 0.0)
    }
}

/// The lowest reference tension and Z acceleration of one segment.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentReport {
    /// Segment index.
    pub index: usize,
    /// Name of the start waypoint.
    pub from: String,
    /// Name of the end waypoint.
    pub to: String,
    /// Duration, s.
    pub duration: f64,
    /// Payload carried.
    pub payload: Payload,
    /// Lowest pair tension of the reference motion, N.
    pub min_tension: f64,
    /// Pair (0-based) where it occurs.
    pub min_pair: usize,
    /// Plan time where it occurs, s.
    pub min_time: f64,
    /// Lowest reference Z acceleration, m/s^2.
    pub min_az: f64,
    /// Plan time where it occurs, s.
    pub min_az_time: f64,
}

/// Feasibility of a plan: static tensions at the waypoints and the lowest
/// reference tension per segment. Printed by its `Display`.
#[derive(Debug, Clone, PartialEq)]
pub struct Feasibility {
    /// One per waypoint.
    pub waypoints: Vec<WaypointReport>,
    /// One per segment.
    pub segments: Vec<SegmentReport>,
}

impl Feasibility {
    /// `true` when every waypoint tension and every segment's lowest
    /// reference tension is > 0.
    pub fn feasible(&self) -> bool {
        self.waypoints.iter().all(WaypointReport::feasible)
            && self.segments.iter().all(|s| s.min_tension > 0.0)
    }

    /// The waypoints with a pair tension <= 0.
    pub fn infeasible_waypoints(&self) -> impl Iterator<Item = &WaypointReport> {
        self.waypoints.iter().filter(|w| !w.feasible())
    }
}

impl fmt::Display for Feasibility {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Feasibility (pairs numbered 1-4, tensions in N)")?;
        writeln!(f, "Waypoints, static, with the payload held there:")?;
        writeln!(
            f,
            "  {:>2} {:<6} {:>7} {:>7} {:>7} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}  ok",
            "#",
            "name",
            "x [m]",
            "y [m]",
            "z [m]",
            "delta[deg]",
            "load[kg]",
            "T1",
            "T2",
            "T3",
            "T4"
        )?;
        for w in &self.waypoints {
            let t = &w.tension;
            writeln!(
                f,
                "  {:>2} {:<6} {:>7.3} {:>7.3} {:>7.3} {:>9.2} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}  {}",
                w.index,
                w.name,
                w.q.x,
                w.q.y,
                w.q.z,
                w.q.w.to_degrees(),
                w.payload.mass,
                t[0],
                t[1],
                t[2],
                t[3],
                if w.feasible() { "yes" } else { "NO" }
            )?;
        }
        writeln!(f, "Segments, reference motion by inverse dynamics:")?;
        writeln!(
            f,
            "  {:>2} {:<14} {:>8} {:>8} {:>9} {:>4} {:>8} {:>12} {:>8}",
            "#",
            "move",
            "T [s]",
            "load[kg]",
            "min T [N]",
            "pair",
            "at t [s]",
            "min az[m/s2]",
            "at t [s]"
        )?;
        for s in &self.segments {
            writeln!(
                f,
                "  {:>2} {:<14} {:>8.3} {:>8.3} {:>9.3} {:>4} {:>8.3} {:>12.3} {:>8.3}",
                s.index,
                format!("{} -> {}", s.from, s.to),
                s.duration,
                s.payload.mass,
                s.min_tension,
                s.min_pair + 1,
                s.min_time,
                s.min_az,
                s.min_az_time
            )?;
        }
        if self.feasible() {
            write!(f, "Feasible: every tension is positive.")
        } else {
            write!(f, "INFEASIBLE:")?;
            for w in self.infeasible_waypoints() {
                let t = &w.tension;
                write!(
                    f,
                    "\n  waypoint {} ({}) tensions [{:.4}, {:.4}, {:.4}, {:.4}] N",
                    w.index, w.name, t[0], t[1], t[2], t[3]
                )?;
            }
            for s in self.segments.iter().filter(|s| s.min_tension <= 0.0) {
                write!(
                    f,
                    "\n  segment {} ({} -> {}): pair {} reaches {:.4} N at t = {:.3} s",
                    s.index,
                    s.from,
                    s.to,
                    s.min_pair + 1,
                    s.min_tension,
                    s.min_time
                )?;
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn opts() -> PlannerOptions {
        PlannerOptions::default()
    }

    fn v(x: f64, y: f64, z: f64, d: f64) -> Vector4<f64> {
        Vector4::new(x, y, z, d)
    }

    /// The paper's Figure 5 example move.
    fn fig5() -> (Vector4<f64>, Vector4<f64>) {
        (
            v(0.2, 0.23, 0.3, (-7f64).to_radians()),
            v(0.7, 0.72, 0.42, 10f64.to_radians()),
        )
    }

    /// Checks ends, documented corners, slopes and zero curvature there.
    fn check_geometry(a: Vector4<f64>, b: Vector4<f64>, o: &PlannerOptions) {
        let path = Path::new(&a, &b, o).unwrap();
        let tol = 1e-12;
        assert!((path.eval(0.0).q - a).amax() < tol);
        assert!(
            (path.eval(path.length()).q - b).amax() < tol,
            "{:?}",
            path.eval(path.length()).q - b
        );
        let d = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt();
        let e = Vector2::new(b.x - a.x, b.y - a.y) / d;
        let k = path.blend_scale();
        assert!((k - (d / (o.b0 + o.b2)).min(1.0)).abs() < 1e-15);
        let (b0, b1, b2) = (o.b0 * k, o.b1 * k, o.b2 * k);
        let z_top = (a.z + o.h0).max(b.z + o.h1) + b1;
        let expected = [
            [0.0, z_top - b1],
            [b0, z_top],
            [d - b2, z_top],
            [d, z_top - b1],
        ];
        let up = Vector4::new(0.0, 0.0, 1.0, 0.0);
        let side = Vector4::new(e.x, e.y, 0.0, 0.0);
        let slopes = [up, side, side, -up];
        let corners = path.corners().unwrap();
        for (i, c) in corners.iter().enumerate() {
            assert!(
                (c.plane[0] - expected[i][0]).abs() < tol
                    && (c.plane[1] - expected[i][1]).abs() < tol
            );
            let p = path.eval(c.s);
            let want_xy = Vector2::new(a.x, a.y) + e * expected[i][0];
            assert!((p.q.x - want_xy.x).abs() < tol && (p.q.y - want_xy.y).abs() < tol);
            assert!((p.q.z - expected[i][1]).abs() < tol);
            let mut slope = p.dq;
            slope.w = 0.0;
            assert!((slope - slopes[i]).amax() < 1e-12, "corner {i}: {slope:?}");
            assert!(p.ddq.amax() < 1e-9, "corner {i}: {:?}", p.ddq);
        }
        // The vertical pieces: the limiting side moves exactly its clearance.
        let rise = corners[0].plane[1] - a.z;
        let descent = corners[3].plane[1] - b.z;
        assert!(rise >= o.h0 - tol && descent >= o.h1 - tol);
        assert!((rise - o.h0).abs() < tol || (descent - o.h1).abs() < tol);
    }

    #[test]
    fn path_passes_through_ends_and_corners() {
        let (a, b) = fig5();
        check_geometry(a, b, &opts());
        // z_a < z_b, z_a > z_b, equal heights, x_a = x_b, y_a = y_b.
        check_geometry(v(0.3, 0.3, 0.2, 0.0), v(0.8, 0.4, 0.5, 0.1), &opts());
        check_geometry(v(0.3, 0.3, 0.6, 0.0), v(0.8, 0.4, 0.2, -0.1), &opts());
        check_geometry(v(0.3, 0.3, 0.3, 0.0), v(0.8, 0.9, 0.3, 0.0), &opts());
        check_geometry(v(0.5, 0.2, 0.3, 0.0), v(0.5, 0.9, 0.35, 0.2), &opts());
        check_geometry(v(0.9, 0.5, 0.3, 0.0), v(0.2, 0.5, 0.25, 0.2), &opts());
        let o = PlannerOptions {
            h0: 0.05,
            h1: 0.2,
            b0: 0.08,
            b1: 0.12,
            b2: 0.15,
            ..opts()
        };
        check_geometry(v(0.3, 0.3, 0.2, 0.0), v(0.8, 0.4, 0.5, 0.1), &o);
        check_geometry(v(0.3, 0.3, 0.2, 0.0), v(0.4, 0.35, 0.25, 0.1), &o); // short: scaled blends
    }

    #[test]
    fn x_equal_moves_have_no_division_by_zero() {
        let a = v(0.5, 0.2, 0.3, 0.0);
        let b = v(0.5, 0.9, 0.35, 0.2);
        let path = Path::new(&a, &b, &opts()).unwrap();
        assert_eq!(path.direction(), [0.0, 1.0]);
        for i in 0..=200 {
            let p = path.eval(path.length() * i as f64 / 200.0);
            assert_eq!(p.q.x, 0.5);
            assert!(p
                .q
                .iter()
                .chain(p.dq.iter())
                .chain(p.ddq.iter())
                .all(|c| c.is_finite()));
        }
    }

    #[test]
    fn blend_parameter_equals_arc_length() {
        // S equals the length of a fine polyline through the path, and so does
        // every corner's s.
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        let n = 200_000;
        let mut len = 0.0;
        let mut prev = path.eval(0.0).q.xyz();
        let corners = path.corners().unwrap();
        let mut next_corner = 0;
        for i in 1..=n {
            let s = path.length() * i as f64 / n as f64;
            let p = path.eval(s).q.xyz();
            len += (p - prev).norm();
            prev = p;
            if next_corner < 4 && s >= corners[next_corner].s {
                assert!((len - s).abs() < 2e-6, "corner {next_corner}: {len} vs {s}");
                next_corner += 1;
            }
        }
        assert!(
            (len - path.length()).abs() < 1e-9,
            "{len} {}",
            path.length()
        );
        // The path speed stays near 1 inside the blends.
        for i in 0..=1000 {
            let sp = path.eval(path.length() * i as f64 / 1000.0).dq.xyz().norm();
            assert!((0.998..1.002).contains(&sp), "{sp}");
        }
    }

    #[test]
    fn path_derivatives_match_finite_differences() {
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        let h = 1e-6;
        for i in 1..200 {
            let s = path.length() * i as f64 / 200.0;
            let p = path.eval(s);
            let fd = (path.eval(s + h).q - path.eval(s - h).q) / (2.0 * h);
            let fdd = (path.eval(s + h).dq - path.eval(s - h).dq) / (2.0 * h);
            assert!((fd - p.dq).amax() < 1e-8, "s = {s}: {:?}", fd - p.dq);
            assert!((fdd - p.ddq).amax() < 1e-5, "s = {s}: {:?}", fdd - p.ddq);
        }
    }

    #[test]
    fn delta_is_linear_in_s() {
        let (a, b) = fig5();
        let path = Path::new(&a, &b, &opts()).unwrap();
        for i in 0..=100 {
            let s = path.length() * i as f64 / 100.0;
            let p = path.eval(s);
            let lin = a.w + (b.w - a.w) * s / path.length();
            assert!((p.q.w - lin).abs() < 1e-14);
            assert!((p.dq.w - (b.w - a.w) / path.length()).abs() < 1e-14);
            assert_eq!(p.ddq.w, 0.0);
        }
    }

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

    fn paper_segment(law: TimeLaw) -> Segment {
        let (a, b) = fig5();
        let o = PlannerOptions {
            time_law: law,
            ..opts()
        };
        Segment::plan(&Robot::paper(), &a, &b, Payload::point(0.1), &o).unwrap()
    }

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

    #[test]
    fn plan_is_a_reference() {
        let robot = Robot::paper();
        let o = opts();
        let w = [
            v(0.6, 0.6, 0.6, 0.0),
            v(0.3, 0.4, 0.3, 0.1),
            v(0.8, 0.7, 0.35, 0.0),
        ];
        let s0 = Segment::plan(&robot, &w[0], &w[1], Payload::NONE, &o).unwrap();
        let s1 = Segment::plan(&robot, &w[1], &w[2], Payload::point(0.2), &o).unwrap();
        let plan = Plan::new(vec![s0.clone(), s1.clone()], None).unwrap();
        assert_eq!(plan.names(), ["w0", "w1", "w2"]);
        assert_eq!(Reference::segments(&plan), 2);
        assert_eq!(plan.duration(), s0.duration() + s1.duration());
        let r = plan.sample(0.5 * s0.duration());
        assert_eq!((r.segment, r.payload), (0, Payload::NONE));
        assert_eq!(r.q, s0.sample(0.5 * s0.duration()).q);
        let t = s0.duration() + 0.25 * s1.duration();
        let r = plan.sample(t);
        assert_eq!((r.segment, r.payload.mass), (1, 0.2));
        assert_eq!(r.qdd, s1.sample(t - s0.duration()).qdd);
        assert_eq!(plan.sample(s0.duration()).segment, 1);
        let end = plan.sample(plan.duration() + 1.0);
        assert_eq!(end.q, w[2]);
        assert_eq!((end.qd, end.qdd), (Vector4::zeros(), Vector4::zeros()));
        assert_eq!(plan.sample(-1.0).q, w[0]);
        // Segments that do not join are rejected.
        assert!(Plan::new(vec![s1.clone(), s0.clone()], None).is_err());
        assert!(Plan::new(vec![], None).is_err());
        assert!(Plan::new(vec![s0], Some(vec!["a".into()])).is_err());
    }

    #[test]
    fn feasibility_reports_static_and_reference_tensions() {
        let robot = Robot::paper();
        // The tension rule makes every segment feasible (the az rule alone
        // does not, see docs/trajectory.md).
        let o = PlannerOptions {
            rule: DurationRule::Tension,
            tension_min: 0.1,
            ..opts()
        };
        let w = [
            v(0.6, 0.6, 0.6, 0.0),
            v(0.5, 0.45, 0.35, 0.05),
            v(0.7, 0.6, 0.4, 0.0),
        ];
        let segs = vec![
            Segment::plan(&robot, &w[0], &w[1], Payload::NONE, &o).unwrap(),
            Segment::plan(&robot, &w[1], &w[2], Payload::point(0.25), &o).unwrap(),
        ];
        let plan = Plan::new(segs, None).unwrap();
        let rep = plan.feasibility(&robot).unwrap();
        assert_eq!(rep.waypoints.len(), 3);
        for (wr, p) in rep.waypoints.iter().zip([0.0, 0.25, 0.25]) {
            assert_eq!(wr.payload.mass, p);
            // Statics through the holding torques: T = tau / r.
            let tau = robot.holding_torques(&wr.q, wr.payload).unwrap();
            assert!((tau.component_div(&robot.drum_radius()) - wr.tension).amax() < 1e-12);
        }
        assert!(rep.feasible(), "{rep}");
        for s in &rep.segments {
            let seg = &plan.segments()[s.index];
            let r = plan.sample(s.min_time);
            let (_, t) = robot
                .inverse_dynamics_with_tension(&r.q, &r.qd, &r.qdd, seg.payload())
                .unwrap();
            assert!((t[s.min_pair] - s.min_tension).abs() < 1e-6, "{s:?}");
        }
        let text = rep.to_string();
        assert!(text.contains("Feasible") && text.contains("w1"), "{text}");
        // A waypoint with a slack pair is named with its tensions.
        let bad = v(0.16, 0.86, 0.25, (-9f64).to_radians());
        let plan = Plan::new(
            vec![Segment::plan(&robot, &w[0], &bad, Payload::NONE, &opts()).unwrap()],
            None,
        )
        .unwrap();
        let rep = plan.feasibility(&robot).unwrap();
        assert!(!rep.feasible());
        let names: Vec<_> = rep
            .infeasible_waypoints()
            .map(|w| w.name.as_str())
            .collect();
        assert_eq!(names, ["w1"]);
        let text = rep.to_string();
        assert!(
            text.contains("INFEASIBLE") && text.contains("waypoint 1 (w1) tensions ["),
            "{text}"
        );
    }

    #[test]
    fn options_parse_with_defaults_and_reject_unknown_keys() {
        let o: PlannerOptions = toml::from_str("rule = \"tension\"\ntension_min = 0.5").unwrap();
        assert_eq!(o.rule, DurationRule::Tension);
        assert_eq!(o.az_min, -0.8 * 9.81);
        assert!(toml::from_str::<PlannerOptions>("h3 = 0.1").is_err());
        assert!(toml::from_str::<PlannerOptions>("time_law = \"linear\"").is_err());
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

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn random_moves_hit_ends_and_have_exact_derivatives(
            xa in 0.15..1.05f64, ya in 0.15..1.05f64, za in 0.1..0.7f64, da in -0.5..0.5f64,
            xb in 0.15..1.05f64, yb in 0.15..1.05f64, zb in 0.1..0.7f64, db in -0.5..0.5f64,
            frac in 0.001..0.999f64,
        ) {
            let (a, b) = (v(xa, ya, za, da), v(xb, yb, zb, db));
            prop_assume!(((xb - xa).powi(2) + (yb - ya).powi(2)).sqrt() > 1e-3);
            check_geometry(a, b, &opts());
            let path = Path::new(&a, &b, &opts()).unwrap();
            let s = frac * path.length();
            let h = 1e-6;
            let p = path.eval(s);
            let fd = (path.eval(s + h).q - path.eval(s - h).q) / (2.0 * h);
            prop_assert!((fd - p.dq).amax() < 1e-6 / path.blend_scale());
            let lin = a.w + (b.w - a.w) * s / path.length();
            prop_assert!((p.q.w - lin).abs() < 1e-13);
        }
    }
}
