//! `conduction-flux`: a slab at rest heated through its top, against the exact solutions of
//! the heated half-space (Carslaw & Jaeger 1959, Sections 2.9 and 10.4; [`crate::analytic`]).
//!
//! The slab ([`crate::slab`]) is at T0 and does not flow; heat enters through its top y = 0,
//! by one of three top conditions (one variant each):
//! - `flux-flat`: a uniform absorbed flux q through the laser path (a flat beam over the whole
//!   top, [`meltsph::laser::Beam::Uniform`]), on a strip of four columns between mirror walls
//!   (a slab of infinite width):
//!   T - T0 = (2 q / k) sqrt(alpha t / pi) exp(-y^2 / (4 alpha t)) - (q y / k) erfc(y / (2 sqrt(alpha t)));
//! - `flux-gaussian`: the Gaussian beam of Eq. (65) at rest over x = 0, absorbed peak flux q,
//!   1/e^2 radius r_b, on the half x > 0 (a mirror at x = 0, the beam's plane of symmetry):
//!   the half-space under a Gaussian flux, by quadrature ([`crate::analytic::HalfSpace::gaussian`]);
//! - `temperature`: the top held at T_w by the paper's three layers of Dirichlet walls at T_w
//!   above it, on the mirrored strip: T - T0 = (T_w - T0) erfc(y / (2 sqrt(alpha t)));
//! - `temperature-image`: the same, held by image walls (2 T_w - T of the material they mirror
//!   across y = 0, [`crate::slab::HeldWalls::Image`]), which hold T_w on y = 0 to second order.
//!
//! The laser's absorption grid (columns of width dx, the topmost particle of a column takes its
//! power), the Dirichlet walls, the mirror walls, conduction (Eq. 40) in enthalpy form and the
//! energy audit are what it verifies. With `material` set to a material file the slab takes
//! that material's k(T), c_p(T) (latent heat included) and its phase change, and reports the melt
//! depth; the exact solutions are then those of constant properties at T0 (not gated).

use meltsph::laser::{AbsorptionGrid, Beam, Laser};
use meltsph::physics::Conduction;
use meltsph::{Physics, Simulation, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::analytic::{GaussianFlux, HalfSpace};
use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, Series};
use crate::report::{ReportSpec, Sweep};
use crate::scenes::drive_leg;
use crate::slab::{self, HeldWalls, SlabLayout};

/// How heat enters the top.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TopCondition {
    /// A uniform absorbed flux q.
    FluxFlat,
    /// A Gaussian absorbed flux of peak q and radius r_b at rest over x = 0.
    FluxGaussian,
    /// The top held at T_w by the paper's Dirichlet layers.
    Temperature,
    /// The top held at T_w by image walls.
    TemperatureImage,
}

impl TopCondition {
    /// The names, as `--set` takes them.
    pub const NAMES: &'static [&'static str] = &[
        "flux-flat",
        "flux-gaussian",
        "temperature",
        "temperature-image",
    ];
    /// Every condition.
    pub const ALL: [Self; 4] = [
        Self::FluxFlat,
        Self::FluxGaussian,
        Self::Temperature,
        Self::TemperatureImage,
    ];
    /// The held walls of a held top; None for a flux.
    fn held_walls(self) -> Option<HeldWalls> {
        match self {
            Self::Temperature => Some(HeldWalls::Layers),
            Self::TemperatureImage => Some(HeldWalls::Image),
            Self::FluxFlat | Self::FluxGaussian => None,
        }
    }
    /// The variant name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

