//! Heat conduction, Eq. (39)-(40) of the paper without the laser source and the losses:
//!
//! c_p,i m_i dT_i/dt = sum_j (m_i m_j / (rho_i rho_j)) (4 k_i k_j / (k_i + k_j))
//!                     ((T_i - T_j) / |r_ij|^2) r_ij . grad_i W_ij,
//!
//! the form of Cleary & Monaghan (1999, J. Comput. Phys. 148:227, ref. [39]) with the
//! harmonic mean of the conductivities, which keeps the flux continuous across a jump of k.
//! Sign: r_ij . grad_i W_ij = r dW/dr < 0, so a particle hotter than its neighbour cools. The
//! pair term is antisymmetric in i and j once multiplied by c_p,i m_i: the sum over all
//! particles of c_p m dT/dt vanishes, and the thermal energy is conserved to round-off.
//! As printed the term has no regularisation eta^2: (r_ij . grad W) / r^2 = (dW/dr) / r stays
//! finite as r -> 0 for the kernels here, so none is needed.
//!
//! Walls are adiabatic: they take no part in the sum (their conductivity is taken as 0, which
//! zeroes the harmonic mean) and keep their temperature.
//!
//! The pass gathers: each particle sums its own rate and writes it once.

use rayon::prelude::*;

use crate::Vec2;
use crate::kernel::SphKernel;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles};
use crate::physics::Conduction;

/// What the conduction pass reads of a neighbour, in one record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThermalPoint {
    /// Position (m).
    pub pos: Vec2,
    /// Temperature (K).
    pub t: f64,
    /// Conductivity k(T) (W/(m K)); 0 for walls (adiabatic).
    pub k: f64,
    /// Volume m / rho (m^2).
    pub vol: f64,
    /// 1 / (rho c_p(T)) (K m^3 / J).
    pub inv_rho_cp: f64,
}

/// Packs the temperature, the conductivity and the heat capacity at that temperature of every
/// particle into `out` (one parallel pass). Needs `particles.temperature`.
pub fn pack(particles: &Particles, conduction: &Conduction, out: &mut Vec<ThermalPoint>) {
    let temperature = particles
        .temperature
        .as_deref()
        .expect("conduction needs the temperature field (checked when the simulation is built)");
    out.resize(particles.len(), ThermalPoint::default());
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let t = temperature[i];
            let fluid = particles.kind[i] == Kind::Fluid;
            let rho = particles.rho[i];
            *o = ThermalPoint {
                pos: particles.pos[i],
                t,
                k: if fluid {
                    conduction.conductivity.at(t)
                } else {
                    0.0
                },
                vol: particles.mass[i] / rho,
                inv_rho_cp: 1.0 / (rho * conduction.heat_capacity.at(t)),
            };
        });
}

/// Eq. (40): dT/dt of every fluid particle (K/s) into `out` (0 for walls).
pub fn conduction_rates<K: SphKernel>(
    kernel: &K,
    points: &[ThermalPoint],
    neighbours: &NeighbourList,
    out: &mut Vec<f64>,
) {
    out.resize(points.len(), 0.0);
    let support2 = kernel.support() * kernel.support();
    out.par_iter_mut()
        .zip(points.par_iter())
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, (o, pi))| {
            if pi.k == 0.0 {
                *o = 0.0;
                return;
            }
            let mut sum = 0.0;
            for &j in neighbours.of(i) {
                let pj = &points[j as usize];
                let rij = pi.pos - pj.pos;
                let r2 = rij.norm_squared();
                if r2 >= support2 {
                    continue;
                }
                let k_sum = pi.k + pj.k;
                if k_sum <= 0.0 {
                    continue;
                }
                // (r_ij . grad_i W_ij) / r^2 = (dW/dr) / r.
                let f = kernel.grad_factor(r2.sqrt());
                sum += pj.vol * (4.0 * pi.k * pj.k / k_sum) * (pi.t - pj.t) * f;
            }
            *o = sum * pi.inv_rho_cp;
        });
}

