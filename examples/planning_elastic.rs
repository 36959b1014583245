//! The headline plan of `docs/planning.md` on the elastic 6-DOF plant: the
//! paper's scenario repaired with 0.5 N, planned by rule taut with 0 N
//! (verified on the rigid plant), run in closed loop on the elastic plant
//! (default cable stiffness, 10 RK4 substeps per 1 ms period). Prints one
//! line of `key value` pairs, read by `scripts/planning_page.py`.
//!
//! Run with `cargo run --release --example planning_elastic`.

use cspr::control::{CascadePd, ControllerConfig, Damping};
use cspr::sim::elastic::simulate_elastic;
use cspr::sim::SimOptions;
use cspr::trajectory::DurationRule;
use cspr::{Reference, Robot, Scenario};

fn main() -> cspr::Result<()> {
    let robot = Robot::paper();
    let (mut scenario, _) = Scenario::paper().repaired(&robot, 0.5)?;
    scenario.planner.rule = DurationRule::Taut;
    scenario.planner.tension_min = 0.0;
    let config = ControllerConfig {
        damping: Damping::Error,
        ..Default::default()
    };
    let pd = CascadePd::new(&robot, &config)?;
    let plan = scenario.plan_with(&robot, Some(&pd))?;
    let options = SimOptions {
        substeps: 10,
        keep_log: false,
        ..Default::default()
    };
    let run = simulate_elastic(&robot, &plan, &pd, &options, None)?;
    let o = &run.result.summary.overall;
    println!(
        "cycle {:.3} pair_slack {} cable_slack {} min_pair_tension {:.3} max_error_mm {:.3} max_roll_deg {:.3} max_pitch_deg {:.3}",
        plan.duration(),
        o.slack_intervals.len(),
        run.summary.cable_slack.len(),
        o.min_tension.unwrap_or(f64::NAN),
        o.max_error_3d * 1e3,
        run.summary.max_roll.to_degrees(),
        run.summary.max_pitch.to_degrees()
    );
    Ok(())
}
