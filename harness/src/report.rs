//! `reports/README.md`: the verification report, generated from the files of an output
//! directory (each case's `metrics.csv` and `params.json`, the plots its `params.json` lists,
//! `summary.csv`, `convergence/convergence.csv`) and the reference-data READMEs, so that
//! `harness run X` followed by `harness report` always gives a README consistent with the
//! files beside it.
//!
//! What the report knows of a case beyond its files is its [`ReportSpec`]: which metric is
//! "the error", which row is "the cost", how a variant name gives the scheme, which method
//! family the schemes belong to, and how the convergence study varies the resolution. A case
//! declares it when it is registered (`case().with_report(SPEC)` in `cases/mod.rs`); the
//! method-comparison table is built from every registered case of a family whose files are
//! present, so a new case of a family needs nothing else. [`presets`] has the specs of the
//! surface-physics cases as their contract fixes them.

use anyhow::Context;
use serde::Deserialize;
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use crate::case::{Case, CaseError, CaseOutput, Profile, RunContext};
use crate::convergence;
use crate::metrics::{self, MetricRow, Parameters, Verdict, glob_match};
use crate::output::write_atomic;
use crate::params::{ParamError, ParamSpec};
use crate::reference::Reference;
use crate::run::{FailureMarker, GitState};
use crate::vtk::SeriesRecord;

/// A method family: schemes that compute the same quantity and are compared side by side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Family {
    /// Surface curvature (and the surface-tension force built on it).
    Curvature,
    /// The gradient of a field at and near a free surface.
    Gradient,
}

impl Family {
    /// Every family, in report order.
    pub const ALL: [Family; 2] = [Family::Curvature, Family::Gradient];

    /// Section title.
    pub fn title(self) -> &'static str {
        match self {
            Self::Curvature => "Curvature schemes",
            Self::Gradient => "Gradient schemes",
        }
    }

    /// The schemes of the family, in the order the table lists them (names fixed by the
    /// cases' contract; a scheme not listed here comes after these).
    pub fn schemes(self) -> &'static [&'static str] {
        match self {
            Self::Curvature => &[
                "plain",
                "kernel-correction",
                "kgc",
                "ccsf",
                "geometric",
                "geometric-fit",
            ],
            Self::Gradient => &[
                "none",
                "kernel-correction",
                "modified-kernel-correction",
                "kgc",
                "interpolation",
                "interpolation-fit",
            ],
        }
    }
}

/// How the scheme is read from a variant name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SchemeOf {
    /// The variant is the scheme (`kgc`).
    Variant,
    /// The part before the first `/` (`kgc/exact-ring/R_over_dx=20` is `kgc`).
    FirstSegment,
}

impl SchemeOf {
    /// The scheme of `variant`.
    pub fn scheme(self, variant: &str) -> &str {
        match self {
            Self::Variant => variant,
            Self::FirstSegment => variant.split('/').next().unwrap_or(variant),
        }
    }
}

/// How the values of several variants of one scheme combine into one number. An error may be
/// signed (`kappa R - 1`), so the values combine by magnitude: the worst of -0.060 and 0.019 is
/// -0.060.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aggregate {
    /// The value of the largest magnitude (the worst error), with its sign.
    Max,
    /// The mean of the magnitudes.
    Mean,
    /// The median of the magnitudes.
    Median,
}

impl Aggregate {
    /// Combines `values` (None when empty; a NaN value makes the result NaN).
    pub fn apply(self, values: &[f64]) -> Option<f64> {
        if values.is_empty() {
            return None;
        }
        if values.iter().any(|v| v.is_nan()) {
            return Some(f64::NAN);
        }
        Some(match self {
            Self::Max => values[self.pick(values).expect("not empty")],
            Self::Mean => values.iter().map(|v| v.abs()).sum::<f64>() / values.len() as f64,
            Self::Median => {
                let mut v: Vec<f64> = values.iter().map(|v| v.abs()).collect();
                v.sort_by(f64::total_cmp);
                let n = v.len();
                if n % 2 == 1 {
                    v[n / 2]
                } else {
                    0.5 * (v[n / 2 - 1] + v[n / 2])
                }
            }
        })
    }

    /// The index of the value the aggregate shows, when it is one of the values (`Max`: the
    /// first of the largest magnitude); None for a mean or a median.
    pub fn pick(self, values: &[f64]) -> Option<usize> {
        match self {
            Self::Max => (0..values.len()).reduce(|best, k| {
                if values[k].abs().total_cmp(&values[best].abs()).is_gt() {
                    k
                } else {
                    best
                }
            }),
            Self::Mean | Self::Median => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Max => "max",
            Self::Mean => "mean",
            Self::Median => "median",
        }
    }

    fn name_of_magnitudes(self) -> &'static str {
        match self {
            Self::Max => "largest magnitude",
            Self::Mean => "mean magnitude",
            Self::Median => "median magnitude",
        }
    }
}

/// A metric and how several variants of a scheme combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pick {
    /// Metric name in `metrics.csv`.
    pub metric: &'static str,
    /// How the variants of one scheme combine.
    pub aggregate: Aggregate,
}

/// How the convergence study (`harness convergence`) varies a case's resolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sweep {
    /// One run per value of a length parameter (normally `dx`), the rest at the profile's
    /// defaults; the point of each scheme is at x = the value (in the parameter's unit).
    Param {
        /// Parameter key.
        key: &'static str,
        /// Values at the quick profile (what the tests run).
        quick: &'static [f64],
        /// Values at the standard profile (what `harness all` runs).
        standard: &'static [f64],
        /// Values at the full profile.
        full: &'static [f64],
    },
    /// One run whose variants carry the resolution as a `KEY=N` segment, N points per
    /// length (`R_over_dx=20`); the point of each variant is at x = 1/N, and the variants
    /// that differ only in that segment form one line.
    Variants {
        /// The segment's key.
        key: &'static str,
    },
}

