//! `gradient-linear`, `gradient-gaussian`, `gradient-surface-gaussian`: the three tests of the
//! surface temperature gradient of Section 5.2 of the paper (Eqs. 61-63, Figs. 6-9).
//!
//! A rectangular block of particles fixed in space on a square lattice (Fig. 6), its free
//! surface at y = 0, carries a prescribed temperature; every estimator of
//! [`meltsph::surface::gradient`] is evaluated once on the same particles and its tangential
//! component (x, along the flat top) is compared with the exact derivative on the detected
//! surface particles of the top with 0 <= x <= 100 um:
//! - `gradient-linear`, Eq. (61): T = k_t x + B_t, k_t = -20 K / dx, B_t = 3000 K;
//! - `gradient-gaussian`, Eq. (62): T = A_t exp(-x^2 / r_t^2) + B*_t, A_t = 3000 K,
//!   B*_t = 300 K, r_t = 50 um;
//! - `gradient-surface-gaussian`, Eq. (63): the Gaussian of Eq. (62) on the surface particles
//!   (our detection: Eq. 20 and the Marrone scan) and B*_t everywhere else; the Gaussian
//!   field is evaluated too, for the change between the two.

use meltsph::kernel::{CubicSpline, SphKernel};
use meltsph::neighbours::{CellList, NeighbourList};
use meltsph::surface::gradient::surface_gradient;
use meltsph::surface::{
    DetectionSettings, GradientOptions, GradientScheme, SurfaceClass, SurfaceState,
};
use meltsph::{Kind, Particles, Vec2};
use plotters::style::RGBColor;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series, color_for};

/// The scheme names (the `schemes` parameter's allowed values).
pub const SCHEME_NAMES: [&str; 6] = [
    "none",
    "kernel-correction",
    "modified-kernel-correction",
    "kgc",
    "interpolation",
    "interpolation-fit",
];

case_params! {
    /// Parameters of the linear-temperature test (Eq. 61).
    pub struct LinearParams {
        /// Particle spacing (the paper does not give it; 1 um puts 100 particles on the output range).
        dx: f64 = 1.0e-6, "m", Allowed::open_closed(0.0, 1.0e-4);
        /// Unused: the particles are fixed and the field is evaluated once (kept for the harness contract).
        end_time: f64 = 0.0, "s", Allowed::non_negative();
        /// Slope of Eq. (61) times dx: k_t = k_t_dx / dx (the paper: -20 K).
        k_t_dx: f64 = -20.0, "K", Allowed::Any;
        /// Offset B_t of Eq. (61).
        b_t: f64 = 3000.0, "K", Allowed::Any;
        /// Left end of the block.
        x_min: f64 = -50.0e-6, "m", Allowed::Any;
        /// Right end of the block.
        x_max: f64 = 150.0e-6, "m", Allowed::Any;
        /// Depth of the block below its free surface y = 0.
        depth: f64 = 20.0e-6, "m", Allowed::positive();
        /// Start of the output range on the surface (the paper: 0).
        x_out_min: f64 = 0.0, "m", Allowed::Any;
        /// End of the output range on the surface (the paper: 100 um).
        x_out_max: f64 = 100.0e-6, "m", Allowed::Any;
        /// Smoothing length over particle spacing (the paper: 1.5, cubic spline).
        h_over_dx: f64 = 1.5, "1", Allowed::closed(1.0, 2.0);
        /// Timed evaluations of each estimator (the mean is reported).
        repeats: u32 = 20, "1", Allowed::at_least(1.0);
        /// The estimators compared.
        schemes: Vec<GradientScheme> = GradientScheme::ALL.to_vec(), "-", Allowed::OneOf(&SCHEME_NAMES);
    }
}

