//! Case parameters: typed serde structs with the paper's defaults, SI snake_case keys, a unit
//! and an allowed range for every key.
//!
//! A case declares its parameters once with [`case_params!`]; that single declaration gives
//! the struct, its defaults, and the [`ParamSpec`] list that validation and `harness describe`
//! read. Resolution order: defaults, then the profile's overrides, then `--params FILE.json`,
//! then each `--set KEY=VALUE`. An unknown key, a value of the wrong type or a value outside
//! its range, an empty list or a list with a repeated item (every list parameter selects what
//! runs: schemes, resolutions, noise levels), and a scene above the particle limit
//! ([`crate::size`]) are a [`ParamError`] naming the key and what is allowed.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use std::fmt;
use thiserror::Error;

/// One bound of a numeric range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// No bound.
    None,
    /// The value may equal it.
    Inclusive(f64),
    /// The value must differ from it.
    Exclusive(f64),
}

/// What values a key accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Allowed {
    /// Any value of the key's type (booleans).
    Any,
    /// A number (or every number of a list) inside the range.
    Range(Bound, Bound),
    /// One of these strings (enumerations; serde rejects the others too).
    OneOf(&'static [&'static str]),
    /// A material ([`crate::material`]): the name of a file of `reference-data/materials/` or a
    /// path to a `.json` file, read and checked when the parameters are resolved; with
    /// `constant`, also the word `constant` (the case's own constant properties).
    Material {
        /// Whether `constant` is allowed.
        constant: bool,
    },
}

impl Allowed {
    /// x > 0.
    pub const fn positive() -> Self {
        Self::Range(Bound::Exclusive(0.0), Bound::None)
    }
    /// x >= 0.
    pub const fn non_negative() -> Self {
        Self::Range(Bound::Inclusive(0.0), Bound::None)
    }
    /// lo <= x <= hi.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self::Range(Bound::Inclusive(lo), Bound::Inclusive(hi))
    }
    /// lo < x <= hi.
    pub const fn open_closed(lo: f64, hi: f64) -> Self {
        Self::Range(Bound::Exclusive(lo), Bound::Inclusive(hi))
    }
    /// x >= lo.
    pub const fn at_least(lo: f64) -> Self {
        Self::Range(Bound::Inclusive(lo), Bound::None)
    }

    /// Why `v` is not an allowed material (None when it is, or when this is not a material).
    fn material_error(&self, v: &Value) -> Option<String> {
        let Self::Material { constant } = self else {
            return None;
        };
        match v {
            Value::String(s) if *constant && s == "constant" => None,
            Value::String(s) => crate::material::load(s).err().map(|e| e.to_string()),
            _ => Some("a material is a string".into()),
        }
    }

    fn admits_number(&self, x: f64) -> bool {
        match self {
            Self::Range(lo, hi) => {
                let ok_lo = match lo {
                    Bound::None => true,
                    Bound::Inclusive(a) => x >= *a,
                    Bound::Exclusive(a) => x > *a,
                };
                let ok_hi = match hi {
                    Bound::None => true,
                    Bound::Inclusive(b) => x <= *b,
                    Bound::Exclusive(b) => x < *b,
                };
                x.is_finite() && ok_lo && ok_hi
            }
            _ => true,
        }
    }

    /// Whether `v` (the serialised value of a key) is allowed.
    pub fn admits(&self, v: &Value) -> bool {
        match (self, v) {
            (Self::Any, _) => true,
            (Self::Range(..), Value::Number(n)) => {
                n.as_f64().is_some_and(|x| self.admits_number(x))
            }
            (Self::Range(..), Value::Array(items)) => items.iter().all(|i| self.admits(i)),
            (Self::Range(..), _) => false,
            (Self::OneOf(names), Value::String(s)) => names.contains(&s.as_str()),
            (Self::OneOf(_), Value::Array(items)) => items.iter().all(|i| self.admits(i)),
            (Self::OneOf(_), _) => false,
            (Self::Material { .. }, v) => self.material_error(v).is_none(),
        }
    }
}

impl fmt::Display for Allowed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Any => write!(f, "any"),
            Self::OneOf(names) => write!(f, "one of {}", names.join(", ")),
            Self::Material { constant } => write!(
                f,
                "a material: {} (reference-data/materials/) or a path to a .json file{}",
                crate::material::NAMES.join(", "),
                if *constant { ", or constant" } else { "" }
            ),
            Self::Range(lo, hi) => {
                let lo = match lo {
                    Bound::None => "(-inf".to_string(),
                    Bound::Inclusive(a) => format!("[{a}"),
                    Bound::Exclusive(a) => format!("({a}"),
                };
                let hi = match hi {
                    Bound::None => "inf)".to_string(),
                    Bound::Inclusive(b) => format!("{b}]"),
                    Bound::Exclusive(b) => format!("{b})"),
                };
                write!(f, "{lo}, {hi}")
            }
        }
    }
}

