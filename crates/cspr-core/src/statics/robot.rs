//! The statics of a [`CableRobot`] at its poses: tension distribution,
//! max-min tension, wrench feasibility of many poses and the workspace hull
//! (`docs/statics.md`).
//!
//! ```
//! use cspr_core::model::{CableRobot, Pose};
//! use cspr_core::nalgebra::{UnitQuaternion, Vector3};
//! use cspr_core::statics::distribution::Method;
//! use cspr_core::statics::robot::Load;
//! let r = CableRobot::builtin("ipanema1").unwrap();
//! let pose = Pose::spatial(Vector3::new(0.0, 0.0, 1.0), UnitQuaternion::identity());
//! // WireX's check: 5.5 N per cable at (0, 0, 1), zero wrench, f in [1, 10] N.
//! let load = Load { wrench: Some(vec![0.0; 6]), f_min: Some(vec![1.0; 8]), f_max: Some(vec![10.0; 8]), ..Load::default() };
//! let d = r.tension_distribution(&pose, &load, Method::ClosedForm).unwrap();
//! assert!(d.tensions.iter().all(|f| (f - 5.5).abs() < 1e-12));
//! ```

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::distribution::{Distribution, Method, Problem, TensionSolver};
use super::feasible::{feasibility, feasible_batch, Feasibility};
use super::hull::{workspace_hull_with, Hull, HullOptions};
use crate::error::{check_non_negative, Error, Result};
use crate::model::{CableRobot, PlatformKind, Pose};

/// What the cables hold at a pose, and within which bounds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Load {
    /// The external wrench on the platform (n entries, N and N m about the
    /// reference point; the tensions solve `W f + wrench = 0`), or `None`
    /// (the default): gravity, [`CableRobot::gravity_wrench`] with
    /// `payload`.
    pub wrench: Option<Vec<f64>>,
    /// Payload, kg (>= 0), when `wrench` is `None`. Default 0.
    pub payload: f64,
    /// Lowest tension of each cable (m entries), N; `None` (the default):
    /// the robot's cables' `f_min`.
    pub f_min: Option<Vec<f64>>,
    /// Highest tension of each cable (m entries), N; `None` (the default):
    /// the robot's cables' `f_max`.
    pub f_max: Option<Vec<f64>>,
}

impl Load {
    /// The bounds `(f_min, f_max)` for `robot`.
    fn bounds(&self, robot: &CableRobot) -> (Vec<f64>, Vec<f64>) {
        let pick = |given: &Option<Vec<f64>>, default: fn(&crate::model::Cable) -> f64| {
            given
                .clone()
                .unwrap_or_else(|| robot.cables().iter().map(default).collect())
        };
        (
            pick(&self.f_min, |c| c.f_min),
            pick(&self.f_max, |c| c.f_max),
        )
    }

    /// Checks the payload and the wrench's size for `robot`.
    fn validate(&self, robot: &CableRobot) -> Result<()> {
        check_non_negative("payload", self.payload)?;
        if let Some(w) = &self.wrench {
            if w.len() != robot.dof() {
                return Err(Error::WrongSize {
                    field: "wrench".into(),
                    expected: robot.dof(),
                    got: w.len(),
                });
            }
        }
        Ok(())
    }

    /// The external wrench at `pose` into `out` (n entries).
    fn wrench_into(&self, robot: &CableRobot, pose: &Pose, out: &mut [f64]) -> Result<()> {
        match &self.wrench {
            Some(w) => {
                out.copy_from_slice(w);
                Ok(())
            }
            None => robot.gravity_wrench_into(pose, self.payload, out),
        }
    }
}

/// The buffers of one pose's problem.
struct Buffers {
    w: DMatrix<f64>,
    wrench: Vec<f64>,
}

impl Buffers {
    fn new(robot: &CableRobot) -> Self {
        Buffers {
            w: DMatrix::zeros(robot.dof(), robot.cable_count()),
            wrench: vec![0.0; robot.dof()],
        }
    }

    fn fill(&mut self, robot: &CableRobot, pose: &Pose, load: &Load) -> Result<()> {
        robot.wrench_matrix_into(pose, &mut self.w)?;
        load.wrench_into(robot, pose, &mut self.wrench)
    }
}

