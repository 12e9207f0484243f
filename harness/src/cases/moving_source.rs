//! `moving-source`: the Gaussian beam of Eq. (65) moving at constant speed over a slab at
//! rest, conduction only, until quasi-steady, against the moving line source.
//!
//! The slab ([`crate::slab`], adiabatic sides and bottom) is at T0; the beam of power P,
//! 1/e^2 radius r_b and absorptivity A starts at x0 = 3 r_b at t = 0 and moves at v along +x,
//! absorbed by the laser grid (columns of width dx). In the beam's frame, xi = x - x_c(t),
//! the quasi-steady field of the half-plane is the moving line source doubled by the
//! adiabatic surface,
//!
//! T - T0 = int q(x') / (pi k) exp(-v (xi - x') / (2 alpha)) K0(v rho' / (2 alpha)) dx',
//!
//! q(x') = A 2 P / (pi r_b^2) exp(-2 x'^2 / r_b^2) the absorbed flux and rho' the distance
//! from the source point x'. The harness evaluates it by the time integral of
//! [`crate::analytic::HalfSpace::moving_steady`]; `reference-data/moving-source/steady_reference.py`
//! evaluates the K0 form independently (scipy) and its CSV is checked against the harness's to
//! 1e-6 (test). The run ends when the transient's remainder is small: at
//! t_end = max(16 alpha / v^2, 4 r_b / v) the exact transient's peak is within a fraction of a
//! percent of the steady one (the metric `transient_peak_deficit` says how much).
//!
//! The Peclet number is Pe = v r_b / (2 alpha); variants `Pe=1` and `Pe=10`. The depth scale
//! of the heated layer is delta = r_b / sqrt(1 + 2 Pe) (r_b at rest, the boundary layer
//! sqrt(alpha r_b / v) of a fast beam), and dx = dx_over_length delta.

use meltsph::laser::{AbsorptionGrid, Beam, Laser};
use meltsph::physics::Conduction;
use meltsph::{Particles, Physics, Simulation};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::analytic::{GaussianFlux, HalfSpace};
use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::report::{ReportSpec, Sweep};
use crate::scenes::drive_leg;
use crate::slab::{self, SlabLayout};

case_params! {
    /// Parameters of the moving beam over a slab (constant properties of the order of a titanium alloy).
    pub struct MovingSourceParams {
        /// Peclet numbers v r_b / (2 alpha) to run (one variant each).
        peclet_numbers: Vec<f64> = vec![1.0, 10.0], "1", Allowed::closed(0.01, 100.0);
        /// Particle spacing over the depth scale delta = r_b / sqrt(1 + 2 Pe).
        dx_over_length: f64 = 0.1, "1", Allowed::closed(0.01, 0.5);
        /// Beam power P of Eq. (65).
        power: f64 = 3.5, "W", Allowed::positive();
        /// Absorptivity A.
        absorptivity: f64 = 0.5, "1", Allowed::open_closed(0.0, 1.0);
        /// 1/e^2 radius r_b.
        beam_radius: f64 = 50.0e-6, "m", Allowed::positive();
        /// End time over max(16 alpha / v^2, 4 r_b / v).
        time_factor: f64 = 1.0, "1", Allowed::closed(0.05, 10.0);
        /// Samples of the time series per variant.
        samples: f64 = 40.0, "1", Allowed::closed(2.0, 10000.0);
        /// Initial temperature T0.
        t0: f64 = 300.0, "K", Allowed::positive();
        /// Thermal conductivity k.
        conductivity: f64 = 20.0, "W/(m K)", Allowed::positive();
        /// Specific heat capacity c_p.
        heat_capacity: f64 = 700.0, "J/(kg K)", Allowed::positive();
        /// Density rho0 (alpha = 7.14e-6 m^2/s).
        rho0: f64 = 4000.0, "kg/m^3", Allowed::positive();
        /// Artificial speed of sound (the slab does not move).
        c0: f64 = 0.1, "m/s", Allowed::positive();
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx_over_length": 0.2}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx_over_length": 0.05}),
    }
}

