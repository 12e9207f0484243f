//! `circle-curvature`: every curvature scheme on particle circles of radius R, against the
//! analytic curvature 1/R. A static evaluation: no time stepping.
//!
//! Shapes (see `reference-data/circle-curvature/README.md`):
//! - `lattice`: the square-lattice disc of `meltsph::geometry::lattice_disc` (a staircase
//!   surface);
//! - `jittered`: the same disc, every coordinate moved by a uniform random amount in
//!   [-a, a] dx (a = `jitter`);
//! - `exact-ring`: concentric rings (`meltsph::geometry::ring_disc`): the surface particles
//!   sit exactly on the circle at spacing 2 pi R / round(2 pi R / dx) along the arc, and the
//!   inner rings fill the disc at about dx in both directions, so that the colour gradient
//!   and the Eq. (8) normals are those of a well-resolved liquid;
//! - `noisy-ring-A`: the exact ring with the outer-ring particles moved radially by a uniform
//!   random amount in [-A, A] dx (the interior unchanged).
//!
//! For each shape and resolution R/dx: pass 1 (moments, Eq. 8 normals), detection (timed
//! separately), then every scheme; the errors are over the detected surface particles. The
//! case also integrates the Eq. (25) delta across a flat lattice slab.

use meltsph::geometry::{lattice_block, lattice_disc, ring_disc};

use crate::random::SplitMix64;
use meltsph::kernel::{CubicSpline, SphKernel};
use meltsph::neighbours::{CellList, NeighbourList};
use meltsph::surface::curvature::{self, FitForm, SurfaceInputs};
use meltsph::surface::{
    Curvature, CurvatureOptions, CurvatureScheme, DetectionSettings, Moments, NORMAL_FLOOR_H,
    SurfaceClass, detection, moments,
};
use meltsph::{Kind, Particles, Vec2};
use serde::Deserialize;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, Series};

const SCHEME_NAMES: &[&str] = &[
    "plain",
    "kernel-correction",
    "kgc",
    "ccsf",
    "geometric",
    "geometric-fit",
];

case_params! {
    /// Parameters of the circle-curvature evaluation.
    pub struct CircleCurvatureParams {
        /// Radius R of the circles; the reference curvature is 1/R.
        radius: f64 = 1.0e-3, "m", Allowed::positive();
        /// Resolutions R/dx (for each, dx = R / (R/dx)).
        r_over_dx: Vec<f64> = vec![10.0, 20.0, 40.0, 80.0], "1", Allowed::closed(3.0, 1000.0);
        /// Smoothing length over particle spacing h/dx (the paper: 1.5); the kernel is the paper's cubic spline.
        h_over_dx: f64 = 1.5, "1", Allowed::closed(1.0, 3.0);
        /// Skin of the neighbour list as a fraction of the support 2h (the simulation's default).
        neighbour_skin: f64 = 0.1, "1", Allowed::closed(0.0, 1.0);
        /// Jitter amplitude of the `jittered` disc, in dx: each coordinate moves by a uniform random amount in [-a, a].
        jitter: f64 = 0.1, "1", Allowed::closed(0.0, 0.5);
        /// Radial noise amplitudes of the `noisy-ring` shapes, in dx (uniform in [-a, a]).
        noise: Vec<f64> = vec![0.01, 0.05, 0.1], "1", Allowed::closed(0.0, 0.5);
        /// Seed of the jitter and the noise.
        seed: u64 = 2025, "-", Allowed::non_negative();
        /// Timed repeats of each evaluation (the median is reported).
        repeats: u32 = 5, "1", Allowed::closed(1.0, 1000.0);
        /// The schemes evaluated.
        schemes: Vec<CurvatureScheme> = CurvatureScheme::ALL.to_vec(), "-", Allowed::OneOf(SCHEME_NAMES);
        /// `geometric`: radius of the surface neighbours, in h.
        geometric_radius_h: f64 = 2.0, "1", Allowed::open_closed(0.0, 2.0);
        /// `kernel-correction` and `kgc`: the cut-off epsilon of Eq. (16), in 1/h.
        normal_cutoff_h: f64 = 0.01, "1", Allowed::non_negative();
        /// `geometric-fit`: stencil radius, in h.
        fit_radius_h: f64 = 4.0, "1", Allowed::open_closed(0.0, 10.0);
        /// `geometric-fit`: the fitted curve.
        fit_form: FitForm = FitForm::Circle, "-", Allowed::OneOf(&["circle", "parabola"]);
        /// `geometric-fit`: whether the curve passes through the particle.
        fit_through_i: bool = false, "-", Allowed::Any;
        /// Flat slab of the delta integral: width, in dx.
        slab_width: f64 = 40.0, "1", Allowed::closed(8.0, 1000.0);
        /// Flat slab of the delta integral: depth, in dx.
        slab_depth: f64 = 12.0, "1", Allowed::closed(4.0, 1000.0);
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"r_over_dx": [10.0, 20.0], "repeats": 3}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"r_over_dx": [10.0, 20.0, 40.0, 80.0, 160.0]}),
    }
}

