//! The command line: `list`, `run`, `all`, `convergence`, `report`, `describe`, `bench`,
//! `resume`.

use clap::{Args, Parser, Subcommand};
use serde_json::{Map, Value};
use std::path::PathBuf;
use std::process::ExitCode;

use crate::case::{Case, Profile};
use crate::cases;
use crate::convergence;
use crate::params;
use crate::report;
use crate::run::{self, HarnessError, Options};
use crate::vtk::VtkOptions;

/// Verification and benchmark harness of the meltsph SPH solver.
#[derive(Debug, Parser)]
#[command(name = "harness", version, about, long_about = None)]
pub struct Cli {
    /// Worker threads (default: RAYON_NUM_THREADS, else every core).
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// Reference-data directory (default: the workspace's reference-data/).
    #[arg(long, global = true)]
    pub reference_dir: Option<PathBuf>,
    /// No progress bars.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Sub-commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print every case id with a one-line description.
    List,
    /// Run the named cases.
    Run(RunArgs),
    /// Run every case, then the convergence study, and write the report.
    All(AllArgs),
    /// Run cases at several resolutions: error against cost and against dx, observed orders.
    Convergence(ConvergenceArgs),
    /// Regenerate OUT/README.md and OUT/summary.csv from the files in OUT (runs nothing).
    Report(ReportArgs),
    /// Print every parameter of a case with its default, unit and allowed range.
    Describe(DescribeArgs),
    /// Time fixed-length runs of the scenes at several sizes and thread counts.
    Bench(BenchArgs),
    /// Continue a run from its checkpoint: `resume OUT/CASE` (a run with --checkpoint-every
    /// that was killed leaves OUT/.CASE.partial/checkpoint.bin).
    Resume(ResumeArgs),
}

/// Arguments of `resume`.
#[derive(Debug, Args)]
pub struct ResumeArgs {
    /// The case's output directory, OUT/CASE (the checkpoint is in OUT/.CASE.partial/).
    pub case_dir: PathBuf,
    /// Checkpoint interval from here on (default: the checkpoint's).
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
}

/// Checkpoint options of `run`, `all` and `resume`.
#[derive(Clone, Debug, Args)]
pub struct CheckpointArgs {
    /// Write the run's whole state to OUT/.CASE.partial/checkpoint.bin whenever SECONDS of
    /// wall time have passed (at the end of a step; 0: every step), for `resume OUT/CASE`.
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
}

impl CheckpointArgs {
    /// The interval, checked: a finite number of seconds in [0, 1e6].
    fn every(&self) -> Result<Option<std::time::Duration>, HarnessError> {
        match self.checkpoint_every {
            None => Ok(None),
            Some(s) if (0.0..=1.0e6).contains(&s) => {
                Ok(Some(std::time::Duration::from_secs_f64(s)))
            }
            Some(s) => Err(HarnessError::Usage(format!(
                "--checkpoint-every = {s} must be a number of seconds in [0, 1e6]"
            ))),
        }
    }
}

/// Arguments of `bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Output directory (performance.csv is written there).
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Timed steps per run.
    #[arg(long, default_value_t = 20)]
    pub steps: u64,
    /// Least number of repeats per configuration (the median is kept).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Repeat until the timed runs of a configuration add up to this many seconds (at most 31
    /// runs).
    #[arg(long, default_value_t = 1.0)]
    pub min_seconds: f64,
    /// Sweeps over every configuration (a row is the median of the runs of every sweep).
    #[arg(long, default_value_t = 3)]
    pub rounds: usize,
    /// Approximate counts of particles of material (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = [10_000usize, 40_000, 160_000, 400_000])]
    pub sizes: Vec<usize>,
    /// The scenes to measure (comma-separated names); every scene when absent.
    #[arg(long, value_delimiter = ',')]
    pub scenes: Vec<String>,
}

/// ParaView output options of `run` and `all`.
#[derive(Clone, Debug, Args)]
pub struct VtkArgs {
    /// Write particle snapshots for ParaView: OUT/CASE/vtk/VARIANT.pvd, a series of .vtu files.
    #[arg(long)]
    pub vtk: bool,
    /// Steps between snapshots (implies --vtk; the first and the last step are always written)
    /// [default: 100].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub vtk_every: Option<u64>,
}

impl VtkArgs {
    fn options(&self) -> Option<VtkOptions> {
        (self.vtk || self.vtk_every.is_some()).then(|| VtkOptions {
            every: self.vtk_every.unwrap_or(100),
        })
    }
}

