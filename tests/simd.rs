//! The two instruction-set levels of the hot paths agree to 1e-12
//! relative on whole runs, and each is bit-identical across thread counts.
//!
//! One test only: it switches the process-wide level
//! (`cspr::math::simd::set_simd_level`), which other tests in the same process
//! would see.

use std::sync::Arc;

use cspr::batch::{simulate_batch, BatchControl, PlantKind, Run, Source};
use cspr::math::simd::set_simd_level;
use cspr::{Scenario, SimdLevel};

/// One object moved by about 0.1 m: a 2 s scenario.
const SHORT: &str = include_str!("../scenarios/short.toml");

fn runs() -> Vec<Run> {
    let scenario = Arc::new(Scenario::from_toml_str(SHORT).unwrap());
    let mut runs: Vec<Run> = [0.0, 0.1, 0.3]
        .iter()
        .enumerate()
        .map(|(k, &m)| {
            let mut run = Run {
                source: Source::Scenario(Arc::clone(&scenario)),
                payloads: Some(vec![0.2 + m]),
                ..Default::default()
            };
            run.options.substeps = 1 + k % 2;
            run.options.keep_log = true;
            run
        })
        .collect();
    // The elastic plant's derivative and RK4 step are dispatched too.
    let mut elastic = runs[2].clone();
    elastic.plant = PlantKind::Elastic;
    elastic.options.substeps = 10;
    runs.push(elastic);
    runs
}

/// Every logged value and summary figure of the batch, in order.
fn values(threads: usize) -> Vec<f64> {
    let robot = cspr::Robot::paper();
    let out = simulate_batch(&robot, &runs(), Some(threads), &BatchControl::default()).unwrap();
    let mut v = Vec::new();
    for o in out {
        let r = o.unwrap().unwrap();
        let log = r.log.unwrap();
        for part in [&log.q, &log.qd, &log.tau, &log.tension, &log.alpha] {
            v.extend_from_slice(part);
        }
        let s = &r.summary.overall;
        v.extend([
            s.max_error_3d,
            s.min_tension.unwrap(),
            s.max_tension.unwrap(),
        ]);
        v.extend(r.final_state.q.iter());
        if let Some(e) = r.elastic {
            let log = e.log.unwrap();
            v.extend_from_slice(&log.roll_pitch);
            v.extend_from_slice(&log.cable_tension);
            v.extend([e.summary.max_roll, e.summary.max_pitch]);
        }
    }
    v
}

#[test]
fn levels_agree_and_each_is_deterministic() {
    let before = cspr::simd_level();
    let levels: Vec<SimdLevel> = SimdLevel::ALL
        .into_iter()
        .filter(|l| l.is_supported())
        .collect();
    let mut results = Vec::new();
    for &level in &levels {
        set_simd_level(level).unwrap();
        assert_eq!(cspr::simd_level(), level);
        let one = values(1);
        assert_eq!(one, values(3), "{level}: 1 and 3 threads differ");
        results.push(one);
    }
    set_simd_level(before).unwrap();
    if levels.len() < 2 {
        eprintln!("this CPU has no x86-64-v3: one level compared with itself only");
    }
    let base = &results[0];
    for (level, r) in levels.iter().zip(&results).skip(1) {
        assert_eq!(r.len(), base.len());
        // Scale: the largest magnitude of each compared quantity is O(1..100).
        let scale = base.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = r
            .iter()
            .zip(base)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max);
        eprintln!("{level} against baseline: largest difference {worst:e}");
        assert!(
            worst <= 1e-12 * scale,
            "{level} against baseline: largest difference {worst:e} of values up to {scale:e}"
        );
    }
}

#[test]
fn unsupported_levels_are_refused() {
    for level in SimdLevel::ALL {
        if !level.is_supported() {
            assert!(set_simd_level(level).is_err());
        }
    }
    assert!(SimdLevel::Baseline.is_supported());
}
