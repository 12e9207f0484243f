//! Running cases: resolve every parameter first (bad input fails before anything is written),
//! run each case in a thread pool of the requested size, apply the gates, write the report
//! files through a staging directory (with the code's commit and the parameters set for the
//! run in `params.json`, and a [`FailureMarker`] when the run failed), then rewrite
//! `summary.csv` from the files.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

use crate::case::{Case, CaseOutput, Profile, RunContext};
use crate::checkpoint::{self, CheckpointError, Checkpoints, Payload};
use crate::metrics::{self, MetricRow, Parameters, Verdict};
use crate::output::{Staging, write_atomic};
use crate::params::ParamError;
use crate::progress::Progress;
use crate::reference::Reference;
use crate::vtk::{VtkOptions, VtkWriter};

/// Options of a run.
#[derive(Clone, Debug)]
pub struct Options {
    /// Profile.
    pub profile: Profile,
    /// Output root (`reports/` by default).
    pub out: PathBuf,
    /// Parameter overrides, applied in order (a `--params` file, then each `--set`).
    pub layers: Vec<Map<String, Value>>,
    /// Worker threads.
    pub threads: usize,
    /// Root of the reference data.
    pub reference_root: PathBuf,
    /// No progress bars.
    pub quiet: bool,
    /// ParaView snapshots (`--vtk`), when asked for.
    pub vtk: Option<VtkOptions>,
    /// Write a checkpoint whenever this much wall time has passed (`--checkpoint-every`).
    pub checkpoint_every: Option<Duration>,
}

/// Errors that stop the harness before or outside a case.
#[derive(Debug, Error)]
pub enum HarnessError {
    /// Bad usage: unknown case, bad option.
    #[error("{0}")]
    Usage(String),
    /// A bad parameter.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A checkpoint that cannot be resumed.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// Reference data or output files (the message shows the whole chain of causes).
    #[error("{0:#}")]
    Io(#[from] anyhow::Error),
}

impl HarnessError {
    /// Process exit status: 2 for bad usage or input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) | Self::Param(_) | Self::Checkpoint(_) => 2,
            Self::Io(_) => 1,
        }
    }
}

/// The outcome of one case.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Case id.
    pub id: &'static str,
    /// Every metric row written (gates applied).
    pub rows: Vec<MetricRow>,
    /// The plots written.
    pub plots: Vec<String>,
    /// The case's remarks (e.g. why a variant stopped).
    pub notes: Vec<String>,
    /// Why the case failed to complete, if it did.
    pub error: Option<String>,
    /// Wall-clock time of the case.
    pub wall_time: Duration,
    /// The parameters set for the run that differ from the profile's (empty: the profile's
    /// own run, whose verdicts are the gates' verdicts at the profile).
    pub overrides: Map<String, Value>,
}

impl CaseResult {
    /// True when the case completed and no gate failed (expected failures do not count).
    pub fn passed(&self) -> bool {
        self.error.is_none() && !self.rows.iter().any(|r| r.pass == Some(Verdict::Fail))
    }
}

/// Exit status for a set of results: 0 when every gate passed, 1 otherwise.
pub fn exit_code(results: &[CaseResult]) -> u8 {
    if results.iter().all(CaseResult::passed) {
        0
    } else {
        1
    }
}

