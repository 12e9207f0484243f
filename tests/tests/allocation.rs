//! The step loop allocates nothing once its buffers have grown: after a warm-up, steps of the
//! dam break (walls, the fluid core), of the square droplet (the surface pipeline with the
//! geometric curvature) and of a heated droplet (geometric-fit curvature with the band delta,
//! the Marangoni force of the interpolation gradient, heat conduction) make no heap allocation, neighbour-list
//! rebuilds and a re-ordering of the particles by cell included; so do the texturing step's
//! (every term of a melt pool), over 30 steps with a skin that forces rebuilds and over 600
//! steps as the case runs them, long enough for the melt to grow the grid's bounding box.
//!
//! `allocation_counter::measure` counts the allocations of the calling thread; the steps run
//! inside a one-thread pool so that every task of the parallel loops runs on that thread (the
//! code paths are the same with more threads).

use harness::bench::{dam_break_scene, square_droplet_scene, texturing_scene};
use meltsph::physics::Conduction;
use meltsph::surface::{CurvatureScheme, GradientScheme, Marangoni, SigmaModel, SurfacePhysics};
use meltsph::{Particles, Physics, Simulation};

fn steps_allocate_nothing(name: &str, scene: (Particles, Physics), warmup: usize, steps: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        let (p, mut ph) = scene;
        // Re-order at every rebuild, so that the measured steps re-order too.
        ph.neighbours.reorder_every = 1;
        let mut sim = Simulation::new(p, ph).unwrap();
        for _ in 0..warmup {
            sim.step().unwrap();
        }
        let before = sim.counters().clone();
        let info = allocation_counter::measure(|| {
            for _ in 0..steps {
                sim.step().unwrap();
            }
        });
        let after = sim.counters().clone();
        assert!(
            after.rebuilds > before.rebuilds && after.reorders > before.reorders,
            "{name}: the measured steps should rebuild and re-order ({before:?} -> {after:?})"
        );
        assert_eq!(
            info.count_total, 0,
            "{name}: {} allocations ({} bytes) in {steps} steps",
            info.count_total, info.bytes_total
        );
    });
}

#[test]
fn square_droplet_steps_allocate_nothing() {
    steps_allocate_nothing("square droplet", square_droplet_scene(2_500), 30, 30);
}

#[test]
fn dam_break_steps_allocate_nothing() {
    steps_allocate_nothing("dam break", dam_break_scene(2_000), 200, 100);
}

#[test]
fn heated_droplet_steps_allocate_nothing() {
    let (mut p, mut ph) = square_droplet_scene(2_500);
    let temperature: Vec<f64> = p.pos.iter().map(|x| 300.0 + 2e4 * x.x).collect();
    p.temperature = Some(temperature);
    let mut surface = SurfacePhysics::tension(0.05, CurvatureScheme::GeometricFit);
    surface.sigma = SigmaModel {
        sigma: 0.05,
        dsigma_dt: -1e-4,
        t_ref: 300.0,
    };
    surface.marangoni = Some(Marangoni::new(GradientScheme::Interpolation));
    ph.surface = Some(surface);
    ph.conduction = Some(Conduction::constant(0.6, 4200.0));
    steps_allocate_nothing("heated droplet", (p, ph), 30, 30);
}

#[test]
fn texturing_steps_allocate_nothing() {
    // Every term of a melt-pool step: conduction, laser, losses, surface tension, Marangoni,
    // recoil, shifting and the phase change (a pool already formed).
    // The pool starts at rest and moves by 1e-10 m in the first steps: a skin of 1e-6 of the
    // support makes the measured steps rebuild and re-order as a developed melt flow does.
    let (p, mut ph) = texturing_scene(3_000);
    ph.neighbours.skin = 1e-6;
    steps_allocate_nothing("texturing", (p, ph), 30, 30);
}

#[test]
fn a_long_texturing_run_allocates_nothing() {
    // 600 steps with the case's skin (dozens of rebuilds): the melt rises, the bounding box of the
    // particles grows and the cell grid takes more cells. Before the grid kept headroom, this
    // allocated 2 blocks at the 349th step (the grid's cell starts and cursors).
    steps_allocate_nothing("texturing, 600 steps", texturing_scene(3_000), 20, 600);
}
