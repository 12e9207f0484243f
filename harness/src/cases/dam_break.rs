//! `dam-break`: the classic 2D collapse of a water column a x 2a in a tank 4a long, against
//! the surge-front measurements of Martin & Moyce (1952) and Koshizuka & Oka (1996).
//!
//! The front Z is the largest x of the fluid plus dx/2 (the edge of the front particle's
//! cell; Z = a at t = 0), measured from the closed wall, compared as Z/a against
//! T = t sqrt(2 g / a) for 0.8 <= T <= 3 (before the front reaches the far wall at Z = 4a).

use meltsph::physics::{ArtificialViscosity, DensityDiffusion, TensileCorrection, Viscosity, Xsph};
use meltsph::{KernelKind, Kind, Physics, Simulation, Vec2, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::conservation::Books;
use crate::consistency::{self, Checked};
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::report::{ReportSpec, Sweep};
use crate::scenes::{drive_leg, no_fields, water_in_tank};
use crate::shifted::{self, ShiftingRun};

case_params! {
    /// Parameters of the dam break.
    pub struct DamBreakParams {
        /// Initial particle spacing (a/50 by default).
        dx: f64 = 0.00292, "m", Allowed::open_closed(0.0, 0.05);
        /// Column width a (Koshizuka & Oka: 0.146 m); the column is a x 2a, the tank 4a long.
        a: f64 = 0.146, "m", Allowed::positive();
        /// Simulated time (T = 3 at the default a).
        end_time: f64 = 0.2589, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 0.002, "s", Allowed::positive();
        /// Reference density rho0.
        rho0: f64 = 1000.0, "kg/m^3", Allowed::positive();
        /// Artificial speed of sound c0 (about 12 times the largest speed sqrt(2 g 2a)).
        c0: f64 = 20.0, "m/s", Allowed::positive();
        /// Dynamic viscosity mu (water).
        mu: f64 = 1.0e-3, "Pa s", Allowed::non_negative();
        /// delta-SPH coefficient delta (Eq. 4); 0 switches the term off.
        delta: f64 = 0.1, "1", Allowed::closed(0.0, 1.0);
        /// XSPH coefficient epsilon; 0 switches XSPH off.
        xsph: f64 = 0.0, "1", Allowed::closed(0.0, 1.0);
        /// Monaghan's tensile correction on or off.
        tensile_correction: bool = false, "-", Allowed::Any;
        /// Kernel function (Wendland C2: the cubic spline at h = 1.5 dx re-arranges a compressed lattice, see the hydrostatic case).
        kernel: KernelKind = KernelKind::WendlandC2, "-", Allowed::OneOf(&["cubic-spline", "wendland-c2"]);
        /// Artificial viscosity alpha (Monaghan 1992; not in the paper); 0 switches it off.
        alpha: f64 = 0.0, "1", Allowed::closed(0.0, 1.0);
        /// Gravitational acceleration g.
        gravity: f64 = 9.81, "m/s^2", Allowed::positive();
        /// Lower end of the compared range of T = t sqrt(2g/a).
        t_star_min: f64 = 0.8, "1", Allowed::non_negative();
        /// Upper end of the compared range of T.
        t_star_max: f64 = 3.0, "1", Allowed::positive();
        /// Largest delay of the simulation against Martin & Moyce searched for (their gate-removal time, in units of T).
        max_shift: f64 = 0.35, "1", Allowed::non_negative();
        /// Stop when the density error passes this (a sanity limit: the impact on the far wall at T = 3 compresses the front by about u/c0 ~ 13 %).
        density_error_limit: f64 = 0.3, "1", Allowed::open_closed(0.0, 1.0);
        /// Shifting variants (Eqs. 49-53, issue 13): at the scene's alpha_s, at half and at twice it.
        shifting: Vec<ShiftingRun> = ShiftingRun::ALL.to_vec(), "-", Allowed::OneOf(ShiftingRun::NAMES);
        /// Mach number of the flow that sets alpha_s = Ma (Sun et al. 2017): the largest speed sqrt(2 g 2a) = 2.4 m/s over c0 = 20 m/s at the defaults.
        shifting_mach: f64 = 0.12, "1", Allowed::open_closed(0.0, 1.0);
        /// Barrier forces (Eqs. 54-55) with the shifting variants.
        shifting_barrier: bool = false, "-", Allowed::Any;
    }
    check = consistency;
}

/// The consistency check: the spacing against half the column's width, and the sound speed
/// against the speed of a fall from the column's height, sqrt(2 g 2a) (the surge front's
/// scale).
fn consistency(p: &DamBreakParams) -> Checked {
    consistency::body_resolution(
        p.dx,
        0.5 * p.a,
        &format!("half the column's width, a / 2 = {} m", 0.5 * p.a),
    )?;
    let u = (2.0 * p.gravity * 2.0 * p.a).sqrt();
    Ok(
        consistency::sound_speed(p.c0, u, "sqrt(2 g H), H = 2a", p.density_error_limit)
            .into_iter()
            .collect(),
    )
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 0.0073}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx": 0.00146}),
    }
}