impl Sweep {
    /// The values of a parameter sweep at a profile (empty for a variant sweep).
    pub fn values(&self, profile: Profile) -> &'static [f64] {
        match self {
            Self::Param {
                quick,
                standard,
                full,
                ..
            } => match profile {
                Profile::Quick => quick,
                Profile::Standard => standard,
                Profile::Full => full,
            },
            Self::Variants { .. } => &[],
        }
    }
}

/// What the report and the convergence study need to know of a case (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReportSpec {
    /// The metric that measures the error (smaller is better).
    pub error: Pick,
    /// The row that measures the cost, in seconds (`wall_time_s`, `time_per_evaluation_s`).
    pub cost: Pick,
    /// How the scheme is read from a variant.
    pub scheme: SchemeOf,
    /// Which variants count (a glob: `*` matches any run of characters).
    pub variants: &'static str,
    /// The method family, for the method-comparison table.
    pub family: Option<Family>,
    /// How the convergence study varies the resolution.
    pub convergence: Option<Sweep>,
}

impl ReportSpec {
    /// The error metric (the worst variant of a scheme counts) and the cost row (the mean
    /// over a scheme's variants); every variant is its own scheme, no family, no sweep.
    pub const fn new(error: &'static str, cost: &'static str) -> Self {
        Self {
            error: Pick {
                metric: error,
                aggregate: Aggregate::Max,
            },
            cost: Pick {
                metric: cost,
                aggregate: Aggregate::Mean,
            },
            scheme: SchemeOf::Variant,
            variants: "*",
            family: None,
            convergence: None,
        }
    }
    /// With the schemes in a family.
    pub const fn family(self, family: Family) -> Self {
        Self {
            family: Some(family),
            ..self
        }
    }
    /// With the scheme read from variants by `scheme`.
    pub const fn scheme(self, scheme: SchemeOf) -> Self {
        Self { scheme, ..self }
    }
    /// Counting only the variants matching `pattern`.
    pub const fn variants(self, pattern: &'static str) -> Self {
        Self {
            variants: pattern,
            ..self
        }
    }
    /// Combining the errors of a scheme's variants by `aggregate`.
    pub const fn error_aggregate(self, aggregate: Aggregate) -> Self {
        Self {
            error: Pick {
                metric: self.error.metric,
                aggregate,
            },
            ..self
        }
    }
    /// With a convergence sweep.
    pub const fn convergence(self, sweep: Sweep) -> Self {
        Self {
            convergence: Some(sweep),
            ..self
        }
    }
}

/// The specs of the surface-physics cases as their contract fixes them (variants, metric
/// and timing rows): register a case with `case().with_report(presets::SQUARE_DROPLET)`.
/// The swept values are a starting point for the case's author to adjust.
pub mod presets {
    use super::*;

    /// `circle-curvature`: static; variants `SCHEME/SHAPE/R_over_dx=N`; the worst curvature
    /// error over the shapes and resolutions of a scheme; convergence over R/dx.
    pub const CIRCLE_CURVATURE: ReportSpec =
        ReportSpec::new("curvature_error", "time_per_evaluation_s")
            .scheme(SchemeOf::FirstSegment)
            .family(Family::Curvature)
            .convergence(Sweep::Variants { key: "R_over_dx" });

    /// `square-droplet`: dynamic; variant = scheme; pressure error against sigma / R_eq;
    /// convergence over dx (the paper: L = 10 mm, dx = 0.25 mm).
    pub const SQUARE_DROPLET: ReportSpec = ReportSpec::new("pressure_error", "wall_time_s")
        .family(Family::Curvature)
        .convergence(Sweep::Param {
            key: "dx",
            quick: &[1.0e-3, 6.667e-4],
            standard: &[5.0e-4, 3.333e-4, 2.5e-4],
            full: &[5.0e-4, 3.333e-4, 2.5e-4, 1.667e-4, 1.25e-4],
        });

    /// The three gradient cases: static; variant = scheme; L2 error of the gradient.
    pub const GRADIENT: ReportSpec =
        ReportSpec::new("l2_error", "time_per_evaluation_s").family(Family::Gradient);
}

/// A case with its [`ReportSpec`] (what [`crate::case::CaseDef::with_report`] returns).
#[derive(Debug)]
pub struct Reported<C> {
    /// The case.
    pub case: C,
    /// Its spec.
    pub spec: ReportSpec,
}

impl<C: Case> Case for Reported<C> {
    fn id(&self) -> &'static str {
        self.case.id()
    }
    fn description(&self) -> &'static str {
        self.case.description()
    }
    fn specs(&self) -> Vec<ParamSpec> {
        self.case.specs()
    }
    fn defaults(&self, profile: Profile) -> Result<Value, ParamError> {
        self.case.defaults(profile)
    }
    fn base_defaults(&self) -> Value {
        self.case.base_defaults()
    }
    fn resolve(
        &self,
        profile: Profile,
        layers: &[Map<String, Value>],
    ) -> Result<Value, ParamError> {
        self.case.resolve(profile, layers)
    }
    fn particles(&self, params: &Value) -> anyhow::Result<f64> {
        self.case.particles(params)
    }
    fn warnings(&self, params: &Value) -> Vec<String> {
        self.case.warnings(params)
    }
    fn run(&self, params: &Value, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
        self.case.run(params, ctx)
    }
    fn report(&self) -> Option<&ReportSpec> {
        Some(&self.spec)
    }
}

