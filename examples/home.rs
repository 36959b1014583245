//! The paper robot at a glance: home lengths, holding torques at home and a
//! 1 s free response (torques held at the home holding value plus a small step).
//!
//! Run: `cargo run --release --example home`

use cspr::model::PairVector;
use cspr::{Payload, Robot, State};

fn main() -> Result<(), cspr::Error> {
    let robot = Robot::paper();
    let home = robot.home();
    println!("home pose Q0 = {:?}", home.as_slice());
    println!("home lengths L0 = {:?} m", robot.home_lengths().as_slice());
    let hold = robot.holding_torques(&home, Payload::NONE)?;
    println!("holding torques at home = {:?} N m", hold.as_slice());

    let tau = hold + PairVector::new(0.01, 0.0, 0.0, 0.0);
    println!("\nfree response, tau = holding + [0.01, 0, 0, 0] N m, RK4 h = 1e-4 s");
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "t [s]", "x [m]", "y [m]", "z [m]", "delta", "T_min [N]"
    );
    let h = 1e-4;
    let mut x = State::at_rest(home);
    for k in 0..=10_000 {
        if k % 1000 == 0 {
            let t = robot.cable_tensions(&x.q, &x.qd, &tau, Payload::NONE)?;
            println!(
                "{:6.2} {:10.6} {:10.6} {:10.6} {:10.6} {:10.4}",
                k as f64 * h,
                x.q.x,
                x.q.y,
                x.q.z,
                x.q.w,
                t.min()
            );
        }
        x = robot.rk4_step(&x, &tau, h, Payload::NONE)?;
    }
    Ok(())
}
