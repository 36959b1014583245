//! The running bookkeeping of a run: per-segment figures and slack intervals.

use super::log::{Log, SegmentSummary, SimResult, SlackInterval, SlackStop, Summary};
use super::options::{OnSlack, SimOptions};
use super::period::Tick;
use crate::dynamics::slack_mask;
use crate::error::{Error, Result};
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, PoseVector, PAIRS};
use crate::reference::RefSample;

/// Running figures of one segment.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Acc {
    steps: usize,
    max_err: PoseVector,
    max_err_3d: f64,
    min_t: f64,
    max_t: f64,
    slack_substeps: usize,
    min_az: f64,
}

impl Default for Acc {
    fn default() -> Self {
        Acc {
            steps: 0,
            max_err: PoseVector::zeros(),
            max_err_3d: 0.0,
            min_t: f64::INFINITY,
            max_t: f64::NEG_INFINITY,
            slack_substeps: 0,
            min_az: f64::INFINITY,
        }
    }
}

impl Acc {
    fn step(&mut self, x: &State, r: &RefSample) {
        let e = x.q - r.q;
        self.steps += 1;
        self.max_err = self.max_err.sup(&e.abs());
        self.max_err_3d = self.max_err_3d.max(e.xyz().norm());
        self.min_az = self.min_az.min(r.qdd.z);
    }

    fn merge(&mut self, o: &Acc) {
        self.steps += o.steps;
        self.max_err = self.max_err.sup(&o.max_err);
        self.max_err_3d = self.max_err_3d.max(o.max_err_3d);
        self.min_t = self.min_t.min(o.min_t);
        self.max_t = self.max_t.max(o.max_t);
        self.slack_substeps += o.slack_substeps;
        self.min_az = self.min_az.min(o.min_az);
    }

    fn finish(
        &self,
        dt: f64,
        substeps: usize,
        slack_intervals: Vec<SlackInterval>,
    ) -> SegmentSummary {
        let ran = |v: f64| (self.steps > 0).then_some(v);
        SegmentSummary {
            steps: self.steps,
            duration: self.steps as f64 * dt,
            max_error_x: self.max_err.x,
            max_error_y: self.max_err.y,
            max_error_z: self.max_err.z,
            max_error_delta: self.max_err.w,
            max_error_3d: self.max_err_3d,
            min_tension: ran(self.min_t),
            max_tension: ran(self.max_t),
            slack_time: self.slack_substeps as f64 * dt / substeps as f64,
            min_ref_accel_z: ran(self.min_az),
            slack_intervals,
        }
    }
}

/// Open slack intervals and the closed ones.
#[derive(Debug)]
pub(crate) struct SlackTracker {
    min: f64,
    open: [Option<SlackInterval>; PAIRS],
    closed: Vec<SlackInterval>,
    first: Option<SlackStop>,
}

impl SlackTracker {
    pub(crate) fn new(min: f64) -> Self {
        SlackTracker {
            min,
            open: [None; PAIRS],
            // Room for the usual few; more grows the list, only on slack.
            closed: Vec::with_capacity(64),
            first: None,
        }
    }

    /// Records the tensions at one substep start; returns whether any pair is slack.
    fn observe(&mut self, t: f64, tension: &PairVector, segment: usize) -> bool {
        let slack = slack_mask(tension, self.min);
        for (i, &is_slack) in slack.iter().enumerate() {
            match (&mut self.open[i], is_slack) {
                (Some(iv), true) => iv.min_tension = iv.min_tension.min(tension[i]),
                (None, true) => {
                    self.open[i] = Some(SlackInterval {
                        pair: i,
                        start: t,
                        end: t,
                        min_tension: tension[i],
                        segment,
                    })
                }
                (open @ Some(_), false) => {
                    let mut iv = open.take().expect("matched Some");
                    iv.end = t;
                    self.closed.push(iv);
                }
                (None, false) => {}
            }
        }
        let any = slack.iter().any(|&s| s);
        if any && self.first.is_none() {
            let (pair, tension) = crate::dynamics::min_tension(tension);
            self.first = Some(SlackStop {
                time: t,
                pair,
                tension,
                segment,
            });
        }
        any
    }

    /// Closes the open intervals at `t_end` and returns all, by start time then pair.
    fn finish(mut self, t_end: f64) -> (Vec<SlackInterval>, Option<SlackStop>) {
        for iv in self.open.iter_mut().filter_map(Option::take) {
            self.closed.push(SlackInterval { end: t_end, ..iv });
        }
        self.closed
            .sort_by(|a, b| a.start.total_cmp(&b.start).then(a.pair.cmp(&b.pair)));
        (self.closed, self.first)
    }
}

