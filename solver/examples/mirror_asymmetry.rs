//! Follows the mirror asymmetry of a head-on droplet collision step by step, to find where and
//! when a mirror-symmetric scene stops being symmetric (stress-collision-fast README):
//!
//! ```sh
//! cargo run --release -p meltsph --example mirror_asymmetry -- 5 geometric 0.01
//! cargo run --release -p meltsph --example mirror_asymmetry -- 5 geometric 0.003 1640 1650
//! ```
//!
//! The scene is stress-collision-fast's at quick's spacing (two lattice discs of radius 10 mm at
//! dx = 1 mm, Eq. (60) at U0 m/s, rho0 = 1, mu = 0.005, sigma = 0.1, c0 = 250 m/s, delta-SPH 0.1,
//! XSPH 0.5), stepped without output. Arguments: U0 (m/s), the curvature scheme, the end time (s),
//! and a window of steps FROM TO printed every step (else every 0.25 ms), with the axis particles
//! (|y| < 0.01 dx) of the window: class, force normal, curvature and Eq. (8) normal. The asymmetry
//! is max |x_i - x_m(i)| + |y_i + y_m(i)| over the mirror images m(i) about y = 0 (and the same
//! about x = 0), in spacings, with where it is largest and the net momentum over M U0.

use meltsph::physics::{DensityDiffusion, Viscosity, Xsph};
use meltsph::surface::{CurvatureScheme, SurfacePhysics};
use meltsph::{Kind, Particles, Physics, Simulation, Vec2};

/// For each particle, the particle at its position mirrored by `mirror` (exact on the lattice).
fn images(p: &Particles, mirror: impl Fn(Vec2) -> Vec2) -> Vec<usize> {
    (0..p.len())
        .map(|i| {
            let target = mirror(p.pos[i]);
            let j = (0..p.len())
                .find(|&j| p.pos[j] == target)
                .expect("the scene is exactly mirror-symmetric");
            p.id[j] as usize
        })
        .collect()
}

/// The largest asymmetry over the pairs (id, image[id]) under `residual`, and the id.
fn largest(p: &Particles, image: &[usize], residual: impl Fn(Vec2, Vec2) -> f64) -> (f64, usize) {
    let idx = p.index_of_id();
    (0..p.len())
        .map(|id| (residual(p.pos[idx[id]], p.pos[idx[image[id]]]), id))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a })
}

/// A vector as "(x, y)" in exponent notation.
fn e(v: Vec2) -> String {
    format!("({:.3e}, {:.3e})", v.x, v.y)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |k: usize, default: f64| args.get(k).and_then(|s| s.parse().ok()).unwrap_or(default);
    let u0 = arg(1, 5.0);
    let scheme = args
        .get(2)
        .and_then(|s| CurvatureScheme::from_name(s))
        .unwrap_or(CurvatureScheme::Geometric);
    let end = arg(3, 0.01);
    let window = (arg(4, 0.0) as u64, arg(5, 0.0) as u64);
    let (dx, r0) = (1e-3, 0.01);
    let mut p = Particles::new();
    for side in [-1.0, 1.0] {
        let c = Vec2::new(side * (r0 + 0.5 * dx), 0.0);
        for x in meltsph::geometry::lattice_disc(c, r0, dx) {
            p.push(Kind::Fluid, x, Vec2::new(-u0 * x.x / r0, 0.0), 1.0, dx * dx);
        }
    }
    let about_y = images(&p, |x| Vec2::new(x.x, -x.y));
    let about_x = images(&p, |x| Vec2::new(-x.x, x.y));
    let mass: f64 = p.mass.iter().sum();
    let mut ph = Physics::new(dx, 1.0, 250.0);
    ph.viscosity = Some(Viscosity::Constant { mu: 0.005 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    ph.xsph = Some(Xsph { eps: 0.5 });
    ph.surface = Some(SurfacePhysics::tension(0.1, scheme));
    ph.density_error_limit = Some(0.1);
    let mut sim = Simulation::new(p, ph).expect("a valid scene");
    let mut next = 0.0;
    loop {
        let step = sim.counters().steps;
        let in_window = (window.0..window.1).contains(&step);
        if sim.time() >= next || in_window {
            let p = sim.particles();
            let idx = p.index_of_id();
            let (ay, iy) = largest(p, &about_y, |a, b| (a.x - b.x).abs() + (a.y + b.y).abs());
            let (ax, ix) = largest(p, &about_x, |a, b| (a.x + b.x).abs() + (a.y - b.y).abs());
            let momentum: Vec2 = (0..p.len()).map(|i| p.vel[i] * p.mass[i]).sum();
            let at = |id: usize| p.pos[idx[id]] / dx;
            println!(
                "t {:.3} ms step {step}: about y = 0 {:.2e} dx at ({:.2}, {:.2}), about x = 0 {:.2e} dx at ({:.2}, {:.2}), P / (M U0) {}",
                sim.time() * 1e3,
                ay / dx,
                at(iy).x,
                at(iy).y,
                ax / dx,
                at(ix).x,
                at(ix).y,
                e(momentum / (mass * u0))
            );
            if in_window && let Some(s) = sim.surface() {
                for i in (0..p.len()).filter(|&i| p.pos[i].y.abs() < 0.01 * dx) {
                    let c = s.curvature[i];
                    println!(
                        "    axis id {} at ({:.4}, {:.2e}) dx: {:?}, normal {}, kappa {:.3} 1/m, Eq. (8) normal {}",
                        p.id[i],
                        p.pos[i].x / dx,
                        p.pos[i].y / dx,
                        s.class[i],
                        e(c.normal),
                        c.kappa,
                        e(s.normal[i])
                    );
                }
            }
            if !in_window {
                next += 2.5e-4;
            }
        }
        if sim.time() >= end {
            break;
        }
        if let Err(e) = sim.step() {
            println!("stopped: {e}");
            break;
        }
    }
}
