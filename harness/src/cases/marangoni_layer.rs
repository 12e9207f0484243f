//! `marangoni-layer`: the thermocapillary return flow in a closed liquid layer.
//!
//! A layer of depth d and length L rests on a no-slip floor between two end walls (Adami wall
//! particles, three layers), with a free surface on top and the imposed linear temperature
//! T = T0 + G x. There is no thermal solver: before every step the temperature of every
//! particle (fluid and wall) is set from its position through `Simulation::particles_mut()`.
//! The surface tension gradient (d sigma/dT) G drives the surface towards the cold end; far
//! from the end walls the flow becomes the classic lubrication return-flow profile
//!
//! u(y) = (tau d / 4 mu) (3 (y/d)^2 - 2 y/d),   tau = (d sigma/dT) G,
//!
//! with zero net flux, surface speed tau d / (4 mu) and the pressure gradient 3 tau / (2 d),
//! which gravity supports by a slope dh/dx = 3 tau / (2 rho g d) of the free surface. The
//! normal surface tension is off: gravity keeps the surface flat (the dynamic Bond number is
//! large, see the reference README), and the flow in the middle does not depend on it.
//!
//! The profile is measured in a window of width `window` around x = L/2, binned by height
//! and averaged over the last `average_fraction` of the run.

use crate::scenes::{drive_leg, surface_fields};
use meltsph::geometry::{lattice_block, tank_walls};
use meltsph::physics::{DensityDiffusion, Viscosity};
use meltsph::surface::marangoni::{force_normal, marangoni_force};
use meltsph::surface::{
    DetectionSettings, GradientScheme, Marangoni, SigmaModel, SurfaceClass, SurfacePhysics,
    SurfaceState,
};
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, Vec2, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::cases::droplet_collision::DensityPeak;
use crate::cases::surface_gradient::SCHEME_NAMES;
use crate::consistency::{self, Checked};
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};

case_params! {
    /// Parameters of the thermocapillary layer (a 20 cSt silicone-oil-like liquid).
    pub struct MarangoniLayerParams {
        /// Initial particle spacing (d/20).
        dx: f64 = 50.0e-6, "m", Allowed::open_closed(0.0, 1.0e-3);
        /// Simulated time (3.2 viscous times d^2/nu).
        end_time: f64 = 0.16, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 0.0025, "s", Allowed::positive();
        /// Layer depth d.
        depth: f64 = 1.0e-3, "m", Allowed::positive();
        /// Layer length L between the end walls.
        length: f64 = 6.0e-3, "m", Allowed::positive();
        /// Height of the end walls above the floor, in units of d.
        wall_height: f64 = 1.5, "1", Allowed::at_least(1.0);
        /// Density rho0.
        rho0: f64 = 950.0, "kg/m^3", Allowed::positive();
        /// Dynamic viscosity mu (nu = 2e-5 m^2/s).
        mu: f64 = 0.019, "Pa s", Allowed::positive();
        /// Surface tension coefficient at T0 (enters only the capillary number: the normal force is off).
        sigma: f64 = 0.0206, "N/m", Allowed::positive();
        /// d sigma / dT (negative: sigma falls with T).
        dsigma_dt: f64 = -6.0e-5, "N/(m K)", Allowed::Any;
        /// Imposed temperature gradient G along the layer.
        temperature_gradient: f64 = 800.0, "K/m", Allowed::Any;
        /// Temperature T0 at x = 0.
        t0: f64 = 300.0, "K", Allowed::positive();
        /// Gravitational acceleration g (keeps the surface flat).
        gravity: f64 = 9.81, "m/s^2", Allowed::positive();
        /// Artificial speed of sound c0 (10 sqrt(g d), rounded: the hydrostatic density error g d / c0^2 is 1 %, a third of the paper's 3 %; 1600 times the surface speed).
        c0: f64 = 1.0, "m/s", Allowed::positive();
        /// delta-SPH coefficient delta (Eq. 4); 0 switches it off (the default: see the reference README).
        delta: f64 = 0.0, "1", Allowed::closed(0.0, 1.0);
        /// Kernel function (the paper: cubic spline, h = 1.5 dx).
        kernel: KernelKind = KernelKind::CubicSpline, "-", Allowed::OneOf(&["cubic-spline", "wendland-c2"]);
        /// Width of the measuring window around x = L/2.
        window: f64 = 1.0e-3, "m", Allowed::positive();
        /// Fraction of the run at its end over which the profile is averaged.
        average_fraction: f64 = 0.25, "1", Allowed::open_closed(0.0, 1.0);
        /// Carry the surface gradient of the surface-set schemes to the layer below (GradientOptions::band).
        band: bool = true, "-", Allowed::Any;
        /// The gradient schemes compared.
        schemes: Vec<GradientScheme> = GradientScheme::ALL.to_vec(), "-", Allowed::OneOf(&SCHEME_NAMES);
        /// Stop when the density error passes this.
        density_error_limit: f64 = 0.1, "1", Allowed::open_closed(0.0, 1.0);
    }
    check = consistency;
}

