//! Material files of arbitrary text: no input may panic; a refusal names the file, and the
//! field unless the text is not JSON.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.json");
    if let Err(e) = harness::material::parse(path, text) {
        let msg = e.to_string();
        assert!(msg.contains("fuzz.json"), "{msg}");
        if serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| v.is_object()) {
            assert!(!e.field.is_empty(), "{msg}");
        }
    }
});