/// What a case's `params.json` says about the run (the keys the report reads).
#[derive(Clone, Debug, Deserialize)]
pub struct RunMeta {
    /// Profile name.
    pub profile: String,
    /// Solver version.
    pub solver_version: String,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the whole case (s).
    pub wall_time_s: f64,
    /// Plots in reading order (absent in reports written before the list was recorded).
    #[serde(default)]
    pub plots: Option<Vec<String>>,
    /// Extra CSV tables.
    #[serde(default)]
    pub tables: Vec<String>,
    /// ParaView series written with `--vtk`.
    #[serde(default)]
    pub vtk: Option<Vec<SeriesRecord>>,
    /// The code that ran (absent in reports written before it was recorded).
    #[serde(default)]
    pub git: Option<GitState>,
    /// Under which parameters the run was made (absent in older reports).
    #[serde(default)]
    pub parameters: Option<Parameters>,
    /// The parameters set for the run that differ from the profile's.
    #[serde(default)]
    pub overrides: Map<String, Value>,
    /// Every parameter not at the case's own default: `{"value": .., "default": ..}`.
    #[serde(default)]
    pub non_default: BTreeMap<String, NonDefault>,
    /// The case's remarks on the run (absent in older reports): the warnings of the consistency
    /// check ([`crate::consistency`]) begin with `warning: `.
    #[serde(default)]
    pub notes: Vec<String>,
}

/// A parameter of a run that is not at the case's own default.
#[derive(Clone, Debug, Deserialize)]
pub struct NonDefault {
    /// The value of the run.
    pub value: Value,
    /// The case's default.
    pub default: Value,
}

/// The first heading, the first paragraph and the citations of a reference README.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Citation {
    /// The first `# ` heading.
    pub title: String,
    /// The first paragraph after it.
    pub summary: String,
    /// The list items of the first section whose heading names citations, sources or
    /// references.
    pub items: Vec<String>,
}

impl Citation {
    /// Reads them from the text of a README.
    pub fn parse(text: &str) -> Self {
        let mut c = Citation::default();
        let lines: Vec<&str> = text.lines().collect();
        let Some(t) = lines.iter().position(|l| l.starts_with("# ")) else {
            return c;
        };
        c.title = lines[t][2..].trim().to_string();
        let mut para = Vec::new();
        for l in &lines[t + 1..] {
            let l = l.trim();
            if l.is_empty() {
                if para.is_empty() {
                    continue;
                }
                break;
            }
            if l.starts_with('#') || l.starts_with('|') || l.starts_with("- ") {
                if para.is_empty() {
                    continue;
                }
                break;
            }
            para.push(l);
        }
        c.summary = para.join(" ");
        let is_cite_heading = |l: &str| {
            let l = l.to_lowercase();
            l.starts_with("##")
                && ["citation", "source", "reference"]
                    .iter()
                    .any(|w| l.contains(w))
        };
        if let Some(h) = lines.iter().position(|l| is_cite_heading(l)) {
            for l in &lines[h + 1..] {
                if l.starts_with('#') {
                    break;
                }
                if let Some(item) = l.strip_prefix("- ") {
                    c.items.push(item.trim().to_string());
                } else if l.starts_with("  ")
                    && !l.trim().is_empty()
                    && let Some(last) = c.items.last_mut()
                {
                    last.push(' ');
                    last.push_str(l.trim());
                }
            }
        }
        c
    }
}

/// One case's files in an output directory.
#[derive(Clone, Debug)]
pub struct CaseFiles {
    /// Case id.
    pub id: &'static str,
    /// Its metric rows.
    pub rows: Vec<MetricRow>,
    /// Its `params.json` (None when only a failure marker is there: the case's first run
    /// stopped).
    pub meta: Option<RunMeta>,
    /// Its plots: those `params.json` lists, else every PNG of the directory by name.
    pub plots: Vec<String>,
    /// The marker of a failed last run.
    pub failure: Option<FailureMarker>,
}

impl CaseFiles {
    /// Reads `out/ID/` (None when the case has neither a `metrics.csv` nor a failure marker
    /// there).
    pub fn read(out: &Path, id: &'static str) -> anyhow::Result<Option<Self>> {
        let dir = out.join(id);
        let failure = FailureMarker::read(&dir)?;
        let metrics_path = dir.join("metrics.csv");
        if !metrics_path.exists() {
            return Ok(failure.map(|f| Self {
                id,
                rows: Vec::new(),
                meta: None,
                plots: Vec::new(),
                failure: Some(f),
            }));
        }
        let rows = metrics::read_csv(&metrics_path)?;
        let meta_path = dir.join("params.json");
        let meta: RunMeta = serde_json::from_str(
            &std::fs::read_to_string(&meta_path)
                .with_context(|| format!("reading {}", meta_path.display()))?,
        )
        .with_context(|| format!("parsing {}", meta_path.display()))?;
        let plots = match &meta.plots {
            Some(p) => p.clone(),
            None => {
                let mut p: Vec<String> = std::fs::read_dir(&dir)?
                    .filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.ends_with(".png"))
                    .collect();
                p.sort();
                p
            }
        };
        Ok(Some(Self {
            id,
            rows,
            meta: Some(meta),
            plots,
            failure,
        }))
    }
}

/// The rows that are a case's cost (the harness adds them per variant).
pub const COST_METRICS: [&str; 5] = [
    "particles",
    "steps",
    "wall_time_s",
    "particle_steps_per_s",
    "time_per_evaluation_s",
];

/// One cell of the method-comparison table.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The aggregated error (None when every variant of the scheme stopped).
    pub error: Option<f64>,
    /// The aggregated cost (s), if the case has the cost row.
    pub cost: Option<f64>,
    /// How many variants' errors went in.
    pub variants: usize,
    /// How many variants of the scheme stopped before their end time (`completed` = 0).
    pub stopped: usize,
    /// The verdict of the row whose value the cell shows, when that row is a gate (a mean or a
    /// median is no row's value and shows none).
    pub verdict: Option<Verdict>,
}

