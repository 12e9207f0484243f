//! `shifting-stress` (issue 13): the square droplet of Table 1 left to oscillate and settle for
//! ten times the paper's 150 ms, at a tenth of its viscosity, with and without the particle
//! shifting of Eqs. (49)-(53): the particle disorder against time. A long run of a free-surface
//! flow is where SPH without shifting drifts into disorder and clumps; the case shows how far,
//! and that shifting keeps the distribution regular without moving the free surface or losing
//! volume. Reference: analytic, a droplet at rest keeps the Laplace pressure sigma / R of its
//! area and its volume.

use meltsph::surface::CurvatureScheme;
use meltsph::{KernelKind, Kind, Particles, Simulation, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::cases::square_droplet::{self, SquareDropletParams};
use crate::conservation::{Books, Scales};
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::scenes::{drive_leg, no_fields};
use crate::shifted::{self, ShiftingRun};

case_params! {
    /// Parameters of the long droplet run.
    pub struct ShiftingStressParams {
        /// Initial particle spacing (Table 1: 0.25 mm).
        dx: f64 = 0.25e-3, "m", Allowed::open_closed(0.0, 1.0e-3);
        /// Simulated time: ten times the paper's 150 ms, about ten mode-2 periods of the settled droplet (2 pi sqrt(rho0 R^3 / (6 sigma)) = 0.15 s at R = 5.6 mm).
        end_time: f64 = 1.5, "s", Allowed::positive();
        /// Output interval of the disorder's history.
        output_dt: f64 = 0.01, "s", Allowed::positive();
        /// Dynamic viscosity (a tenth of Table 1's 0.1 Pa s: the corners oscillate hard and the droplet keeps moving for many periods).
        mu: f64 = 0.01, "Pa s", Allowed::non_negative();
        /// The curvature scheme (geometric-fit: with the paper's geometric scheme shifting moves the pressure itself, square-droplet README; the stress here is on the particle distribution).
        scheme: CurvatureScheme = CurvatureScheme::GeometricFit, "-", Allowed::OneOf(CurvatureScheme::NAMES);
        /// Mach number that sets alpha_s = Ma (square-droplet's: the capillary speed over c0).
        shifting_mach: f64 = 0.047, "1", Allowed::open_closed(0.0, 1.0);
        /// Stop when the relative density error passes this.
        density_error_limit: f64 = 0.05, "1", Allowed::open_closed(0.0, 1.0);
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 0.5e-3, "end_time": 0.75}),
        Profile::Standard | Profile::Full => json!({}),
    }
}

/// The case.
pub fn case() -> CaseDef<ShiftingStressParams> {
    CaseDef {
        id: "shifting-stress",
        description: "the square droplet (Table 1) at a tenth of its viscosity for ten times 150 ms: particle disorder against time with and without shifting (Eqs. 49-53)",
        profile,
        run,
        particles: |p| ((10.0e-3 / p.dx).round() + 1.0).powi(2),
    }
}

/// The square droplet's parameters of this run.
fn droplet(p: &ShiftingStressParams) -> SquareDropletParams {
    SquareDropletParams {
        dx: p.dx,
        mu: p.mu,
        end_time: p.end_time,
        kernel: KernelKind::CubicSpline,
        density_error_limit: p.density_error_limit,
        ..SquareDropletParams::default()
    }
}

const OFF: &str = "shifting-off";
const ON: &str = "shifting";

struct Outcome {
    metrics: Vec<MetricRow>,
    stats: RunStats,
    state: Particles,
}

fn run(p: &ShiftingStressParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut ts = TimeSeries::new(&[
        "disorder_1",
        "kinetic_energy_J_per_m",
        "max_density_error_rel",
    ]);
    let mut out = CaseOutput::default();
    let mut outcomes = Vec::new();
    for (variant, shifting) in [(OFF, None), (ON, Some(ShiftingRun::Nominal))] {
        if let Some(o) = out.keep_going(run_variant(p, variant, shifting, ctx, &mut ts))? {
            outcomes.push((variant, o));
        }
    }
    let of = |v: &str| outcomes.iter().find(|(n, _)| *n == v).map(|(_, o)| o);
    if let (Some(off), Some(on)) = (of(OFF), of(ON)) {
        let value = |o: &Outcome, m: &str| {
            o.metrics
                .iter()
                .find(|r| r.metric == m)
                .map_or(f64::NAN, |r| r.value)
        };
        out.metrics.push(MetricRow::info(
            ON,
            "disorder_ratio",
            value(on, "disorder") / value(off, "disorder"),
            "1",
        ));
        out.metrics.extend(shifted::change_rows(
            &on.metrics,
            &off.metrics,
            &["volume", "moment_radius"],
            true,
        ));
        out.metrics.extend(shifted::change_rows(
            &on.metrics,
            &off.metrics,
            &["pressure_error_area"],
            false,
        ));
    }

    let mut chart = LineChart::new(
        format!(
            "Particle disorder of the droplet (dx = {} mm, mu = {} Pa s)",
            p.dx * 1e3,
            p.mu
        ),
        "time (s)",
        "std of the nearest-neighbour distance / dx (1)",
    );
    chart.legend = Legend::UpperRight;
    for (variant, _) in &outcomes {
        chart.add(Series::new(
            *variant,
            ts.series(variant, "disorder_1"),
            Mark::Line,
        ));
    }
    chart.save(&ctx.out.join("disorder.png"))?;
    out.plots.push("disorder.png".to_string());
    let p_ref = p_laplace(p);
    for (variant, o) in &outcomes {
        let name = format!("pressure_{variant}.png");
        let s = &o.state;
        ParticleMap {
            title: format!("Pressure, {variant}, t = {} s", p.end_time),
            field_label: "p (Pa)".into(),
            particles: (0..s.len())
                .filter(|&i| s.kind[i] == Kind::Fluid)
                .map(|i| ((s.pos[i].x, s.pos[i].y), s.pressure[i]))
                .collect(),
            walls: Vec::new(),
            range: Some((0.5 * p_ref, 1.5 * p_ref)),
            length_unit: (1e-3, "mm"),
            arrows: Vec::new(),
            radius: if p.dx < 0.3e-3 { 3 } else { 5 },
        }
        .save(&ctx.out.join(&name))?;
        out.plots.push(name);
    }
    out.timeseries = ts;
    let rest = std::mem::take(&mut out.metrics);
    for (_, o) in outcomes {
        out.metrics.extend(o.metrics);
        out.runs.push(o.stats);
    }
    out.metrics.extend(rest);
    Ok(out)
}

