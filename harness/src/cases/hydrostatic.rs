//! `hydrostatic`: a water column at rest under gravity in a tank.
//!
//! The column starts in hydrostatic balance (rho from the equation of state) and must stay
//! there: the pressure of the interior against rho0 g (H - y), and no drift of the particles
//! over a long run (many acoustic periods).

use meltsph::physics::{ArtificialViscosity, DensityDiffusion, TensileCorrection, Viscosity};
use meltsph::{KernelKind, Kind, Physics, Simulation, Vec2, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::conservation::Books;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::report::ReportSpec;
use crate::scenes::{drive_leg, no_fields, water_in_tank};

case_params! {
    /// Parameters of the hydrostatic column.
    pub struct HydrostaticParams {
        /// Initial particle spacing.
        dx: f64 = 0.01, "m", Allowed::open_closed(0.0, 0.1);
        /// Water depth H.
        depth: f64 = 0.5, "m", Allowed::positive();
        /// Tank width (the water fills it).
        width: f64 = 1.0, "m", Allowed::positive();
        /// Simulated time.
        end_time: f64 = 2.0, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 0.02, "s", Allowed::positive();
        /// Reference density rho0.
        rho0: f64 = 1000.0, "kg/m^3", Allowed::positive();
        /// Artificial speed of sound c0 (10 sqrt(g H) is 22 m/s).
        c0: f64 = 25.0, "m/s", Allowed::positive();
        /// Dynamic viscosity mu (water).
        mu: f64 = 1.0e-3, "Pa s", Allowed::non_negative();
        /// Artificial viscosity alpha (Monaghan 1992; not in the paper); 0 switches it off.
        alpha: f64 = 0.0, "1", Allowed::closed(0.0, 1.0);
        /// delta-SPH coefficient delta (Eq. 4); 0 switches the term off.
        delta: f64 = 0.1, "1", Allowed::closed(0.0, 1.0);
        /// Gravitational acceleration g.
        gravity: f64 = 9.81, "m/s^2", Allowed::positive();
        /// Smoothing length over particle spacing h/dx (the paper: 1.5).
        h_over_dx: f64 = 1.5, "1", Allowed::closed(1.0, 3.0);
        /// Monaghan's tensile correction on or off.
        tensile_correction: bool = false, "-", Allowed::Any;
        /// Particle shifting (Eqs. 49-53) and barrier forces (Eqs. 54-55): off, as measured in the README (alpha_s = 0.1 makes the column flow).
        shifting: bool = false, "-", Allowed::Any;
        /// alpha_s of Eq. (49) when shifting is on.
        shifting_alpha: f64 = 0.001, "1", Allowed::closed(0.0, 1.0);
        /// Particles closer than this many smoothing lengths to the free surface or to a wall are left out of the interior pressure error.
        interior_margin_h: f64 = 2.0, "1", Allowed::non_negative();
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 0.025, "end_time": 1.0}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx": 0.005, "end_time": 10.0}),
    }
}

