//! Scenario TOML loader: no panic; a scenario that loads validates and
//! has finite poses.
#![no_main]

use cspr_core::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text) {
        assert!(s.validate().is_ok());
        assert!(s.start.q.iter().all(|v| v.is_finite()));
        for m in &s.moves {
            assert!(m.to.q.iter().all(|v| v.is_finite()));
            assert!(m.payload.mass.is_finite());
        }
    }
});
