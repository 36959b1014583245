//! Validation of the elastic plant against the rigid model, energy,
//! and the natural frequencies (docs/elastic.md).

use nalgebra::{Vector3, Vector4};

use super::body::roll_pitch_yaw;
use super::plant::{Body, ElasticPlant};
use super::CableElasticity;
use crate::dynamics::Payload;
use crate::integrate::State;
use crate::model::robot::{Robot, RobotParams};

fn fig6_torques() -> Vector4<f64> {
    Vector4::from_fn(|i, _| 0.4956 + 0.1 * i as f64)
}

fn robot_with(ea: f64, ca: f64, friction: Option<f64>) -> Robot {
    let mut p = RobotParams::paper();
    p.cables = Some(CableElasticity::uniform(ea, ca));
    if let Some(nu) = friction {
        for d in &mut p.drums {
            d.friction = nu;
        }
    }
    Robot::new(p).unwrap()
}

/// EE position gap to the rigid plant after 0.3 s of the Fig. 6 torques from
/// home, CA = 0, the elastic plant starting unstretched.
fn rigid_gap(ea: f64, h: f64) -> f64 {
    let robot = robot_with(ea, 0.0, None);
    let home = robot.home();
    let tau = fig6_torques();
    let n = (0.3 / h).round() as usize;
    let mut rigid = State::at_rest(home);
    let mut plant = ElasticPlant::new(&robot, &home, Payload::NONE, false).unwrap();
    for _ in 0..n {
        rigid = robot.rk4_step(&rigid, &tau, h, Payload::NONE).unwrap();
        plant.step(&tau, h).unwrap();
    }
    (plant.state_vector().fixed_rows::<3>(0) - rigid.q.xyz()).norm()
}

#[test]
fn converges_to_the_rigid_plant_like_one_over_ea() {
    let cases = [
        (2e4, 1e-4, 1.5e-4),
        (1e5, 1e-4, 3.1e-5),
        (1e6, 1e-5, 3.1e-6),
    ];
    let gaps: Vec<f64> = cases.iter().map(|&(ea, h, _)| rigid_gap(ea, h)).collect();
    eprintln!("gap to the rigid plant at 0.3 s for EA 2e4, 1e5, 1e6 N: {gaps:?}");
    for (&(ea, _, want), &got) in cases.iter().zip(&gaps) {
        // The figures of docs/model.md, to their two digits.
        assert!(
            (got / want - 1.0).abs() < 0.05,
            "EA {ea}: gap {got:e}, expected {want:e}"
        );
    }
    // 1/EA: gap * EA is the same constant.
    let c: Vec<f64> = cases
        .iter()
        .zip(&gaps)
        .map(|(&(ea, _, _), g)| g * ea)
        .collect();
    assert!(
        (c[2] / c[1] - 1.0).abs() < 0.05 && (c[1] / c[0] - 1.0).abs() < 0.05,
        "{c:?}"
    );
}

/// Energy drift over 0.4 s with CA = 0, nu = 0, drums held: the settled
/// EE (0.1 kg payload) is thrown up at `v_up` (m/s) with a sideways push and
/// a spin. Returns (max |E - E0| (J), E0 (J), per-cable slack/taut transitions).
fn energy_drift(h: f64, v_up: f64) -> (f64, f64, usize) {
    let robot = robot_with(1e4, 0.0, Some(0.0));
    let mut plant = ElasticPlant::new(&robot, &robot.home(), Payload::point(0.1), true).unwrap();
    plant.set_hold_drums(true);
    let mut x = plant.state_vector();
    let s = v_up / 0.4;
    x[9] = v_up;
    x[7] = 0.05 * s;
    x[10] = 0.3 * s;
    x[12] = -0.5 * s;
    plant.set_state(&x).unwrap();
    let e0 = plant.energy().unwrap();
    let tau = Vector4::zeros();
    let n = (0.4 / h).round() as usize;
    let (mut drift, mut transitions) = (0.0f64, 0usize);
    let mut was_slack = [false; 8];
    for _ in 0..n {
        let t = plant.step(&tau, h).unwrap();
        for (w, v) in was_slack.iter_mut().zip(t) {
            transitions += (*w != (v == 0.0)) as usize;
            *w = v == 0.0;
        }
        drift = drift.max((plant.energy().unwrap() - e0).abs());
    }
    (drift, e0, transitions)
}