/// The thermal energy sum_i m_i c_p (T_i - t_ref) (J per unit depth in 2D) of the fluid
/// particles above `t_ref`, for a constant heat capacity `cp` (measured from a reference, the
/// drift of a conserved sum is not lost in the digits of the absolute temperature); with a
/// temperature-dependent c_p the conserved quantity is the enthalpy, which this does not compute.
pub fn thermal_energy(particles: &Particles, cp: f64, t_ref: f64) -> f64 {
    let t = particles
        .temperature
        .as_deref()
        .expect("the particles carry a temperature");
    (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| particles.mass[i] * cp * (t[i] - t_ref))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::lattice_block;
    use crate::kernel::CubicSpline;
    use crate::neighbours::CellList;

    fn block(n: usize, dx: f64) -> Particles {
        let mut p = Particles::new();
        for x in lattice_block(Vec2::zeros(), Vec2::new(n as f64 * dx, n as f64 * dx), dx) {
            p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        p.enable_temperature(300.0);
        p
    }

    fn rates(p: &Particles, c: &Conduction, dx: f64) -> Vec<f64> {
        let k = CubicSpline::new(1.5 * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, k.support(), &mut list);
        let mut points = Vec::new();
        pack(p, c, &mut points);
        let mut out = Vec::new();
        conduction_rates(&k, &points, &list, &mut out);
        out
    }

    #[test]
    fn heat_flows_from_hot_to_cold_and_energy_is_conserved() {
        let dx = 1e-3;
        let mut p = block(12, dx);
        let hot = 6 * 12 + 6;
        p.temperature.as_mut().unwrap()[hot] = 400.0;
        let c = Conduction::constant(20.0, 500.0);
        let r = rates(&p, &c, dx);
        assert!(r[hot] < 0.0, "the hot particle cools: {}", r[hot]);
        let t = p.temperature.as_ref().unwrap();
        for i in 0..p.len() {
            if i != hot && (p.pos[i] - p.pos[hot]).norm() < 2.9 * dx {
                assert!(r[i] > 0.0, "neighbour {i} warms: {}", r[i]);
            }
            if t[i] == 300.0 && (p.pos[i] - p.pos[hot]).norm() > 3.1 * dx {
                assert_eq!(r[i], 0.0);
            }
        }
        // sum_i m_i c_p dT_i/dt = 0 (antisymmetric pairs), to round-off.
        let power: f64 = (0..p.len()).map(|i| p.mass[i] * 500.0 * r[i]).sum();
        let scale = p.mass[hot] * 500.0 * r[hot].abs();
        assert!(power.abs() < 1e-12 * scale, "{power} against {scale}");
    }

    #[test]
    fn a_uniform_temperature_and_an_insulator_do_not_change() {
        let dx = 1e-3;
        let p = block(8, dx);
        let r = rates(&p, &Conduction::constant(20.0, 500.0), dx);
        assert!(r.iter().all(|&v| v == 0.0));
        let mut p = block(8, dx);
        p.temperature.as_mut().unwrap()[20] = 900.0;
        let r = rates(&p, &Conduction::constant(0.0, 500.0), dx);
        assert!(r.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_linear_profile_has_no_conduction_inside() {
        // d^2T/dx^2 = 0: the interior rates vanish to round-off (the lattice is symmetric).
        let dx = 1e-3;
        let mut p = block(16, dx);
        let x: Vec<f64> = p.pos.iter().map(|x| x.x).collect();
        for (t, x) in p.temperature.as_mut().unwrap().iter_mut().zip(&x) {
            *t = 300.0 + 1e4 * x;
        }
        let r = rates(&p, &Conduction::constant(20.0, 500.0), dx);
        let alpha = 20.0 / (1000.0 * 500.0);
        for i in 0..p.len() {
            let c = p.pos[i];
            if c.x > 3.0 * dx && c.x < 13.0 * dx && c.y > 3.0 * dx && c.y < 13.0 * dx {
                // Against the scale alpha * |dT/dx| / dx of one neighbour's flux.
                assert!(r[i].abs() < 1e-9 * alpha * 1e4 / dx, "{i}: {}", r[i]);
            }
        }
    }

    #[test]
    fn a_parabolic_profile_conducts_at_the_analytic_rate() {
        // T = T0 + a x^2: dT/dt = alpha * 2a everywhere; the interior SPH rate matches to the
        // kernel's second-moment accuracy on the lattice (a few percent for the cubic spline).
        let dx = 1e-3;
        let mut p = block(20, dx);
        let x: Vec<f64> = p.pos.iter().map(|x| x.x).collect();
        let a = 1e6;
        for (t, x) in p.temperature.as_mut().unwrap().iter_mut().zip(&x) {
            *t = 300.0 + a * (x - 0.01) * (x - 0.01);
        }
        let (k, cp) = (20.0, 500.0);
        let r = rates(&p, &Conduction::constant(k, cp), dx);
        let exact = k / (1000.0 * cp) * 2.0 * a;
        for i in 0..p.len() {
            let c = p.pos[i];
            if c.x > 4.0 * dx && c.x < 16.0 * dx && c.y > 4.0 * dx && c.y < 16.0 * dx {
                assert!(
                    (r[i] / exact - 1.0).abs() < 0.05,
                    "{i}: {} against {exact}",
                    r[i]
                );
            }
        }
    }

    #[test]
    fn piecewise_properties_interpolate_and_hold_outside() {
        use crate::physics::Property;
        let k = Property::piecewise(vec![(300.0, 10.0), (1300.0, 30.0)]).unwrap();
        assert_eq!(k.at(0.0), 10.0);
        assert_eq!(k.at(800.0), 20.0);
        assert_eq!(k.at(5000.0), 30.0);
        assert_eq!(k.range(), (10.0, 30.0));
        assert!(Property::piecewise(vec![(300.0, 1.0), (300.0, 2.0)]).is_err());
        assert!(Property::piecewise(vec![]).is_err());
        assert!(Property::piecewise(vec![(f64::NAN, 1.0)]).is_err());
    }
}
