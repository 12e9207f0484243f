//! Criterion benches of whole steps of the harness's application scenes (the solver's own
//! benches, `cargo bench -p meltsph`, cover its passes and the fluid scenes), with
//! `Throughput::Elements(n)` so the reports read as particle-steps per second.
//!
//! Run with `cargo bench -p harness` (add `-- <filter>` to select, e.g. `-- texturing`).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use harness::bench::texturing_scene;
use meltsph::Simulation;

/// Particle counts of the benches (approximately).
const SIZES: [usize; 3] = [10_000, 40_000, 100_000];

/// One step of the texturing pulse with a melt pool formed: conduction, laser, losses, surface
/// tension, Marangoni force, recoil, shifting and the phase change.
fn texturing_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    for n in SIZES {
        let (p, ph) = texturing_scene(n);
        let mut sim = Simulation::new(p, ph).expect("the texturing scene builds");
        g.throughput(Throughput::Elements(sim.particles().len() as u64));
        g.bench_function(BenchmarkId::new("texturing", sim.particles().len()), |b| {
            b.iter(|| sim.step().expect("a texturing step"))
        });
    }
    g.finish();
}

criterion_group!(benches, texturing_step);
criterion_main!(benches);
