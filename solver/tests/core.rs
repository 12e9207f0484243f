//! Integration tests of the fluid core: determinism across thread counts, loud failure on a
//! non-finite state, conservation, the sign of the delta-SPH term, and wall impermeability; and
//! determinism with the surface terms on.

use meltsph::geometry::{lattice_block, tank_walls};
use meltsph::physics::{
    Conduction, DensityDiffusion, Property, TensileCorrection, Viscosity, Xsph,
};
use meltsph::surface::{CurvatureScheme, GradientScheme, Marangoni, SigmaModel, SurfacePhysics};
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, SimulationError, Vec2, observe};

/// A small dam break: a column 0.1 x 0.2 m in a closed tank 0.4 x 0.4 m, dx = 5 mm.
fn dam_break(dx: f64) -> (Particles, Physics) {
    let (rho0, c0, g) = (1000.0, 15.0, 9.81);
    let mut p = Particles::new();
    let h_col = 0.2;
    for x in lattice_block(Vec2::zeros(), Vec2::new(0.1, h_col), dx) {
        let rho = rho0 + rho0 * g * (h_col - x.y) / (c0 * c0);
        p.push(Kind::Fluid, x, Vec2::zeros(), rho, rho0 * dx * dx);
    }
    for x in tank_walls(Vec2::zeros(), Vec2::new(0.4, 0.4), dx, 3, false) {
        p.push(Kind::Wall, x, Vec2::zeros(), rho0, rho0 * dx * dx);
    }
    let mut ph = Physics::new(dx, rho0, c0);
    ph.kernel = KernelKind::WendlandC2;
    ph.gravity = Vec2::new(0.0, -g);
    ph.viscosity = Some(Viscosity::Constant { mu: 1e-3 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    ph.xsph = Some(Xsph { eps: 0.1 });
    ph.tensile_correction = Some(TensileCorrection::default());
    (p, ph)
}

fn run_in_pool(threads: usize, steps: usize) -> Particles {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (p, ph) = dam_break(0.005);
        let mut sim = Simulation::new(p, ph).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        sim.particles().clone()
    })
}

#[test]
fn one_and_two_threads_give_bitwise_identical_states() {
    let a = run_in_pool(1, 300);
    let b = run_in_pool(2, 300);
    assert_eq!(a.id, b.id);
    for i in 0..a.len() {
        assert_eq!(a.pos[i].x.to_bits(), b.pos[i].x.to_bits(), "x of {i}");
        assert_eq!(a.pos[i].y.to_bits(), b.pos[i].y.to_bits(), "y of {i}");
        assert_eq!(a.vel[i].x.to_bits(), b.vel[i].x.to_bits(), "u of {i}");
        assert_eq!(a.vel[i].y.to_bits(), b.vel[i].y.to_bits(), "v of {i}");
        assert_eq!(a.rho[i].to_bits(), b.rho[i].to_bits(), "rho of {i}");
    }
    // And the run did something: the column has started to collapse.
    assert!(observe::max_speed(&a) > 0.1);
}