case_params! {
    /// Parameters of the heated slab (constant properties of the order of a titanium alloy).
    pub struct ConductionFluxParams {
        /// Particle spacing dx (10 um: the diffusion length sqrt(alpha t) at the end is 10 dx).
        dx: f64 = 10.0e-6, "m", Allowed::open_closed(0.0, 1.0e-4);
        /// Top conditions to run (one variant each).
        tops: Vec<TopCondition> = TopCondition::ALL.to_vec(), "-", Allowed::OneOf(TopCondition::NAMES);
        /// Simulated time (sqrt(alpha t) = 100 um at the end with the defaults).
        end_time: f64 = 1.4e-3, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 7.0e-5, "s", Allowed::positive();
        /// Absorbed flux q (the peak of the Gaussian), the intensity times the absorptivity.
        flux: f64 = 1.0e8, "W/m^2", Allowed::positive();
        /// Absorptivity of the beam (the intensity is flux / absorptivity).
        absorptivity: f64 = 1.0, "1", Allowed::open_closed(0.0, 1.0);
        /// 1/e^2 radius r_b of the Gaussian beam.
        beam_radius: f64 = 100.0e-6, "m", Allowed::positive();
        /// Temperature T_w of the held top (`temperature`, `temperature-image`).
        held_temperature: f64 = 800.0, "K", Allowed::positive();
        /// Initial temperature T0.
        t0: f64 = 300.0, "K", Allowed::positive();
        /// Slab depth D (six diffusion lengths at the end: the bottom's rise is erfc(3) = 2e-5 of the top's).
        depth: f64 = 600.0e-6, "m", Allowed::positive();
        /// Half-width of the slab under the Gaussian beam (the mirrored half x > 0: 5 r_b).
        half_width: f64 = 500.0e-6, "m", Allowed::positive();
        /// The material: constant (the k, c_p, rho0 below) or a material file (its properties, latent heat and phase change).
        material: String = "constant".to_string(), "-", Allowed::Material { constant: true };
        /// Thermal conductivity k (constant material).
        conductivity: f64 = 20.0, "W/(m K)", Allowed::positive();
        /// Specific heat capacity c_p (constant material).
        heat_capacity: f64 = 700.0, "J/(kg K)", Allowed::positive();
        /// Density rho0 (constant material; alpha = k / (rho0 c_p) = 7.14e-6 m^2/s).
        rho0: f64 = 4000.0, "kg/m^3", Allowed::positive();
        /// Artificial speed of sound: the slab does not move, 0.1 m/s keeps the acoustic limit above the thermal one.
        c0: f64 = 0.1, "m/s", Allowed::positive();
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 20.0e-6}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx": 5.0e-6}),
    }
}

