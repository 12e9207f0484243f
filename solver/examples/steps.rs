//! Runs a fixed number of steps of a dam break or a droplet with surface tension, for profiling
//! (`valgrind --tool=callgrind`, `perf record`):
//!
//! ```sh
//! cargo run --release -p meltsph --example steps -- dam-break 20000 50
//! cargo run --release -p meltsph --example steps -- droplet 20000 50
//! cargo run --release -p meltsph --example steps -- dam-break 20000 50 0.1 monitors-off
//! cargo run --release -p meltsph --example steps -- dam-break 100000 200 0.1 monitors-off 1500 10
//! ```
//!
//! The optional fourth argument is the neighbour skin; a fifth, `monitors-off`, switches the
//! domain, time-step and wall-penetration monitors off (to price them; any other word keeps
//! them). At 10^5 particles the wall-penetration monitor stops the dam break at step 860: the
//! column's corner particle is pushed into the left wall (this scene's c0 = 20 m/s is 3 times its
//! surge speed sqrt(2 g 2a) = 6.3 m/s, against 8 times in the harness's `dam-break`). A sixth
//! argument is a number of untimed steps first (a developed flow, which rebuilds its lists every
//! few steps and whose particles are no longer on a lattice, against the first steps from rest),
//! and a seventh the re-ordering period in rebuilds (`NeighbourSettings::reorder_every`). The
//! phase times are those of the timed steps.

use meltsph::geometry::{lattice_block, lattice_disc, tank_walls};
use meltsph::physics::{DensityDiffusion, Viscosity};
use meltsph::surface::{CurvatureScheme, SurfacePhysics};
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, Vec2};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = args.get(1).map_or("dam-break", |s| s.as_str());
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(50);
    let (p, ph) = match scene {
        "droplet" => {
            let r = 5.642e-3;
            let dx = (std::f64::consts::PI * r * r / n as f64).sqrt();
            let mut p = Particles::new();
            for x in lattice_disc(Vec2::zeros(), r, dx) {
                p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
            }
            let mut ph = Physics::new(dx, 1000.0, 2.0);
            ph.viscosity = Some(Viscosity::Constant { mu: 0.1 });
            ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
            ph.surface = Some(SurfacePhysics::tension(0.05, CurvatureScheme::Geometric));
            (p, ph)
        }
        _ => {
            let a = 1.0;
            let dx = (2.0 * a * a / n as f64).sqrt();
            let mut p = Particles::new();
            for x in lattice_block(Vec2::zeros(), Vec2::new(a, 2.0 * a), dx) {
                let rho = 1000.0 + 1000.0 * 9.81 * (2.0 * a - x.y) / 400.0;
                p.push(Kind::Fluid, x, Vec2::zeros(), rho, 1000.0 * dx * dx);
            }
            for x in tank_walls(Vec2::zeros(), Vec2::new(4.0 * a, 3.0 * a), dx, 3, true) {
                p.push(Kind::Wall, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
            }
            let mut ph = Physics::new(dx, 1000.0, 20.0);
            ph.kernel = KernelKind::WendlandC2;
            ph.gravity = Vec2::new(0.0, -9.81);
            ph.viscosity = Some(Viscosity::Constant { mu: 1e-3 });
            ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
            (p, ph)
        }
    };
    let mut ph = ph;
    if let Some(s) = args.get(4).and_then(|s| s.parse().ok()) {
        ph.neighbours.skin = s;
    }
    if args.get(5).is_some_and(|s| s == "monitors-off") {
        ph.monitors = meltsph::physics::Monitors {
            domain: None,
            time_step_floor: None,
            wall_penetration: None,
        };
    }
    if let Some(r) = args.get(7).and_then(|s| s.parse().ok()) {
        ph.neighbours.reorder_every = r;
    }
    let warmup: usize = args.get(6).and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut sim = Simulation::new(p, ph).expect("valid scene");
    for _ in 0..warmup {
        sim.step().expect("stable");
    }
    let rebuilds = sim.counters().rebuilds;
    let before = sim.phase_times().entries();
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        sim.step().expect("stable");
    }
    let secs = t0.elapsed().as_secs_f64();
    let n = sim.particles().len();
    println!(
        "{scene}: {n} particles, {steps} steps, {secs:.3} s, {:.3e} particle-steps/s, {} rebuilds",
        (n * steps) as f64 / secs,
        sim.counters().rebuilds - rebuilds
    );
    println!("  after {warmup} untimed steps (t = {:.4} s)", sim.time());
    for ((phase, seconds), (_, earlier)) in sim.phase_times().entries().into_iter().zip(before) {
        println!("  {phase:<10} {:8.3} s", seconds - earlier);
    }
}
