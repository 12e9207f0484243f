//! Heat losses of the free surface, Eqs. (42)-(43):
//!
//! Q_loss = A_p [ h_c (T_s - T_0) + eps sigma_B (T_s^4 - T_0^4) + L_v m_dot ],
//! m_dot = (1 - beta_r) sqrt(m_a / (2 pi k_B T_s)) P_sat(T_s)   (Hertz-Knudsen, Eq. 43),
//!
//! with P_sat of Eq. (37) ([`Recoil::saturation_pressure`]: the same vapour model as the recoil
//! pressure, its beta_r the retro-diffusion coefficient) and m_a = M / N_A the atomic mass.
//!
//! - Only surface particles lose heat: the particles of material (fluid or solid) that the
//!   detection of Eq. (20) and the scan region classes as `Surface`.
//! - A_p is the top area of a particle, V_0 / dx per unit depth (the paper's approximation),
//!   with V_0 = m / rho_0 (rho_0 the scene's reference density): dx for a particle of a
//!   lattice of spacing dx (the 2D convention of [`crate::thermal`]).
//! - Evaporation takes the particle's energy, not its mass: the particles keep their mass, so
//!   mass is conserved exactly; the mass that would have left is booked by the energy audit
//!   ([`crate::thermal::EnergyAudit::evaporated_mass`]), so that a user sees how much it is.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::particles::Particles;
use crate::surface::{Recoil, SurfaceClass};

/// The Stefan-Boltzmann constant sigma_B (W/(m^2 K^4)), CODATA 2018 (exact in the 2019 SI).
pub const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8;

/// The Boltzmann constant k_B (J/K), exact in the 2019 SI.
pub const BOLTZMANN: f64 = 1.380_649e-23;

/// The Avogadro constant N_A (1/mol), exact in the 2019 SI.
pub const AVOGADRO: f64 = 6.022_140_76e23;

/// The surface losses of Eq. (42).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Losses {
    /// Ambient temperature T_0 (K; 300 K in the paper).
    pub ambient_temperature: f64,
    /// Convection coefficient h_c (W/(m^2 K)).
    pub convection_coefficient: f64,
    /// Emissivity epsilon.
    pub emissivity: f64,
    /// Evaporation (Eq. 43), when on: the vapour model with L_v, M, T_b and beta_r.
    pub evaporation: Option<Recoil>,
}

/// The loss powers of one particle (W/m per unit depth).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossPower {
    /// Convection.
    pub convection: f64,
    /// Radiation.
    pub radiation: f64,
    /// Evaporation, L_v m_dot A_p.
    pub evaporation: f64,
    /// Evaporated mass flow m_dot A_p (kg/(m s)).
    pub mass_rate: f64,
}

impl LossPower {
    /// The total heat loss (W/m).
    #[inline]
    pub fn total(&self) -> f64 {
        self.convection + self.radiation + self.evaporation
    }
}

impl Recoil {
    /// Eq. (43): the evaporated mass flux (1 - beta_r) sqrt(m_a / (2 pi k_B T)) P_sat(T)
    /// (kg/(m^2 s)); zero for T <= 0.
    pub fn evaporation_flux(&self, t: f64) -> f64 {
        if !(t > 0.0) {
            return 0.0;
        }
        let atomic_mass = self.molar_mass / AVOGADRO;
        (1.0 - self.retro_diffusion)
            * (atomic_mass / (2.0 * std::f64::consts::PI * BOLTZMANN * t)).sqrt()
            * self.saturation_pressure(t)
    }
}

impl Losses {
    /// The losses of a surface particle at temperature `t` (K) with top area `area` (m per
    /// unit depth).
    #[inline]
    pub fn power(&self, t: f64, area: f64) -> LossPower {
        let t0 = self.ambient_temperature;
        let (mass_rate, evaporation) = match &self.evaporation {
            Some(v) => {
                let m = v.evaporation_flux(t) * area;
                (m, v.latent_heat * m)
            }
            None => (0.0, 0.0),
        };
        LossPower {
            convection: area * self.convection_coefficient * (t - t0),
            radiation: area * self.emissivity * STEFAN_BOLTZMANN * (t.powi(4) - t0.powi(4)),
            evaporation,
            mass_rate,
        }
    }

    /// The loss of every surface particle of material into `out` (zero elsewhere), and
    /// -loss / m added to `rate` (dh/dt, W/kg). A_p = m / (rho0 dx).
    pub fn apply(
        &self,
        p: &Particles,
        class: &[SurfaceClass],
        rho0: f64,
        dx: f64,
        out: &mut Vec<LossPower>,
        rate: &mut [f64],
    ) {
        let temperature = p
            .temperature
            .as_deref()
            .expect("losses need the temperature field");
        out.resize(p.len(), LossPower::default());
        out.par_iter_mut()
            .zip(rate.par_iter_mut())
            .enumerate()
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .for_each(|(i, (o, r))| {
                *o = if p.kind[i].is_material() && class[i] == SurfaceClass::Surface {
                    let loss = self.power(temperature[i], p.mass[i] / (rho0 * dx));
                    *r -= loss.total() / p.mass[i];
                    loss
                } else {
                    LossPower::default()
                };
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ti64() -> Losses {
        Losses {
            ambient_temperature: 300.0,
            convection_coefficient: 20.0,
            emissivity: 0.45,
            evaporation: Some(Recoil::new(9.83e6, 0.04788, 3533.0)),
        }
    }

    #[test]
    fn each_loss_is_its_formula() {
        let l = ti64();
        let area = 1e-6;
        let p = l.power(2500.0, area);
        assert!((p.convection - 1e-6 * 20.0 * 2200.0).abs() < 1e-18);
        let rad = 1e-6 * 0.45 * 5.670374419e-8 * (2500.0f64.powi(4) - 300.0f64.powi(4));
        assert!((p.radiation / rad - 1.0).abs() < 1e-14);
        // At ambient temperature nothing is lost but the (tiny) evaporation.
        let p0 = l.power(300.0, area);
        assert_eq!((p0.convection, p0.radiation), (0.0, 0.0));
        // Hertz-Knudsen at the boiling point: P_sat = 1 atm; m_a = M / N_A.
        let v = l.evaporation.as_ref().unwrap();
        let m_a = 0.04788 / 6.02214076e23;
        let flux =
            0.83 * (m_a / (2.0 * std::f64::consts::PI * 1.380649e-23 * 3533.0)).sqrt() * 101325.0;
        assert!((v.evaporation_flux(3533.0) / flux - 1.0).abs() < 1e-12);
        let pb = l.power(3533.0, area);
        assert!((pb.evaporation / (9.83e6 * flux * area) - 1.0).abs() < 1e-12);
        assert!((pb.mass_rate / (flux * area) - 1.0).abs() < 1e-12);
        // A cold surface gains heat from the ambient (negative loss).
        assert!(l.power(250.0, area).total() < 0.0);
    }
}
