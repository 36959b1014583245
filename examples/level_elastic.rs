//! Rule `level` verified on the elastic plant against the baseline of
//! rule `tension` slowed down uniformly until taut there, on the task
//! `scenarios/central5_level.toml` (or the scenario file given as the first
//! argument). Controller: the eq (26) gains with damping on the rate error;
//! elastic plant with the default cables, 10 RK4 substeps per 1 ms period.
//!
//! Prints one line per plan: cycle time, planning time, cable slack
//! intervals, lowest cable tension, largest tilt, largest tracking error.
//!
//! Run with `cargo run --release --example level_elastic`.

use std::time::Instant;

use cspr::control::{CascadePd, ControllerConfig, Damping};
use cspr::sim::elastic::simulate_elastic;
use cspr::sim::SimOptions;
use cspr::trajectory::{DurationRule, Plan, PlannerOptions, Segment, ShaperKind, Verify};
use cspr::{Reference, Robot, Scenario};

/// Uniform slow-down steps of the baseline.
const BASELINE_STEP: f64 = 0.05;

struct Measured {
    slack: usize,
    min_cable: f64,
    tilt_deg: f64,
    error_mm: f64,
}

fn run(robot: &Robot, plan: &Plan, pd: &CascadePd) -> cspr::Result<Measured> {
    let o = SimOptions {
        substeps: 10,
        ..Default::default()
    };
    let r = match simulate_elastic(robot, plan, pd, &o, None) {
        Ok(r) => r,
        Err(e @ cspr::Error::CableLeftFrame { .. }) => {
            println!("    left the frame: {e}");
            return Ok(Measured {
                slack: usize::MAX,
                min_cable: f64::NEG_INFINITY,
                tilt_deg: f64::NAN,
                error_mm: f64::NAN,
            });
        }
        Err(e) => return Err(e),
    };
    let el = r.log.as_ref().expect("log kept");
    Ok(Measured {
        slack: r.summary.cable_slack.len(),
        min_cable: el
            .cable_tension
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        tilt_deg: r.summary.max_roll.max(r.summary.max_pitch).to_degrees(),
        error_mm: r.result.summary.overall.max_error_3d * 1e3,
    })
}

fn line(name: &str, plan: &Plan, secs: f64, m: &Measured) {
    let slack = match m.slack {
        usize::MAX => "left".to_string(),
        n => n.to_string(),
    };
    println!(
        "{name:<34} cycle {:>7.3} s  planned in {secs:>6.2} s  cable slack {slack:>4}  min cable {:>7.4} N  tilt {:>6.3} deg  error {:>6.3} mm",
        plan.duration(),
        m.min_cable,
        m.tilt_deg,
        m.error_mm
    );
}

/// `plan` with every segment's cubic duration times `factor`.
fn slowed(plan: &Plan, factor: f64) -> cspr::Result<Plan> {
    let segs = plan
        .segments()
        .iter()
        .map(|s| {
            Segment::with_duration(
                s.path().clone(),
                s.time_law(),
                s.duration() * factor,
                s.payload(),
                1000,
            )
        })
        .collect::<cspr::Result<Vec<_>>>()?;
    Plan::new(segs, Some(plan.names().to_vec()))
}

fn main() -> cspr::Result<()> {
    let robot = Robot::paper();
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenarios/central5_level.toml".into());
    let scenario = Scenario::load(&path)?;
    let pd = CascadePd::new(
        &robot,
        &ControllerConfig {
            damping: Damping::Error,
            ..Default::default()
        },
    )?;
    let with = |o: PlannerOptions| {
        let mut s = scenario.clone();
        s.planner = o;
        s
    };
    let mut low = f64::INFINITY;
    for w in plan_waypoints(&scenario) {
        low = low.min(robot.level_margin(&w.0, w.1)?);
    }
    println!("{path}: lowest level margin over the waypoints {low:.4} N");

    // Baseline: rule tension, 0.5 N pair floor, slowed until taut.
    let t0 = Instant::now();
    let tension = with(PlannerOptions {
        rule: DurationRule::Tension,
        tension_min: 0.5,
        ..Default::default()
    })
    .plan_with(&robot, Some(&pd))?;
    let secs = t0.elapsed().as_secs_f64();
    let mut k = 0;
    let baseline = loop {
        let f = 1.0 + BASELINE_STEP * k as f64;
        let p = slowed(&tension, f)?;
        let m = run(&robot, &p, &pd)?;
        line(&format!("tension 0.5 N x {f:.2}"), &p, secs, &m);
        if m.slack == 0 || f > 3.0 {
            break p.duration();
        }
        k += 1;
    };
    println!(
        "baseline {baseline:.3} s, target <= {:.3} s",
        0.8 * baseline
    );

    for (name, shaper, verify) in [
        ("level 0.2 N", ShaperKind::None, Verify::None),
        ("level 0.2 N zvd", ShaperKind::Zvd, Verify::None),
        ("level 0.2 N verified", ShaperKind::None, Verify::Elastic),
        ("level 0.2 N zv verified", ShaperKind::Zv, Verify::Elastic),
        ("level 0.2 N zvd verified", ShaperKind::Zvd, Verify::Elastic),
        ("level 0.2 N ei verified", ShaperKind::Ei, Verify::Elastic),
    ] {
        let t0 = Instant::now();
        let s = with(PlannerOptions {
            rule: DurationRule::Level,
            tension_min: 0.2,
            shaper,
            verify,
            ..Default::default()
        });
        match s.plan_with(&robot, Some(&pd)) {
            Ok(plan) => {
                let secs = t0.elapsed().as_secs_f64();
                let m = run(&robot, &plan, &pd)?;
                line(name, &plan, secs, &m);
                if verify != Verify::None {
                    let st: Vec<String> = plan
                        .segments()
                        .iter()
                        .map(|s| format!("{}", s.level_choice().map_or(f64::NAN, |c| c.stretch)))
                        .collect();
                    println!(
                        "    verified min cable {:.4} N, slow-downs [{}]",
                        plan.verified_min_cable_tension().unwrap_or(f64::NAN),
                        st.join(", ")
                    );
                }
            }
            Err(e) => println!("{name:<34} refused: {e}"),
        }
    }
    Ok(())
}

/// Each waypoint pose with the payload held there.
fn plan_waypoints(s: &Scenario) -> Vec<(cspr::model::PoseVector, cspr::Payload)> {
    let mut w = vec![(s.start.q, s.moves[0].payload)];
    for m in &s.moves {
        w.push((m.to.q, m.payload));
    }
    w
}
