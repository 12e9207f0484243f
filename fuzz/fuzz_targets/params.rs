//! Parameter resolution of every case from arbitrary input: the first line is a `--params`
//! file's text (used as a layer when it is a JSON object), each further line a `--set`
//! argument. No input may panic, and every refusal must name the key and what is allowed.
#![no_main]

use harness::case::Profile;
use harness::params::{self, ParamError};
use libfuzzer_sys::fuzz_target;
use serde_json::{Map, Value};

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let profile = [Profile::Quick, Profile::Standard, Profile::Full][usize::from(first % 3)];
    let text = String::from_utf8_lossy(rest);
    let mut lines = text.lines();
    let mut layers = Vec::new();
    if let Some(Ok(Value::Object(m))) = lines.next().map(serde_json::from_str::<Value>) {
        layers.push(m);
    }
    let mut sets = Map::new();
    for line in lines {
        match params::parse_set(line) {
            Ok((k, v)) => {
                sets.insert(k, v);
            }
            Err(e) => assert!(e.to_string().contains("KEY=VALUE"), "{e}"),
        }
    }
    layers.push(sets);
    for case in harness::cases::registry() {
        let specs = case.specs();
        match case.resolve(profile, &layers) {
            Ok(v) => {
                for s in &specs {
                    assert!(
                        s.allowed.admits(&v[s.key]),
                        "{} {} = {}",
                        case.id(),
                        s.key,
                        v[s.key]
                    );
                }
                let _ = case.warnings(&v);
            }
            Err(e) => {
                let msg = e.to_string();
                match &e {
                    ParamError::UnknownKey { key, .. } | ParamError::BadValue { key, .. } => {
                        assert!(msg.contains(&format!("`{key}`")), "{msg}")
                    }
                    ParamError::SceneTooLarge(_) => assert!(msg.contains("particles"), "{msg}"),
                    ParamError::Malformed(_) => panic!("a refusal that names no key: {msg}"),
                }
                if let ParamError::BadValue { allowed, .. } = &e {
                    assert!(!allowed.is_empty(), "{msg}");
                }
            }
        }
    }
});
