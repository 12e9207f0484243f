//! Input that cannot crash the harness (issue 16), as properties: arbitrary parameter layers
//! (the `--params` file's JSON, the `--set KEY=VALUE` values), parameter files and material
//! files of any bytes never panic; every rejection is a [`ParamError`] that names the key and
//! what is allowed (a material file's error names the file and the field); a rejected run
//! leaves an earlier report byte for byte as it was.
//!
//! The number of cases of each property is set with `ProptestConfig::with_cases` so that the
//! file runs in a few seconds (`cargo test --profile fast -p harness --test input`); the fuzz
//! targets of `fuzz/` run the same properties for as long as one likes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use harness::case::{Case, Profile};
use harness::cases::registry;
use harness::params::{self, Allowed, ParamError};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence};
use serde_json::{Map, Value, json};

fn config(cases: u32) -> Config {
    Config {
        cases,
        // The regressions file would be written beside this file: a failure is reported with
        // its minimal input, which becomes a test of its own.
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

/// A JSON number, null for the floats JSON cannot hold (NaN, infinities).
fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// Any JSON scalar, with the awkward ones over-represented.
fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        any::<f64>().prop_map(number),
        prop::sample::select(vec![
            0.0,
            -0.0,
            -1.0,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            5e-324,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
        ])
        .prop_map(number),
        "\\PC{0,12}".prop_map(Value::from),
        prop::sample::select(vec!["nan", "NaN", "inf", "-inf", "1e999", "", "constant"])
            .prop_map(Value::from),
    ]
}

