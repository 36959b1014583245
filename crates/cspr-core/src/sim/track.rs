//! Closed-loop tracking of a sampled reference by any [`CableRobot`] on
//! its elastic plant ([`GeneralElasticPlant`]): a [`TorqueController`] at
//! the reference's sample period with zero-order hold on the torques, the
//! plant integrated by RK4 with `substeps` steps per period.
//!
//! Before the run every reference sample is checked: the wrench
//! `M ẍ* + C + G` it needs must have a tension distribution within the
//! cables' `f_min` and `f_max` (max-min margin >= 0); else the run is
//! refused with [`Error::WrenchInfeasible`] naming the sample, its pose
//! and the margin. With `settle` the plant starts at rest at its elastic
//! equilibrium near the first reference pose, the winches held at the
//! angles whose rest lengths equal the cable lengths there
//! ([`GeneralElasticModel::unstretched_angles`]); without it, at rest at
//! the first reference pose at those angles (the cables unstretched).
//!
//! Row `k` of the result is the control instant `t_k = k dt`: the state
//! the controller reads there and the torque it holds over the next
//! period; N rows for N samples, N − 1 periods. A cable is slack at a
//! substep start where its tension is below its `f_min` (the plant's
//! tensions at the first stage of each RK4 step), as the paper robot's
//! slack of [`crate::sim`].

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::control::computed_torque::pose_error;
use crate::control::general::{Target, TorqueController};
use crate::dynamics::inverse::Motion;
use crate::dynamics::platform::ExternalLoad;
use crate::elastic::general::{GeneralElasticModel, GeneralElasticPlant};
use crate::error::{check_at_most, check_len, check_non_negative, check_positive, Error, Result};
use crate::limits::{MAX_LOG_BYTES, MAX_SUBSTEPS};
use crate::model::platform::SPATIAL_DOF;
use crate::model::{CableRobot, PlatformKind, Pose};
use crate::statics::distribution::{Method, Problem, TensionSolver};

/// Default control period, s (1 kHz).
pub const DEFAULT_TRACK_DT: f64 = 1e-3;

/// Default RK4 steps of the plant per control period (1e-4 s each at 1 kHz).
pub const DEFAULT_TRACK_SUBSTEPS: usize = 10;

/// Options of [`track`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOptions {
    /// Control period and the reference's sample period, s (> 0). Default
    /// [`DEFAULT_TRACK_DT`].
    pub dt: f64,
    /// Plant RK4 steps per period (1 ..= [`MAX_SUBSTEPS`]). Default
    /// [`DEFAULT_TRACK_SUBSTEPS`].
    pub substeps: usize,
    /// Start at the elastic equilibrium (module docs). Default true.
    pub settle: bool,
    /// Start with the winches at the angles whose rest lengths the
    /// tensions that hold the weight at the first reference pose (the
    /// closed form where every `f_max` is finite, else min-norm)
    /// stretch to the cable lengths there, rather than the unstretched
    /// angles: a fully constrained robot then starts pretensioned, at
    /// (with `settle`) an equilibrium at that pose. Default false.
    pub pretension: bool,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            dt: DEFAULT_TRACK_DT,
            substeps: DEFAULT_TRACK_SUBSTEPS,
            settle: true,
            pretension: false,
        }
    }
}

/// An interval during which one cable was below its `f_min`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackSlack {
    /// Cable index, 0-based.
    pub cable: usize,
    /// First substep start at which it was below `f_min`, s.
    pub start: f64,
    /// First later substep start at which it was not, or the end, s.
    pub end: f64,
    /// Lowest tension in the interval, N.
    pub min_tension: f64,
}

/// The summary numbers of a [`TrackResult`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackSummary {
    /// Largest position error |p* − p| over the rows, m.
    pub max_position_error: f64,
    /// Largest orientation error |log(R* Rᵀ)| over the rows, rad (0 for a
    /// point or planar platform).
    pub max_orientation_error: f64,
    /// Smallest cable tension over the substep starts, N.
    pub min_tension: f64,
    /// The cable of `min_tension`.
    pub min_tension_cable: usize,
    /// Number of slack intervals.
    pub slack_intervals: usize,
}

