//! Integration tests of heat transfer in a simulation: the energy audit closes with the laser,
//! the losses, Dirichlet walls and melting; mass is conserved exactly; a pulse is integrated
//! exactly however the steps fall; a step does not jump over a narrow phase-change band; the
//! fused conduction is the standalone sum; 1 and 2 threads agree bitwise.

use meltsph::fluid::{self, FluidTerms, PassOutputs};
use meltsph::geometry::{lattice_block, tank_walls};
use meltsph::kernel::{CubicSpline, SphKernel};
use meltsph::laser::{AbsorptionGrid, Beam, Laser};
use meltsph::losses::Losses;
use meltsph::neighbours::NeighbourList;
use meltsph::phase::PhaseChange;
use meltsph::physics::{Conduction, Viscosity};
use meltsph::property::{Piece, Property};
use meltsph::surface::{
    CurvatureScheme, GradientScheme, Marangoni, Recoil, SigmaModel, SurfacePhysics,
};
use meltsph::thermal::{self, EnthalpyCurve};
use meltsph::{Kind, Particles, Physics, Simulation, Vec2, observe};

const RHO: f64 = 4420.0;
const CP: f64 = 700.0;
const DX: f64 = 4e-6;

/// A heat capacity c with a band [tm - band/2, tm + band/2] carrying latent heat `l`.
fn cp_with_band(c: f64, tm: f64, band: f64, l: f64) -> Property {
    let p = |from, a| Piece {
        from,
        a,
        b: 0.0,
        t0: 0.0,
    };
    Property::from_pieces(
        vec![
            p(1.0, c),
            p(tm - 0.5 * band, c + l / band),
            p(tm + 0.5 * band, c),
        ],
        10_000.0,
    )
    .unwrap()
}