#[test]
fn a_nan_stops_the_run_with_a_clear_message() {
    let (p, ph) = dam_break(0.01);
    let mut sim = Simulation::new(p, ph).unwrap();
    for _ in 0..5 {
        sim.step().unwrap();
    }
    let victim = (0..sim.particles().len())
        .find(|&i| sim.particles().kind[i] == Kind::Fluid)
        .unwrap();
    let id = sim.particles().id[victim];
    sim.particles_mut().vel[victim].x = f64::NAN;
    let err = sim.step().unwrap_err();
    match &err {
        SimulationError::NonFinite { step, id: got, .. } => {
            assert_eq!(*step, 6);
            // The NaN spreads to the neighbours within the step; the lowest index is reported.
            assert!(*got == id || sim.particles().vel.iter().any(|v| v.x.is_nan()));
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let msg = err.to_string();
    for needle in [
        "step 6",
        "t = ",
        "particle ",
        " at (",
        " m has a non-finite ",
    ] {
        assert!(msg.contains(needle), "message `{msg}` lacks `{needle}`");
    }
}

#[test]
fn density_error_limit_stops_the_run() {
    let (mut p, mut ph) = dam_break(0.01);
    ph.density_error_limit = Some(0.01);
    // Squeeze one particle's density beyond the limit.
    let i = (0..p.len()).find(|&i| p.kind[i] == Kind::Fluid).unwrap();
    p.rho[i] *= 1.05;
    let mut sim = Simulation::new(p, ph).unwrap();
    let err = sim.step().unwrap_err();
    assert!(matches!(err, SimulationError::DensityError { .. }), "{err}");
    assert!(err.to_string().contains("above the scene's limit"));
}

#[test]
fn no_fluid_crosses_the_walls_in_a_dam_break() {
    let dx_wall = 0.005;
    let (p, mut ph) = dam_break(dx_wall);
    // This test is its own penetration check, the one below: no fluid particle passes the
    // wall's first layer. The wall-penetration monitor's default (closer than dx/4 to a wall
    // particle) is stricter and trips here when the surge hits the far wall at 0.287 s
    // (0.243 dx from a first-layer particle, 0.26 dx past the face, not past the layer).
    ph.monitors.wall_penetration = None;
    let mut sim = Simulation::new(p, ph).unwrap();
    // Until the surge has hit the far wall and run up it (it reaches x = 0.4 m near 0.22 s).
    while sim.time() < 0.33 {
        sim.step().unwrap();
    }
    let sp = sim.particles();
    let max_x = (0..sp.len())
        .filter(|&i| sp.kind[i] == Kind::Fluid)
        .map(|i| sp.pos[i].x)
        .fold(0.0, f64::max);
    assert!(
        max_x > 0.35,
        "the surge did not reach the far wall ({max_x})"
    );
    for i in 0..sp.len() {
        if sp.kind[i] == Kind::Fluid {
            let x = sp.pos[i];
            // The wall particles' first layer is centred dx/2 outside the tank's faces: a fluid
            // particle may touch the face under impact, never pass the first layer.
            let inside = |c: f64, hi: f64| c > -0.5 * dx_wall && c < hi + 0.5 * dx_wall;
            assert!(
                inside(x.x, 0.4) && inside(x.y, 0.4),
                "particle {} at {x:?} left the tank",
                sp.id[i]
            );
        }
    }
}

/// A free blob without walls or gravity: the pair forces are antisymmetric, so total
/// momentum stays at round-off, and mass is exactly constant.
#[test]
fn momentum_is_conserved_without_walls() {
    let dx = 0.01;
    let mut p = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(0.2, 0.1), dx) {
        let v = Vec2::new((x.y * 30.0).sin(), (x.x * 20.0).cos()) * 0.1;
        p.push(
            Kind::Fluid,
            x,
            v,
            1000.0 + 5.0 * (x.x * 40.0).sin(),
            1000.0 * dx * dx,
        );
    }
    let mut ph = Physics::new(dx, 1000.0, 10.0);
    ph.viscosity = Some(Viscosity::Constant { mu: 0.01 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    let mut sim = Simulation::new(p, ph).unwrap();
    let m0 = observe::momentum(sim.particles());
    let mass0 = observe::fluid_mass(sim.particles());
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let m1 = observe::momentum(sim.particles());
    let scale = mass0 * 0.1;
    // m_i times the pressure and viscous accelerations of Eq. (4) is -(p_i + p_j) V_i V_j gradW_ij
    // and mu pi_ij V_i V_j gradW_ij with V = m / rho: antisymmetric in i and j, so momentum is
    // conserved to round-off.
    assert!(
        (m1 - m0).norm() < 1e-12 * scale,
        "momentum drift {:?}",
        m1 - m0
    );
    assert_eq!(observe::fluid_mass(sim.particles()), mass0);
}

/// A rotating disc without walls, gravity or viscosity: the pressure force of Eq. (4),
/// -(p_i + p_j) V_i V_j gradW_ij, lies along r_ij (central) and is antisymmetric, so the
/// angular momentum sum m (x - c) x u stays at round-off. (The viscous term lies along u_ij:
/// antisymmetric, not central; the surface tension and shifting's Taylor correction are not
/// pairwise: the droplet cases report their drift, harness::conservation.)
#[test]
fn angular_momentum_is_conserved_by_the_pressure_force() {
    let dx = 0.01;
    let (omega, radius) = (2.0, 0.1);
    let mut p = Particles::new();
    for x in meltsph::geometry::lattice_disc(Vec2::zeros(), radius, dx) {
        let v = Vec2::new(-x.y, x.x) * omega;
        p.push(Kind::Fluid, x, v, 1000.0, 1000.0 * dx * dx);
    }
    let ph = Physics::new(dx, 1000.0, 10.0);
    let angular = |p: &Particles| {
        (0..p.len())
            .map(|i| p.mass[i] * (p.pos[i].x * p.vel[i].y - p.pos[i].y * p.vel[i].x))
            .sum::<f64>()
    };
    let mut sim = Simulation::new(p, ph).unwrap();
    let l0 = angular(sim.particles());
    let mass = observe::fluid_mass(sim.particles());
    for _ in 0..200 {
        sim.step().unwrap();
    }
    let l1 = angular(sim.particles());
    let scale = mass * omega * radius * radius;
    assert!(l0 > 0.1 * scale, "the disc spins: {l0}");
    assert!(
        (l1 - l0).abs() < 1e-12 * scale,
        "angular momentum drift {:e} of {l0:e}",
        l1 - l0
    );
}

/// Eq. (6): the delta-SPH term must diffuse a density bump, not sharpen it.
#[test]
fn delta_sph_diffuses_density() {
    let dx = 0.01;
    let mut p = Particles::new();
    let centre = Vec2::new(0.15, 0.15);
    for x in lattice_block(Vec2::zeros(), Vec2::new(0.3, 0.3), dx) {
        let bump = if (x - centre).norm() < 0.02 { 5.0 } else { 0.0 };
        p.push(
            Kind::Fluid,
            x,
            Vec2::zeros(),
            1000.0 + bump,
            1000.0 * dx * dx,
        );
    }
    let mut ph = Physics::new(dx, 1000.0, 10.0);
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    let mut sim = Simulation::new(p, ph).unwrap();
    let rates = sim.compute_rates().to_vec();
    let sp = sim.particles();
    for i in 0..sp.len() {
        let r = (sp.pos[i] - centre).norm();
        if r < 0.005 {
            assert!(
                rates[i].drho < 0.0,
                "inside the bump drho = {}",
                rates[i].drho
            );
        }
        if r > 0.021 && r < 0.03 {
            assert!(
                rates[i].drho >= 0.0,
                "just outside the bump drho = {}",
                rates[i].drho
            );
        }
    }
}

/// At rest and uniform, every rate vanishes in the interior (only the free edge feels p).
#[test]
fn uniform_fluid_at_rest_has_no_interior_rates() {
    let dx = 0.01;
    let mut p = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(0.2, 0.2), dx) {
        p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
    }
    let mut ph = Physics::new(dx, 1000.0, 10.0);
    ph.viscosity = Some(Viscosity::Constant { mu: 0.1 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    let mut sim = Simulation::new(p, ph).unwrap();
    let rates = sim.compute_rates().to_vec();
    for r in rates {
        assert_eq!(r.acc, Vec2::zeros());
        assert_eq!(r.drho, 0.0);
    }
}

/// A square droplet (2500 particles, enough for the parallel loops to split) with every surface
/// term the pipeline chains: geometric-fit curvature with the band delta, and the Marangoni
/// force of a linear temperature (interpolation gradient).
fn heated_droplet() -> (Particles, Physics) {
    let (dx, side) = (0.2e-3, 10e-3);
    let mut p = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(side, side), dx) {
        p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
    }
    p.enable_temperature(300.0);
    let temperature: Vec<f64> = p.pos.iter().map(|x| 300.0 + 2e4 * x.x).collect();
    p.temperature = Some(temperature);
    let mut ph = Physics::new(dx, 1000.0, 2.0);
    ph.viscosity = Some(Viscosity::Constant { mu: 0.1 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    let mut surface = SurfacePhysics::tension(0.05, CurvatureScheme::GeometricFit);
    surface.sigma = SigmaModel {
        sigma: 0.05,
        dsigma_dt: -1e-4,
        t_ref: 300.0,
    };
    surface.marangoni = Some(Marangoni::new(GradientScheme::Interpolation));
    ph.surface = Some(surface);
    (p, ph)
}

#[test]
fn surface_physics_is_bitwise_identical_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (p, ph) = heated_droplet();
            let mut sim = Simulation::new(p, ph).unwrap();
            for _ in 0..150 {
                sim.step().unwrap();
            }
            sim.particles().clone()
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.id, b.id);
    for i in 0..a.len() {
        assert_eq!(a.pos[i].x.to_bits(), b.pos[i].x.to_bits(), "x of {i}");
        assert_eq!(a.pos[i].y.to_bits(), b.pos[i].y.to_bits(), "y of {i}");
        assert_eq!(a.vel[i].x.to_bits(), b.vel[i].x.to_bits(), "u of {i}");
        assert_eq!(a.vel[i].y.to_bits(), b.vel[i].y.to_bits(), "v of {i}");
        assert_eq!(a.rho[i].to_bits(), b.rho[i].to_bits(), "rho of {i}");
    }
    // The corners have started to round off.
    assert!(observe::max_speed(&a) > 1e-3, "{}", observe::max_speed(&a));
}

/// Conduction (Eq. 40) coupled with the Marangoni flow it drives: bitwise the same on 1 and 2
/// threads, the thermal energy sum m c_p (T - 300 K) conserved to round-off (adiabatic free surface,
/// antisymmetric pair fluxes), and the temperature range narrowing as heat spreads.
#[test]
fn conduction_is_deterministic_and_conserves_thermal_energy() {
    let cp = 700.0;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (p, mut ph) = heated_droplet();
            ph.conduction = Some(Conduction::constant(20.0, cp));
            let mut sim = Simulation::new(p, ph).unwrap();
            let e0 = meltsph::thermal::thermal_energy(sim.particles(), cp, 300.0);
            for _ in 0..150 {
                sim.step().unwrap();
            }
            (sim.particles().clone(), e0)
        })
    };
    let ((a, e0), (b, _)) = (run(1), run(2));
    let (ta, tb) = (
        a.temperature.as_ref().unwrap(),
        b.temperature.as_ref().unwrap(),
    );
    for i in 0..a.len() {
        assert_eq!(ta[i].to_bits(), tb[i].to_bits(), "T of {i}");
        assert_eq!(a.pos[i].x.to_bits(), b.pos[i].x.to_bits(), "x of {i}");
    }
    // Against the energy above the coldest temperature, the part conduction moves.
    let e1 = meltsph::thermal::thermal_energy(&a, cp, 300.0);
    assert!((e1 - e0).abs() < 1e-12 * e0, "drift {} of {e0}", e1 - e0);
    let (lo, hi) = ta
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), t| (l.min(*t), h.max(*t)));
    // 300 + 2e4 * x over a 10 mm block: 300-500 K at the start.
    assert!(lo > 300.0 + 1e-3 && hi < 500.0 - 1e-3, "{lo} - {hi}");
}