/// What [`track`] returns (module docs for the rows).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackResult {
    /// Control instants, s (N).
    pub time: Vec<f64>,
    /// Plant pose, N x P.
    pub pose: DMatrix<f64>,
    /// Plant twist, N x n (m/s, rad/s, world axes).
    pub twist: DMatrix<f64>,
    /// Cable tensions, N x m, N.
    pub cable_tension: DMatrix<f64>,
    /// Winch angles, N x k, rad (> 0 pays out).
    pub winch_angle: DMatrix<f64>,
    /// Winch torques held over the next period, N x k, N m (> 0 reels in).
    pub winch_torque: DMatrix<f64>,
    /// Position error |p* − p|, m (N).
    pub position_error: Vec<f64>,
    /// Orientation error |log(R* Rᵀ)|, rad (N).
    pub orientation_error: Vec<f64>,
    /// Slack intervals, by start time then cable.
    pub slack: Vec<TrackSlack>,
    /// The summary.
    pub summary: TrackSummary,
}

/// Checks that every sample of `q`, `qd`, `qdd` (N x P, N x n, N x n) has
/// a feasible tension distribution for the wrench it needs carrying
/// `payload` (kg), within the robot's force limits.
///
/// Errors: [`Error::WrenchInfeasible`] naming `reference sample k`, its
/// pose and its max-min margin (< 0); a bad pose.
pub fn check_reference(
    robot: &CableRobot,
    q: &DMatrix<f64>,
    qd: &DMatrix<f64>,
    qdd: &DMatrix<f64>,
    payload: f64,
) -> Result<()> {
    let (p, n) = (robot.kind().pose_size(), robot.dof());
    check_len("q columns", q.ncols(), p)?;
    check_len("qd columns", qd.ncols(), n)?;
    check_len("qdd columns", qdd.ncols(), n)?;
    check_len("qd rows", qd.nrows(), q.nrows())?;
    check_len("qdd rows", qdd.nrows(), q.nrows())?;
    let (f_min, f_max) = (robot.f_min(), robot.f_max());
    let mut solver = TensionSolver::new(Method::MaxMin);
    let mut w = DMatrix::zeros(n, robot.cable_count());
    let (mut row, mut twist, mut accel) = ([0.0; 7], [0.0; SPATIAL_DOF], [0.0; SPATIAL_DOF]);
    let load = ExternalLoad {
        wrench: None,
        payload,
    };
    for k in 0..q.nrows() {
        (0..p).for_each(|c| row[c] = q[(k, c)]);
        (0..n).for_each(|c| twist[c] = qd[(k, c)]);
        (0..n).for_each(|c| accel[c] = qdd[(k, c)]);
        let pose = Pose::from_slice_named(&format!("q[{k}]"), robot.kind(), &row[..p])?;
        let motion = Motion {
            pose,
            twist: &twist[..n],
            accel: &accel[..n],
        };
        let mut wrench = [0.0; SPATIAL_DOF];
        robot.required_wrench_into(&motion, &load, &mut wrench[..n])?;
        wrench[..n].iter_mut().for_each(|v| *v = -*v);
        robot.wrench_matrix_into(&pose, &mut w)?;
        let problem = Problem::new(
            w.as_view(),
            &wrench[..n],
            f_min.as_slice(),
            f_max.as_slice(),
        )?;
        let margin = solver.max_min_margin(&problem)?;
        if margin < 0.0 {
            return Err(Error::WrenchInfeasible {
                what: format!("reference sample {k}"),
                pose: pose.to_vec(),
                margin,
            });
        }
    }
    Ok(())
}