/// The case.
pub fn case() -> CaseDef<ConductionFluxParams> {
    CaseDef {
        id: "conduction-flux",
        description: "a slab heated through its top by a flat or Gaussian absorbed flux (the laser path) or a held temperature: T against Carslaw & Jaeger's half-space",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The report's view: the surface temperature's error; the convergence study halves dx.
pub const REPORT: ReportSpec = ReportSpec::new("surface_temperature_error", "wall_time_s")
    .convergence(Sweep::Param {
        key: "dx",
        quick: &[40.0e-6, 20.0e-6],
        standard: &[40.0e-6, 20.0e-6, 10.0e-6],
        full: &[40.0e-6, 20.0e-6, 10.0e-6, 5.0e-6],
    });

fn layout(p: &ConductionFluxParams, top: TopCondition) -> SlabLayout {
    let columns = match top {
        TopCondition::FluxGaussian => (p.half_width / p.dx).round().max(1.0) as usize,
        _ => 4,
    };
    SlabLayout {
        dx: p.dx,
        columns,
        rows: (p.depth / p.dx).round().max(1.0) as usize,
        mirror_left: true,
        mirror_right: true,
        held_top: top.held_walls().map(|_| p.held_temperature),
        held_walls: top.held_walls().unwrap_or(HeldWalls::Layers),
    }
}

fn scene_particles(p: &ConductionFluxParams) -> f64 {
    p.tops
        .iter()
        .map(|&t| layout(p, t).particle_count())
        .max()
        .unwrap_or(0) as f64
}

/// The exact solution of one top condition.
struct Exact {
    top: TopCondition,
    half: HalfSpace,
    q: f64,
    tw: f64,
    beam: GaussianFlux,
}

impl Exact {
    /// T at (x, depth) at time t.
    fn t(&self, x: f64, depth: f64, t: f64) -> f64 {
        match self.top {
            TopCondition::FluxFlat => self.half.flat_flux(self.q, depth, t),
            TopCondition::FluxGaussian => self.half.gaussian(&self.beam, x, depth, t),
            TopCondition::Temperature | TopCondition::TemperatureImage => {
                self.half.fixed_surface(self.tw, depth, t)
            }
        }
    }
}

fn run(p: &ConductionFluxParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut out = CaseOutput {
        timeseries: TimeSeries::new(&[
            "surface_temperature_K",
            "surface_temperature_exact_K",
            "depth_temperature_K",
            "depth_temperature_exact_K",
            "melt_depth_m",
            "energy_balance_error_1",
        ]),
        ..Default::default()
    };
    for &top in &p.tops {
        let r = run_top(p, top, ctx, &mut out);
        out.keep_going(r)?;
    }
    Ok(out)
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values), the surface temperature (time, SPH, exact), the largest surface error of the
/// second half of the run, and the column's profiles at the sample times (time, profile).
#[derive(Default, Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    surface_hist: Vec<(f64, f64, f64)>,
    max_surface_error: f64,
    profiles: Vec<(f64, Vec<(f64, f64)>)>,
}

fn run_top(
    p: &ConductionFluxParams,
    top: TopCondition,
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<(), CaseError> {
    let variant = top.name();
    let dx = p.dx;
    let material = (p.material != "constant")
        .then(|| crate::material::load(&p.material))
        .transpose()
        .map_err(|e| CaseError::Other(anyhow::anyhow!("{e}")))?;
    let (conduction, rho0, phase) = match &material {
        Some(m) => (
            m.conduction(),
            m.reference_density(p.t0),
            Some(m.phase_change()),
        ),
        None => (
            Conduction::constant(p.conductivity, p.heat_capacity),
            p.rho0,
            None,
        ),
    };
    let half = HalfSpace {
        k: conduction.conductivity.at(p.t0),
        rho: rho0,
        cp: conduction.heat_capacity.at(p.t0),
        t0: p.t0,
    };
    let alpha = half.alpha();
    let exact = Exact {
        top,
        half,
        q: p.flux,
        tw: p.held_temperature,
        beam: GaussianFlux {
            q0: p.flux,
            radius: p.beam_radius,
            x0: 0.0,
            speed: 0.0,
            start: 0.0,
            end: f64::INFINITY,
        },
    };

    let lay = layout(p, top);
    let particles = lay.build(rho0, p.t0, phase.as_ref());
    let mut physics = Physics::new(dx, rho0, p.c0);
    physics.conduction = Some(conduction);
    physics.phase = phase.clone();
    let intensity = p.flux / p.absorptivity;
    physics.laser = match top {
        TopCondition::FluxFlat => Some(Beam::Uniform {
            intensity,
            start: 0.0,
            end: f64::INFINITY,
        }),
        // Eq. (65)'s peak 2 P / (pi r_b^2) is the intensity.
        TopCondition::FluxGaussian => Some(Beam::Moving {
            power: intensity * std::f64::consts::PI * p.beam_radius * p.beam_radius / 2.0,
            radius: p.beam_radius,
            start: 0.0,
            end: f64::INFINITY,
            x0: 0.0,
            speed: 0.0,
        }),
        TopCondition::Temperature | TopCondition::TemperatureImage => None,
    }
    .map(|beam| Laser {
        beam,
        absorptivity: p.absorptivity,
        grid: AbsorptionGrid::covering(0.0, lay.width(), dx),
    });
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;

    // The surface point: the top particle of the first column (on the beam's axis); the depth
    // point: the particle of that column nearest one diffusion length at the end.
    let x_axis = 0.5 * dx;
    let d_end = (alpha * p.end_time).sqrt();
    let depth_point = {
        let col = slab::column(sim.particles(), x_axis, dx);
        col.iter()
            .map(|&(d, _)| d)
            .min_by(|a, b| (a - d_end).abs().total_cmp(&(b - d_end).abs()))
            .expect("the slab has particles")
    };
    let surface_point = 0.5 * dx;
    let rise_error = |col: &[(f64, f64)], depth: f64, t: f64| -> (f64, f64, f64) {
        let v = col
            .iter()
            .find(|(d, _)| (d - depth).abs() < 0.25 * dx)
            .map_or(f64::NAN, |&(_, v)| v);
        let e = exact.t(x_axis, depth, t);
        (v, e, (v - e).abs() / (e - p.t0).abs())
    };

    let tol = 1e-6 * p.output_dt;
    let sample_times = [p.end_time / 9.0, 4.0 * p.end_time / 9.0, p.end_time];
    let mut leg = ctx.begin_leg(variant, &mut sim, Record::default())?;
    let driven = drive_leg(
        &mut sim,
        &mut leg,
        p.end_time,
        p.output_dt,
        ctx,
        |_, _| {},
        slab::thermal_fields,
        |s, rec| {
            let t = s.time();
            let col = slab::column(s.particles(), x_axis, dx);
            let (ts_v, ts_e, es) = rise_error(&col, surface_point, t);
            let (td_v, td_e, _) = rise_error(&col, depth_point, t);
            let melt = phase
                .as_ref()
                .map_or(0.0, |ph| slab::melt_depth(s.particles(), ph));
            let eb = s.energy_balance().map_or(f64::NAN, |b| b.error());
            rec.rows.push((t, vec![ts_v, ts_e, td_v, td_e, melt, eb]));
            rec.surface_hist.push((t, ts_v, ts_e));
            // The largest surface error over the second half of the run (the first samples'
            // rise is a few dx of diffusion: not a resolved solution).
            if t >= 0.5 * p.end_time - tol {
                rec.max_surface_error = rec.max_surface_error.max(es);
            }
            if sample_times
                .iter()
                .any(|&ti| (t - (ti / p.output_dt).round() * p.output_dt).abs() <= tol)
            {
                rec.profiles.push((t, col));
            }
        },
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record {
        rows,
        surface_hist,
        max_surface_error,
        profiles,
    } = leg.record;
    out.timeseries.push_rows(variant, rows);
    let (steps, wall) = driven?;

    let sp = sim.particles();
    let t_end = sim.time();
    let col = slab::column(sp, x_axis, dx);
    let (_, _, surface_error) = rise_error(&col, surface_point, t_end);
    let (_, _, depth_error) = rise_error(&col, depth_point, t_end);
    let balance = sim.energy_balance().expect("heat transfer is on");
    let audit = balance.audit;
    let l2 = {
        let (mut num, mut den) = (0.0, 0.0);
        for &(d, v) in &col {
            let e = exact.t(x_axis, d, t_end);
            num += (v - e).powi(2);
            den += (e - p.t0).powi(2);
        }
        (num / den).sqrt()
    };
    out.metrics.extend([
        MetricRow::info(variant, "completed", 1.0, "1").with_reference(1.0),
        MetricRow::info(variant, "dx", dx, "m"),
        MetricRow::info(variant, "diffusivity", alpha, "m^2/s"),
        MetricRow::info(variant, "diffusion_length_over_dx", d_end / dx, "1"),
        MetricRow::info(variant, "surface_temperature_error", surface_error, "1"),
        MetricRow::info(variant, "depth_temperature_error", depth_error, "1"),
        MetricRow::info(
            variant,
            "surface_temperature_error_max_second_half",
            max_surface_error,
            "1",
        ),
        MetricRow::info(variant, "depth_of_depth_point", depth_point, "m"),
        MetricRow::info(variant, "profile_l2_error", l2, "1"),
        MetricRow::info(
            variant,
            "surface_temperature_exact",
            exact.t(x_axis, surface_point, t_end),
            "K",
        ),
        MetricRow::info(variant, "energy_balance_error", balance.error(), "1"),
        MetricRow::info(variant, "laser_energy", audit.laser, "J/m"),
        MetricRow::info(variant, "dirichlet_heat_out", audit.dirichlet, "J/m"),
        MetricRow::info(variant, "stored_energy", balance.stored, "J/m"),
        MetricRow::info(variant, "max_speed", observe::max_speed(sp), "m/s"),
    ]);
    if let Some(ph) = &phase {
        out.metrics.push(MetricRow::info(
            variant,
            "melt_depth",
            slab::melt_depth(sp, ph),
            "m",
        ));
    }
    out.runs.push(RunStats {
        variant: variant.into(),
        particles: sp.len(),
        steps,
        wall_time: wall,
    });

    // Plots: the column against the exact profile at three times; the surface and depth
    // points against time; for the Gaussian, the surface along x at the end.
    let um = 1.0e6;
    let ms = 1.0e3;
    let dense = 300;
    let mut chart = LineChart::new(
        format!(
            "Temperature below the beam axis, {variant}, dx = {} um",
            dx * um
        ),
        "depth below the top (um)",
        "T (K)",
    );
    chart.legend = Legend::UpperRight;
    for (t, c) in &profiles {
        let label = format!("t = {:.3} ms", t * ms);
        chart.add(Series::new(
            format!("SPH, {label}"),
            c.iter().map(|&(d, v)| (d * um, v)).collect(),
            Mark::Dots,
        ));
        chart.add(Series::new(
            format!("exact, {label}"),
            (0..=dense)
                .map(|k| {
                    let d = lay.depth() * k as f64 / dense as f64;
                    (d * um, exact.t(x_axis, d, *t))
                })
                .collect(),
            Mark::Dashed,
        ));
    }
    crate::plot::colour_by_time(&mut chart.series);
    let name = format!("temperature_profile_{variant}.png");
    chart.save(&ctx.out.join(&name))?;
    out.plots.push(name);

    let mut hist = LineChart::new(
        format!("Top particle on the beam axis (depth dx/2), {variant}"),
        "time (ms)",
        "T (K)",
    );
    hist.legend = Legend::LowerRight;
    hist.add(Series::new(
        "SPH",
        surface_hist.iter().map(|&(t, v, _)| (t * ms, v)).collect(),
        Mark::Dots,
    ));
    hist.add(Series::new(
        "exact at depth dx/2",
        (0..=dense)
            .map(|k| {
                let t = p.end_time * k as f64 / dense as f64;
                (t * ms, exact.t(x_axis, surface_point, t))
            })
            .collect(),
        Mark::Dashed,
    ));
    let name = format!("surface_temperature_{variant}.png");
    hist.save(&ctx.out.join(&name))?;
    out.plots.push(name);

    if top == TopCondition::FluxGaussian {
        let top_row = slab::top_row(sp, dx);
        let mut along = LineChart::new(
            format!(
                "Top row at t = {:.3} ms, {variant}, r_b = {} um",
                t_end * ms,
                p.beam_radius * um
            ),
            "x (um)",
            "T (K)",
        );
        along.legend = Legend::UpperRight;
        along.add(Series::new(
            "SPH",
            top_row.iter().map(|&(x, v)| (x * um, v)).collect(),
            Mark::Dots,
        ));
        along.add(Series::new(
            "exact at depth dx/2",
            (0..=dense)
                .map(|k| {
                    let x = lay.width() * k as f64 / dense as f64;
                    (x * um, exact.t(x, surface_point, t_end))
                })
                .collect(),
            Mark::Dashed,
        ));
        let name = format!("surface_profile_{variant}.png");
        along.save(&ctx.out.join(&name))?;
        out.plots.push(name);
    }
    Ok(())
}
