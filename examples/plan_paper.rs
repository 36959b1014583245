//! Plans a scenario (the paper's Table 3 by default), prints its
//! feasibility report, then compares the segment durations of the two time
//! laws and the two duration rules, and the path speed on the blends.
//! The figures in `docs/trajectory.md` come from this program.
//!
//! `cargo run --example plan_paper [scenario.toml]`

use cspr::trajectory::{DurationRule, Segment, TimeLaw};
use cspr::{Reference, Robot, Scenario};

fn run() -> cspr::Result<()> {
    let robot = Robot::paper();
    let scenario = match std::env::args().nth(1) {
        Some(path) => Scenario::load(path)?,
        None => Scenario::paper(),
    };
    let plan = scenario.plan(&robot)?;
    println!("{}\n", plan.feasibility(&robot)?);
    println!(
        "{} segments, total {:.3} s\n",
        plan.segments().len(),
        plan.duration()
    );

    println!("Segment durations [s] (min reference tension [N]) by time law and rule:");
    println!(
        "  {:<12} {:>18} {:>18} {:>24}",
        "move", "az, cubic", "az, quintic", "tension >= 0, cubic"
    );
    let mut totals = [0.0; 3];
    let mut all_ok = true;
    for (k, m) in scenario.moves.iter().enumerate() {
        let mut cells = Vec::new();
        for (i, (law, rule)) in [
            (TimeLaw::Cubic, DurationRule::Az),
            (TimeLaw::Quintic, DurationRule::Az),
            (TimeLaw::Cubic, DurationRule::Tension),
        ]
        .into_iter()
        .enumerate()
        {
            let mut o = scenario.planner;
            o.time_law = law;
            o.rule = rule;
            cells.push(
                match Segment::plan(&robot, &m.from.q, &m.to.q, m.payload, &o) {
                    Ok(seg) => {
                        totals[i] += seg.duration();
                        format!("{:.3} ({:+.2})", seg.duration(), seg.min_tension(&robot)?.2)
                    }
                    Err(_) => {
                        all_ok = false;
                        "infeasible".to_string()
                    }
                },
            );
        }
        println!(
            "  {:<12} {:>18} {:>18} {:>24}",
            format!("{k}: {}->{}", m.from.name, m.to.name),
            cells[0],
            cells[1],
            cells[2]
        );
    }
    println!(
        "  {:<12} {:>18.3} {:>18.3} {:>24}",
        "total",
        totals[0],
        totals[1],
        if all_ok {
            format!("{:.3}", totals[2])
        } else {
            "-".into()
        }
    );

    // Largest horizontal reference acceleration |(x'', y'')| per segment.
    print!("\nLargest horizontal reference acceleration [m/s^2] per segment:");
    for seg in plan.segments() {
        let n = 10_000;
        let a = (0..=n)
            .map(|i| {
                seg.sample(seg.duration() * i as f64 / n as f64)
                    .qdd
                    .xy()
                    .norm()
            })
            .fold(0.0, f64::max);
        print!(" {a:.2}");
    }
    println!();

    // Statics at the first pick pose with its object, for three yaw angles.
    if let Some(m) = scenario.moves.iter().find(|m| m.payload.mass > 0.0) {
        for deg in [-9.0f64, 0.0, 9.0] {
            let mut q = m.from.q;
            q.w = deg.to_radians();
            let t = robot
                .holding_torques(&q, m.payload)?
                .component_div(&robot.drum_radius());
            println!(
                "Static tensions at {} with yaw {deg:+.0} deg: [{:.3}, {:.3}, {:.3}, {:.3}] N",
                m.from.name, t[0], t[1], t[2], t[3]
            );
        }
    }

    // Path speed |dP/ds| over the first segment (1 on the straight pieces).
    let path = plan.segments()[0].path();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..=100_000 {
        let sp = path
            .eval(path.length() * i as f64 / 100_000.0)
            .dq
            .xyz()
            .norm();
        lo = lo.min(sp);
        hi = hi.max(sp);
    }
    let c = path.corners().expect("a pick-and-place path");
    println!(
        "\nSegment 0: S = {:.4} m, blend parameter ranges {:.5} and {:.5} m, path speed |dP/ds| in [{lo:.4}, {hi:.4}]",
        path.length(),
        c[1].s - c[0].s,
        c[3].s - c[2].s
    );
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
