//! Materials: the constants of the paper's Tables 3 (Ti6Al4V) and 4 (316L), as data.
//!
//! A [`Material`] holds the constants a melt-pool scene needs, its temperature-dependent rows
//! as [`Property`]s; the harness reads it from a JSON file (`reference-data/materials/*.json`),
//! so that a user adds an alloy by writing a file. Its methods give the terms of
//! [`crate::Physics`] that the material sets: heat transfer, the viscosity, the phase change, the
//! losses, the vapour model of the recoil pressure, sigma(T).

use serde::{Deserialize, Serialize};
use std::fmt;

use crate::losses::Losses;
use crate::phase::PhaseChange;
use crate::physics::{Conduction, Viscosity};
use crate::property::Property;
use crate::surface::{Recoil, SigmaModel};

/// A material's constants for a melt-pool scene (Tables 3 and 4 of the paper). Every field is in
/// SI units; the temperature-dependent ones are [`Property`]s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Name (for output).
    pub name: String,
    /// Melting temperature T_m (K), the middle of the phase-change band.
    pub melting_temperature: f64,
    /// Width dT of the phase-change band (K): solidus T_m - dT/2, liquidus T_m + dT/2.
    pub band: f64,
    /// Boiling temperature T_b at the ambient pressure (K).
    pub boiling_temperature: f64,
    /// Latent heat of fusion L_m (J/kg). The heat capacity's mushy piece carries it as L_m/dT
    /// (the apparent heat capacity); this value is what the energy audit calls latent.
    pub latent_heat_fusion: f64,
    /// Latent heat of vaporisation L_v (J/kg).
    pub latent_heat_vaporisation: f64,
    /// Molar mass M (kg/mol), for the vapour pressure (Eq. 37) and the atomic mass of Eq. (43).
    pub molar_mass: f64,
    /// Emissivity epsilon of Eq. (42).
    pub emissivity: f64,
    /// Convection coefficient h_c of Eq. (42) (W/(m^2 K)).
    pub convection_coefficient: f64,
    /// Density rho(T) (kg/m^3), as the table prints it (see [`Material::reference_density`]).
    pub density: Property,
    /// Thermal conductivity k(T) (W/(m K)).
    pub conductivity: Property,
    /// Specific heat capacity c_p(T) (J/(kg K)), the mushy band's latent heat included.
    pub heat_capacity: Property,
    /// Dynamic viscosity mu(T) (Pa s).
    pub viscosity: Property,
    /// Surface tension coefficient sigma(T) = sigma + dsigma/dT (T - t_ref) (N/m); its slope
    /// is the Marangoni coefficient of Eq. (27).
    pub surface_tension: SigmaModel,
}

/// A field of a material that is out of its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialError {
    /// The field (the key of the material file).
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for MaterialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

impl std::error::Error for MaterialError {}

impl Material {
    /// The solidus T_s* = T_m - dT/2 (K).
    pub fn solidus(&self) -> f64 {
        self.melting_temperature - 0.5 * self.band
    }

    /// The liquidus T_l* = T_m + dT/2 (K).
    pub fn liquidus(&self) -> f64 {
        self.melting_temperature + 0.5 * self.band
    }

    /// The density the weakly-compressible model uses, at every temperature: the table's
    /// density at `t` (the scene's initial temperature), the solid's for the paper's scenes.
    ///
    /// Why a constant: in a weakly-compressible model a temperature-dependent reference density
    /// rho0(T) in the equation of state would make each melting particle expand by the table's
    /// 11 % (4420 -> 3920 kg/m^3 for Ti6Al4V) and push its neighbours away, and a particle
    /// that solidifies is fixed where it stands, so it could not shrink back: the liquid's
    /// expansion would be frozen into the resolidified surface as a spurious bump of the order
    /// of the crater the texturing case measures. The paper does not say how its table's
    /// density enters. Particle masses are constant, so mass is conserved exactly; the table's
    /// density is kept in the material data for a model that resolves the expansion.
    pub fn reference_density(&self, t: f64) -> f64 {
        self.density.at(t)
    }

