//! The conservation books of a run (mass, volume, linear and angular momentum) and the
//! readings of the run-time monitors ([`meltsph::physics::Monitors`]), as metric rows.
//!
//! - `mass_change` (1): |M - M0| / M0 of the material (fluid and solid) particles, summed
//!   in id order so that a re-ordering of the arrays does not change the sum's round-off:
//!   the particles carry fixed masses, so it is exactly 0 (gate 0);
//! - the volume sum m / rho is [`crate::shifted::volume_rows`]' `volume_change_from_start`
//!   (informative: the weakly-compressible density changes, a Laplace pressure p compresses
//!   a droplet by p / (rho0 c0^2), delta-SPH diffuses density);
//! - `linear_momentum_drift` (1): the largest |P(t) - P(0)| over the samples, P = sum m u
//!   over the fluid, against the case's momentum scale M U (its README states U);
//! - `angular_momentum_drift` (1): the largest |L(t) - L(0)|, L = sum m (x - c0) x u about
//!   the fluid's initial centroid c0, against M U R;
//! - `max_outside_domain` (1): the most fluid particles outside the domain box at any step
//!   end (0 when the domain monitor stops the run or is off);
//! - `closest_wall_approach_over_dx` (1): the smallest fluid-wall distance the
//!   wall-penetration monitor saw over dx, when a fluid particle came within a wall
//!   particle's support.

use meltsph::{Particles, Simulation, Vec2, observe};

use crate::metrics::MetricRow;

/// The momentum and angular momentum scales of a case: M U (kg/s per m of depth) and M U R
/// (kg m/s per m), the case's README saying what U and R are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales {
    /// The fluid's mass M (kg/m).
    pub mass: f64,
    /// The velocity scale U (m/s).
    pub speed: f64,
    /// The length scale R (m).
    pub length: f64,
}

/// The books of one run: the initial sums and the largest drifts sampled so far.
#[derive(Clone, Debug, PartialEq)]
pub struct Books {
    mass0: f64,
    centroid0: Vec2,
    momentum0: Vec2,
    angular0: f64,
    momentum_drift: f64,
    angular_drift: f64,
}

/// The total mass of the material (fluid and solid) particles (kg/m), summed in id order.
pub fn material_mass(p: &Particles) -> f64 {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i].is_material()).collect();
    order.sort_unstable_by_key(|&i| p.id[i]);
    order.iter().map(|&i| p.mass[i]).sum()
}

/// The fluid's angular momentum about `origin`, sum m (x - origin) x u (kg m/s per m).
pub fn angular_momentum(p: &Particles, origin: Vec2) -> f64 {
    (0..p.len())
        .filter(|&i| p.kind[i] == meltsph::Kind::Fluid)
        .map(|i| {
            let r = p.pos[i] - origin;
            p.mass[i] * (r.x * p.vel[i].y - r.y * p.vel[i].x)
        })
        .sum()
}

impl Books {
    /// The books opened at the initial state.
    pub fn open(p: &Particles) -> Self {
        let centroid0 = observe::centroid(p);
        Self {
            mass0: material_mass(p),
            centroid0,
            momentum0: observe::momentum(p),
            angular0: angular_momentum(p, centroid0),
            momentum_drift: 0.0,
            angular_drift: 0.0,
        }
    }

    /// Samples the momenta (call at every output time).
    pub fn sample(&mut self, p: &Particles) {
        let dp = (observe::momentum(p) - self.momentum0).norm();
        let dl = (angular_momentum(p, self.centroid0) - self.angular0).abs();
        self.momentum_drift = self.momentum_drift.max(dp);
        self.angular_drift = self.angular_drift.max(dl);
    }

    /// The mass row at the end state of `sim`, and the monitors' readings.
    pub fn mass_rows(&self, variant: &str, sim: &Simulation) -> Vec<MetricRow> {
        let p = sim.particles();
        let mass = material_mass(p);
        let mut rows = vec![MetricRow::info(
            variant,
            "mass_change",
            (mass - self.mass0).abs() / self.mass0,
            "1",
        )];
        rows.extend(monitor_rows(variant, sim));
        rows
    }

    /// [`Books::mass_rows`] and the momentum rows against `scales` (the end state is sampled
    /// too).
    pub fn rows(&mut self, variant: &str, sim: &Simulation, scales: Scales) -> Vec<MetricRow> {
        self.sample(sim.particles());
        let mut rows = self.mass_rows(variant, sim);
        let mu = scales.mass * scales.speed;
        rows.push(MetricRow::info(
            variant,
            "linear_momentum_drift",
            self.momentum_drift / mu,
            "1",
        ));
        rows.push(MetricRow::info(
            variant,
            "angular_momentum_drift",
            self.angular_drift / (mu * scales.length),
            "1",
        ));
        rows
    }
}

/// The monitors' readings of a run: `max_outside_domain`, and
/// `closest_wall_approach_over_dx` when a fluid particle came within a wall's support.
pub fn monitor_rows(variant: &str, sim: &Simulation) -> Vec<MetricRow> {
    let c = sim.counters();
    let mut rows = vec![MetricRow::info(
        variant,
        "max_outside_domain",
        c.max_outside_domain as f64,
        "1",
    )];
    if let Some(d) = c.closest_wall_approach {
        rows.push(MetricRow::info(
            variant,
            "closest_wall_approach_over_dx",
            d / sim.physics().dx,
            "1",
        ));
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltsph::Kind;

    #[test]
    fn the_books_see_a_change_of_mass_and_of_momentum() {
        let mut p = Particles::new();
        for k in 0..4 {
            let x = Vec2::new(k as f64, 0.0);
            p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1.0);
        }
        let mut books = Books::open(&p);
        assert_eq!(material_mass(&p), 4.0);
        // Equal and opposite velocities about the centroid: no momentum, an angular momentum.
        p.vel[0] = Vec2::new(0.0, 1.0);
        p.vel[3] = Vec2::new(0.0, -1.0);
        books.sample(&p);
        assert_eq!(books.momentum_drift, 0.0);
        // L = 1 * (-1.5) * 1 + 1 * 1.5 * (-1) = -3.
        assert_eq!(books.angular_drift, 3.0);
        p.vel[1] = Vec2::new(2.0, 0.0);
        books.sample(&p);
        assert_eq!(books.momentum_drift, 2.0);
        p.mass[2] = 2.0;
        assert_eq!(material_mass(&p), 5.0);
    }
}