/// The thread count: `--threads`, else `RAYON_NUM_THREADS`, else every core.
pub fn thread_count(requested: Option<usize>) -> Result<usize, HarnessError> {
    if let Some(n) = requested {
        return if n == 0 {
            Err(HarnessError::Usage("--threads must be at least 1".into()))
        } else {
            Ok(n)
        };
    }
    if let Ok(v) = std::env::var("RAYON_NUM_THREADS") {
        return match v.parse::<usize>() {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(HarnessError::Usage(format!(
                "RAYON_NUM_THREADS = `{v}` must be a positive integer"
            ))),
        };
    }
    Ok(std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// Runs `cases` with `opts`; `registry` lists every case (for `summary.csv`).
pub fn run_cases(
    cases: &[&dyn Case],
    registry: &[&dyn Case],
    opts: &Options,
) -> Result<Vec<CaseResult>, HarnessError> {
    // Everything that can be wrong with the input is checked before anything runs (the
    // parameters, the scene sizes, the reference data and its gates).
    let mut resolved = Vec::new();
    for case in cases {
        let params = case.resolve(opts.profile, &opts.layers)?;
        let reference = Reference::open(&opts.reference_root, case.id())?;
        resolved.push((*case, params, reference));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .context("building the thread pool")?;
    let mut results = Vec::new();
    for (case, params, reference) in resolved {
        let result = pool.install(|| run_one(case, &params, reference, opts, case.id(), None))?;
        print_result(&result);
        results.push(result);
    }
    write_summary(&opts.out, registry)?;
    Ok(results)
}

/// The file a case's directory holds when its last run failed (see [`FailureMarker`]).
pub const FAILURE_MARKER: &str = "last-run-failed.json";

/// `OUT/CASE/last-run-failed.json`: the last run of the case failed. A run that stopped leaves
/// the earlier report in place and adds the marker beside it; a run that completed with a
/// failing gate writes its report with the marker in it; a run that passes replaces the
/// directory, marker and all. `summary.csv` and the report read it, so a failure is not
/// forgotten when another case runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailureMarker {
    /// Profile of the failed run.
    pub profile: String,
    /// Under which parameters it ran.
    pub parameters: Parameters,
    /// The parameters set for the run that differ from the profile's.
    #[serde(default)]
    pub overrides: Map<String, Value>,
    /// The code it ran.
    pub git: GitState,
    /// Why the run stopped (the earlier report, if any, is the one beside the marker), or None
    /// when it completed with failing gates (the report beside it is that run's).
    pub stopped: Option<String>,
    /// The failing gates (`variant metric = value`) of a completed run.
    #[serde(default)]
    pub failed_gates: Vec<String>,
}

impl FailureMarker {
    /// Reads `dir/last-run-failed.json` (None when there is none).
    pub fn read(dir: &Path) -> anyhow::Result<Option<Self>> {
        let path = dir.join(FAILURE_MARKER);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        Ok(Some(
            serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?,
        ))
    }

    fn write(&self, dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir)?;
        write_atomic(&dir.join(FAILURE_MARKER), |tmp| {
            Ok(std::fs::write(
                tmp,
                serde_json::to_string_pretty(self)? + "\n",
            )?)
        })
    }
}

/// The commit of the code that ran and whether its tree had changes (`unknown` and None
/// without git, e.g. a build from a tarball).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct GitState {
    /// The commit hash, or `unknown`.
    pub commit: String,
    /// Whether the sources, the reference data or the manifests differ from the commit (None
    /// when unknown). The output directory does not count.
    pub dirty: Option<bool>,
}

