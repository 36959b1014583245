//! What a run returns: its log, slack record and summary.

use serde::{Deserialize, Serialize};

use super::period::Tick;
use crate::integrate::State;
use crate::model::sizes::{DOF, PAIRS};

/// The per-step log of a run: one row per control step, taken at the
/// control instant `t_k = k dt`. Vector quantities are flat, row-major, four
/// values per row. Storage is allocated once, before the run.
///
/// `tension` is, per pair, the minimum over the substep starts of the step
/// (each evaluated under the step's held torque); with one substep it is the
/// tension at the control instant just after the new torque is applied.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Log {
    /// Time t_k, s.
    pub t: Vec<f64>,
    /// Plant pose Q, m and rad.
    pub q: Vec<f64>,
    /// Plant pose rate Q', m/s and rad/s.
    pub qd: Vec<f64>,
    /// Reference pose Q*, m and rad.
    pub q_ref: Vec<f64>,
    /// Measured drum angles alpha, rad.
    pub alpha: Vec<f64>,
    /// Reference drum angles alpha* = IK(Q*) of the controller's model, rad.
    pub alpha_ref: Vec<f64>,
    /// Torques tau held over the step, N m.
    pub tau: Vec<f64>,
    /// Feedforward part of tau, N m.
    pub tau_ff: Vec<f64>,
    /// Feedback part of tau, N m.
    pub tau_fb: Vec<f64>,
    /// Pair tensions (minimum over the step's substep starts), N.
    pub tension: Vec<f64>,
    /// Payload mass carried by the plant, kg.
    pub payload: Vec<f64>,
    /// Segment index of the reference.
    pub segment: Vec<usize>,
}

impl Log {
    /// Bytes of one row: 38 floats (the time, three pose vectors, six
    /// pair vectors and the payload) and a segment index.
    pub const ROW_BYTES: usize = (2 + 3 * DOF + 6 * PAIRS) * 8 + std::mem::size_of::<usize>();

    pub(crate) fn with_capacity(rows: usize) -> Self {
        let pose = || Vec::with_capacity(DOF * rows);
        let pair = || Vec::with_capacity(PAIRS * rows);
        Log {
            t: Vec::with_capacity(rows),
            q: pose(),
            qd: pose(),
            q_ref: pose(),
            alpha: pair(),
            alpha_ref: pair(),
            tau: pair(),
            tau_ff: pair(),
            tau_fb: pair(),
            tension: pair(),
            payload: Vec::with_capacity(rows),
            segment: Vec::with_capacity(rows),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the log has no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub(crate) fn push(&mut self, t: f64, x: &State, tick: &Tick) {
        let c = &tick.control;
        self.t.push(t);
        for (dst, src) in [
            (&mut self.q, &x.q),
            (&mut self.qd, &x.qd),
            (&mut self.q_ref, &c.reference.q),
            (&mut self.alpha, &tick.alpha),
            (&mut self.alpha_ref, &c.alpha_ref),
            (&mut self.tau, &c.tau),
            (&mut self.tau_ff, &c.tau_ff),
            (&mut self.tau_fb, &c.tau_fb),
            (&mut self.tension, &tick.min_tension),
        ] {
            dst.extend_from_slice(src.as_slice());
        }
        self.payload.push(c.reference.payload.mass);
        self.segment.push(c.reference.segment);
    }
}

/// A time interval during which one pair was slack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlackInterval {
    /// Pair index, 0-based.
    pub pair: usize,
    /// First substep start at which the pair was slack, s.
    pub start: f64,
    /// First later substep start at which it was taut again, or the end of
    /// the run, s.
    pub end: f64,
    /// Lowest tension seen in the interval, N.
    pub min_tension: f64,
    /// Segment of the reference at `start`.
    pub segment: usize,
}

/// Where a run stopped on slack ([`OnSlack::Stop`](crate::sim::OnSlack::Stop)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlackStop {
    /// Time of the first slack substep start, s.
    pub time: f64,
    /// The slack pair (the lowest, if several), 0-based.
    pub pair: usize,
    /// Its tension, N.
    pub tension: f64,
    /// Segment of the reference at that time.
    pub segment: usize,
}

/// Figures of one segment of a run, or of the whole run.
///
/// Tracking errors are `Q - Q*` at the control instants; tensions are the
/// substep-start evaluations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentSummary {
    /// Control steps run in the segment.
    pub steps: usize,
    /// Time spent in the segment, s (`steps * dt`).
    pub duration: f64,
    /// max |e_x|, m.
    pub max_error_x: f64,
    /// max |e_y|, m.
    pub max_error_y: f64,
    /// max |e_z|, m.
    pub max_error_z: f64,
    /// max |e_delta|, rad.
    pub max_error_delta: f64,
    /// max |(e_x, e_y, e_z)|, m.
    pub max_error_3d: f64,
    /// Lowest pair tension, N (`None` when no step ran).
    pub min_tension: Option<f64>,
    /// Highest pair tension, N (`None` when no step ran).
    pub max_tension: Option<f64>,
    /// Time with at least one pair slack, s (substeps counted).
    pub slack_time: f64,
    /// Lowest reference Z acceleration, m/s^2 (`None` when no step ran).
    pub min_ref_accel_z: Option<f64>,
    /// Slack intervals that start in the segment (all of them for the run).
    pub slack_intervals: Vec<SlackInterval>,
}

/// Summary of a run: per segment and overall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The whole run.
    pub overall: SegmentSummary,
    /// One entry per segment of the reference.
    pub segments: Vec<SegmentSummary>,
    /// Where the run stopped on slack, if it did.
    pub stopped: Option<SlackStop>,
    /// Control period, s.
    pub dt: f64,
    /// RK4 substeps per control period.
    pub substeps: usize,
    /// Slack threshold, N.
    pub slack_threshold: f64,
}

/// What [`simulate`](crate::sim::simulate) returns.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// Figures per segment and overall.
    pub summary: Summary,
    /// The per-step log, when [`SimOptions::keep_log`](crate::sim::SimOptions::keep_log) is set.
    pub log: Option<Log>,
    /// Plant state at `final_time`.
    pub final_state: State,
    /// End of the last control step run, s.
    pub final_time: f64,
    /// What a run on the elastic plant adds (roll, pitch, cable tensions,
    /// slack per cable); `None` on other plants.
    pub elastic: Option<Box<crate::sim::elastic::ElasticParts>>,
}