impl Cell {
    /// The error as the table shows it: the value and its verdict, `stopped` when every
    /// variant stopped, with the number of stopped variants when only some did.
    pub fn error_text(&self) -> String {
        let Some(e) = self.error else {
            return "stopped".into();
        };
        let mut t = num(e);
        if let Some(v) = self.verdict {
            let _ = write!(t, " {v}");
        }
        if self.stopped > 0 {
            let _ = write!(t, " ({} stopped)", self.stopped);
        }
        t
    }
}

/// One case's columns of the method-comparison table.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Case id.
    pub case: String,
    /// The spec it was built with.
    pub spec: ReportSpec,
    /// The unit of the error metric.
    pub unit: String,
    /// Cells by scheme.
    pub cells: BTreeMap<String, Cell>,
}

/// The cells of one case: for each scheme, its error and cost aggregated over its variants.
pub fn column(case: &str, spec: &ReportSpec, rows: &[MetricRow]) -> Column {
    let mut err: BTreeMap<String, Vec<&MetricRow>> = BTreeMap::new();
    let mut cost: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut stopped: BTreeMap<String, usize> = BTreeMap::new();
    let mut unit = String::new();
    for r in rows
        .iter()
        .filter(|r| glob_match(spec.variants, &r.variant))
    {
        let scheme = spec.scheme.scheme(&r.variant).to_string();
        if r.metric == spec.error.metric {
            unit = r.unit.clone();
            err.entry(scheme).or_default().push(r);
        } else if r.metric == spec.cost.metric {
            cost.entry(scheme).or_default().push(r.value);
        } else if r.metric == metrics::COMPLETED && r.value != 1.0 {
            *stopped.entry(scheme).or_default() += 1;
        }
    }
    let mut schemes: Vec<String> = err.keys().chain(stopped.keys()).cloned().collect();
    schemes.sort();
    schemes.dedup();
    let cells = schemes
        .into_iter()
        .map(|scheme| {
            let rs = err.get(&scheme).map(Vec::as_slice).unwrap_or_default();
            let values: Vec<f64> = rs.iter().map(|r| r.value).collect();
            let verdict = spec.error.aggregate.pick(&values).and_then(|k| rs[k].pass);
            let cell = Cell {
                error: spec.error.aggregate.apply(&values),
                cost: cost.get(&scheme).and_then(|c| spec.cost.aggregate.apply(c)),
                variants: values.len(),
                stopped: stopped.get(&scheme).copied().unwrap_or(0),
                verdict,
            };
            (scheme, cell)
        })
        .collect();
    Column {
        case: case.to_string(),
        spec: *spec,
        unit,
        cells,
    }
}

/// The schemes of a family's columns: the family's own order, then any other by name.
pub fn scheme_order(family: Family, columns: &[Column]) -> Vec<String> {
    let mut out: Vec<String> = family
        .schemes()
        .iter()
        .filter(|s| columns.iter().any(|c| c.cells.contains_key(**s)))
        .map(|s| s.to_string())
        .collect();
    for c in columns {
        for s in c.cells.keys() {
            if !out.contains(s) {
                out.push(s.clone());
            }
        }
    }
    out
}

/// The method-comparison table of a family as Markdown (None when no column).
pub fn comparison_table(family: Family, columns: &[Column]) -> Option<String> {
    if columns.is_empty() {
        return None;
    }
    let mut s = String::from("| scheme |");
    let mut rule = String::from("| --- |");
    for c in columns {
        let n = c.cells.values().map(|x| x.variants).max().unwrap_or(0);
        let agg = if n > 1 {
            format!(
                ", {} of {n} variants",
                c.spec.error.aggregate.name_of_magnitudes()
            )
        } else {
            String::new()
        };
        let cagg = if n > 1 {
            format!(", {}", c.spec.cost.aggregate.name())
        } else {
            String::new()
        };
        let _ = write!(
            s,
            " {}: `{}` ({}{agg}) | {}: `{}` (s{cagg}) |",
            c.case,
            c.spec.error.metric,
            if c.unit.is_empty() { "1" } else { &c.unit },
            c.case,
            c.spec.cost.metric
        );
        rule.push_str(" ---: | ---: |");
    }
    s.push('\n');
    s.push_str(&rule);
    s.push('\n');
    for scheme in scheme_order(family, columns) {
        let _ = write!(s, "| {scheme} |");
        for c in columns {
            match c.cells.get(&scheme) {
                Some(cell) => {
                    let _ = write!(
                        s,
                        " {} | {} |",
                        cell.error_text(),
                        cell.cost.map(num).unwrap_or_else(|| "-".into())
                    );
                }
                None => s.push_str(" - | - |"),
            }
        }
        s.push('\n');
    }
    Some(s)
}

/// A number for a table: integers as such, else 4 significant figures.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}").to_lowercase();
    }
    if x == x.trunc() && x.abs() < 1e7 {
        return format!("{x:.0}");
    }
    let a = x.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{x:.3e}");
        return s;
    }
    format!("{}", metrics::round_sig(x, 4))
}

/// `to` relative to the directory `from` (both made absolute), with `/` separators.
pub fn relative(from: &Path, to: &Path) -> Option<String> {
    let from = std::fs::canonicalize(from).ok()?;
    let to = std::fs::canonicalize(to).ok()?;
    let f: Vec<Component> = from.components().collect();
    let t: Vec<Component> = to.components().collect();
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        // Nothing in common but the root: the absolute path reads better.
        return Some(to.to_string_lossy().into_owned());
    }
    let mut parts: Vec<String> = vec!["..".into(); f.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    Some(if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    })
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

fn opt(x: Option<f64>) -> String {
    x.map(num).unwrap_or_default()
}

