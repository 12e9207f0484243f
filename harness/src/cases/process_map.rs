//! `lpbf-process-map`: the melt depth of the `lpbf-316l` track over a grid of laser power and
//! scanning speed, beyond the paper (which runs 50-200 W at 2 m/s only). Each grid point is a
//! track of [`lpbf::run_track`] with the paper's schemes on the powder bed at a coarse spacing;
//! the points are independent and run in parallel across the threads (each result is
//! independent of the thread count, so the map is too).
//!
//! Beside the measured depth, each point carries the normalised enthalpy of King et al.
//! (2014), Delta H / h_s = A P / (pi h_s sqrt(D v r_b^3)), with D the solid's diffusivity and
//! h_s = rho c_p T_m the enthalpy at melting as King et al. write it (c_p of the solid, T_m in
//! kelvin); the conduction mode gives way to keyhole mode near Delta H / h_s = 30. Since
//! Delta H / h_s is proportional to P / sqrt(v), the transition is a curve P = C sqrt(v) on the
//! map and a vertical line on the chart of depth against P / sqrt(v).
//!
//! For a cluster: `jobs.txt` lists one `harness run` per grid point (one power, one speed, its
//! own output directory); `--set merge=DIR` then reads the `metrics.csv` of every job under DIR
//! instead of running, and draws the same map from them.

use rayon::prelude::*;
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext};
use crate::case_params;
use crate::cases::lpbf::{self, LpbfParams, LpbfVariant, Track};
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{HeatMap, Legend, LineChart, Mark, Series};

case_params! {
    /// Parameters of the process map (the scene and the model of lpbf-316l, coarse).
    pub struct ProcessMapParams {
        /// Laser powers P of the grid.
        powers: Vec<f64> = vec![50.0, 100.0, 200.0, 300.0], "W", Allowed::closed(1.0, 2000.0);
        /// Scanning speeds v of the grid.
        speeds: Vec<f64> = vec![0.5, 1.0, 2.0, 3.0], "m/s", Allowed::closed(0.05, 20.0);
        /// Particle spacing (coarse: the grain's radius spans 3.4 spacings).
        dx: f64 = 4.0e-6, "m", Allowed::closed(0.25e-6, 10.0e-6);
        /// Length of the beam's travel.
        track_length: f64 = 150.0e-6, "m", Allowed::positive();
        /// Substrate beyond the beam's start and end.
        margin: f64 = 50.0e-6, "m", Allowed::positive();
        /// Depth of the substrate (deeper than the track's: slow, powerful beams melt deep).
        depth: f64 = 200.0e-6, "m", Allowed::positive();
        /// The material.
        material: String = "316l".to_string(), "-", Allowed::Material { constant: false };
        /// Whether the powder layer lies on the substrate.
        powder: bool = true, "-", Allowed::Any;
        /// Seed of the powder's gaps.
        seed: u64 = 2014, "-", Allowed::non_negative();
        /// Artificial speed of sound c0 (lpbf-316l's at its quick profile, of the same spacing: the density error below 3 %).
        c0: f64 = 150.0, "m/s", Allowed::positive();
        /// The time after the beam switches off that each run goes on (the melt depth of the steady part is set by then).
        cooling_time: f64 = 10.0e-6, "s", Allowed::positive();
        /// The King et al. (2014) threshold of Delta H / h_s for keyhole mode.
        keyhole_threshold: f64 = 30.0, "1", Allowed::positive();
        /// A directory of job outputs to merge instead of running (empty: run the grid).
        merge: String = String::new(), "-", Allowed::Any;
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({
            "powers": [100.0, 200.0], "speeds": [2.0, 3.0], "track_length": 100.0e-6,
            "margin": 40.0e-6, "depth": 80.0e-6, "cooling_time": 5.0e-6
        }),
        Profile::Standard => json!({}),
        Profile::Full => json!({
            "powers": [50.0, 100.0, 150.0, 200.0, 250.0, 300.0],
            "speeds": [0.5, 1.0, 1.5, 2.0, 2.5, 3.0], "dx": 2.0e-6, "track_length": 200.0e-6
        }),
    }
}

