//! Metric rows (the CSV contract) and the gates that judge them.
//!
//! `metrics.csv` has exactly the header [`HEADER`]:
//! `case,variant,metric,value,unit,reference,threshold,pass,lower,parameters`. A row with a
//! threshold is a gate. Its verdict is
//! - with a reference: `|value - reference| <= threshold` (a quantity within a tolerance);
//! - with a lower bound (a band, no reference): `lower <= value <= threshold`;
//! - otherwise: `value <= threshold` (an error, or a quantity that must stay below a bound).
//!
//! A value that is not finite (NaN, infinite) never passes. `parameters` says under which
//! parameters the verdict was obtained: `profile` (the profile's own parameters: the gate's
//! verdict at that profile) or `overridden` (a `--set` or `--params` changed a parameter: a
//! non-standard run, whose verdicts are not the gates' verdicts at the profile).
//!
//! Gates are data: `reference-data/<case>/gates.json` lists them (see [`GateSpec`]): the metric,
//! a variant pattern, a threshold (one, or one per profile: a gate applies only at the profiles
//! it has a threshold for), an optional `reference` (the value the gate compares with when it
//! is not the case's own, e.g. the value a biased estimator gives on the lattice, derived in the
//! case's README), an optional `lower` bound (a band), the justification, and, for a claim that
//! does not reproduce on our code, an expected failure:
//!
//! ```text
//! "xfail": {"reason": "...", "profiles": ["standard", "full"], "ceiling": 0.5}
//! ```
//!
//! An expected failure applies only at the profiles it names. There a value beyond the
//! threshold but within the ceiling (measured like the threshold: around the reference if there
//! is one) is `xfail` (reported, not counted); a value beyond the ceiling, or NaN, is `fail`; a
//! value within the threshold is `xpass`: the gate passes and the xfail should be removed (it
//! counts as a pass, and the output and the report say so). At the other profiles the gate is
//! an ordinary one.
//!
//! Two rules of the harness complete the data, so that a gate cannot be dodged by leaving out
//! the rows it judges:
//! - a gate that judges no row at a profile where it has a threshold fails the case: it is
//!   written as a row of its own (variant = the gate's pattern, value `nan`, unit `-`, `fail`);
//! - every `completed` row (a variant that reached its end time has 1, one that stopped 0; see
//!   [`crate::case::CaseOutput::record_stop`]) of a variant that any gate of the case names is a
//!   gate: reference 1, threshold 0. A variant with gates that stops fails the case.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use crate::case::Profile;

/// The verdict of a gated row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The gate holds.
    Pass,
    /// The gate holds although it is a recorded expected failure at this profile: counted as a
    /// pass, reported so that someone removes the `xfail`.
    Xpass,
    /// The gate fails within the ceiling of its recorded expected failure: reported, not
    /// counted.
    Xfail,
    /// The gate fails: the run fails.
    Fail,
}

impl Verdict {
    /// Every verdict, from the best to the worst.
    pub const ALL: [Verdict; 4] = [Self::Pass, Self::Xpass, Self::Xfail, Self::Fail];

    /// Lower-case name, as in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pass => "pass",
            Self::Xpass => "xpass",
            Self::Xfail => "xfail",
            Self::Fail => "fail",
        }
    }

    /// The verdict of a name (None for anything else).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Under which parameters a row was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Parameters {
    /// The profile's own parameters: the verdicts are the gates' verdicts at that profile.
    Profile,
    /// Some parameter was set for the run (`--set`, `--params`): a non-standard run.
    Overridden,
}

impl Parameters {
    /// Lower-case name, as in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            Self::Profile => "profile",
            Self::Overridden => "overridden",
        }
    }

    /// From the CSV name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Profile, Self::Overridden]
            .into_iter()
            .find(|p| p.name() == name)
    }
}