/// A slab of material [0, nx dx] x [-ny dx, 0] at 300 K on three layers of Dirichlet walls at
/// 300 K (bottom), with adiabatic side walls; melting at 1900 K over a 100 K band.
fn slab(nx: usize, ny: usize) -> (Particles, Physics) {
    let mut p = Particles::new();
    let (w, d) = (nx as f64 * DX, ny as f64 * DX);
    for x in lattice_block(Vec2::new(0.0, -d), Vec2::new(w, 0.0), DX) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    for x in tank_walls(Vec2::new(0.0, -d), Vec2::new(w, 0.0), DX, 3, true) {
        p.push(Kind::Wall, x, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    p.enable_temperature(300.0);
    p.set_dirichlet(|x| x.y < -d);
    let mut ph = Physics::new(DX, RHO, 50.0);
    ph.viscosity = Some(Viscosity::Temperature {
        mu: Property::piecewise(vec![(1850.0, 0.05), (1950.0, 0.005)]).unwrap(),
    });
    ph.conduction = Some(Conduction {
        conductivity: Property::piecewise(vec![(300.0, 10.0), (1900.0, 30.0)]).unwrap(),
        heat_capacity: cp_with_band(CP, 1900.0, 100.0, 2.9e5),
    });
    ph.phase = Some(PhaseChange::new(1900.0, 100.0, 2.9e5));
    ph.losses = Some(Losses {
        ambient_temperature: 300.0,
        convection_coefficient: 20.0,
        emissivity: 0.45,
        evaporation: Some(Recoil::new(9.83e6, 0.04585, 3533.0)),
    });
    ph.laser = Some(Laser {
        beam: Beam::Pulse {
            energy: 2e-4,
            duration: 0.7e-6,
            start: 0.13e-6,
            centre: 0.5 * w,
            radius: 0.15 * w,
        },
        absorptivity: 0.6,
        grid: AbsorptionGrid::covering(0.0, w, DX),
    });
    (p, ph)
}

fn material_mass(p: &Particles) -> f64 {
    (0..p.len())
        .filter(|&i| p.kind[i].is_material())
        .map(|i| p.mass[i])
        .sum()
}

#[test]
fn the_energy_audit_closes_with_laser_losses_dirichlet_walls_and_melting() {
    let (mut p, ph) = slab(60, 20);
    // The Dirichlet bottom at 800 K heats the slab from below while the pulse heats the top.
    for i in 0..p.len() {
        if p.is_dirichlet(i) {
            p.temperature.as_mut().unwrap()[i] = 800.0;
        }
    }
    let mass0 = material_mass(&p);
    let mut sim = Simulation::new(p, ph).unwrap();
    // Everything starts solid at 300 K.
    assert_eq!(sim.particles().count(Kind::Fluid), 0);
    let mut melted_during = 0;
    while sim.time() < 2.0e-6 {
        sim.step().unwrap();
        melted_during = melted_during.max(sim.particles().count(Kind::Fluid));
    }
    let p = sim.particles();
    let b = sim.energy_balance().unwrap();
    let a = b.audit;
    // The pulse is over and was absorbed whole: every column has material, and the beam's
    // tails beyond the grid (3.33 radii from the centre) carry erfc(sqrt(2) 3.33) = 2.7e-11 of
    // it.
    let laser = sim.physics().laser.as_ref().unwrap();
    let delivered = laser.absorptivity * laser.beam_energy(0.0, 2.0e-6);
    assert!(
        (a.laser / delivered - 1.0).abs() < 1e-10,
        "{} vs {delivered}",
        a.laser
    );
    assert!(a.laser < delivered);
    // Heat came in through the Dirichlet bottom and left through the surface (losses,
    // evaporation).
    assert!(a.dirichlet < 0.0, "{a:?}");
    assert!(a.convection > 0.0 && a.radiation > 0.0 && a.evaporation > 0.0);
    // The books close to round-off.
    assert!(
        b.residual().abs() < 1e-10 * a.laser,
        "residual {} of {} J/m absorbed ({:?})",
        b.residual(),
        a.laser,
        a
    );
    assert!(b.error() < 1e-10);
    // Melting happened, and the record of it stays.
    let max_t = p.max_temperature.as_ref().unwrap();
    let ph = sim.physics().phase.as_ref().unwrap();
    let ever = max_t.iter().filter(|t| ph.ever_melted(**t)).count();
    assert!(
        melted_during > 0 && ever > 0,
        "{melted_during} fluid, {ever} melted"
    );
    // Mass is conserved exactly (evaporation takes energy, not mass).
    assert_eq!(material_mass(p).to_bits(), mass0.to_bits());
    assert!(a.evaporated_mass > 0.0 && a.evaporated_mass < 1e-6 * mass0);
}

#[test]
fn a_step_does_not_jump_over_a_narrow_band() {
    // One particle under a uniform beam, alone (no neighbour): its enthalpy grows at exactly
    // P / m. With a band of 1 K and steps that raise T by ~60 K, the particle still spends
    // L m / P in the band (the apparent heat capacity stepping T would cross it in one step
    // and keep the latent heat).
    let mut p = Particles::new();
    let m = RHO * DX * DX;
    p.push(
        Kind::Fluid,
        Vec2::new(0.5 * DX, -0.5 * DX),
        Vec2::zeros(),
        RHO,
        m,
    );
    p.enable_temperature(300.0);
    let (tm, band, l) = (1000.0, 1.0, 1e5);
    let mut ph = Physics::new(DX, RHO, 1.0);
    ph.conduction = Some(Conduction {
        conductivity: Property::constant(20.0),
        heat_capacity: cp_with_band(CP, tm, band, l),
    });
    ph.phase = Some(PhaseChange::new(tm, band, l));
    let q = 4e10;
    ph.laser = Some(Laser {
        beam: Beam::Uniform {
            intensity: q,
            start: 0.0,
            end: 1.0,
        },
        absorptivity: 1.0,
        grid: AbsorptionGrid::covering(0.0, DX, DX),
    });
    let power = q * DX;
    let curve = EnthalpyCurve::new(&ph.conduction.as_ref().unwrap().heat_capacity);
    let h0 = curve.enthalpy(300.0);
    let mut sim = Simulation::new(p, ph).unwrap();
    let (dt, _) = sim.stable_dt();
    let rise_per_step = power * dt / (m * CP);
    assert!(rise_per_step > 50.0 * band, "{rise_per_step} K per step");
    let mut in_band = 0.0;
    let t_plateau = l * m / power;
    while sim.time() < 3.0 * t_plateau {
        sim.step().unwrap();
        let t = sim.particles().temperature.as_ref().unwrap()[0];
        let h = sim.particles().enthalpy.as_ref().unwrap()[0];
        // The enthalpy is exactly the energy absorbed, the temperature its inverse.
        let exact = h0 + power * sim.time() / m;
        assert!((h / exact - 1.0).abs() < 1e-12, "{h} vs {exact}");
        assert_eq!(t, curve.temperature(h));
        if (tm - 0.5 * band..=tm + 0.5 * band).contains(&t) {
            in_band += dt;
        }
    }
    // The time at the band is the latent heat's, to one step.
    assert!(
        (in_band - t_plateau).abs() <= 1.0001 * dt,
        "{in_band} s in the band, {t_plateau} s expected (dt = {dt})"
    );
}

#[test]
fn the_fused_conduction_is_the_standalone_sum() {
    let (p, mut ph) = slab(30, 12);
    ph.laser = None;
    let mut sim = Simulation::new(p, ph).unwrap();
    // A hot spot, solid and melted material, walls of both kinds.
    {
        let p = sim.particles_mut();
        let t = p.temperature.as_mut().unwrap();
        for i in 0..t.len() {
            let x = p.pos[i];
            if p.kind[i].is_material() {
                t[i] = 300.0 + 2500.0 * (-((x.x - 60e-6).powi(2) + x.y.powi(2)) / 4e-10).exp();
            }
        }
    }
    sim.compute_rates();
    let p = sim.particles();
    assert!(p.count(Kind::Fluid) > 0 && p.count(Kind::Solid) > 0);
    let k = CubicSpline::new(sim.physics().h());
    let list: &NeighbourList = sim.neighbours();
    let mut points = Vec::new();
    fluid::pack(p, &mut points);
    let c = sim.physics().conduction.clone().unwrap();
    let mut heat = Vec::new();
    thermal::pack(p, Some(&c.conductivity), None, &mut heat);
    let mut alone = Vec::new();
    thermal::conduction_rates(&k, &points, &heat, list, &mut alone);
    let mut terms_physics = sim.physics().clone();
    terms_physics.viscosity = None;
    let terms = FluidTerms::new(&terms_physics, k.w(DX));
    // The fused pass's conduction (empty when `conduct` is false), with or without the
    // surface moments.
    let fused_pass = |moments: Option<&mut Vec<_>>, conduct: bool| {
        let mut rates = vec![Default::default(); p.len()];
        let mut heat_rate = Vec::new();
        fluid::pair_pass(
            &k,
            &terms,
            &points,
            Some(&heat),
            list,
            None,
            &mut rates,
            PassOutputs {
                moments,
                heat_rate: conduct.then_some(&mut heat_rate),
            },
        );
        heat_rate
    };
    let mut moments = Vec::new();
    let fused = fused_pass(Some(&mut moments), true);
    assert!(alone.iter().any(|r| *r != 0.0));
    for i in 0..p.len() {
        assert_eq!(fused[i].to_bits(), alone[i].to_bits(), "particle {i}");
    }
    // Without the moments (no surface physics) the fixed particles conduct the same.
    let heat_only = fused_pass(None, true);
    assert!((0..p.len()).any(|i| p.kind[i] == Kind::Solid && alone[i] != 0.0));
    for i in 0..p.len() {
        assert_eq!(
            heat_only[i].to_bits(),
            alone[i].to_bits(),
            "particle {i}, heat alone"
        );
    }
    // Solid material has its moments (its free surface is detected), walls do not.
    for i in 0..p.len() {
        match p.kind[i] {
            Kind::Wall => assert_eq!(moments[i].gamma, 0.0),
            _ => assert!(moments[i].gamma > 0.0),
        }
    }
    // A solid particle's moments are the sums over all its neighbours that a fluid particle
    // gets (`moments_of_points`, the solid counted as fluid), bitwise.
    let mut as_fluid = points.clone();
    for (q, kind) in as_fluid.iter_mut().zip(&p.kind) {
        if *kind == Kind::Solid {
            q.fluid = 1.0;
        }
    }
    let mut expected = Vec::new();
    meltsph::surface::moments::moments_of_points(&k, &as_fluid, list, &mut expected);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Solid) {
        assert_eq!(moments[i], expected[i], "solid particle {i}");
    }
    // The moments do not depend on whether the pass conducts: without the conduction rate
    // (the heat records still read, for the solid flag) they are bitwise the same.
    let mut moments_only = Vec::new();
    assert!(fused_pass(Some(&mut moments_only), false).is_empty());
    for i in 0..p.len() {
        assert_eq!(moments_only[i], moments[i], "particle {i}, moments alone");
    }
}

/// A melting slab under a moving beam with every thermal term and the surface forces.
fn busy_slab() -> (Particles, Physics) {
    let (p, mut ph) = slab(40, 14);
    let w = 40.0 * DX;
    ph.laser = Some(Laser {
        beam: Beam::Moving {
            power: 60.0,
            radius: 0.2 * w,
            start: 0.0,
            end: 1.0,
            x0: 0.3 * w,
            speed: 20.0,
        },
        absorptivity: 0.5,
        grid: AbsorptionGrid::covering(0.0, w, DX),
    });
    let mut surface = SurfacePhysics::tension(1.0, CurvatureScheme::Geometric);
    surface.sigma = SigmaModel {
        sigma: 1.0,
        dsigma_dt: -0.28e-3,
        t_ref: 1850.0,
    };
    surface.marangoni = Some(Marangoni::new(GradientScheme::Interpolation));
    surface.recoil = Some(Recoil::new(9.83e6, 0.04585, 3533.0));
    ph.surface = Some(surface);
    (p, ph)
}

fn run_busy(threads: usize, steps: usize) -> (Particles, thermal::EnergyBalance) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (p, ph) = busy_slab();
        let mut sim = Simulation::new(p, ph).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        (sim.particles().clone(), sim.energy_balance().unwrap())
    })
}