case_params! {
    /// Parameters of the Gaussian tests (Eqs. 62 and 63).
    pub struct GaussianParams {
        /// Particle spacing (the paper does not give it; 1 um resolves r_t by 50 spacings).
        dx: f64 = 1.0e-6, "m", Allowed::open_closed(0.0, 1.0e-4);
        /// Unused: the particles are fixed and the field is evaluated once (kept for the harness contract).
        end_time: f64 = 0.0, "s", Allowed::non_negative();
        /// Amplitude A_t of Eq. (62).
        a_t: f64 = 3000.0, "K", Allowed::Any;
        /// Background B*_t of Eqs. (62)-(63).
        b_star: f64 = 300.0, "K", Allowed::Any;
        /// Radius r_t of Eq. (62).
        r_t: f64 = 50.0e-6, "m", Allowed::positive();
        /// Left end of the block.
        x_min: f64 = -50.0e-6, "m", Allowed::Any;
        /// Right end of the block.
        x_max: f64 = 150.0e-6, "m", Allowed::Any;
        /// Depth of the block below its free surface y = 0.
        depth: f64 = 20.0e-6, "m", Allowed::positive();
        /// Start of the output range on the surface (the paper: 0).
        x_out_min: f64 = 0.0, "m", Allowed::Any;
        /// End of the output range on the surface (the paper: 100 um).
        x_out_max: f64 = 100.0e-6, "m", Allowed::Any;
        /// Smoothing length over particle spacing (the paper: 1.5, cubic spline).
        h_over_dx: f64 = 1.5, "1", Allowed::closed(1.0, 2.0);
        /// Timed evaluations of each estimator (the mean is reported).
        repeats: u32 = 20, "1", Allowed::at_least(1.0);
        /// The estimators compared.
        schemes: Vec<GradientScheme> = GradientScheme::ALL.to_vec(), "-", Allowed::OneOf(&SCHEME_NAMES);
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 2.0e-6, "repeats": 3}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx": 0.5e-6}),
    }
}

/// `gradient-linear`.
pub fn linear_case() -> CaseDef<LinearParams> {
    CaseDef {
        id: "gradient-linear",
        description: "surface temperature gradient, linear T (Eq. 61, Fig. 7): the six estimators on a fixed block",
        profile,
        run: run_linear,
        particles: |p| block_particles(p.dx, p.x_min, p.x_max, p.depth),
    }
}

/// `gradient-gaussian`.
pub fn gaussian_case() -> CaseDef<GaussianParams> {
    CaseDef {
        id: "gradient-gaussian",
        description: "surface temperature gradient, Gaussian T (Eq. 62, Fig. 8): the six estimators on a fixed block",
        profile,
        run: run_gaussian,
        particles: |p| block_particles(p.dx, p.x_min, p.x_max, p.depth),
    }
}

/// `gradient-surface-gaussian`.
pub fn surface_gaussian_case() -> CaseDef<GaussianParams> {
    CaseDef {
        id: "gradient-surface-gaussian",
        description: "surface temperature gradient, Gaussian T on the surface particles only (Eq. 63, Fig. 9)",
        profile,
        run: run_surface_gaussian,
        particles: |p| block_particles(p.dx, p.x_min, p.x_max, p.depth),
    }
}

/// The particles of [`block`]: the columns k dx from x_min to x_max, round(depth / dx) rows.
fn block_particles(dx: f64, x_min: f64, x_max: f64, depth: f64) -> f64 {
    let columns = ((x_max / dx).round() - (x_min / dx).round() + 1.0).max(0.0);
    columns * (depth / dx).round().max(1.0)
}

/// The temperature of one test.
#[derive(Clone, Copy, Debug)]
enum Field {
    Linear { k: f64, b: f64 },
    Gaussian { a: f64, b: f64, r: f64 },
}

impl Field {
    fn t(&self, x: f64) -> f64 {
        match *self {
            Self::Linear { k, b } => k * x + b,
            Self::Gaussian { a, b, r } => a * (-(x * x) / (r * r)).exp() + b,
        }
    }
    fn dt_dx(&self, x: f64) -> f64 {
        match *self {
            Self::Linear { k, .. } => k,
            Self::Gaussian { a, r, .. } => -2.0 * a * x / (r * r) * (-(x * x) / (r * r)).exp(),
        }
    }
}

/// What every test shares.
struct Setup {
    dx: f64,
    h_over_dx: f64,
    x_min: f64,
    x_max: f64,
    depth: f64,
    x_out: (f64, f64),
    repeats: u32,
    schemes: Vec<GradientScheme>,
}