/// The case.
pub fn case() -> CaseDef<HydrostaticParams> {
    CaseDef {
        id: "hydrostatic",
        description: "water column at rest in a tank: pressure against rho g (H - y) and particle drift",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The particles of the scene: the column and the three wall layers of its tank.
fn scene_particles(p: &HydrostaticParams) -> f64 {
    crate::size::lattice(p.width, p.depth, p.dx)
        + crate::size::tank_walls(p.width, TANK_HEIGHT * p.depth, p.dx, 3, true)
}

/// The tank's height over the water depth.
const TANK_HEIGHT: f64 = 1.2;

/// The report's view of the case: the error is the interior pressure error.
pub const REPORT: ReportSpec = ReportSpec::new("interior_pressure_error", "wall_time_s");

/// The kernels compared: the gated one first.
const KERNELS: [KernelKind; 2] = [KernelKind::WendlandC2, KernelKind::CubicSpline];

struct VariantResult {
    metrics: Vec<MetricRow>,
    /// (mean depth H - y, mean pressure) of every fluid particle over the averaging window.
    mean_profile: Vec<(f64, f64)>,
    stats: RunStats,
    final_state: meltsph::Particles,
}

fn run(p: &HydrostaticParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut ts = TimeSeries::new(&[
        "kinetic_energy_J_per_m",
        "max_density_error_rel",
        "max_displacement_m",
        "mean_displacement_m",
        "interior_pressure_error_rel",
        "max_speed_m_per_s",
    ]);
    let mut results = Vec::new();
    for kernel in KERNELS {
        let variant = kernel.name();
        results.push((variant, run_variant(p, kernel, variant, ctx, &mut ts)?));
    }
    let mut plots = Vec::new();
    let h_depth = p.depth;
    let mut chart = LineChart::new(
        format!(
            "Hydrostatic pressure, mean over t = {}-{} s (dx = {} m)",
            0.5 * p.end_time,
            p.end_time,
            p.dx
        ),
        "depth H - y (m)",
        "pressure (Pa)",
    );
    chart.legend = Legend::UpperLeft;
    for (variant, r) in &results {
        chart.add(Series::new(
            format!("{variant}, time-mean of each particle"),
            r.mean_profile.clone(),
            Mark::Dots,
        ));
    }
    chart.add(Series::new(
        "analytic rho0 g (H - y)",
        vec![(0.0, 0.0), (h_depth, p.rho0 * p.gravity * h_depth)],
        Mark::Dashed,
    ));
    chart.save(&ctx.out.join("pressure_profile.png"))?;
    plots.push("pressure_profile.png".to_string());

    let mut drift = LineChart::new(
        "Drift of the column at rest",
        "time (s)",
        "displacement / dx (1)",
    );
    drift.legend = Legend::UpperLeft;
    for (variant, _) in &results {
        for (col, what, mark) in [
            ("mean_displacement_m", "mean", Mark::Line),
            ("max_displacement_m", "max", Mark::Dashed),
        ] {
            let d: Vec<(f64, f64)> = ts
                .series(variant, col)
                .into_iter()
                .map(|(t, v)| (t, v / p.dx))
                .collect();
            drift.add(Series::new(
                format!("{variant}, {what} displacement"),
                d,
                mark,
            ));
        }
    }
    drift.save(&ctx.out.join("drift.png"))?;
    plots.push("drift.png".to_string());

    for (variant, r) in &results {
        let sp = &r.final_state;
        let name = format!("pressure_field_{variant}.png");
        let map = ParticleMap {
            title: format!("Pressure at t = {} s, {variant}", p.end_time),
            field_label: "p (Pa)".into(),
            particles: (0..sp.len())
                .filter(|&i| sp.kind[i] == Kind::Fluid)
                .map(|i| ((sp.pos[i].x, sp.pos[i].y), sp.pressure[i]))
                .collect(),
            walls: (0..sp.len())
                .filter(|&i| sp.kind[i] == Kind::Wall)
                .map(|i| (sp.pos[i].x, sp.pos[i].y))
                .collect(),
            range: Some((0.0, p.rho0 * p.gravity * h_depth)),
            length_unit: (1.0, "m"),
            arrows: Vec::new(),
            radius: if p.depth / p.dx > 60.0 { 1 } else { 2 },
        };
        map.save(&ctx.out.join(&name))?;
        plots.push(name);
    }
    let mut out = CaseOutput {
        timeseries: ts,
        plots,
        ..Default::default()
    };
    for (_, r) in results {
        out.metrics.extend(r.metrics);
        out.runs.push(r.stats);
    }
    Ok(out)
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values), and the sums by particle id of the pressure and the height over the samples of
/// the second half of the run, with their count.
#[derive(Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    mean_p: Vec<f64>,
    mean_y: Vec<f64>,
    samples: usize,
}

fn run_variant(
    p: &HydrostaticParams,
    kernel: KernelKind,
    variant: &str,
    ctx: &mut RunContext,
    ts: &mut TimeSeries,
) -> Result<VariantResult, CaseError> {
    let (w, h_depth) = (p.width, p.depth);
    let particles = water_in_tank(
        p.dx,
        Vec2::zeros(),
        Vec2::new(w, h_depth),
        Vec2::zeros(),
        Vec2::new(w, TANK_HEIGHT * h_depth),
        p.rho0,
        p.c0,
        p.gravity,
    );
    let mut physics = Physics::new(p.dx, p.rho0, p.c0);
    physics.kernel = kernel;
    physics.h_over_dx = p.h_over_dx;
    physics.gravity = Vec2::new(0.0, -p.gravity);
    physics.viscosity = (p.mu > 0.0).then_some(Viscosity::Constant { mu: p.mu });
    physics.artificial_viscosity =
        (p.alpha > 0.0).then_some(ArtificialViscosity { alpha: p.alpha });
    physics.density_diffusion = (p.delta > 0.0).then_some(DensityDiffusion::hydrostatic(p.delta));
    physics.tensile_correction = p.tensile_correction.then(TensileCorrection::default);
    physics.density_error_limit = Some(0.05);
    if p.shifting {
        physics.shifting = Some(meltsph::shifting::Shifting {
            alpha: p.shifting_alpha,
            ..Default::default()
        });
        physics.barrier = Some(meltsph::shifting::Barrier::for_scene(physics.h(), p.c0));
    }
    let books = Books::open(&particles);
    let v0 = observe::fluid_volume(&particles);
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;
    let n = sim.particles().len();
    let mut initial = vec![Vec2::zeros(); n];
    {
        let sp = sim.particles();
        for i in 0..n {
            initial[sp.id[i] as usize] = sp.pos[i];
        }
    }
    let h = sim.physics().h();
    let margin = p.interior_margin_h * h;
    let interior =
        |x: Vec2| x.y > margin && x.y < h_depth - margin && x.x > margin && x.x < w - margin;
    let exact = |y: f64| p.rho0 * p.gravity * (h_depth - y);
    // Relative L2 error of (pressure, height) pairs of the interior against rho0 g (H - y).
    let l2 = |pairs: &mut dyn Iterator<Item = (f64, f64)>| {
        let (mut num, mut den) = (0.0, 0.0);
        for (pr, y) in pairs {
            num += (pr - exact(y)).powi(2);
            den += exact(y).powi(2);
        }
        (num / den).sqrt()
    };
    let instantaneous_error = |s: &Simulation| {
        let sp = s.particles();
        l2(&mut (0..sp.len())
            .filter(|&i| sp.kind[i] == Kind::Fluid && interior(sp.pos[i]))
            .map(|i| (sp.pressure[i], sp.pos[i].y)))
    };
    let displacements = |s: &Simulation| {
        let sp = s.particles();
        (0..sp.len())
            .filter(|&i| sp.kind[i] == Kind::Fluid)
            .map(|i| (sp.pos[i] - initial[sp.id[i] as usize]).norm())
            .collect::<Vec<f64>>()
    };
    let max_displacement = |s: &Simulation| displacements(s).into_iter().fold(0.0, f64::max);
    let mean_displacement = |s: &Simulation| {
        let d = displacements(s);
        d.iter().sum::<f64>() / d.len() as f64
    };
    let centroid0 = observe::centroid(sim.particles());
    // Per-particle means (by id) of pressure and height over the second half of the run: the
    // hydrostatic state is the mean, the acoustic and sloshing oscillations set off by the
    // start average out.
    let record = Record {
        rows: Vec::new(),
        mean_p: vec![0.0; n],
        mean_y: vec![0.0; n],
        samples: 0,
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
            rec.rows.push((
                s.time(),
                vec![
                    observe::kinetic_energy(sp),
                    observe::max_density_error(sp, p.rho0),
                    max_displacement(s),
                    mean_displacement(s),
                    instantaneous_error(s),
                    observe::max_speed(sp),
                ],
            ));
            if s.time() >= 0.5 * p.end_time {
                for i in 0..sp.len() {
                    rec.mean_p[sp.id[i] as usize] += sp.pressure[i];
                    rec.mean_y[sp.id[i] as usize] += sp.pos[i].y;
                }
                rec.samples += 1;
            }
        },
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record {
        rows,
        mean_p,
        mean_y,
        samples,
    } = leg.record;
    ts.push_rows(variant, rows);
    let (steps, wall) = driven?;
    let sp = sim.particles().clone();
    let kinds_by_id = {
        let mut k = vec![Kind::Wall; n];
        for i in 0..n {
            k[sp.id[i] as usize] = sp.kind[i];
        }
        k
    };
    let inv = 1.0 / samples.max(1) as f64;
    let mean_error = l2(&mut (0..n)
        .filter(|&id| {
            kinds_by_id[id] == Kind::Fluid && interior(Vec2::new(initial[id].x, mean_y[id] * inv))
        })
        .map(|id| (mean_p[id] * inv, mean_y[id] * inv)));
    // Bottom pressure: mean over the lowest fluid layer away from the side walls.
    let bottom: Vec<f64> = (0..n)
        .filter(|&id| {
            kinds_by_id[id] == Kind::Fluid
                && initial[id].y < p.dx
                && initial[id].x > margin
                && initial[id].x < w - margin
        })
        .map(|id| mean_p[id] * inv / exact(mean_y[id] * inv))
        .collect();
    let bottom_ratio = bottom.iter().sum::<f64>() / bottom.len().max(1) as f64;
    let mut metrics = vec![
        MetricRow::info(variant, "interior_pressure_error", mean_error, "1"),
        MetricRow::info(
            variant,
            "interior_pressure_error_final",
            instantaneous_error(&sim),
            "1",
        ),
        MetricRow::info(variant, "bottom_pressure_ratio", bottom_ratio, "1").with_reference(1.0),
        MetricRow::info(
            variant,
            "mean_displacement_over_dx",
            mean_displacement(&sim) / p.dx,
            "1",
        ),
        MetricRow::info(
            variant,
            "max_displacement_over_dx",
            max_displacement(&sim) / p.dx,
            "1",
        ),
        MetricRow::info(
            variant,
            "centroid_drift_over_dx",
            (observe::centroid(&sp) - centroid0).norm() / p.dx,
            "1",
        ),
        MetricRow::info(
            variant,
            "max_speed_over_sqrt_gH",
            observe::max_speed(&sp) / (p.gravity * h_depth).sqrt(),
            "1",
        ),
        MetricRow::info(
            variant,
            "max_density_error",
            observe::max_density_error(&sp, p.rho0),
            "1",
        ),
        MetricRow::info(variant, "disorder", observe::disorder(&sp, p.dx), "1"),
    ];
    metrics.extend(crate::shifted::volume_rows(variant, &sp, v0));
    metrics.extend(books.mass_rows(variant, &sim));
    let mean_profile = (0..n)
        .filter(|&id| kinds_by_id[id] == Kind::Fluid)
        .map(|id| (h_depth - mean_y[id] * inv, mean_p[id] * inv))
        .collect();
    Ok(VariantResult {
        metrics,
        mean_profile,
        stats: RunStats {
            variant: variant.into(),
            particles: n,
            steps,
            wall_time: wall,
        },
        final_state: sp,
    })
}
