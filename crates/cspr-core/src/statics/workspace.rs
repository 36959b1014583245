//! The static workspace (3T1R): where the end-effector can hold a pose at
//! rest, and over which yaw range.
//!
//! At a pose `Q` with payload mass `m`, the static pair tensions are
//! `T = A(Q)^-1 (0, 0, (m_e + m) g, 0)^T` (statics of `docs/model.md`); `Q`
//! is feasible when `tension_min <= T_i <= tension_max` for every pair.
//!
//! [`yaw_range`] returns the feasible yaw intervals at a position. Their
//! edges are roots of `T_i(delta) = bound`: each is bracketed on a fine
//! scan of the search interval ([`YAW_BRACKETS`] cells) and then bisected
//! to full double precision, so an edge is exact to far better than
//! 1e-9 rad whatever the scan. [`workspace`] evaluates a grid of positions.
//!
//! ```
//! use cspr_core::{statics::workspace::{yaw_range, StaticBounds}, Robot};
//! let robot = Robot::paper();
//! let r = yaw_range(&robot, [0.6, 0.6, 0.3], &StaticBounds::default()).unwrap();
//! // At the centre of the frame: one interval, symmetric about yaw 0.
//! assert_eq!(r.len(), 1);
//! assert!((r[0].0 + r[0].1).abs() < 1e-12 && r[0].1 > 0.2);
//! ```

use std::f64::consts::FRAC_PI_4;

use crate::dynamics::Payload;
use crate::error::{check_finite, check_non_negative, Error, Num, Result};
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector};

/// Cells of the scan that brackets the edges of a yaw range (more for a
/// search wider than pi/2: no cell is wider than [`YAW_CELL`]). Two edges
/// closer than one cell (pi/2 / 512 = 3 mrad) inside the same cell are not
/// resolved; every edge that is bracketed is exact.
pub const YAW_BRACKETS: usize = 512;

/// Widest cell of the yaw scan, rad (pi/2 / 512, about 3 mrad).
pub const YAW_CELL: f64 = std::f64::consts::FRAC_PI_2 / YAW_BRACKETS as f64;

/// Widest yaw search, rad: one period 2 pi (a wider one repeats it).
pub const MAX_YAW_SEARCH: f64 = std::f64::consts::TAU;

/// Bounds of a static feasibility check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticBounds {
    /// Payload mass held, kg (>= 0). Default 0.
    pub payload: f64,
    /// Lowest pair tension allowed, N. Default 0.
    pub tension_min: f64,
    /// Highest pair tension allowed, N (may be infinite). Default infinity.
    pub tension_max: f64,
    /// Yaw search interval `(lo, hi)`, rad, `lo < hi`. Default `(-pi/4, pi/4)`.
    pub search: (f64, f64),
}

impl Default for StaticBounds {
    fn default() -> Self {
        StaticBounds {
            payload: 0.0,
            tension_min: 0.0,
            tension_max: f64::INFINITY,
            search: (-FRAC_PI_4, FRAC_PI_4),
        }
    }
}

impl StaticBounds {
    /// Checks the bounds: finite payload >= 0, no NaN, `tension_min` finite
    /// and `<= tension_max`, a non-empty finite search interval.
    pub fn validate(&self) -> Result<()> {
        check_non_negative("payload", self.payload)?;
        check_finite("tension_min", self.tension_min)?;
        if self.tension_max.is_nan() {
            return Err(Error::NonFinite {
                field: "tension_max".into(),
                value: self.tension_max,
            });
        }
        if self.tension_min > self.tension_max {
            return Err(Error::invalid(
                "tension_min",
                self.tension_min,
                format!("must be <= tension_max = {}", self.tension_max),
            ));
        }
        let (lo, hi) = self.search;
        check_finite("search[0]", lo)?;
        check_finite("search[1]", hi)?;
        if lo >= hi {
            return Err(Error::invalid(
                "search",
                format!("({}, {})", Num(lo), Num(hi)),
                "must be a non-empty interval lo < hi (rad)",
            ));
        }
        if hi - lo > MAX_YAW_SEARCH {
            return Err(Error::invalid(
                "search",
                format!("({}, {})", Num(lo), Num(hi)),
                format!(
                    "must be at most 2 pi = {} rad wide (one period of yaw), got {} rad",
                    Num(MAX_YAW_SEARCH),
                    Num(hi - lo)
                ),
            ));
        }
        Ok(())
    }
}