/// One row of `metrics.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricRow {
    /// Case id.
    pub case: String,
    /// The method or parameter setting the row is about.
    pub variant: String,
    /// Metric name.
    pub metric: String,
    /// Measured value.
    pub value: f64,
    /// Unit of value, reference and threshold ("1" for dimensionless).
    pub unit: String,
    /// Reference value, when the metric is compared with one.
    pub reference: Option<f64>,
    /// Gate threshold, for gated rows (the upper bound of a band).
    pub threshold: Option<f64>,
    /// Verdict, for gated rows.
    pub pass: Option<Verdict>,
    /// The lower bound of a band gate.
    pub lower: Option<f64>,
    /// Under which parameters the row was obtained (None in files written before it was
    /// recorded).
    pub parameters: Option<Parameters>,
}

impl MetricRow {
    /// An informative row (no reference, no gate).
    pub fn info(
        variant: impl Into<String>,
        metric: impl Into<String>,
        value: f64,
        unit: impl Into<String>,
    ) -> Self {
        Self {
            case: String::new(),
            variant: variant.into(),
            metric: metric.into(),
            value,
            unit: unit.into(),
            reference: None,
            threshold: None,
            pass: None,
            lower: None,
            parameters: None,
        }
    }

    /// A row compared with a reference value (gated if `gates.json` names it).
    pub fn with_reference(mut self, reference: f64) -> Self {
        self.reference = Some(reference);
        self
    }

    /// The verdict of this row against `threshold` (the rule in the module doc; the row's
    /// reference and lower bound take part).
    pub fn holds(&self, threshold: f64) -> bool {
        let v = self.value;
        if !v.is_finite() {
            return false;
        }
        match (self.reference, self.lower) {
            (Some(r), _) => (v - r).abs() <= threshold,
            (None, Some(lo)) => lo <= v && v <= threshold,
            (None, None) => v <= threshold,
        }
    }

    /// Whether the value lies within the ceiling of an expected failure (measured as the
    /// threshold is: around the reference, else as an upper bound). NaN never does.
    pub fn within_ceiling(&self, ceiling: f64) -> bool {
        let v = self.value;
        v.is_finite()
            && match self.reference {
                Some(r) => (v - r).abs() <= ceiling,
                None => v <= ceiling,
            }
    }
}

/// A threshold for every profile, or one for all.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Threshold {
    /// The same threshold at every profile.
    All(f64),
    /// A threshold per profile; a missing profile means the gate does not apply there.
    PerProfile(BTreeMap<Profile, f64>),
}

impl Threshold {
    /// The value at a profile (None where the gate does not apply).
    pub fn at(&self, profile: Profile) -> Option<f64> {
        match self {
            Self::All(t) => Some(*t),
            Self::PerProfile(m) => m.get(&profile).copied(),
        }
    }

    /// `0.02`, or `quick 0.08, standard 0.02`.
    pub fn describe(&self) -> String {
        match self {
            Self::All(t) => fmt_num(*t),
            Self::PerProfile(m) => m
                .iter()
                .map(|(p, t)| format!("{} {}", p.name(), fmt_num(*t)))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

/// A recorded expected failure: a claim of the paper that does not reproduce on our code.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Xfail {
    /// Why: the measured values and their cause (also in the case's reference README).
    pub reason: String,
    /// The profiles where the failure is expected (measured); elsewhere the gate is ordinary.
    pub profiles: Vec<Profile>,
    /// The largest deviation accepted as the expected failure, measured as the threshold is;
    /// beyond it (or NaN) the gate fails. Argued from the measured value and the physics.
    pub ceiling: Threshold,
}

/// One gate of `gates.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GateSpec {
    /// Metric name it applies to.
    pub metric: String,
    /// Variant pattern: exact, or with `*` matching any run of characters.
    #[serde(default = "star")]
    pub variant: String,
    /// Threshold(s), in the metric's unit: the tolerance around the reference, else the upper
    /// bound.
    pub threshold: Threshold,
    /// The value compared with, when it is not the case's own reference (it replaces it in the
    /// row): e.g. what a biased estimator gives on the lattice, derived in the README.
    #[serde(default)]
    pub reference: Option<f64>,
    /// The lower bound of a band `lower <= value <= threshold` (a gate without a reference).
    #[serde(default)]
    pub lower: Option<Threshold>,
    /// Why this threshold: the source or the argument.
    pub justification: String,
    /// When set, a failure of this gate at the named profiles is an expected failure.
    #[serde(default)]
    pub xfail: Option<Xfail>,
}

fn star() -> String {
    "*".into()
}

impl GateSpec {
    /// The expected failure, if the gate has one at `profile`.
    pub fn xfail_at(&self, profile: Profile) -> Option<&Xfail> {
        self.xfail
            .as_ref()
            .filter(|x| x.profiles.contains(&profile))
    }