#[test]
fn conduction_without_a_temperature_or_with_a_negative_conductivity_is_refused() {
    let (mut p, mut ph) = heated_droplet();
    ph.surface = None;
    ph.conduction = Some(Conduction::constant(20.0, 700.0));
    let cold = {
        let mut q = p.clone();
        q.temperature = None;
        q
    };
    let err = Simulation::new(cold, ph.clone()).unwrap_err().to_string();
    assert!(err.contains("enable_temperature"), "{err}");
    ph.conduction = Some(Conduction {
        conductivity: Property::piecewise(vec![(300.0, 5.0), (900.0, -1.0)]).unwrap(),
        heat_capacity: Property::constant(700.0),
    });
    let err = Simulation::new(p.clone(), ph.clone())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("conductivity -1 W/(m K)") && err.contains(">= 0"),
        "{err}"
    );
    ph.conduction = Some(Conduction::constant(20.0, 0.0));
    p.temperature.as_mut().unwrap()[0] = 400.0;
    let err = Simulation::new(p, ph).unwrap_err().to_string();
    assert!(
        err.contains("heat capacity 0 J/(kg K)") && err.contains("> 0"),
        "{err}"
    );
}

/// Eq. (48): with surface tension on, the capillary limit takes part; sigma(T) at the
/// temperature that makes it largest.
#[test]
fn surface_tension_brings_the_capillary_limit() {
    let (p, mut ph) = heated_droplet();
    // c0 = 2 m/s, h = 0.3 mm: acoustic 3.75e-5 s; capillary with sigma = 0.05 N/m:
    // 0.25 sqrt(1000 h^3 / (2 pi 0.05)) = 1.46e-4 s. A sigma 100 times larger governs.
    let h = ph.h();
    let sim = Simulation::new(p.clone(), ph.clone()).unwrap();
    assert_eq!(sim.stable_dt().1, meltsph::integrate::DtLimit::Acoustic);
    let surface = ph.surface.as_mut().unwrap();
    surface.sigma.sigma = 5.0;
    // sigma(T) = 5 - 1e-4 (T - 300): largest at the coldest particle.
    let t_min = p
        .temperature
        .as_ref()
        .unwrap()
        .iter()
        .fold(f64::INFINITY, |a, t| a.min(*t));
    let sigma = 5.0 - 1e-4 * (t_min - 300.0);
    let sim = Simulation::new(p, ph).unwrap();
    let (dt, limit) = sim.stable_dt();
    assert_eq!(limit, meltsph::integrate::DtLimit::Capillary);
    let expected = 0.25 * (1000.0 * h * h * h / (2.0 * std::f64::consts::PI * sigma)).sqrt();
    assert!(
        (dt / expected - 1.0).abs() < 1e-12,
        "{dt} against {expected}"
    );
}