/// Least-squares slope of log(drift) against log(h).
fn order(hs: &[f64], drift: &[f64]) -> f64 {
    let (x, y): (Vec<f64>, Vec<f64>) = hs.iter().zip(drift).map(|(h, d)| (h.ln(), d.ln())).unzip();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn energy_is_conserved_through_slack_to_rk4_error() {
    let hs = [4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5];
    // Taut throughout (a small throw): the fourth order of RK4.
    let hs_taut = [1.6e-3, 8e-4, 4e-4, 2e-4];
    let taut: Vec<(f64, f64, usize)> = hs_taut.iter().map(|&h| energy_drift(h, 0.02)).collect();
    let drift: Vec<f64> = taut.iter().map(|r| r.0).collect();
    let p_taut = order(&hs_taut, &drift);
    eprintln!("taut: energy drift (J), energy (J), transitions {taut:?}; order {p_taut:.2}");
    assert!(taut.iter().all(|r| r.2 == 0), "must stay taut: {taut:?}");
    assert!(p_taut > 3.7, "order {p_taut}: {taut:?}");
    // Thrown up at 0.4 m/s: slack, flight and re-tension of every cable.
    let slack: Vec<(f64, f64, usize)> = hs.iter().map(|&h| energy_drift(h, 0.4)).collect();
    let drift: Vec<f64> = slack.iter().map(|r| r.0).collect();
    let p_slack = order(&hs, &drift);
    eprintln!("slack: energy drift (J), energy (J), transitions {slack:?}; order {p_slack:.2}");
    for r in &slack {
        assert!(r.2 >= 16, "every cable goes slack and taut again: {r:?}");
    }
    // The tension law has a kink at e = 0: a step across it integrates a
    // kinked right-hand side, whose error is O(h^2) per crossing (Simpson on
    // a kinked integrand), so the order through slack is about 2, not 4.
    assert!(p_slack > 1.4, "order {p_slack}: {slack:?}");
    // At the default step, 1e-4 s: below a millionth of the energy.
    assert!(slack[2].0 < 1e-6 * slack[2].1, "{slack:?}");
}

/// Hann-windowed |DFT|^2 of `x` (sampled at `dt`) at frequency `f` (Hz).
fn power(x: &[f64], dt: f64, f: f64) -> f64 {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let (s, c) = (std::f64::consts::TAU * f * dt).sin_cos();
    let (mut re, mut im) = (0.0, 0.0);
    let (mut cr, mut ci) = (1.0, 0.0);
    for (k, &v) in x.iter().enumerate() {
        let w = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1.0)).cos();
        re += w * (v - mean) * cr;
        im -= w * (v - mean) * ci;
        (cr, ci) = (cr * c - ci * s, cr * s + ci * c);
    }
    re * re + im * im
}

#[test]
fn spectrum_peaks_are_the_natural_frequencies() {
    // Lightly damped (CA = 0.05 N s), drums held (the frequencies are those
    // of locked drums), a kick that excites every mode.
    let robot = robot_with(1e4, 0.05, None);
    let q = robot.home();
    let f = robot.natural_frequencies(&q, Payload::NONE).unwrap();
    let mut plant = ElasticPlant::new(&robot, &q, Payload::NONE, true).unwrap();
    plant.set_hold_drums(true);
    let mut x = plant.state_vector();
    for (i, v) in [0.02, -0.015, 0.01, 0.4, -0.3, 0.25].iter().enumerate() {
        x[7 + i] = *v;
    }
    plant.set_state(&x).unwrap();
    let tau = plant.holding_torques();
    let (h, every, n) = (1e-4, 10, 4000);
    let mut series: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n)).collect();
    for _ in 0..n {
        for _ in 0..every {
            plant.step(&tau, h).unwrap();
        }
        let b = Body::of(&plant.state_vector());
        let rpy = roll_pitch_yaw(&b.r);
        for (s, v) in series.iter_mut().zip(b.p.iter().chain(rpy.iter())) {
            s.push(*v);
        }
    }
    let dt = h * every as f64;
    let grid: Vec<f64> = (0..3000).map(|k| 10.0 + 0.02 * k as f64).collect();
    // Each coordinate's spectrum normalised to its peak, summed.
    let mut total = vec![0.0; grid.len()];
    for s in &series {
        let p: Vec<f64> = grid.iter().map(|&g| power(s, dt, g)).collect();
        let top = p.iter().cloned().fold(0.0, f64::max);
        for (t, v) in total.iter_mut().zip(&p) {
            *t += v / top;
        }
    }
    let peaks: Vec<(f64, f64)> = (1..grid.len() - 1)
        .filter(|&k| total[k] > total[k - 1] && total[k] >= total[k + 1] && total[k] > 0.02)
        .map(|k| (grid[k], total[k]))
        .collect();
    eprintln!(
        "natural frequencies {:?} Hz; spectrum peaks {peaks:?}",
        f.as_slice()
    );
    let mut used = vec![false; peaks.len()];
    for &fk in f.iter() {
        let (k, &(fp, _)) = peaks
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .min_by(|a, b| (a.1 .0 - fk).abs().total_cmp(&(b.1 .0 - fk).abs()))
            .expect("a peak per mode");
        used[k] = true;
        assert!(
            (fp / fk - 1.0).abs() < 0.02,
            "mode {fk} Hz: nearest peak {fp} Hz; {peaks:?}"
        );
    }
}

#[test]
fn settled_plant_stays_at_rest_under_its_holding_torques() {
    let robot = Robot::paper();
    let q = Vector4::new(0.5, 0.7, 0.4, 0.1);
    let mut plant = ElasticPlant::new(&robot, &q, Payload::point(0.2), true).unwrap();
    let x0 = plant.state_vector();
    let tau = plant.holding_torques();
    for _ in 0..2000 {
        plant.step(&tau, 1e-4).unwrap();
    }
    let gap = (plant.state_vector() - x0).amax();
    // Newton stops at a net force of 1e-11 m g: over 0.2 s that moves the
    // EE by at most 0.5 (1e-11 g) t^2 = 2e-12 m; rounding adds as much.
    assert!(gap < 1e-11, "{gap}");
    let b = Body::of(&x0);
    assert!((b.p - q.xyz()).norm() < 2e-3);
    assert!(b.v == Vector3::zeros());
}
