//! Eqs. (35)-(38): the recoil pressure of evaporation as a surface force,
//!
//! F_r = P_r delta_f n_r,   P_r = (1 + beta_r)/2 P_sat,
//! P_sat = P_atm exp[ L_v M (T - T_b) / (R T T_b) ]   (Clausius-Clapeyron, Eq. 37),
//!
//! with beta_r = 0.17 the retro-diffusion coefficient (Eq. 36), P_atm = 1 atm, L_v the latent
//! heat of vaporisation, M the molar mass, T_b the boiling temperature and R the gas constant.
//! delta_f is the surface delta function of Eq. (25); the force per unit volume is added to
//! the momentum equation as F_r / rho_i.
//!
//! n_r points into the material (Eq. 38): n_i^* of the curvature scheme oriented along the
//! Eq. (8) normal n_i (which points into the liquid) where the scheme gives a non-zero
//! curvature, n_i otherwise. The curvature scheme's result is available only when surface
//! tension is on; without it n_r is n_i. Like the paper, the pressure is applied as written at
//! every temperature (at T = T_b it is 0.585 atm; it falls off quickly below T_b), on every
//! fluid particle where delta_f and a normal exist.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::curvature::Curvature;
use super::moments::Moments;
use crate::Vec2;
use crate::particles::{Kind, Particles};

/// The molar gas constant R (J/(mol K)), exact in the 2019 SI.
pub const GAS_CONSTANT: f64 = 8.314_462_618;

/// One standard atmosphere (Pa).
pub const ATMOSPHERE: f64 = 101_325.0;

/// The recoil pressure model of Eqs. (35)-(37).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recoil {
    /// Latent heat of vaporisation L_v (J/kg).
    pub latent_heat: f64,
    /// Molar mass M (kg/mol).
    pub molar_mass: f64,
    /// Boiling temperature T_b at the ambient pressure (K).
    pub boiling_temperature: f64,
    /// Ambient pressure P_atm (Pa; 1 atm).
    pub ambient_pressure: f64,
    /// Retro-diffusion coefficient beta_r (0.17).
    pub retro_diffusion: f64,
}

impl Recoil {
    /// The model with P_atm = 1 atm and beta_r = 0.17 (Eq. 36).
    pub fn new(latent_heat: f64, molar_mass: f64, boiling_temperature: f64) -> Self {
        Self {
            latent_heat,
            molar_mass,
            boiling_temperature,
            ambient_pressure: ATMOSPHERE,
            retro_diffusion: 0.17,
        }
    }

    /// Eq. (37): the saturated vapour pressure at temperature `t` (K), in Pa; zero for t <= 0.
    #[inline]
    pub fn saturation_pressure(&self, t: f64) -> f64 {
        if !(t > 0.0) {
            return 0.0;
        }
        let tb = self.boiling_temperature;
        self.ambient_pressure
            * (self.latent_heat * self.molar_mass * (t - tb) / (GAS_CONSTANT * t * tb)).exp()
    }

    /// Eq. (36): the recoil pressure (1 + beta_r)/2 P_sat at temperature `t` (K), in Pa.
    #[inline]
    pub fn pressure(&self, t: f64) -> f64 {
        0.5 * (1.0 + self.retro_diffusion) * self.saturation_pressure(t)
    }
}

/// Eq. (38): the unit normal into the material. `curvature` is the curvature scheme's result
/// at the particle (None when surface tension is off), `n_i` the Eq. (8) normal.
#[inline]
pub fn recoil_normal(curvature: Option<&Curvature>, n_i: Vec2) -> Vec2 {
    match curvature {
        Some(c) if c.kappa != 0.0 && c.normal != Vec2::zeros() => {
            if n_i.dot(&c.normal) >= 0.0 {
                c.normal
            } else {
                -c.normal
            }
        }
        _ => n_i,
    }
}

