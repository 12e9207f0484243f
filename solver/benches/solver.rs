//! Criterion benches of the solver's passes and of whole steps, at several particle counts,
//! with `Throughput::Elements(n)` so the reports read as particles per second.
//!
//! Run with `cargo bench -p meltsph` (add `-- <filter>` to select, e.g. `-- step/`).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use meltsph::fluid::{FluidTerms, Rates, fluid_rates, fluid_rates_and_moments, pack};
use meltsph::geometry::{lattice_block, lattice_disc, tank_walls};
use meltsph::kernel::WendlandC2;
use meltsph::neighbours::{CellList, NeighbourList};
use meltsph::physics::{
    ArtificialViscosity, Conduction, DensityDiffusion, Property, TensileCorrection, Viscosity, Xsph,
};
use meltsph::surface::curvature::{CurvatureOptions, curvature};
use meltsph::surface::gradient::surface_gradient;
use meltsph::surface::{
    CurvatureScheme, DetectionSettings, GradientOptions, GradientScheme, SurfacePhysics,
    SurfaceState,
};
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, Vec2, with_kernel};

/// Particle counts of the benches (fluid particles, approximately).
const SIZES: [usize; 3] = [10_000, 40_000, 160_000];

/// A water column in a tank with about `n` fluid particles (the dam break at t = 0).
fn tank(n: usize) -> (Particles, Physics) {
    let a = 1.0;
    let dx = (2.0 * a * a / n as f64).sqrt();
    let (rho0, c0, g) = (1000.0, 20.0, 9.81);
    let mut p = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(a, 2.0 * a), dx) {
        let rho = rho0 + rho0 * g * (2.0 * a - x.y) / (c0 * c0);
        p.push(Kind::Fluid, x, Vec2::zeros(), rho, rho0 * dx * dx);
    }
    for x in tank_walls(Vec2::zeros(), Vec2::new(4.0 * a, 3.0 * a), dx, 3, true) {
        p.push(Kind::Wall, x, Vec2::zeros(), rho0, rho0 * dx * dx);
    }
    let mut ph = Physics::new(dx, rho0, c0);
    ph.kernel = KernelKind::WendlandC2;
    ph.gravity = Vec2::new(0.0, -g);
    ph.viscosity = Some(Viscosity::Constant { mu: 1e-3 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    (p, ph)
}

/// A circular droplet of about `n` particles with surface tension (the relaxed square droplet).
fn droplet(n: usize, scheme: CurvatureScheme) -> (Particles, Physics) {
    let r = 5.642e-3;
    let dx = (std::f64::consts::PI * r * r / n as f64).sqrt();
    let mut p = Particles::new();
    for x in lattice_disc(Vec2::zeros(), r, dx) {
        p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
    }
    let mut ph = Physics::new(dx, 1000.0, 2.0);
    ph.viscosity = Some(Viscosity::Constant { mu: 0.1 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    ph.surface = Some(SurfacePhysics::tension(0.05, scheme));
    (p, ph)
}

/// `positions` moved by a deterministic pseudo-random offset of up to `amplitude` (m) in each
/// coordinate: the disorder of a flowing state, where a lattice is perfectly regular.
fn jittered(positions: &[Vec2], amplitude: f64) -> Vec<Vec2> {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = move || {
        // SplitMix64, mapped to [-1, 1).
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    positions
        .iter()
        .map(|x| x + Vec2::new(next(), next()) * amplitude)
        .collect()
}

/// The list rebuild of the tank on its initial lattice and with the particles displaced by up
/// to dx/4 (as in a flow; a rebuild of a developed dam break costs what the jittered one does).
fn neighbour_search(c: &mut Criterion) {
    let mut g = c.benchmark_group("neighbours");
    for n in SIZES {
        let (p, ph) = tank(n);
        let radius = 2.2 * ph.h();
        let mut search = CellList::new();
        let mut list = NeighbourList::default();
        g.throughput(Throughput::Elements(p.len() as u64));
        g.bench_with_input(
            BenchmarkId::new("rebuild/lattice", p.len()),
            &p.pos,
            |b, x| b.iter(|| search.build(black_box(x), radius, &mut list)),
        );
        let moved = jittered(&p.pos, 0.25 * ph.dx);
        g.bench_with_input(
            BenchmarkId::new("rebuild/jittered", p.len()),
            &moved,
            |b, x| b.iter(|| search.build(black_box(x), radius, &mut list)),
        );
    }
    g.finish();
}

fn fluid_pass(c: &mut Criterion) {
    let mut g = c.benchmark_group("fluid");
    for n in SIZES {
        let (p, ph) = tank(n);
        let k = WendlandC2::new(ph.h());
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, 2.2 * ph.h(), &mut list);
        let terms = FluidTerms::new(&ph, meltsph::Kernel::new(ph.kernel, ph.h()).w(ph.dx));
        let mut out = vec![Rates::default(); p.len()];
        let mut points = Vec::new();
        pack(&p, &mut points);
        g.throughput(Throughput::Elements(p.len() as u64));
        g.bench_function(BenchmarkId::new("continuity+momentum", p.len()), |b| {
            b.iter(|| fluid_rates(&k, &terms, black_box(&points), &list, None, &mut out))
        });
        // The same pass on the disordered positions of a flow (see `neighbour_search`).
        let mut moved = p.clone();
        moved.pos = jittered(&p.pos, 0.25 * ph.dx);
        CellList::new().build(&moved.pos, 2.2 * ph.h(), &mut list);
        pack(&moved, &mut points);
        g.bench_function(
            BenchmarkId::new("continuity+momentum/jittered", p.len()),
            |b| b.iter(|| fluid_rates(&k, &terms, black_box(&points), &list, None, &mut out)),
        );
    }
    g.finish();
}

/// The cost of each optional term of the fluid pass, switched on one after the other on the
/// tank of 4 10^4 particles: pressure and continuity alone, then the viscous term, the
/// delta-SPH diffusion (the dam break's set), the surface moments summed in the same loop, and
/// the terms the cases leave off (Monaghan's artificial viscosity, XSPH, the tensile term).
fn fluid_terms(c: &mut Criterion) {
    let mut g = c.benchmark_group("fluid-terms");
    let (p, base) = tank(SIZES[1]);
    let k = WendlandC2::new(base.h());
    let w_dx = meltsph::Kernel::new(base.kernel, base.h()).w(base.dx);
    let mut list = NeighbourList::default();
    CellList::new().build(&p.pos, 2.2 * base.h(), &mut list);
    let mut points = Vec::new();
    pack(&p, &mut points);
    let mut out = vec![Rates::default(); p.len()];
    let mut moments = Vec::new();
    let mut ph = base.clone();
    ph.viscosity = None;
    ph.density_diffusion = None;
    let mut variants = vec![("pressure+continuity", ph.clone())];
    ph.viscosity = base.viscosity.clone();
    variants.push(("+viscosity", ph.clone()));
    ph.density_diffusion = base.density_diffusion.clone();
    variants.push(("+delta", ph.clone()));
    let dam_break = ph.clone();
    ph.artificial_viscosity = Some(ArtificialViscosity { alpha: 0.02 });
    variants.push(("+artificial-viscosity", ph.clone()));
    ph.xsph = Some(Xsph { eps: 0.5 });
    variants.push(("+xsph", ph.clone()));
    ph.tensile_correction = Some(TensileCorrection::default());
    variants.push(("+tensile", ph));
    g.throughput(Throughput::Elements(p.len() as u64));
    for (name, ph) in &variants {
        let terms = FluidTerms::new(ph, w_dx);
        g.bench_function(BenchmarkId::new(*name, p.len()), |b| {
            b.iter(|| fluid_rates(&k, &terms, black_box(&points), &list, None, &mut out))
        });
    }
    let terms = FluidTerms::new(&dam_break, w_dx);
    g.bench_function(BenchmarkId::new("+delta+moments", p.len()), |b| {
        b.iter(|| {
            fluid_rates_and_moments(
                &k,
                &terms,
                black_box(&points),
                &list,
                &mut out,
                &mut moments,
            )
        })
    });
    g.finish();
}

fn surface_passes(c: &mut Criterion) {
    let mut g = c.benchmark_group("surface");
    for n in SIZES {
        let (p, ph) = droplet(n, CurvatureScheme::Geometric);
        let kernel = meltsph::Kernel::new(ph.kernel, ph.h());
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, 2.2 * ph.h(), &mut list);
        // The curvature and gradient benches read the analysed state, also when a filter
        // leaves the analysis bench out.
        let mut state = SurfaceState::default();
        with_kernel!(kernel, |k| state.analyse(
            &k,
            &p,
            &list,
            Some(&DetectionSettings::default())
        ));
        g.throughput(Throughput::Elements(p.len() as u64));
        g.bench_function(BenchmarkId::new("moments+detection", p.len()), |b| {
            b.iter(|| {
                with_kernel!(kernel, |k| state.analyse(
                    &k,
                    &p,
                    &list,
                    Some(&DetectionSettings::default())
                ))
            })
        });
        for scheme in CurvatureScheme::ALL {
            let mut out = Vec::new();
            let opts = CurvatureOptions::default();
            g.bench_function(
                BenchmarkId::new(format!("curvature/{}", scheme.name()), p.len()),
                |b| {
                    b.iter(|| {
                        with_kernel!(kernel, |k| curvature(
                            &k,
                            scheme,
                            &opts,
                            &state.inputs(&p, &list),
                            &mut out
                        ))
                    })
                },
            );
        }
        // A Gaussian temperature over the droplet for the surface-gradient schemes.
        let temperature: Vec<f64> = p
            .pos
            .iter()
            .map(|x| 300.0 + 1000.0 * (-x.norm_squared() / (4e-3 * 4e-3)).exp())
            .collect();
        for scheme in GradientScheme::ALL {
            let mut out = Vec::new();
            let opts = GradientOptions::default();
            g.bench_function(
                BenchmarkId::new(format!("gradient/{}", scheme.name()), p.len()),
                |b| {
                    b.iter(|| {
                        with_kernel!(kernel, |k| surface_gradient(
                            &k,
                            scheme,
                            &opts,
                            &state.inputs(&p, &list),
                            &temperature,
                            &mut out
                        ))
                    })
                },
            );
        }
    }
    g.finish();
}

/// Heat conduction (Eq. 40) on the tank with a temperature varying across it: packing the
/// thermal records, and the pair loop with constant properties and with the piecewise-linear
/// conductivity and heat capacity of Ti6Al4V (Table 3 of the paper, solid range). And a whole
/// step of the tank with conduction on, against the step without (see `step/dam-break`).
fn conduction(c: &mut Criterion) {
    let mut g = c.benchmark_group("thermal");
    let ti64 = Conduction {
        conductivity: Property::piecewise(vec![
            (300.0, 1.26 + 0.016 * 300.0),
            (1268.0, 1.26 + 0.016 * 1268.0),
        ])
        .unwrap(),
        heat_capacity: Property::piecewise(vec![
            (300.0, 483.04 + 0.22 * 300.0),
            (1268.0, 483.04 + 0.22 * 1268.0),
        ])
        .unwrap(),
    };
    for n in SIZES {
        let (mut p, ph) = tank(n);
        let x: Vec<f64> = p.pos.iter().map(|x| x.x).collect();
        p.temperature = Some(x.iter().map(|x| 300.0 + 500.0 * x).collect());
        let k = WendlandC2::new(ph.h());
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, 2.2 * ph.h(), &mut list);
        let mut points = Vec::new();
        let mut fluid_points = Vec::new();
        pack(&p, &mut fluid_points);
        let mut out = Vec::new();
        g.throughput(Throughput::Elements(p.len() as u64));
        for (name, cond) in [
            ("constant", Conduction::constant(20.0, 700.0)),
            ("ti6al4v", ti64.clone()),
        ] {
            let k_of_t = Some(&cond.conductivity);
            g.bench_function(BenchmarkId::new(format!("pack/{name}"), p.len()), |b| {
                b.iter(|| meltsph::thermal::pack(black_box(&p), k_of_t, None, &mut points))
            });
            meltsph::thermal::pack(&p, k_of_t, None, &mut points);
            g.bench_function(
                BenchmarkId::new(format!("conduction/{name}"), p.len()),
                |b| {
                    b.iter(|| {
                        meltsph::thermal::conduction_rates(
                            &k,
                            black_box(&fluid_points),
                            &points,
                            &list,
                            &mut out,
                        )
                    })
                },
            );
        }
        let mut ph = ph;
        ph.conduction = Some(ti64.clone());
        let mut sim = Simulation::new(p, ph).unwrap();
        g.bench_function(
            BenchmarkId::new("step/dam-break+conduction", sim.particles().len()),
            |b| b.iter(|| sim.step().unwrap()),
        );
    }
    g.finish();
}

fn whole_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    for n in SIZES {
        let (p, ph) = tank(n);
        let mut sim = Simulation::new(p, ph).unwrap();
        g.throughput(Throughput::Elements(sim.particles().len() as u64));
        g.bench_function(BenchmarkId::new("dam-break", sim.particles().len()), |b| {
            b.iter(|| sim.step().unwrap())
        });
        let (p, ph) = droplet(n, CurvatureScheme::Geometric);
        let mut sim = Simulation::new(p, ph).unwrap();
        g.throughput(Throughput::Elements(sim.particles().len() as u64));
        g.bench_function(
            BenchmarkId::new("droplet-geometric", sim.particles().len()),
            |b| b.iter(|| sim.step().unwrap()),
        );
    }
    g.finish();
}

criterion_group!(
    benches,
    neighbour_search,
    fluid_pass,
    fluid_terms,
    surface_passes,
    conduction,
    whole_step
);
criterion_main!(benches);
