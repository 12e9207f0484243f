//! `conduction-gaussian`: heat conduction of a Gaussian hot spot in a block at rest, against
//! the analytic solution of the heat equation in the plane.
//!
//! A square block of fluid particles (no walls, no gravity, no viscosity, no other optional
//! term) sits at rest with rho = rho0, so p = 0 and u = 0 stay exact and only conduction acts.
//! It starts at T(r, 0) = T_inf + A exp(-r^2 / s0^2). With alpha = k / (rho c_p) the 2D heat
//! equation dT/dt = alpha lap T gives
//!
//! T(r, t) = T_inf + A s0^2 / (s0^2 + 4 alpha t) exp(-r^2 / (s0^2 + 4 alpha t)):
//!
//! the Green's function exp(-r^2 / (4 alpha t)) / (4 pi alpha t) convolved with the initial
//! Gaussian (see the reference README). The defaults end when s0^2 + 4 alpha t = 4 s0^2: the
//! width has doubled and the peak rise has fallen to A/4. The block's half-side, 6 s0, is three
//! final widths: the truncation of the plane at its insulated edges enters at the 1e-4 level.
//!
//! What it verifies: the conduction term of Eqs. (39)-(40) (Cleary & Monaghan 1999), its time
//! integration by the predictor-corrector of Eqs. (44)-(47), and the thermal limit of Eq. (48),
//! which sets the step (the block does not move, so c0 is chosen not to).

use meltsph::geometry::lattice_block;
use meltsph::integrate::DtLimit;
use meltsph::physics::Conduction;
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, Vec2, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::report::ReportSpec;
use crate::scenes::{drive_leg, no_fields};

case_params! {
    /// Parameters of the conducting block (a metal: k, rho and c_p of the order of a titanium alloy at high temperature).
    pub struct ConductionGaussianParams {
        /// Resolution: initial width s0 over the particle spacing dx (dx = s0 / s0_over_dx).
        s0_over_dx: f64 = 10.0, "1", Allowed::closed(2.0, 100.0);
        /// Simulated time (3 s0^2 / (4 alpha) = 1.05 ms with the defaults: the width doubles, the peak rise falls to A/4).
        end_time: f64 = 1.05e-3, "s", Allowed::positive();
        /// Output interval of the time series (end_time / 21: the profile at s^2 = 2 s0^2, t = 0.35 ms, is a sample).
        output_dt: f64 = 5.0e-5, "s", Allowed::positive();
        /// Initial width s0 of the Gaussian, T - T_inf = A exp(-r^2 / s0^2).
        s0: f64 = 100.0e-6, "m", Allowed::positive();
        /// Peak rise A of the initial temperature above T_inf.
        amplitude: f64 = 1000.0, "K", Allowed::positive();
        /// Far-field temperature T_inf.
        t_inf: f64 = 300.0, "K", Allowed::positive();
        /// Half-side of the block (6 s0: three widths at the end); the lattice has 2 round(half_side / dx) + 1 particles per side, one at the centre.
        half_side: f64 = 600.0e-6, "m", Allowed::positive();
        /// Thermal conductivity k.
        conductivity: f64 = 20.0, "W/(m K)", Allowed::positive();
        /// Specific heat capacity c_p.
        heat_capacity: f64 = 700.0, "J/(kg K)", Allowed::positive();
        /// Density rho0 (alpha = k / (rho0 c_p) = 7.14e-6 m^2/s).
        rho0: f64 = 4000.0, "kg/m^3", Allowed::positive();
        /// Artificial speed of sound c0: the block does not move, so only the acoustic limit 0.25 h / c0 of Eq. (48) depends on it; 0.1 m/s keeps it above the thermal limit for every s0/dx >= 2 at h = 1.5 dx (at 10 m/s it would set the step).
        c0: f64 = 0.1, "m/s", Allowed::positive();
        /// Kernel function (the paper: cubic spline, h = 1.5 dx).
        kernel: KernelKind = KernelKind::CubicSpline, "-", Allowed::OneOf(&["cubic-spline", "wendland-c2"]);
        /// Smoothing length over particle spacing h/dx (the paper: 1.5).
        h_over_dx: f64 = 1.5, "1", Allowed::closed(1.0, 3.0);
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"s0_over_dx": 5.0}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"s0_over_dx": 20.0}),
    }
}

