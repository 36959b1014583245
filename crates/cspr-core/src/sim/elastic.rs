//! Closed-loop runs on the elastic plant: [`crate::sim::simulate_plant`]
//! with a recorder that logs roll, pitch and the eight cable tensions, and
//! tracks slack per cable.

use serde::{Deserialize, Deserializer, Serialize};

use crate::control::CascadePd;
use crate::dynamics::Payload;
use crate::elastic::cables::side;
use crate::elastic::plant::ElasticPlant;
use crate::error::Result;
use crate::integrate::State;
use crate::model::robot::Robot;
use crate::model::sizes::{PairVector, CABLES, DOF};
use crate::reference::Reference;
use crate::sim::{simulate_plant, Plant, SimOptions, SimResult};

/// `"upper"` or `"lower"` (an alias, so that serde does not borrow it
/// from the input).
pub type Side = &'static str;

/// A time interval during which one cable was slack.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CableSlack {
    /// Pair index, 0-based.
    pub pair: usize,
    /// `"upper"` or `"lower"`.
    #[serde(deserialize_with = "side_name")]
    pub side: Side,
    /// First substep start at which the cable was slack, s.
    pub start: f64,
    /// First later substep start at which it was taut again, or the end of the run, s.
    pub end: f64,
    /// Lowest tension in the interval, N.
    pub min_tension: f64,
}

/// `"upper"` or `"lower"`, read back as the names [`side`] gives.
fn side_name<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<&'static str, D::Error> {
    let name = String::deserialize(d)?;
    [side(0), side(1)]
        .into_iter()
        .find(|s| *s == name)
        .ok_or_else(|| {
            serde::de::Error::custom(format!("side must be upper or lower, got {name:?}"))
        })
}

/// Per-step log of what only the elastic plant has, one row per control step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ElasticLog {
    /// Roll and pitch at the control instant, rad, 2 per row.
    pub roll_pitch: Vec<f64>,
    /// Cable tensions, minimum over the step's substep starts, N, 8 per row
    /// (pair 1 upper, pair 1 lower, pair 2 upper, ...).
    pub cable_tension: Vec<f64>,
}

impl ElasticLog {
    /// Bytes of one row (roll, pitch and eight tensions), beside the
    /// [`crate::Log::ROW_BYTES`] of the run's own log: both count against
    /// the log limit ([`crate::limits::check_log`]).
    pub const ROW_BYTES: usize = 10 * 8;
}

/// The lowest natural frequency at one waypoint of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WaypointFrequency {
    /// Time the reference reaches the waypoint, s.
    pub time: f64,
    /// The reference pose there [x, y, z, delta].
    pub q: [f64; DOF],
    /// The payload there, kg.
    pub payload: f64,
    /// Lowest of the six natural frequencies (drums locked), Hz.
    pub frequency: f64,
}

/// What an elastic run adds to the [`crate::Summary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElasticSummary {
    /// Slack intervals per cable, by start time then cable.
    pub cable_slack: Vec<CableSlack>,
    /// Largest |roll| at the control instants, rad.
    pub max_roll: f64,
    /// Largest |pitch| at the control instants, rad.
    pub max_pitch: f64,
    /// The lowest natural frequency over the waypoints, Hz.
    pub lowest_frequency: Option<WaypointFrequency>,
    /// Per waypoint (the reference at each segment start and at the end).
    pub waypoint_frequencies: Vec<WaypointFrequency>,
    /// Highest natural frequency at the start (end-effector and drum-cable modes), Hz.
    pub highest_frequency: f64,
    /// RK4 step, s.
    pub timestep: f64,
}

/// What [`simulate_elastic`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct ElasticRun {
    /// The run as on any plant (`log.q` is the EE's x, y, z, yaw).
    pub result: SimResult,
    /// Roll, pitch and cable tensions per step, when the options keep the log.
    pub log: Option<ElasticLog>,
    /// Slack per cable, roll and pitch, natural frequencies.
    pub summary: ElasticSummary,
}