/// Static pair tensions (N) at pose `q` holding `payload`:
/// `T = A(q)^-1 (0, 0, m g, 0)`.
pub fn static_tensions(robot: &Robot, q: &PoseVector, payload: Payload) -> Result<PairVector> {
    let z = PoseVector::zeros();
    Ok(robot.inverse_dynamics_with_tension(q, &z, &z, payload)?.1)
}

/// The smallest margin of the static tensions to the bounds, N: `>= 0`
/// exactly when the pose is feasible. A singular pose (every cable
/// horizontal, a zero-length cable) holds nothing: `-inf`, infeasible.
fn margin(robot: &Robot, q: &PoseVector, b: &StaticBounds) -> Result<f64> {
    let t = match static_tensions(robot, q, Payload::point(b.payload)) {
        Ok(t) => t,
        Err(
            Error::IllConditioned { .. }
            | Error::Singular { .. }
            | Error::ZeroLengthCable { .. }
            | Error::NonFiniteResult { .. },
        ) => return Ok(f64::NEG_INFINITY),
        Err(e) => return Err(e),
    };
    Ok(t.iter()
        .map(|&ti| (ti - b.tension_min).min(b.tension_max - ti))
        .fold(f64::INFINITY, f64::min))
}

/// The feasible yaw intervals `(lo, hi)` (rad, ascending) at position
/// `xyz` (m) within `bounds.search`. Empty when no yaw works.
///
/// Yaws where the structure matrix is singular (e.g. +-pi/2 at some
/// positions) are infeasible.
///
/// Errors: bad bounds ([`StaticBounds::validate`]), a position outside the
/// frame or non-finite.
pub fn yaw_range(robot: &Robot, xyz: [f64; 3], bounds: &StaticBounds) -> Result<Vec<(f64, f64)>> {
    bounds.validate()?;
    let pose = |d: f64| PoseVector::new(xyz[0], xyz[1], xyz[2], d);
    robot.check_pose("xyz", &pose(bounds.search.0))?;
    let m = |d: f64| Ok(margin(robot, &pose(d), bounds)? >= 0.0);
    feasible_intervals(bounds.search, yaw_cells(bounds), m)
}

