//! `droplet-collision`: Section 5.1.2 and Table 2 of the paper. Two circular droplets of radius
//! r0 collide with the initial velocity of Eq. (60) and merge under surface tension into one
//! droplet of radius sqrt(2) r0 (area conservation).
//!
//! Eq. (60) reads v0 = U0 x_i / r0; with x measured from the contact point between the two
//! droplets this field would pull them apart, so the droplets are given v_x = -U0 x_i / r0
//! (they approach; the speed is zero at the contact point and 2 U0 at the far edges), v_y = 0.
//!
//! The merged radius is measured from the surface particles: the mean distance of the detected
//! surface particles from the centroid, plus dx / 2 (a surface particle's centre lies half a
//! spacing inside the boundary of the area it carries). That measure is compared with the radius
//! of the particles' actual area, sqrt(sum m/rho / pi) (the reference that matches it), and with
//! the analytic sqrt(2) r0 of the paper.

use meltsph::physics::{DensityDiffusion, Viscosity, Xsph};
use meltsph::surface::{CurvatureScheme, SurfaceClass, SurfacePhysics};
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, Vec2, observe};
use serde_json::{Value, json};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::scenes::{DeltaChoice, drive_with_fields, surface_fields};

case_params! {
    /// Parameters of the collision (defaults: Table 2 of the paper).
    pub struct DropletCollisionParams {
        /// Initial particle spacing (Table 2: 0.25 mm).
        dx: f64 = 0.25e-3, "m", Allowed::open_closed(0.0, 2.0e-3);
        /// Initial radius r0 of each droplet (Table 2: 10 mm).
        r0: f64 = 10.0e-3, "m", Allowed::positive();
        /// Velocity scale U0 of Eq. (60).
        u0: f64 = 1.0, "m/s", Allowed::non_negative();
        /// Simulated time (the paper: equilibrium near 30 ms).
        end_time: f64 = 0.06, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 0.5e-3, "s", Allowed::positive();
        /// Density rho0 (Table 2).
        rho0: f64 = 1.0, "kg/m^3", Allowed::positive();
        /// Dynamic viscosity mu (Table 2).
        mu: f64 = 0.005, "Pa s", Allowed::non_negative();
        /// Surface tension coefficient sigma (Table 2).
        sigma: f64 = 0.1, "N/m", Allowed::positive();
        /// Artificial speed of sound c0 (not in the paper; 25 times the largest initial speed 2 U0: with rho0 = 1 kg/m^3 the surface-tension accelerations of the lattice-disc start are large, and c0 = 20 m/s lets the density error pass 10 % in the first steps).
        c0: f64 = 50.0, "m/s", Allowed::positive();
        /// delta-SPH coefficient delta (Eq. 4); 0 switches the term off.
        delta: f64 = 0.1, "1", Allowed::closed(0.0, 1.0);
        /// XSPH coefficient epsilon (the paper uses XSPH, Section 4.4; 0.5 is the SPHysics default); 0 switches XSPH off.
        xsph: f64 = 0.5, "1", Allowed::closed(0.0, 1.0);
        /// Kernel (the paper: cubic spline, h = 1.5 dx).
        kernel: KernelKind = KernelKind::CubicSpline, "-", Allowed::OneOf(&["cubic-spline", "wendland-c2"]);
        /// Surface delta function: the scheme's default (Eq. 25; the band delta for geometric-fit), or eq25, surface-layer, band.
        surface_delta: DeltaChoice = DeltaChoice::Default, "-", Allowed::OneOf(DeltaChoice::NAMES);
        /// Curvature schemes to run (one variant each).
        schemes: Vec<CurvatureScheme> = vec![CurvatureScheme::Geometric, CurvatureScheme::GeometricFit], "-", Allowed::OneOf(CurvatureScheme::NAMES);
        /// The deformation |Ixx - Iyy| / (Ixx + Iyy) below which the droplet counts as at equilibrium (0.05: an aspect ratio of 1.05, which no snapshot of the paper could tell from a circle).
        equilibrium_deformation: f64 = 0.05, "1", Allowed::open_closed(0.0, 1.0);
        /// Stop when the relative density error passes this.
        density_error_limit: f64 = 0.1, "1", Allowed::open_closed(0.0, 1.0);
    }
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 1.0e-3, "end_time": 0.04}),
        Profile::Standard => json!({"dx": 0.5e-3}),
        Profile::Full => json!({"schemes": CurvatureScheme::NAMES}),
    }
}

