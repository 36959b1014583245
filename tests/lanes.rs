//! The lane copies of both instruction-set levels give the scalar path's
//! results bit for bit.
//!
//! One test only: it switches the process-wide level
//! (`cspr::math::simd::set_simd_level`), which other tests in the same process
//! would see.

use std::sync::Arc;

use cspr::batch::{simulate_batch_with, BatchControl, Outcome, Run, Source};
use cspr::math::simd::set_simd_level;
use cspr::{OnSlack, Robot, Scenario, SimdLevel};

const SHORT: &str = include_str!("../scenarios/short.toml");

fn runs() -> Vec<Run> {
    let scenario = Arc::new(Scenario::from_toml_str(SHORT).unwrap());
    (0..6)
        .map(|k| {
            let mut run = Run {
                source: Source::Scenario(Arc::clone(&scenario)),
                payloads: Some(vec![0.05 * k as f64]),
                ..Default::default()
            };
            run.options.substeps = 1 + k % 2;
            run.options.keep_log = k % 3 == 0;
            if k == 4 {
                run.options.on_slack = OnSlack::Stop;
                run.options.slack_threshold = 3.0;
            }
            run
        })
        .collect()
}

/// Every float of the outcomes, as bits (log included).
fn bits(out: &[Outcome]) -> Vec<String> {
    out.iter()
        .map(|o| {
            let r = o.as_ref().unwrap().as_ref().unwrap();
            let state: Vec<u64> = r.final_state.q.iter().map(|v| v.to_bits()).collect();
            format!(
                "{}{:?}",
                log_bits(&r.summary.overall.max_error_3d, &r.log),
                state
            )
        })
        .collect()
}

fn log_bits(e: &f64, log: &Option<cspr::Log>) -> String {
    let mut s = format!("{:x}", e.to_bits());
    if let Some(log) = log {
        for part in [&log.q, &log.qd, &log.tau, &log.tension, &log.alpha] {
            for v in part.iter() {
                s.push_str(&format!(",{:x}", v.to_bits()));
            }
        }
    }
    s
}

#[test]
fn lanes_equal_the_scalar_path_at_every_level() {
    let before = cspr::simd_level();
    let robot = Robot::paper();
    let runs = runs();
    for level in SimdLevel::ALL.into_iter().filter(|l| l.is_supported()) {
        set_simd_level(level).unwrap();
        let batch = |lanes| {
            simulate_batch_with(&robot, &runs, Some(1), &BatchControl::default(), lanes).unwrap()
        };
        let (scalar, lanes) = (batch(false), batch(true));
        assert_eq!(bits(&lanes), bits(&scalar), "level {level}");
        assert!(scalar
            .iter()
            .any(|o| matches!(o, Some(Ok(r)) if r.summary.stopped.is_some())));
    }
    set_simd_level(before).unwrap();
}