/// Arguments of `run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Case ids (see `list`).
    #[arg(required = true)]
    pub cases: Vec<String>,
    /// Profile.
    #[arg(long, value_enum, default_value_t = Profile::Standard)]
    pub profile: Profile,
    /// Output directory.
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// JSON file of parameter overrides.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Override one parameter: KEY=VALUE (repeatable; applied after --params).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// ParaView output.
    #[command(flatten)]
    pub vtk: VtkArgs,
    /// Checkpoints.
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
}

/// Arguments of `all`.
#[derive(Debug, Args)]
pub struct AllArgs {
    /// Profile.
    #[arg(long, value_enum, default_value_t = Profile::Standard)]
    pub profile: Profile,
    /// Output directory.
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Skip the convergence study.
    #[arg(long)]
    pub no_convergence: bool,
    /// ParaView output.
    #[command(flatten)]
    pub vtk: VtkArgs,
    /// Checkpoints (of the cases; the convergence study does not write them).
    #[command(flatten)]
    pub checkpoint: CheckpointArgs,
}

/// Arguments of `convergence`.
#[derive(Debug, Args)]
pub struct ConvergenceArgs {
    /// Case ids (default: every case that declares a convergence sweep).
    pub cases: Vec<String>,
    /// Profile: which resolutions (the case's sweep values) and defaults.
    #[arg(long, value_enum, default_value_t = Profile::Standard)]
    pub profile: Profile,
    /// Output directory (the study goes to OUT/convergence/).
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// JSON file of parameter overrides, applied to every run.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Override one parameter of every run: KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Arguments of `report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Output directory whose README.md is regenerated.
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
}

/// Arguments of `describe`.
#[derive(Debug, Args)]
pub struct DescribeArgs {
    /// Case id.
    pub case: String,
    /// Profile whose defaults to show.
    #[arg(long, value_enum, default_value_t = Profile::Standard)]
    pub profile: Profile,
    /// Also write the defaults as a JSON file that `run --params` accepts.
    #[arg(long)]
    pub write: Option<PathBuf>,
}