/// The threshold column of a row: the threshold, or `lo to hi` for a band.
fn bound_text(r: &MetricRow) -> String {
    match (r.lower, r.threshold) {
        (Some(lo), Some(t)) => format!("{} to {}", num(lo), num(t)),
        (_, t) => opt(t),
    }
}

/// The verdict column of a row: `**fail**`, with `(non-standard)` for a row obtained under
/// overridden parameters.
fn verdict_text(r: &MetricRow) -> String {
    let Some(p) = r.pass else {
        return String::new();
    };
    if r.parameters == Some(Parameters::Overridden) {
        format!("**{p}** (non-standard)")
    } else {
        format!("**{p}**")
    }
}

/// `a, b and c`.
fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The text of `out/README.md`.
pub fn render(out: &Path, registry: &[&dyn Case], reference_root: &Path) -> anyhow::Result<String> {
    let mut cases = Vec::new();
    for case in registry {
        if let Some(files) = CaseFiles::read(out, case.id())? {
            cases.push((*case, files));
        }
    }
    let metas: Vec<&RunMeta> = cases.iter().filter_map(|(_, f)| f.meta.as_ref()).collect();
    let mut s = String::new();
    s.push_str("# meltsph verification report\n\n");
    s.push_str(
        "Generated from the files of this directory by `cargo run --release -p harness -- all` \
         (which runs every case, then the convergence study), or by `harness report` from the \
         files as they are; `harness run CASE` refreshes it too. Do not edit by hand.\n\n",
    );
    let distinct = |v: Vec<String>| {
        let mut v = v;
        v.sort();
        v.dedup();
        v
    };
    let profiles = distinct(metas.iter().map(|m| m.profile.clone()).collect());
    let versions = distinct(metas.iter().map(|m| m.solver_version.clone()).collect());
    let commit_of = |m: &RunMeta| {
        m.git
            .as_ref()
            .map_or("not recorded".into(), GitState::short)
    };
    let mut commits = distinct(metas.iter().map(|m| commit_of(m)).collect());
    if commits.len() > 1 {
        for c in &mut commits {
            let n = metas.iter().filter(|m| commit_of(m) == *c).count();
            *c = format!("{c} ({})", plural(n, "case", "cases"));
        }
    }
    if cases.is_empty() {
        s.push_str("No case has been run into this directory yet.\n\n");
    } else {
        let _ = writeln!(
            s,
            "Cases: {}. Profile: {}. Solver version: {}. Commit: {}.\n",
            cases.len(),
            profiles.join(", "),
            versions.join(", "),
            commits.join(", ")
        );
    }

    // Summary of the gates.
    let gates = crate::run::summary_rows(out, registry)?;
    let count = |v: Verdict| gates.iter().filter(|r| r.pass == Some(v)).count();
    s.push_str("## Summary\n\n");
    let _ = write!(
        s,
        "{}: {} pass, {} fail, {} (xfail: recorded, not counted; the reason is in the case's reference README)",
        plural(gates.len(), "gate", "gates"),
        count(Verdict::Pass),
        count(Verdict::Fail),
        plural(
            count(Verdict::Xfail),
            "expected failure",
            "expected failures"
        ),
    );
    if count(Verdict::Xpass) > 0 {
        let _ = write!(
            s,
            ", {} (an expected failure that passes: remove its xfail)",
            plural(count(Verdict::Xpass), "xpass", "xpasses")
        );
    }
    s.push_str(".\n\n");
    let overridden = gates
        .iter()
        .filter(|r| r.parameters == Some(Parameters::Overridden))
        .count();
    if overridden > 0 {
        let _ = writeln!(
            s,
            "{} obtained under overridden parameters (non-standard runs): not the verdicts of their profile.\n",
            plural(overridden, "gate was", "gates were")
        );
    }
    let failed: Vec<String> = cases
        .iter()
        .filter_map(|(_, f)| {
            let m = f.failure.as_ref()?;
            Some(format!(
                "[{id}](#{id}) ({})",
                if m.stopped.is_some() {
                    "stopped"
                } else {
                    "failing gates"
                },
                id = f.id
            ))
        })
        .collect();
    if !failed.is_empty() {
        let _ = writeln!(s, "The last run failed: {}.\n", and_list(&failed));
    }
    s.push_str("| case | variant | gate | value | reference | threshold | pass |\n");
    s.push_str("| --- | --- | --- | ---: | ---: | ---: | --- |\n");
    for r in &gates {
        let _ = writeln!(
            s,
            "| [{c}](#{c}) | {} | `{}` | {} | {} | {} | {} |",
            md_escape(&r.variant),
            r.metric,
            num(r.value),
            opt(r.reference),
            bound_text(r),
            verdict_text(r),
            c = r.case,
        );
    }
    s.push('\n');

    // Method comparison.
    s.push_str("## Method comparison\n\n");
    s.push_str(
        "For each scheme, the case's error metric and its cost, side by side; where a scheme \
         has several variants in a case (shapes, resolutions) the header says how their errors \
         combine (by magnitude: a signed error's worst is the one farthest from zero). A verdict \
         follows an error only when the value shown is a gated row's; `stopped`: every variant \
         of the scheme stopped before its end time.\n\n",
    );
    for family in Family::ALL {
        let _ = writeln!(s, "### {}\n", family.title());
        let members: Vec<&dyn Case> = registry
            .iter()
            .copied()
            .filter(|c| c.report().and_then(|r| r.family) == Some(family))
            .collect();
        let columns: Vec<Column> = cases
            .iter()
            .filter_map(|(c, f)| {
                let spec = c.report()?;
                (spec.family == Some(family) && f.meta.is_some())
                    .then(|| column(c.id(), spec, &f.rows))
            })
            .collect();
        match comparison_table(family, &columns) {
            Some(t) => {
                s.push_str(&t);
                s.push('\n');
            }
            None if members.is_empty() => {
                s.push_str("No case of this family is registered yet.\n\n");
            }
            None => {
                let _ = writeln!(
                    s,
                    "No report of {} in this directory yet.\n",
                    members
                        .iter()
                        .map(|c| c.id())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
    }

    // Speed against error.
    s.push_str("## Speed against error\n\n");
    s.push_str(&convergence::report_section(out)?);
    s.push_str(&crate::bench::report_section(out)?);

    // One section per case.
    let ref_rel = relative(out, reference_root);
    for (case, f) in &cases {
        render_case(&mut s, *case, f, reference_root, ref_rel.as_deref())?;
    }
    Ok(s)
}

/// A parameter value with its unit: `0.0005 m`, `["kgc"]`.
fn param_text(case: &dyn Case, key: &str, v: &Value) -> String {
    let unit = case
        .specs()
        .iter()
        .find(|p| p.key == key)
        .map_or("-", |p| p.unit);
    let v = match v {
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        other => other.to_string(),
    };
    if matches!(unit, "-" | "1" | "") {
        v
    } else {
        format!("{v} {unit}")
    }
}

/// `` `dx` = 0.0005 m, `end_time` = 0.01 s ``.
fn params_text(case: &dyn Case, set: &Map<String, Value>) -> String {
    set.iter()
        .map(|(k, v)| format!("`{k}` = {}", param_text(case, k, v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The banners of a case: its last run failed, it ran under overridden parameters.
fn render_banners(s: &mut String, case: &dyn Case, f: &CaseFiles) {
    if let Some(m) = &f.failure {
        let set = if m.overrides.is_empty() {
            String::new()
        } else {
            format!(", parameters set: {}", params_text(case, &m.overrides))
        };
        match &m.stopped {
            Some(why) => {
                let _ = writeln!(
                    s,
                    "> **The last run failed** (profile `{}`, commit {}{set}): it stopped. {}\n>\n> {}\n",
                    m.profile,
                    m.git.short(),
                    if f.meta.is_some() {
                        "The files below are those of an earlier run."
                    } else {
                        "No earlier run left a report."
                    },
                    md_escape(why)
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "> **The last run failed** (profile `{}`, commit {}{set}): {} below: {}.\n",
                    m.profile,
                    m.git.short(),
                    plural(m.failed_gates.len(), "gate fails", "gates fail"),
                    md_escape(&m.failed_gates.join("; "))
                );
            }
        }
    }
    if let Some(meta) = &f.meta
        && meta.parameters == Some(Parameters::Overridden)
    {
        let _ = writeln!(
            s,
            "> **Non-standard run**: parameters set for this run: {}. Its verdicts are not those of the `{}` profile.\n",
            params_text(case, &meta.overrides),
            meta.profile
        );
    }
}

fn render_case(
    s: &mut String,
    case: &dyn Case,
    f: &CaseFiles,
    reference_root: &Path,
    ref_rel: Option<&str>,
) -> anyhow::Result<()> {
    let id = f.id;
    let _ = writeln!(s, "## {id}\n\n{}\n", case.description());
    render_banners(s, case, f);
    let readme = reference_root.join(id).join("README.md");
    if let Ok(text) = std::fs::read_to_string(&readme) {
        let c = Citation::parse(&text);
        let link = ref_rel
            .map(|r| format!("{r}/{id}/README.md"))
            .unwrap_or_else(|| format!("reference-data/{id}/README.md"));
        let _ = writeln!(s, "**Reference** ([{}]({link})): {}\n", c.title, c.summary);
        for item in &c.items {
            let _ = writeln!(s, "- {item}");
        }
        if !c.items.is_empty() {
            s.push('\n');
        }
    }
    let Some(m) = &f.meta else {
        return Ok(());
    };
    let _ = writeln!(
        s,
        "Profile `{}`, wall time {:.1} s on {} thread{}, solver {}, commit {}. Files: [metrics.csv]({id}/metrics.csv), [params.json]({id}/params.json) (every parameter), [timeseries.csv]({id}/timeseries.csv){}.\n",
        m.profile,
        m.wall_time_s,
        m.threads,
        if m.threads == 1 { "" } else { "s" },
        m.solver_version,
        m.git
            .as_ref()
            .map_or("not recorded".into(), GitState::short),
        m.tables
            .iter()
            .map(|t| format!(", [{t}]({id}/{t})"))
            .collect::<String>()
    );
    if !m.non_default.is_empty() {
        let items: Vec<String> = m
            .non_default
            .iter()
            .map(|(k, d)| {
                format!(
                    "`{k}` = {} (default {}{})",
                    param_text(case, k, &d.value),
                    param_text(case, k, &d.default),
                    if m.overrides.contains_key(k) {
                        "; set for this run"
                    } else {
                        "; the profile's"
                    }
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "Parameters not at the case's defaults: {}.\n",
            items.join(", ")
        );
    }
    for w in m.notes.iter().filter(|n| n.starts_with("warning: ")) {
        let _ = writeln!(
            s,
            "**Warning** (the parameters' consistency check): {}\n",
            &w[9..]
        );
    }
    s.push_str("| variant | metric | value | unit | reference | threshold | pass |\n");
    s.push_str("| --- | --- | ---: | --- | ---: | ---: | --- |\n");
    for r in f
        .rows
        .iter()
        .filter(|r| !COST_METRICS.contains(&r.metric.as_str()))
    {
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} | {} | {} | {} |",
            md_escape(&r.variant),
            r.metric,
            num(r.value),
            r.unit,
            opt(r.reference),
            bound_text(r),
            r.pass.map(|p| format!("**{p}**")).unwrap_or_default()
        );
    }
    s.push('\n');
    // Cost, one row per variant.
    let mut variants: Vec<&str> = Vec::new();
    let mut cost: BTreeMap<(&str, &str), f64> = BTreeMap::new();
    for r in f
        .rows
        .iter()
        .filter(|r| COST_METRICS.contains(&r.metric.as_str()))
    {
        if !variants.contains(&r.variant.as_str()) {
            variants.push(&r.variant);
        }
        cost.insert((r.variant.as_str(), r.metric.as_str()), r.value);
    }
    if !variants.is_empty() {
        let present: Vec<&str> = COST_METRICS
            .iter()
            .copied()
            .filter(|m| cost.keys().any(|k| k.1 == *m))
            .collect();
        s.push_str("Cost:\n\n| variant |");
        for m in &present {
            let _ = write!(s, " `{m}` |");
        }
        s.push_str("\n| --- |");
        for _ in &present {
            s.push_str(" ---: |");
        }
        s.push('\n');
        for v in &variants {
            let _ = write!(s, "| {} |", md_escape(v));
            for m in &present {
                let _ = write!(s, " {} |", opt(cost.get(&(*v, *m)).copied()));
            }
            s.push('\n');
        }
        s.push('\n');
    }
    if let Ok(reference) = Reference::open(reference_root, id) {
        let gates = &reference.gates().gates;
        if !gates.is_empty() {
            s.push_str("Gates (`gates.json`):\n\n");
            for g in gates {
                let variant = if g.variant == "*" {
                    String::new()
                } else {
                    format!(" ({})", g.variant)
                };
                let xfail = g
                    .xfail
                    .as_ref()
                    .map(|x| format!(" *Expected failure:* {}", x.reason))
                    .unwrap_or_default();
                let _ = writeln!(
                    s,
                    "- `{}`{variant}: {} ({}){xfail}",
                    g.metric,
                    g.justification,
                    g.describe()
                );
            }
            let ruled = f.rows.iter().any(|r| {
                r.metric == metrics::COMPLETED
                    && r.threshold.is_some()
                    && !gates.iter().any(|g| {
                        g.metric == metrics::COMPLETED && glob_match(&g.variant, &r.variant)
                    })
            });
            if ruled {
                let _ = writeln!(
                    s,
                    "- `{}` (every variant a gate names): {}",
                    metrics::COMPLETED,
                    metrics::COMPLETED_RULE
                );
            }
            s.push('\n');
        }
    }
    if let Some(series) = &m.vtk {
        s.push_str("ParaView series (`--vtk`):\n\n");
        for v in series {
            let _ = writeln!(
                s,
                "- [{}]({id}/{}): {} snapshots of {}",
                v.variant,
                v.pvd,
                v.snapshots,
                v.fields
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        s.push('\n');
    }
    for p in &f.plots {
        let _ = writeln!(s, "![{p}]({id}/{p})\n");
    }
    Ok(())
}

/// Writes `out/README.md` from the files there (see [`render`]); returns its path.
pub fn write_readme(
    out: &Path,
    registry: &[&dyn Case],
    reference_root: &Path,
) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(out)?;
    let text = render(out, registry, reference_root)?;
    let path = out.join("README.md");
    write_atomic(&path, |tmp| Ok(std::fs::write(tmp, &text)?))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(variant: &str, metric: &str, value: f64) -> MetricRow {
        MetricRow::info(variant, metric, value, "1")
    }

    #[test]
    fn aggregates() {
        assert_eq!(Aggregate::Max.apply(&[1.0, 3.0, 2.0]), Some(3.0));
        assert_eq!(Aggregate::Mean.apply(&[1.0, 3.0, 2.0]), Some(2.0));
        assert_eq!(Aggregate::Median.apply(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(Aggregate::Median.apply(&[]), None);
        // Signed errors combine by magnitude: the worst of 0.019 and -0.060 is -0.060.
        assert_eq!(Aggregate::Max.apply(&[0.019, -0.06, 0.01]), Some(-0.06));
        assert_eq!(Aggregate::Max.pick(&[0.019, -0.06, 0.01]), Some(1));
        assert_eq!(Aggregate::Mean.apply(&[0.02, -0.04]), Some(0.03));
        assert_eq!(Aggregate::Median.apply(&[-3.0, 1.0, 2.0]), Some(2.0));
        assert!(Aggregate::Max.apply(&[0.1, f64::NAN]).unwrap().is_nan());
    }

    #[test]
    fn a_cell_shows_a_verdict_only_beside_a_gated_value_and_stopped_schemes() {
        let gated = |variant: &str, value: f64, pass: Verdict| {
            let mut r = row(variant, "curvature_error", value);
            r.threshold = Some(0.01);
            r.pass = Some(pass);
            r
        };
        let mut stopped = row("ccsf/lattice/R_over_dx=10", metrics::COMPLETED, 0.0);
        stopped.reference = Some(1.0);
        let rows = vec![
            // geometric-fit: gated on the exact ring only; its worst error is the jittered
            // disc's, signed and ungated.
            gated(
                "geometric-fit/exact-ring/R_over_dx=10",
                0.001,
                Verdict::Pass,
            ),
            row(
                "geometric-fit/lattice/R_over_dx=10",
                "curvature_error",
                0.019,
            ),
            row(
                "geometric-fit/jittered/R_over_dx=10",
                "curvature_error",
                -0.06,
            ),
            // kgc: the worst is the gated row, which fails.
            gated("kgc/exact-ring/R_over_dx=10", 0.05, Verdict::Fail),
            row("kgc/lattice/R_over_dx=10", "curvature_error", 0.02),
            // ccsf: every variant stopped; plain: one of two did.
            stopped.clone(),
            row("plain/lattice/R_over_dx=10", "curvature_error", 0.3),
            MetricRow {
                variant: "plain/jittered/R_over_dx=10".into(),
                ..stopped
            },
        ];
        let c = column("circle-curvature", &presets::CIRCLE_CURVATURE, &rows);
        let fit = &c.cells["geometric-fit"];
        assert_eq!((fit.error, fit.verdict), (Some(-0.06), None));
        assert_eq!(fit.error_text(), "-0.06");
        assert_eq!(c.cells["kgc"].error_text(), "0.05 fail");
        assert_eq!(c.cells["ccsf"].error_text(), "stopped");
        assert_eq!(c.cells["plain"].error_text(), "0.3 (1 stopped)");
        let t = comparison_table(Family::Curvature, &[c]).unwrap();
        assert!(t.contains("| ccsf | stopped | - |"), "{t}");
        // A mean is no row's value: no verdict.
        let spec = presets::CIRCLE_CURVATURE.error_aggregate(Aggregate::Mean);
        let c = column("circle-curvature", &spec, &rows);
        assert_eq!(c.cells["kgc"].verdict, None);
    }

    #[test]
    fn circle_curvature_variants_fold_into_schemes() {
        let mut rows = Vec::new();
        for (scheme, e) in [("kgc", 0.02), ("plain", 0.3), ("geometric-fit", 0.001)] {
            for (shape, f) in [("exact-ring", 1.0), ("lattice", 2.0)] {
                for n in [10, 20] {
                    let v = format!("{scheme}/{shape}/R_over_dx={n}");
                    let mut r = row(&v, "curvature_error", e * f * 10.0 / n as f64);
                    r.threshold = Some(0.1);
                    r.pass = Some(if r.value <= 0.1 {
                        Verdict::Pass
                    } else {
                        Verdict::Fail
                    });
                    rows.push(r);
                    rows.push(row(&v, "curvature_scatter", 0.5));
                    rows.push(row(&v, "time_per_evaluation_s", 1e-3 * n as f64));
                }
            }
        }
        let c = column("circle-curvature", &presets::CIRCLE_CURVATURE, &rows);
        assert_eq!(c.cells.len(), 3);
        let kgc = &c.cells["kgc"];
        assert_eq!(kgc.variants, 4);
        assert!((kgc.error.unwrap() - 0.04).abs() < 1e-12, "{kgc:?}");
        assert!((kgc.cost.unwrap() - 0.015).abs() < 1e-12);
        assert_eq!(kgc.verdict, Some(Verdict::Pass));
        assert_eq!(c.cells["plain"].verdict, Some(Verdict::Fail));
        let order = scheme_order(Family::Curvature, std::slice::from_ref(&c));
        assert_eq!(order, vec!["plain", "kgc", "geometric-fit"]);
        let t = comparison_table(Family::Curvature, &[c]).unwrap();
        assert!(t.contains("largest magnitude of 4 variants"), "{t}");
        assert!(t.contains("| plain | 0.6 fail | 0.015 |"), "{t}");
        assert!(t.contains("| geometric-fit | 0.002 pass |"), "{t}");
    }

    #[test]
    fn gradient_cases_share_a_table_and_unknown_schemes_come_last() {
        let spec = presets::GRADIENT;
        let a = column(
            "gradient-linear",
            &spec,
            &[
                row("none", "l2_error", 0.5),
                row("none", "ratio", 0.9),
                row("kgc", "l2_error", 1e-14),
                row("kgc", "time_per_evaluation_s", 2e-4),
                row("my-new-scheme", "l2_error", 0.1),
            ],
        );
        let b = column(
            "gradient-gaussian",
            &spec,
            &[row("interpolation", "l2_error", 0.01)],
        );
        let t = comparison_table(Family::Gradient, &[a, b]).unwrap();
        let lines: Vec<&str> = t.lines().collect();
        assert!(lines[0].contains("gradient-linear: `l2_error`"), "{t}");
        assert!(lines[0].contains("gradient-gaussian: `time_per_evaluation_s`"));
        assert_eq!(lines[2], "| none | 0.5 | - | - | - |");
        assert_eq!(lines[3], "| kgc | 1.000e-14 | 2.000e-4 | - | - |");
        assert_eq!(lines[4], "| interpolation | - | - | 0.01 | - |");
        assert_eq!(lines[5], "| my-new-scheme | 0.1 | - | - | - |");
        assert!(comparison_table(Family::Gradient, &[]).is_none());
    }

    #[test]
    fn citations_come_from_the_reference_readme() {
        let c = Citation::parse(
            "# Dam break: data\n\nMeasured fronts,\nread off figures.\n\n## 1. Citations\n\n- **[A]** First, *J* 1 (1952).\n  Second line.\n- **[B]** Other.\n\n## 2. Next\n- not this\n",
        );
        assert_eq!(c.title, "Dam break: data");
        assert_eq!(c.summary, "Measured fronts, read off figures.");
        assert_eq!(
            c.items,
            vec![
                "**[A]** First, *J* 1 (1952). Second line.",
                "**[B]** Other."
            ]
        );
        let c = Citation::parse("# t\n\n**Reference: analytic.** p = rho g h.\n\n## Metrics\n");
        assert_eq!(c.summary, "**Reference: analytic.** p = rho g h.");
        assert!(c.items.is_empty());
    }

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(1942.0), "1942");
        assert_eq!(num(0.0088912), "0.008891");
        assert_eq!(num(1615893.86), "1.616e6");
        assert_eq!(num(1.2e-5), "1.200e-5");
        assert_eq!(num(f64::NAN), "nan");
    }

    #[test]
    fn relative_paths() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("a/reports")).unwrap();
        std::fs::create_dir_all(d.path().join("a/reference-data")).unwrap();
        assert_eq!(
            relative(
                &d.path().join("a/reports"),
                &d.path().join("a/reference-data")
            )
            .unwrap(),
            "../reference-data"
        );
    }
}