/// The case.
pub fn case() -> CaseDef<DropletCollisionParams> {
    CaseDef {
        id: "droplet-collision",
        description: "two droplets colliding and merging (Table 2): merged radius, equilibrium time, momentum",
        profile,
        run,
        particles: scene_particles,
    }
}

/// The particles of the two lattice discs.
fn scene_particles(p: &DropletCollisionParams) -> f64 {
    2.0 * crate::size::disc(p.r0, p.dx)
}

struct Outcome {
    metrics: Vec<MetricRow>,
    stats: RunStats,
    state: Particles,
}

fn run(p: &DropletCollisionParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut ts = TimeSeries::new(&[
        "kinetic_energy_J_per_m",
        "max_density_error_rel",
        "ixx_m2",
        "iyy_m2",
        "deformation_1",
        "momentum_x_kg_per_s",
        "momentum_y_kg_per_s",
    ]);
    let mut out = CaseOutput::default();
    let mut outcomes = Vec::new();
    for &scheme in &p.schemes {
        match run_scheme(p, scheme, ctx, &mut ts) {
            Ok(o) => outcomes.push((scheme, o)),
            Err(CaseError::Simulation { variant, source }) => out.record_stop(&variant, &source),
            Err(e) => return Err(e),
        }
    }
    let mut plots = Vec::new();
    let mut ke = LineChart::new(
        format!("Droplet collision: kinetic energy (dx = {} mm)", p.dx * 1e3),
        "time (s)",
        "kinetic energy (J/m)",
    );
    ke.y_log = true;
    ke.legend = Legend::UpperRight;
    let mut def = LineChart::new(
        "Deformation of the merged droplet",
        "time (s)",
        "|Ixx - Iyy| / (Ixx + Iyy) (1)",
    );
    def.y_log = true;
    def.legend = Legend::UpperRight;
    for (scheme, _) in &outcomes {
        ke.add(Series::new(
            scheme.name(),
            ts.series(scheme.name(), "kinetic_energy_J_per_m"),
            Mark::Line,
        ));
        def.add(Series::new(
            scheme.name(),
            ts.series(scheme.name(), "deformation_1"),
            Mark::Line,
        ));
    }
    def.add(Series::new(
        format!("equilibrium threshold {}", p.equilibrium_deformation),
        vec![
            (0.0, p.equilibrium_deformation),
            (p.end_time, p.equilibrium_deformation),
        ],
        Mark::Dashed,
    ));
    ke.save(&ctx.out.join("kinetic_energy.png"))?;
    def.save(&ctx.out.join("deformation.png"))?;
    plots.push("kinetic_energy.png".to_string());
    plots.push("deformation.png".to_string());
    for (scheme, o) in &outcomes {
        let name = format!("merged_{}.png", scheme.name());
        let s = &o.state;
        let map = ParticleMap {
            title: format!(
                "Merged droplet, {} scheme, t = {:.0} ms (speed)",
                scheme.name(),
                p.end_time * 1e3
            ),
            field_label: "|u| (m/s)".into(),
            particles: (0..s.len())
                .filter(|&i| s.kind[i] == Kind::Fluid)
                .map(|i| ((s.pos[i].x, s.pos[i].y), s.vel[i].norm()))
                .collect(),
            walls: Vec::new(),
            range: None,
            length_unit: (1e-3, "mm"),
            radius: if p.dx < 0.4e-3 { 1 } else { 2 },
        };
        map.save(&ctx.out.join(&name))?;
        plots.push(name);
    }
    out.timeseries = ts;
    out.plots = plots;
    for (_, o) in outcomes {
        out.metrics.extend(o.metrics);
        out.runs.push(o.stats);
    }
    Ok(out)
}

