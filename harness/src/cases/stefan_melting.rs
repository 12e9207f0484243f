//! `stefan-melting`: the one-phase Stefan problem (Neumann's solution) on a slab at rest.
//!
//! Material at its melting temperature fills y < 0; from t = 0 its top is held at T_w > T_m by
//! three layers of Dirichlet walls. The melt front goes down as s(t) = 2 lambda sqrt(alpha t),
//! lambda the root of lambda exp(lambda^2) erf(lambda) = St / sqrt(pi), St = c_p (T_w - T_m) /
//! L_m, and the liquid's temperature is T_w - (T_w - T_m) erf(y / (2 sqrt(alpha t))) / erf(lambda)
//! ([`crate::analytic::stefan_lambda`]); constant k, rho, c_p in both phases.
//!
//! The model melts over a band [T_m - dT/2, T_m + dT/2] whose apparent heat capacity
//! c_p + L_m / dT carries the latent heat; the solver steps the enthalpy and inverts it
//! ([`meltsph::thermal`]), so a step cannot jump over the band however narrow it is. The
//! material starts at the solidus T_m - dT/2 (at T_m it would be half melted): it takes
//! L_m + c_p dT to melt fully, c_p dT / L_m = St dT / (T_w - T_m) more than the sharp front,
//! which the default band, 1 % of T_w - T_m, keeps at 1 % of St.
//!
//! **The front** is the melted thickness of the column, dx times the sum of the particles'
//! liquid fractions ([`crate::slab::liquid_depth`]): it moves with the latent heat each
//! particle has taken, also in the band=1K variant whose band is a quarter of a degree per
//! particle; the depth of the deepest melted particle would move in steps of dx.
//!
//! Variants `St=0.1`, `St=0.5`, `St=1` (band 1 % of T_w - T_m) and `band=1K` (St = 1, a band of
//! 1 K, a quarter of its St=1 band), each run until the exact front is `front_depth` deep, with
//! the paper's Dirichlet layers at T_w; the same four with `-image` hold the top by image walls
//! ([`crate::slab::HeldWalls::Image`]), which put T_w on y = 0 instead of dx/2 above it.

use meltsph::Physics;
use meltsph::Simulation;
use meltsph::phase::PhaseChange;
use meltsph::physics::{Conduction, Property};
use meltsph::property::Piece;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::analytic::{stefan_lambda, stefan_temperature};
use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, Series};
use crate::report::{ReportSpec, Sweep};
use crate::scenes::drive_leg;
use crate::slab::{self, HeldWalls, SlabLayout};

case_params! {
    /// Parameters of the melting slab (constant properties of the order of a titanium alloy).
    pub struct StefanMeltingParams {
        /// Particle spacing dx (2 um: the front ends 40 dx deep).
        dx: f64 = 2.0e-6, "m", Allowed::open_closed(0.0, 1.0e-4);
        /// Stefan numbers of the St variants.
        stefan_numbers: Vec<f64> = vec![0.1, 0.5, 1.0], "1", Allowed::closed(0.01, 10.0);
        /// Band dT of the St variants over T_w - T_m.
        band_fraction: f64 = 0.01, "1", Allowed::open_closed(0.0, 0.5);
        /// Band of the narrow-band variant (`band=1K`).
        narrow_band: f64 = 1.0, "K", Allowed::positive();
        /// Stefan number of the narrow-band variant.
        narrow_band_stefan: f64 = 1.0, "1", Allowed::closed(0.01, 10.0);
        /// Run the narrow-band variant.
        run_narrow_band: bool = true, "-", Allowed::Any;
        /// Walls of the held top: the paper's layers at T_w (the variants named by St and band), image walls (the same names with `-image`), or both.
        held_walls: Vec<HeldWalls> = HeldWalls::ALL.to_vec(), "-", Allowed::OneOf(HeldWalls::NAMES);
        /// Depth of the exact front at the end (sets the end time of each variant).
        front_depth: f64 = 80.0e-6, "m", Allowed::positive();
        /// Samples of the time series per variant.
        samples: f64 = 100.0, "1", Allowed::closed(4.0, 10000.0);
        /// Melting temperature T_m (the middle of the band).
        melting_temperature: f64 = 1900.0, "K", Allowed::positive();
        /// Latent heat of fusion L_m.
        latent_heat: f64 = 2.86e5, "J/kg", Allowed::positive();
        /// Thermal conductivity k.
        conductivity: f64 = 20.0, "W/(m K)", Allowed::positive();
        /// Specific heat capacity c_p.
        heat_capacity: f64 = 700.0, "J/(kg K)", Allowed::positive();
        /// Density rho0.
        rho0: f64 = 4000.0, "kg/m^3", Allowed::positive();
        /// Artificial speed of sound (the slab does not move).
        c0: f64 = 0.1, "m/s", Allowed::positive();
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 4.0e-6}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx": 1.0e-6}),
    }
}