/// The fixed block, its neighbours and surface analysis, and the scored particles.
struct Block {
    p: Particles,
    list: NeighbourList,
    state: SurfaceState,
    kernel: CubicSpline,
    /// Surface particles of the top with x in the output range, by increasing x.
    scored: Vec<usize>,
    analysis_time: Duration,
}

fn block(s: &Setup) -> Block {
    // Lattice points x = k dx (x = 0 is one), y = -m dx (the top row on y = 0).
    let k0 = (s.x_min / s.dx).round() as i64;
    let k1 = (s.x_max / s.dx).round() as i64;
    let rows = ((s.depth / s.dx).round() as i64).max(1);
    let rho = 1000.0;
    let mut p = Particles::new();
    for m in 0..rows {
        for k in k0..=k1 {
            let x = Vec2::new(k as f64 * s.dx, -(m as f64) * s.dx);
            p.push(Kind::Fluid, x, Vec2::zeros(), rho, rho * s.dx * s.dx);
        }
    }
    p.enable_temperature(0.0);
    let kernel = CubicSpline::new(s.h_over_dx * s.dx);
    let mut list = NeighbourList::default();
    CellList::new().build(&p.pos, kernel.support(), &mut list);
    let mut state = SurfaceState::default();
    let t0 = Instant::now();
    state.analyse(&kernel, &p, &list, Some(&DetectionSettings::default()));
    let analysis_time = t0.elapsed();
    let eps = 1e-9 * s.dx;
    let mut scored: Vec<usize> = (0..p.len())
        .filter(|&i| {
            let x = p.pos[i];
            state.class[i] == SurfaceClass::Surface
                && x.y > -0.5 * s.dx
                && x.x >= s.x_out.0 - eps
                && x.x <= s.x_out.1 + eps
        })
        .collect();
    scored.sort_by(|&a, &b| p.pos[a].x.total_cmp(&p.pos[b].x));
    Block {
        p,
        list,
        state,
        kernel,
        scored,
        analysis_time,
    }
}

/// One estimator on one temperature field: the gradient of every particle and the mean time.
fn evaluate(b: &Block, scheme: GradientScheme, t: &[f64], repeats: u32) -> (Vec<Vec2>, Duration) {
    let input = b.state.inputs(&b.p, &b.list);
    let opts = GradientOptions::default();
    let mut g = Vec::new();
    // One untimed evaluation sizes the buffer.
    surface_gradient(&b.kernel, scheme, &opts, &input, t, &mut g);
    let t0 = Instant::now();
    for _ in 0..repeats {
        surface_gradient(&b.kernel, scheme, &opts, &input, t, &mut g);
    }
    (g, t0.elapsed() / repeats)
}

/// sum(est exact) / sum(exact^2) and the relative L2 error over the scored particles.
fn scores(b: &Block, g: &[Vec2], field: &Field) -> (f64, f64) {
    let (mut se, mut ee, mut dd) = (0.0, 0.0, 0.0);
    for &i in &b.scored {
        let exact = field.dt_dx(b.p.pos[i].x);
        let est = g[i].x;
        se += est * exact;
        ee += exact * exact;
        dd += (est - exact).powi(2);
    }
    (se / ee, (dd / ee).sqrt())
}

/// Relative L2 change of the x component between two evaluations over the scored particles.
fn change(b: &Block, a: &[Vec2], c: &[Vec2]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for &i in &b.scored {
        num += (a[i].x - c[i].x).powi(2);
        den += c[i].x * c[i].x;
    }
    (num / den).sqrt()
}

fn run_linear(p: &LinearParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let setup = Setup {
        dx: p.dx,
        h_over_dx: p.h_over_dx,
        x_min: p.x_min,
        x_max: p.x_max,
        depth: p.depth,
        x_out: (p.x_out_min, p.x_out_max),
        repeats: p.repeats,
        schemes: p.schemes.clone(),
    };
    let field = Field::Linear {
        k: p.k_t_dx / p.dx,
        b: p.b_t,
    };
    run_test(&setup, field, false, "linear T = k_t x + B_t (Eq. 61)", ctx)
}