/// The fused pass gives the rates of `fluid_rates` and the moments of `surface::moments`,
/// bitwise, with both kernels and with every optional fluid term on.
#[test]
fn fused_fluid_and_moments_pass_equals_the_separate_passes() {
    use meltsph::fluid::{FluidTerms, Rates, fluid_rates, fluid_rates_and_moments, pack};
    use meltsph::neighbours::{CellList, NeighbourList};
    use meltsph::physics::ArtificialViscosity;
    use meltsph::surface::moments::moments;
    use meltsph::{Kernel, with_kernel};
    for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
        let (mut p, mut ph) = heated_droplet();
        ph.kernel = kind;
        ph.xsph = Some(Xsph { eps: 0.3 });
        ph.tensile_correction = Some(TensileCorrection::default());
        ph.artificial_viscosity = Some(ArtificialViscosity { alpha: 0.1 });
        // A disordered, moving state (jitter 0.3 dx) with negative pressures.
        for i in 0..p.len() {
            let s = (i as f64 * 0.618_034).fract() - 0.5;
            let c = (i as f64 * 0.414_214).fract() - 0.5;
            p.pos[i] += Vec2::new(s, c) * (0.3 * ph.dx);
            p.vel[i] = Vec2::new(c, -s) * 0.01;
            p.rho[i] = 1000.0 * (1.0 + 0.01 * s);
            p.pressure[i] = ph.c0 * ph.c0 * (p.rho[i] - ph.rho0);
        }
        // Two coincident particles, which the moments leave out of each other's sums.
        let mid = p.len() / 2;
        p.pos[mid + 1] = p.pos[mid];
        let kernel = Kernel::new(ph.kernel, ph.h());
        let terms = FluidTerms::new(&ph, kernel.w(ph.dx));
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, 1.1 * kernel.support(), &mut list);
        let mut points = Vec::new();
        pack(&p, &mut points);
        let (mut r1, mut r2) = (
            vec![Rates::default(); p.len()],
            vec![Rates::default(); p.len()],
        );
        let (mut m1, mut m2) = (Vec::new(), Vec::new());
        with_kernel!(kernel, |k| {
            fluid_rates(&k, &terms, &points, &list, None, &mut r1);
            moments(&k, &p, &list, &mut m1);
            fluid_rates_and_moments(&k, &terms, &points, &list, &mut r2, &mut m2);
        });
        assert_eq!(m1.len(), m2.len());
        for i in 0..p.len() {
            let bits = |v: Vec2| (v.x.to_bits(), v.y.to_bits());
            assert_eq!(bits(r1[i].acc), bits(r2[i].acc), "{kind:?} acc of {i}");
            assert_eq!(
                r1[i].drho.to_bits(),
                r2[i].drho.to_bits(),
                "{kind:?} drho of {i}"
            );
            assert_eq!(bits(r1[i].xsph), bits(r2[i].xsph), "{kind:?} xsph of {i}");
            assert_eq!(
                m1[i].gamma.to_bits(),
                m2[i].gamma.to_bits(),
                "{kind:?} gamma of {i}"
            );
            assert_eq!(
                bits(m1[i].grad_c),
                bits(m2[i].grad_c),
                "{kind:?} grad c of {i}"
            );
            for (a, b) in m1[i].a.iter().zip(m2[i].a.iter()) {
                assert_eq!(a.to_bits(), b.to_bits(), "{kind:?} A of {i}");
            }
        }
        // The scene has a surface: the sums are not trivially the full-support values.
        assert!(m1.iter().any(|m| m.grad_c.norm() > 0.2 / ph.h()));
    }
}

