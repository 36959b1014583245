//! CASPR XML importer: no panic on any pair of bodies and cables texts
//! (split at the first NUL byte; the first byte chooses the default cable
//! set or `4_cables`); a robot that loads has finite home lengths and
//! wrench matrix (or a typed error) and survives a TOML round trip.
#![no_main]

use cspr_core::CableRobot;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let (bodies, cables) = text.split_once('\0').unwrap_or((text, ""));
    let set = (first % 2 == 1).then_some("4_cables");
    if let Ok(robot) = CableRobot::from_caspr_str(bodies, cables, set) {
        assert!(robot.home_lengths().iter().all(|v| v.is_finite()));
        if let Ok(w) = robot.wrench_matrix(&robot.home()) {
            assert!(w.iter().all(|v| v.is_finite()));
        }
        assert_eq!(CableRobot::from_toml_str(&robot.to_toml()).as_ref(), Ok(&robot));
    }
});
