//! Conservation rows (issue 16): the mass, linear momentum and angular momentum a scene
//! conserves, read from a case's time series, and the observables that fill its columns.
//!
//! - Mass: every particle keeps its mass (no term changes it), so the sum over the particles
//!   of material, taken in the order of their ids (unchanged by the solver's re-ordering),
//!   is bitwise the initial one: `mass_change` = 0 exactly.
//! - Linear momentum of a free droplet (no wall, no gravity): the pressure, viscous, XSPH and
//!   delta-SPH terms are pairwise antisymmetric; the tension force of Eqs. (25)-(26) is per
//!   particle and conserves momentum only on a mirror-symmetric sampling (droplet-drift).
//!   `momentum_travel_over_dx` is the largest |P| over the samples as the distance |P| T / M it
//!   would carry the droplet over the run of length T, in spacings (droplet-drift's measure).
//! - Angular momentum about the centroid: besides the tension force, the viscous term of
//!   Morris et al. (1997) acts along the velocity difference, not along the line joining the
//!   pair, and so is not symmetric for the angular momentum either; a mirror-symmetric state
//!   has none. `rotation_travel_over_dx` is the largest |L| over the samples as the arc
//!   |L| T / (M r_g) that a point at the radius of gyration r_g = sqrt(Ixx + Iyy) would travel
//!   over the run, in spacings.
//!
//! The rows a case computes from its own run ([`Books`], sampled at its output times; every
//! case of the paper's droplets, the hydrostatic tank, the dam break, shifting-stress):
//!
//! - `mass_change` (1): |M - M0| / M0 of the material (fluid and solid) particles
//!   ([`material_mass`]): exactly 0 (gate 0);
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
//!
//! The stress cases (`crate::cases::stress`) add the travel rows of the time-series columns
//! ([`travel_rows`]) to the rows of the case they wrap.

use meltsph::{Kind, Particles, Simulation, Vec2, observe};
use serde::{Deserialize, Serialize};

use crate::case::TimeSeries;
use crate::metrics::MetricRow;

/// Time-series column of [`material_mass`].
pub const MASS: &str = "mass_kg_per_m";
/// Time-series columns of the fluid's momentum ([`observe::momentum`]).
pub const MOMENTUM: [&str; 2] = ["momentum_x_kg_per_s", "momentum_y_kg_per_s"];
/// Time-series column of [`angular_momentum`] about the current centroid.
pub const ANGULAR_MOMENTUM: &str = "angular_momentum_kg_m_per_s";
/// Time-series columns of the second moments about the centroid ([`observe::second_moments`]).
pub const MOMENTS: [&str; 2] = ["ixx_m2", "iyy_m2"];

/// The mass per unit depth of every particle that is not a wall (kg/m), summed in the order
/// of the particle ids, so that the same masses give bitwise the same sum whatever the order
/// the solver keeps them in.
pub fn material_mass(p: &Particles) -> f64 {
    let mut by_id = vec![0.0; p.len()];
    for i in 0..p.len() {
        if p.kind[i].is_material() {
            by_id[p.id[i] as usize] = p.mass[i];
        }
    }
    by_id.iter().sum()
}

/// The angular momentum per unit depth of the fluid about `origin`,
/// sum m (x - origin) x u (kg m/s per m of depth).
pub fn angular_momentum(p: &Particles, origin: Vec2) -> f64 {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| {
            let d = p.pos[i] - origin;
            p.mass[i] * (d.x * p.vel[i].y - d.y * p.vel[i].x)
        })
        .sum()
}

/// The values of the conservation columns of a free droplet for its time series: the
/// momentum (x, y), the angular momentum about the fluid's current centroid and the mass.
pub fn droplet_columns(p: &Particles) -> [f64; 4] {
    let m = observe::momentum(p);
    [
        m.x,
        m.y,
        angular_momentum(p, observe::centroid(p)),
        material_mass(p),
    ]
}

/// The row `mass_change` of `variant`: |M(end) - M(0)| / M(0) (exact: 0).
fn mass_change(variant: &str, initial: f64, end: f64) -> MetricRow {
    MetricRow::info(variant, "mass_change", (end - initial).abs() / initial, "1")
}