impl GitState {
    /// The state of the workspace this harness was built from, read when it runs.
    pub fn of_workspace() -> Self {
        Self::of(&Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
    }

    /// The state of the git work tree at `root` (unknown when git or the tree is missing).
    pub fn of(root: &Path) -> Self {
        let git = |args: &[&str]| {
            std::process::Command::new("git")
                .arg("-C")
                .arg(root)
                .args(args)
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        };
        let Some(commit) = git(&["rev-parse", "HEAD"]).filter(|c| !c.is_empty()) else {
            return Self {
                commit: "unknown".into(),
                dirty: None,
            };
        };
        let dirty = git(&[
            "status",
            "--porcelain",
            "--",
            "solver",
            "harness",
            "reference-data",
            "Cargo.toml",
            "Cargo.lock",
        ])
        .map(|s| !s.is_empty());
        Self { commit, dirty }
    }

    /// `abc1234`, `abc1234 (dirty)`, `unknown`.
    pub fn short(&self) -> String {
        if self.commit == "unknown" {
            return self.commit.clone();
        }
        let c: String = self.commit.chars().take(7).collect();
        match self.dirty {
            Some(true) => format!("{c} (dirty)"),
            Some(false) => c,
            None => format!("{c} (dirty: unknown)"),
        }
    }
}

/// The keys of `params` whose values differ from those of `base`.
pub fn differing(base: &Value, params: &Value) -> Map<String, Value> {
    let (Value::Object(b), Value::Object(p)) = (base, params) else {
        return Map::new();
    };
    p.iter()
        .filter(|(k, v)| b.get(*k) != Some(*v))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// Runs one case with resolved parameters into `opts.out/CASE/` (through a staging
/// directory); `label` names it on the progress bar; `resumed`: the checkpoint it continues
/// (see [`crate::checkpoint`]).
pub(crate) fn run_one(
    case: &dyn Case,
    params: &Value,
    reference: Reference,
    opts: &Options,
    label: &str,
    resumed: Option<Payload>,
) -> Result<CaseResult, HarnessError> {
    let overrides = differing(&case.defaults(opts.profile)?, params);
    let parameters = if overrides.is_empty() {
        Parameters::Profile
    } else {
        Parameters::Overridden
    };
    let git = GitState::of_workspace();
    // A parameter set that resolved but looks physically doubtful (crate::consistency): said
    // now, and kept in the notes of the report.
    let warnings = case.warnings(params);
    for w in &warnings {
        eprintln!("warning: case {}: {w}", case.id());
    }
    let staging = match (&resumed, opts.checkpoint_every) {
        (Some(_), _) => Staging::reopen(&opts.out, case.id()),
        (None, Some(_)) => Staging::partial(&opts.out, case.id()),
        (None, None) => Staging::new(&opts.out, case.id()),
    }
    .context("creating the output directory")?;
    let (vtk, legs) = match resumed {
        Some(p) => (p.vtk, p.legs),
        None => (
            opts.vtk.map(|o| VtkWriter::new(staging.path(), o)),
            Vec::new(),
        ),
    };
    let checkpoints = opts.checkpoint_every.map(|every| {
        Checkpoints::new(staging.path(), every, case.id(), opts.profile, params, legs)
    });
    let mut ctx = RunContext {
        case: case.id(),
        profile: opts.profile,
        out: staging.path().to_path_buf(),
        reference,
        progress: Progress::new(label, opts.quiet),
        vtk,
        checkpoints,
    };
    let t0 = Instant::now();
    let outcome = case.run(params, &mut ctx);
    let wall_time = t0.elapsed();
    ctx.progress.finish();
    let mut out = match outcome {
        Ok(out) => out,
        Err(e) => {
            let error = format!("case {}: {e}", case.id());
            FailureMarker {
                profile: opts.profile.name().into(),
                parameters,
                overrides: overrides.clone(),
                git,
                stopped: Some(error.clone()),
                failed_gates: Vec::new(),
            }
            .write(&opts.out.join(case.id()))
            .context("writing the failure marker")?;
            return Ok(CaseResult {
                id: case.id(),
                rows: Vec::new(),
                plots: Vec::new(),
                notes: Vec::new(),
                error: Some(error),
                wall_time,
                overrides,
            });
        }
    };
    if ctx
        .checkpoints
        .as_ref()
        .is_some_and(|c| c.legs_begun() == 0)
    {
        let note = format!(
            "case {} writes no checkpoints (no loop of it is a leg of the run: it steps no \
             simulation, or runs its simulations in parallel): a run that is killed starts \
             again from the beginning",
            case.id()
        );
        eprintln!("note: {note}");
        out.notes.push(note);
    }
    out.notes
        .splice(0..0, warnings.iter().map(|w| format!("warning: {w}")));
    let rows = finish_rows(case.id(), &mut out, &ctx, opts.profile, parameters);
    let vtk = ctx.vtk.as_ref().map(VtkWriter::records);
    let meta = RunRecord {
        profile: opts.profile,
        parameters,
        overrides: &overrides,
        git: &git,
        wall_time,
        vtk,
    };
    write_case_files(staging.path(), case, params, &rows, &out, opts, meta)?;
    let failed: Vec<String> = rows
        .iter()
        .filter(|r| r.pass == Some(Verdict::Fail))
        .map(|r| format!("{} {} = {}", r.variant, r.metric, metrics::fmt_num(r.value)))
        .collect();
    if !failed.is_empty() {
        FailureMarker {
            profile: opts.profile.name().into(),
            parameters,
            overrides: overrides.clone(),
            git,
            stopped: None,
            failed_gates: failed,
        }
        .write(staging.path())?;
    }
    let saved = staging.path().join(checkpoint::FILE);
    if saved.exists() {
        std::fs::remove_file(&saved).context("removing the checkpoint of the completed run")?;
    }
    staging.commit().context("moving the report into place")?;
    Ok(CaseResult {
        id: case.id(),
        rows,
        plots: out.plots.clone(),
        notes: out.notes.clone(),
        error: None,
        wall_time,
        overrides,
    })
}

/// The case's rows, then the cost rows of each variant, with the case id, the parameters
/// they were obtained under, and the gates (whose remarks join the case's notes).
fn finish_rows(
    id: &str,
    out: &mut CaseOutput,
    ctx: &RunContext,
    profile: Profile,
    parameters: Parameters,
) -> Vec<MetricRow> {
    let mut rows = out.metrics.clone();
    for run in &out.runs {
        let secs = run.wall_time.as_secs_f64();
        let v = run.variant.as_str();
        rows.push(MetricRow::info(v, "particles", run.particles as f64, "1"));
        rows.push(MetricRow::info(v, "steps", run.steps as f64, "1"));
        rows.push(MetricRow::info(v, "wall_time_s", secs, "s"));
        rows.push(MetricRow::info(
            v,
            "particle_steps_per_s",
            run.particles as f64 * run.steps as f64 / secs.max(1e-9),
            "1/s",
        ));
    }
    for r in &mut rows {
        r.case = id.to_string();
    }
    let notes = ctx.reference.gates().apply(id, &mut rows, profile);
    out.notes.extend(notes);
    for r in &mut rows {
        r.parameters = Some(parameters);
    }
    rows
}

/// What `params.json` records of the run beyond the parameters and the files.
struct RunRecord<'a> {
    profile: Profile,
    parameters: Parameters,
    overrides: &'a Map<String, Value>,
    git: &'a GitState,
    wall_time: Duration,
    vtk: Option<Vec<crate::vtk::SeriesRecord>>,
}

fn write_case_files(
    dir: &Path,
    case: &dyn Case,
    params: &Value,
    rows: &[MetricRow],
    out: &CaseOutput,
    opts: &Options,
    run: RunRecord<'_>,
) -> anyhow::Result<()> {
    metrics::write_csv(&dir.join("metrics.csv"), rows)?;
    out.timeseries.write_csv(&dir.join("timeseries.csv"))?;
    let base = case.base_defaults();
    let non_default: Map<String, Value> = differing(&base, params)
        .into_iter()
        .map(|(k, v)| {
            let default = base.get(&k).cloned().unwrap_or(Value::Null);
            (k, json!({"value": v, "default": default}))
        })
        .collect();
    let mut meta = json!({
        "case": case.id(),
        "profile": run.profile.name(),
        "solver_version": meltsph::VERSION,
        "git": run.git,
        "threads": opts.threads,
        "wall_time_s": run.wall_time.as_secs_f64(),
        "parameters": run.parameters,
        "overrides": run.overrides,
        "non_default": non_default,
        "params": params,
        "plots": out.plots,
        "tables": out.tables,
        "notes": out.notes,
    });
    if let Some(v) = run.vtk {
        meta["vtk"] = serde_json::to_value(v)?;
    }
    std::fs::write(
        dir.join("params.json"),
        serde_json::to_string_pretty(&meta)? + "\n",
    )?;
    Ok(())
}

/// The gated rows of the cases of `registry` with files in `out`: for a case whose last run
/// stopped (its [`FailureMarker`] says so), one failing `completed` row (variant empty); for
/// every other case, every gated row of its `metrics.csv`. Made from the files alone, so that
/// a failure is kept until the case passes again.
pub fn summary_rows(out: &Path, registry: &[&dyn Case]) -> anyhow::Result<Vec<MetricRow>> {
    let mut rows = Vec::new();
    for case in registry {
        let dir = out.join(case.id());
        if let Some(marker) = FailureMarker::read(&dir)?
            && marker.stopped.is_some()
        {
            rows.push(MetricRow {
                case: case.id().into(),
                variant: String::new(),
                metric: metrics::COMPLETED.into(),
                value: 0.0,
                unit: "1".into(),
                reference: Some(1.0),
                threshold: Some(0.0),
                pass: Some(Verdict::Fail),
                lower: None,
                parameters: Some(marker.parameters),
            });
            continue;
        }
        let path = dir.join("metrics.csv");
        if path.exists() {
            rows.extend(
                metrics::read_csv(&path)?
                    .into_iter()
                    .filter(|r| r.threshold.is_some()),
            );
        }
    }
    Ok(rows)
}

/// Continues the run whose checkpoint is in `OUT/.CASE.partial/` (`case_dir` is `OUT/CASE`,
/// where the report goes), with the checkpoint's profile, parameters and ParaView options,
/// and checkpointing on at its interval (or `every`); `registry` lists every case. A missing,
/// truncated, corrupt or other-version checkpoint, or one whose parameters this build
/// refuses, is an error with exit status 2, and nothing is written.
pub fn resume(
    case_dir: &Path,
    registry: &[&dyn Case],
    threads: usize,
    quiet: bool,
    reference_root: &Path,
    every: Option<Duration>,
) -> Result<CaseResult, HarnessError> {
    let usage = |m: String| HarnessError::Usage(m);
    let id = case_dir
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| {
            usage(format!(
                "resume: `{}` names no case directory",
                case_dir.display()
            ))
        })?;
    let out = match case_dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let case = *registry
        .iter()
        .find(|c| c.id() == id)
        .ok_or_else(|| usage(format!("resume: `{id}` is not a case (see `list`)")))?;
    let file = Staging::partial_path(&out, id).join(checkpoint::FILE);
    if !file.exists() {
        return Err(CheckpointError::Missing {
            case: case_dir.display().to_string(),
            path: file,
        }
        .into());
    }
    let (header, payload) = checkpoint::read(&file)?;
    if header.case != id {
        return Err(CheckpointError::Corrupt {
            path: file,
            reason: format!("it is a checkpoint of `{}`, not of `{id}`", header.case),
        }
        .into());
    }
    let saved: Value =
        serde_json::from_str(&payload.params).map_err(|e| CheckpointError::Corrupt {
            path: file.clone(),
            reason: format!("its parameters: {e}"),
        })?;
    let Value::Object(layer) = saved.clone() else {
        return Err(CheckpointError::Corrupt {
            path: file,
            reason: "its parameters are not a JSON object".into(),
        }
        .into());
    };
    // The saved parameters are resolved again: this build must accept them as they are.
    let params = case.resolve(header.profile, &[layer])?;
    if params != saved {
        return Err(CheckpointError::Corrupt {
            path: file,
            reason: "its parameters resolve to other values on this build".into(),
        }
        .into());
    }
    let every = every.unwrap_or(Duration::from_secs_f64(payload.every_s));
    let opts = Options {
        profile: header.profile,
        out,
        layers: Vec::new(),
        threads,
        reference_root: reference_root.to_path_buf(),
        quiet,
        vtk: payload.vtk.as_ref().map(VtkWriter::options),
        checkpoint_every: Some(every),
    };
    let reference = Reference::open(&opts.reference_root, id)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .context("building the thread pool")?;
    let result = pool.install(|| run_one(case, &params, reference, &opts, id, Some(payload)))?;
    print_result(&result);
    write_summary(&opts.out, registry)?;
    Ok(result)
}

