//! Speed against error: `harness convergence` runs each case that declares a [`Sweep`] at
//! several resolutions and writes, under `OUT/convergence/`,
//!
//! - `convergence.csv`: one row per (case, line, resolution): the error, the cost and the
//!   resolution (header [`HEADER`]); the plots and the report are drawn from this file;
//! - `orders.csv`: the observed order of each line, the least-squares slope of
//!   log(error) against log(x) ([`observed_order`]);
//! - `CASE_error_vs_cost.png`: error against cost on log axes, one line per scheme, each point
//!   labelled with its resolution; `CASE_error_vs_dx.png`: error against the resolution with
//!   the observed order in the legend and order-1 and order-2 guides.
//!
//! A line is a scheme: the variant's scheme ([`ReportSpec::scheme`]) for a parameter sweep
//! (one run per value), the variant without its `KEY=N` segment for a variant sweep. Only the
//! variants matching [`ReportSpec::variants`] count. Rerunning some cases keeps the rows of the
//! others in `convergence.csv`.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::case::{Case, Profile};
use crate::metrics::{MetricRow, glob_match, round_sig};
use crate::output::Staging;
use crate::plot::{LineChart, Mark, Series};
use crate::reference::Reference;
use crate::report::{ReportSpec, Sweep, num};
use crate::run::{self, HarnessError, Options};

/// The header of `convergence.csv`.
pub const HEADER: [&str; 13] = [
    "case",
    "line",
    "variant",
    "profile",
    "label",
    "x_name",
    "x_unit",
    "x",
    "error_metric",
    "error_unit",
    "error",
    "cost_metric",
    "cost_s",
];

/// One point of the study: a line (scheme) of a case at one resolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Case id.
    pub case: String,
    /// The line: the scheme, or the variant without its resolution segment.
    pub line: String,
    /// The variant the point comes from.
    pub variant: String,
    /// Profile of the run.
    pub profile: String,
    /// The resolution as written beside the point (`dx=0.0073`, `R_over_dx=20`).
    pub label: String,
    /// What x is (`dx`, `1/R_over_dx`).
    pub x_name: String,
    /// Unit of x (`m`, `1`).
    pub x_unit: String,
    /// The resolution.
    pub x: f64,
    /// Error metric.
    pub error_metric: String,
    /// Its unit.
    pub error_unit: String,
    /// Its value.
    pub error: f64,
    /// Cost metric.
    pub cost_metric: String,
    /// Its value (s); NaN when the run has no such row.
    pub cost_s: f64,
}

/// Where the x of the points of one run comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Resolution {
    /// Every point of the run is at this value of a parameter.
    Param {
        /// The key (`dx`).
        key: String,
        /// Its unit.
        unit: String,
        /// The value.
        value: f64,
    },
    /// Each variant carries `KEY=N`; x = 1/N.
    Variants {
        /// The key (`R_over_dx`).
        key: String,
    },
}

/// The points of one run's rows (see the module doc for what a line is).
pub fn points(
    case: &str,
    profile: Profile,
    spec: &ReportSpec,
    resolution: &Resolution,
    rows: &[MetricRow],
) -> Vec<Point> {
    let cost_of = |variant: &str| {
        rows.iter()
            .find(|r| r.variant == variant && r.metric == spec.cost.metric)
            .map_or(f64::NAN, |r| r.value)
    };
    rows.iter()
        .filter(|r| r.metric == spec.error.metric && glob_match(spec.variants, &r.variant))
        // A gate that judged no row is written as a row of its own with the value NaN: no point.
        .filter(|r| !r.value.is_nan())
        .filter_map(|r| {
            let (line, label, x_name, x_unit, x) = match resolution {
                Resolution::Param { key, unit, value } => (
                    spec.scheme.scheme(&r.variant).to_string(),
                    format!("{key}={}", round_sig(*value, 3)),
                    key.clone(),
                    unit.clone(),
                    *value,
                ),
                Resolution::Variants { key } => {
                    let segs: Vec<&str> = r.variant.split('/').collect();
                    let prefix = format!("{key}=");
                    let k = segs.iter().position(|s| s.starts_with(&prefix))?;
                    let n: f64 = segs[k][prefix.len()..].parse().ok()?;
                    let line: Vec<&str> = segs
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| *i != k)
                        .map(|(_, s)| *s)
                        .collect();
                    (
                        line.join("/"),
                        segs[k].to_string(),
                        format!("1/{key}"),
                        "1".to_string(),
                        1.0 / n,
                    )
                }
            };
            Some(Point {
                case: case.to_string(),
                line,
                variant: r.variant.clone(),
                profile: profile.name().to_string(),
                label,
                x_name,
                x_unit,
                x,
                error_metric: r.metric.clone(),
                error_unit: r.unit.clone(),
                error: r.value,
                cost_metric: spec.cost.metric.to_string(),
                cost_s: cost_of(&r.variant),
            })
        })
        .collect()
}