/// The case.
pub fn case() -> CaseDef<MovingSourceParams> {
    CaseDef {
        id: "moving-source",
        description: "the Gaussian beam of Eq. (65) moving over a slab, conduction only, until quasi-steady: surface peak and isotherm depth against the moving line source",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The report's view: the surface peak's error; the convergence study halves dx.
pub const REPORT: ReportSpec =
    ReportSpec::new("surface_peak_error", "wall_time_s").convergence(Sweep::Param {
        key: "dx_over_length",
        quick: &[0.4, 0.2],
        standard: &[0.4, 0.2, 0.1],
        full: &[0.4, 0.2, 0.1, 0.05],
    });

/// The geometry of one variant.
struct Scene {
    pe: f64,
    speed: f64,
    dx: f64,
    end_time: f64,
    x0: f64,
    layout: SlabLayout,
}

fn scene(p: &MovingSourceParams, pe: f64) -> Scene {
    let alpha = p.conductivity / (p.rho0 * p.heat_capacity);
    let rb = p.beam_radius;
    let speed = 2.0 * alpha * pe / rb;
    let delta = rb / (1.0 + 2.0 * pe).sqrt();
    let dx = p.dx_over_length * delta;
    let end_time = p.time_factor * (16.0 * alpha / (speed * speed)).max(4.0 * rb / speed);
    let x0 = 3.0 * rb;
    let width = x0 + speed * end_time + 3.0 * rb + 4.0 * alpha / speed;
    let depth = (4.0 * delta).max(2.0 * (alpha * end_time).sqrt());
    Scene {
        pe,
        speed,
        dx,
        end_time,
        x0,
        layout: SlabLayout {
            dx,
            columns: (width / dx).ceil() as usize,
            rows: (depth / dx).ceil() as usize,
            mirror_left: false,
            mirror_right: false,
            held_top: None,
            held_walls: slab::HeldWalls::Layers,
        },
    }
}

fn scene_particles(p: &MovingSourceParams) -> f64 {
    p.peclet_numbers
        .iter()
        .map(|&pe| scene(p, pe).layout.particle_count())
        .max()
        .unwrap_or(0) as f64
}

/// The exact fields of one variant.
struct Exact {
    half: HalfSpace,
    beam: GaussianFlux,
}

impl Exact {
    /// The steady field at xi ahead of the centre and `depth` below the top.
    fn steady(&self, xi: f64, depth: f64) -> f64 {
        self.half.moving_steady(&self.beam, xi, depth)
    }

    /// The largest steady temperature at `depth` (K) and its xi: a scan over [-2 r_b, r_b]
    /// refined by golden sections.
    fn steady_peak(&self, depth: f64) -> (f64, f64) {
        let r = self.beam.radius;
        let f = |xi: f64| self.steady(xi, depth);
        let n = 60;
        let step = 3.0 * r / n as f64;
        let k = (0..=n)
            .max_by(|&a, &b| {
                f(-2.0 * r + a as f64 * step).total_cmp(&f(-2.0 * r + b as f64 * step))
            })
            .expect("points");
        let xi = golden_max(
            &f,
            -2.0 * r + (k as f64 - 1.0) * step,
            -2.0 * r + (k as f64 + 1.0) * step,
        );
        (f(xi), xi)
    }

    /// The deepest point of the isotherm `level` (m below the top): the largest over xi of the
    /// depth at which the steady field falls to `level`, by bisection in depth.
    fn isotherm_depth(&self, level: f64, max_depth: f64) -> f64 {
        let r = self.beam.radius;
        let depth_at = |xi: f64| {
            if self.steady(xi, 0.0) < level {
                return 0.0;
            }
            let (mut lo, mut hi) = (0.0, max_depth);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if self.steady(xi, mid) >= level {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let n = 40;
        let step = 4.0 * r / n as f64;
        let k = (0..=n)
            .max_by(|&a, &b| {
                depth_at(-3.0 * r + a as f64 * step)
                    .total_cmp(&depth_at(-3.0 * r + b as f64 * step))
            })
            .expect("points");
        let xi = golden_max(
            &depth_at,
            -3.0 * r + (k as f64 - 1.0) * step,
            -3.0 * r + (k as f64 + 1.0) * step,
        );
        depth_at(xi)
    }
}

/// The maximiser of a unimodal `f` on [a, b] by golden sections (to 1e-9 of the interval).
fn golden_max(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5.0f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    let tol = 1e-9 * (b - a);
    while b - a > tol {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// The deepest crossing of `level` over the columns within [x_lo, x_hi]: in each column, the
/// depth at which T first falls below `level` from the top, linear between particle centres.
fn sph_isotherm_depth(sp: &Particles, dx: f64, level: f64, x_lo: f64, x_hi: f64) -> f64 {
    let mut deepest = 0.0f64;
    for &(x, t_top) in &slab::top_row(sp, dx) {
        if x < x_lo || x > x_hi || t_top < level {
            continue;
        }
        if let Some(d) = slab::crossing_depth(slab::column(sp, x, dx), level) {
            deepest = deepest.max(d);
        }
    }
    deepest
}

fn run(p: &MovingSourceParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut out = CaseOutput {
        timeseries: TimeSeries::new(&[
            "surface_peak_K",
            "surface_peak_steady_K",
            "beam_centre_m",
            "energy_balance_error_1",
        ]),
        ..Default::default()
    };
    for &pe in &p.peclet_numbers {
        let r = run_variant(p, pe, ctx, &mut out);
        out.keep_going(r)?;
    }
    Ok(out)
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values) and the surface peak's history (time, K).
#[derive(Default, Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    history: Vec<(f64, f64)>,
}

fn run_variant(
    p: &MovingSourceParams,
    pe: f64,
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<(), CaseError> {
    let variant = format!("Pe={pe}");
    let variant = variant.as_str();
    let sc = scene(p, pe);
    let dx = sc.dx;
    let half = HalfSpace {
        k: p.conductivity,
        rho: p.rho0,
        cp: p.heat_capacity,
        t0: p.t0,
    };
    let beam = Beam::Moving {
        power: p.power,
        radius: p.beam_radius,
        start: 0.0,
        end: f64::INFINITY,
        x0: sc.x0,
        speed: sc.speed,
    };
    let exact = Exact {
        half,
        beam: GaussianFlux {
            q0: p.absorptivity * beam.peak_intensity(),
            radius: p.beam_radius,
            x0: sc.x0,
            speed: sc.speed,
            start: 0.0,
            end: f64::INFINITY,
        },
    };
    let particles = sc.layout.build(p.rho0, p.t0, None);
    let mut physics = Physics::new(dx, p.rho0, p.c0);
    physics.conduction = Some(Conduction::constant(p.conductivity, p.heat_capacity));
    physics.laser = Some(Laser {
        beam: beam.clone(),
        absorptivity: p.absorptivity,
        grid: AbsorptionGrid::covering(0.0, sc.layout.width(), dx),
    });
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;

    let surface = 0.5 * dx;
    let (peak_steady, xi_peak) = exact.steady_peak(surface);
    let centre = |t: f64| sc.x0 + sc.speed * t;
    let mut leg = ctx.begin_leg(variant, &mut sim, Record::default())?;
    let driven = drive_leg(
        &mut sim,
        &mut leg,
        sc.end_time,
        sc.end_time / p.samples,
        ctx,
        |_, _| {},
        slab::thermal_fields,
        |s, rec| {
            let t = s.time();
            let peak = slab::top_row(s.particles(), dx)
                .iter()
                .map(|&(_, v)| v)
                .fold(f64::NEG_INFINITY, f64::max);
            let eb = s.energy_balance().map_or(f64::NAN, |b| b.error());
            rec.rows.push((t, vec![peak, peak_steady, centre(t), eb]));
            rec.history.push((t, peak));
        },
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record { rows, history } = leg.record;
    out.timeseries.push_rows(variant, rows);
    let (steps, wall) = driven?;

    let sp = sim.particles();
    let t_end = sim.time();
    let xc = centre(t_end);
    let row = slab::top_row(sp, dx);
    let r = p.beam_radius;
    let near: Vec<(f64, f64)> = row
        .iter()
        .copied()
        .filter(|&(x, _)| (x - xc).abs() <= 3.0 * r)
        .collect();
    let (x_max, sph_peak) = near
        .iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("the beam is over the slab");
    let transient_peak = near
        .iter()
        .map(|&(x, _)| exact.half.gaussian(&exact.beam, x, surface, t_end))
        .fold(f64::NEG_INFINITY, f64::max);
    let rise = peak_steady - p.t0;
    let peak_surface_exact = exact.steady_peak(0.0).0;
    let level = p.t0 + 0.5 * (peak_surface_exact - p.t0);
    let depth_exact = exact.isotherm_depth(level, sc.layout.depth());
    let depth_sph = sph_isotherm_depth(sp, dx, level, xc - 4.0 * r, xc + 2.0 * r);
    let balance = sim.energy_balance().expect("heat transfer is on");
    out.metrics.extend([
        MetricRow::info(variant, "completed", 1.0, "1").with_reference(1.0),
        MetricRow::info(variant, "peclet_number", sc.pe, "1"),
        MetricRow::info(variant, "speed", sc.speed, "m/s"),
        MetricRow::info(variant, "dx", dx, "m"),
        MetricRow::info(variant, "end_time", sc.end_time, "s"),
        MetricRow::info(
            variant,
            "surface_peak_error",
            (sph_peak - peak_steady).abs() / rise,
            "1",
        ),
        MetricRow::info(variant, "surface_peak", sph_peak, "K").with_reference(peak_steady),
        MetricRow::info(
            variant,
            "surface_peak_offset_over_rb",
            (x_max - xc - xi_peak) / r,
            "1",
        ),
        MetricRow::info(
            variant,
            "transient_peak_deficit",
            (peak_steady - transient_peak) / rise,
            "1",
        ),
        MetricRow::info(
            variant,
            "surface_peak_error_vs_transient",
            (sph_peak - transient_peak).abs() / (transient_peak - p.t0),
            "1",
        ),
        MetricRow::info(variant, "isotherm_level", level, "K"),
        MetricRow::info(
            variant,
            "isotherm_depth_error",
            (depth_sph - depth_exact).abs() / depth_exact,
            "1",
        ),
        MetricRow::info(variant, "isotherm_depth", depth_sph, "m").with_reference(depth_exact),
        MetricRow::info(variant, "isotherm_depth_over_dx", depth_exact / dx, "1"),
        MetricRow::info(variant, "energy_balance_error", balance.error(), "1"),
        MetricRow::info(variant, "laser_energy", balance.audit.laser, "J/m"),
        MetricRow::info(variant, "stored_energy", balance.stored, "J/m"),
    ]);
    out.runs.push(RunStats {
        variant: variant.into(),
        particles: sp.len(),
        steps,
        wall_time: wall,
    });

    // Plots: the top row against the steady field in the beam's frame; the column under the
    // peak; the peak against time; the field.
    let um = 1.0e6;
    let tag = variant.replace('=', "_");
    let mut chart = LineChart::new(
        format!(
            "Top row (depth dx/2) at t = {:.3} ms, {variant}, dx = {:.2} um",
            t_end * 1e3,
            dx * um
        ),
        "xi = x - x_c (um)",
        "T (K)",
    );
    chart.legend = Legend::UpperLeft;
    let span = (-6.0 * r, 3.0 * r);
    chart.x_range = Some((span.0 * um, span.1 * um));
    chart.add(Series::new(
        "SPH",
        row.iter()
            .filter(|&&(x, _)| x - xc >= span.0 && x - xc <= span.1)
            .map(|&(x, v)| ((x - xc) * um, v))
            .collect(),
        Mark::Dots,
    ));
    let n = 200;
    chart.add(Series::new(
        "quasi-steady moving source (far behind, the wake of the start is still developing)",
        (0..=n)
            .map(|k| {
                let xi = span.0 + (span.1 - span.0) * k as f64 / n as f64;
                (xi * um, exact.steady(xi, surface))
            })
            .collect(),
        Mark::Dashed,
    ));
    let name = format!("surface_profile_{tag}.png");
    chart.save(&ctx.out.join(&name))?;
    out.plots.push(name);

    let col = slab::column(sp, x_max, dx);
    let mut depth = LineChart::new(
        format!("Column under the SPH peak, {variant}, isotherm {level:.0} K dashed"),
        "depth below the top (um)",
        "T (K)",
    );
    depth.legend = Legend::UpperRight;
    let d_max = (6.0 * depth_exact).min(sc.layout.depth());
    depth.x_range = Some((0.0, d_max * um));
    depth.add(Series::new(
        "SPH",
        col.iter()
            .filter(|&&(d, _)| d <= d_max)
            .map(|&(d, v)| (d * um, v))
            .collect(),
        Mark::Dots,
    ));
    depth.add(Series::new(
        "quasi-steady moving source",
        (0..=n)
            .map(|k| {
                let d = d_max * k as f64 / n as f64;
                (d * um, exact.steady(x_max - xc, d))
            })
            .collect(),
        Mark::Dashed,
    ));
    depth.add(Series::new(
        "isotherm level",
        vec![(0.0, level), (d_max * um, level)],
        Mark::Dashed,
    ));
    let name = format!("depth_profile_{tag}.png");
    depth.save(&ctx.out.join(&name))?;
    out.plots.push(name);

    let mut hist = LineChart::new(
        format!("Surface peak against time, {variant}"),
        "time (ms)",
        "peak T of the top row (K)",
    );
    hist.legend = Legend::LowerRight;
    hist.add(Series::new(
        "SPH",
        history.iter().map(|&(t, v)| (t * 1e3, v)).collect(),
        Mark::Dots,
    ));
    hist.add(Series::new(
        "quasi-steady peak",
        vec![(0.0, peak_steady), (t_end * 1e3, peak_steady)],
        Mark::Dashed,
    ));
    let name = format!("peak_history_{tag}.png");
    hist.save(&ctx.out.join(&name))?;
    out.plots.push(name);

    let temp = sp.temperature.as_deref().expect("thermal");
    let map = ParticleMap {
        title: format!(
            "T at t = {:.3} ms, {variant} (beam at x = {:.0} um)",
            t_end * 1e3,
            xc * um
        ),
        field_label: "T (K)".into(),
        particles: (0..sp.len())
            .filter(|&i| (sp.pos[i].x - xc).abs() <= 8.0 * r)
            .map(|i| ((sp.pos[i].x, sp.pos[i].y), temp[i]))
            .collect(),
        walls: Vec::new(),
        range: None,
        length_unit: (1.0e-6, "um"),
        arrows: Vec::new(),
        radius: 1,
    };
    let name = format!("temperature_field_{tag}.png");
    map.save(&ctx.out.join(&name))?;
    out.plots.push(name);
    Ok(())
}