fn gaussian_setup(p: &GaussianParams) -> (Setup, Field) {
    (
        Setup {
            dx: p.dx,
            h_over_dx: p.h_over_dx,
            x_min: p.x_min,
            x_max: p.x_max,
            depth: p.depth,
            x_out: (p.x_out_min, p.x_out_max),
            repeats: p.repeats,
            schemes: p.schemes.clone(),
        },
        Field::Gaussian {
            a: p.a_t,
            b: p.b_star,
            r: p.r_t,
        },
    )
}

fn run_gaussian(p: &GaussianParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let (setup, field) = gaussian_setup(p);
    run_test(&setup, field, false, "Gaussian T (Eq. 62)", ctx)
}

fn run_surface_gaussian(p: &GaussianParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let (setup, field) = gaussian_setup(p);
    run_test(
        &setup,
        field,
        true,
        "Gaussian T on the surface only (Eq. 63)",
        ctx,
    )
}

fn run_test(
    s: &Setup,
    field: Field,
    surface_only: bool,
    title: &str,
    ctx: &mut RunContext,
) -> Result<CaseOutput, CaseError> {
    let b = block(s);
    if b.scored.is_empty() {
        return Err(anyhow::anyhow!(
            "no surface particle in the output range [{}, {}] m",
            s.x_out.0,
            s.x_out.1
        )
        .into());
    }
    let full: Vec<f64> = b.p.pos.iter().map(|x| field.t(x.x)).collect();
    // Eq. (63): the field on the detected surface particles, B*_t elsewhere.
    let background = match field {
        Field::Gaussian { b, .. } => b,
        Field::Linear { b, .. } => b,
    };
    let t: Vec<f64> = if surface_only {
        (0..b.p.len())
            .map(|i| {
                if b.state.class[i] == SurfaceClass::Surface {
                    full[i]
                } else {
                    background
                }
            })
            .collect()
    } else {
        full.clone()
    };
    let mut metrics = Vec::new();
    let mut runs = Vec::new();
    let mut ts = TimeSeries::new(&["ratio_1", "l2_error_1"]);
    let mut results = Vec::new();
    ctx.progress.start("estimators", s.schemes.len() as f64);
    for (k, &scheme) in s.schemes.iter().enumerate() {
        let name = scheme.name();
        let (g, dt) = evaluate(&b, scheme, &t, s.repeats);
        let (ratio, l2) = scores(&b, &g, &field);
        let mut ratio_row = MetricRow::info(name, "ratio", ratio, "1");
        // Test 3: the estimators that only read surface particles must keep their values;
        // the others are expected to fall below (an upper bound, no reference).
        if !surface_only || scheme.needs_detection() {
            ratio_row = ratio_row.with_reference(1.0);
        }
        metrics.push(ratio_row);
        metrics.push(MetricRow::info(name, "l2_error", l2, "1"));
        if surface_only {
            let (g_full, _) = evaluate(&b, scheme, &full, 1);
            metrics.push(MetricRow::info(
                name,
                "change_from_gaussian",
                change(&b, &g, &g_full),
                "1",
            ));
        }
        metrics.push(MetricRow::info(
            name,
            "time_per_evaluation_s",
            dt.as_secs_f64(),
            "s",
        ));
        ts.push(0.0, name, vec![ratio, l2]);
        runs.push(RunStats {
            variant: name.to_string(),
            particles: b.p.len(),
            steps: 0,
            wall_time: dt * s.repeats,
        });
        results.push((scheme, g, ratio));
        ctx.progress.update((k + 1) as f64, 0);
    }
    metrics.push(MetricRow::info(
        "detection",
        "time_per_analysis_s",
        b.analysis_time.as_secs_f64(),
        "s",
    ));
    metrics.push(MetricRow::info(
        "detection",
        "scored_surface_particles",
        b.scored.len() as f64,
        "1",
    ));

    // Profile table: x, exact, one column per estimator.
    let table = "gradient_profile.csv";
    {
        let mut w = csv::Writer::from_path(ctx.out.join(table)).map_err(anyhow::Error::from)?;
        let mut header = vec!["x_m".to_string(), "exact_K_per_m".to_string()];
        header.extend(results.iter().map(|r| format!("{}_K_per_m", r.0.name())));
        w.write_record(&header).map_err(anyhow::Error::from)?;
        for &i in &b.scored {
            let x = b.p.pos[i].x;
            let mut rec = vec![
                crate::metrics::fmt_num(x),
                crate::metrics::fmt_num(field.dt_dx(x)),
            ];
            rec.extend(results.iter().map(|r| crate::metrics::fmt_num(r.1[i].x)));
            w.write_record(&rec).map_err(anyhow::Error::from)?;
        }
        w.flush().map_err(anyhow::Error::from)?;
    }

    let um = 1.0e6;
    let mut plots = Vec::new();
    let mut chart = LineChart::new(
        format!("Surface gradient, {title}, dx = {} um", s.dx * um),
        "x (um)",
        "dT/dx along the surface (K/m)",
    );
    chart.legend = Legend::LowerRight;
    for (scheme, g, _) in &results {
        chart.add(Series::new(
            scheme.name(),
            b.scored
                .iter()
                .map(|&i| (b.p.pos[i].x * um, g[i].x))
                .collect(),
            Mark::LineDots,
        ));
    }
    let n = 400;
    chart.add(Series::new(
        "exact",
        (0..=n)
            .map(|k| {
                let x = s.x_out.0 + (s.x_out.1 - s.x_out.0) * k as f64 / n as f64;
                (x * um, field.dt_dx(x))
            })
            .collect(),
        Mark::Dashed,
    ));
    chart.save(&ctx.out.join("gradient_profile.png"))?;
    plots.push("gradient_profile.png".to_string());

    // Ratios as bars: one vertical segment per estimator, the exact ratio 1 dashed.
    let mut bars = LineChart::new(
        format!("Average ratio, {title}"),
        "estimator (1 none, 2 kernel-correction, 3 modified, 4 kgc, 5 interpolation, 6 fit)",
        "ratio (1)",
    );
    bars.legend = Legend::LowerLeft;
    let hi = results.iter().map(|r| r.2).fold(1.1f64, f64::max);
    let lo = results.iter().map(|r| r.2).fold(0.0f64, f64::min);
    bars.y_range = Some((lo.min(0.0), hi + 0.1));
    bars.x_range = Some((0.3, 6.7));
    for (scheme, _, ratio) in &results {
        let k = GradientScheme::ALL
            .iter()
            .position(|x| x == scheme)
            .unwrap_or(0) as f64
            + 1.0;
        let c: RGBColor = color_for(scheme.name());
        let (l, r) = (k - 0.3, k + 0.3);
        bars.add(
            Series::new(
                format!("{} {:.4}", scheme.name(), ratio),
                vec![(l, 0.0), (l, *ratio), (r, *ratio), (r, 0.0)],
                Mark::Line,
            )
            .color(c),
        );
    }
    bars.add(Series::new(
        "exact ratio 1",
        vec![(0.3, 1.0), (6.7, 1.0)],
        Mark::Dashed,
    ));
    bars.save(&ctx.out.join("ratios.png"))?;
    plots.push("ratios.png".to_string());

    if surface_only {
        let map = ParticleMap {
            title: "Eq. (63): T on the detected surface particles, B* elsewhere".into(),
            field_label: "T (K)".into(),
            particles: (0..b.p.len())
                .map(|i| ((b.p.pos[i].x, b.p.pos[i].y), t[i]))
                .collect(),
            walls: Vec::new(),
            range: None,
            length_unit: (1.0e-6, "um"),
            arrows: Vec::new(),
            radius: if s.dx < 1.5e-6 { 1 } else { 2 },
        };
        map.save(&ctx.out.join("temperature_field.png"))?;
        plots.push("temperature_field.png".to_string());
    }

    Ok(CaseOutput {
        metrics,
        timeseries: ts,
        runs,
        plots,
        tables: vec![table.to_string()],
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheme_names_are_the_serde_names() {
        assert_eq!(SCHEME_NAMES.len(), GradientScheme::ALL.len());
        for (s, n) in GradientScheme::ALL.iter().zip(SCHEME_NAMES) {
            assert_eq!(serde_json::to_value(s).unwrap(), Value::String(n.into()));
            assert_eq!(s.name(), n);
        }
    }
}