/// `mass_change` of `variant` from the [`MASS`] column, for a case whose run keeps no
/// [`Books`] (stress-texturing-2x).
pub fn mass_rows(variant: &str, ts: &TimeSeries) -> Vec<MetricRow> {
    let mass = ts.series(variant, MASS);
    let (Some(first), Some(last)) = (mass.first(), mass.last()) else {
        return Vec::new();
    };
    vec![mass_change(variant, first.1, last.1)]
}

/// The travel rows of a free droplet that ran for `duration` (s) at spacing `dx` (m):
/// `momentum_travel_over_dx` and `rotation_travel_over_dx` (module doc), from the columns
/// [`MASS`], [`MOMENTUM`], [`ANGULAR_MOMENTUM`] and [`MOMENTS`] of `ts`. The wrapped case
/// gives the `mass_change` row ([`Books`]).
pub fn travel_rows(variant: &str, ts: &TimeSeries, duration: f64, dx: f64) -> Vec<MetricRow> {
    let Some(&(_, mass)) = ts.series(variant, MASS).first() else {
        return Vec::new();
    };
    let column = |c: &str| ts.series(variant, c);
    let (px, py) = (column(MOMENTUM[0]), column(MOMENTUM[1]));
    let (l, ixx, iyy) = (
        column(ANGULAR_MOMENTUM),
        column(MOMENTS[0]),
        column(MOMENTS[1]),
    );
    let momentum = px
        .iter()
        .zip(&py)
        .map(|(x, y)| x.1.hypot(y.1))
        .fold(0.0, f64::max);
    let angular = l
        .iter()
        .zip(ixx.iter().zip(&iyy))
        .map(|(l, (xx, yy))| l.1.abs() / (xx.1 + yy.1).sqrt())
        .fold(0.0, f64::max);
    vec![
        MetricRow::info(
            variant,
            "momentum_travel_over_dx",
            momentum * duration / (mass * dx),
            "1",
        ),
        MetricRow::info(
            variant,
            "rotation_travel_over_dx",
            angular * duration / (mass * dx),
            "1",
        ),
    ]
}

/// The largest value of column `column` of `variant` over its samples, as row `metric`.
pub fn peak_row(variant: &str, ts: &TimeSeries, column: &str, metric: &str) -> MetricRow {
    let peak = ts
        .series(variant, column)
        .iter()
        .map(|s| s.1)
        .fold(f64::NAN, f64::max);
    MetricRow::info(variant, metric, peak, "1")
}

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

/// The books of one run: the initial sums and the largest drifts sampled so far (a leg's
/// record holds them, for a checkpoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Books {
    mass0: f64,
    centroid0: Vec2,
    momentum0: Vec2,
    angular0: f64,
    momentum_drift: f64,
    angular_drift: f64,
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
        let mass = material_mass(sim.particles());
        let mut rows = vec![mass_change(variant, self.mass0, mass)];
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

    #[test]
    fn the_mass_is_summed_in_id_order_and_a_rotation_has_its_angular_momentum() {
        let mut p = Particles::new();
        for (k, m) in [0.1, 1e-17, 3.0, 0.7].into_iter().enumerate() {
            let x = Vec2::new(k as f64, 0.0);
            p.push(Kind::Fluid, x, Vec2::new(0.0, x.x - 1.5), 1.0, m);
        }
        p.push(Kind::Wall, Vec2::new(9.0, 9.0), Vec2::zeros(), 1.0, 5.0);
        let before = material_mass(&p);
        assert_eq!(before, ((0.1 + 1e-17) + 3.0) + 0.7);
        p.permute(&[4, 3, 1, 0, 2]);
        assert_eq!(material_mass(&p), before);
        // Rigid rotation u = omega e_z x (x - x_c) about the centroid: L = omega sum m |x - x_c|^2.
        let mut q = Particles::new();
        let c = Vec2::new(0.0, 2.0 / 3.0);
        for x in [
            Vec2::new(-1.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 2.0),
        ] {
            let d = x - c;
            q.push(Kind::Fluid, x, Vec2::new(-d.y, d.x) * 0.5, 1.0, 2.0);
        }
        let i = 2.0 * (1.0 + 4.0 / 9.0) * 2.0 + 2.0 * (16.0 / 9.0);
        assert!((angular_momentum(&q, observe::centroid(&q)) - 0.5 * i).abs() < 1e-14);
        assert!((droplet_columns(&q)[2] - 0.5 * i).abs() < 1e-14);
    }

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
