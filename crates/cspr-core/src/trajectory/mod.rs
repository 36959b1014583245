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
//!
//! One file per idea: [`time_law`] (sigma(tau)), [`options`] (the planner's
//! option schema), [`path`] (the geometric path), [`segment`] (a path on a
//! time law with its duration), [`plan`] (segments joined into a reference)
//! [`feasibility`] (the report of static and reference tensions),
//! [`shaper`] (input shapers of the time law) and [`verify`] (rule
//! `level` verified in closed loop).

pub mod feasibility;
#[cfg(test)]
mod level_tests;
pub mod optimal;
pub mod options;
pub mod path;
pub mod plan;
pub mod pose_move;
pub mod segment;
pub mod shaper;
pub mod taut;
pub mod time_law;
pub mod verify;

use nalgebra::Vector4;

use crate::dynamics::Payload;
use crate::error::Result;
use crate::model::robot::Robot;

pub use feasibility::{Feasibility, RuleDurations, SegmentReport, WaypointReport};
pub use options::{DurationRule, PlannerOptions, Verify};
pub use path::{Corner, Path, PathPoint};
pub use plan::Plan;
pub use pose_move::{pose_move, MoveLaw, PoseMove};
pub use segment::Segment;
pub use shaper::{Shaper, ShaperKind};
pub use time_law::TimeLaw;
pub use verify::LevelChoice;

/// Horizontal (and vertical) distance below which two positions count as the
/// same, m. Below it in the horizontal, a segment is a straight (vertical)
/// line from `a` to `b`; below it in both, planning fails.
pub const SAME_POSITION: f64 = 1e-9;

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

/// Fixtures shared by the tests of the planner's files.
#[cfg(test)]
pub(crate) mod testing {
    pub use nalgebra::{Vector2, Vector4};

    pub use super::*;
    pub use crate::dynamics::Payload;
    pub use crate::model::robot::Robot;
    pub use crate::reference::Reference;

    pub fn opts() -> PlannerOptions {
        PlannerOptions::default()
    }

    pub fn v(x: f64, y: f64, z: f64, d: f64) -> Vector4<f64> {
        Vector4::new(x, y, z, d)
    }

    /// The paper's Figure 5 example move.
    pub fn fig5() -> (Vector4<f64>, Vector4<f64>) {
        (
            v(0.2, 0.23, 0.3, (-7f64).to_radians()),
            v(0.7, 0.72, 0.42, 10f64.to_radians()),
        )
    }

    /// Checks ends, documented corners, slopes and zero curvature there.
    pub fn check_geometry(a: Vector4<f64>, b: Vector4<f64>, o: &PlannerOptions) {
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

    pub fn paper_segment(law: TimeLaw) -> Segment {
        let (a, b) = fig5();
        let o = PlannerOptions {
            time_law: law,
            ..opts()
        };
        Segment::plan(&Robot::paper(), &a, &b, Payload::point(0.1), &o).unwrap()
    }
}