/// Parses the process arguments and runs; the exit status follows the harness contract.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match execute(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn find(id: &str) -> Result<&'static dyn Case, HarnessError> {
    cases::registry()
        .into_iter()
        .find(|c| c.id() == id)
        .ok_or_else(|| {
            HarnessError::Usage(format!(
                "unknown case `{id}`; the cases are: {}",
                cases::registry()
                    .iter()
                    .map(|c| c.id())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

fn options(
    cli: &Cli,
    profile: Profile,
    out: PathBuf,
    layers: Vec<Map<String, Value>>,
    vtk: Option<VtkOptions>,
    checkpoint_every: Option<std::time::Duration>,
) -> Result<Options, HarnessError> {
    Ok(Options {
        profile,
        out,
        layers,
        threads: run::thread_count(cli.threads)?,
        reference_root: reference_root(cli),
        quiet: cli.quiet,
        vtk,
        checkpoint_every,
    })
}

fn reference_root(cli: &Cli) -> PathBuf {
    cli.reference_dir
        .clone()
        .unwrap_or_else(crate::reference::default_root)
}

/// The override layers: a `--params` file, then the `--set` pairs.
fn layers(
    params: &Option<PathBuf>,
    set: &[String],
) -> Result<Vec<Map<String, Value>>, HarnessError> {
    let mut layers = Vec::new();
    if let Some(path) = params {
        layers.push(params::read_params_file(path)?);
    }
    let mut sets = Map::new();
    for s in set {
        let (k, v) = params::parse_set(s)?;
        sets.insert(k, v);
    }
    if !sets.is_empty() {
        layers.push(sets);
    }
    Ok(layers)
}

fn find_all(ids: &[String]) -> Result<Vec<&'static dyn Case>, HarnessError> {
    ids.iter().map(|id| find(id)).collect()
}

fn write_report(opts: &Options, registry: &[&dyn Case]) -> Result<(), HarnessError> {
    let path = report::write_readme(&opts.out, registry, &opts.reference_root)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Runs a parsed command line; returns the exit status.
pub fn execute(cli: Cli) -> Result<u8, HarnessError> {
    let registry = cases::registry();
    match &cli.command {
        Command::List => {
            let width = registry.iter().map(|c| c.id().len()).max().unwrap_or(0);
            for c in &registry {
                println!("{:<width$}  {}", c.id(), c.description());
            }
            Ok(0)
        }
        Command::Run(args) => {
            let selected = find_all(&args.cases)?;
            let layers = layers(&args.params, &args.set)?;
            let opts = options(
                &cli,
                args.profile,
                args.out.clone(),
                layers,
                args.vtk.options(),
                args.checkpoint.every()?,
            )?;
            let results = run::run_cases(&selected, &registry, &opts)?;
            write_report(&opts, &registry)?;
            Ok(run::exit_code(&results))
        }
        Command::All(args) => {
            let opts = options(
                &cli,
                args.profile,
                args.out.clone(),
                Vec::new(),
                args.vtk.options(),
                args.checkpoint.every()?,
            )?;
            let results = run::run_cases(&registry, &registry, &opts)?;
            let mut code = run::exit_code(&results);
            if !args.no_convergence {
                let cases = convergence::select(&registry, &[])?;
                let outcome = convergence::run(&cases, &registry, &opts)?;
                if !outcome.failures.is_empty() {
                    code = 1;
                }
            }
            write_report(&opts, &registry)?;
            Ok(code)
        }
        Command::Convergence(args) => {
            let selected = find_all(&args.cases)?;
            let cases = convergence::select(&registry, &selected)?;
            let layers = layers(&args.params, &args.set)?;
            let opts = options(&cli, args.profile, args.out.clone(), layers, None, None)?;
            let outcome = convergence::run(&cases, &registry, &opts)?;
            write_report(&opts, &registry)?;
            Ok(if outcome.failures.is_empty() { 0 } else { 1 })
        }
        Command::Resume(args) => {
            let every = args.checkpoint.every()?;
            let threads = run::thread_count(cli.threads)?;
            let result = run::resume(
                &args.case_dir,
                &registry,
                threads,
                cli.quiet,
                &reference_root(&cli),
                every,
            )?;
            let out = args
                .case_dir
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), PathBuf::from);
            let path = report::write_readme(&out, &registry, &reference_root(&cli))?;
            println!("wrote {}", path.display());
            Ok(run::exit_code(std::slice::from_ref(&result)))
        }
        Command::Report(args) => {
            run::write_summary(&args.out, &registry)?;
            let path = report::write_readme(&args.out, &registry, &reference_root(&cli))?;
            println!("wrote {}", path.display());
            Ok(0)
        }
        Command::Bench(args) => {
            let threads = match cli.threads {
                Some(n) => vec![run::thread_count(Some(n))?],
                None => {
                    let all = run::thread_count(None)?;
                    if all > 1 { vec![1, all] } else { vec![1] }
                }
            };
            if args.sizes.iter().any(|&n| n < 100)
                || args.steps == 0
                || args.repeats == 0
                || args.rounds == 0
            {
                return Err(HarnessError::Usage(
                    "bench: --sizes must be >= 100 particles, --steps, --repeats and --rounds >= 1"
                        .into(),
                ));
            }
            if !(args.min_seconds >= 0.0 && args.min_seconds <= 600.0) {
                return Err(HarnessError::Usage(format!(
                    "bench: --min-seconds = {} must be in [0, 600] s",
                    args.min_seconds
                )));
            }
            crate::bench::check_scenes(&args.scenes).map_err(HarnessError::Usage)?;
            let opts = crate::bench::BenchOptions {
                steps: args.steps,
                warmup: 3,
                repeats: args.repeats,
                min_seconds: args.min_seconds,
                rounds: args.rounds,
                threads,
                sizes: args.sizes.clone(),
                scenes: args.scenes.clone(),
            };
            crate::bench::run(&args.out, &opts)?;
            Ok(0)
        }
        Command::Describe(args) => {
            let case = find(&args.case)?;
            let defaults = case.defaults(args.profile)?;
            println!(
                "{} ({} profile): {}",
                case.id(),
                args.profile.name(),
                case.description()
            );
            for spec in case.specs() {
                let unit = if spec.unit == "-" {
                    String::new()
                } else {
                    format!(" {}", spec.unit)
                };
                println!(
                    "  {:<28} = {:<14}{:<10} allowed {}  -- {}",
                    spec.key,
                    defaults[spec.key].to_string(),
                    unit,
                    spec.allowed,
                    spec.doc
                );
            }
            if let Some(path) = &args.write {
                std::fs::write(
                    path,
                    serde_json::to_string_pretty(&defaults).expect("json") + "\n",
                )
                .map_err(|e| {
                    HarnessError::Io(anyhow::anyhow!("writing {}: {e}", path.display()))
                })?;
                println!("wrote {}", path.display());
            }
            Ok(0)
        }
    }
}