/// What an elastic run adds to its [`SimResult`] ([`SimResult::elastic`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ElasticParts {
    /// Roll, pitch and cable tensions per step, when the options keep the log.
    pub log: Option<ElasticLog>,
    /// Slack per cable, roll and pitch, natural frequencies.
    pub summary: ElasticSummary,
}

impl From<ElasticRun> for SimResult {
    /// The run's [`SimResult`] with the elastic log and summary in
    /// [`SimResult::elastic`].
    fn from(run: ElasticRun) -> SimResult {
        SimResult {
            elastic: Some(Box::new(ElasticParts {
                log: run.log,
                summary: run.summary,
            })),
            ..run.result
        }
    }
}

/// Wraps the plant to record what [`crate::sim::Log`] does not hold.
struct Recorder<'a> {
    plant: &'a mut ElasticPlant,
    log: Option<ElasticLog>,
    tension_min: f64,
    open: [Option<CableSlack>; CABLES],
    closed: Vec<CableSlack>,
    max_rp: [f64; 2],
}

impl Recorder<'_> {
    fn observe(&mut self, t: f64, tensions: &[f64; CABLES]) {
        for (j, &tj) in tensions.iter().enumerate() {
            let slack = tj <= self.tension_min;
            match (&mut self.open[j], slack) {
                (Some(iv), true) => iv.min_tension = iv.min_tension.min(tj),
                (None, true) => {
                    self.open[j] = Some(CableSlack {
                        pair: j / 2,
                        side: side(j),
                        start: t,
                        end: t,
                        min_tension: tj,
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
    }
}

impl Plant for Recorder<'_> {
    fn state(&self) -> Result<State> {
        self.plant.state()
    }

    fn drums(&self) -> Result<(PairVector, PairVector)> {
        self.plant.drums()
    }

    fn advance<F: FnMut(usize, &PairVector)>(
        &mut self,
        tau: &PairVector,
        payload: Payload,
        dt: f64,
        substeps: usize,
        mut observe: F,
    ) -> Result<()> {
        let (_, rp) = self.plant.pose();
        self.max_rp = [
            self.max_rp[0].max(rp[0].abs()),
            self.max_rp[1].max(rp[1].abs()),
        ];
        let h = dt / substeps as f64;
        let mut low = [f64::INFINITY; CABLES];
        for j in 0..substeps {
            self.plant.set_payload(payload)?;
            let t0 = self.plant.time();
            let t = self.plant.step(tau, h)?;
            for (l, v) in low.iter_mut().zip(&t) {
                *l = l.min(*v);
            }
            self.observe(t0, &t);
            observe(j, &PairVector::from_fn(|i, _| t[2 * i] + t[2 * i + 1]));
        }
        if let Some(log) = self.log.as_mut() {
            log.roll_pitch.extend_from_slice(&rp);
            log.cable_tension.extend_from_slice(&low);
        }
        Ok(())
    }
}

/// Simulates `controller` tracking `reference` on the elastic plant of
/// `robot`, which starts at the elastic equilibrium of the first reference
/// pose with the first payload (drums at IK, at rest). `options.initial` is
/// not used. The RK4 step `dt / substeps` is checked against the highest
/// natural frequency there ([`ElasticPlant::check_timestep`]).
///
/// A cable attachment that leaves the frame stops the run with
/// [`crate::Error::CableLeftFrame`] (the time and the cable). With the log
/// kept, both logs ([`crate::Log::ROW_BYTES`] + [`ElasticLog::ROW_BYTES`]
/// a row) must fit the log limit ([`crate::limits::check_log`]), checked
/// before anything is allocated ([`crate::Error::TooLarge`]).
pub fn simulate_elastic<R: Reference + ?Sized>(
    robot: &Robot,
    reference: &R,
    controller: &CascadePd,
    options: &SimOptions,
    progress: Option<&mut dyn FnMut(f64)>,
) -> Result<ElasticRun> {
    options.validate()?;
    let rows = crate::sim::step_count(reference.duration(), options.dt)?;
    if options.keep_log {
        // Both logs, checked before anything is allocated.
        let row_bytes = crate::Log::ROW_BYTES + ElasticLog::ROW_BYTES;
        crate::limits::check_log("dt", options.dt, rows, row_bytes)?;
    }
    let first = reference.sample(0.0);
    let mut plant = ElasticPlant::new(robot, &first.q, first.payload, true)?;
    let h = options.dt / options.substeps as f64;
    plant.check_timestep("dt / substeps", h, false)?;
    let highest_frequency = plant.highest_frequency(false)?;
    let mut rec = Recorder {
        plant: &mut plant,
        log: options.keep_log.then(|| ElasticLog {
            roll_pitch: Vec::with_capacity(2 * rows),
            cable_tension: Vec::with_capacity(8 * rows),
        }),
        tension_min: options.slack_threshold,
        open: [None; CABLES],
        closed: Vec::with_capacity(64),
        max_rp: [0.0; 2],
    };
    let result = simulate_plant(&mut rec, reference, controller, options, progress)?;
    let t_end = result.final_time;
    let Recorder {
        log,
        open,
        mut closed,
        max_rp,
        ..
    } = rec;
    closed.extend(
        open.into_iter()
            .flatten()
            .map(|iv| CableSlack { end: t_end, ..iv }),
    );
    closed.sort_by(|a, b| {
        a.start
            .total_cmp(&b.start)
            .then((a.pair, a.side).cmp(&(b.pair, b.side)))
    });
    let waypoint_frequencies = waypoints(robot, reference, &result)?;
    let lowest_frequency = waypoint_frequencies
        .iter()
        .copied()
        .min_by(|a, b| a.frequency.total_cmp(&b.frequency));
    Ok(ElasticRun {
        result,
        log,
        summary: ElasticSummary {
            cable_slack: closed,
            max_roll: max_rp[0],
            max_pitch: max_rp[1],
            lowest_frequency,
            waypoint_frequencies,
            highest_frequency,
            timestep: h,
        },
    })
}

/// The lowest natural frequency at the reference's waypoints: at each
/// segment start the run reached (the control instants `k dt` where the
/// reference's segment changes) and at the end. Read from the reference,
/// so that a run without its log reports the same waypoints.
fn waypoints<R: Reference + ?Sized>(
    robot: &Robot,
    reference: &R,
    result: &SimResult,
) -> Result<Vec<WaypointFrequency>> {
    let dt = result.summary.dt;
    let mut times = vec![0.0];
    let mut seg = reference.sample(0.0).segment;
    for k in 1..result.summary.overall.steps {
        let t = k as f64 * dt;
        let s = reference.sample(t).segment;
        if s != seg {
            times.push(t);
            seg = s;
        }
    }
    times.push(reference.duration());
    times
        .into_iter()
        .map(|t| {
            let s = reference.sample(t);
            let f = robot.natural_frequencies(&s.q, s.payload)?;
            Ok(WaypointFrequency {
                time: t,
                q: s.q.into(),
                payload: s.payload.mass,
                frequency: f[0],
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector4;

    #[test]
    fn waypoints_do_not_depend_on_the_log() {
        let robot = Robot::paper();
        let scenario =
            crate::Scenario::from_toml_str(include_str!("../../../../scenarios/short.toml"))
                .unwrap();
        let plan = scenario.plan(&robot).unwrap();
        let c = CascadePd::new(&robot, &crate::ControllerConfig::default()).unwrap();
        let run = |keep_log| {
            let o = SimOptions {
                keep_log,
                substeps: 10,
                ..Default::default()
            };
            simulate_elastic(&robot, &plan, &c, &o, None)
                .unwrap()
                .summary
        };
        let (with, without) = (run(true), run(false));
        assert_eq!(with.waypoint_frequencies.len(), plan.segments().len() + 1);
        assert_eq!(with.waypoint_frequencies, without.waypoint_frequencies);
        assert_eq!(with.lowest_frequency, without.lowest_frequency);
    }
    use crate::sim::testing::{pd, Wave};
    use crate::{Damping, Feedforward, MassModel};

    /// Largest |Q_elastic - Q_rigid| over the log of the demo wave in closed loop.
    fn closed_loop_gap(ea: f64) -> (f64, ElasticRun) {
        let robot = Robot::paper()
            .with_cable_elasticity(crate::CableElasticity::uniform(ea, 2.5))
            .unwrap();
        let wave = Wave::demo(Payload::point(0.1));
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let opts = SimOptions {
            substeps: 10,
            ..Default::default()
        };
        let run = simulate_elastic(&robot, &wave, &c, &opts, None).unwrap();
        let rigid = crate::sim::simulate(&robot, &wave, &c, &opts, None).unwrap();
        let (le, lr) = (
            run.result.log.as_ref().unwrap(),
            rigid.log.as_ref().unwrap(),
        );
        assert_eq!(le.len(), lr.len());
        let gap =
            le.q.iter()
                .zip(&lr.q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        (gap, run)
    }

    #[test]
    fn closed_loop_tends_to_the_rigid_plant() {
        let (g1, run) = closed_loop_gap(1e4);
        let (g10, _) = closed_loop_gap(1e5);
        eprintln!("closed-loop gap to the rigid plant: {g1:e} (EA 1e4), {g10:e} (EA 1e5)");
        assert!((5.0..20.0).contains(&(g1 / g10)), "{g1} {g10}");
        let n = run.result.log.as_ref().unwrap().len();
        let el = run.log.as_ref().unwrap();
        assert_eq!(el.roll_pitch.len(), 2 * n);
        assert_eq!(el.cable_tension.len(), 8 * n);
        let s = &run.summary;
        assert!(s.max_roll > 0.0 && s.max_pitch > 0.0, "{s:?}");
        let low = s.lowest_frequency.unwrap();
        assert!(low.frequency > 5.0 && low.frequency < 30.0, "{low:?}");
        assert_eq!(s.waypoint_frequencies.len(), 2);
    }

    #[test]
    fn leaving_the_frame_stops_with_time_and_cable() {
        // Full reel-in torque: the EE shoots up into the frame top.
        let robot = Robot::paper();
        let mut plant = ElasticPlant::new(&robot, &robot.home(), Payload::NONE, true).unwrap();
        let tau = Vector4::repeat(3.0);
        let mut err = None;
        for _ in 0..20000 {
            if let Err(e) = plant.step(&tau, 1e-4) {
                err = Some(e);
                break;
            }
        }
        match err.expect("must leave the frame") {
            crate::Error::CableLeftFrame {
                time,
                cable,
                side,
                point,
                ..
            } => {
                assert!(time > 0.0 && time < 2.0);
                assert_eq!(side, if cable % 2 == 0 { "upper" } else { "lower" });
                assert!(
                    point[2] > 1.2
                        || point.iter().any(|&v| v < 0.0)
                        || point[0] > 1.2
                        || point[1] > 1.2
                );
            }
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn the_log_limit_counts_the_elastic_log() {
        let robot = Robot::paper();
        let wave = Wave::demo(Payload::point(0.1));
        let c = pd(Feedforward::Paper, Damping::Measured, MassModel::Known);
        let opts = SimOptions {
            substeps: 10,
            ..Default::default()
        };
        let rows = crate::sim::step_count(wave.duration(), opts.dt).unwrap();
        let both = rows * (crate::Log::ROW_BYTES + ElasticLog::ROW_BYTES);
        // One byte short of both logs: refused, though the run's own log fits.
        let short = crate::limits::with_log_limit(both - 1, || {
            assert!(crate::sim::simulate(&robot, &wave, &c, &opts, None).is_ok());
            simulate_elastic(&robot, &wave, &c, &opts, None)
        });
        match short {
            Err(crate::Error::TooLarge {
                field,
                size,
                limit,
                unit,
                ..
            }) => {
                assert_eq!((field.as_str(), unit), ("dt", "bytes of log"));
                assert_eq!((size, limit), (both as f64, (both - 1) as f64));
            }
            other => panic!("{other:?}"),
        }
        // Exactly both: runs; without the log nothing is counted.
        crate::limits::with_log_limit(both, || {
            simulate_elastic(&robot, &wave, &c, &opts, None).unwrap();
        });
        crate::limits::with_log_limit(0, || {
            let opts = SimOptions {
                keep_log: false,
                ..opts
            };
            simulate_elastic(&robot, &wave, &c, &opts, None).unwrap();
        });
    }
}