#[test]
fn one_and_two_threads_give_bitwise_identical_thermal_states() {
    let (a, ba) = run_busy(1, 150);
    let (b, bb) = run_busy(2, 150);
    assert!(a.count(Kind::Fluid) > 0, "the run melts something");
    assert!(observe::max_speed(&a) > 0.0, "and the melt moves");
    assert_eq!(a.id, b.id);
    assert_eq!(a.kind, b.kind);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(a.temperature.as_ref().unwrap()),
        bits(b.temperature.as_ref().unwrap())
    );
    assert_eq!(
        bits(a.enthalpy.as_ref().unwrap()),
        bits(b.enthalpy.as_ref().unwrap())
    );
    assert_eq!(bits(&a.rho), bits(&b.rho));
    for i in 0..a.len() {
        assert_eq!(a.pos[i].x.to_bits(), b.pos[i].x.to_bits(), "x of {i}");
        assert_eq!(a.vel[i].y.to_bits(), b.vel[i].y.to_bits(), "v of {i}");
    }
    assert_eq!(ba, bb);
    assert!(ba.error() < 1e-10, "{ba:?}");
}

#[test]
fn a_uniform_temperature_gives_the_constant_viscosity() {
    // mu(T) at one temperature everywhere is the constant mu: the harmonic mean of equal
    // viscosities is the viscosity (to round-off of 2 mu mu / (mu + mu)).
    let run = |visc: Viscosity| {
        let (p, mut ph) = slab(20, 10);
        ph.viscosity = Some(visc);
        ph.laser = None;
        ph.losses = None;
        ph.phase = None;
        let mut sim = Simulation::new(p, ph).unwrap();
        {
            let p = sim.particles_mut();
            for i in 0..p.len() {
                if p.kind[i] == Kind::Fluid {
                    p.vel[i] = Vec2::new(1e3 * p.pos[i].y * p.pos[i].y / DX, 0.0);
                }
            }
        }
        sim.compute_rates().to_vec()
    };
    let mu = 0.02;
    let a = run(Viscosity::Constant { mu: 2.0 * mu });
    // mu(300 K) = 2 mu on the ramp.
    let b = run(Viscosity::Temperature {
        mu: Property::piecewise(vec![(200.0, mu), (400.0, 3.0 * mu)]).unwrap(),
    });
    let scale = a.iter().map(|r| r.acc.norm()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    for (ra, rb) in a.iter().zip(&b) {
        assert!((ra.acc - rb.acc).norm() <= 1e-13 * scale);
    }
}

/// A strip of `nx` columns and `ny` rows of material under a uniform flux, at rest, with
/// `mirror` walls: three columns of walls on each side copying the columns they mirror.
fn heated_strip(nx: usize, ny: usize, mirror: bool) -> Simulation {
    let (w, d) = (nx as f64 * DX, ny as f64 * DX);
    let mut p = Particles::new();
    for x in lattice_block(Vec2::new(0.0, -d), Vec2::new(w, 0.0), DX) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    p.enable_temperature(300.0);
    if mirror {
        let n = p.len();
        for side in [-1.0, 1.0] {
            for i in 0..n {
                let x = p.pos[i];
                // Columns within three spacings of the side, mirrored across it.
                let (edge, dist) = if side < 0.0 { (0.0, x.x) } else { (w, w - x.x) };
                if dist < 3.0 * DX {
                    let image = Vec2::new(edge + side * dist, x.y);
                    let wall = p.push(Kind::Wall, image, Vec2::zeros(), RHO, RHO * DX * DX);
                    p.temperature.as_mut().unwrap()[wall] = 300.0;
                    p.set_mirror(wall, i);
                }
            }
        }
    }
    let mut ph = Physics::new(DX, RHO, 0.01);
    ph.conduction = Some(Conduction::constant(20.0, CP));
    ph.laser = Some(Laser {
        beam: Beam::Uniform {
            intensity: 2e8,
            start: 0.0,
            end: 1.0,
        },
        absorptivity: 1.0,
        grid: AbsorptionGrid::covering(0.0, w, DX),
    });
    Simulation::new(p, ph).unwrap()
}

/// (y, T) of the column nearest x, by depth.
fn column(sim: &Simulation, x: f64) -> Vec<(f64, f64)> {
    let p = sim.particles();
    let t = p.temperature.as_ref().unwrap();
    let mut out: Vec<(f64, f64)> = (0..p.len())
        .filter(|&i| p.kind[i].is_material() && (p.pos[i].x - x).abs() < 0.5 * DX)
        .map(|i| (p.pos[i].y, t[i]))
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out
}

#[test]
fn mirror_walls_make_a_narrow_strip_behave_as_an_infinite_slab() {
    let (ny, steps) = (30, 150);
    let mut narrow = heated_strip(4, ny, true);
    // Wide enough that its free edges' lag does not reach the centre (the diffusion length
    // after the run is 6.5 dx; the centre is 100 dx from the edges).
    let mut wide = heated_strip(200, ny, false);
    for _ in 0..steps {
        narrow.step().unwrap();
        wide.step().unwrap();
    }
    assert_eq!(narrow.time(), wide.time());
    let centre = column(&wide, 100.5 * DX);
    // Every column of the mirrored strip is the wide slab's centre column, to round-off.
    for c in 0..4 {
        let col = column(&narrow, (c as f64 + 0.5) * DX);
        assert_eq!(col.len(), centre.len());
        for ((y, t), (yc, tc)) in col.iter().zip(&centre) {
            assert_eq!(y, yc);
            assert!(
                (t - tc).abs() < 1e-10 * (tc - 300.0).abs().max(1e-3),
                "column {c} at {y}: {t} vs {tc}"
            );
        }
    }
    // The free edges of the unmirrored slab lag (the truncated support): the mirrors matter.
    let edge = column(&wide, 0.5 * DX);
    assert!((edge[0].1 - centre[0].1).abs() > 1e-3 * (centre[0].1 - 300.0));
    // The planes of symmetry take no net heat, and the audit closes.
    let b = narrow.energy_balance().unwrap();
    assert!(
        b.audit.dirichlet.abs() < 1e-10 * b.audit.laser,
        "{:?}",
        b.audit
    );
    assert!(b.error() < 1e-10);
}

/// A strip of 4 columns and `ny` rows between mirror sides at the linear temperature
/// T = 800 K + G y (y < 0, G = -2e6 K/m), its top held at `held` K by three rows of walls:
/// image walls (the antisymmetric images of the rows below, corners point-reflected) when
/// `image`, else walls at `held` (the paper's Dirichlet layers).
fn held_strip(ny: usize, held: f64, image: bool) -> Simulation {
    const G: f64 = -2e6;
    let (w, d) = (4.0 * DX, ny as f64 * DX);
    let mut p = Particles::new();
    for x in lattice_block(Vec2::new(0.0, -d), Vec2::new(w, 0.0), DX) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    p.enable_temperature(300.0);
    let material = p.len();
    for i in 0..material {
        p.temperature.as_mut().unwrap()[i] = 800.0 + G * p.pos[i].y;
    }
    // The partner of a point beyond the sides or the top: reflected across each plane it is
    // beyond; walls only where some reflection lands on material.
    let reflect = |x: Vec2| {
        let rx = if x.x < 0.0 {
            -x.x
        } else if x.x > w {
            2.0 * w - x.x
        } else {
            x.x
        };
        Vec2::new(rx, if x.y > 0.0 { -x.y } else { x.y })
    };
    let find = |p: &Particles, x: Vec2| {
        (0..material)
            .find(|&i| (p.pos[i] - x).norm() < 1e-3 * DX)
            .unwrap()
    };
    let beyond = lattice_block(
        Vec2::new(-3.0 * DX, -d),
        Vec2::new(w + 3.0 * DX, 3.0 * DX),
        DX,
    );
    for x in beyond {
        if (0.0..w).contains(&x.x) && x.y < 0.0 {
            continue;
        }
        let partner = find(&p, reflect(x));
        let wall = p.push(Kind::Wall, x, Vec2::zeros(), RHO, RHO * DX * DX);
        p.temperature.as_mut().unwrap()[wall] = held;
        if x.y > 0.0 && image {
            p.set_image(wall, partner, held);
        } else if x.y > 0.0 {
            p.set_dirichlet(|y| y == x);
        } else {
            p.set_mirror(wall, partner);
        }
    }
    let mut ph = Physics::new(DX, RHO, 0.01);
    ph.conduction = Some(Conduction::constant(20.0, CP));
    Simulation::new(p, ph).unwrap()
}

#[test]
fn image_walls_hold_the_plane_of_the_volumes_to_second_order() {
    // The linear field's plane value, 800 K at y = 0: image walls continue the field linearly,
    // so the rows whose support reaches no further than the walls keep their temperature (the
    // lattice Laplacian of a linear field is zero); the paper's walls at 800 K hold 800 K at
    // y = dx/2, a kink that heats the top row.
    // 40 rows: the free bottom's lag reaches up by the support (3 rows) per evaluation, 30 rows
    // in the five steps' ten evaluations.
    let ny = 40;
    let change = |image: bool| {
        let mut sim = held_strip(ny, 800.0, image);
        let before = column(&sim, 1.5 * DX);
        sim.compute_rates();
        if image {
            // The wall at dx/2 above a column is 2 T_b - T(-dx/2) = 800 + G dx/2 (not T_b - T
            // or 2 T_b + T): the linear field itself.
            let p = sim.particles();
            let t = p.temperature.as_ref().unwrap();
            for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Wall) {
                let x = p.pos[i];
                if x.y > 0.0 {
                    let expected = 800.0 - 2e6 * x.y;
                    assert!(
                        (t[i] - expected).abs() < 1e-9,
                        "{x:?}: {} vs {expected}",
                        t[i]
                    );
                }
            }
        }
        for _ in 0..5 {
            sim.step().unwrap();
        }
        let after = column(&sim, 1.5 * DX);
        (0..3)
            .map(|r| (after[r].1 - before[r].1).abs())
            .fold(0.0, f64::max)
    };
    let (image, layers) = (change(true), change(false));
    // A rise of G dx / 2 = 4 K across half a spacing: the paper's walls move the top row by a
    // sizeable fraction of it, the image walls by round-off.
    assert!(layers > 1e-2, "the paper's walls: {layers} K");
    assert!(
        image < 1e-9 * layers,
        "image walls: {image} K against {layers} K"
    );
}