/// The case.
pub fn case() -> CaseDef<ProcessMapParams> {
    CaseDef {
        id: "lpbf-process-map",
        description: "the lpbf-316l track over a grid of power and speed: melt depth, normalised enthalpy and the conduction-to-keyhole transition",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The track's parameters at one grid point.
fn track_params(p: &ProcessMapParams, speed: f64) -> LpbfParams {
    LpbfParams {
        dx: p.dx,
        track_length: p.track_length,
        margin: p.margin,
        depth: p.depth,
        material: p.material.clone(),
        seed: p.seed,
        c0: p.c0,
        speed,
        cooling_time: p.cooling_time,
        ..LpbfParams::default()
    }
}

fn scene_particles(p: &ProcessMapParams) -> f64 {
    lpbf::scene_particles(&track_params(p, 1.0))
}

/// The variant name of a grid point: `200W-2ms`.
fn point_name(power: f64, speed: f64) -> String {
    format!("{power}W-{speed}ms")
}

/// King et al. (2014): Delta H / h_s = A P / (pi h_s sqrt(D v r_b^3)).
fn normalised_enthalpy(t: &LpbfParams, mat: &meltsph::material::Material, power: f64) -> f64 {
    let rho = mat.reference_density(t.t0);
    let cp = mat.heat_capacity.at(t.t0);
    let d = mat.conductivity.at(t.t0) / (rho * cp);
    let hs = rho * cp * mat.melting_temperature;
    t.absorptivity * power
        / (std::f64::consts::PI * hs * (d * t.speed * t.beam_radius.powi(3)).sqrt())
}

/// One grid point's result: what the map draws.
struct Point {
    power: f64,
    speed: f64,
    melt_depth: f64,
    enthalpy: f64,
}

fn run(p: &ProcessMapParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mat = crate::material::load(&p.material).map_err(|e| CaseError::Other(e.into()))?;
    let variant = if p.powder {
        LpbfVariant::W200
    } else {
        LpbfVariant::Bare200
    };
    let mut out = CaseOutput::default();
    let grid: Vec<(f64, f64)> = p
        .powers
        .iter()
        .flat_map(|&w| p.speeds.iter().map(move |&v| (w, v)))
        .collect();
    let mut points = Vec::new();
    if p.merge.is_empty() {
        // Independent runs, in parallel; collected in grid order.
        let results: Vec<(f64, f64, Result<Track, CaseError>)> = grid
            .par_iter()
            .map(|&(w, v)| {
                let t = track_params(p, v);
                let name = point_name(w, v);
                (
                    w,
                    v,
                    lpbf::run_track(&t, &mat, &name, w, variant, None, None),
                )
            })
            .collect();
        for (w, v, r) in results {
            let Some(track) = out.keep_going(r)? else {
                continue;
            };
            let t = track_params(p, v);
            let enthalpy = normalised_enthalpy(&t, &mat, w);
            out.metrics.extend(lpbf::track_rows(&track));
            out.metrics.extend(point_rows(&track.name, w, v, enthalpy));
            out.runs.push(track.stats.clone());
            points.push(Point {
                power: w,
                speed: v,
                melt_depth: track.melt_depth,
                enthalpy,
            });
        }
        write_jobs(ctx, &grid)?;
    } else {
        for (w, v) in &grid {
            let name = point_name(*w, *v);
            let rows = merged_rows(&p.merge, &name)?;
            let depth = rows
                .iter()
                .find(|r| r.metric == "melt_depth_um")
                .map_or(f64::NAN, |r| r.value * 1e-6);
            let t = track_params(p, *v);
            let enthalpy = normalised_enthalpy(&t, &mat, *w);
            out.metrics.extend(rows);
            out.metrics.extend(point_rows(&name, *w, *v, enthalpy));
            points.push(Point {
                power: *w,
                speed: *v,
                melt_depth: depth,
                enthalpy,
            });
        }
    }
    out.metrics.push(MetricRow::info(
        "map",
        "map_order_violations",
        order_violations(&points) as f64,
        "1",
    ));
    plots(p, &mat, &points, ctx, &mut out)?;
    Ok(out)
}

/// Pairs of neighbouring grid points whose melt depths are out of order: at one speed the
/// depth must grow with the power, at one power it must fall with the speed, unless both are 0
/// (neither melts the substrate). Strictly: the depth is a mean over the columns of the steady
/// part, which moves continuously (not in steps of dx as one column's does).
fn order_violations(points: &[Point]) -> usize {
    let mut powers: Vec<f64> = points.iter().map(|q| q.power).collect();
    powers.sort_by(f64::total_cmp);
    powers.dedup();
    let mut speeds: Vec<f64> = points.iter().map(|q| q.speed).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let depth = |w: f64, v: f64| {
        points
            .iter()
            .find(|q| q.power == w && q.speed == v)
            .map(|q| q.melt_depth)
    };
    let out_of_order = |deeper: Option<f64>, shallower: Option<f64>| match (deeper, shallower) {
        (Some(a), Some(b)) => !(a > b || (a == 0.0 && b == 0.0)),
        _ => false,
    };
    let mut n = 0;
    for &v in &speeds {
        for w in powers.windows(2) {
            n += usize::from(out_of_order(depth(w[1], v), depth(w[0], v)));
        }
    }
    for &w in &powers {
        for v in speeds.windows(2) {
            n += usize::from(out_of_order(depth(w, v[0]), depth(w, v[1])));
        }
    }
    n
}

fn point_rows(name: &str, power: f64, speed: f64, enthalpy: f64) -> Vec<MetricRow> {
    vec![
        MetricRow::info(name, "normalised_enthalpy", enthalpy, "1"),
        MetricRow::info(
            name,
            "power_over_sqrt_speed",
            power / speed.sqrt(),
            "W/(m/s)^0.5",
        ),
    ]
}

/// The rows of the job `name` under `dir`: the rows of variant `name` in the `metrics.csv`
/// files below `dir` (the last one found, in sorted path order), without the verdicts of the
/// job's own run (the merge's gates judge them again) and without the map's own rows.
fn merged_rows(dir: &str, name: &str) -> Result<Vec<MetricRow>, CaseError> {
    let mut found = Vec::new();
    for entry in walk(std::path::Path::new(dir)) {
        if entry.file_name().and_then(|f| f.to_str()) != Some("metrics.csv") {
            continue;
        }
        let rows = crate::metrics::read_csv(&entry).map_err(CaseError::Other)?;
        let mine: Vec<MetricRow> = rows
            .into_iter()
            .filter(|r| {
                r.variant == name
                    && !["normalised_enthalpy", "power_over_sqrt_speed"]
                        .contains(&r.metric.as_str())
            })
            .map(|r| {
                let reference = r.reference;
                let mut m = MetricRow::info(r.variant, r.metric, r.value, r.unit);
                m.reference = reference;
                m
            })
            .collect();
        if !mine.is_empty() {
            found = mine;
        }
    }
    if !found.iter().any(|r| r.metric == "melt_depth_um") {
        return Err(CaseError::Other(anyhow::anyhow!(
            "merge: no melt_depth_um row of {name} in any metrics.csv under {dir} (the job of this grid point has not run, or failed)"
        )));
    }
    Ok(found)
}

/// Every file under `dir`, in sorted order.
fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let Ok(read) = std::fs::read_dir(dir) else {
        return out;
    };
    let mut entries: Vec<_> = read.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for e in entries {
        if e.is_dir() {
            out.extend(walk(&e));
        } else {
            out.push(e);
        }
    }
    out
}

/// `jobs.txt`: one `harness run` per grid point, for a cluster scheduler (one job per line),
/// then the merge.
fn write_jobs(ctx: &mut RunContext, grid: &[(f64, f64)]) -> Result<(), CaseError> {
    let mut text = String::from(
        "# One job per line (each writes its own directory under OUT/jobs; set OUT), then the merge.\n",
    );
    let profile = ctx.profile.name();
    for (w, v) in grid {
        text.push_str(&format!(
            "harness run lpbf-process-map --profile {profile} --set 'powers=[{w}]' --set 'speeds=[{v}]' --out \"$OUT/jobs/{}\"\n",
            point_name(*w, *v)
        ));
    }
    text.push_str(&format!(
        "# after every job: harness run lpbf-process-map --profile {profile} --set merge=\"$OUT/jobs\" --out \"$OUT\"\n"
    ));
    std::fs::write(ctx.out.join("jobs.txt"), text).map_err(|e| CaseError::Other(e.into()))?;
    Ok(())
}

fn plots(
    p: &ProcessMapParams,
    mat: &meltsph::material::Material,
    points: &[Point],
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<(), CaseError> {
    if points.is_empty() {
        return Ok(());
    }
    let um = 1.0e6;
    let mut speeds = p.speeds.clone();
    speeds.sort_by(f64::total_cmp);
    let mut powers = p.powers.clone();
    powers.sort_by(f64::total_cmp);
    let at = |w: f64, v: f64| points.iter().find(|q| q.power == w && q.speed == v);
    let values: Vec<Vec<f64>> = powers
        .iter()
        .map(|&w| {
            speeds
                .iter()
                .map(|&v| at(w, v).map_or(f64::NAN, |q| q.melt_depth * um))
                .collect()
        })
        .collect();
    let notes: Vec<Vec<String>> = powers
        .iter()
        .map(|&w| {
            speeds
                .iter()
                .map(|&v| at(w, v).map_or(String::new(), |q| format!("dH/hs {:.1}", q.enthalpy)))
                .collect()
        })
        .collect();
    // The transition: Delta H / h_s = threshold at P = threshold / (Delta H / h_s per W).
    let per_watt = |v: f64| normalised_enthalpy(&track_params(p, v), mat, 1.0);
    let v_lo = speeds[0];
    let v_hi = speeds[speeds.len() - 1];
    let curve: Vec<(f64, f64)> = (0..=50)
        .map(|k| {
            let v = v_lo * 0.5 + (v_hi * 1.5 - v_lo * 0.5) * k as f64 / 50.0;
            (v, p.keyhole_threshold / per_watt(v))
        })
        .collect();
    let p_transition_lo = p.keyhole_threshold / per_watt(v_lo);
    let map = HeatMap {
        title: format!(
            "Melt depth over P and v; keyhole (dH/hs = {}) from {:.0} W at {} m/s",
            p.keyhole_threshold, p_transition_lo, v_lo
        ),
        x_label: "scanning speed v (m/s)".into(),
        y_label: "laser power P (W)".into(),
        field_label: "depth (um)".into(),
        x: speeds.clone(),
        y: powers.clone(),
        values,
        notes,
        curves: vec![(
            format!(
                "King et al. (2014): dH/hs = {} (conduction to keyhole)",
                p.keyhole_threshold
            ),
            curve,
        )],
    };
    let file = "process_map.png".to_string();
    map.save(&ctx.out.join(&file))?;
    out.plots.push(file);

    let mut chart = LineChart::new(
        "Melt depth against P / sqrt(v), one line per speed",
        "P / sqrt(v) (W / (m/s)^0.5)",
        "melt depth below the substrate top (um)",
    );
    // Lower right: the depths rise to the upper left of the chart's width (the transition line
    // lies far right).
    chart.legend = Legend::LowerRight;
    for (k, &v) in speeds.iter().enumerate() {
        let pts: Vec<(f64, f64)> = powers
            .iter()
            .filter_map(|&w| at(w, v).map(|q| (w / v.sqrt(), q.melt_depth * um)))
            .collect();
        let colour = crate::plot::PALETTE[k % crate::plot::PALETTE.len()];
        chart.add(Series::new(format!("v = {v} m/s"), pts, Mark::LineDots).color(colour));
    }
    // Delta H / h_s = threshold is one value of P / sqrt(v).
    let x_transition = p.keyhole_threshold / (per_watt(1.0));
    let deepest = points
        .iter()
        .map(|q| q.melt_depth * um)
        .filter(|d| d.is_finite())
        .fold(1.0, f64::max);
    chart.add(
        Series::new(
            format!(
                "dH/hs = {} at P / sqrt(v) = {:.0} (King et al. 2014)",
                p.keyhole_threshold, x_transition
            ),
            vec![(x_transition, 0.0), (x_transition, 1.1 * deepest)],
            Mark::Dashed,
        )
        .color(plotters::style::RGBColor(200, 30, 30)),
    );
    chart.x_range = Some((
        0.0,
        1.05 * x_transition.max(
            points
                .iter()
                .map(|q| q.power / q.speed.sqrt())
                .fold(0.0, f64::max),
        ),
    ));
    chart.y_range = Some((0.0, 1.2 * deepest));
    let file = "melt_depth_vs_p_over_sqrt_v.png".to_string();
    chart.save(&ctx.out.join(&file))?;
    out.plots.push(file);
    Ok(())
}