/// Runs `controller` on the elastic plant of `robot` carrying `payload`
/// (kg) along the reference `q`, `qd`, `qdd` (N x P, N x n, N x n,
/// sampled every `options.dt`; [`crate::trajectory::pose_move()`] makes
/// one). The controller is told the payload and reset first.
///
/// Errors: a reference that is refused before the run
/// ([`check_reference`]), fewer than two samples, bad options, a log
/// larger than [`MAX_LOG_BYTES`], those of the plant
/// ([`GeneralElasticModel::new`]: a cable without EA; a winch without
/// inertia) and of the controller at any step.
pub fn track(
    robot: &CableRobot,
    q: &DMatrix<f64>,
    qd: &DMatrix<f64>,
    qdd: &DMatrix<f64>,
    payload: f64,
    controller: &mut dyn TorqueController,
    options: &TrackOptions,
) -> Result<TrackResult> {
    check_non_negative("payload", payload)?;
    check_positive("dt", options.dt)?;
    check_positive("substeps", options.substeps as f64)?;
    check_at_most("substeps", options.substeps, MAX_SUBSTEPS, "substeps")?;
    let rows = q.nrows();
    if rows < 2 {
        return Err(Error::invalid(
            "q",
            format!("{rows} rows"),
            "needs at least 2 samples",
        ));
    }
    let (p, n, m, k) = (
        robot.kind().pose_size(),
        robot.dof(),
        robot.cable_count(),
        robot.winch_count(),
    );
    if controller.robot().cable_count() != m || controller.robot().kind() != robot.kind() {
        return Err(Error::invalid(
            "controller",
            controller.robot().name(),
            "is a controller of another robot",
        ));
    }
    let row_bytes = (p + n + m + 2 * k + 3) * std::mem::size_of::<f64>();
    check_at_most(
        "q rows",
        rows.saturating_mul(row_bytes),
        MAX_LOG_BYTES,
        "bytes of log",
    )?;
    check_reference(robot, q, qd, qdd, payload)?;
    let model = GeneralElasticModel::new(robot)?;
    let mut row = [0.0; 7];
    (0..p).for_each(|c| row[c] = q[(0, c)]);
    let start = Pose::from_slice_named("q[0]", robot.kind(), &row[..p])?;
    let angles = if options.pretension {
        pretensioned_angles(robot, &model, &start, payload)?
    } else {
        model.unstretched_angles(&start)?
    };
    let pose0 = if options.settle {
        model.equilibrium(&start, angles.as_slice(), payload)?.pose
    } else {
        start
    };
    let mut plant = GeneralElasticPlant::new(robot, &pose0, angles.as_slice(), payload)?;
    controller.reset();
    controller.set_payload(payload)?;
    let h = options.dt / options.substeps as f64;
    let mut out = TrackResult {
        time: Vec::with_capacity(rows),
        pose: DMatrix::zeros(rows, p),
        twist: DMatrix::zeros(rows, n),
        cable_tension: DMatrix::zeros(rows, m),
        winch_angle: DMatrix::zeros(rows, k),
        winch_torque: DMatrix::zeros(rows, k),
        position_error: Vec::with_capacity(rows),
        orientation_error: Vec::with_capacity(rows),
        slack: Vec::new(),
        summary: TrackSummary {
            max_position_error: 0.0,
            max_orientation_error: 0.0,
            min_tension: f64::INFINITY,
            min_tension_cable: 0,
            slack_intervals: 0,
        },
    };
    let f_min = robot.f_min();
    let mut open: Vec<Option<TrackSlack>> = vec![None; m];
    let mut tau = DVector::zeros(k);
    let mut tensions = DVector::zeros(m);
    let (mut twist, mut accel) = ([0.0; SPATIAL_DOF], [0.0; SPATIAL_DOF]);
    let mut e = [0.0; SPATIAL_DOF];
    let angles_at = p + n;
    let mut x = plant.state().clone();
    for j in 0..rows {
        let t = j as f64 * options.dt;
        (0..p).for_each(|c| row[c] = q[(j, c)]);
        (0..n).for_each(|c| twist[c] = qd[(j, c)]);
        (0..n).for_each(|c| accel[c] = qdd[(j, c)]);
        x.copy_from(plant.state());
        let target = Target {
            pose: &row[..p],
            twist: &twist[..n],
            accel: &accel[..n],
        };
        controller.torques_into(x.as_slice(), &target, tau.as_mut_slice())?;
        plant
            .model()
            .tensions_into(x.as_slice(), tensions.as_mut_slice())?;
        out.time.push(t);
        for c in 0..p {
            out.pose[(j, c)] = x[c];
        }
        for c in 0..n {
            out.twist[(j, c)] = x[p + c];
        }
        for c in 0..m {
            out.cable_tension[(j, c)] = tensions[c];
        }
        for c in 0..k {
            out.winch_angle[(j, c)] = x[angles_at + c];
            out.winch_torque[(j, c)] = tau[c];
        }
        let reference = Pose::from_slice_named("q", robot.kind(), &row[..p])?;
        let pose = Pose::from_slice_named("state", robot.kind(), &x.as_slice()[..p])?;
        pose_error(robot.kind(), &reference, &pose, &mut e);
        let translation = if robot.kind() == PlatformKind::Planar {
            2
        } else {
            3
        };
        let ep = e[..translation].iter().map(|v| v * v).sum::<f64>().sqrt();
        let er = if robot.kind() == PlatformKind::Spatial {
            e[3..6].iter().map(|v| v * v).sum::<f64>().sqrt()
        } else {
            0.0
        };
        out.position_error.push(ep);
        out.orientation_error.push(er);
        out.summary.max_position_error = out.summary.max_position_error.max(ep);
        out.summary.max_orientation_error = out.summary.max_orientation_error.max(er);
        if j + 1 == rows {
            break;
        }
        for s in 0..options.substeps {
            plant.step(tau.as_slice(), h)?;
            let ts = t + s as f64 * h;
            for (i, &f) in plant.step_tensions().iter().enumerate() {
                if f < out.summary.min_tension {
                    out.summary.min_tension = f;
                    out.summary.min_tension_cable = i;
                }
                let slack = f < f_min[i];
                match (&mut open[i], slack) {
                    (None, true) => {
                        open[i] = Some(TrackSlack {
                            cable: i,
                            start: ts,
                            end: ts,
                            min_tension: f,
                        })
                    }
                    (Some(iv), true) => iv.min_tension = iv.min_tension.min(f),
                    (Some(iv), false) => {
                        out.slack.push(TrackSlack { end: ts, ..*iv });
                        open[i] = None;
                    }
                    (None, false) => {}
                }
            }
        }
    }
    let t_end = (rows - 1) as f64 * options.dt;
    out.slack.extend(
        open.into_iter()
            .flatten()
            .map(|iv| TrackSlack { end: t_end, ..iv }),
    );
    out.slack
        .sort_by(|a, b| a.start.total_cmp(&b.start).then(a.cable.cmp(&b.cable)));
    out.summary.slack_intervals = out.slack.len();
    Ok(out)
}