/// The case.
pub fn case() -> CaseDef<DamBreakParams> {
    CaseDef {
        id: "dam-break",
        description: "2D dam break (column a x 2a): surge front against Martin & Moyce (1952) and Koshizuka & Oka (1996)",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The particles of [`scene`]: the column a x 2a and the walls of the tank 4a x 3a.
fn scene_particles(p: &DamBreakParams) -> f64 {
    crate::size::lattice(p.a, 2.0 * p.a, p.dx)
        + crate::size::tank_walls(4.0 * p.a, 3.0 * p.a, p.dx, 3, true)
}

/// The report's view of the case: the error is the front error against Martin & Moyce after
/// the best delay; the convergence study runs a/10, a/15, a/20 and a/30 at the standard
/// profile (a/10 and a/15 at quick). The error is against an experiment, within its scatter:
/// it is not expected to go to zero with dx.
pub const REPORT: ReportSpec =
    ReportSpec::new("front_error_vs_martin_moyce_shifted", "wall_time_s").convergence(
        Sweep::Param {
            key: "dx",
            quick: &[0.0146, 0.00973],
            standard: &[0.0146, 0.00973, 0.0073, 0.00487],
            full: &[0.0146, 0.0073, 0.00487, 0.00292, 0.00146],
        },
    );

/// Linear interpolation of a time series at `t` (None outside its range).
pub fn interpolate(series: &[(f64, f64)], t: f64) -> Option<f64> {
    let k = series.windows(2).position(|w| w[0].0 <= t && t <= w[1].0)?;
    let (a, b) = (series[k], series[k + 1]);
    let f = if b.0 > a.0 {
        (t - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(a.1 + f * (b.1 - a.1))
}

/// The comparison of `sim` (T, Z/a) with the data points in [t_lo, t_hi], the simulation
/// delayed by `shift` (its T + shift compared with the data's T).
struct Comparison {
    /// Mean of |Z - Z_data| / Z_data (infinite when no point is compared).
    error: f64,
    /// Mean of (Z - Z_data) / Z_data: positive when the simulation leads (NaN when no point).
    lead: f64,
    /// Data points compared (those the simulated series covers).
    points: usize,
    /// Data points in [t_lo, t_hi].
    in_range: usize,
}

fn compare(
    sim: &[(f64, f64)],
    data: &[(f64, f64)],
    t_lo: f64,
    t_hi: f64,
    shift: f64,
) -> Comparison {
    let (mut abs, mut signed, mut n, mut in_range) = (0.0, 0.0, 0, 0);
    for &(t, z) in data.iter().filter(|d| d.0 >= t_lo && d.0 <= t_hi) {
        in_range += 1;
        if let Some(zs) = interpolate(sim, t - shift) {
            abs += (zs - z).abs() / z;
            signed += (zs - z) / z;
            n += 1;
        }
    }
    let mean = |x: f64, empty: f64| if n > 0 { x / n as f64 } else { empty };
    Comparison {
        error: mean(abs, f64::INFINITY),
        lead: mean(signed, f64::NAN),
        points: n,
        in_range,
    }
}

/// The scene: the column a x 2a against the left wall of an open tank 4a x 3a.
pub fn scene(p: &DamBreakParams) -> (meltsph::Particles, Physics) {
    let a = p.a;
    let particles = water_in_tank(
        p.dx,
        Vec2::zeros(),
        Vec2::new(a, 2.0 * a),
        Vec2::zeros(),
        Vec2::new(4.0 * a, 3.0 * a),
        p.rho0,
        p.c0,
        p.gravity,
    );
    let mut physics = Physics::new(p.dx, p.rho0, p.c0);
    physics.kernel = p.kernel;
    physics.gravity = Vec2::new(0.0, -p.gravity);
    physics.viscosity = (p.mu > 0.0).then_some(Viscosity::Constant { mu: p.mu });
    physics.artificial_viscosity =
        (p.alpha > 0.0).then_some(ArtificialViscosity { alpha: p.alpha });
    physics.density_diffusion = (p.delta > 0.0).then_some(DensityDiffusion::hydrostatic(p.delta));
    physics.xsph = (p.xsph > 0.0).then_some(Xsph { eps: p.xsph });
    physics.tensile_correction = p.tensile_correction.then(TensileCorrection::default);
    physics.density_error_limit = Some(p.density_error_limit);
    (particles, physics)
}

/// The variant without shifting.
const BASE: &str = "delta-sph";

/// One run of the dam break: its rows, its front curve (T, Z/a), the best delay against
/// Martin & Moyce and the pressure snapshots at T = 1, 2, 3.
struct Outcome {
    metrics: Vec<MetricRow>,
    stats: RunStats,
    curve: Vec<(f64, f64)>,
    best_shift: f64,
    snapshots: Vec<(f64, f64, meltsph::Particles)>,
}

fn run(p: &DamBreakParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let a = p.a;
    let mm = ctx
        .reference
        .table("martin-moyce-1952.csv")?
        .points("t_star", "z_over_a")?;
    let ko = ctx
        .reference
        .table("koshizuka-oka-1996.csv")?
        .points("t_star", "z_over_a")?;
    let mut ts = TimeSeries::new(&[
        "kinetic_energy_J_per_m",
        "max_density_error_rel",
        "front_position_m",
        "t_star_1",
        "front_z_over_a_1",
    ]);
    let mut out = CaseOutput::default();
    let base = run_variant(p, None, &mm, &ko, ctx, &mut ts)?;
    let mut shifted_runs = Vec::new();
    for &run in &p.shifting {
        if let Some(o) = out.keep_going(run_variant(p, Some(run), &mm, &ko, ctx, &mut ts))? {
            shifted_runs.push((run, o));
        }
    }
    let of = |r: ShiftingRun| shifted_runs.iter().find(|(k, _)| *k == r).map(|(_, o)| o);
    let mut changes = Vec::new();
    if let Some(on) = of(ShiftingRun::Nominal) {
        // The surge front against the run without shifting: the largest |dZ| / Z over the
        // compared range of T (the front gates' measure), and the volume.
        changes.push(MetricRow::info(
            ShiftingRun::Nominal.variant(BASE),
            "front_change",
            front_change(&on.curve, &base.curve, p.t_star_min, p.t_star_max),
            "1",
        ));
        changes.extend(shifted::change_rows(
            &on.metrics,
            &base.metrics,
            &["volume"],
            true,
        ));
        for r in [ShiftingRun::Half, ShiftingRun::Double] {
            if let Some(o) = of(r) {
                changes.extend(shifted::change_rows(&o.metrics, &on.metrics, GATED, false));
            }
        }
    }

    let mut plots = Vec::new();
    let mut chart = LineChart::new(
        format!("Dam break surge front (a = {a} m, dx = a/{:.0})", a / p.dx),
        "T = t sqrt(2g/a) (1)",
        "Z / a (1)",
    );
    chart.x_range = Some((0.0, p.end_time * t_scale(p) + 0.05));
    chart.y_range = Some((0.9, 4.1));
    chart.legend = Legend::UpperLeft;
    chart.add(Series::new(
        "SPH (this code)",
        base.curve.clone(),
        Mark::Line,
    ));
    chart.add(
        Series::new(
            format!(
                "SPH delayed by {:.3} (best fit to Martin & Moyce)",
                base.best_shift
            ),
            base.curve
                .iter()
                .map(|&(t, z)| (t + base.best_shift, z))
                .collect(),
            Mark::Dashed,
        )
        .color(plotters::style::RGBColor(240, 170, 120)),
    );
    if let Some(on) = of(ShiftingRun::Nominal) {
        chart.add(Series::new(
            "SPH with shifting (Eqs. 49-53)",
            on.curve.clone(),
            Mark::Dashed,
        ));
    }
    chart.add(Series::new(
        "Martin & Moyce (1952), experiment",
        mm.clone(),
        Mark::Circles,
    ));
    chart.add(Series::new(
        "Koshizuka & Oka (1996), experiment",
        ko.clone(),
        Mark::Triangles,
    ));
    chart.save(&ctx.out.join("surge_front.png"))?;
    plots.push("surge_front.png".to_string());

    for (tstar, t, snap) in &base.snapshots {
        let name = format!("pressure_T{tstar:.0}.png");
        let map = ParticleMap {
            title: format!("Pressure at T = {tstar:.1} (t = {t:.4} s)"),
            field_label: "p (Pa)".into(),
            particles: (0..snap.len())
                .filter(|&i| snap.kind[i] == Kind::Fluid)
                .map(|i| ((snap.pos[i].x, snap.pos[i].y), snap.pressure[i]))
                .collect(),
            walls: (0..snap.len())
                .filter(|&i| snap.kind[i] == Kind::Wall)
                .map(|i| (snap.pos[i].x, snap.pos[i].y))
                .collect(),
            range: Some((0.0, 2.0 * p.rho0 * p.gravity * a)),
            length_unit: (1.0, "m"),
            arrows: Vec::new(),
            radius: if a / p.dx > 60.0 { 1 } else { 2 },
        };
        map.save(&ctx.out.join(&name))?;
        plots.push(name);
    }

    out.metrics.extend(base.metrics);
    out.runs.push(base.stats);
    for (_, o) in shifted_runs {
        out.metrics.extend(o.metrics);
        out.runs.push(o.stats);
    }
    out.metrics.extend(changes);
    out.timeseries = ts;
    out.plots = plots;
    Ok(out)
}

/// The metrics gates.json gates: their change between alpha_s and half or twice it is gated at
/// a quarter of the threshold (issue 13).
const GATED: &[&str] = &[
    "front_lead_vs_koshizuka_oka",
    "front_error_vs_martin_moyce_shifted",
];

/// The largest |Z_a - Z_b| / Z_b of two front curves (T, Z/a) over `t_min <= T <= t_max`
/// (relative, as the front errors of [`compare`]), at the samples of `a` (`b` interpolated
/// linearly; the two share the output times).
fn front_change(a: &[(f64, f64)], b: &[(f64, f64)], t_min: f64, t_max: f64) -> f64 {
    a.iter()
        .filter(|(t, _)| *t >= t_min && *t <= t_max)
        .filter_map(|&(t, z)| interpolate(b, t).map(|zb| (z - zb).abs() / zb))
        .fold(0.0, f64::max)
}

/// T = t sqrt(2 g / a) per second.
fn t_scale(p: &DamBreakParams) -> f64 {
    (2.0 * p.gravity / p.a).sqrt()
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values) and the particles at the snapshot times (T, t, particles).
#[derive(Default, Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    snapshots: Vec<(f64, f64, meltsph::Particles)>,
}

fn run_variant(
    p: &DamBreakParams,
    shifting: Option<ShiftingRun>,
    mm: &[(f64, f64)],
    ko: &[(f64, f64)],
    ctx: &mut RunContext,
    ts: &mut TimeSeries,
) -> Result<Outcome, CaseError> {
    let variant = ShiftingRun::variant_of(shifting, BASE);
    let variant = variant.as_str();
    let a = p.a;
    let (particles, mut physics) = scene(p);
    if let Some(run) = shifting {
        run.switch_on(&mut physics, p.shifting_mach, p.shifting_barrier);
    }
    let v0 = observe::fluid_volume(&particles);
    let books = Books::open(&particles);
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;

    let t_scale = t_scale(p);
    let front = |s: &Simulation| {
        let sp = s.particles();
        (0..sp.len())
            .filter(|&i| sp.kind[i] == Kind::Fluid)
            .map(|i| sp.pos[i].x)
            .fold(f64::NEG_INFINITY, f64::max)
            + 0.5 * p.dx
    };
    let snap_times = [1.0, 2.0, 3.0];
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
            let z = front(s);
            let tstar = s.time() * t_scale;
            rec.rows.push((
                s.time(),
                vec![
                    observe::kinetic_energy(sp),
                    observe::max_density_error(sp, p.rho0),
                    z,
                    tstar,
                    z / a,
                ],
            ));
            if let Some(&ts_snap) = snap_times
                .iter()
                .find(|&&t| (tstar - t).abs() < 0.5 * p.output_dt * t_scale)
            {
                // The last regular output and the end time can both be near T = 3: keep the
                // later.
                rec.snapshots.retain(|x| x.0 != ts_snap);
                rec.snapshots.push((ts_snap, s.time(), sp.clone()));
            }
        },
    );
    // The rows go to the time series also when the simulation stopped.
    let Record { rows, snapshots } = leg.record;
    ts.push_rows(variant, rows);
    let (steps, wall) = driven?;

    let sim_curve: Vec<(f64, f64)> = ts
        .rows
        .iter()
        .filter(|r| r.1 == variant)
        .map(|r| (r.2[3], r.2[4]))
        .collect();
    let ko_cmp = compare(&sim_curve, ko, p.t_star_min, p.t_star_max, 0.0);
    let mm_cmp = compare(&sim_curve, mm, p.t_star_min, p.t_star_max, 0.0);
    // Best delay of the simulation against Martin & Moyce, on a grid of 0.005 in T.
    let nshift = (p.max_shift / 0.005).round() as usize;
    let (best_shift, err_mm_shifted) = (0..=nshift)
        .map(|k| {
            let s = k as f64 * 0.005;
            (
                s,
                compare(&sim_curve, mm, p.t_star_min, p.t_star_max, s).error,
            )
        })
        .fold(
            (0.0, f64::INFINITY),
            |best, c| if c.1 < best.1 { c } else { best },
        );
    let sp = sim.particles();
    let metrics = vec![
        MetricRow::info(variant, "front_lead_vs_koshizuka_oka", ko_cmp.lead, "1"),
        MetricRow::info(variant, "front_error_vs_koshizuka_oka", ko_cmp.error, "1"),
        MetricRow::info(variant, "front_lead_vs_martin_moyce", mm_cmp.lead, "1"),
        MetricRow::info(variant, "front_error_vs_martin_moyce", mm_cmp.error, "1"),
        MetricRow::info(
            variant,
            "front_error_vs_martin_moyce_shifted",
            err_mm_shifted,
            "1",
        ),
        MetricRow::info(variant, "martin_moyce_best_shift", best_shift, "1"),
        // Reference: every data point of the compared range of T (a run that ends early, or
        // a series that misses part of the range, compares fewer).
        MetricRow::info(
            variant,
            "compared_points_koshizuka_oka",
            ko_cmp.points as f64,
            "1",
        )
        .with_reference(ko_cmp.in_range as f64),
        MetricRow::info(
            variant,
            "compared_points_martin_moyce",
            mm_cmp.points as f64,
            "1",
        )
        .with_reference(mm_cmp.in_range as f64),
        MetricRow::info(
            variant,
            "max_density_error",
            observe::max_density_error(sp, p.rho0),
            "1",
        ),
        MetricRow::info(variant, "disorder", observe::disorder(sp, p.dx), "1"),
        MetricRow::info(
            variant,
            "fluid_outside_tank",
            outside_tank(sp, a) as f64,
            "1",
        ),
    ];
    let mut metrics = metrics;
    metrics.extend(shifted::run_rows(variant, &sim, v0, p.dx));
    metrics.extend(books.mass_rows(variant, &sim));
    Ok(Outcome {
        metrics,
        stats: RunStats {
            variant: variant.into(),
            particles: sp.len(),
            steps,
            wall_time: wall,
        },
        curve: sim_curve,
        best_shift,
        snapshots,
    })
}

/// Fluid particles that left the tank through a wall (x < 0, x > 4a or y < 0).
pub fn outside_tank(p: &meltsph::Particles, a: f64) -> usize {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .filter(|&i| {
            let x = p.pos[i];
            x.x < 0.0 || x.x > 4.0 * a || x.y < 0.0
        })
        .count()
}