/// The observed order of convergence of (x, error) points: the least-squares slope of
/// ln|error| against ln(x) over the points with x > 0 and a non-zero error (a signed error
/// metric converges in magnitude; None with fewer than two distinct x).
pub fn observed_order(pts: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.0 > 0.0 && p.1 != 0.0 && p.0.is_finite() && p.1.is_finite())
        .map(|p| (p.0.ln(), p.1.abs().ln()))
        .collect();
    let n = logs.len() as f64;
    if logs.len() < 2 {
        return None;
    }
    let mx = logs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = logs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 1e-24).then(|| sxy / sxx)
}

/// The observed order of one line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Order {
    /// Case id.
    pub case: String,
    /// Line.
    pub line: String,
    /// What x is.
    pub x_name: String,
    /// Number of points.
    pub points: usize,
    /// The least-squares slope of log(error) against log(x); empty when undefined.
    pub order: Option<f64>,
}

/// The lines of `points` in first-seen order, each with its points sorted by x (finest
/// first).
pub fn lines(points: &[Point]) -> Vec<(String, String, Vec<&Point>)> {
    let mut out: Vec<(String, String, Vec<&Point>)> = Vec::new();
    for p in points {
        match out.iter_mut().find(|l| l.0 == p.case && l.1 == p.line) {
            Some(l) => l.2.push(p),
            None => out.push((p.case.clone(), p.line.clone(), vec![p])),
        }
    }
    for l in &mut out {
        l.2.sort_by(|a, b| a.x.total_cmp(&b.x));
    }
    out
}

/// The observed order of every line.
pub fn orders(points: &[Point]) -> Vec<Order> {
    lines(points)
        .into_iter()
        .map(|(case, line, pts)| Order {
            case,
            x_name: pts[0].x_name.clone(),
            points: pts.len(),
            order: observed_order(&pts.iter().map(|p| (p.x, p.error)).collect::<Vec<_>>()),
            line,
        })
        .collect()
}

fn write_rows<T: Serialize>(path: &Path, rows: &[T], header: &[&str]) -> anyhow::Result<()> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(!rows.is_empty())
        .from_path(path)?;
    if rows.is_empty() {
        w.write_record(header)?;
    }
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// Reads `convergence.csv`.
pub fn read_points(path: &Path) -> anyhow::Result<Vec<Point>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
    anyhow::ensure!(
        header == HEADER,
        "{}: unexpected header {header:?}",
        path.display()
    );
    r.deserialize()
        .map(|p| p.with_context(|| format!("parsing {}", path.display())))
        .collect()
}

/// The plot groups of a case: the part of the line names after the first `/` (the shape of
/// circle-curvature's `SCHEME/SHAPE` lines), in first-seen order; one unnamed group when the
/// lines have no `/`. A group gets its own pair of plots, so that a reader sees one line per
/// scheme.
fn groups(points: &[Point]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for p in points {
        let g = group_of(&p.line).to_string();
        if !out.contains(&g) {
            out.push(g);
        }
    }
    out
}

/// The plot group of a line: what follows its `/` (circle-curvature's shapes); for a line
/// without one, `shifting` for the shifting variants of a scheme (`SCHEME-shifting`,
/// `SCHEME-shifting-half`, `SCHEME-shifting-double`: square-droplet's), so that the schemes and
/// the shifting variants each get a chart a reader can tell the lines apart on; else the
/// unnamed group.
fn group_of(line: &str) -> &str {
    match line.split_once('/') {
        Some((_, g)) => g,
        None if line.contains("-shifting") => "shifting",
        None => "",
    }
}