/// The running figures, slack record and log of one run, step by step.
pub(crate) struct Book {
    options: SimOptions,
    /// Control steps of the run.
    pub steps: usize,
    /// Control steps done.
    pub k: usize,
    /// End of the last step done, s.
    t: f64,
    /// Plant state now.
    pub x: State,
    log: Option<Log>,
    acc: Vec<Acc>,
    slack: SlackTracker,
    bad_segment: Option<usize>,
    poller: crate::interrupt::Poller,
}

impl Book {
    /// The bookkeeping of a run of `steps` control steps over `n_seg`
    /// segments from plant state `x`, with a log if `options` keep one.
    pub(crate) fn new(x: State, options: &SimOptions, steps: usize, n_seg: usize) -> Self {
        Book {
            options: *options,
            steps,
            k: 0,
            t: 0.0,
            x,
            log: options.keep_log.then(|| Log::with_capacity(steps)),
            acc: vec![Acc::default(); n_seg],
            slack: SlackTracker::new(options.slack_threshold),
            bad_segment: None,
            poller: crate::interrupt::Poller::default(),
        }
    }

    /// Control period, s.
    #[inline]
    pub fn dt(&self) -> f64 {
        self.options.dt
    }

    /// RK4 substeps per control period.
    #[inline]
    pub fn substeps(&self) -> usize {
        self.options.substeps
    }

    /// The start time of the next control step, or `None` when the run is
    /// over (every step done, or stopped on slack). Polls the interrupt hook.
    #[inline]
    pub fn next_step(&mut self) -> Result<Option<f64>> {
        let stopped = self.options.on_slack == OnSlack::Stop && self.slack.first.is_some();
        if self.k == self.steps || stopped {
            return Ok(None);
        }
        self.poller.tick(self.options.substeps, "simulate")?;
        Ok(Some(self.k as f64 * self.options.dt))
    }

    /// Records the pair tensions at one substep start `ts` (s) of segment `seg`.
    #[inline]
    pub fn observe(&mut self, ts: f64, tension: &PairVector, seg: usize) {
        let Some(a) = self.acc.get_mut(seg) else {
            self.bad_segment = Some(seg);
            return;
        };
        a.min_t = a.min_t.min(tension.min());
        a.max_t = a.max_t.max(tension.max());
        if self.slack.observe(ts, tension, seg) {
            a.slack_substeps += 1;
        }
    }

    /// Closes the step `out` of [`tick_plant`]: its figures, its log row,
    /// the new state, which must lie inside the frame of `model`.
    #[inline]
    pub fn end_step(&mut self, out: &Tick, model: &Robot) -> Result<()> {
        let t = self.k as f64 * self.options.dt;
        if let Some(seg) = self.bad_segment {
            return Err(Error::invalid(
                "reference.segment",
                seg,
                format!(
                    "the sample at t = {t} s names a segment beyond the reference's {}",
                    self.acc.len()
                ),
            ));
        }
        self.acc[out.control.reference.segment].step(&self.x, &out.control.reference);
        if let Some(log) = self.log.as_mut() {
            log.push(t, &self.x, out);
        }
        self.x = out.next;
        self.k += 1;
        self.t = self.k as f64 * self.options.dt;
        model.check_inside(self.t, &self.x.q)
    }

    /// The result of the run so far.
    pub fn finish(self) -> SimResult {
        let (dt, substeps) = (self.options.dt, self.options.substeps);
        let (intervals, first) = self.slack.finish(self.t);
        let mut overall = Acc::default();
        let segments = self
            .acc
            .iter()
            .enumerate()
            .map(|(s, a)| {
                overall.merge(a);
                let own = intervals
                    .iter()
                    .filter(|iv| iv.segment == s)
                    .copied()
                    .collect();
                a.finish(dt, substeps, own)
            })
            .collect();
        let summary = Summary {
            overall: overall.finish(dt, substeps, intervals),
            segments,
            stopped: if self.options.on_slack == OnSlack::Stop {
                first
            } else {
                None
            },
            dt,
            substeps,
            slack_threshold: self.options.slack_threshold,
        };
        SimResult {
            summary,
            log: self.log,
            final_state: self.x,
            final_time: self.t,
            elastic: None,
        }
    }
}