impl CableRobot {
    /// The cable tensions (m, N) of `method` that hold `load` at `pose`.
    /// Errors as [`TensionSolver::solve_into`], and the pose's own
    /// (a cable of zero length, a pose of another kind).
    pub fn tension_distribution(
        &self,
        pose: &Pose,
        load: &Load,
        method: Method,
    ) -> Result<Distribution> {
        load.validate(self)?;
        let (f_min, f_max) = load.bounds(self);
        let mut b = Buffers::new(self);
        b.fill(self, pose, load)?;
        let p = Problem::new(b.w.as_view(), &b.wrench, &f_min, &f_max)?;
        TensionSolver::new(method).solve(&p)
    }

    /// The max-min tension at `pose`: the max-min margin
    /// ([`super::distribution`]), the largest smallest tension above
    /// `f_min` that holds `load` within `f_max`, N (`>= 0` iff feasible).
    pub fn max_min_tension(&self, pose: &Pose, load: &Load) -> Result<f64> {
        load.validate(self)?;
        let (f_min, f_max) = load.bounds(self);
        let mut b = Buffers::new(self);
        b.fill(self, pose, load)?;
        let p = Problem::new(b.w.as_view(), &b.wrench, &f_min, &f_max)?;
        TensionSolver::new(Method::MaxMin).max_min_margin(&p)
    }

    /// The wrench feasibility of every pose of `poses` with `method`
    /// ([`super::feasible`]), in parallel on rayon's current pool, in pose
    /// order and bit-identical whatever the thread count. A pose's error
    /// (a cable of zero length, a pose of another kind) is returned for
    /// the first such pose.
    pub fn wrench_feasible(
        &self,
        poses: &[Pose],
        load: &Load,
        method: Method,
    ) -> Result<Vec<Feasibility>> {
        load.validate(self)?;
        let (f_min, f_max) = load.bounds(self);
        feasible_batch(poses.len(), self.dof(), method, &f_min, &f_max, |k, b| {
            robot_fill(self, &poses[k], load, &mut b.wrench_matrix, &mut b.wrench)
        })
    }

    /// The hull of the wrench-feasible workspace at constant orientation
    /// `orientation` around `center` (m) with `method` ([`super::hull`]).
    /// A position where the pose is undefined (a cable of zero length)
    /// counts as infeasible. Planar robots have no 3-D hull
    /// ([`Error::InvalidArgument`]).
    pub fn workspace_hull(
        &self,
        center: [f64; 3],
        orientation: UnitQuaternion<f64>,
        load: &Load,
        method: Method,
        options: &HullOptions,
    ) -> Result<Hull> {
        load.validate(self)?;
        if self.kind() == PlatformKind::Planar {
            return Err(Error::invalid(
                "robot",
                self.name(),
                "a workspace hull needs a spatial or point robot (a planar robot's \
                 workspace is a region of the x-z plane)",
            ));
        }
        let (f_min, f_max) = load.bounds(self);
        // The bounds are checked once here, not at every pose.
        Problem::new(
            DMatrix::<f64>::zeros(self.dof(), self.cable_count()).as_view(),
            &vec![0.0; self.dof()],
            &f_min,
            &f_max,
        )?;
        let pose_at = |p: &[f64; 3]| {
            let x = Vector3::from(*p);
            match self.kind() {
                PlatformKind::Spatial => Pose::spatial(x, orientation),
                _ => Pose::point(x),
            }
        };
        let init = || {
            let mut solver = TensionSolver::new(method);
            solver.set_warm_start(false);
            (solver, Buffers::new(self), vec![0.0; self.cable_count()])
        };
        let test = |st: &mut (TensionSolver, Buffers, Vec<f64>), p: &[f64; 3]| {
            let (solver, b, scratch) = st;
            if b.fill(self, &pose_at(p), load).is_err() {
                return false;
            }
            Problem::new(b.w.as_view(), &b.wrench, &f_min, &f_max)
                .and_then(|q| feasibility(solver, &q, scratch))
                .is_ok_and(|f| f.feasible)
        };
        workspace_hull_with(center, options, init, test)
    }
}

