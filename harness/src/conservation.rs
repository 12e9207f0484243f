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

use meltsph::{Kind, Particles, observe};

use crate::case::TimeSeries;
use crate::metrics::MetricRow;

/// Time-series column of [`material_mass`].
pub const MASS: &str = "mass_kg_per_m";
/// Time-series columns of the fluid's momentum ([`observe::momentum`]).
pub const MOMENTUM: [&str; 2] = ["momentum_x_kg_per_s", "momentum_y_kg_per_s"];
/// Time-series column of [`angular_momentum`].
pub const ANGULAR_MOMENTUM: &str = "angular_momentum_kg_m_per_s";
/// Time-series columns of the second moments about the centroid ([`observe::second_moments`]).
pub const MOMENTS: [&str; 2] = ["ixx_m2", "iyy_m2"];

/// The mass per unit depth of every particle that is not a wall (kg/m), summed in the order
/// of the particle ids, so that the same masses give bitwise the same sum whatever the order
/// the solver keeps them in.
pub fn material_mass(p: &Particles) -> f64 {
    let mut by_id = vec![0.0; p.len()];
    for i in 0..p.len() {
        if p.kind[i] != Kind::Wall {
            by_id[p.id[i] as usize] = p.mass[i];
        }
    }
    by_id.iter().sum()
}

/// The angular momentum per unit depth of the fluid about its mass centroid,
/// sum m (x - x_c) x u (kg m/s per m of depth).
pub fn angular_momentum(p: &Particles) -> f64 {
    let c = observe::centroid(p);
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| {
            let d = p.pos[i] - c;
            p.mass[i] * (d.x * p.vel[i].y - d.y * p.vel[i].x)
        })
        .sum()
}

/// The values of the conservation columns of a free droplet for its time series: the
/// momentum (x, y), the angular momentum and the mass.
pub fn droplet_columns(p: &Particles) -> [f64; 4] {
    let m = observe::momentum(p);
    [m.x, m.y, angular_momentum(p), material_mass(p)]
}

/// `mass_change` of `variant` from the [`MASS`] column: |M(end) - M(0)| / M(0) (exact: 0).
pub fn mass_rows(variant: &str, ts: &TimeSeries) -> Vec<MetricRow> {
    let mass = ts.series(variant, MASS);
    let (Some(first), Some(last)) = (mass.first(), mass.last()) else {
        return Vec::new();
    };
    vec![MetricRow::info(
        variant,
        "mass_change",
        (last.1 - first.1).abs() / first.1,
        "1",
    )]
}

/// The rows of a free droplet that ran for `duration` (s) at spacing `dx` (m): [`mass_rows`],
/// `momentum_travel_over_dx` and `rotation_travel_over_dx` (module doc), from the columns
/// [`MASS`], [`MOMENTUM`], [`ANGULAR_MOMENTUM`] and [`MOMENTS`] of `ts`.
pub fn droplet_rows(variant: &str, ts: &TimeSeries, duration: f64, dx: f64) -> Vec<MetricRow> {
    let mut rows = mass_rows(variant, ts);
    let Some(&(_, mass)) = ts.series(variant, MASS).first() else {
        return rows;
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
    rows.push(MetricRow::info(
        variant,
        "momentum_travel_over_dx",
        momentum * duration / (mass * dx),
        "1",
    ));
    rows.push(MetricRow::info(
        variant,
        "rotation_travel_over_dx",
        angular * duration / (mass * dx),
        "1",
    ));
    rows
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

#[cfg(test)]
mod tests {
    use super::*;
    use meltsph::Vec2;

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
        for x in [
            Vec2::new(-1.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 2.0),
        ] {
            let d = x - Vec2::new(0.0, 2.0 / 3.0);
            q.push(Kind::Fluid, x, Vec2::new(-d.y, d.x) * 0.5, 1.0, 2.0);
        }
        let i = 2.0 * (1.0 + 4.0 / 9.0) * 2.0 + 2.0 * (16.0 / 9.0);
        assert!((angular_momentum(&q) - 0.5 * i).abs() < 1e-14);
    }
}
