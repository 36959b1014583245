//! The elastic plant's hot path (the derivative and the RK4 step, each
//! dispatched by `cspr::simd`) agrees between the two instruction-set
//! levels to 1e-12 relative on whole runs, and each level is
//! bit-identical across thread counts.
//!
//! One test only: it switches the process-wide level
//! (`cspr::simd::set_simd_level`), which other tests in the same process
//! would see.

use std::sync::Arc;

use cspr::batch::{simulate_batch, BatchControl, PlantKind, Run, Source};
use cspr::simd::set_simd_level;
use cspr::{Scenario, SimdLevel};

/// One object moved by about 0.1 m: a 2 s scenario.
const SHORT: &str = include_str!("../scenarios/short.toml");

/// Every logged value of two elastic runs of the short scenario (its own
/// payload and a heavier one), in order.
fn values(threads: usize) -> Vec<f64> {
    let scenario = Arc::new(Scenario::from_toml_str(SHORT).unwrap());
    let runs: Vec<Run> = [0.2, 0.5]
        .iter()
        .map(|&m| {
            let mut run = Run {
                source: Source::Scenario(Arc::clone(&scenario)),
                payloads: Some(vec![m]),
                plant: PlantKind::Elastic,
                ..Default::default()
            };
            run.options.substeps = 10;
            run.options.keep_log = true;
            run
        })
        .collect();
    let robot = cspr::Robot::paper();
    let out = simulate_batch(&robot, &runs, Some(threads), &BatchControl::default()).unwrap();
    let mut v = Vec::new();
    for o in out {
        let r = o.unwrap().unwrap();
        let log = r.log.unwrap();
        for part in [&log.q, &log.qd, &log.tau, &log.alpha] {
            v.extend_from_slice(part);
        }
        let e = r.elastic.unwrap();
        let el = e.log.unwrap();
        v.extend_from_slice(&el.roll_pitch);
        v.extend_from_slice(&el.cable_tension);
        v.extend([e.summary.max_roll, e.summary.max_pitch]);
    }
    v
}

#[test]
fn elastic_levels_agree_and_each_is_deterministic() {
    let before = cspr::simd_level();
    let levels: Vec<SimdLevel> = SimdLevel::ALL
        .into_iter()
        .filter(|l| l.is_supported())
        .collect();
    let mut results = Vec::new();
    for &level in &levels {
        set_simd_level(level).unwrap();
        let one = values(1);
        assert_eq!(one, values(2), "{level}: 1 and 2 threads differ");
        results.push(one);
    }
    set_simd_level(before).unwrap();
    if levels.len() < 2 {
        eprintln!("this CPU has no x86-64-v3: one level compared with itself only");
    }
    let base = &results[0];
    // The largest magnitude of the compared quantities (tensions, N).
    let scale = base.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (level, r) in levels.iter().zip(&results).skip(1) {
        assert_eq!(r.len(), base.len());
        let worst = r
            .iter()
            .zip(base)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!("{level} vs baseline: largest difference {worst:e} (scale {scale:e})");
        assert!(
            worst <= 1e-12 * scale,
            "{level}: {worst:e} > 1e-12 x {scale:e}"
        );
    }
}