/// The case.
pub fn case() -> CaseDef<StefanMeltingParams> {
    CaseDef {
        id: "stefan-melting",
        description: "the one-phase Stefan problem: a slab at T_m melting from a held top, front against Neumann's 2 lambda sqrt(alpha t)",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The report's view: the front's error; the convergence study halves dx.
pub const REPORT: ReportSpec =
    ReportSpec::new("front_position_error", "wall_time_s").convergence(Sweep::Param {
        key: "dx",
        quick: &[8.0e-6, 4.0e-6],
        standard: &[8.0e-6, 4.0e-6, 2.0e-6],
        full: &[8.0e-6, 4.0e-6, 2.0e-6, 1.0e-6],
    });

fn layout(p: &StefanMeltingParams, tw: f64, held_walls: HeldWalls) -> SlabLayout {
    SlabLayout {
        dx: p.dx,
        columns: 4,
        rows: ((1.25 * p.front_depth / p.dx).ceil() as usize).saturating_add(3),
        mirror_left: true,
        mirror_right: true,
        held_top: Some(tw),
        held_walls,
    }
}

fn scene_particles(p: &StefanMeltingParams) -> f64 {
    layout(p, 0.0, HeldWalls::Layers).particle_count() as f64
}

/// (t, front depth) samples of a run.
type Front = Vec<(f64, f64)>;

/// One variant: its name, St, band and held walls.
struct Variant {
    name: String,
    st: f64,
    band: f64,
    walls: HeldWalls,
}

fn variants(p: &StefanMeltingParams) -> Vec<Variant> {
    let dtw = |st: f64| st * p.latent_heat / p.heat_capacity;
    let mut bands: Vec<(String, f64, f64)> = p
        .stefan_numbers
        .iter()
        .map(|&st| (format!("St={st}"), st, p.band_fraction * dtw(st)))
        .collect();
    if p.run_narrow_band {
        bands.push((
            format!("band={}K", p.narrow_band),
            p.narrow_band_stefan,
            p.narrow_band,
        ));
    }
    let mut v = Vec::new();
    for &walls in &p.held_walls {
        for (name, st, band) in &bands {
            let suffix = match walls {
                HeldWalls::Layers => "",
                HeldWalls::Image => "-image",
            };
            v.push(Variant {
                name: format!("{name}{suffix}"),
                st: *st,
                band: *band,
                walls,
            });
        }
    }
    v
}

fn run(p: &StefanMeltingParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut out = CaseOutput {
        timeseries: TimeSeries::new(&[
            "front_m",
            "front_exact_m",
            "deepest_melted_m",
            "energy_balance_error_1",
        ]),
        ..Default::default()
    };
    let mut fronts: Vec<(Variant, Front)> = Vec::new();
    for v in variants(p) {
        let r = run_variant(p, &v, ctx, &mut out);
        if let Some(f) = out.keep_going(r)? {
            fronts.push((v, f));
        }
    }
    let mut plots = Vec::new();
    for walls in HeldWalls::ALL {
        let of_walls: Vec<&(Variant, Front)> =
            fronts.iter().filter(|(v, _)| v.walls == walls).collect();
        if !of_walls.is_empty() {
            plots.push(front_chart(p, walls, &of_walls, ctx)?);
        }
    }
    if !fronts.is_empty() {
        plots.push(lag_chart(p, &fronts, ctx)?);
    }
    for (k, name) in plots.into_iter().enumerate() {
        out.plots.insert(k, name);
    }
    Ok(out)
}

/// The colour of a variant: by Stefan number, the narrow band in its own colour.
fn colour_of(v: &Variant, p: &StefanMeltingParams) -> plotters::style::RGBColor {
    let palette = &crate::plot::PALETTE;
    let k = if v.name.starts_with("band=") {
        p.stefan_numbers.len()
    } else {
        p.stefan_numbers
            .iter()
            .position(|&st| st == v.st)
            .unwrap_or(0)
    };
    palette[k % palette.len()]
}

/// The front against sqrt(t) of the variants held by `walls`, with Neumann's lines (one per
/// Stefan number).
fn front_chart(
    p: &StefanMeltingParams,
    walls: HeldWalls,
    fronts: &[&(Variant, Front)],
    ctx: &RunContext,
) -> Result<String, CaseError> {
    let alpha = p.conductivity / (p.rho0 * p.heat_capacity);
    let um = 1.0e6;
    let held = match walls {
        HeldWalls::Layers => "the paper's Dirichlet layers",
        HeldWalls::Image => "image walls",
    };
    let mut chart = LineChart::new(
        format!("Melt front, top held by {held}, dx = {} um", p.dx * um),
        "sqrt(t) (s^0.5)",
        "front depth (um)",
    );
    chart.legend = Legend::LowerRight;
    let mut drawn: Vec<f64> = Vec::new();
    for (v, f) in fronts {
        let colour = colour_of(v, p);
        chart.add(
            Series::new(
                format!("SPH, {}", v.name),
                f.iter().map(|&(t, s)| (t.sqrt(), s * um)).collect(),
                Mark::Dots,
            )
            .color(colour),
        );
        if drawn.contains(&v.st) {
            continue;
        }
        drawn.push(v.st);
        let lambda = stefan_lambda(v.st);
        let t_max = f.last().map_or(0.0, |x| x.0);
        chart.add(
            Series::new(
                format!("Neumann, St = {} (lambda = {lambda:.4})", v.st),
                vec![
                    (0.0, 0.0),
                    (t_max.sqrt(), 2.0 * lambda * (alpha * t_max).sqrt() * um),
                ],
                Mark::Dashed,
            )
            .color(colour),
        );
    }
    let name = match walls {
        HeldWalls::Layers => "front_vs_sqrt_time.png".to_string(),
        HeldWalls::Image => "front_vs_sqrt_time_image.png".to_string(),
    };
    chart.save(&ctx.out.join(&name))?;
    Ok(name)
}

/// How far the front lags Neumann's (in dx) against the time over the run's length, every
/// variant: the paper's layers (dots) lag by half a spacing, image walls (line) by a few
/// hundredths.
fn lag_chart(
    p: &StefanMeltingParams,
    fronts: &[(Variant, Front)],
    ctx: &RunContext,
) -> Result<String, CaseError> {
    let alpha = p.conductivity / (p.rho0 * p.heat_capacity);
    let mut chart = LineChart::new(
        format!(
            "Front lag behind Neumann's solution, dx = {} um",
            p.dx * 1.0e6
        ),
        "t / t_end (1)",
        "(s_exact - s) / dx (1)",
    );
    chart.legend = Legend::Auto;
    for (v, f) in fronts {
        let lambda = stefan_lambda(v.st);
        let t_end = f.last().map_or(1.0, |x| x.0);
        let mark = match v.walls {
            HeldWalls::Layers => Mark::Dots,
            HeldWalls::Image => Mark::Line,
        };
        chart.add(
            Series::new(
                v.name.clone(),
                f.iter()
                    .filter(|&&(t, _)| t > 0.0)
                    .map(|&(t, s)| (t / t_end, (2.0 * lambda * (alpha * t).sqrt() - s) / p.dx))
                    .collect(),
                mark,
            )
            .color(colour_of(v, p)),
        );
    }
    let name = "front_lag.png".to_string();
    chart.save(&ctx.out.join(&name))?;
    Ok(name)
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values), the front (time, depth), the largest relative front error over the samples with
/// the exact front at least 10 dx deep, and the column's profiles at a quarter of the run and
/// at its end (time, profile).
#[derive(Default, Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    front: Vec<(f64, f64)>,
    max_error: f64,
    profiles: Vec<(f64, Vec<(f64, f64)>)>,
}

fn run_variant(
    p: &StefanMeltingParams,
    v: &Variant,
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<Vec<(f64, f64)>, CaseError> {
    let variant = v.name.as_str();
    let dx = p.dx;
    let alpha = p.conductivity / (p.rho0 * p.heat_capacity);
    let tm = p.melting_temperature;
    let tw = tm + v.st * p.latent_heat / p.heat_capacity;
    let lambda = stefan_lambda(v.st);
    let end_time = (p.front_depth / (2.0 * lambda)).powi(2) / alpha;
    let output_dt = end_time / p.samples;
    let front_exact = |t: f64| 2.0 * lambda * (alpha * t).sqrt();

    let phase = PhaseChange::new(tm, v.band, p.latent_heat);
    let lay = layout(p, tw, v.walls);
    let particles = lay.build(p.rho0, phase.solidus, Some(&phase));
    let mut physics = Physics::new(dx, p.rho0, p.c0);
    let mut conduction = Conduction::constant(p.conductivity, p.heat_capacity);
    conduction.heat_capacity = apparent_heat_capacity(p.heat_capacity, &phase, tw);
    physics.conduction = Some(conduction);
    physics.phase = Some(phase.clone());
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;

    let x = 0.5 * dx;
    let tol = 1e-6 * output_dt;
    let mut leg = ctx.begin_leg(variant, &mut sim, Record::default())?;
    let driven = drive_leg(
        &mut sim,
        &mut leg,
        end_time,
        output_dt,
        ctx,
        |_, _| {},
        slab::thermal_fields,
        |s, rec| {
            let t = s.time();
            let sp = s.particles();
            let f = slab::liquid_depth(sp, &phase, x, dx);
            let fe = front_exact(t);
            let eb = s.energy_balance().map_or(f64::NAN, |b| b.error());
            rec.rows
                .push((t, vec![f, fe, slab::melt_depth(sp, &phase), eb]));
            rec.front.push((t, f));
            if fe >= 10.0 * dx {
                rec.max_error = rec.max_error.max((f - fe).abs() / fe);
            }
            if [0.25, 1.0]
                .iter()
                .any(|&k| (t - (k * p.samples).round() * output_dt).abs() <= tol)
            {
                rec.profiles.push((t, slab::column(sp, x, dx)));
            }
        },
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record {
        rows,
        front,
        max_error,
        profiles,
    } = leg.record;
    out.timeseries.push_rows(variant, rows);
    let (steps, wall) = driven?;

    // lambda by least squares of s = 2 lambda sqrt(alpha t) over the samples with the exact
    // front at least 10 dx deep.
    let resolved: Vec<(f64, f64)> = front
        .iter()
        .copied()
        .filter(|&(t, _)| front_exact(t) >= 10.0 * dx)
        .collect();
    let lambda_measured = resolved.iter().map(|&(t, s)| s * t.sqrt()).sum::<f64>()
        / (2.0 * alpha.sqrt() * resolved.iter().map(|&(t, _)| t).sum::<f64>());
    let balance = sim.energy_balance().expect("heat transfer is on");
    let stored_latent = meltsph::thermal::latent_heat(sim.particles(), &phase);
    let t_end = sim.time();
    let liquid_profile_error = {
        let col = slab::column(sim.particles(), x, dx);
        let s_end = front_exact(t_end);
        let (mut num, mut den) = (0.0, 0.0);
        for &(d, t) in col.iter().filter(|&&(d, _)| d < s_end - dx) {
            let e = stefan_temperature(tw, tm, alpha, lambda, d, t_end);
            num += (t - e).powi(2);
            den += (e - tm).powi(2);
        }
        (num / den).sqrt()
    };
    out.metrics.extend([
        MetricRow::info(variant, "completed", 1.0, "1").with_reference(1.0),
        MetricRow::info(variant, "dx", dx, "m"),
        MetricRow::info(variant, "stefan_number", v.st, "1"),
        MetricRow::info(variant, "band", v.band, "K"),
        MetricRow::info(variant, "held_temperature", tw, "K"),
        MetricRow::info(variant, "end_time", end_time, "s"),
        MetricRow::info(variant, "front_position_error", max_error, "1"),
        MetricRow::info(variant, "lambda_measured", lambda_measured, "1").with_reference(lambda),
        MetricRow::info(variant, "lambda_exact", lambda, "1"),
        MetricRow::info(
            variant,
            "front_at_end",
            slab::liquid_depth(sim.particles(), &phase, x, dx),
            "m",
        ),
        MetricRow::info(variant, "front_exact_at_end", front_exact(t_end), "m"),
        MetricRow::info(
            variant,
            "liquid_profile_l2_error",
            liquid_profile_error,
            "1",
        ),
        MetricRow::info(variant, "energy_balance_error", balance.error(), "1"),
        MetricRow::info(
            variant,
            "dirichlet_heat_in",
            -balance.audit.dirichlet,
            "J/m",
        ),
        MetricRow::info(variant, "stored_energy", balance.stored, "J/m"),
        MetricRow::info(variant, "stored_latent_heat", stored_latent, "J/m"),
    ]);
    out.runs.push(RunStats {
        variant: variant.into(),
        particles: sim.particles().len(),
        steps,
        wall_time: wall,
    });

    // The column against Neumann's profile at a quarter of the run and at the end.
    let um = 1.0e6;
    let ms = 1.0e3;
    let mut chart = LineChart::new(
        format!("Temperature of the column, {variant}, dx = {} um", dx * um),
        "depth below the held top (um)",
        "T (K)",
    );
    chart.legend = Legend::UpperRight;
    chart.x_range = Some((0.0, 1.2 * p.front_depth * um));
    for (t, c) in &profiles {
        let label = format!("t = {:.3} ms", t * ms);
        chart.add(Series::new(
            format!("SPH, {label}"),
            c.iter().map(|&(d, v)| (d * um, v)).collect(),
            Mark::Dots,
        ));
        let n = 300;
        chart.add(Series::new(
            format!("Neumann, {label}"),
            (0..=n)
                .map(|k| {
                    let d = 1.2 * p.front_depth * k as f64 / n as f64;
                    (d * um, stefan_temperature(tw, tm, alpha, lambda, d, *t))
                })
                .collect(),
            Mark::Dashed,
        ));
    }
    crate::plot::colour_by_time(&mut chart.series);
    let name = format!("temperature_profile_{}.png", variant.replace('=', "_"));
    chart.save(&ctx.out.join(&name))?;
    out.plots.push(name);
    Ok(front)
}

/// The apparent heat capacity of the band: c_p below the solidus and above the liquidus,
/// c_p + L_m / dT between, over [0 K, T_w + 1000 K].
fn apparent_heat_capacity(cp: f64, phase: &PhaseChange, tw: f64) -> Property {
    let piece = |from: f64, a: f64| Piece {
        from,
        a,
        b: 0.0,
        t0: 0.0,
    };
    let band = phase.liquidus - phase.solidus;
    Property::from_pieces(
        vec![
            piece(0.0, cp),
            piece(phase.solidus, cp + phase.latent_heat / band),
            piece(phase.liquidus, cp),
        ],
        tw + 1000.0,
    )
    .expect("ascending pieces with finite values")
}