/// A parameter key: its unit, meaning and allowed values.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    /// snake_case key.
    pub key: &'static str,
    /// SI unit ("-" for dimensionless or non-numeric).
    pub unit: &'static str,
    /// One-line meaning.
    pub doc: &'static str,
    /// Allowed values.
    pub allowed: Allowed,
}

/// A parameter set: a serde struct with defaults and specs (see [`case_params!`]).
pub trait ParamSet:
    Serialize + DeserializeOwned + Default + Clone + fmt::Debug + Send + Sync
{
    /// The spec of every key, in declaration order.
    fn specs() -> Vec<ParamSpec>;
    /// The case-level consistency check of values each inside its range ([`crate::consistency`]):
    /// a refusal naming the key and its range given the others, or warnings. None by default.
    fn check(&self) -> crate::consistency::Checked {
        Ok(Vec::new())
    }
}

/// A bad parameter.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// A key that the case does not have.
    #[error("unknown parameter `{key}` for case {case}; the parameters are: {allowed}")]
    UnknownKey {
        /// Case id.
        case: String,
        /// The key given.
        key: String,
        /// Comma-separated list of valid keys.
        allowed: String,
    },
    /// A value of the wrong type or outside its range.
    #[error(
        "parameter `{key}` of case {case}: {value} is not allowed ({reason}); allowed: {allowed}"
    )]
    BadValue {
        /// Case id.
        case: String,
        /// The key.
        key: String,
        /// The value given, as JSON.
        value: String,
        /// What went wrong.
        reason: String,
        /// What is allowed, with the unit.
        allowed: String,
    },
    /// The parameters ask for a scene larger than the particle limit (see [`crate::size`]).
    #[error("{0}")]
    SceneTooLarge(Box<SceneTooLarge>),
    /// A `--set` argument without `=`, or a params file that is not a JSON object.
    #[error("{0}")]
    Malformed(String),
}

/// A scene above the particle limit: what the message says.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneTooLarge {
    /// Case id.
    pub case: String,
    /// The estimated particle count (fluid and walls) of the largest scene.
    pub particles: f64,
    /// The parameters set for the run, the likely cause.
    pub set: Map<String, Value>,
    /// The limit.
    pub limit: f64,
}

impl fmt::Display for SceneTooLarge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let set = if self.set.is_empty() {
            String::new()
        } else {
            format!("; set for this run: {}", assignments(&self.set))
        };
        write!(
            f,
            "case {}: the largest scene of this run would hold about {:.3e} particles ({}{set}), more than the limit of {:.0} ({}); use a coarser resolution or a smaller domain, or raise the limit with {}",
            self.case,
            self.particles,
            crate::size::memory_text(self.particles),
            self.limit,
            crate::size::LIMIT_WHY,
            crate::size::MAX_PARTICLES_VAR
        )
    }
}

/// `dx = 0.01, schemes = ["kgc"]`: parameters as the messages list them.
pub fn assignments(set: &Map<String, Value>) -> String {
    set.iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Declares a parameter struct with its defaults, units and allowed ranges, and optionally the
/// case-level consistency check ([`ParamSet::check`]) after the struct: `check = FUNCTION;`,
/// a `fn(&Struct) -> consistency::Checked`.
///
/// ```text
/// case_params! {
///     /// Parameters of the dam break.
///     pub struct DamBreakParams {
///         /// Initial particle spacing.
///         dx: f64 = 0.005, "m", Allowed::positive();
///     }
///     check = consistency;
/// }
/// ```
#[macro_export]
macro_rules! case_params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])+
                $field:ident : $ty:ty = $default:expr, $unit:literal, $allowed:expr;
            )*
        }
        $(check = $check:path;)?
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $( $(#[doc = $doc])+ pub $field: $ty, )*
        }
        impl Default for $name {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }
        impl $crate::params::ParamSet for $name {
            fn specs() -> Vec<$crate::params::ParamSpec> {
                vec![$(
                    $crate::params::ParamSpec {
                        key: stringify!($field),
                        unit: $unit,
                        doc: concat!($($doc),+).trim_ascii(),
                        allowed: $allowed,
                    },
                )*]
            }
            $(
                fn check(&self) -> $crate::consistency::Checked {
                    $check(self)
                }
            )?
        }
    };
}