/// The file names of a case's plots, for each group (error against cost, error against
/// resolution).
pub fn plot_files(case: &str, points: &[Point]) -> Vec<(String, [String; 2])> {
    let pts: Vec<Point> = points.iter().filter(|p| p.case == case).cloned().collect();
    groups(&pts)
        .into_iter()
        .map(|g| {
            let suffix = if g.is_empty() {
                String::new()
            } else {
                format!("_{g}")
            };
            let files = [
                format!("{case}_error_vs_cost{suffix}.png"),
                format!("{case}_error_vs_dx{suffix}.png"),
            ];
            (g, files)
        })
        .collect()
}

/// The plots of one case, a pair per group (file names relative to the convergence directory).
/// A signed error metric is drawn as its magnitude on the log axes.
pub fn plot_case(dir: &Path, case: &str, points: &[Point]) -> anyhow::Result<Vec<String>> {
    let pts: Vec<Point> = points.iter().filter(|p| p.case == case).cloned().collect();
    let Some(first) = pts.first() else {
        return Ok(Vec::new());
    };
    let signed = pts.iter().any(|p| p.error < 0.0);
    let err_label = if signed {
        format!("|{}| ({})", first.error_metric, first.error_unit)
    } else {
        format!("{} ({})", first.error_metric, first.error_unit)
    };
    let x_label = format!("{} ({})", first.x_name, first.x_unit);
    let mut written = Vec::new();
    for (group, files) in plot_files(case, &pts) {
        let in_group: Vec<Point> = pts
            .iter()
            .filter(|p| group_of(&p.line) == group)
            .cloned()
            .collect();
        let title = if group.is_empty() {
            case.to_string()
        } else {
            format!("{case}, {group}")
        };
        let mut cost = LineChart::new(
            format!("{title}: error against cost"),
            format!("{} (s)", first.cost_metric),
            err_label.clone(),
        );
        cost.x_log = true;
        cost.y_log = true;
        let mut res = LineChart::new(
            format!("{title}: error against resolution"),
            x_label.clone(),
            err_label.clone(),
        );
        res.x_log = true;
        res.y_log = true;
        for (_, line, lp) in &lines(&in_group) {
            let scheme = line.split_once('/').map_or(line.as_str(), |(s, _)| s);
            let with_cost: Vec<&&Point> = lp.iter().filter(|p| p.cost_s.is_finite()).collect();
            cost.add(
                Series::new(
                    scheme.to_string(),
                    with_cost
                        .iter()
                        .map(|p| (p.cost_s, p.error.abs()))
                        .collect(),
                    Mark::LineDots,
                )
                .point_labels(with_cost.iter().map(|p| p.label.clone()).collect()),
            );
            let order = observed_order(&lp.iter().map(|p| (p.x, p.error)).collect::<Vec<_>>());
            let label = match order {
                Some(o) => format!("{scheme} (observed order {o:.2})"),
                None => scheme.to_string(),
            };
            // Coloured by the scheme, as in the cost chart.
            res.add(
                Series::new(
                    label,
                    lp.iter().map(|p| (p.x, p.error.abs())).collect(),
                    Mark::LineDots,
                )
                .color(crate::plot::color_for(scheme)),
            );
        }
        // Order-1 and order-2 guides through the geometric centre of the data.
        let good: Vec<&Point> = in_group
            .iter()
            .filter(|p| p.x > 0.0 && p.error != 0.0)
            .collect();
        if good.len() >= 2 {
            let n = good.len() as f64;
            let lx = good.iter().map(|p| p.x.ln()).sum::<f64>() / n;
            let ly = good.iter().map(|p| p.error.abs().ln()).sum::<f64>() / n;
            let (x0, x1) = good.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
                (a.min(p.x), b.max(p.x))
            });
            for (k, grey) in [(1.0, 150u8), (2.0, 190u8)] {
                let y = |x: f64| (ly + k * (x.ln() - lx)).exp();
                res.add(
                    Series::new(
                        format!("order {k:.0} guide"),
                        vec![(x0, y(x0)), (x1, y(x1))],
                        Mark::Dashed,
                    )
                    .color(plotters::style::RGBColor(grey, grey, grey)),
                );
            }
        }
        distinct_colours(&mut cost.series);
        distinct_colours(&mut res.series);
        cost.save(&dir.join(&files[0]))?;
        res.save(&dir.join(&files[1]))?;
        written.extend(files);
    }
    Ok(written)
}