/// The consistency check: the sound speed against the faster of the analytic surface speed
/// tau d / (4 mu) and sqrt(g d), whose square over c0^2 is the hydrostatic density error.
fn consistency(p: &MarangoniLayerParams) -> Checked {
    let a = Analytic {
        d: p.depth,
        tau: (p.dsigma_dt * p.temperature_gradient).abs(),
        mu: p.mu,
    };
    let hydrostatic = (p.gravity * p.depth).sqrt();
    let (u, how) = if a.surface_speed() >= hydrostatic {
        (a.surface_speed(), "the surface speed tau d / (4 mu)")
    } else {
        (
            hydrostatic,
            "sqrt(g depth): (U / c0)^2 is the hydrostatic density error",
        )
    };
    Ok(
        consistency::sound_speed(p.c0, u, how, p.density_error_limit)
            .into_iter()
            .collect(),
    )
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 100.0e-6, "schemes": ["interpolation"]}),
        Profile::Standard => json!({}),
        Profile::Full => json!({"dx": 25.0e-6}),
    }
}

/// The case.
pub fn case() -> CaseDef<MarangoniLayerParams> {
    CaseDef {
        id: "marangoni-layer",
        description: "thermocapillary return flow in a closed layer with an imposed linear temperature: u(y) against the lubrication solution",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The particles of the layer and of the three wall layers of its container.
fn scene_particles(p: &MarangoniLayerParams) -> f64 {
    crate::size::lattice(p.length, p.depth, p.dx)
        + crate::size::tank_walls(p.length, p.wall_height * p.depth, p.dx, 3, true)
}

/// The analytic solution of the layer.
#[derive(Clone, Copy, Debug)]
struct Analytic {
    d: f64,
    tau: f64,
    mu: f64,
}

impl Analytic {
    /// Surface speed tau d / (4 mu) (m/s).
    fn surface_speed(&self) -> f64 {
        self.tau * self.d / (4.0 * self.mu)
    }
    /// u(y) (m/s).
    fn u(&self, y: f64) -> f64 {
        let e = y / self.d;
        self.surface_speed() * (3.0 * e * e - 2.0 * e)
    }
}

struct VariantResult {
    metrics: Vec<MetricRow>,
    /// (mean height, mean u_x) of each bin of the window.
    profile: Vec<(f64, f64)>,
    /// The free surface at the end (x, y of the surface particles).
    surface: Vec<(f64, f64)>,
    stats: RunStats,
    final_state: Particles,
}

fn imposed_temperature(p: &mut Particles, t0: f64, g: f64) {
    let pos = &p.pos;
    if let Some(t) = p.temperature.as_mut() {
        for (t, x) in t.iter_mut().zip(pos) {
            *t = t0 + g * x.x;
        }
    }
}

fn run(p: &MarangoniLayerParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let a = Analytic {
        d: p.depth,
        tau: p.dsigma_dt * p.temperature_gradient,
        mu: p.mu,
    };
    let us = a.surface_speed();
    let nu = p.mu / p.rho0;
    let mut metrics = vec![
        MetricRow::info("scene", "surface_speed_analytic", us, "m/s"),
        MetricRow::info("scene", "reynolds", us.abs() * p.depth / nu, "1"),
        MetricRow::info(
            "scene",
            "dynamic_bond",
            p.rho0 * p.gravity * p.depth * p.depth
                / (p.dsigma_dt * p.temperature_gradient * p.length).abs(),
            "1",
        ),
        MetricRow::info("scene", "capillary", p.mu * us.abs() / p.sigma, "1"),
        MetricRow::info(
            "scene",
            "static_bond",
            p.rho0 * p.gravity * p.depth * p.depth / p.sigma,
            "1",
        ),
        MetricRow::info("scene", "mach", us.abs() / p.c0, "1"),
        MetricRow::info(
            "scene",
            "end_time_over_viscous_time",
            p.end_time * nu / (p.depth * p.depth),
            "1",
        ),
    ];
    let mut ts = TimeSeries::new(&[
        "mid_surface_speed_m_per_s",
        "kinetic_energy_J_per_m",
        "max_density_error_rel",
        "surface_slope_1",
    ]);
    let mut results = Vec::new();
    for &scheme in &p.schemes {
        results.push((scheme, run_variant(p, scheme, &a, ctx, &mut ts)?));
    }

    let mm = 1.0e3;
    let mut plots = Vec::new();
    let mut chart = LineChart::new(
        format!(
            "Return flow at x = L/2, mean over the last {:.0} % of the run (dx = d/{:.0})",
            100.0 * p.average_fraction,
            p.depth / p.dx
        ),
        "u_x (mm/s)",
        "y (mm)",
    );
    // The lower left is empty (return flow at the floor, u > 0).
    chart.legend = Legend::LowerLeft;
    for (scheme, r) in &results {
        chart.add(Series::new(
            scheme.name(),
            r.profile.iter().map(|&(y, u)| (u * mm, y * mm)).collect(),
            Mark::LineDots,
        ));
    }
    let n = 100;
    chart.add(Series::new(
        "analytic (tau d / 4 mu)(3 (y/d)^2 - 2 y/d)",
        (0..=n)
            .map(|k| {
                let y = p.depth * k as f64 / n as f64;
                (a.u(y) * mm, y * mm)
            })
            .collect(),
        Mark::Dashed,
    ));
    chart.save(&ctx.out.join("velocity_profile.png"))?;
    plots.push("velocity_profile.png".to_string());

    let mut hist = LineChart::new(
        "Surface speed at x = L/2 (top particles of the window)",
        "time (s)",
        "u_x (mm/s)",
    );
    hist.legend = Legend::UpperRight;
    for (scheme, _) in &results {
        hist.add(Series::new(
            scheme.name(),
            ts.series(scheme.name(), "mid_surface_speed_m_per_s")
                .into_iter()
                .map(|(t, u)| (t, u * mm))
                .collect(),
            Mark::Line,
        ));
    }
    let top = p.depth - 0.5 * p.dx;
    hist.add(Series::new(
        "analytic u at the top particles' height",
        vec![(0.0, a.u(top) * mm), (p.end_time, a.u(top) * mm)],
        Mark::Dashed,
    ));
    hist.save(&ctx.out.join("surface_speed_history.png"))?;
    plots.push("surface_speed_history.png".to_string());

    if let Some((scheme, r)) = results
        .iter()
        .find(|(s, _)| *s == GradientScheme::Interpolation)
        .or(results.first())
    {
        let sp = &r.final_state;
        let map = ParticleMap {
            title: format!("u_x at t = {} s, {}", p.end_time, scheme.name()),
            field_label: "u_x (mm/s)".into(),
            particles: (0..sp.len())
                .filter(|&i| sp.kind[i] == Kind::Fluid)
                .map(|i| ((sp.pos[i].x, sp.pos[i].y), sp.vel[i].x * mm))
                .collect(),
            walls: (0..sp.len())
                .filter(|&i| sp.kind[i] == Kind::Wall)
                .map(|i| (sp.pos[i].x, sp.pos[i].y))
                .collect(),
            range: Some((us.abs().min(a.u(top).abs()) * -mm, us.abs() * mm * 0.4)),
            length_unit: (1.0e-3, "mm"),
            arrows: Vec::new(),
            radius: if p.depth / p.dx > 15.0 { 2 } else { 3 },
        };
        map.save(&ctx.out.join("velocity_field.png"))?;
        plots.push("velocity_field.png".to_string());
    }

    let table = "profiles.csv";
    {
        let mut w = csv::Writer::from_path(ctx.out.join(table)).map_err(anyhow::Error::from)?;
        w.write_record([
            "variant",
            "what",
            "x_m",
            "y_m",
            "u_x_m_per_s",
            "u_x_analytic_m_per_s",
        ])
        .map_err(anyhow::Error::from)?;
        let f = crate::metrics::fmt_num;
        for (scheme, r) in &results {
            for &(y, u) in &r.profile {
                w.write_record([
                    scheme.name().to_string(),
                    "velocity".into(),
                    f(0.5 * p.length),
                    f(y),
                    f(u),
                    f(a.u(y)),
                ])
                .map_err(anyhow::Error::from)?;
            }
            for &(x, y) in &r.surface {
                w.write_record([
                    scheme.name().to_string(),
                    "surface".into(),
                    f(x),
                    f(y),
                    String::new(),
                    String::new(),
                ])
                .map_err(anyhow::Error::from)?;
            }
        }
        w.flush().map_err(anyhow::Error::from)?;
    }
    let mut out = CaseOutput {
        timeseries: ts,
        plots,
        tables: vec![table.to_string()],
        ..Default::default()
    };
    out.metrics.append(&mut metrics);
    for (_, r) in results {
        out.metrics.extend(r.metrics);
        out.runs.push(r.stats);
    }
    Ok(out)
}

/// What a run records as it samples (a checkpoint holds it): the time series' rows (time,
/// values); over the averaging window, by bins of height dx from the floor, the sums of y and
/// u_x and the counts, the detected surface particles' sums of u_x and y and their count, the
/// Marangoni force of the window integrated over its volume (x component, per unit depth) and
/// the surface slopes' sum and count; and the largest density error of the run (read before
/// every step and at the end).
#[derive(Default, Serialize, Deserialize)]
struct Record {
    rows: Vec<(f64, Vec<f64>)>,
    bin_y: Vec<f64>,
    bin_u: Vec<f64>,
    bin_n: Vec<usize>,
    surf_u: f64,
    surf_y: f64,
    surf_n: usize,
    stress_sum: f64,
    slope_sum: f64,
    slope_n: usize,
    density_peak: DensityPeak,
}

fn run_variant(
    p: &MarangoniLayerParams,
    scheme: GradientScheme,
    a: &Analytic,
    ctx: &mut RunContext,
    ts: &mut TimeSeries,
) -> Result<VariantResult, CaseError> {
    let variant = scheme.name();
    let (d, l, dx) = (p.depth, p.length, p.dx);
    let mut particles = Particles::new();
    let mass = p.rho0 * dx * dx;
    for x in lattice_block(Vec2::zeros(), Vec2::new(l, d), dx) {
        // At rest, hydrostatic: p = rho0 g (d - y).
        let rho = p.rho0 + p.rho0 * p.gravity * (d - x.y) / (p.c0 * p.c0);
        particles.push(Kind::Fluid, x, Vec2::zeros(), rho, mass);
    }
    // The analytic slope of the free surface, 3 tau / (2 rho g d).
    let slope = 3.0 * a.tau / (2.0 * p.rho0 * p.gravity * d);
    for x in tank_walls(Vec2::zeros(), Vec2::new(l, p.wall_height * d), dx, 3, true) {
        particles.push(Kind::Wall, x, Vec2::zeros(), p.rho0, mass);
    }
    particles.enable_temperature(p.t0);
    imposed_temperature(&mut particles, p.t0, p.temperature_gradient);

    let mut physics = Physics::new(dx, p.rho0, p.c0);
    physics.kernel = p.kernel;
    physics.gravity = Vec2::new(0.0, -p.gravity);
    physics.viscosity = Some(Viscosity::Constant { mu: p.mu });
    physics.density_diffusion =
        (p.delta > 0.0).then_some(DensityDiffusion::molteni_colagrossi(p.delta));
    physics.density_error_limit = Some(p.density_error_limit);
    let mut marangoni = Marangoni::new(scheme);
    marangoni.options.band = p.band;
    physics.surface = Some(SurfacePhysics {
        sigma: SigmaModel {
            sigma: p.sigma,
            dsigma_dt: p.dsigma_dt,
            t_ref: p.t0,
        },
        detection: DetectionSettings::default(),
        tension: None,
        marangoni: Some(marangoni),
        recoil: None,
    });
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;

    let x_mid = 0.5 * l;
    let in_window = |x: Vec2| (x.x - x_mid).abs() <= 0.5 * p.window;
    // The measurement detects the free surface itself (Eq. 20 and the Marrone scan), whatever
    // the gradient scheme needs, on the state being sampled.
    let mut meas = SurfaceState::default();
    let detect = |s: &Simulation, meas: &mut SurfaceState| {
        meltsph::with_kernel!(s.kernel(), |k| meas.analyse(
            &k,
            s.particles(),
            s.neighbours(),
            Some(&DetectionSettings::default())
        ));
    };
    // Mean u_x of the surface particles of the window.
    let mid_surface_speed = |sp: &Particles, c: &[SurfaceClass]| {
        let (mut sum, mut n) = (0.0, 0usize);
        for i in 0..sp.len() {
            if sp.kind[i] == Kind::Fluid && in_window(sp.pos[i]) && c[i] == SurfaceClass::Surface {
                sum += sp.vel[i].x;
                n += 1;
            }
        }
        if n > 0 { sum / n as f64 } else { f64::NAN }
    };
    // Least-squares slope of the surface particles' heights over 0.2 L <= x <= 0.8 L.
    let slope_of = |sp: &Particles, c: &[SurfaceClass]| {
        let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..sp.len() {
            let x = sp.pos[i];
            if sp.kind[i] == Kind::Fluid
                && c[i] == SurfaceClass::Surface
                && (0.2 * l..=0.8 * l).contains(&x.x)
                && x.y > 0.5 * d
            {
                n += 1.0;
                sx += x.x;
                sy += x.y;
                sxx += x.x * x.x;
                sxy += x.x * x.y;
            }
        }
        (n * sxy - sx * sy) / (n * sxx - sx * sx)
    };

    // Bins of height dx from the floor over the averaging window (see [`Record`]).
    let nbins = (p.wall_height * d / dx).ceil() as usize + 2;
    let t_avg = p.end_time * (1.0 - p.average_fraction);

    let sample = |s: &Simulation, rec: &mut Record, meas: &mut SurfaceState| {
        detect(s, meas);
        let sp = s.particles();
        let c = meas.class.as_slice();
        let sl = slope_of(sp, c);
        rec.rows.push((
            s.time(),
            vec![
                mid_surface_speed(sp, c),
                observe::kinetic_energy(sp),
                observe::max_density_error(sp, p.rho0),
                sl,
            ],
        ));
        if s.time() >= t_avg * (1.0 - 1e-12) {
            for i in 0..sp.len() {
                let x = sp.pos[i];
                if sp.kind[i] != Kind::Fluid || !in_window(x) || x.y < 0.0 {
                    continue;
                }
                let b = ((x.y / dx).floor() as usize).min(nbins - 1);
                rec.bin_y[b] += x.y;
                rec.bin_u[b] += sp.vel[i].x;
                rec.bin_n[b] += 1;
                if c[i] == SurfaceClass::Surface {
                    rec.surf_u += sp.vel[i].x;
                    rec.surf_y += x.y;
                    rec.surf_n += 1;
                }
            }
            rec.slope_sum += sl;
            rec.slope_n += 1;
            if let Some(st) = s.surface().filter(|st| st.grad_t.len() == sp.len()) {
                for i in 0..sp.len() {
                    let x = sp.pos[i];
                    if sp.kind[i] != Kind::Fluid || !in_window(x) {
                        continue;
                    }
                    let f = marangoni_force(
                        p.dsigma_dt,
                        st.grad_t[i],
                        force_normal(None, st.normal[i]),
                        st.moments[i].delta(),
                    );
                    rec.stress_sum += f.x * sp.mass[i] / sp.rho[i];
                }
            }
        }
    };
    // The imposed linear temperature, from the current positions, before every step; the
    // largest density error of the run, read before every step and at the end.
    let (t0, gradient) = (p.t0, p.temperature_gradient);
    let record = Record {
        bin_y: vec![0.0; nbins],
        bin_u: vec![0.0; nbins],
        bin_n: vec![0; nbins],
        ..Record::default()
    };
    let mut leg = ctx.begin_leg(variant, &mut sim, record)?;
    let driven = drive_leg(
        &mut sim,
        &mut leg,
        p.end_time,
        p.output_dt,
        ctx,
        |s, rec| {
            rec.density_peak.observe(s, p.rho0);
            imposed_temperature(s.particles_mut(), t0, gradient);
        },
        surface_fields,
        |s, rec| sample(s, rec, &mut meas),
    );
    // The rows go to the time series also when the simulation stopped, as they did when
    // they were pushed as sampled.
    let Record {
        rows,
        bin_y,
        bin_u,
        bin_n,
        surf_u,
        surf_y,
        surf_n,
        stress_sum,
        slope_sum,
        slope_n,
        mut density_peak,
    } = leg.record;
    ts.push_rows(variant, rows);
    let (steps, wall) = driven?;
    density_peak.observe(&sim, p.rho0);
    // The surface detected at the end (that of the last sample, which a resumed run whose
    // leg had finished did not take).
    detect(&sim, &mut meas);
    // The free surface at the end: (x, y) of the detected surface particles, by x.
    let mut surface: Vec<(f64, f64)> = {
        let sp = sim.particles();
        (0..sp.len())
            .filter(|&i| {
                sp.kind[i] == Kind::Fluid
                    && meas.class[i] == SurfaceClass::Surface
                    && sp.pos[i].y > 0.5 * d
            })
            .map(|i| (sp.pos[i].x, sp.pos[i].y))
            .collect()
    };
    surface.sort_by(|a, b| a.0.total_cmp(&b.0));

    let profile: Vec<(f64, f64)> = (0..nbins)
        .filter(|&b| bin_n[b] > 0)
        .map(|b| (bin_y[b] / bin_n[b] as f64, bin_u[b] / bin_n[b] as f64))
        .collect();
    // Least-squares fit of u = c1 y + c2 y^2 (no slip at the floor y = 0), extrapolated to d.
    let (mut s22, mut s23, mut s24, mut b2, mut b3) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(y, u) in &profile {
        s22 += y * y;
        s23 += y * y * y;
        s24 += y * y * y * y;
        b2 += u * y;
        b3 += u * y * y;
    }
    let det = s22 * s24 - s23 * s23;
    let c1 = (b2 * s24 - b3 * s23) / det;
    let c2 = (s22 * b3 - s23 * b2) / det;
    let us_measured = c1 * d + c2 * d * d;
    let us = a.surface_speed();
    let (mut num, mut den) = (0.0, 0.0);
    for &(y, u) in &profile {
        num += (u - a.u(y)).powi(2);
        den += a.u(y).powi(2);
    }
    let profile_l2 = (num / den).sqrt();
    let (top_u, top_y) = (surf_u / surf_n as f64, surf_y / surf_n as f64);
    // Net flux through the window per unit depth, over u_s d (zero for the return flow).
    let mut flux = 0.0;
    let mut prev_y = 0.0;
    for (k, &(y, u)) in profile.iter().enumerate() {
        let y_next = profile.get(k + 1).map_or(d, |n| 0.5 * (y + n.0));
        flux += u * (y_next - prev_y);
        prev_y = y_next;
    }
    let slope_mean = slope_sum / slope_n.max(1) as f64;
    let stress_ratio = stress_sum / slope_n.max(1) as f64 / (a.tau * p.window);
    let sp = sim.particles().clone();
    // The surface particles sit near d - dx/2: their speed is compared with the analytic
    // profile at their mean height (the measured surface speed is top_u / f(top_y / d)).
    let surface_ratio = top_u / a.u(top_y);
    let metrics = vec![
        MetricRow::info(
            variant,
            "surface_speed_error",
            (surface_ratio - 1.0).abs(),
            "1",
        ),
        MetricRow::info(variant, "surface_speed_ratio", surface_ratio, "1"),
        MetricRow::info(variant, "surface_speed_fit_ratio", us_measured / us, "1"),
        MetricRow::info(variant, "surface_particle_height_over_d", top_y / d, "1"),
        MetricRow::info(variant, "profile_l2_error", profile_l2, "1"),
        MetricRow::info(variant, "net_flux_over_us_d", flux / (us * d), "1"),
        MetricRow::info(variant, "surface_slope_ratio", slope_mean / slope, "1"),
        MetricRow::info(variant, "marangoni_stress_ratio", stress_ratio, "1").with_reference(1.0),
        MetricRow::info(
            variant,
            "wall_stress_ratio",
            p.mu * c1 / (-0.5 * a.tau),
            "1",
        ),
        MetricRow::info(variant, "max_density_error", density_peak.error, "1"),
        MetricRow::info(variant, "disorder", observe::disorder(&sp, p.dx), "1"),
    ];
    Ok(VariantResult {
        metrics,
        profile,
        surface,
        stats: RunStats {
            variant: variant.into(),
            particles: sp.len(),
            steps,
            wall_time: wall,
        },
        final_state: sp,
    })
}