    /// Checks every field against its allowed range: temperatures positive and ordered
    /// (band > 0, T_m + dT/2 < T_b), energies and the molar mass positive, emissivity in [0, 1],
    /// h_c >= 0; over each property's domain k >= 0, c_p > 0, rho > 0, mu >= 0.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let err = |field: &str, message: String| {
            Err(MaterialError {
                field: field.into(),
                message,
            })
        };
        let positive = [
            ("melting_temperature_K", self.melting_temperature),
            ("phase_change_band_K", self.band),
            ("boiling_temperature_K", self.boiling_temperature),
            ("latent_heat_fusion_J_per_kg", self.latent_heat_fusion),
            (
                "latent_heat_vaporisation_J_per_kg",
                self.latent_heat_vaporisation,
            ),
            ("molar_mass_kg_per_mol", self.molar_mass),
        ];
        for (field, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return err(field, format!("{v} must be positive and finite"));
            }
        }
        if !(self.solidus() > 0.0) {
            return err(
                "phase_change_band_K",
                format!(
                    "the band {} K puts the solidus T_m - dT/2 at {} K: it must be above 0 K",
                    self.band,
                    self.solidus()
                ),
            );
        }
        if !(self.liquidus() < self.boiling_temperature) {
            return err(
                "boiling_temperature_K",
                format!(
                    "{} K must be above the liquidus T_m + dT/2 = {} K",
                    self.boiling_temperature,
                    self.liquidus()
                ),
            );
        }
        if !(0.0..=1.0).contains(&self.emissivity) {
            return err(
                "emissivity",
                format!("{} must be in [0, 1]", self.emissivity),
            );
        }
        if !(self.convection_coefficient >= 0.0 && self.convection_coefficient.is_finite()) {
            return err(
                "convection_coefficient_W_per_m2_K",
                format!("{} must be >= 0 and finite", self.convection_coefficient),
            );
        }
        let props = [
            ("density_kg_per_m3", &self.density, false),
            ("conductivity_W_per_m_K", &self.conductivity, true),
            ("heat_capacity_J_per_kg_K", &self.heat_capacity, false),
            ("viscosity_Pa_s", &self.viscosity, true),
        ];
        for (field, p, zero_ok) in props {
            let (lo, _) = p.range();
            let ok = if zero_ok { lo >= 0.0 } else { lo > 0.0 };
            if !ok {
                let (t_lo, t_hi) = p.domain();
                return err(
                    field,
                    format!(
                        "reaches {lo} over its temperature range [{t_lo}, {t_hi}] K; it must be \
                         {} everywhere in that range",
                        if zero_ok { ">= 0" } else { "> 0" }
                    ),
                );
            }
        }
        if !(self.surface_tension.sigma.is_finite()
            && self.surface_tension.dsigma_dt.is_finite()
            && self.surface_tension.t_ref.is_finite())
        {
            return err("surface_tension_N_per_m", "must be finite".into());
        }
        Ok(())
    }
}

impl Material {
    /// Heat transfer with the material's k(T) and c_p(T) (the latent heat in the band).
    pub fn conduction(&self) -> Conduction {
        Conduction {
            conductivity: self.conductivity.clone(),
            heat_capacity: self.heat_capacity.clone(),
        }
    }

    /// The viscosity mu(T).
    pub fn viscosity_model(&self) -> Viscosity {
        Viscosity::Temperature {
            mu: self.viscosity.clone(),
        }
    }

    /// Melting and solidification over the material's band, with the paper's eps_d.
    pub fn phase_change(&self) -> PhaseChange {
        PhaseChange::new(self.melting_temperature, self.band, self.latent_heat_fusion)
    }

    /// The vapour model of Eqs. (36)-(37) and (43): L_v, M, T_b, 1 atm, beta_r = 0.17.
    pub fn vapour(&self) -> Recoil {
        Recoil::new(
            self.latent_heat_vaporisation,
            self.molar_mass,
            self.boiling_temperature,
        )
    }

    /// The losses of Eq. (42) to an ambient at `ambient` (K), with evaporation (Eq. 43) when
    /// `evaporation` is set.
    pub fn losses(&self, ambient: f64, evaporation: bool) -> Losses {
        Losses {
            ambient_temperature: ambient,
            convection_coefficient: self.convection_coefficient,
            emissivity: self.emissivity,
            evaporation: evaporation.then(|| self.vapour()),
        }
    }
}