/// Series whose label colours ([`crate::plot::color_for`]) coincide get the first colour of
/// the palette that no other series uses (the guides, grey, keep theirs).
fn distinct_colours(series: &mut [Series]) {
    let palette = crate::plot::PALETTE;
    for k in 1..series.len() {
        let (before, rest) = series.split_at_mut(k);
        let s = &mut rest[0];
        if s.mark == Mark::Dashed || !before.iter().any(|b| b.color == s.color) {
            continue;
        }
        if let Some(c) = palette
            .iter()
            .find(|c| !before.iter().any(|b| b.color == **c))
        {
            s.color = *c;
        }
    }
}

/// One planned run of the study.
struct Planned<'a> {
    case: &'a dyn Case,
    spec: ReportSpec,
    params: Value,
    resolution: Resolution,
    label: String,
}

/// The outcome of the study: the runs that did not complete.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Points written for the cases of this run.
    pub points: usize,
    /// `case label: message` of each run that stopped.
    pub failures: Vec<String>,
}

/// The cases of `selection` that declare a sweep (all of `registry` when `selection` is
/// empty); naming a case without one is a usage error.
pub fn select<'a>(
    registry: &[&'a dyn Case],
    selection: &[&'a dyn Case],
) -> Result<Vec<&'a dyn Case>, HarnessError> {
    if selection.is_empty() {
        return Ok(registry
            .iter()
            .copied()
            .filter(|c| c.report().and_then(|r| r.convergence).is_some())
            .collect());
    }
    for c in selection {
        if c.report().and_then(|r| r.convergence).is_none() {
            return Err(HarnessError::Usage(format!(
                "case {} declares no convergence sweep; the cases that do are: {}",
                c.id(),
                registry
                    .iter()
                    .filter(|c| c.report().and_then(|r| r.convergence).is_some())
                    .map(|c| c.id())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    Ok(selection.to_vec())
}

/// Runs the study for `cases` (each must declare a sweep) at `opts.profile`, with
/// `opts.layers` applied to every run, and rewrites `OUT/convergence/`. Every parameter is
/// resolved before anything runs.
pub fn run(
    cases: &[&dyn Case],
    registry: &[&dyn Case],
    opts: &Options,
) -> Result<Outcome, HarnessError> {
    let mut plan = Vec::new();
    for case in cases {
        let spec = *case
            .report()
            .ok_or_else(|| HarnessError::Usage(format!("case {} has no report spec", case.id())))?;
        let sweep = spec.convergence.ok_or_else(|| {
            HarnessError::Usage(format!("case {} declares no convergence sweep", case.id()))
        })?;
        Reference::open(&opts.reference_root, case.id())?;
        match sweep {
            Sweep::Param { key, .. } => {
                let values = sweep.values(opts.profile);
                if values.is_empty() {
                    return Err(HarnessError::Usage(format!(
                        "case {} has no convergence values at the {} profile",
                        case.id(),
                        opts.profile.name()
                    )));
                }
                let unit = case
                    .specs()
                    .iter()
                    .find(|s| s.key == key)
                    .map_or("-", |s| s.unit)
                    .to_string();
                for &value in values {
                    let mut layers = opts.layers.clone();
                    let mut m = Map::new();
                    m.insert(key.to_string(), serde_json::json!(value));
                    layers.push(m);
                    plan.push(Planned {
                        case: *case,
                        spec,
                        params: case.resolve(opts.profile, &layers)?,
                        resolution: Resolution::Param {
                            key: key.to_string(),
                            unit: unit.clone(),
                            value,
                        },
                        label: format!("{key}={}", round_sig(value, 3)),
                    });
                }
            }
            Sweep::Variants { key } => plan.push(Planned {
                case: *case,
                spec,
                params: case.resolve(opts.profile, &opts.layers)?,
                resolution: Resolution::Variants {
                    key: key.to_string(),
                },
                label: format!("{key} variants"),
            }),
        }
    }
    let work = WorkDir::new(&opts.out)?;
    let run_opts = Options {
        out: work.0.clone(),
        vtk: None,
        checkpoint_every: None,
        ..opts.clone()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .context("building the thread pool")?;
    let mut new_points = Vec::new();
    let mut outcome = Outcome::default();
    for p in &plan {
        let reference = Reference::open(&opts.reference_root, p.case.id())?;
        let label = format!("{} {}", p.case.id(), p.label);
        let result =
            pool.install(|| run::run_one(p.case, &p.params, reference, &run_opts, &label, None))?;
        match &result.error {
            Some(e) => {
                eprintln!("FAILED  convergence {label}: {e}");
                outcome.failures.push(format!("{label}: {e}"));
            }
            None => {
                let pts = points(
                    p.case.id(),
                    opts.profile,
                    &p.spec,
                    &p.resolution,
                    &result.rows,
                );
                println!(
                    "ok      convergence {label} ({:.1} s, {} points)",
                    result.wall_time.as_secs_f64(),
                    pts.len()
                );
                new_points.extend(pts);
            }
        }
    }
    outcome.points = new_points.len();
    write(&opts.out, registry, cases, new_points)?;
    Ok(outcome)
}

/// Merges `new` (the points of `cases`) with the other cases' rows of the existing
/// `convergence.csv` and rewrites the directory (CSV files and plots) through a staging
/// directory.
pub fn write(
    out: &Path,
    registry: &[&dyn Case],
    cases: &[&dyn Case],
    new: Vec<Point>,
) -> anyhow::Result<()> {
    let dir = out.join("convergence");
    let csv_path = dir.join("convergence.csv");
    let mut all: Vec<Point> = if csv_path.exists() {
        read_points(&csv_path)?
            .into_iter()
            .filter(|p| !cases.iter().any(|c| c.id() == p.case))
            .collect()
    } else {
        Vec::new()
    };
    all.extend(new);
    let rank = |case: &str| {
        registry
            .iter()
            .position(|c| c.id() == case)
            .unwrap_or(usize::MAX)
    };
    all.sort_by_key(|p| rank(&p.case));
    let staging = Staging::new(out, "convergence")?;
    write_rows(&staging.path().join("convergence.csv"), &all, &HEADER)?;
    write_rows(
        &staging.path().join("orders.csv"),
        &orders(&all),
        &["case", "line", "x_name", "points", "order"],
    )?;
    let mut ids: Vec<&str> = all.iter().map(|p| p.case.as_str()).collect();
    ids.dedup();
    for id in ids {
        plot_case(staging.path(), id, &all)?;
    }
    staging.commit()?;
    Ok(())
}

/// A scratch directory for the study's runs, removed when dropped.
#[derive(Debug)]
struct WorkDir(PathBuf);

impl WorkDir {
    fn new(out: &Path) -> anyhow::Result<Self> {
        let p = out.join(format!(".convergence-work-{}", std::process::id()));
        if p.exists() {
            std::fs::remove_dir_all(&p)?;
        }
        std::fs::create_dir_all(&p)?;
        Ok(Self(p))
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The report's "Speed against error" section, from `OUT/convergence/`.
pub fn report_section(out: &Path) -> anyhow::Result<String> {
    let dir = out.join("convergence");
    let csv_path = dir.join("convergence.csv");
    let mut s = String::new();
    if !csv_path.exists() {
        s.push_str(
            "Not run into this directory yet: `cargo run --release -p harness -- convergence`.\n\n",
        );
        return Ok(s);
    }
    let pts = read_points(&csv_path)?;
    s.push_str(
        "Each case that declares a convergence sweep, run at several resolutions: error against \
         cost (log axes, one line per scheme, each point labelled with its resolution) and error \
         against the resolution with the observed order (least-squares slope of log error \
         against log x). Numbers: [convergence.csv](convergence/convergence.csv), \
         [orders.csv](convergence/orders.csv).\n\n",
    );
    let mut ids: Vec<&str> = pts.iter().map(|p| p.case.as_str()).collect();
    ids.dedup();
    for id in ids {
        let cp: Vec<Point> = pts.iter().filter(|p| p.case == id).cloned().collect();
        let mut profiles: Vec<&str> = cp.iter().map(|p| p.profile.as_str()).collect();
        profiles.sort();
        profiles.dedup();
        let _ = writeln!(
            s,
            "### {id}\n\nError `{}` against cost `{}`, profile {}.\n",
            cp[0].error_metric,
            cp[0].cost_metric,
            profiles.join(", ")
        );
        s.push_str("| line | points | resolutions | error (finest) | cost (finest, s) | observed order |\n");
        s.push_str("| --- | ---: | --- | ---: | ---: | ---: |\n");
        for (_, line, lp) in lines(&cp) {
            let finest = lp[0];
            let order = observed_order(&lp.iter().map(|p| (p.x, p.error)).collect::<Vec<_>>());
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                line.replace('|', "\\|"),
                lp.len(),
                lp.iter()
                    .map(|p| p.label.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                num(finest.error),
                num(finest.cost_s),
                order
                    .map(|o| format!("{o:.2}"))
                    .unwrap_or_else(|| "-".into())
            );
        }
        s.push('\n');
        for (_, files) in plot_files(id, &cp) {
            for f in files {
                if dir.join(&f).exists() {
                    let _ = writeln!(s, "![{f}](convergence/{f})\n");
                }
            }
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::presets;

    #[test]
    fn orders_of_power_laws() {
        let p2: Vec<(f64, f64)> = [0.1, 0.05, 0.025]
            .iter()
            .map(|&x| (x, 3.0 * x * x))
            .collect();
        assert!((observed_order(&p2).unwrap() - 2.0).abs() < 1e-12);
        let p1: Vec<(f64, f64)> = [0.2, 0.1].iter().map(|&x| (x, 0.5 * x)).collect();
        assert!((observed_order(&p1).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(observed_order(&[(0.1, 1.0)]), None);
        assert_eq!(observed_order(&[(0.1, 1.0), (0.1, 2.0)]), None);
        // Non-positive errors (an exact scheme) are left out.
        assert_eq!(observed_order(&[(0.1, 0.0), (0.05, 0.0)]), None);
    }

    #[test]
    fn variant_sweeps_make_one_line_per_scheme_and_shape() {
        let mut rows = Vec::new();
        for scheme in ["kgc", "plain"] {
            for n in [10.0, 20.0, 40.0] {
                let v = format!("{scheme}/exact-ring/R_over_dx={n}");
                let e = if scheme == "kgc" {
                    1.0 / (n * n)
                } else {
                    1.0 / n
                };
                rows.push(MetricRow::info(&v, "curvature_error", e, "1"));
                rows.push(MetricRow::info(&v, "time_per_evaluation_s", n * 1e-4, "s"));
            }
        }
        let pts = points(
            "circle-curvature",
            Profile::Standard,
            &presets::CIRCLE_CURVATURE,
            &Resolution::Variants {
                key: "R_over_dx".into(),
            },
            &rows,
        );
        assert_eq!(pts.len(), 6);
        assert_eq!(pts[0].line, "kgc/exact-ring");
        assert_eq!(pts[0].label, "R_over_dx=10");
        assert!((pts[0].x - 0.1).abs() < 1e-15 && (pts[0].cost_s - 1e-3).abs() < 1e-15);
        let o = orders(&pts);
        assert_eq!(o.len(), 2);
        assert!((o[0].order.unwrap() - 2.0).abs() < 1e-9, "{o:?}");
        assert!((o[1].order.unwrap() - 1.0).abs() < 1e-9, "{o:?}");
    }

    #[test]
    fn param_sweeps_use_the_value_and_the_scheme() {
        let spec = presets::SQUARE_DROPLET;
        let rows = vec![
            MetricRow::info("ccsf", "pressure_error", 0.05, "1"),
            MetricRow::info("ccsf", "wall_time_s", 12.0, "s"),
            MetricRow::info("geometric", "pressure_error", 0.02, "1"),
            MetricRow::info("geometric", "max_density_error", 0.01, "1"),
        ];
        let pts = points(
            "square-droplet",
            Profile::Quick,
            &spec,
            &Resolution::Param {
                key: "dx".into(),
                unit: "m".into(),
                value: 2.5e-4,
            },
            &rows,
        );
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[0].label, "dx=0.00025");
        assert_eq!(
            (pts[0].x_name.as_str(), pts[0].x_unit.as_str()),
            ("dx", "m")
        );
        assert_eq!(pts[0].cost_s, 12.0);
        assert!(pts[1].cost_s.is_nan());
    }

    /// A square-droplet point of line (and variant) `line` at spacing `dx`.
    fn droplet_point(line: &str, dx: f64, error: f64, cost_s: f64) -> Point {
        Point {
            case: "square-droplet".into(),
            line: line.into(),
            variant: line.into(),
            profile: "quick".into(),
            label: format!("dx={dx}"),
            x_name: "dx".into(),
            x_unit: "m".into(),
            x: dx,
            error_metric: "pressure_error".into(),
            error_unit: "1".into(),
            error,
            cost_metric: "wall_time_s".into(),
            cost_s,
        }
    }

    #[test]
    fn csv_round_trip_and_plots() {
        let dir = tempfile::tempdir().unwrap();
        let mut pts = Vec::new();
        for (line, c) in [("kgc", 1.0), ("plain", 3.0)] {
            for dx in [0.004, 0.002, 0.001] {
                pts.push(droplet_point(line, dx, c * dx, 1e-6 / (dx * dx)));
            }
        }
        let path = dir.path().join("c.csv");
        write_rows(&path, &pts, &HEADER).unwrap();
        assert_eq!(read_points(&path).unwrap(), pts);
        let files = plot_case(dir.path(), "square-droplet", &pts).unwrap();
        for f in files {
            assert!(dir.path().join(f).exists());
        }
        let empty = dir.path().join("e.csv");
        write_rows::<Point>(&empty, &[], &HEADER).unwrap();
        assert!(read_points(&empty).unwrap().is_empty());
    }

    #[test]
    fn scheme_shape_lines_get_a_pair_of_plots_per_shape() {
        let dir = tempfile::tempdir().unwrap();
        let mut pts = Vec::new();
        for shape in ["lattice", "exact-ring"] {
            for (scheme, sign) in [("geometric", -1.0), ("ccsf", 1.0)] {
                for n in [10.0, 20.0, 40.0] {
                    pts.push(Point {
                        case: "circle-curvature".into(),
                        line: format!("{scheme}/{shape}"),
                        variant: format!("{scheme}/{shape}/R_over_dx={n}"),
                        profile: "quick".into(),
                        label: format!("R_over_dx={n}"),
                        x_name: "1/R_over_dx".into(),
                        x_unit: "1".into(),
                        x: 1.0 / n,
                        error_metric: "curvature_error".into(),
                        error_unit: "1".into(),
                        error: sign * 2.0 / (n * n),
                        cost_metric: "time_per_evaluation_s".into(),
                        cost_s: 1e-7 * n * n,
                    });
                }
            }
        }
        let files = plot_case(dir.path(), "circle-curvature", &pts).unwrap();
        assert_eq!(
            files,
            [
                "circle-curvature_error_vs_cost_lattice.png",
                "circle-curvature_error_vs_dx_lattice.png",
                "circle-curvature_error_vs_cost_exact-ring.png",
                "circle-curvature_error_vs_dx_exact-ring.png",
            ]
        );
        for f in &files {
            assert!(dir.path().join(f).exists(), "{f}");
        }
        // A signed error converges in magnitude: order 2 for either sign.
        for line in ["geometric/lattice", "ccsf/lattice"] {
            let lp: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.line == line)
                .map(|p| (p.x, p.error))
                .collect();
            assert!((observed_order(&lp).unwrap() - 2.0).abs() < 1e-12, "{line}");
        }
    }

    #[test]
    fn shifting_variants_get_their_own_pair_of_plots() {
        let dir = tempfile::tempdir().unwrap();
        let mut pts = Vec::new();
        for line in [
            "geometric",
            "geometric-shifting",
            "geometric-fit-shifting-half",
        ] {
            for dx in [0.001, 0.0005] {
                pts.push(droplet_point(line, dx, dx, 1e-6 / dx));
            }
        }
        assert_eq!(group_of("geometric"), "");
        assert_eq!(group_of("geometric-fit-shifting-double"), "shifting");
        assert_eq!(group_of("geometric/lattice"), "lattice");
        let files = plot_case(dir.path(), "square-droplet", &pts).unwrap();
        assert_eq!(
            files,
            [
                "square-droplet_error_vs_cost.png",
                "square-droplet_error_vs_dx.png",
                "square-droplet_error_vs_cost_shifting.png",
                "square-droplet_error_vs_dx_shifting.png",
            ]
        );
    }
}