fn run_scheme(
    p: &DropletCollisionParams,
    scheme: CurvatureScheme,
    ctx: &mut RunContext,
    ts: &mut TimeSeries,
) -> Result<Outcome, CaseError> {
    let variant = scheme.name();
    let mut particles = Particles::new();
    // Centres at +-(r0 + dx/2): the nearest particles of the two lattice discs are one spacing apart.
    let offset = p.r0 + 0.5 * p.dx;
    for side in [-1.0, 1.0] {
        let c = Vec2::new(side * offset, 0.0);
        for x in meltsph::geometry::lattice_disc(c, p.r0, p.dx) {
            let v = Vec2::new(-p.u0 * x.x / p.r0, 0.0);
            particles.push(Kind::Fluid, x, v, p.rho0, p.rho0 * p.dx * p.dx);
        }
    }
    let mut physics = Physics::new(p.dx, p.rho0, p.c0);
    physics.kernel = p.kernel;
    physics.viscosity = (p.mu > 0.0).then_some(Viscosity::Constant { mu: p.mu });
    physics.density_diffusion =
        (p.delta > 0.0).then_some(DensityDiffusion::molteni_colagrossi(p.delta));
    physics.xsph = (p.xsph > 0.0).then_some(Xsph { eps: p.xsph });
    let mut surface = SurfacePhysics::tension(p.sigma, scheme);
    if let Some(t) = surface.tension.as_mut() {
        t.delta = p.surface_delta.resolve(scheme);
    }
    physics.surface = Some(surface);
    physics.density_error_limit = Some(p.density_error_limit);
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(variant))?;
    let mass = observe::fluid_mass(sim.particles());
    let deformation = |sp: &Particles| {
        let (ixx, iyy, _) = observe::second_moments(sp);
        ((ixx - iyy) / (ixx + iyy)).abs()
    };
    let (steps, wall) = drive_with_fields(
        &mut sim,
        variant,
        p.end_time,
        p.output_dt,
        ctx,
        surface_fields,
        |s| {
            let sp = s.particles();
            let (ixx, iyy, _) = observe::second_moments(sp);
            let m = observe::momentum(sp);
            ts.push(
                s.time(),
                variant,
                vec![
                    observe::kinetic_energy(sp),
                    observe::max_density_error(sp, p.rho0),
                    ixx,
                    iyy,
                    deformation(sp),
                    m.x,
                    m.y,
                ],
            );
        },
    )?;
    // Equilibrium: the first output time after which the deformation stays below the threshold.
    let history = ts.series(variant, "deformation_1");
    let equilibrium = history
        .iter()
        .rposition(|&(_, d)| d >= p.equilibrium_deformation)
        .map_or(Some(0.0), |k| history.get(k + 1).map(|h| h.0));
    let class: Vec<SurfaceClass> = sim
        .analyse_surface()
        .map(|s| s.class.clone())
        .unwrap_or_default();
    let sp = sim.particles().clone();
    let centre = observe::centroid(&sp);
    let surface: Vec<usize> = (0..sp.len())
        .filter(|&i| sp.kind[i] == Kind::Fluid && class.get(i) == Some(&SurfaceClass::Surface))
        .collect();
    let radius = surface
        .iter()
        .map(|&i| (sp.pos[i] - centre).norm())
        .sum::<f64>()
        / surface.len().max(1) as f64
        + 0.5 * p.dx;
    let r_area = (observe::fluid_volume(&sp) / std::f64::consts::PI).sqrt();
    let r_analytic = std::f64::consts::SQRT_2 * p.r0;
    let momentum = observe::momentum(&sp).norm() / (mass * p.u0.max(1e-30));
    let mut metrics = vec![
        MetricRow::info(variant, "completed", 1.0, "1").with_reference(1.0),
        MetricRow::info(variant, "radius_mm", radius * 1e3, "mm").with_reference(r_area * 1e3),
        MetricRow::info(
            variant,
            "radius_error",
            (radius - r_area).abs() / r_area,
            "1",
        ),
        MetricRow::info(
            variant,
            "radius_error_vs_sqrt2_r0",
            (radius - r_analytic).abs() / r_analytic,
            "1",
        ),
        MetricRow::info(variant, "area_radius_mm", r_area * 1e3, "mm")
            .with_reference(r_analytic * 1e3),
        MetricRow::info(variant, "momentum_drift", momentum, "1"),
        MetricRow::info(variant, "final_deformation", deformation(&sp), "1"),
        MetricRow::info(
            variant,
            "max_density_error",
            observe::max_density_error(&sp, p.rho0),
            "1",
        ),
    ];
    match equilibrium {
        Some(t) => metrics.push(MetricRow::info(
            variant,
            "equilibrium_time_ms",
            t * 1e3,
            "ms",
        )),
        None => metrics
            .push(MetricRow::info(variant, "equilibrium_reached", 0.0, "1").with_reference(1.0)),
    }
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
