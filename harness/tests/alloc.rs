//! The step allocates nothing (issue 14): every buffer is sized when the simulation is built
//! or on its first steps, so that the steps of a long run, neighbour rebuilds and re-orderings
//! included, never call the allocator. dhat's heap profiler, the global allocator of this
//! binary, counts the blocks allocated on this thread and on the pool's workers while the
//! steps run (a re-allocation counts as a new block). Before the cell grid kept headroom, the
//! texturing scene allocated 2 blocks in 600 steps (its bounding box grew as the melt rose).
//!
//! One test function, so that no other test of this binary allocates while it counts.

use meltsph::Simulation;

// dhat's heap profiler counts every block allocated, on every thread (the pool's workers too).
#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

/// A scene builder of `harness bench`: the scene with about `n` particles of material.
type Builder = fn(usize) -> (meltsph::Particles, meltsph::Physics);

/// Allocations made by `steps` steps of `sim` after `warmup` steps (which size the buffers),
/// and the neighbour rebuilds among the counted steps.
fn allocations_of(sim: &mut Simulation, warmup: usize, steps: usize) -> (u64, u64) {
    for _ in 0..warmup {
        sim.step().expect("the scene is stable");
    }
    let rebuilds = sim.counters().rebuilds;
    let before = dhat::HeapStats::get().total_blocks;
    for _ in 0..steps {
        sim.step().expect("the scene is stable");
    }
    let blocks = dhat::HeapStats::get().total_blocks - before;
    (blocks, sim.counters().rebuilds - rebuilds)
}

#[test]
fn the_step_allocates_nothing() {
    let _profiler = dhat::Profiler::builder().testing().build();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool");
    // The scenes of `harness bench`: the fluid core, heat with a moving beam, the surface
    // pipeline, and the texturing step with every term of a melt pool. Each must rebuild its
    // neighbour lists among the counted steps, where a growing buffer would show.
    let scenes: [(&str, Builder, usize); 4] = [
        ("dam-break", harness::bench::dam_break_scene, 400),
        (
            "dam-break-heated",
            harness::bench::dam_break_heated_scene,
            400,
        ),
        (
            "square-droplet-geometric",
            harness::bench::square_droplet_scene,
            60,
        ),
        ("texturing", harness::bench::texturing_scene, 600),
    ];
    for (name, build, steps) in scenes {
        let (particles, physics) = build(3000);
        let mut sim = Simulation::new(particles, physics).expect("a valid scene");
        let (allocations, rebuilds) = pool.install(|| allocations_of(&mut sim, 20, steps));
        assert!(
            rebuilds > 0,
            "{name}: no neighbour rebuild among the {steps} counted steps"
        );
        assert_eq!(
            allocations, 0,
            "{name}: {allocations} allocations in {steps} steps ({rebuilds} rebuilds)"
        );
    }
}