/// What a key allows, with its unit; a list parameter (`list`) is a non-empty list of distinct
/// items, each allowed.
fn allowed_text(spec: &ParamSpec, list: bool) -> String {
    let each = if spec.unit == "-" {
        spec.allowed.to_string()
    } else {
        format!("{} {}", spec.allowed, spec.unit)
    };
    if list {
        format!("a non-empty list of distinct items, each {each}")
    } else {
        each
    }
}

/// Merges `overrides` into `base`; every key of `overrides` must exist in `base`.
fn merge(
    case: &str,
    base: &mut Map<String, Value>,
    overrides: &Map<String, Value>,
    specs: &[ParamSpec],
) -> Result<(), ParamError> {
    for (k, v) in overrides {
        match base.get_mut(k) {
            Some(slot) => *slot = v.clone(),
            None => {
                return Err(ParamError::UnknownKey {
                    case: case.into(),
                    key: k.clone(),
                    allowed: specs.iter().map(|s| s.key).collect::<Vec<_>>().join(", "),
                });
            }
        }
    }
    Ok(())
}

/// Parses `KEY=VALUE`: VALUE as JSON when it parses (numbers, booleans, lists), else a string.
pub fn parse_set(arg: &str) -> Result<(String, Value), ParamError> {
    let (k, v) = arg
        .split_once('=')
        .ok_or_else(|| ParamError::Malformed(format!("--set expects KEY=VALUE, got `{arg}`")))?;
    let value = serde_json::from_str(v).unwrap_or_else(|_| Value::String(v.to_string()));
    Ok((k.trim().to_string(), value))
}

/// Resolves a parameter set: defaults, then each layer of overrides in order, then the checks.
pub fn resolve<P: ParamSet>(case: &str, layers: &[Map<String, Value>]) -> Result<P, ParamError> {
    let Value::Object(mut merged) =
        serde_json::to_value(P::default()).expect("parameters serialise")
    else {
        unreachable!("a parameter struct serialises to an object")
    };
    let defaults = merged.clone();
    let specs = P::specs();
    for layer in layers {
        merge(case, &mut merged, layer, &specs)?;
    }
    let spec_of = |key: &str| specs.iter().find(|s| s.key == key);
    let params: P = match serde_json::from_value(Value::Object(merged.clone())) {
        Ok(p) => p,
        Err(e) => {
            // Find the key whose value does not deserialise, to name it.
            for (k, v) in &merged {
                if defaults.get(k) == Some(v) {
                    continue;
                }
                let mut probe = defaults.clone();
                probe.insert(k.clone(), v.clone());
                if let Err(e) = serde_json::from_value::<P>(Value::Object(probe)) {
                    return Err(ParamError::BadValue {
                        case: case.into(),
                        key: k.clone(),
                        value: v.to_string(),
                        reason: e.to_string(),
                        allowed: spec_of(k)
                            .map(|s| allowed_text(s, defaults[k].is_array()))
                            .unwrap_or_default(),
                    });
                }
            }
            return Err(ParamError::Malformed(format!(
                "parameters of case {case}: {e}"
            )));
        }
    };
    let Value::Object(resolved) = serde_json::to_value(&params).expect("parameters serialise")
    else {
        unreachable!()
    };
    for spec in &specs {
        let v = &resolved[spec.key];
        let bad = |reason: String| ParamError::BadValue {
            case: case.into(),
            key: spec.key.into(),
            value: v.to_string(),
            reason,
            allowed: allowed_text(spec, v.is_array()),
        };
        if !spec.allowed.admits(v) {
            return Err(bad(spec
                .allowed
                .material_error(v)
                .unwrap_or_else(|| "out of range".into())));
        }
        if let Value::Array(items) = v {
            // Every list parameter of a case selects what runs (schemes, resolutions, noise
            // levels): an empty one runs nothing, a repeated item runs a variant twice under
            // one name.
            if items.is_empty() {
                return Err(bad("an empty list: at least one item is needed".into()));
            }
            if let Some(k) = (1..items.len()).find(|&k| items[..k].contains(&items[k])) {
                return Err(bad(format!("{} is listed twice", items[k])));
            }
        }
    }
    params.check().map_err(|e| ParamError::BadValue {
        case: case.into(),
        key: e.key.into(),
        value: e.value.to_string(),
        reason: e.reason,
        allowed: e.allowed,
    })?;
    Ok(params)
}

