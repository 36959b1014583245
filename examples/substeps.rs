//! Convergence study for the number of RK4 substeps per control period.
//!
//! A pick-and-place-like reference (objects 2 and 3 of Table 3, straight
//! quintic rest-to-rest moves, the objects carried from a to b) is tracked
//! at the 1 ms control period with N = 1, 2, 5, 10, 20 substeps and compared
//! with a fine run (N = 200): with the paper's controller, with exact
//! inverse dynamics (feedforward full, damping error; a far smaller
//! tracking error), and with the paper's controller from a start off the
//! reference (a fast transient of the PD loop).
//!
//! Prints docs/substeps.md: `cargo run --release --example substeps > docs/substeps.md`.

use std::time::Instant;

use cspr::control::CascadePd;
use cspr::model::PoseVector;
use cspr::sim::{simulate, SimOptions, SimResult};
use cspr::{
    ControllerConfig, Damping, Feedforward, Payload, RefSample, Reference, Robot, SampledReference,
    State,
};

const DT: f64 = 1e-3;
const FINE: usize = 200;
const SUBSTEPS: [usize; 5] = [1, 2, 5, 10, 20];

/// A quintic rest-to-rest move from `a` to `b` in `duration` s.
struct Move {
    a: PoseVector,
    b: PoseVector,
    duration: f64,
    payload: f64,
}

impl Move {
    /// The shortest duration (on a 10 ms grid, at least 0.3 s) for which no
    /// axis exceeds its entry of `a_max` (m/s^2 and rad/s^2): a quintic's
    /// peak acceleration is 10 / sqrt(3) * D / T^2.
    fn timed(a: PoseVector, b: PoseVector, a_max: PoseVector, payload: f64) -> Self {
        let t2 = (b - a).abs().component_div(&a_max).max() * 10.0 / 3f64.sqrt();
        let t = t2.sqrt().max(0.3);
        Move {
            a,
            b,
            duration: (t / 0.01).ceil() * 0.01,
            payload,
        }
    }

    fn sample(&self, t: f64, segment: usize) -> RefSample {
        let tau = (t / self.duration).clamp(0.0, 1.0);
        let s = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let sd = 30.0 * tau * tau * (1.0 - tau).powi(2) / self.duration;
        let sdd = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (self.duration * self.duration);
        let d = self.b - self.a;
        RefSample {
            q: self.a + d * s,
            qd: d * sd,
            qdd: d * sdd,
            payload: Payload::point(self.payload),
            segment,
        }
    }
}

/// Peak accelerations of the moves: x, y (m/s^2), z (m/s^2), yaw (rad/s^2).
fn limits(g: f64) -> PoseVector {
    PoseVector::new(0.3 * g, 0.3 * g, 0.8 * g, 10.0)
}

fn pick_and_place(g: f64) -> SampledReference {
    let deg = |d: f64| d.to_radians();
    let home = PoseVector::new(0.6, 0.6, 0.6, 0.0);
    let p2a = PoseVector::new(0.38, 0.63, 0.25, deg(8.0));
    let p2b = PoseVector::new(0.80, 0.65, 0.35, 0.0);
    let p3a = PoseVector::new(0.23, 0.43, 0.25, deg(-4.0));
    let p3b = PoseVector::new(0.80, 0.50, 0.35, 0.0);
    let legs = [
        (home, p2a, 0.0),
        (p2a, p2b, 0.200),
        (p2b, p3a, 0.0),
        (p3a, p3b, 0.100),
        (p3b, home, 0.0),
    ];
    let moves: Vec<Move> = legs
        .iter()
        .map(|&(a, b, m)| Move::timed(a, b, limits(g), m))
        .collect();
    let mut samples = Vec::new();
    let mut start = 0.0;
    for (segment, mv) in moves.iter().enumerate() {
        let n = (mv.duration / DT).round() as usize;
        let first = if segment == 0 { 0 } else { 1 };
        samples.extend((first..=n).map(|k| mv.sample(k as f64 * DT, segment)));
        start += mv.duration;
    }
    let reference = SampledReference::new(DT, samples).expect("finite samples");
    assert!((reference.duration() - start).abs() < 1e-9);
    reference
}

struct Row {
    n: usize,
    max_error: f64,
    max_error_diff: f64,
    path_diff: f64,
    final_diff: f64,
    min_tension: f64,
    min_tension_diff: f64,
    seconds: f64,
}

fn run(
    robot: &Robot,
    reference: &SampledReference,
    pd: &CascadePd,
    initial: Option<State>,
    n: usize,
) -> (SimResult, f64) {
    let opts = SimOptions {
        dt: DT,
        substeps: n,
        initial,
        ..Default::default()
    };
    let t0 = Instant::now();
    let r = simulate(robot, reference, pd, &opts, None).expect("the run succeeds");
    (r, t0.elapsed().as_secs_f64())
}