#[test]
fn an_image_wall_must_be_a_mirror_held_at_a_positive_temperature() {
    let mut p = Particles::new();
    p.push(
        Kind::Fluid,
        Vec2::new(0.5 * DX, -0.5 * DX),
        Vec2::zeros(),
        RHO,
        RHO * DX * DX,
    );
    let w = p.push(
        Kind::Wall,
        Vec2::new(0.5 * DX, 0.5 * DX),
        Vec2::zeros(),
        RHO,
        RHO * DX * DX,
    );
    p.enable_temperature(300.0);
    p.set_image(w, 0, 800.0);
    let mut ph = Physics::new(DX, RHO, 0.01);
    ph.conduction = Some(Conduction::constant(20.0, CP));
    assert!(Simulation::new(p.clone(), ph.clone()).is_ok());
    p.image_held.as_mut().unwrap()[w] = -1.0;
    let e = Simulation::new(p.clone(), ph.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("image wall"), "{e}");
    p.image_held.as_mut().unwrap()[w] = f64::NAN;
    p.image_held.as_mut().unwrap()[0] = 800.0;
    let e = Simulation::new(p, ph).err().unwrap().to_string();
    assert!(e.contains("image wall"), "{e}");
}

/// A run resumed from its state, saved part way and read back through the binary encoding
/// of a checkpoint, continues bitwise as the run that never stopped: heat, laser, losses,
/// melting, surface tension, Marangoni and recoil on, saved while the pool is
/// liquid and resolidifying after (the re-orderings and rebuilds of a flowing run are the dam
/// break's test in `core.rs`).
#[test]
fn a_resumed_run_continues_bitwise() {
    let (p, ph) = busy_slab();
    let mut straight = Simulation::new(p.clone(), ph.clone()).unwrap();
    let mut first = Simulation::new(p, ph).unwrap();
    let (half, steps) = (200, 400);
    for _ in 0..half {
        first.step().unwrap();
    }
    let bytes = postcard::to_stdvec(&first.state()).unwrap();
    let fluid_at_save = first.particles().count(Kind::Fluid);
    drop(first);
    let state: meltsph::SimulationState = postcard::from_bytes(&bytes).unwrap();
    let mut resumed = Simulation::resume(state).unwrap();
    for _ in 0..steps {
        straight.step().unwrap();
    }
    for _ in half..steps {
        resumed.step().unwrap();
    }
    let (a, b) = (straight.particles(), resumed.particles());
    assert!(fluid_at_save > 0, "the save falls while the pool is liquid");
    assert_eq!(a.count(Kind::Fluid), 0, "and resolidifies after it");
    // Bitwise: the encodings of the particles are equal byte for byte.
    assert_eq!(
        postcard::to_stdvec(a).unwrap(),
        postcard::to_stdvec(b).unwrap()
    );
    assert_eq!(straight.time().to_bits(), resumed.time().to_bits());
    let (ca, cb) = (straight.counters(), resumed.counters());
    assert_eq!(ca, cb);
    assert_eq!(straight.energy_balance(), resumed.energy_balance());
    assert_eq!(straight.last_step(), resumed.last_step());
}
