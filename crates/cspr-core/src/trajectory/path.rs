//! The geometric path of one pick-and-place segment (see the module
//! documentation of [`crate::trajectory`] for its shape).

use nalgebra::Vector2;

use crate::error::{check_all_finite, Error, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{PoseVector, DOF};

use super::time_law::quintic_step;
use super::{PlannerOptions, SAME_POSITION};

/// A point of the path and its derivatives with respect to the path
/// variable `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Pose `[x, y, z, delta]`, m and rad.
    pub q: PoseVector,
    /// `dq/ds`, 1 and rad/m.
    pub dq: PoseVector,
    /// `d2q/ds2`, 1/m and rad/m^2.
    pub ddq: PoseVector,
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

/// Number of corner points of a path that is not a straight vertical move:
/// P1..P4, the ends of its two blends (not a size of the robot).
pub const CORNERS: usize = 4;

/// A corner point of the path (the ends of the blends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// Path variable at the corner, m.
    pub s: f64,
    /// Plane coordinates `(u, z)`, m.
    pub plane: [f64; 2],
    /// Pose at the corner.
    pub q: PoseVector,
}

/// The geometric path of one pick-and-place segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pub(super) a: PoseVector,
    pub(super) b: PoseVector,
    /// Horizontal unit vector from `a` towards `b` ((1, 0) for a vertical move).
    e: Vector2<f64>,
    /// Non-empty pieces in order of `s`.
    pieces: Vec<Piece>,
    pub(super) length: f64,
    /// Path variable and plane point of P1..P4; `None` for a straight move.
    corners: Option<[(f64, Vector2<f64>); CORNERS]>,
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
    pub fn new(a: &PoseVector, b: &PoseVector, opts: &PlannerOptions) -> Result<Path> {
        check_all_finite("a", a.as_slice())?;
        check_all_finite("b", b.as_slice())?;
        opts.validate()?;
        let dxy = Vector2::new(b.x - a.x, b.y - a.y);
        let dist = dxy.norm();
        let dz = b.z - a.z;
        if dist <= SAME_POSITION && dz.abs() <= SAME_POSITION {
            return Err(Error::invalid(
                "b",
                format!("{:?}", <[f64; DOF]>::from(*b)),
                format!(
                    "its position coincides with a = {:?}: nothing to plan",
                    <[f64; DOF]>::from(*a)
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
    pub fn start(&self) -> PoseVector {
        self.a
    }

    /// End pose `b`.
    pub fn end(&self) -> PoseVector {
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
    pub fn corners(&self) -> Option<[Corner; CORNERS]> {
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
            q: PoseVector::new(a.x + p.x * e.x, a.y + p.x * e.y, p.y, a.w + s * ddelta),
            dq: PoseVector::new(d.x * e.x, d.x * e.y, d.y, ddelta),
            ddq: PoseVector::new(dd.x * e.x, dd.x * e.y, dd.y, 0.0),
        }
    }

    /// Checks that the path stays inside the robot's frame, at the corners
    /// and at `n + 1` equally spaced values of `s`.
    pub(super) fn check_inside(&self, robot: &Robot, n: usize) -> Result<()> {
        let corners = self.corners.iter().flatten().map(|c| c.0);
        let grid = (0..=n).map(|i| self.length * i as f64 / n as f64);
        for s in corners.chain(grid) {
            let q = self.eval(s).q;
            // Name the point only when it fails: formatting costs more than the check.
            if robot.check_pose("path point", &q).is_err() {
                robot.check_pose(&format!("path point at s = {s:.4} m"), &q)?;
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
            if next_corner < CORNERS && s >= corners[next_corner].s {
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