/// The steps record whether a particle has left its half skin as they move the particles; a
/// change made through `particles_mut` is checked afresh, so moving one particle far away
/// between steps rebuilds the list and gives it its new neighbours.
#[test]
fn a_change_through_particles_mut_rebuilds_the_neighbour_list() {
    let (p, ph) = dam_break(0.01);
    let mut sim = Simulation::new(p, ph).unwrap();
    sim.step().unwrap();
    let before = sim.counters().rebuilds;
    sim.compute_rates();
    assert_eq!(sim.counters().rebuilds, before, "nothing moved: no rebuild");
    let i = (0..sim.particles().len())
        .find(|&i| sim.particles().kind[i] == Kind::Fluid)
        .unwrap();
    // Into the column, 0.1 m (10 dx) above where it was.
    let target = sim.particles().pos[i] + Vec2::new(0.0, 0.1);
    sim.particles_mut().pos[i] = target;
    sim.compute_rates();
    assert_eq!(sim.counters().rebuilds, before + 1);
    let pos = &sim.particles().pos;
    let support2 = sim.kernel().support().powi(2);
    let mut expected: Vec<u32> = (0..pos.len() as u32)
        .filter(|&j| j as usize != i && (pos[j as usize] - target).norm_squared() < support2)
        .collect();
    let mut got: Vec<u32> = sim
        .neighbours()
        .of(i)
        .iter()
        .copied()
        .filter(|&j| (pos[j as usize] - target).norm_squared() < support2)
        .collect();
    expected.sort_unstable();
    got.sort_unstable();
    assert!(expected.len() > 10, "{} neighbours", expected.len());
    assert_eq!(got, expected);
}

