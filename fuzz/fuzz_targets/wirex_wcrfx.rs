//! WireX `.wcrfx` importer: no panic on any text; a robot that loads has
//! finite home lengths and wrench matrix (or a typed error) and survives a
//! JSON round trip.
#![no_main]

use cspr_core::CableRobot;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(robot) = CableRobot::from_wirex_str(text) {
        assert!(robot.home_lengths().iter().all(|v| v.is_finite()));
        if let Ok(w) = robot.wrench_matrix(&robot.home()) {
            assert!(w.iter().all(|v| v.is_finite()));
        }
        assert_eq!(CableRobot::from_json_str(&robot.to_json()).as_ref(), Ok(&robot));
    }
});