/// Adds F_r / rho to `acc` for every fluid particle (Eq. 35).
pub fn add_recoil(
    p: &Particles,
    temperature: &[f64],
    moments: &[Moments],
    curvature: Option<&[Curvature]>,
    normal: &[Vec2],
    recoil: &Recoil,
    acc: &mut [Vec2],
) {
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
        .for_each(|(i, a)| {
            if p.kind[i] != Kind::Fluid || normal[i] == Vec2::zeros() {
                return;
            }
            let n = recoil_normal(curvature.map(|c| &c[i]), normal[i]);
            *a += n * (recoil.pressure(temperature[i]) * moments[i].delta() / p.rho[i]);
        });
}

#[cfg(test)]
mod tests {
    use super::super::{DetectionSettings, SigmaModel, SurfacePhysics, SurfaceState};
    use super::*;
    use crate::geometry::lattice_block;
    use crate::kernel::{CubicSpline, SphKernel};
    use crate::neighbours::{CellList, NeighbourList};

    // Table 4's titanium alloy: L_v = 9.83e6 J/kg, T_b = 3533 K; M = 47.9 g/mol (titanium).
    fn ti() -> Recoil {
        Recoil::new(9.83e6, 0.0479, 3533.0)
    }

    #[test]
    fn clausius_clapeyron_closed_form() {
        let r = ti();
        // At the boiling point the vapour pressure is the ambient one.
        assert_eq!(r.saturation_pressure(3533.0), ATMOSPHERE);
        assert!((r.pressure(3533.0) - 0.585 * ATMOSPHERE).abs() < 1e-9);
        // Values computed independently (Python, math.exp) from Eq. (37).
        for (t, p_sat) in [(3000.0, 5873.688665171376), (4000.0, 658351.8528201594)] {
            assert!(
                (r.saturation_pressure(t) / p_sat - 1.0).abs() < 1e-12,
                "T = {t}"
            );
            assert!((r.pressure(t) / (0.585 * p_sat) - 1.0).abs() < 1e-12);
        }
        assert_eq!(r.pressure(0.0), 0.0);
        // Monotone in T.
        assert!(r.pressure(3600.0) > r.pressure(3500.0));
    }

    #[test]
    fn eq38_orients_the_curvature_normal_into_the_material() {
        let n_i = Vec2::new(0.0, -1.0);
        let c = Curvature {
            kappa: 0.1,
            normal: Vec2::new(0.6, 0.8),
        };
        assert_eq!(recoil_normal(Some(&c), n_i), Vec2::new(-0.6, -0.8));
        let flat = Curvature {
            kappa: 0.0,
            normal: Vec2::new(0.6, 0.8),
        };
        assert_eq!(recoil_normal(Some(&flat), n_i), n_i);
        assert_eq!(recoil_normal(None, n_i), n_i);
    }

    #[test]
    fn recoil_pushes_a_hot_flat_surface_into_the_material() {
        let dx = 1.0e-6;
        let mut p = Particles::new();
        for x in lattice_block(Vec2::new(0.0, -20.0 * dx), Vec2::new(40.0 * dx, 0.0), dx) {
            p.push(Kind::Fluid, x, Vec2::zeros(), 4420.0, 4420.0 * dx * dx);
        }
        p.enable_temperature(3533.0);
        let k = CubicSpline::new(1.5 * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, k.support(), &mut list);
        let physics = SurfacePhysics {
            sigma: SigmaModel::constant(1.0),
            detection: DetectionSettings::default(),
            tension: None,
            marangoni: None,
            recoil: Some(ti()),
        };
        assert!(!physics.needs_detection());
        let mut state = SurfaceState::default();
        let mut acc = vec![Vec2::zeros(); p.len()];
        state.evaluate(&k, &p, &list, &physics, &mut acc);
        for i in 0..p.len() {
            let x = p.pos[i];
            if x.y > -dx && x.x > 5.0 * dx && x.x < 35.0 * dx {
                let expected = 0.585 * ATMOSPHERE * state.moments[i].delta() / 4420.0;
                assert!(acc[i].y < 0.0, "{:?}", acc[i]);
                assert!((acc[i].y / -expected - 1.0).abs() < 1e-9);
                assert!(acc[i].x.abs() < 1e-9 * expected);
            }
        }
    }
}