/// The case.
pub fn case() -> CaseDef<ConductionGaussianParams> {
    CaseDef {
        id: "conduction-gaussian",
        description: "heat conduction (Eq. 40) of a Gaussian hot spot in a block at rest: T against the analytic spreading Gaussian",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The particles of the block: 2 round(half_side / dx) + 1 per side.
fn scene_particles(p: &ConductionGaussianParams) -> f64 {
    let dx = p.s0 / p.s0_over_dx;
    (2.0 * (p.half_side / dx).round() + 1.0).powi(2)
}

/// The report's view of the case: the error is the relative L2 error of the rise at the end.
pub const REPORT: ReportSpec = ReportSpec::new("l2_error", "wall_time_s");

/// Relative changes below this are round-off: the energy drift is written as 0 in the metrics
/// (its digits are those of the platform's exp and of the order of the sums, not of the
/// scheme); `timeseries.csv` keeps the raw value.
const ROUND_OFF: f64 = 1e-12;

fn round_off(x: f64) -> f64 {
    if x.abs() < ROUND_OFF { 0.0 } else { x }
}

/// The spreading Gaussian.
#[derive(Clone, Copy, Debug)]
struct Analytic {
    t_inf: f64,
    a: f64,
    s0: f64,
    alpha: f64,
}

impl Analytic {
    /// The squared width s^2(t) = s0^2 + 4 alpha t (m^2).
    fn width2(&self, t: f64) -> f64 {
        self.s0 * self.s0 + 4.0 * self.alpha * t
    }
    /// The peak rise A s0^2 / s^2(t) (K).
    fn peak_rise(&self, t: f64) -> f64 {
        self.a * self.s0 * self.s0 / self.width2(t)
    }
    /// T(r, t) (K).
    fn t(&self, x: Vec2, t: f64) -> f64 {
        self.t_inf + self.peak_rise(t) * (-x.norm_squared() / self.width2(t)).exp()
    }
}

/// sqrt(sum (T - Ta)^2 / sum (Ta - T_inf)^2) over the fluid particles.
fn l2_error(sp: &Particles, a: &Analytic, t: f64) -> f64 {
    let temp = sp
        .temperature
        .as_deref()
        .expect("the block has a temperature");
    let (mut num, mut den) = (0.0, 0.0);
    for i in (0..sp.len()).filter(|&i| sp.kind[i] == Kind::Fluid) {
        let ta = a.t(sp.pos[i], t);
        num += (temp[i] - ta).powi(2);
        den += (ta - a.t_inf).powi(2);
    }
    (num / den).sqrt()
}

/// The particle nearest the origin (the centre of the lattice).
fn centre(sp: &Particles) -> usize {
    (0..sp.len())
        .min_by(|&i, &j| {
            sp.pos[i]
                .norm_squared()
                .total_cmp(&sp.pos[j].norm_squared())
        })
        .expect("the block has particles")
}

/// (x, T) of the particles within dx/2 of the x axis, by x.
fn axis_profile(sp: &Particles, dx: f64) -> Vec<(f64, f64)> {
    let temp = sp
        .temperature
        .as_deref()
        .expect("the block has a temperature");
    let mut out: Vec<(f64, f64)> = (0..sp.len())
        .filter(|&i| sp.kind[i] == Kind::Fluid && sp.pos[i].y.abs() < 0.5 * dx)
        .map(|i| (sp.pos[i].x, temp[i]))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// What the run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values), the peak rise (time, K) and the axis profiles at the start, the intermediate
/// time and the end (time, profile).
#[derive(Default, Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    peak: Vec<(f64, f64)>,
    profiles: Vec<(f64, Vec<(f64, f64)>)>,
}

fn run(p: &ConductionGaussianParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let variant = p.kernel.name();
    let dx = p.s0 / p.s0_over_dx;
    let alpha = p.conductivity / (p.rho0 * p.heat_capacity);
    let a = Analytic {
        t_inf: p.t_inf,
        a: p.amplitude,
        s0: p.s0,
        alpha,
    };

    // The lattice: 2 n + 1 particles per side, one at the origin; the particles' volumes
    // tile [-(n + 1/2) dx, (n + 1/2) dx]^2.
    let n = (p.half_side / dx).round() as i64;
    let extent = (n as f64 + 0.5) * dx;
    let mut particles = Particles::new();
    let mass = p.rho0 * dx * dx;
    for x in lattice_block(Vec2::new(-extent, -extent), Vec2::new(extent, extent), dx) {
        particles.push(Kind::Fluid, x, Vec2::zeros(), p.rho0, mass);
    }
    particles.enable_temperature(p.t_inf);
    {
        let pos = particles.pos.clone();
        let temp = particles.temperature.as_mut().expect("just enabled");
        for (t, x) in temp.iter_mut().zip(&pos) {
            *t = a.t(*x, 0.0);
        }
    }

    let mut physics = Physics::new(dx, p.rho0, p.c0);
    physics.kernel = p.kernel;
    physics.h_over_dx = p.h_over_dx;
    physics.conduction = Some(Conduction::constant(p.conductivity, p.heat_capacity));
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;
    let h = sim.physics().h();
    let tsc = &sim.physics().time_step;
    let dt_thermal = tsc.thermal * h * h / alpha;
    let dt_acoustic = tsc.acoustic * h / p.c0;
    let (dt, limit) = sim.stable_dt();

    let mut metrics = vec![
        MetricRow::info("scene", "dx", dx, "m"),
        MetricRow::info("scene", "diffusivity", alpha, "m^2/s"),
        MetricRow::info(
            "scene",
            "width_at_end_over_s0",
            (a.width2(p.end_time) / (p.s0 * p.s0)).sqrt(),
            "1",
        ),
        MetricRow::info(
            "scene",
            "peak_rise_analytic_at_end",
            a.peak_rise(p.end_time),
            "K",
        ),
        // The analytic rise at the middle of an edge over the peak at the end: how much of
        // the plane solution the insulated block leaves out.
        MetricRow::info(
            "scene",
            "edge_rise_over_peak_analytic",
            (-extent * extent / a.width2(p.end_time)).exp(),
            "1",
        ),
        MetricRow::info("scene", "time_step_thermal_s", dt_thermal, "s"),
        MetricRow::info("scene", "time_step_acoustic_s", dt_acoustic, "s"),
    ];

    let mut ts = TimeSeries::new(&[
        "peak_rise_K",
        "peak_rise_analytic_K",
        "l2_error_1",
        "rise_energy_J_per_m",
        "energy_drift_1",
        "max_speed_m_per_s",
    ]);
    let e0 = meltsph::thermal::thermal_energy(sim.particles(), p.heat_capacity, p.t_inf);
    // The intermediate profile: the sample nearest the time at which the analytic peak rise
    // is A/2 (s^2 = 2 s0^2), or half the run if that comes later.
    let t_half = p.s0 * p.s0 / (4.0 * alpha);
    let t_mid_target = if t_half < p.end_time {
        t_half
    } else {
        0.5 * p.end_time
    };
    let t_mid = ((t_mid_target / p.output_dt).round() * p.output_dt)
        .clamp(p.output_dt.min(p.end_time), p.end_time);
    let tol = 1e-6 * p.output_dt;
    let mut leg = ctx.begin_leg(variant, &mut sim, Record::default())?;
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
            let t = s.time();
            let c = centre(sp);
            let rise = sp.temperature.as_ref().expect("temperature")[c] - p.t_inf;
            let rise_a = a.t(sp.pos[c], t) - p.t_inf;
            let e = meltsph::thermal::thermal_energy(sp, p.heat_capacity, p.t_inf);
            rec.rows.push((
                t,
                vec![
                    rise,
                    rise_a,
                    l2_error(sp, &a, t),
                    e,
                    (e - e0) / e0,
                    observe::max_speed(sp),
                ],
            ));
            rec.peak.push((t, rise));
            if t <= tol || (t - t_mid).abs() <= tol || (t - p.end_time).abs() <= tol {
                rec.profiles.push((t, axis_profile(sp, dx)));
            }
        },
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record {
        rows,
        peak,
        profiles,
    } = leg.record;
    ts.push_rows(variant, rows);
    let (steps, wall) = driven?;

    let sp = sim.particles().clone();
    let t_end = sim.time();
    let temp = sp.temperature.as_deref().expect("temperature");
    let c = centre(&sp);
    let peak_ratio = (temp[c] - p.t_inf) / (a.t(sp.pos[c], t_end) - p.t_inf);
    let e_end = meltsph::thermal::thermal_energy(&sp, p.heat_capacity, p.t_inf);
    let counts = &sim.counters().limit_counts;
    let count_of =
        |l: DtLimit| counts[DtLimit::ALL.iter().position(|x| *x == l).expect("a limit")] as f64;
    metrics.extend([
        MetricRow::info(variant, "l2_error", l2_error(&sp, &a, t_end), "1"),
        MetricRow::info(variant, "peak_rise_error", (peak_ratio - 1.0).abs(), "1"),
        MetricRow::info(variant, "peak_rise_ratio", peak_ratio, "1").with_reference(1.0),
        MetricRow::info(variant, "energy_drift", round_off((e_end - e0) / e0), "1")
            .with_reference(0.0),
        // The discrete maximum principle: no particle falls below T_inf (heat flows from
        // hot to cold only).
        MetricRow::info(
            variant,
            "min_rise",
            temp.iter().fold(f64::INFINITY, |m, t| m.min(t - p.t_inf)),
            "K",
        ),
        MetricRow::info(variant, "max_speed", observe::max_speed(&sp), "m/s"),
        MetricRow::info(
            variant,
            "max_density_error",
            observe::max_density_error(&sp, p.rho0),
            "1",
        ),
        MetricRow::info(variant, "time_step", dt, "s"),
        MetricRow::info(
            variant,
            "time_step_over_thermal_limit",
            dt / dt_thermal,
            "1",
        ),
        MetricRow::info(
            variant,
            "governing_limit_is_thermal",
            f64::from(u8::from(limit == DtLimit::Thermal)),
            "1",
        ),
        MetricRow::info(
            variant,
            "steps_thermal_limit",
            count_of(DtLimit::Thermal),
            "1",
        ),
        MetricRow::info(
            variant,
            "steps_acoustic_limit",
            count_of(DtLimit::Acoustic),
            "1",
        ),
        MetricRow::info(
            variant,
            "steps_end_time_clip",
            count_of(DtLimit::EndTime),
            "1",
        ),
    ]);

    // Plots.
    let um = 1.0e6;
    let ms = 1.0e3;
    let mut plots = Vec::new();
    let x_max = extent.min(4.0 * a.width2(p.end_time).sqrt());
    let mut chart = LineChart::new(
        format!(
            "Temperature along y = 0, {variant}, s0/dx = {}",
            p.s0_over_dx
        ),
        "x (um)",
        "T (K)",
    );
    chart.legend = Legend::UpperRight;
    chart.x_range = Some((-x_max * um, x_max * um));
    let dense = 400;
    for (t, prof) in &profiles {
        let label_t = format!("t = {:.3} ms", t * ms);
        // At most about 125 dots a curve, so that the analytic line shows between them; the
        // centre particle is always one.
        let shown: Vec<(f64, f64)> = prof
            .iter()
            .copied()
            .filter(|(x, _)| x.abs() <= x_max)
            .collect();
        let stride = shown.len().div_ceil(125).max(1);
        let mid = shown
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.0.abs().total_cmp(&b.1.0.abs()))
            .map_or(0, |(k, _)| k);
        let every = if stride > 1 {
            format!(" (one particle in {stride})")
        } else {
            String::new()
        };
        chart.add(Series::new(
            format!("SPH{every}, {label_t}"),
            shown
                .iter()
                .enumerate()
                .filter(|(k, _)| k.abs_diff(mid) % stride == 0)
                .map(|(_, &(x, v))| (x * um, v))
                .collect(),
            Mark::Dots,
        ));
        chart.add(Series::new(
            format!("analytic, {label_t}"),
            (0..=dense)
                .map(|k| {
                    let x = -x_max + 2.0 * x_max * k as f64 / dense as f64;
                    (x * um, a.t(Vec2::new(x, 0.0), *t))
                })
                .collect(),
            Mark::Dashed,
        ));
    }
    crate::plot::colour_by_time(&mut chart.series);
    chart.save(&ctx.out.join("temperature_profile.png"))?;
    plots.push("temperature_profile.png".to_string());

    let mut err = LineChart::new(
        format!(
            "SPH minus analytic along y = 0, {variant}, s0/dx = {}",
            p.s0_over_dx
        ),
        "x (um)",
        "T - T_analytic (K)",
    );
    err.x_range = Some((-extent * um, extent * um));
    for (t, prof) in profiles.iter().filter(|(t, _)| *t > tol) {
        err.add(Series::new(
            format!("t = {:.3} ms", t * ms),
            prof.iter()
                .map(|&(x, v)| (x * um, v - a.t(Vec2::new(x, 0.0), *t)))
                .collect(),
            Mark::LineDots,
        ));
    }
    err.add(Series::new(
        "zero",
        vec![(-extent * um, 0.0), (extent * um, 0.0)],
        Mark::Dashed,
    ));
    crate::plot::colour_by_time(&mut err.series);
    err.save(&ctx.out.join("profile_error.png"))?;
    plots.push("profile_error.png".to_string());

    let mut hist = LineChart::new(
        format!(
            "Peak rise at the centre, {variant}, s0/dx = {}",
            p.s0_over_dx
        ),
        "time (ms)",
        "T(0, t) - T_inf (K)",
    );
    hist.legend = Legend::UpperRight;
    hist.y_range = Some((0.0, 1.05 * p.amplitude));
    hist.add(Series::new(
        "SPH, centre particle",
        peak.iter().map(|&(t, v)| (t * ms, v)).collect(),
        Mark::Dots,
    ));
    hist.add(Series::new(
        "analytic A s0^2 / (s0^2 + 4 alpha t)",
        (0..=dense)
            .map(|k| {
                let t = p.end_time * k as f64 / dense as f64;
                (t * ms, a.peak_rise(t))
            })
            .collect(),
        Mark::Dashed,
    ));
    hist.save(&ctx.out.join("peak_rise.png"))?;
    plots.push("peak_rise.png".to_string());

    let map = ParticleMap {
        title: format!(
            "T - T_analytic at t = {:.3} ms, {variant}, s0/dx = {}",
            t_end * ms,
            p.s0_over_dx
        ),
        field_label: "T - T_a (K)".into(),
        particles: (0..sp.len())
            .map(|i| ((sp.pos[i].x, sp.pos[i].y), temp[i] - a.t(sp.pos[i], t_end)))
            .collect(),
        walls: Vec::new(),
        range: None,
        length_unit: (1.0e-6, "um"),
        arrows: Vec::new(),
        radius: match 2 * n + 1 {
            k if k > 150 => 1,
            k if k > 80 => 2,
            _ => 3,
        },
    };
    map.save(&ctx.out.join("error_field.png"))?;
    plots.push("error_field.png".to_string());

    let table = "profiles.csv";
    {
        let mut w = csv::Writer::from_path(ctx.out.join(table)).map_err(anyhow::Error::from)?;
        w.write_record(["time_s", "x_m", "temperature_K", "temperature_analytic_K"])
            .map_err(anyhow::Error::from)?;
        let f = crate::metrics::fmt_num;
        for (t, prof) in &profiles {
            for &(x, v) in prof {
                w.write_record([f(*t), f(x), f(v), f(a.t(Vec2::new(x, 0.0), *t))])
                    .map_err(anyhow::Error::from)?;
            }
        }
        w.flush().map_err(anyhow::Error::from)?;
    }

    Ok(CaseOutput {
        metrics,
        timeseries: ts,
        runs: vec![RunStats {
            variant: variant.into(),
            particles: sp.len(),
            steps,
            wall_time: wall,
        }],
        plots,
        tables: vec![table.to_string()],
        ..Default::default()
    })
}