/// The case.
pub fn case() -> CaseDef<CircleCurvatureParams> {
    CaseDef {
        id: "circle-curvature",
        description: "every curvature scheme on lattice, jittered, exact and noisy particle circles against 1/R; delta integral across a flat surface",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The largest scene: the disc of the largest R/dx (dx = 1 in units of dx), or the slab.
fn scene_particles(p: &CircleCurvatureParams) -> f64 {
    let disc = p
        .r_over_dx
        .iter()
        .map(|&n| crate::size::disc(n, 1.0))
        .fold(0.0, f64::max);
    disc.max(p.slab_width.round() * p.slab_depth.round())
}

/// The analytic references (`analytic.json`).
#[derive(Debug, Deserialize)]
struct Analytic {
    /// The relative curvature error of an exact scheme.
    relative_curvature_error: f64,
    /// The integral of a surface delta across the interface.
    delta_integral: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    Lattice,
    Jittered,
    ExactRing,
    NoisyRing(f64),
}

impl Shape {
    fn name(self) -> String {
        match self {
            Self::Lattice => "lattice".into(),
            Self::Jittered => "jittered".into(),
            Self::ExactRing => "exact-ring".into(),
            Self::NoisyRing(a) => format!("noisy-ring-{a}"),
        }
    }
}

/// The particle positions of a shape of radius `r` at spacing `dx`.
fn build(shape: Shape, r: f64, dx: f64, jitter: f64, rng: &mut SplitMix64) -> Vec<Vec2> {
    match shape {
        Shape::Lattice => lattice_disc(Vec2::zeros(), r, dx),
        Shape::Jittered => lattice_disc(Vec2::zeros(), r, dx)
            .into_iter()
            .map(|x| x + Vec2::new(rng.symmetric(), rng.symmetric()) * (jitter * dx))
            .collect(),
        Shape::ExactRing => ring_disc(Vec2::zeros(), r, dx),
        Shape::NoisyRing(a) => {
            let mut pts = ring_disc(Vec2::zeros(), r, dx);
            let n0 = outer_ring_count(r, dx);
            for x in &mut pts[..n0] {
                *x *= 1.0 + rng.symmetric() * a * dx / r;
            }
            pts
        }
    }
}

fn outer_ring_count(r: f64, dx: f64) -> usize {
    ((2.0 * std::f64::consts::PI * r / dx).round() as usize).max(1)
}

/// Particles of volume dx^2 (rho = 1000 kg/m^3, m = rho dx^2).
fn particles(points: &[Vec2], dx: f64) -> Particles {
    let mut p = Particles::new();
    for x in points {
        p.push(Kind::Fluid, *x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
    }
    p
}

fn median(mut v: Vec<Duration>) -> f64 {
    v.sort();
    v[v.len() / 2].as_secs_f64()
}

/// Relative errors below this are round-off: written as 0, and no observed order is computed
/// from them.
const ROUND_OFF: f64 = 1e-12;

/// One scheme on one shape at one resolution.
#[derive(Clone, Debug)]
struct Evaluation {
    scheme: CurvatureScheme,
    shape: String,
    r_over_dx: f64,
    error: f64,
    scatter: f64,
    time: f64,
}

fn run(p: &CircleCurvatureParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let analytic: Analytic = ctx.reference.json("analytic.json")?;
    let options = CurvatureOptions {
        geometric_radius_h: p.geometric_radius_h,
        normal_cutoff_h: p.normal_cutoff_h,
        fit_radius_h: p.fit_radius_h,
        fit_form: p.fit_form,
        fit_through_i: p.fit_through_i,
        ..Default::default()
    };
    let mut shapes = vec![Shape::Lattice, Shape::Jittered, Shape::ExactRing];
    shapes.extend(p.noise.iter().map(|&a| Shape::NoisyRing(a)));
    let mut metrics = Vec::new();
    let mut runs = Vec::new();
    let mut evals: Vec<Evaluation> = Vec::new();
    let r = p.radius;
    let mut m: Vec<Moments> = Vec::new();
    let mut normal = Vec::new();
    let mut class = Vec::new();
    let mut out: Vec<Curvature> = Vec::new();
    let mut list = NeighbourList::default();
    let mut cells = CellList::new();
    ctx.progress
        .start("circles", (shapes.len() * p.r_over_dx.len()) as f64);
    let mut done = 0.0;
    for (s_idx, &shape) in shapes.iter().enumerate() {
        let shape_name = shape.name();
        for (k, &n) in p.r_over_dx.iter().enumerate() {
            let dx = r / n;
            let mut rng = SplitMix64(p.seed ^ ((s_idx as u64) << 32) ^ ((k as u64) << 16));
            let pts = build(shape, r, dx, p.jitter, &mut rng);
            let sp = particles(&pts, dx);
            let t_config = Instant::now();
            let kernel = CubicSpline::new(p.h_over_dx * dx);
            cells.build(
                &sp.pos,
                kernel.support() * (1.0 + p.neighbour_skin),
                &mut list,
            );
            let mut t_moments = Vec::new();
            let mut t_detect = Vec::new();
            for _ in 0..p.repeats {
                let t0 = Instant::now();
                moments::moments(&kernel, &sp, &list, &mut m);
                curvature::unit_normals(&m, NORMAL_FLOOR_H / kernel.h(), &mut normal);
                t_moments.push(t0.elapsed());
                let t0 = Instant::now();
                detection::detect(
                    &kernel,
                    &sp,
                    &list,
                    &m,
                    &DetectionSettings::default(),
                    &mut class,
                );
                t_detect.push(t0.elapsed());
            }
            let surface: Vec<usize> = (0..sp.len())
                .filter(|&i| class[i] == SurfaceClass::Surface)
                .collect();
            let base = format!("{shape_name}/R_over_dx={n}");
            metrics.push(MetricRow::info(
                &base,
                "surface_particles",
                surface.len() as f64,
                "1",
            ));
            let mean_radius = surface.iter().map(|&i| sp.pos[i].norm()).sum::<f64>()
                / surface.len().max(1) as f64;
            metrics.push(MetricRow::info(
                &base,
                "surface_mean_radius_over_R",
                mean_radius / r,
                "1",
            ));
            if matches!(shape, Shape::ExactRing | Shape::NoisyRing(_)) {
                let n0 = outer_ring_count(r, dx);
                let off = surface.iter().filter(|&&i| i >= n0).count();
                let missed = n0 - surface.iter().filter(|&&i| i < n0).count();
                metrics.push(MetricRow::info(&base, "surface_off_ring", off as f64, "1"));
                metrics.push(MetricRow::info(&base, "ring_missed", missed as f64, "1"));
            }
            // The Eq. (25) delta integrated over the disc, per unit perimeter: 1 for a delta
            // that integrates to one across the interface.
            let perimeter = 2.0 * std::f64::consts::PI * r;
            let delta_sum = |ids: &mut dyn Iterator<Item = usize>| {
                ids.map(|i| m[i].delta() * sp.mass[i] / sp.rho[i])
                    .sum::<f64>()
                    / perimeter
            };
            metrics.push(
                MetricRow::info(
                    &base,
                    "delta_integral_all_particles",
                    delta_sum(&mut (0..sp.len())),
                    "1",
                )
                .with_reference(analytic.delta_integral),
            );
            metrics.push(
                MetricRow::info(
                    &base,
                    "delta_integral_surface_particles",
                    delta_sum(&mut surface.iter().copied()),
                    "1",
                )
                .with_reference(analytic.delta_integral),
            );
            metrics.push(MetricRow::info(
                &base,
                "moments_time_s",
                median(t_moments),
                "s",
            ));
            metrics.push(MetricRow::info(
                &base,
                "detection_time_s",
                median(t_detect),
                "s",
            ));
            let input = SurfaceInputs {
                particles: &sp,
                neighbours: &list,
                moments: &m,
                class: &class,
                normal: &normal,
            };
            for &scheme in &p.schemes {
                curvature::curvature(&kernel, scheme, &options, &input, &mut out);
                let mut times = Vec::new();
                for _ in 0..p.repeats {
                    let t0 = Instant::now();
                    curvature::curvature(&kernel, scheme, &options, &input, &mut out);
                    times.push(t0.elapsed());
                }
                let rel: Vec<f64> = surface.iter().map(|&i| out[i].kappa * r - 1.0).collect();
                let count = rel.len().max(1) as f64;
                // Round-off (an exact scheme on the exact ring) is written as 0: its digits
                // depend on the platform's sin and cos, not on the scheme.
                let round = |x: f64| if x.abs() < ROUND_OFF { 0.0 } else { x };
                let error = round(rel.iter().sum::<f64>() / count);
                let scatter = round(rel.iter().map(|e| e.abs()).sum::<f64>() / count);
                let time = median(times);
                let variant = format!("{}/{base}", scheme.name());
                metrics.push(
                    MetricRow::info(&variant, "curvature_error", error, "1")
                        .with_reference(analytic.relative_curvature_error),
                );
                metrics.push(MetricRow::info(&variant, "curvature_scatter", scatter, "1"));
                // The inward radial force of Eq. (26) summed over every particle, over the
                // Laplace value sigma / R times the perimeter (sigma cancels): the pressure
                // jump the scheme would hold up, relative to the exact one.
                let force: f64 = (0..sp.len())
                    .map(|i| {
                        let inward = -sp.pos[i] / sp.pos[i].norm().max(1e-300);
                        out[i].kappa * m[i].delta() * out[i].normal.dot(&inward) * sp.mass[i]
                            / sp.rho[i]
                    })
                    .sum();
                metrics.push(
                    MetricRow::info(
                        &variant,
                        "force_integral_ratio",
                        force * r / (2.0 * std::f64::consts::PI * r),
                        "1",
                    )
                    .with_reference(analytic.delta_integral),
                );
                metrics.push(MetricRow::info(
                    &variant,
                    "time_per_evaluation_s",
                    time,
                    "s",
                ));
                if k > 0 {
                    let prev = evals
                        .iter()
                        .find(|e| {
                            e.scheme == scheme
                                && e.shape == shape_name
                                && e.r_over_dx == p.r_over_dx[k - 1]
                        })
                        .expect("the previous resolution ran");
                    let order = (prev.error.abs() / error.abs()).ln() / (n / prev.r_over_dx).ln();
                    // Not where an error is at round-off (an exact scheme on the exact ring).
                    if order.is_finite() && prev.error != 0.0 && error != 0.0 {
                        metrics.push(MetricRow::info(&variant, "observed_order", order, "1"));
                    }
                }
                evals.push(Evaluation {
                    scheme,
                    shape: shape_name.clone(),
                    r_over_dx: n,
                    error,
                    scatter,
                    time,
                });
            }
            let find = |s: CurvatureScheme| {
                evals
                    .iter()
                    .find(|e| e.scheme == s && e.shape == shape_name && e.r_over_dx == n)
            };
            if let (Some(fit), Some(geo)) = (
                find(CurvatureScheme::GeometricFit),
                find(CurvatureScheme::Geometric),
            ) {
                metrics.push(MetricRow::info(
                    &base,
                    "scatter_ratio_fit_over_geometric",
                    fit.scatter / geo.scatter,
                    "1",
                ));
            }
            // A static evaluation: no steps; the wall time covers the analysis and every
            // scheme's repeats on this configuration.
            runs.push(RunStats {
                variant: base,
                particles: sp.len(),
                steps: 0,
                wall_time: t_config.elapsed(),
            });
            done += 1.0;
            ctx.progress.update(done, 0);
        }
    }
    metrics.extend(flat_slab(p, &analytic));
    let plots = plots(p, &shapes, &evals, ctx)?;
    Ok(CaseOutput {
        metrics,
        timeseries: TimeSeries::new(&[]),
        runs,
        plots,
        ..Default::default()
    })
}

/// The Eq. (25) delta summed across the top face of a flat lattice slab (free on every side):
/// sum of delta_f dx over the particles of the upper half of the middle column (the analytic
/// integral of a delta across the interface is 1), for the whole half-column, the top
/// (surface) layer alone and the second layer.
fn flat_slab(p: &CircleCurvatureParams, analytic: &Analytic) -> Vec<MetricRow> {
    let dx = 1.0;
    let (w, d) = (p.slab_width.round(), p.slab_depth.round());
    let pts = lattice_block(Vec2::zeros(), Vec2::new(w * dx, d * dx), dx);
    let sp = particles(&pts, dx);
    let kernel = CubicSpline::new(p.h_over_dx * dx);
    let mut list = NeighbourList::default();
    CellList::new().build(
        &sp.pos,
        kernel.support() * (1.0 + p.neighbour_skin),
        &mut list,
    );
    let mut m = Vec::new();
    moments::moments(&kernel, &sp, &list, &mut m);
    let xc = ((w / 2.0).floor() + 0.5) * dx;
    // The upper half of the middle column: the slab's lower face is a free surface too, more
    // than a kernel support away.
    let column: Vec<usize> = (0..sp.len())
        .filter(|&i| (sp.pos[i].x - xc).abs() < 0.25 * dx && sp.pos[i].y > 0.5 * d * dx)
        .collect();
    let layer = |k: f64| {
        column
            .iter()
            .filter(|&&i| (sp.pos[i].y - (d - k + 0.5) * dx).abs() < 0.25 * dx)
            .map(|&i| m[i].delta() * dx)
            .sum::<f64>()
    };
    let all: f64 = column.iter().map(|&i| m[i].delta() * dx).sum();
    vec![
        MetricRow::info("flat-slab", "delta_integral_all_layers", all, "1")
            .with_reference(analytic.delta_integral),
        MetricRow::info("flat-slab", "delta_integral_surface_layer", layer(1.0), "1")
            .with_reference(analytic.delta_integral),
        MetricRow::info("flat-slab", "delta_integral_second_layer", layer(2.0), "1"),
    ]
}

/// The legend corner with the fewest data points near it (log-log axes).
fn emptiest_corner(chart: &LineChart) -> Legend {
    let pts: Vec<(f64, f64)> = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .map(|p| (p.0.log10(), p.1.log10()))
        .collect();
    let range = |f: fn(&(f64, f64)) -> f64| {
        pts.iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let ((x0, x1), (y0, y1)) = (range(|p| p.0), range(|p| p.1));
    let near = |left: bool, low: bool| {
        pts.iter()
            .filter(|p| {
                let fx = (p.0 - x0) / (x1 - x0).max(1e-12);
                let fy = (p.1 - y0) / (y1 - y0).max(1e-12);
                (if left { fx < 0.4 } else { fx > 0.6 })
                    && (if low { fy < 0.45 } else { fy > 0.55 })
            })
            .count()
    };
    [
        (Legend::LowerLeft, near(true, true)),
        (Legend::UpperRight, near(false, false)),
        (Legend::LowerRight, near(false, true)),
        (Legend::UpperLeft, near(true, false)),
    ]
    .into_iter()
    .min_by_key(|c| c.1)
    .map_or(Legend::LowerLeft, |c| c.0)
}

/// Puts the legend where it hides the fewest points; with points at [`LOG_FLOOR`], leaves
/// the lowest decades empty for it, under the floored line.
fn place_legend(chart: &mut LineChart) {
    chart.legend = emptiest_corner(chart);
    let floored = chart
        .series
        .iter()
        .any(|s| s.points.iter().any(|p| p.1 <= LOG_FLOOR));
    if floored {
        let top = chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .fold(LOG_FLOOR, f64::max);
        chart.y_range = Some((LOG_FLOOR * 1e-5, top * 3.0));
        chart.legend = Legend::LowerLeft;
    }
}

/// Values below this (an exact scheme's round-off, written as 0) are drawn at it on the log
/// axes.
const LOG_FLOOR: f64 = 1e-6;

fn plots(
    p: &CircleCurvatureParams,
    shapes: &[Shape],
    evals: &[Evaluation],
    ctx: &RunContext,
) -> anyhow::Result<Vec<String>> {
    let mut files = Vec::new();
    let resolutions = p
        .r_over_dx
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let series = |shape: &str, s: CurvatureScheme, pick: &dyn Fn(&Evaluation) -> (f64, f64)| {
        evals
            .iter()
            .filter(|e| e.scheme == s && e.shape == shape)
            .map(pick)
            .map(|(x, y)| (x, y.max(LOG_FLOOR)))
            .collect::<Vec<_>>()
    };
    for shape in shapes {
        let name = shape.name();
        for (what, file, label) in [
            (
                "error",
                format!("error_{name}.png"),
                "|mean signed relative error| |kappa R - 1| (1)",
            ),
            (
                "scatter",
                format!("scatter_{name}.png"),
                "mean absolute relative error (1)",
            ),
        ] {
            let mut chart = LineChart::new(
                format!("Curvature {what}, {name} (values < {LOG_FLOOR:e} drawn at it)"),
                format!("R / dx (1): {resolutions}"),
                label,
            );
            chart.x_log = true;
            chart.y_log = true;
            for &s in &p.schemes {
                let pts = series(&name, s, &|e| {
                    (
                        e.r_over_dx,
                        if what == "error" {
                            e.error.abs()
                        } else {
                            e.scatter
                        },
                    )
                });
                chart.add(Series::new(s.name(), pts, Mark::LineDots));
            }
            place_legend(&mut chart);
            chart.save(&ctx.out.join(&file))?;
            files.push(file);
        }
    }
    for shape in [
        Shape::Lattice,
        Shape::ExactRing,
        Shape::NoisyRing(0.05),
        Shape::Jittered,
    ] {
        if !shapes.contains(&shape) {
            continue;
        }
        let name = shape.name();
        let file = format!("error_vs_time_{name}.png");
        let mut chart = LineChart::new(
            format!("Mean absolute error against cost, {name}, R/dx = {resolutions}"),
            "time per evaluation (s)",
            "mean absolute relative error (1)",
        );
        chart.x_log = true;
        chart.y_log = true;
        for &s in &p.schemes {
            let pts = series(&name, s, &|e| (e.time.max(1e-9), e.scatter));
            chart.add(Series::new(s.name(), pts, Mark::LineDots));
        }
        place_legend(&mut chart);
        chart.save(&ctx.out.join(&file))?;
        files.push(file);
    }
    Ok(files)
}
