//! Melting and solidification (Section 4.4.2 of the paper, after Eq. 55).
//!
//! - Below the solidus T_s* a particle of material is solid ([`Kind::Solid`]): fixed in space
//!   (its velocity zero), still conducting, and a wall for the liquid (its pressure and no-slip
//!   velocity are extrapolated like a wall's, [`crate::boundary`]). A fluid particle that
//!   cools below the solidus becomes solid where it stands; a solid particle that reaches the
//!   solidus becomes fluid, at rest, with the density the wall extrapolation gave it.
//! - In the mushy band T_s* <= T <= T_l* the velocity is damped once per step by Eq. (56):
//!   v <- v / (1 + eps_d), eps_d = 0.025 (the paper, after Monaghan 1994, ref. [47]).
//! - Every particle records the highest temperature it has reached; it has melted when that
//!   passed the melting temperature T_m, the middle of the band, where half the latent heat has
//!   been taken (the melt-pool boundary of Figs. 12a and 18: "ever melted").
//!
//! The latent heat itself is in the heat capacity of the band ([`crate::thermal`]); the liquid
//! fraction f_l = (T - T_s*) / (T_l* - T_s*) in the band is the share of it taken, because the
//! apparent heat capacity is constant across the band.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::particles::{Kind, Particles};

/// The phase change a scene switches on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseChange {
    /// Solidus T_s* (K).
    pub solidus: f64,
    /// Liquidus T_l* (K).
    pub liquidus: f64,
    /// Melting temperature T_m (K): "ever melted" means a highest temperature at or above it.
    pub melting_temperature: f64,
    /// Latent heat of fusion L_m (J/kg), for the audit's split of the enthalpy.
    pub latent_heat: f64,
    /// The damping factor eps_d of Eq. (56) (0.025).
    pub damping: f64,
}

impl PhaseChange {
    /// The band [T_m - dT/2, T_m + dT/2] with the paper's eps_d = 0.025.
    pub fn new(melting_temperature: f64, band: f64, latent_heat: f64) -> Self {
        Self {
            solidus: melting_temperature - 0.5 * band,
            liquidus: melting_temperature + 0.5 * band,
            melting_temperature,
            latent_heat,
            damping: 0.025,
        }
    }

    /// The liquid fraction at temperature `t`: 0 below the solidus, 1 above the liquidus,
    /// linear between.
    #[inline]
    pub fn liquid_fraction(&self, t: f64) -> f64 {
        ((t - self.solidus) / (self.liquidus - self.solidus)).clamp(0.0, 1.0)
    }

    /// The phase for output: 0 solid, 1 mushy, 2 liquid.
    #[inline]
    pub fn phase_index(&self, t: f64) -> u8 {
        if t < self.solidus {
            0
        } else if t <= self.liquidus {
            1
        } else {
            2
        }
    }

    /// The step end for one particle of material: the kind from the temperature, the
    /// damping of Eq. (56), and the record of the highest temperature. Returns whether the
    /// kind changed.
    #[inline]
    pub fn update(&self, kind: &mut Kind, vel: &mut Vec2, t: f64, max_t: &mut f64) -> bool {
        if !kind.is_material() {
            return false;
        }
        *max_t = max_t.max(t);
        let solid = t < self.solidus;
        let changed = solid != (*kind == Kind::Solid);
        if solid {
            *kind = Kind::Solid;
            *vel = Vec2::zeros();
        } else {
            *kind = Kind::Fluid;
            if t <= self.liquidus {
                *vel /= 1.0 + self.damping;
            }
        }
        changed
    }

    /// [`update`](Self::update) for every particle; returns whether any kind changed.
    pub fn apply(&self, p: &mut Particles) -> bool {
        let temperature = p
            .temperature
            .as_deref()
            .expect("a phase change needs the temperature field");
        let max_t = p
            .max_temperature
            .as_mut()
            .expect("the simulation adds the highest-temperature record");
        p.kind
            .par_iter_mut()
            .zip(p.vel.par_iter_mut())
            .zip(temperature.par_iter())
            .zip(max_t.par_iter_mut())
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .map(|(((k, v), t), m)| self.update(k, v, *t, m))
            .reduce(|| false, |a, b| a | b)
    }

    /// Whether a particle whose highest temperature is `max_t` has melted.
    #[inline]
    pub fn ever_melted(&self, max_t: f64) -> bool {
        max_t >= self.melting_temperature
    }
}

/// The kind a particle of material starts in at temperature `t` (K) under `phase` (fluid when
/// there is no phase change).
pub fn initial_kind(phase: Option<&PhaseChange>, t: f64) -> Kind {
    match phase {
        Some(ph) if t < ph.solidus => Kind::Solid,
        _ => Kind::Fluid,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_follow_the_solidus_and_the_band_damps() {
        let ph = PhaseChange::new(1923.0, 200.0, 2.86e5);
        assert_eq!((ph.solidus, ph.liquidus), (1823.0, 2023.0));
        let (mut k, mut v, mut m) = (Kind::Solid, Vec2::zeros(), 300.0);
        assert!(!ph.update(&mut k, &mut v, 1000.0, &mut m));
        assert_eq!((k, m), (Kind::Solid, 1000.0));
        // Melting: fluid, at rest.
        assert!(ph.update(&mut k, &mut v, 1823.0, &mut m));
        assert_eq!(k, Kind::Fluid);
        // Liquid: no damping.
        v = Vec2::new(1.0, -2.0);
        assert!(!ph.update(&mut k, &mut v, 2500.0, &mut m));
        assert_eq!(v, Vec2::new(1.0, -2.0));
        // Mushy: Eq. (56).
        assert!(!ph.update(&mut k, &mut v, 1950.0, &mut m));
        assert_eq!(v, Vec2::new(1.0, -2.0) / 1.025);
        assert_eq!(m, 2500.0);
        assert!(ph.ever_melted(m) && !ph.ever_melted(1922.9));
        // Solidifying: fixed where it stands.
        assert!(ph.update(&mut k, &mut v, 1800.0, &mut m));
        assert_eq!((k, v), (Kind::Solid, Vec2::zeros()));
        // Walls are not material.
        let mut w = Kind::Wall;
        assert!(!ph.update(&mut w, &mut v, 5000.0, &mut m) && w == Kind::Wall);
        assert_eq!(ph.liquid_fraction(1873.0), 0.25);
        assert_eq!(
            [
                ph.phase_index(1000.0),
                ph.phase_index(1900.0),
                ph.phase_index(2100.0)
            ],
            [0, 1, 2]
        );
    }
}
