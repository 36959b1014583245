//! Robot TOML loader: no panic; a robot that loads is finite and survives
//! a TOML and a JSON round trip bit for bit.
#![no_main]

use cspr_core::Robot;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(robot) = Robot::from_toml_str(text) {
        assert!(robot.home_lengths().iter().all(|v| v.is_finite()));
        assert_eq!(Robot::from_toml_str(&robot.to_toml()).as_ref(), Ok(&robot));
        assert_eq!(Robot::from_json_str(&robot.to_json()).as_ref(), Ok(&robot));
    }
});
