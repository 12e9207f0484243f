//! Scalar observables of a particle set, summed sequentially in index order (deterministic).

use crate::Vec2;
use crate::particles::{Kind, Particles};

fn fluid(p: &Particles) -> impl Iterator<Item = usize> + '_ {
    (0..p.len()).filter(move |&i| p.kind[i] == Kind::Fluid)
}

/// Kinetic energy per unit depth of the fluid, sum m |u|^2 / 2 (J/m).
pub fn kinetic_energy(p: &Particles) -> f64 {
    fluid(p)
        .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
        .sum()
}

/// Total momentum per unit depth of the fluid, sum m u (kg/s).
pub fn momentum(p: &Particles) -> Vec2 {
    fluid(p).fold(Vec2::zeros(), |a, i| a + p.vel[i] * p.mass[i])
}

/// Total fluid mass per unit depth (kg/m).
pub fn fluid_mass(p: &Particles) -> f64 {
    fluid(p).map(|i| p.mass[i]).sum()
}

/// Total fluid volume per unit depth, sum m / rho (m^2).
pub fn fluid_volume(p: &Particles) -> f64 {
    fluid(p).map(|i| p.mass[i] / p.rho[i]).sum()
}

/// Largest relative density error max |rho - rho0| / rho0 over the fluid.
pub fn max_density_error(p: &Particles, rho0: f64) -> f64 {
    fluid(p)
        .map(|i| ((p.rho[i] - rho0) / rho0).abs())
        .fold(0.0, f64::max)
}

/// Largest fluid speed (m/s).
pub fn max_speed(p: &Particles) -> f64 {
    fluid(p).map(|i| p.vel[i].norm()).fold(0.0, f64::max)
}

/// Mass-weighted centroid of the fluid (m).
pub fn centroid(p: &Particles) -> Vec2 {
    let m = fluid_mass(p);
    fluid(p).fold(Vec2::zeros(), |a, i| a + p.pos[i] * p.mass[i]) / m
}

/// Second moments of the fluid's mass about its centroid per unit mass, (Ixx, Iyy, Ixy) =
/// sum m (x - xc)^2 / M, ... (m^2).
pub fn second_moments(p: &Particles) -> (f64, f64, f64) {
    let c = centroid(p);
    let m = fluid_mass(p);
    let (mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0);
    for i in fluid(p) {
        let d = p.pos[i] - c;
        xx += p.mass[i] * d.x * d.x;
        yy += p.mass[i] * d.y * d.y;
        xy += p.mass[i] * d.x * d.y;
    }
    (xx / m, yy / m, xy / m)
}

/// Particle disorder: the standard deviation of the nearest-neighbour distance over `dx`
/// among fluid particles (each fluid particle's nearest other fluid particle; 0 on a regular
/// lattice of spacing dx, about 0.1 for a lattice jittered by 0.1 dx). A particle with no
/// fluid neighbour within 3 dx (a lone splash) has no nearest neighbour of the fluid's own
/// spacing and is left out. The fluid's particles are searched with a cell list, so this
/// costs one neighbour build; the sum runs in index order (deterministic).
pub fn disorder(p: &Particles, dx: f64) -> f64 {
    let pts: Vec<Vec2> = fluid(p).map(|i| p.pos[i]).collect();
    let mut list = crate::neighbours::NeighbourList::default();
    crate::neighbours::CellList::new().build(&pts, 3.0 * dx, &mut list);
    let nearest: Vec<f64> = (0..pts.len())
        .filter_map(|i| {
            list.of(i)
                .iter()
                .filter(|&&j| j as usize != i)
                .map(|&j| (pts[i] - pts[j as usize]).norm())
                .min_by(f64::total_cmp)
        })
        .map(|d| d / dx)
        .collect();
    let n = nearest.len() as f64;
    if nearest.len() < 2 {
        return 0.0;
    }
    let mean = nearest.iter().sum::<f64>() / n;
    (nearest.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n).sqrt()
}