/// The Laplace pressure sigma / R_eq of the square's nominal area (Eq. 57), for the colour range.
fn p_laplace(p: &ShiftingStressParams) -> f64 {
    let d = droplet(p);
    d.sigma / square_droplet::equivalent_radius(&d)
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values), the books and the largest density error sampled.
#[derive(Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    books: Books,
    peak: f64,
}

fn run_variant(
    p: &ShiftingStressParams,
    variant: &str,
    shifting: Option<ShiftingRun>,
    ctx: &mut RunContext,
    ts: &mut TimeSeries,
) -> Result<Outcome, CaseError> {
    let d = droplet(p);
    let (particles, mut physics) = square_droplet::scene(&d, p.scheme);
    if let Some(run) = shifting {
        run.switch_on(&mut physics, p.shifting_mach, false);
    }
    let v0 = observe::fluid_volume(&particles);
    let books = Books::open(&particles);
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;
    let record = Record {
        rows: Vec::new(),
        books,
        peak: 0.0,
    };
    let mut leg = ctx.begin_leg(variant, &mut sim, record)?;
    let driven = drive_leg(
        &mut sim,
        &mut leg,
        p.end_time,
        p.output_dt,
        ctx,
        |_, _| {},
        no_fields,
        |s, rec| {
            let sp = s.particles();
            rec.books.sample(sp);
            let e = observe::max_density_error(sp, d.rho0);
            rec.peak = rec.peak.max(e);
            rec.rows.push((
                s.time(),
                vec![observe::disorder(sp, p.dx), observe::kinetic_energy(sp), e],
            ));
        },
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record {
        rows,
        mut books,
        peak,
    } = leg.record;
    ts.push_rows(variant, rows);
    let (steps, wall) = driven?;
    let sp = sim.particles().clone();
    let history = ts.series(variant, "disorder_1");
    let fluid: Vec<usize> = (0..sp.len())
        .filter(|&i| sp.kind[i] == Kind::Fluid)
        .collect();
    let r_area = (observe::fluid_volume(&sp) / std::f64::consts::PI).sqrt();
    let p_area = d.sigma / r_area;
    let eq58 = fluid
        .iter()
        .map(|&i| (sp.pressure[i] - p_area).abs())
        .sum::<f64>()
        / (fluid.len() as f64 * p_area);
    let (ixx, iyy, _) = observe::second_moments(&sp);
    let mut metrics = vec![
        MetricRow::info(variant, "completed", 1.0, "1").with_reference(1.0),
        MetricRow::info(variant, "disorder", observe::disorder(&sp, p.dx), "1"),
        MetricRow::info(
            variant,
            "disorder_max",
            history.iter().map(|h| h.1).fold(0.0, f64::max),
            "1",
        ),
        MetricRow::info(variant, "pressure_error_area", eq58, "1"),
        MetricRow::info(variant, "moment_radius", (2.0 * (ixx + iyy)).sqrt(), "m"),
        MetricRow::info(variant, "max_density_error", peak, "1"),
        MetricRow::info(
            variant,
            "kinetic_energy_final",
            observe::kinetic_energy(&sp),
            "J/m",
        ),
    ];
    metrics.extend(shifted::run_rows(variant, &sim, v0, p.dx));
    // As square-droplet: M u_cap and M u_cap R_eq, u_cap = sqrt(sigma / (rho0 R_eq)).
    let r_eq = square_droplet::equivalent_radius(&d);
    let scales = Scales {
        mass: observe::fluid_mass(&sp),
        speed: (d.sigma / (d.rho0 * r_eq)).sqrt(),
        length: r_eq,
    };
    metrics.extend(books.rows(variant, &sim, scales));
    Ok(Outcome {
        metrics,
        stats: RunStats {
            variant: variant.into(),
            particles: sp.len(),
            steps,
            wall_time: wall,
        },
        state: sp,
    })
}