/// Writes `out/summary.csv`: the [`summary_rows`].
pub fn write_summary(out: &Path, registry: &[&dyn Case]) -> anyhow::Result<()> {
    let rows = summary_rows(out, registry)?;
    std::fs::create_dir_all(out)?;
    write_atomic(&out.join("summary.csv"), |tmp| {
        metrics::write_csv(tmp, &rows)
    })
}

fn print_result(r: &CaseResult) {
    let set = if r.overrides.is_empty() {
        String::new()
    } else {
        format!(
            "    non-standard run (parameters set: {}): the verdicts are not the profile's",
            crate::params::assignments(&r.overrides)
        )
    };
    if let Some(e) = &r.error {
        eprintln!("FAILED  {e}");
        if !set.is_empty() {
            eprintln!("{set}");
        }
        return;
    }
    let gates: Vec<&MetricRow> = r.rows.iter().filter(|x| x.pass.is_some()).collect();
    println!(
        "{:<8}{} ({:.1} s, {} gates)",
        if r.passed() { "ok" } else { "FAILED" },
        r.id,
        r.wall_time.as_secs_f64(),
        gates.len()
    );
    if !set.is_empty() {
        println!("{set}");
    }
    for n in &r.notes {
        println!("    note: {n}");
    }
    for g in gates {
        let bound = match (g.reference, g.lower) {
            (Some(x), _) => format!(" around reference {x}"),
            (None, Some(lo)) => format!(" with lower bound {lo}"),
            (None, None) => String::new(),
        };
        println!(
            "    {:<6} {:<40} {:<24} {:>12} {:<6} threshold {}{}",
            g.pass.map(|p| p.to_string()).unwrap_or_default(),
            g.variant,
            g.metric,
            format!("{:.5}", g.value),
            g.unit,
            g.threshold.map(|t| t.to_string()).unwrap_or_default(),
            bound,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_git_the_commit_is_unknown() {
        let d = tempfile::tempdir().unwrap();
        let g = GitState::of(d.path());
        assert_eq!(
            g,
            GitState {
                commit: "unknown".into(),
                dirty: None
            }
        );
        assert_eq!(g.short(), "unknown");
        let g = GitState {
            commit: "0123456789abcdef".into(),
            dirty: Some(true),
        };
        assert_eq!(g.short(), "0123456 (dirty)");
    }

    #[test]
    fn overrides_are_the_parameters_that_differ() {
        let base = json!({"dx": 0.01, "schemes": ["a", "b"], "flag": false});
        let params = json!({"dx": 0.01, "schemes": ["a"], "flag": false});
        assert_eq!(differing(&base, &params), {
            let mut m = Map::new();
            m.insert("schemes".into(), json!(["a"]));
            m
        });
        assert!(differing(&base, &base).is_empty());
    }
}
