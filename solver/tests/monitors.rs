//! The run-time monitors of `Physics::monitors`: each trips on a scene built to trip it, naming
//! the step, time, particle and quantity, and stays quiet on a gentle scene.

use meltsph::geometry::{lattice_block, tank_walls};
use meltsph::physics::{DomainAction, Viscosity};
use meltsph::{Kind, Particles, Physics, Simulation, SimulationError, Vec2};

const DX: f64 = 0.01;
const RHO0: f64 = 1000.0;
const C0: f64 = 10.0;

/// A block of fluid at rest, 0.1 x 0.1 m, dx = 1 cm, without walls.
fn block() -> Particles {
    let mut p = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(0.1, 0.1), DX) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO0, RHO0 * DX * DX);
    }
    p
}

/// The block and, far to its right, a lone particle flying away at 100 m/s.
fn block_and_projectile() -> Particles {
    let mut p = block();
    p.push(
        Kind::Fluid,
        Vec2::new(0.3, 0.05),
        Vec2::new(100.0, 0.0),
        RHO0,
        RHO0 * DX * DX,
    );
    p
}

#[test]
fn a_particle_leaving_the_domain_stops_the_run() {
    let p = block_and_projectile();
    let lone = p.len() - 1;
    let mut sim = Simulation::new(p, Physics::new(DX, RHO0, C0)).unwrap();
    // The default box: the initial bounding box (0.295 m wide) grown by half of it each side.
    let [lo, hi] = sim.domain().unwrap();
    assert!((hi.x - 0.3 - 0.5 * 0.295).abs() < 1e-12, "{lo:?} {hi:?}");
    assert!((lo.y - 0.005 + 0.5 * 0.295).abs() < 1e-12, "{lo:?} {hi:?}");
    let err = loop {
        match sim.step() {
            Ok(_) => assert!(sim.counters().steps < 100, "never left"),
            Err(e) => break e,
        }
    };
    let SimulationError::LeftDomain {
        id, outside, step, ..
    } = &err
    else {
        panic!("expected LeftDomain, got {err}");
    };
    assert_eq!(*id as usize, lone);
    assert_eq!(*outside, 1);
    assert_eq!(*step, sim.counters().steps);
    // 0.1475 m past its start at 100 m/s: 1.475 ms, with dt = 0.25 h / c0 = 0.375 ms.
    assert!((1.475e-3..1.475e-3 + 3.75e-4 + 1e-12).contains(&sim.time()));
    let msg = err.to_string();
    assert!(msg.contains("left the domain box"), "{msg}");
    assert!(msg.contains(&format!("particle {lone} ")), "{msg}");
    assert_eq!(err.monitor(), "left-domain");
}

#[test]
fn a_scene_that_continues_counts_the_particles_outside() {
    let mut ph = Physics::new(DX, RHO0, C0);
    ph.monitors.domain.as_mut().unwrap().action = DomainAction::Continue;
    let mut sim = Simulation::new(block_and_projectile(), ph).unwrap();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    assert_eq!(sim.counters().outside_domain, 1);
    assert_eq!(sim.counters().max_outside_domain, 1);
}

#[test]
fn a_block_at_rest_stays_in_its_domain() {
    let mut sim = Simulation::new(block(), Physics::new(DX, RHO0, C0)).unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    assert_eq!(sim.counters().max_outside_domain, 0);
}

/// A very viscous block: the viscous limit 0.125 rho h^2 / mu sets the step.
fn viscous_physics() -> Physics {
    let mut ph = Physics::new(DX, RHO0, C0);
    ph.viscosity = Some(Viscosity::Constant { mu: 200.0 });
    ph
}