/// The warnings of the consistency check of resolved parameters ([`ParamSet::check`]); a
/// refused set has none (it never resolves).
pub fn warnings<P: ParamSet>(params: &P) -> Vec<String> {
    params.check().unwrap_or_default()
}

/// Reads a `--params` file: a JSON object of overrides.
pub fn read_params_file(path: &std::path::Path) -> Result<Map<String, Value>, ParamError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        ParamError::Malformed(format!(
            "cannot read parameter file {}: {e}",
            path.display()
        ))
    })?;
    match serde_json::from_str::<Value>(&text) {
        Ok(Value::Object(m)) => Ok(m),
        Ok(_) => Err(ParamError::Malformed(format!(
            "parameter file {} must hold a JSON object of key: value pairs",
            path.display()
        ))),
        Err(e) => Err(ParamError::Malformed(format!(
            "parameter file {} is not valid JSON: {e}",
            path.display()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    case_params! {
        /// Test parameters.
        pub struct TestParams {
            /// Spacing.
            dx: f64 = 0.01, "m", Allowed::positive();
            /// Count.
            count: usize = 3, "-", Allowed::closed(1.0, 10.0);
            /// Flag.
            flag: bool = false, "-", Allowed::Any;
            /// Scheme.
            scheme: String = "a".into(), "-", Allowed::OneOf(&["a", "b"]);
            /// Levels.
            levels: Vec<f64> = vec![0.1, 0.2], "1", Allowed::closed(0.0, 1.0);
        }
    }

    fn obj(v: Value) -> Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn layers_apply_in_order() {
        let p: TestParams = resolve(
            "t",
            &[
                obj(json!({"dx": 0.5})),
                obj(json!({"dx": 0.25, "flag": true})),
            ],
        )
        .unwrap();
        assert_eq!(p.dx, 0.25);
        assert!(p.flag);
        assert_eq!(p.count, 3);
        assert_eq!(TestParams::specs()[0].doc, "Spacing.");
    }

    #[test]
    fn errors_name_the_key_and_the_range() {
        let e = resolve::<TestParams>("t", &[obj(json!({"dy": 1.0}))]).unwrap_err();
        assert!(
            e.to_string().contains("`dy`") && e.to_string().contains("dx, count, flag, scheme"),
            "{e}"
        );
        let e = resolve::<TestParams>("t", &[obj(json!({"dx": -1.0}))]).unwrap_err();
        assert!(
            e.to_string().contains("`dx`") && e.to_string().contains("(0, inf) m"),
            "{e}"
        );
        let e = resolve::<TestParams>("t", &[obj(json!({"count": 11}))]).unwrap_err();
        assert!(e.to_string().contains("[1, 10]"), "{e}");
        let e = resolve::<TestParams>("t", &[obj(json!({"count": "x"}))]).unwrap_err();
        assert!(
            e.to_string().contains("`count`") && e.to_string().contains("invalid type"),
            "{e}"
        );
        let e = resolve::<TestParams>("t", &[obj(json!({"scheme": "c"}))]).unwrap_err();
        assert!(e.to_string().contains("one of a, b"), "{e}");
    }

    #[test]
    fn a_list_needs_distinct_items() {
        let e = resolve::<TestParams>("t", &[obj(json!({"levels": []}))]).unwrap_err();
        assert!(
            e.to_string().contains("`levels`")
                && e.to_string().contains("an empty list")
                && e.to_string()
                    .contains("a non-empty list of distinct items, each [0, 1] 1"),
            "{e}"
        );
        let e = resolve::<TestParams>("t", &[obj(json!({"levels": [0.1, 0.1]}))]).unwrap_err();
        assert!(e.to_string().contains("0.1 is listed twice"), "{e}");
        let e = resolve::<TestParams>("t", &[obj(json!({"levels": [2.0]}))]).unwrap_err();
        assert!(e.to_string().contains("out of range"), "{e}");
        let e = resolve::<TestParams>("t", &[obj(json!({"levels": "x"}))]).unwrap_err();
        assert!(e.to_string().contains("a non-empty list"), "{e}");
        let p: TestParams = resolve("t", &[obj(json!({"levels": [0.5]}))]).unwrap();
        assert_eq!(p.levels, vec![0.5]);
    }

    #[test]
    fn set_values_parse_as_json_then_string() {
        assert_eq!(parse_set("dx=0.5").unwrap(), ("dx".into(), json!(0.5)));
        assert_eq!(
            parse_set("scheme=b").unwrap(),
            ("scheme".into(), json!("b"))
        );
        assert!(parse_set("dx").is_err());
    }
}