/// The winch angles at which the min-norm tensions holding the weight
/// at `pose` stretch each cable to its length there (the mean over the
/// cables of a winch).
fn pretensioned_angles(
    robot: &CableRobot,
    model: &GeneralElasticModel,
    pose: &Pose,
    payload: f64,
) -> Result<DVector<f64>> {
    let w = robot.wrench_matrix(pose)?;
    let g = robot.gravity_wrench(pose, payload)?;
    let (f_min, f_max) = (robot.f_min(), robot.f_max());
    let problem = Problem::new(
        w.as_view(),
        g.as_slice(),
        f_min.as_slice(),
        f_max.as_slice(),
    )?;
    // Pott's closed form keeps the tensions near the middle of finite
    // bounds; where it finds none (or the bounds are open), min-norm.
    let f = match TensionSolver::new(Method::ClosedForm).solve(&problem) {
        Ok(d) if f_max.iter().all(|v| v.is_finite()) => d.tensions,
        _ => {
            TensionSolver::new(Method::MinNorm)
                .solve(&problem)?
                .tensions
        }
    };
    let lengths = robot.cable_lengths(pose)?;
    let k = robot.winch_count();
    let (mut angles, mut count) = (DVector::zeros(k), vec![0usize; k]);
    for (i, c) in robot.cables().iter().enumerate() {
        let rest = lengths[i] / (1.0 + f[i] / model.ea()[i]);
        let r = robot.winches()[c.winch].radius;
        angles[c.winch] += (rest - model.rest_lengths_at_zero()[i]) / r;
        count[c.winch] += 1;
    }
    for (a, &c) in angles.iter_mut().zip(&count) {
        if c > 0 {
            *a /= c as f64;
        }
    }
    Ok(angles)
}

#[cfg(test)]
#[path = "track_tests.rs"]
mod tests;