fn robot_fill(
    robot: &CableRobot,
    pose: &Pose,
    load: &Load,
    w: &mut DMatrix<f64>,
    wrench: &mut [f64],
) -> Result<()> {
    robot.wrench_matrix_into(pose, w)?;
    load.wrench_into(robot, pose, wrench)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ipanema() -> CableRobot {
        CableRobot::builtin("ipanema1").unwrap()
    }

    fn wirex_load() -> Load {
        Load {
            wrench: Some(vec![0.0; 6]),
            f_min: Some(vec![1.0; 8]),
            f_max: Some(vec![10.0; 8]),
            ..Load::default()
        }
    }

    #[test]
    fn wirex_hull_through_the_robot() {
        let r = ipanema();
        let h = r
            .workspace_hull(
                [0.0, 0.0, 1.0],
                UnitQuaternion::identity(),
                &wirex_load(),
                Method::ClosedForm,
                &HullOptions::default(),
            )
            .unwrap();
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(h.volume, 5.731436529861277) < 1e-6, "{:.15}", h.volume);
        assert!(
            rel(h.surface, 17.789244457956457) < 1e-6,
            "{:.15}",
            h.surface
        );
    }

    #[test]
    fn gravity_is_the_default_wrench() {
        // With wrench None the tensions hold the robot's gravity wrench.
        let r = ipanema();
        let pose = Pose::spatial(Vector3::new(0.2, -0.1, 0.9), UnitQuaternion::identity());
        let load = Load {
            payload: 2.0,
            f_min: Some(vec![1.0; 8]),
            f_max: Some(vec![1000.0; 8]),
            ..Load::default()
        };
        let d = r
            .tension_distribution(&pose, &load, Method::MinNorm)
            .unwrap();
        let residual =
            r.wrench_matrix(&pose).unwrap() * &d.tensions + r.gravity_wrench(&pose, 2.0).unwrap();
        assert!(residual.amax() < 1e-8, "{residual}");
        let margin = r.max_min_tension(&pose, &load).unwrap();
        assert!(margin >= d.tensions.min() - 1.0 - 1e-8);
    }

    #[test]
    fn feasibility_of_poses_agrees_with_single_calls() {
        let r = ipanema();
        let poses: Vec<Pose> = (0..12)
            .map(|k| {
                let s = k as f64 / 11.0;
                Pose::spatial(
                    Vector3::new(-1.9 + 3.8 * s, 0.3, 1.0),
                    UnitQuaternion::identity(),
                )
            })
            .collect();
        let load = wirex_load();
        let batch = r.wrench_feasible(&poses, &load, Method::MaxMin).unwrap();
        for (pose, f) in poses.iter().zip(&batch) {
            assert_eq!(
                f.margin.to_bits(),
                r.max_min_tension(pose, &load).unwrap().to_bits()
            );
        }
        assert!(batch.iter().any(|f| f.feasible) && batch.iter().any(|f| !f.feasible));
    }

    #[test]
    fn bad_loads_are_typed_errors() {
        let r = ipanema();
        let pose = r.home();
        let load = Load {
            wrench: Some(vec![0.0; 5]),
            ..Load::default()
        };
        let e = r
            .tension_distribution(&pose, &load, Method::MinNorm)
            .unwrap_err();
        assert!(
            matches!(e, Error::WrongSize { ref field, .. } if field == "wrench"),
            "{e:?}"
        );
        let load = Load {
            payload: -1.0,
            ..Load::default()
        };
        assert!(r.max_min_tension(&pose, &load).is_err());
        let load = Load {
            f_min: Some(vec![5.0; 8]),
            f_max: Some(vec![1.0; 8]),
            ..Load::default()
        };
        let e = r
            .workspace_hull(
                [0.0, 0.0, 1.0],
                UnitQuaternion::identity(),
                &load,
                Method::MaxMin,
                &HullOptions::default(),
            )
            .unwrap_err();
        assert!(e.to_string().contains("f_min[0]"), "{e}");
        let planar = CableRobot::builtin("example_point_xz").unwrap();
        let e = planar
            .workspace_hull(
                [0.0; 3],
                UnitQuaternion::identity(),
                &Load::default(),
                Method::MaxMin,
                &HullOptions::default(),
            )
            .unwrap_err();
        assert!(e.to_string().contains("planar"), "{e}");
    }
}