#[test]
fn a_collapsing_time_step_stops_the_run() {
    let mut sim = Simulation::new(block(), viscous_physics()).unwrap();
    let info = sim.step().unwrap();
    assert_eq!(info.limit, meltsph::integrate::DtLimit::Viscous);
    let floor = sim.time_step_floor().unwrap();
    assert_eq!(floor, 0.1 * info.dt);
    // One particle's density falls to 5 % of rho0: the viscous step falls twenty-fold.
    let victim = 37;
    let id = sim.particles().id[victim];
    sim.particles_mut().rho[victim] = 0.05 * RHO0;
    let err = sim.step().unwrap_err();
    let SimulationError::TimeStepFloor {
        id: got,
        step,
        dt,
        limit,
        ..
    } = &err
    else {
        panic!("expected TimeStepFloor, got {err}");
    };
    assert_eq!(*got, id);
    assert_eq!(*step, 1);
    assert_eq!(*limit, "viscous");
    assert!(*dt < floor && (*dt - 0.05 * info.dt).abs() < 1e-12 * info.dt);
    let msg = err.to_string();
    assert!(msg.contains("below the scene's floor"), "{msg}");
    assert!(msg.contains("step 1, t = "), "{msg}");
}

#[test]
fn a_steady_viscous_block_keeps_its_time_step() {
    let mut sim = Simulation::new(block(), viscous_physics()).unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    assert!(sim.last_step().unwrap().dt > sim.time_step_floor().unwrap());
}

/// Fluid at rest in a closed tank of three wall layers, no gravity.
fn tank() -> Particles {
    let mut p = block();
    for x in tank_walls(Vec2::zeros(), Vec2::new(0.1, 0.1), DX, 3, false) {
        p.push(Kind::Wall, x, Vec2::zeros(), RHO0, RHO0 * DX * DX);
    }
    p
}

#[test]
fn a_fluid_particle_inside_a_wall_stops_the_run() {
    let mut p = tank();
    // A fluid particle 0.1 dx above the centre of a wall particle of the floor's first layer.
    let wall = (0..p.len())
        .find(|&i| p.kind[i] == Kind::Wall && (p.pos[i] - Vec2::new(0.055, -0.005)).norm() < 1e-9)
        .unwrap();
    let at = p.pos[wall] + Vec2::new(0.0, 0.1 * DX);
    p.push(Kind::Fluid, at, Vec2::zeros(), RHO0, RHO0 * DX * DX);
    let intruder = p.len() - 1;
    let mut sim = Simulation::new(p, Physics::new(DX, RHO0, C0)).unwrap();
    let err = sim.step().unwrap_err();
    let SimulationError::WallPenetration {
        id,
        wall_id,
        distance,
        step,
        time,
        ..
    } = &err
    else {
        panic!("expected WallPenetration, got {err}");
    };
    assert_eq!((*id as usize, *wall_id as usize), (intruder, wall));
    assert!((distance - 0.1 * DX).abs() < 1e-12);
    // Found on the state the run starts from, before it moved.
    assert_eq!((*step, *time), (0, 0.0));
    let msg = err.to_string();
    assert!(msg.contains("(wall penetration)"), "{msg}");
    assert!(
        msg.contains(&format!("from wall particle {wall} ")),
        "{msg}"
    );
}

#[test]
fn fluid_at_rest_in_a_tank_keeps_its_distance_from_the_walls() {
    let mut sim = Simulation::new(tank(), Physics::new(DX, RHO0, C0)).unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    // The first fluid layer starts dx from the wall's first layer.
    let closest = sim.counters().closest_wall_approach.unwrap();
    assert!(closest > 0.9 * DX && closest <= DX + 1e-12, "{closest}");
}

#[test]
fn monitors_can_be_switched_off() {
    let mut ph = Physics::new(DX, RHO0, C0);
    ph.monitors.domain = None;
    ph.monitors.wall_penetration = None;
    ph.monitors.time_step_floor = None;
    let mut sim = Simulation::new(block_and_projectile(), ph).unwrap();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    assert_eq!(sim.domain(), None);
    assert_eq!(sim.time_step_floor(), None);
}

#[test]
fn a_bad_monitor_setting_is_refused() {
    let mut ph = Physics::new(DX, RHO0, C0);
    ph.monitors.wall_penetration.as_mut().unwrap().fraction = 1.5;
    let err = Simulation::new(block(), ph).unwrap_err();
    assert!(
        err.to_string().contains("wall-penetration monitor"),
        "{err}"
    );
}