/// A dam break resumed from its state, saved part way and read back through the binary
/// encoding of a checkpoint, continues bitwise as the run that never stopped, through the
/// neighbour rebuilds and re-orderings of the particle arrays after the save.
#[test]
fn a_resumed_dam_break_continues_bitwise() {
    let (p, ph) = dam_break(0.01);
    let mut straight = Simulation::new(p.clone(), ph.clone()).unwrap();
    let mut first = Simulation::new(p, ph).unwrap();
    let (half, steps) = (300, 600);
    for _ in 0..half {
        first.step().unwrap();
    }
    let bytes = postcard::to_stdvec(&first.state()).unwrap();
    let at_save = first.counters().clone();
    drop(first);
    let state: meltsph::SimulationState = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(state.steps(), half);
    let mut resumed = Simulation::resume(state).unwrap();
    for _ in 0..steps {
        straight.step().unwrap();
    }
    for _ in half..steps {
        resumed.step().unwrap();
    }
    let c = straight.counters();
    assert!(c.rebuilds > at_save.rebuilds + 2, "{at_save:?} -> {c:?}");
    assert!(c.reorders > at_save.reorders, "{at_save:?} -> {c:?}");
    assert_eq!(
        postcard::to_stdvec(straight.particles()).unwrap(),
        postcard::to_stdvec(resumed.particles()).unwrap()
    );
    assert_eq!(straight.time().to_bits(), resumed.time().to_bits());
    assert_eq!(c, resumed.counters());
}