/// Any JSON value: scalars, and lists and objects of them, nested.
fn json_value() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::btree_map("\\PC{0,8}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// A value near a key's default: the default (a number or each number of a list) scaled, a
/// list cut, repeated or emptied, or any value at all.
fn near(default: &Value, how: u8, factor: f64, junk: Value) -> Value {
    match (default, how % 4) {
        (Value::Number(n), 0 | 1) => number(n.as_f64().unwrap_or(0.0) * factor),
        (Value::Array(items), 0) => Value::Array(
            items
                .iter()
                .map(|i| match i {
                    Value::Number(n) => number(n.as_f64().unwrap_or(0.0) * factor),
                    other => other.clone(),
                })
                .collect(),
        ),
        (Value::Array(items), 1) => {
            let mut v = items.clone();
            v.extend(items.iter().take(1).cloned());
            Value::Array(v)
        }
        (Value::Array(_), 2) => json!([]),
        (Value::String(_), 0 | 1) => junk
            .as_str()
            .map_or(junk.clone(), |s| Value::from(format!("{s}-"))),
        _ => junk,
    }
}

/// One entry of an override layer: a key (one of the case's, picked by index, or any string)
/// and how its value is made.
#[derive(Clone, Debug)]
struct Entry {
    own_key: bool,
    index: usize,
    other_key: String,
    how: u8,
    factor: f64,
    value: Value,
}

fn entry() -> impl Strategy<Value = Entry> {
    (
        prop::bool::weighted(0.85),
        any::<usize>(),
        "\\PC{0,10}",
        any::<u8>(),
        prop::sample::select(vec![
            -1.0, 0.0, 1e-12, 0.01, 0.5, 0.999, 1.001, 2.0, 10.0, 1e6, 1e300,
        ]),
        json_value(),
    )
        .prop_map(|(own_key, index, other_key, how, factor, value)| Entry {
            own_key,
            index,
            other_key,
            how,
            factor,
            value,
        })
}

/// The layer the entries make for `case`.
fn layer(case: &dyn Case, entries: &[Entry]) -> Map<String, Value> {
    let specs = case.specs();
    let defaults = case.base_defaults();
    entries
        .iter()
        .map(|e| {
            if e.own_key {
                let key = specs[e.index % specs.len()].key;
                (
                    key.to_string(),
                    near(&defaults[key], e.how, e.factor, e.value.clone()),
                )
            } else {
                (e.other_key.clone(), e.value.clone())
            }
        })
        .collect()
}

/// What every outcome of `resolve` must be: accepted parameters inside every range, with a
/// scene under the limit and warnings that can be computed; or a refusal that names the key
/// and what is allowed.
fn check_outcome(
    case: &dyn Case,
    layers: &[Map<String, Value>],
    outcome: Result<Value, ParamError>,
) -> Result<(), TestCaseError> {
    let specs = case.specs();
    match outcome {
        Ok(v) => {
            for s in &specs {
                prop_assert!(
                    s.allowed.admits(&v[s.key]),
                    "{}: accepted {} = {}",
                    case.id(),
                    s.key,
                    v[s.key]
                );
            }
            let particles = case
                .particles(&v)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(particles <= harness::size::DEFAULT_MAX_PARTICLES);
            let _ = case.warnings(&v);
        }
        Err(e) => {
            let msg = e.to_string();
            match &e {
                ParamError::UnknownKey { key, allowed, .. } => {
                    prop_assert!(!specs.iter().any(|s| s.key == key), "{msg}");
                    prop_assert!(msg.contains(&format!("`{key}`")), "{msg}");
                    let keys: Vec<&str> = specs.iter().map(|s| s.key).collect();
                    prop_assert_eq!(allowed, &keys.join(", "));
                }
                ParamError::BadValue { key, allowed, .. } => {
                    prop_assert!(specs.iter().any(|s| s.key == key), "{msg}");
                    prop_assert!(
                        layers.iter().any(|l| l.contains_key(key.as_str()))
                            || matches!(
                                key.as_str(),
                                "dx" | "beam_centre" // consistency checks name these
                            ),
                        "a key not set was blamed: {msg}"
                    );
                    prop_assert!(msg.contains(&format!("`{key}`")), "{msg}");
                    prop_assert!(
                        !allowed.is_empty() && msg.contains(allowed.as_str()),
                        "{msg}"
                    );
                }
                ParamError::SceneTooLarge(_) => {
                    prop_assert!(msg.contains("particles") && msg.contains("limit"), "{msg}");
                }
                ParamError::Malformed(_) => {
                    prop_assert!(false, "a refusal that names no key: {msg}");
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(384))]

    /// JSON layers (a `--params` file's object, then another) of any keys and values.
    #[test]
    fn any_parameter_layers_resolve_or_are_refused_by_key(
        case in any::<prop::sample::Index>(),
        first in prop::collection::vec(entry(), 0..5),
        second in prop::collection::vec(entry(), 0..3),
        profile in prop::sample::select(vec![Profile::Quick, Profile::Standard, Profile::Full]),
    ) {
        let reg = registry();
        let case = reg[case.index(reg.len())];
        let layers = vec![layer(case, &first), layer(case, &second)];
        let outcome = case.resolve(profile, &layers);
        check_outcome(case, &layers, outcome)?;
    }

    /// `--set KEY=VALUE` of any text: the value parses as JSON or is taken as a string.
    #[test]
    fn any_set_argument_is_parsed_then_resolved_or_refused(
        case in any::<prop::sample::Index>(),
        key in any::<prop::sample::Index>(),
        value in prop_oneof![
            "\\PC{0,16}",
            json_value().prop_map(|v| v.to_string()),
            any::<f64>().prop_map(|x| format!("{x}")),
            any::<f64>().prop_map(|x| format!("{x:e}")),
        ],
        raw in "\\PC{0,16}",
    ) {
        let reg = registry();
        let case = reg[case.index(reg.len())];
        let specs = case.specs();
        let spec_key = specs[key.index(specs.len())].key;
        for arg in [format!("{spec_key}={value}"), raw.clone()] {
            match params::parse_set(&arg) {
                Ok((k, v)) => {
                    let mut m = Map::new();
                    m.insert(k, v);
                    let layers = vec![m];
                    let outcome = case.resolve(Profile::Quick, &layers);
                    check_outcome(case, &layers, outcome)?;
                }
                Err(e) => {
                    prop_assert!(!arg.contains('='), "{arg}: {e}");
                    prop_assert!(e.to_string().contains("KEY=VALUE"), "{e}");
                }
            }
        }
    }

    /// A `--params` file of any bytes.
    #[test]
    fn a_parameter_file_of_any_bytes_is_read_or_refused(
        bytes in prop_oneof![
            prop::collection::vec(any::<u8>(), 0..64),
            json_value().prop_map(|v| v.to_string().into_bytes()),
        ],
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        std::fs::write(&path, &bytes).unwrap();
        let is_object = serde_json::from_slice::<Value>(&bytes).is_ok_and(|v| v.is_object());
        match params::read_params_file(&path) {
            Ok(_) => prop_assert!(is_object),
            Err(e) => {
                prop_assert!(!is_object, "{e}");
                prop_assert!(e.to_string().contains(&path.display().to_string()), "{e}");
            }
        }
    }
}

/// Every JSON pointer to a value inside `v` (not the root).
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{at}/{k}");
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        Value::Array(items) => {
            for (k, x) in items.iter().enumerate() {
                let p = format!("{at}/{k}");
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        _ => {}
    }
}

fn ti6al4v() -> Value {
    let text = std::fs::read_to_string(harness::material::path_of("ti6al4v")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// A material file's refusal names the file, and the field unless the file itself is the
/// problem (it cannot be read, it is not JSON).
fn check_material(
    path: &Path,
    outcome: Result<meltsph::material::Material, harness::material::MaterialFileError>,
    json: bool,
) -> Result<(), TestCaseError> {
    if let Err(e) = outcome {
        let msg = e.to_string();
        prop_assert_eq!(&e.path, path);
        prop_assert!(msg.contains(&path.display().to_string()), "{msg}");
        if json {
            prop_assert!(!e.field.is_empty(), "no field named: {msg}");
            prop_assert!(msg.contains(&format!("`{}`", e.field)), "{msg}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(256))]

    /// A material file of any bytes (not UTF-8, not JSON, any JSON).
    #[test]
    fn a_material_file_of_any_bytes_is_refused_with_its_name(
        bytes in prop_oneof![
            prop::collection::vec(any::<u8>(), 0..64),
            json_value().prop_map(|v| v.to_string().into_bytes()),
        ],
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.json");
        std::fs::write(&path, &bytes).unwrap();
        let outcome = harness::material::load_file(&path);
        prop_assert!(outcome.is_err(), "{bytes:?} is a material");
        check_material(&path, outcome, false)?;
    }

    /// The Ti6Al4V file with one value replaced by any JSON, removed, or a key added: a
    /// material that passes every check, or a refusal naming the field.
    #[test]
    fn a_damaged_material_file_is_refused_by_field(
        which in any::<prop::sample::Index>(),
        how in 0u8..3,
        value in json_value(),
        key in "[a-z_]{1,8}",
    ) {
        let mut file = ti6al4v();
        let mut all = Vec::new();
        pointers(&file, String::new(), &mut all);
        let at = &all[which.index(all.len())];
        let (parent, last) = at.rsplit_once('/').unwrap();
        match how {
            0 => *file.pointer_mut(at).unwrap() = value,
            1 => match file.pointer_mut(parent).unwrap() {
                Value::Object(m) => {
                    m.remove(last);
                }
                Value::Array(items) => {
                    items.remove(last.parse::<usize>().unwrap());
                }
                _ => unreachable!(),
            },
            _ => {
                if let Value::Object(m) = file.pointer_mut(parent).unwrap() {
                    m.insert(format!("x_{key}"), value);
                }
            }
        }
        let path = PathBuf::from("damaged.json");
        let outcome = harness::material::parse(&path, &file.to_string());
        check_material(&path, outcome, true)?;
    }
}

#[test]
fn the_paper_materials_and_every_default_pass_the_checks_without_warnings() {
    // The checks refuse nothing and warn of nothing at the profiles the cases ship with.
    for case in registry() {
        for profile in [Profile::Quick, Profile::Standard, Profile::Full] {
            let v = case
                .resolve(profile, &[])
                .unwrap_or_else(|e| panic!("{} {}: {e}", case.id(), profile.name()));
            assert_eq!(
                case.warnings(&v),
                Vec::<String>::new(),
                "{} {}",
                case.id(),
                profile.name()
            );
        }
    }
    let spec = Allowed::Material { constant: false };
    assert!(spec.admits(&json!("ti6al4v")) && spec.admits(&json!("316l")));
}

#[test]
fn a_low_sound_speed_warns_in_every_case_with_an_expected_speed() {
    for (id, c0) in [
        ("dam-break", 4.0),
        ("square-droplet", 0.4),
        ("droplet-collision", 9.0),
        ("droplet-drift", 9.0),
        ("marangoni-layer", 0.3),
    ] {
        let case = registry().into_iter().find(|c| c.id() == id).unwrap();
        let mut set = Map::new();
        set.insert("c0".into(), json!(c0));
        let v = case.resolve(Profile::Quick, &[set]).unwrap();
        let w = case.warnings(&v);
        assert_eq!(w.len(), 1, "{id}: {w:?}");
        assert!(
            w[0].contains(&format!("c0 = {c0} m/s")) && w[0].contains("(U / c0)^2 = "),
            "{id}: {w:?}"
        );
    }
}

#[test]
fn absurd_sizes_saturate_and_are_refused_as_too_large() {
    // front_depth = 1e300 made stefan-melting's row count
    // usize::MAX + 3, which wraps (release) or panics (debug); texturing's column count the
    // same. The estimate now saturates and the scene is refused.
    for (id, key, value) in [
        ("stefan-melting", "front_depth", 1e300),
        ("texturing-ti6al4v", "half_width", 1e300),
        ("conduction-flux", "depth", 1e300),
        ("moving-source", "time_factor", 10.0),
    ] {
        let case = registry().into_iter().find(|c| c.id() == id).unwrap();
        let mut set = Map::new();
        set.insert(key.into(), json!(value));
        if id == "moving-source" {
            set.insert("dx_over_length".into(), json!(0.01));
        }
        match case.resolve(Profile::Quick, &[set]) {
            Err(ParamError::SceneTooLarge(_)) => {}
            other => panic!("{id} {key} = {value}: {other:?}"),
        }
    }
}

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    harness::output::read_tree(dir).unwrap()
}

#[test]
fn a_rejected_run_leaves_the_earlier_report_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reports");
    let harness = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_harness"))
            .args(["--quiet", "run"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = harness(&["gradient-linear", "--profile", "quick"]);
    assert_eq!(code, Some(0), "{err}");
    let before = snapshot(&out);
    assert!(before.contains_key(Path::new("gradient-linear/metrics.csv")));
    let garbage = dir.path().join("garbage.json");
    std::fs::write(&garbage, [0xff, 0xfe, b'{', 0x00, b'"']).unwrap();
    let garbage = garbage.to_str().unwrap();
    let material = format!("material={garbage}");
    let rejected: Vec<Vec<&str>> = vec![
        vec!["gradient-linear", "--profile", "quick", "--set", "dx=-1"],
        vec!["gradient-linear", "--params", garbage],
        vec!["gradient-linear", "--set", "repeats=1e300"],
        vec!["conduction-flux", "--set", &material],
        vec!["texturing-ti6al4v", "--set", "beam_centre=1"],
        vec!["square-droplet", "--set", "length=1e-3"],
        vec!["stefan-melting", "--set", "front_depth=1e300"],
        vec!["gradient-linear", "dam-break", "--set", "dx=1e-9"],
    ];
    for args in &rejected {
        let (code, err) = harness(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert_eq!(snapshot(&out), before, "{args:?} changed the report");
    }
    // And in-process, with arbitrary refused layers.
    let reg = registry();
    let case = reg
        .iter()
        .copied()
        .find(|c| c.id() == "gradient-linear")
        .unwrap();
    let mut runner = proptest::test_runner::TestRunner::new(config(64));
    runner
        .run(&prop::collection::vec(entry(), 1..4), |entries| {
            let layers = vec![layer(case, &entries)];
            if case.resolve(Profile::Quick, &layers).is_ok() {
                return Ok(());
            }
            let opts = harness::run::Options {
                profile: Profile::Quick,
                out: out.clone(),
                layers,
                threads: 1,
                reference_root: harness::reference::default_root(),
                quiet: true,
                vtk: None,
                checkpoint_every: None,
            };
            let e = harness::run::run_cases(&[case], &reg, &opts).unwrap_err();
            prop_assert_eq!(e.exit_code(), 2, "{}", e);
            prop_assert!(snapshot(&out) == before, "{} changed the report", e);
            Ok(())
        })
        .unwrap();
}