fn study(
    robot: &Robot,
    reference: &SampledReference,
    pd: &CascadePd,
    initial: Option<State>,
) -> (Vec<Row>, SimResult) {
    let (fine, _) = run(robot, reference, pd, initial, FINE);
    let fine_log = fine.log.as_ref().expect("log kept");
    let rows = SUBSTEPS
        .iter()
        .map(|&n| {
            let (r, seconds) = run(robot, reference, pd, initial, n);
            let log = r.log.as_ref().expect("log kept");
            let path_diff = log
                .q
                .iter()
                .zip(&fine_log.q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let o = &r.summary.overall;
            let min_tension = o.min_tension.expect("steps ran");
            Row {
                n,
                max_error: o.max_error_3d,
                max_error_diff: (o.max_error_3d - fine.summary.overall.max_error_3d).abs(),
                path_diff,
                final_diff: (r.final_state.to_vector() - fine.final_state.to_vector()).amax(),
                min_tension,
                min_tension_diff: (min_tension
                    - fine.summary.overall.min_tension.expect("steps ran"))
                .abs(),
                seconds,
            }
        })
        .collect();
    (rows, fine)
}

fn print_table(title: &str, rows: &[Row], fine: &SimResult) {
    let o = &fine.summary.overall;
    println!("### {title}\n");
    println!(
        "Fine run (N = {FINE}): max 3D tracking error {:.6e} m, min pair tension {:.6} N.\n",
        o.max_error_3d,
        o.min_tension.expect("steps ran")
    );
    println!(
        "| N | max 3D error (m) | its change vs fine (m) | max \\|Q_N - Q_fine\\| over the run | final state diff | min tension (N) | its change (N) | run time (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {:.6e} | {:.2e} | {:.2e} | {:.2e} | {:.6} | {:.2e} | {:.4} |",
            r.n,
            r.max_error,
            r.max_error_diff,
            r.path_diff,
            r.final_diff,
            r.min_tension,
            r.min_tension_diff,
            r.seconds
        );
    }
    println!();
}

fn main() {
    let robot = Robot::paper();
    let g = robot.gravity();
    let reference = pick_and_place(g);
    let config = ControllerConfig::default();
    let paper = CascadePd::new(&robot, &config).expect("default gains");
    let exact = CascadePd::new(
        &robot,
        &ControllerConfig {
            feedforward: Feedforward::Full,
            damping: Damping::Error,
            ..config
        },
    )
    .expect("default gains");
    let offset = PoseVector::new(2e-4, -2e-4, 2e-4, 1e-3);
    let start = State::at_rest(reference.sample(0.0).q + offset);
    let min_az = reference
        .samples()
        .iter()
        .map(|s| s.qdd.z)
        .fold(f64::INFINITY, f64::min);
    let lim = limits(g);

    println!("# Substeps per control period: convergence study\n");
    println!("Generated by `cargo run --release --example substeps > docs/substeps.md` (examples/substeps.rs).\n");
    println!(
        "Reference: Q0 -> 2a -> 2b -> 3a -> 3b -> Q0 of Table 3 as straight quintic rest-to-rest moves, each \
         the shortest (10 ms grid, at least 0.3 s) with peak accelerations within {:.3} m/s^2 in x and y, \
         {:.3} m/s^2 (0.8 g) in z and {} rad/s^2 in yaw; objects 2 and 3 (0.200 and 0.100 kg) carried from a \
         to b. {:.2} s, {} segments, min reference Z acceleration {:.3} m/s^2. Sampled at the control period \
         dt = {DT} s. Paper robot (Table 2), gains of eq (26) (260 rad/s, 72 deg), mass known. The plant is \
         integrated by RK4 with N substeps per control period and compared with N = {FINE}. Columns: the \
         run's max 3D tracking error and its change from the fine run; the largest pose difference from the \
         fine run at any control instant (m and rad); the final state difference (max entry); the run's \
         minimum pair tension and its change.\n",
        lim.x,
        lim.z,
        lim.w,
        reference.duration(),
        reference.segments(),
        min_az
    );
    let studies = [
        (
            "Paper controller (feedforward paper, damping measured)",
            &paper,
            None,
        ),
        (
            "Exact inverse dynamics (feedforward full, damping error)",
            &exact,
            None,
        ),
        (
            "Paper controller, starting at rest 0.2 mm off in x, y, z and 1 mrad in yaw",
            &paper,
            Some(start),
        ),
    ];
    let mut worst: f64 = 0.0;
    let mut smallest_error = f64::INFINITY;
    for (title, pd, initial) in studies {
        let (rows, fine) = study(&robot, &reference, pd, initial);
        print_table(title, &rows, &fine);
        worst = worst.max(rows[0].path_diff);
        smallest_error = smallest_error.min(fine.summary.overall.max_error_3d);
    }
    println!(
        "Over the three studies, N = 1 differs from N = {FINE} by at most {worst:.2e} in pose at any control \
         instant, while the smallest max tracking error is {smallest_error:.2e} m.\n"
    );
    println!(
        "Choice: `cspr::sim::DEFAULT_SUBSTEPS` = {}. Within a control period the torque is held, so the \
         substeps integrate the plant's own dynamics under a constant torque, and RK4 with one 1 ms step \
         already agrees with the fine run to {:.1e} of the smallest tracking error above. The choice is for dt = 1 ms: at a longer control period the \
         substeps matter again (the unit test `sim::tests::substeps_converge_at_fourth_order` shows the \
         16x-per-halving convergence at dt = 10 ms), so keep dt / N at 1 ms or below. Tensions, and so \
         slack, are sampled at the substep starts: more substeps give a finer slack time resolution, not a \
         more accurate trajectory.\n",
        cspr::sim::DEFAULT_SUBSTEPS,
        worst / smallest_error
    );
    println!(
        "Run times are one wall-clock measurement of each run (release build) on the machine that generated \
         this page; they are indicative only."
    );
}