    /// The bounds in words: `threshold 0.02`, `reference 0.728, threshold 1e-9`, `band
    /// [-0.05, 0.2]`, with the expected failure's profiles and ceiling.
    pub fn describe(&self) -> String {
        let mut s = match (&self.reference, &self.lower) {
            (Some(r), _) => format!(
                "reference {}, threshold {}",
                fmt_num(*r),
                self.threshold.describe()
            ),
            (None, Some(lo)) => format!(
                "band from {} to {}",
                lo.describe(),
                self.threshold.describe()
            ),
            (None, None) => format!("threshold {}", self.threshold.describe()),
        };
        if let Some(x) = &self.xfail {
            s.push_str(&format!(
                "; expected failure at {} (ceiling {})",
                x.profiles
                    .iter()
                    .map(|p| p.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                x.ceiling.describe()
            ));
        }
        s
    }

    /// Checks the gate's own consistency (see the module doc); the message names the problem.
    fn check(&self) -> Result<(), String> {
        let profiles = [Profile::Quick, Profile::Standard, Profile::Full];
        let applies: Vec<Profile> = profiles
            .into_iter()
            .filter(|p| self.threshold.at(*p).is_some())
            .collect();
        if applies.is_empty() {
            return Err("has no threshold at any profile".into());
        }
        for &p in &applies {
            let t = self.threshold.at(p).expect("applies");
            if !t.is_finite() {
                return Err(format!("threshold at {} is not finite", p.name()));
            }
            if self.reference.is_some() && t < 0.0 {
                return Err(format!(
                    "threshold at {} is a tolerance around the reference and must be >= 0",
                    p.name()
                ));
            }
        }
        if let Some(r) = self.reference
            && !r.is_finite()
        {
            return Err("reference is not finite".into());
        }
        if let Some(lo) = &self.lower {
            if self.reference.is_some() {
                return Err("a band (`lower`) has no reference".into());
            }
            if self.xfail.is_some() {
                return Err("a band (`lower`) cannot be an expected failure".into());
            }
            for p in profiles {
                match (lo.at(p), self.threshold.at(p)) {
                    (Some(l), Some(t)) if l.is_finite() && l <= t => {}
                    (None, None) => {}
                    _ => {
                        return Err(format!(
                            "`lower` at {} must be finite, at most the threshold, and given exactly where the threshold is",
                            p.name()
                        ));
                    }
                }
            }
        }
        if let Some(x) = &self.xfail {
            if x.reason.trim().is_empty() {
                return Err("xfail has no reason".into());
            }
            if x.profiles.is_empty() {
                return Err("xfail names no profile".into());
            }
            for (k, p) in x.profiles.iter().enumerate() {
                if x.profiles[..k].contains(p) {
                    return Err(format!("xfail names {} twice", p.name()));
                }
                let Some(t) = self.threshold.at(*p) else {
                    return Err(format!(
                        "xfail names {}, where the gate has no threshold",
                        p.name()
                    ));
                };
                match x.ceiling.at(*p) {
                    Some(c) if c.is_finite() && c > t => {}
                    _ => {
                        return Err(format!(
                            "xfail needs a finite ceiling above the threshold at {}",
                            p.name()
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The gates of a case, read from `reference-data/<case>/gates.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gates {
    /// The gates, in order: the first that has a threshold at the profile and matches a row
    /// judges it.
    pub gates: Vec<GateSpec>,
}

/// The metric every variant that stops or completes reports (1 completed, 0 stopped).
pub const COMPLETED: &str = "completed";

/// The justification of the harness's rule on [`COMPLETED`] (for the report).
pub const COMPLETED_RULE: &str = "harness rule: every variant that a gate names must reach its end time (reference 1, threshold 0); a variant with gates that stops fails the case";

impl Gates {
    /// Reads `gates.json` from a case's reference directory (no file: no gates) and checks
    /// every gate (see the module doc).
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join("gates.json");
        if !path.exists() {
            return Ok(Self::default());
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("{}", path.display()))
    }

    /// Parses and checks the text of a `gates.json`.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        let value: serde_json::Value = serde_json::from_str(text)?;
        // An xfail as a bare string (before issue 17) had neither profiles nor a ceiling: any
        // value, NaN included, passed as an expected failure. Say so instead of serde's
        // "expected struct".
        if let Some(gates) = value.get("gates").and_then(|g| g.as_array()) {
            for (k, g) in gates.iter().enumerate() {
                if g.get("xfail").is_some_and(|x| x.is_string()) {
                    anyhow::bail!(
                        "gate {k} (`{}`): `xfail` must be an object {{\"reason\": ..., \"profiles\": [...], \"ceiling\": ...}}: an expected failure applies only at the profiles it names and fails above its ceiling",
                        g.get("metric").and_then(|m| m.as_str()).unwrap_or("?")
                    );
                }
            }
        }
        let gates: Gates = serde_json::from_value(value)?;
        for (k, g) in gates.gates.iter().enumerate() {
            g.check().map_err(|e| {
                anyhow::anyhow!("gate {k} (`{}`, variant `{}`) {e}", g.metric, g.variant)
            })?;
        }
        Ok(gates)
    }

    /// The index of the gate for a row at a profile, and its threshold, if any.
    pub fn find(&self, variant: &str, metric: &str, profile: Profile) -> Option<(usize, f64)> {
        self.gates.iter().enumerate().find_map(|(k, g)| {
            if g.metric != metric || !glob_match(&g.variant, variant) {
                return None;
            }
            Some((k, g.threshold.at(profile)?))
        })
    }

    /// Judges `rows` (of case `case`) at `profile`: sets threshold, bounds and verdict on
    /// every row a gate names, applies the rule on [`COMPLETED`], and appends a failing row for
    /// every gate that judged no row. Returns a remark for each failure that the rows alone do
    /// not explain (a gate without rows, a value beyond an xfail ceiling, an xpass).
    pub fn apply(&self, case: &str, rows: &mut Vec<MetricRow>, profile: Profile) -> Vec<String> {
        let mut notes = Vec::new();
        let mut judged = vec![false; self.gates.len()];
        for row in rows.iter_mut() {
            let Some((k, t)) = self.find(&row.variant, &row.metric, profile) else {
                continue;
            };
            judged[k] = true;
            let gate = &self.gates[k];
            if let Some(r) = gate.reference {
                row.reference = Some(r);
            }
            row.lower = gate.lower.as_ref().and_then(|l| l.at(profile));
            row.threshold = Some(t);
            let holds = row.holds(t);
            row.pass = Some(match gate.xfail_at(profile) {
                None if holds => Verdict::Pass,
                None => Verdict::Fail,
                Some(_) if holds => {
                    notes.push(format!(
                        "xpass: {} {} = {} now passes its gate (threshold {}): remove the xfail at {} from gates.json",
                        row.variant,
                        row.metric,
                        fmt_num(row.value),
                        fmt_num(t),
                        profile.name()
                    ));
                    Verdict::Xpass
                }
                Some(x) => {
                    let c = x.ceiling.at(profile).expect("checked at load");
                    if row.within_ceiling(c) {
                        Verdict::Xfail
                    } else {
                        notes.push(format!(
                            "{} {} = {} is beyond the ceiling {} of its expected failure: fail",
                            row.variant,
                            row.metric,
                            fmt_num(row.value),
                            fmt_num(c)
                        ));
                        Verdict::Fail
                    }
                }
            });
        }
        for row in rows.iter_mut() {
            if row.metric != COMPLETED || row.threshold.is_some() {
                continue;
            }
            let named = self
                .gates
                .iter()
                .any(|g| g.threshold.at(profile).is_some() && glob_match(&g.variant, &row.variant));
            if named {
                row.reference = Some(1.0);
                row.threshold = Some(0.0);
                row.pass = Some(if row.holds(0.0) {
                    Verdict::Pass
                } else {
                    Verdict::Fail
                });
            }
        }
        for (k, gate) in self.gates.iter().enumerate() {
            let Some(t) = gate.threshold.at(profile) else {
                continue;
            };
            if judged[k] {
                continue;
            }
            notes.push(format!(
                "gate `{}` (variant `{}`) of gates.json judged no row at the {} profile: fail",
                gate.metric,
                gate.variant,
                profile.name()
            ));
            rows.push(MetricRow {
                case: case.to_string(),
                variant: gate.variant.clone(),
                metric: gate.metric.clone(),
                value: f64::NAN,
                unit: "-".into(),
                reference: gate.reference,
                threshold: Some(t),
                pass: Some(Verdict::Fail),
                lower: gate.lower.as_ref().and_then(|l| l.at(profile)),
                parameters: None,
            });
        }
        notes
    }
}

/// `*` matches any run of characters; everything else matches itself.
pub fn glob_match(pattern: &str, text: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == text;
    }
    let mut rest = text;
    for (k, part) in parts.iter().enumerate() {
        if k == 0 {
            match rest.strip_prefix(part) {
                Some(r) => rest = r,
                None => return false,
            }
        } else if k == parts.len() - 1 {
            return rest.ends_with(part);
        } else {
            match rest.find(part) {
                Some(pos) => rest = &rest[pos + part.len()..],
                None => return false,
            }
        }
    }
    true
}

/// The header of `metrics.csv` and `summary.csv`.
pub const HEADER: [&str; 10] = [
    "case",
    "variant",
    "metric",
    "value",
    "unit",
    "reference",
    "threshold",
    "pass",
    "lower",
    "parameters",
];

/// Formats a number for the CSV: shortest round-trip representation.
pub fn fmt_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        format!("{x}").to_lowercase()
    }
}

/// Writes rows as CSV with the contract header.
pub fn write_csv(path: &Path, rows: &[MetricRow]) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record(HEADER)?;
    for r in rows {
        w.write_record([
            r.case.clone(),
            r.variant.clone(),
            r.metric.clone(),
            fmt_num(r.value),
            r.unit.clone(),
            r.reference.map(fmt_num).unwrap_or_default(),
            r.threshold.map(fmt_num).unwrap_or_default(),
            r.pass.map(|p| p.to_string()).unwrap_or_default(),
            r.lower.map(fmt_num).unwrap_or_default(),
            r.parameters
                .map(|p| p.name().to_string())
                .unwrap_or_default(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// Reads a `metrics.csv` back (also one written with the first eight columns only, before
/// `lower` and `parameters` were recorded).
pub fn read_csv(path: &Path) -> anyhow::Result<Vec<MetricRow>> {
    let mut r = csv::Reader::from_path(path)?;
    let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
    anyhow::ensure!(
        header == HEADER || header == HEADER[..8],
        "{}: unexpected header {:?}",
        path.display(),
        header
    );
    let num = |s: &str| -> anyhow::Result<Option<f64>> {
        if s.is_empty() {
            Ok(None)
        } else {
            Ok(Some(s.parse::<f64>()?))
        }
    };
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        let field = |k: usize| rec.get(k).unwrap_or("");
        out.push(MetricRow {
            case: rec[0].to_string(),
            variant: rec[1].to_string(),
            metric: rec[2].to_string(),
            value: rec[3].parse()?,
            unit: rec[4].to_string(),
            reference: num(&rec[5])?,
            threshold: num(&rec[6])?,
            pass: match &rec[7] {
                "" => None,
                name => Some(
                    Verdict::from_name(name)
                        .with_context(|| format!("{}: bad verdict {name}", path.display()))?,
                ),
            },
            lower: num(field(8))?,
            parameters: match field(9) {
                "" => None,
                name => Some(
                    Parameters::from_name(name)
                        .with_context(|| format!("{}: bad parameters {name}", path.display()))?,
                ),
            },
        });
    }
    Ok(out)
}

/// Rounds to `sig` significant figures (for snapshots that survive last-bit noise).
pub fn round_sig(x: f64, sig: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let mag = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(sig - 1 - mag);
    (x * scale).round() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob_match("*", "anything"));
        assert!(glob_match("geometric*", "geometric/R_over_dx=10"));
        assert!(glob_match("geometric/*", "geometric/R_over_dx=10"));
        assert!(!glob_match("geometric/*", "geometric-fit/R_over_dx=10"));
        assert!(glob_match("*/exact-ring/*", "kgc/exact-ring/R_over_dx=20"));
        assert!(!glob_match("kgc", "kgc/x"));
        assert!(glob_match("a*c", "abc") && !glob_match("a*c", "abd"));
    }

    #[test]
    fn verdict_rules() {
        let r = MetricRow::info("v", "m", 0.03, "1");
        assert!(r.holds(0.04) && !r.holds(0.02));
        let r = MetricRow::info("v", "radius_mm", 14.18, "mm").with_reference(14.142);
        assert!(r.holds(0.1414) && !r.holds(0.01));
        let r = MetricRow::info("v", "m", f64::NAN, "1");
        assert!(!r.holds(1e9));
        // A band: both sides.
        let mut r = MetricRow::info("v", "lead", 0.1, "1");
        r.lower = Some(-0.05);
        assert!(r.holds(0.2));
        r.value = -0.06;
        assert!(!r.holds(0.2));
        r.value = 0.21;
        assert!(!r.holds(0.2));
    }

    #[test]
    fn rounding_keeps_significant_figures() {
        assert_eq!(round_sig(123456.0, 3), 123000.0);
        assert_eq!(round_sig(0.000123456, 3), 0.000123);
        assert_eq!(round_sig(-9.876, 2), -9.9);
    }

    fn gates(text: &str) -> Gates {
        Gates::parse(text).unwrap()
    }

    #[test]
    fn the_first_gate_with_a_threshold_at_the_profile_judges() {
        let g = gates(
            r#"{"gates": [
                {"metric": "e", "variant": "a*", "threshold": {"quick": 0.1, "standard": 0.05}, "justification": "j"},
                {"metric": "e", "threshold": 0.01, "justification": "j"}
            ]}"#,
        );
        let mut rows = vec![
            MetricRow::info("a1", "e", 0.07, "1"),
            MetricRow::info("b", "e", 0.005, "1"),
            MetricRow::info("b", "other", 0.07, "1"),
        ];
        assert!(g.apply("c", &mut rows, Profile::Quick).is_empty());
        assert_eq!(rows[0].pass, Some(Verdict::Pass));
        assert_eq!(rows[1].pass, Some(Verdict::Pass));
        assert_eq!(rows[2].pass, None);
        g.apply("c", &mut rows, Profile::Standard);
        assert_eq!(rows[0].pass, Some(Verdict::Fail));
        // The first gate has no full threshold, so the second one judges a1 there.
        let mut full = vec![
            MetricRow::info("a1", "e", 0.07, "1"),
            MetricRow::info("b", "e", 0.005, "1"),
        ];
        g.apply("c", &mut full, Profile::Full);
        assert_eq!(full[0].pass, Some(Verdict::Fail));
        assert_eq!(full[0].threshold, Some(0.01));
    }

    const XFAIL: &str = r#"{"gates": [
        {"metric": "drift", "threshold": 0.25, "justification": "j",
         "xfail": {"reason": "measured 0.29", "profiles": ["standard"], "ceiling": 0.5}}
    ]}"#;

    fn judge(g: &Gates, value: f64, profile: Profile) -> (Verdict, Vec<String>) {
        let mut rows = vec![MetricRow::info("v", "drift", value, "1")];
        let notes = g.apply("c", &mut rows, profile);
        (rows[0].pass.unwrap(), notes)
    }

    #[test]
    fn an_xfail_applies_at_its_profiles_up_to_its_ceiling() {
        let g = gates(XFAIL);
        assert_eq!(judge(&g, 0.3, Profile::Standard).0, Verdict::Xfail);
        // Beyond the ceiling, or NaN: a failure.
        let (v, notes) = judge(&g, 0.6, Profile::Standard);
        assert_eq!(v, Verdict::Fail);
        assert!(notes[0].contains("beyond the ceiling 0.5"), "{notes:?}");
        assert_eq!(judge(&g, f64::NAN, Profile::Standard).0, Verdict::Fail);
        // At a profile it does not name, an ordinary gate.
        assert_eq!(judge(&g, 0.3, Profile::Quick).0, Verdict::Fail);
        assert_eq!(judge(&g, 0.2, Profile::Quick).0, Verdict::Pass);
        // Passing where it is expected to fail: xpass, with a remark.
        let (v, notes) = judge(&g, 0.2, Profile::Standard);
        assert_eq!(v, Verdict::Xpass);
        assert!(notes[0].contains("remove the xfail"), "{notes:?}");
    }

    #[test]
    fn an_xfail_ceiling_around_a_reference() {
        let g = gates(
            r#"{"gates": [{"metric": "ratio", "threshold": 0.02, "justification": "j",
                "xfail": {"reason": "r", "profiles": ["quick"], "ceiling": 0.1}}]}"#,
        );
        let mut rows = vec![
            MetricRow::info("v", "ratio", 0.95, "1").with_reference(1.0),
            MetricRow::info("w", "ratio", 1.15, "1").with_reference(1.0),
        ];
        g.apply("c", &mut rows, Profile::Quick);
        assert_eq!(rows[0].pass, Some(Verdict::Xfail));
        assert_eq!(rows[1].pass, Some(Verdict::Fail));
    }

    #[test]
    fn bad_gates_are_refused_with_the_reason() {
        let refused = |text: &str, needle: &str| {
            let e = Gates::parse(text).unwrap_err().to_string();
            assert!(e.contains(needle), "`{e}` lacks `{needle}`");
        };
        refused(
            r#"{"gates": [{"metric": "m", "threshold": 0.1, "justification": "j", "xfail": "old style"}]}"#,
            "`xfail` must be an object",
        );
        refused(
            r#"{"gates": [{"metric": "m", "threshold": 0.1, "justification": "j",
                "xfail": {"reason": "r", "profiles": ["standard"], "ceiling": 0.05}}]}"#,
            "ceiling above the threshold at standard",
        );
        refused(
            r#"{"gates": [{"metric": "m", "threshold": {"quick": 0.1}, "justification": "j",
                "xfail": {"reason": "r", "profiles": ["full"], "ceiling": 0.5}}]}"#,
            "names full, where the gate has no threshold",
        );
        refused(
            r#"{"gates": [{"metric": "m", "threshold": 0.1, "justification": "j",
                "xfail": {"reason": "r", "profiles": [], "ceiling": 0.5}}]}"#,
            "names no profile",
        );
        refused(
            r#"{"gates": [{"metric": "m", "threshold": 0.1, "lower": 0.2, "justification": "j"}]}"#,
            "at most the threshold",
        );
        refused(
            r#"{"gates": [{"metric": "m", "threshold": 0.1, "lower": 0.0, "reference": 1, "justification": "j"}]}"#,
            "has no reference",
        );
        refused(
            r#"{"gates": [{"metric": "m", "threshold": -0.1, "reference": 1, "justification": "j"}]}"#,
            "must be >= 0",
        );
    }

    #[test]
    fn a_gate_reference_replaces_the_rows_and_a_band_judges_both_sides() {
        let g = gates(
            r#"{"gates": [
                {"metric": "ratio", "variant": "none", "reference": 0.728, "threshold": 0.001, "justification": "j"},
                {"metric": "lead", "lower": -0.05, "threshold": 0.2, "justification": "j"}
            ]}"#,
        );
        let mut rows = vec![
            MetricRow::info("none", "ratio", 0.7279, "1").with_reference(1.0),
            MetricRow::info("v", "lead", -0.1, "1"),
        ];
        g.apply("c", &mut rows, Profile::Quick);
        assert_eq!(rows[0].reference, Some(0.728));
        assert_eq!(rows[0].pass, Some(Verdict::Pass));
        assert_eq!((rows[1].lower, rows[1].threshold), (Some(-0.05), Some(0.2)));
        assert_eq!(rows[1].pass, Some(Verdict::Fail));
    }

    #[test]
    fn a_gate_that_judges_no_row_fails_in_a_row_of_its_own() {
        let g = gates(
            r#"{"gates": [
                {"metric": "e", "variant": "geometric", "threshold": 0.04, "justification": "j"},
                {"metric": "e", "variant": "kgc", "threshold": {"standard": 0.04}, "justification": "j"}
            ]}"#,
        );
        let mut rows = vec![MetricRow::info("ccsf", "e", 0.01, "1")];
        let notes = g.apply("square-droplet", &mut rows, Profile::Quick);
        // The kgc gate does not apply at quick; the geometric one has no row.
        assert_eq!(rows.len(), 2, "{rows:?}");
        let missing = &rows[1];
        assert_eq!(
            (
                missing.case.as_str(),
                missing.variant.as_str(),
                missing.metric.as_str()
            ),
            ("square-droplet", "geometric", "e")
        );
        assert!(missing.value.is_nan());
        assert_eq!(missing.pass, Some(Verdict::Fail));
        assert_eq!(notes.len(), 1);
        assert!(
            notes[0].contains("`e` (variant `geometric`)") && notes[0].contains("judged no row"),
            "{notes:?}"
        );
    }

    #[test]
    fn a_variant_with_gates_must_complete() {
        let g = gates(
            r#"{"gates": [{"metric": "radius_error", "threshold": 0.01, "justification": "j"},
                          {"metric": "e", "variant": "kgc", "threshold": 0.01, "justification": "j"}]}"#,
        );
        let mut stopped = MetricRow::info("geometric-fit", COMPLETED, 0.0, "1").with_reference(1.0);
        stopped.case = "droplet-collision".into();
        let mut rows = vec![
            MetricRow::info("geometric", COMPLETED, 1.0, "1").with_reference(1.0),
            MetricRow::info("geometric", "radius_error", 0.005, "1"),
            stopped,
            MetricRow::info("kgc", "e", 0.005, "1"),
        ];
        g.apply("droplet-collision", &mut rows, Profile::Quick);
        assert_eq!(rows[0].pass, Some(Verdict::Pass));
        assert_eq!(rows[2].threshold, Some(0.0));
        assert_eq!(rows[2].pass, Some(Verdict::Fail));
        // A variant no gate names is left informative.
        let g = gates(
            r#"{"gates": [{"metric": "e", "variant": "kgc", "threshold": 0.01, "justification": "j"}]}"#,
        );
        let mut rows = vec![
            MetricRow::info("plain", COMPLETED, 0.0, "1").with_reference(1.0),
            MetricRow::info("kgc", "e", 0.005, "1"),
        ];
        g.apply("c", &mut rows, Profile::Quick);
        assert_eq!(rows[0].pass, None);
    }

    #[test]
    fn rows_round_trip_through_the_csv() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("m.csv");
        let mut a = MetricRow::info("v", "lead", -0.01, "1");
        a.case = "c".into();
        a.lower = Some(-0.05);
        a.threshold = Some(0.2);
        a.pass = Some(Verdict::Xpass);
        a.parameters = Some(Parameters::Overridden);
        let mut b = MetricRow::info("w", "e", f64::NAN, "-");
        b.case = "c".into();
        write_csv(&path, &[a.clone(), b.clone()]).unwrap();
        let back = read_csv(&path).unwrap();
        assert_eq!(back[0], a);
        assert!(back[1].value.is_nan() && back[1].unit == "-");
        // A file of the first eight columns still reads.
        std::fs::write(
            &path,
            "case,variant,metric,value,unit,reference,threshold,pass\nc,v,m,1,1,1,0,pass\n",
        )
        .unwrap();
        let old = read_csv(&path).unwrap();
        assert_eq!((old[0].lower, old[0].parameters), (None, None));
        assert_eq!(old[0].pass, Some(Verdict::Pass));
    }
}