/// The intervals `(lo, hi)` (ascending) of `search` where `ok` holds: `ok`
/// is evaluated on a scan of `cells` equal cells, and each change between
/// neighbours is bisected to full double precision, keeping the feasible
/// side. The yaw ranges of the pair and the level statics share it.
pub(crate) fn feasible_intervals(
    search: (f64, f64),
    cells: usize,
    mut ok: impl FnMut(f64) -> Result<bool>,
) -> Result<Vec<(f64, f64)>> {
    let (lo, hi) = search;
    let at = |k: usize| lo + (hi - lo) * (k as f64 / cells as f64);
    let mut out = Vec::new();
    let mut prev_d = lo;
    let mut prev_ok = ok(lo)?;
    let mut open = prev_ok.then_some(lo);
    for k in 1..=cells {
        let d = at(k);
        let now = ok(d)?;
        if now != prev_ok {
            // The edge lies in (prev_d, d]: bisect, keeping the feasible side.
            let (mut a, mut b) = (prev_d, d);
            loop {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                if ok(mid)? == prev_ok {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            if now {
                open = Some(b);
            } else if let Some(start) = open.take() {
                out.push((start, a));
            }
        }
        prev_d = d;
        prev_ok = now;
    }
    if let Some(start) = open {
        out.push((start, hi));
    }
    Ok(out)
}

/// Cells of the yaw scan of `bounds.search`: [`YAW_BRACKETS`], or more so
/// that none is wider than [`YAW_CELL`] (at most 2048 for a 2 pi search).
pub fn yaw_cells(bounds: &StaticBounds) -> usize {
    let (lo, hi) = bounds.search;
    YAW_BRACKETS.max(((hi - lo) / YAW_CELL).ceil() as usize)
}

/// The feasible yaw nearest to `delta` (rad) at `xyz`: `delta` itself when
/// it is feasible, else the closest edge of [`yaw_range`]; `None` when no
/// yaw in the search works.
pub fn nearest_feasible_yaw(
    robot: &Robot,
    xyz: [f64; 3],
    delta: f64,
    bounds: &StaticBounds,
) -> Result<Option<f64>> {
    let ranges = yaw_range(robot, xyz, bounds)?;
    Ok(nearest_in(&ranges, delta))
}

/// The point of the union of `ranges` nearest to `x`.
pub(crate) fn nearest_in(ranges: &[(f64, f64)], x: f64) -> Option<f64> {
    ranges
        .iter()
        .map(|&(a, b)| x.clamp(a, b))
        .min_by(|p, q| (p - x).abs().total_cmp(&(q - x).abs()))
}

/// The intersection of two sorted lists of disjoint intervals.
pub(crate) fn intersect(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for &(a0, a1) in a {
        for &(b0, b1) in b {
            let (lo, hi) = (a0.max(b0), a1.min(b1));
            if lo <= hi {
                out.push((lo, hi));
            }
        }
    }
    out
}

/// Workspace of a grid of positions: see [`workspace`].
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceMap {
    /// Grid x values, m.
    pub x: Vec<f64>,
    /// Grid y values, m.
    pub y: Vec<f64>,
    /// Grid z values, m.
    pub z: Vec<f64>,
    /// Total width of the feasible yaw intervals at each point, rad, in
    /// `x`-major order (`index = (i * y.len() + j) * z.len() + k`).
    pub yaw_width: Vec<f64>,
    /// Whether yaw 0 is feasible at each point (same order).
    pub feasible_at_zero: Vec<bool>,
}

impl WorkspaceMap {
    /// Fraction of grid points where some yaw of the search is feasible.
    pub fn feasible_fraction(&self) -> f64 {
        let n = self.yaw_width.len();
        self.yaw_width.iter().filter(|&&w| w > 0.0).count() as f64 / n as f64
    }
}

/// Largest number of grid points [`workspace`] evaluates.
pub const MAX_WORKSPACE_POINTS: usize = 1_000_000;

/// The number of points of the grid `x * y * z`: an
/// [`Error::InvalidArgument`] when it is empty or has more than
/// [`MAX_WORKSPACE_POINTS`].
pub fn grid_size(x: &[f64], y: &[f64], z: &[f64]) -> Result<usize> {
    let n = x
        .len()
        .checked_mul(y.len())
        .and_then(|n| n.checked_mul(z.len()))
        .filter(|&n| n <= MAX_WORKSPACE_POINTS)
        .ok_or_else(|| {
            Error::invalid(
                "grid",
                format!("{} x {} x {}", x.len(), y.len(), z.len()),
                format!("at most {MAX_WORKSPACE_POINTS} points"),
            )
        })?;
    if n == 0 {
        return Err(Error::invalid(
            "grid",
            "empty",
            "x, y and z need >= 1 value each",
        ));
    }
    Ok(n)
}

/// The static workspace on the grid `x * y * z` (m): yaw-range width and
/// feasibility at yaw 0 at every point. A point outside the frame gives
/// [`Error::OutsideFrame`]; more than [`MAX_WORKSPACE_POINTS`] points an
/// [`Error::InvalidArgument`].
pub fn workspace(
    robot: &Robot,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    bounds: &StaticBounds,
) -> Result<WorkspaceMap> {
    bounds.validate()?;
    let n = grid_size(x, y, z)?;
    let mut yaw_width = Vec::with_capacity(n);
    let mut feasible_at_zero = Vec::with_capacity(n);
    let mut poller = crate::interrupt::Poller::default();
    for &xi in x {
        for &yj in y {
            for &zk in z {
                poller.tick(yaw_cells(bounds), "workspace")?;
                let r = yaw_range(robot, [xi, yj, zk], bounds)?;
                yaw_width.push(r.iter().map(|(a, b)| b - a).sum());
                feasible_at_zero
                    .push(margin(robot, &PoseVector::new(xi, yj, zk, 0.0), bounds)? >= 0.0);
            }
        }
    }
    Ok(WorkspaceMap {
        x: x.to_vec(),
        y: y.to_vec(),
        z: z.to_vec(),
        yaw_width,
        feasible_at_zero,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    fn paper_1a() -> [f64; 3] {
        [0.16, 0.86, 0.25]
    }

    #[test]
    fn edges_are_roots_of_the_binding_tension() {
        let robot = Robot::paper();
        for (xyz, b) in [
            (
                paper_1a(),
                StaticBounds {
                    tension_min: 0.5,
                    ..Default::default()
                },
            ),
            (
                [0.34, 0.32, 0.25],
                StaticBounds {
                    payload: 0.25,
                    tension_min: 0.5,
                    ..Default::default()
                },
            ),
            (
                [0.2, 0.3, 0.4],
                StaticBounds {
                    tension_min: 0.3,
                    tension_max: 8.0,
                    ..Default::default()
                },
            ),
        ] {
            let r = yaw_range(&robot, xyz, &b).unwrap();
            assert!(!r.is_empty());
            for &(lo, hi) in &r {
                assert!(lo <= hi);
                for (edge, is_search_end) in [(lo, lo == b.search.0), (hi, hi == b.search.1)] {
                    let q = |d: f64| Vector4::new(xyz[0], xyz[1], xyz[2], d);
                    // Inside at the edge, outside 1e-9 rad beyond it.
                    assert!(margin(&robot, &q(edge), &b).unwrap() >= 0.0);
                    if !is_search_end {
                        let out = if edge == lo { edge - 1e-9 } else { edge + 1e-9 };
                        assert!(margin(&robot, &q(out), &b).unwrap() < 0.0, "{edge}");
                        // The binding tension equals its bound there.
                        assert!(margin(&robot, &q(edge), &b).unwrap().abs() < 1e-9);
                    }
                }
            }
            // A dense scan agrees with the intervals away from their edges.
            for k in 0..=2000 {
                let d = b.search.0 + (b.search.1 - b.search.0) * k as f64 / 2000.0;
                let inside = r.iter().any(|&(a, c)| d >= a && d <= c);
                let m = margin(&robot, &Vector4::new(xyz[0], xyz[1], xyz[2], d), &b).unwrap();
                if m.abs() > 1e-9 {
                    assert_eq!(inside, m >= 0.0, "delta {d}");
                }
            }
        }
    }

    #[test]
    fn paper_waypoint_1a_is_infeasible_at_its_yaw() {
        let robot = Robot::paper();
        let b = StaticBounds {
            tension_min: 0.5,
            ..Default::default()
        };
        let d = nearest_feasible_yaw(&robot, paper_1a(), (-9f64).to_radians(), &b)
            .unwrap()
            .unwrap();
        assert!((d.to_degrees() - 0.7).abs() < 0.1, "{}", d.to_degrees());
    }

    #[test]
    fn bad_bounds_are_typed_errors() {
        let robot = Robot::paper();
        let base = StaticBounds::default();
        for (b, field) in [
            (
                StaticBounds {
                    tension_min: 2.0,
                    tension_max: 1.0,
                    ..base
                },
                "tension_min",
            ),
            (
                StaticBounds {
                    tension_min: f64::NAN,
                    ..base
                },
                "tension_min",
            ),
            (
                StaticBounds {
                    tension_max: f64::NAN,
                    ..base
                },
                "tension_max",
            ),
            (
                StaticBounds {
                    search: (0.2, 0.2),
                    ..base
                },
                "search",
            ),
            (
                StaticBounds {
                    payload: -1.0,
                    ..base
                },
                "payload",
            ),
        ] {
            let e = yaw_range(&robot, [0.6, 0.6, 0.3], &b).unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
        }
        assert!(matches!(
            yaw_range(&robot, [1.6, 0.6, 0.3], &base),
            Err(Error::OutsideFrame { .. })
        ));
        assert!(workspace(&robot, &[0.5; 1000], &[0.5; 1000], &[0.5; 2], &base).is_err());
    }

    #[test]
    fn wide_searches_scan_fine_cells_and_singular_yaws_are_infeasible() {
        let robot = Robot::paper();
        let b = |search| StaticBounds {
            payload: 0.1,
            tension_min: 0.3,
            search,
            ..Default::default()
        };
        for xyz in [[0.35, 0.8, 0.45], [0.7, 0.45, 0.25]] {
            // Every yaw reported feasible is, on a fine check of the whole search.
            for search in [
                (-3.1, 3.1),
                (-1.0, 5.2),
                (-std::f64::consts::PI, std::f64::consts::PI),
            ] {
                let bounds = b(search);
                let r = yaw_range(&robot, xyz, &bounds).unwrap();
                for k in 0..=20_000 {
                    let d = search.0 + (search.1 - search.0) * k as f64 / 20_000.0;
                    let inside = r.iter().any(|&(a, c)| a <= d && d <= c);
                    let ok = margin(&robot, &Vector4::new(xyz[0], xyz[1], xyz[2], d), &bounds)
                        .unwrap()
                        >= 0.0;
                    // Edges are exact; only cells narrower than 3 mrad may hide a pair of edges.
                    if inside != ok {
                        let near = r
                            .iter()
                            .any(|&(a, c)| (d - a).abs() < 1e-6 || (d - c).abs() < 1e-6);
                        assert!(near, "{xyz:?} {search:?}: yaw {d} inside {inside} ok {ok}");
                    }
                }
            }
        }
        // Wider than one period: refused, naming the search.
        for search in [(-1700.0, 1700.0), (0.0, 7.0)] {
            let e = yaw_range(&robot, [0.6, 0.6, 0.3], &b(search)).unwrap_err();
            assert!(
                matches!(e, Error::InvalidArgument { ref field, .. } if field == "search"),
                "{e:?}"
            );
        }
    }

    #[test]
    fn workspace_map_agrees_with_yaw_range() {
        let robot = Robot::paper();
        let b = StaticBounds {
            payload: 0.25,
            tension_min: 0.5,
            ..Default::default()
        };
        let x = [0.15, 0.4, 0.6, 0.9];
        let y = [0.2, 0.6, 1.0];
        let map = workspace(&robot, &x, &y, &[0.25], &b).unwrap();
        assert_eq!(map.yaw_width.len(), 12);
        for (i, &xi) in x.iter().enumerate() {
            for (j, &yj) in y.iter().enumerate() {
                let k = i * y.len() + j;
                let r = yaw_range(&robot, [xi, yj, 0.25], &b).unwrap();
                let w: f64 = r.iter().map(|(a, c)| c - a).sum();
                assert_eq!(map.yaw_width[k], w);
                let t =
                    static_tensions(&robot, &Vector4::new(xi, yj, 0.25, 0.0), 0.25.into()).unwrap();
                assert_eq!(map.feasible_at_zero[k], t.min() >= 0.5);
            }
        }
        let f = map.feasible_fraction();
        assert!(f > 0.0 && f <= 1.0);
    }
}
