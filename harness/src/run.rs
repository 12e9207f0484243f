//! Running cases: resolve every parameter first (bad input fails before anything is written),
//! run each case in a thread pool of the requested size, apply the gates, write the report
//! files through a staging directory, then rewrite `summary.csv`.

use anyhow::Context;
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

use crate::case::{Case, CaseOutput, Profile, RunContext};
use crate::metrics::{self, MetricRow, Verdict};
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
    /// Reference data or output files (the message shows the whole chain of causes).
    #[error("{0:#}")]
    Io(#[from] anyhow::Error),
}

impl HarnessError {
    /// Process exit status: 2 for bad usage or input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) | Self::Param(_) => 2,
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
    // Everything that can be wrong with the input is checked before anything runs.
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
        let result = pool.install(|| run_one(case, &params, reference, opts, case.id()))?;
        print_result(&result);
        results.push(result);
    }
    write_summary(&opts.out, registry, &results)?;
    Ok(results)
}

/// Runs one case with resolved parameters into `opts.out/CASE/` (through a staging
/// directory); `label` names it on the progress bar.
pub(crate) fn run_one(
    case: &dyn Case,
    params: &Value,
    reference: Reference,
    opts: &Options,
    label: &str,
) -> Result<CaseResult, HarnessError> {
    let staging = Staging::new(&opts.out, case.id()).context("creating the output directory")?;
    let mut ctx = RunContext {
        case: case.id(),
        profile: opts.profile,
        out: staging.path().to_path_buf(),
        reference,
        progress: Progress::new(label, opts.quiet),
        vtk: opts.vtk.map(|o| VtkWriter::new(staging.path(), o)),
    };
    let t0 = Instant::now();
    let outcome = case.run(params, &mut ctx);
    let wall_time = t0.elapsed();
    ctx.progress.finish();
    let out = match outcome {
        Ok(out) => out,
        Err(e) => {
            return Ok(CaseResult {
                id: case.id(),
                rows: Vec::new(),
                plots: Vec::new(),
                notes: Vec::new(),
                error: Some(format!("case {}: {e}", case.id())),
                wall_time,
            });
        }
    };
    let rows = finish_rows(case.id(), &out, &ctx, opts.profile);
    let vtk = ctx.vtk.as_ref().map(VtkWriter::records);
    write_case_files(
        staging.path(),
        case,
        params,
        &rows,
        &out,
        opts,
        wall_time,
        vtk,
    )?;
    staging.commit().context("moving the report into place")?;
    Ok(CaseResult {
        id: case.id(),
        rows,
        plots: out.plots.clone(),
        notes: out.notes.clone(),
        error: None,
        wall_time,
    })
}

/// The case's rows, then the cost rows of each variant, with the case id and the gates.
fn finish_rows(id: &str, out: &CaseOutput, ctx: &RunContext, profile: Profile) -> Vec<MetricRow> {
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
    ctx.reference.gates().apply(&mut rows, profile);
    rows
}

fn write_case_files(
    dir: &Path,
    case: &dyn Case,
    params: &Value,
    rows: &[MetricRow],
    out: &CaseOutput,
    opts: &Options,
    wall_time: Duration,
    vtk: Option<Vec<crate::vtk::SeriesRecord>>,
) -> anyhow::Result<()> {
    metrics::write_csv(&dir.join("metrics.csv"), rows)?;
    out.timeseries.write_csv(&dir.join("timeseries.csv"))?;
    let mut meta = json!({
        "case": case.id(),
        "profile": opts.profile.name(),
        "solver_version": meltsph::VERSION,
        "threads": opts.threads,
        "wall_time_s": wall_time.as_secs_f64(),
        "params": params,
        "plots": out.plots,
        "tables": out.tables,
    });
    if let Some(v) = vtk {
        meta["vtk"] = serde_json::to_value(v)?;
    }
    std::fs::write(
        dir.join("params.json"),
        serde_json::to_string_pretty(&meta)? + "\n",
    )?;
    Ok(())
}

/// `summary.csv`: every gated row of every registered case's current report, plus a failing
/// `completed` row for each case of this run that did not complete.
pub fn write_summary(
    out: &Path,
    registry: &[&dyn Case],
    results: &[CaseResult],
) -> anyhow::Result<()> {
    let mut rows = Vec::new();
    for case in registry {
        if let Some(r) = results.iter().find(|r| r.id == case.id())
            && r.error.is_some()
        {
            rows.push(MetricRow {
                case: case.id().into(),
                variant: String::new(),
                metric: "completed".into(),
                value: 0.0,
                unit: "1".into(),
                reference: Some(1.0),
                threshold: Some(0.0),
                pass: Some(Verdict::Fail),
            });
            continue;
        }
        let path = out.join(case.id()).join("metrics.csv");
        if path.exists() {
            rows.extend(
                metrics::read_csv(&path)?
                    .into_iter()
                    .filter(|r| r.threshold.is_some()),
            );
        }
    }
    std::fs::create_dir_all(out)?;
    write_atomic(&out.join("summary.csv"), |tmp| {
        metrics::write_csv(tmp, &rows)
    })
}

fn print_result(r: &CaseResult) {
    if let Some(e) = &r.error {
        eprintln!("FAILED  {e}");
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
    for n in &r.notes {
        println!("    note: {n}");
    }
    for g in gates {
        println!(
            "    {:<6} {:<40} {:<24} {:>12} {:<6} threshold {}{}",
            g.pass.map(|p| p.to_string()).unwrap_or_default(),
            g.variant,
            g.metric,
            format!("{:.5}", g.value),
            g.unit,
            g.threshold.map(|t| t.to_string()).unwrap_or_default(),
            g.reference
                .map(|x| format!(" around reference {x}"))
                .unwrap_or_default(),
        );
    }
}
