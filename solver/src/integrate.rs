//! Time integration: the predictor-corrector of Eqs. (44)-(47) and the time step of Eq. (48).
//!
//! With F, D, H the rates of velocity, density and temperature:
//! - predictor (Eq. 44): q^{n+1/2} = q^n + dt/2 rate(q^n), r^{n+1/2} = r^n + dt/2 u^n;
//! - corrector (Eq. 45): q^{n+1/2} = q^n + dt/2 rate(q^{n+1/2}), r^{n+1/2} = r^n + dt/2 u^{n+1/2}
//!   with the corrected u^{n+1/2};
//! - step end (Eq. 46-47): q^{n+1} = 2 q^{n+1/2} - q^n, r^{n+1} = 2 r^{n+1/2} - r^n + dr_shift.
//!
//! The velocity that moves a particle includes its XSPH correction when XSPH is on.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::physics::Physics;

/// Which limit of Eq. (48) set the time step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DtLimit {
    /// 0.25 h / c0.
    Acoustic,
    /// 0.25 sqrt(rho h^3 / (2 pi sigma)).
    Capillary,
    /// 0.125 rho h^2 / mu.
    Viscous,
    /// 0.125 rho c_p h^2 / k.
    Thermal,
    /// Shortened to land exactly on the requested end time.
    EndTime,
}

impl DtLimit {
    /// Every limit, in the order of Eq. (48) (then the end-time clip).
    pub const ALL: [DtLimit; 5] = [
        DtLimit::Acoustic,
        DtLimit::Capillary,
        DtLimit::Viscous,
        DtLimit::Thermal,
        DtLimit::EndTime,
    ];

    /// Short name for output.
    pub fn name(self) -> &'static str {
        match self {
            Self::Acoustic => "acoustic",
            Self::Capillary => "capillary",
            Self::Viscous => "viscous",
            Self::Thermal => "thermal",
            Self::EndTime => "end-time",
        }
    }
}

/// The material extremes the limits of Eq. (48) need, taken over the particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepBounds {
    /// Smallest density (kg/m^3).
    pub rho_min: f64,
    /// Largest surface tension coefficient (N/m), when surface tension is on.
    pub sigma_max: Option<f64>,
    /// Largest dynamic viscosity (Pa s), when viscosity is on.
    pub mu_max: Option<f64>,
    /// Largest thermal diffusivity k / (rho c_p) (m^2/s), when conduction is on.
    pub diffusivity_max: Option<f64>,
}

/// Eq. (48): the strictest of the limits whose physics is on, and which one it is.
pub fn time_step(physics: &Physics, bounds: &StepBounds) -> (f64, DtLimit) {
    let h = physics.h();
    let c = &physics.time_step;
    let mut best = (c.acoustic * h / physics.c0, DtLimit::Acoustic);
    let mut consider = |dt: f64, which: DtLimit| {
        if dt < best.0 {
            best = (dt, which);
        }
    };
    if let Some(sigma) = bounds.sigma_max.filter(|s| *s > 0.0) {
        consider(
            c.capillary * (bounds.rho_min * h * h * h / (2.0 * PI * sigma)).sqrt(),
            DtLimit::Capillary,
        );
    }
    if let Some(mu) = bounds.mu_max.filter(|m| *m > 0.0) {
        consider(c.viscous * bounds.rho_min * h * h / mu, DtLimit::Viscous);
    }
    if let Some(a) = bounds.diffusivity_max.filter(|a| *a > 0.0) {
        consider(c.thermal * h * h / a, DtLimit::Thermal);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::Physics;

    #[test]
    fn strictest_limit_governs() {
        let mut p = Physics::new(0.25e-3, 1000.0, 10.0);
        let h = p.h();
        let mut b = StepBounds {
            rho_min: 1000.0,
            sigma_max: None,
            mu_max: None,
            diffusivity_max: None,
        };
        let (dt, which) = time_step(&p, &b);
        assert_eq!(which, DtLimit::Acoustic);
        assert!((dt - 0.25 * h / 10.0).abs() < 1e-18);
        // Table 1 of the paper (mu = 0.1 Pa s, sigma = 0.05 N/m): acoustic still governs.
        b.mu_max = Some(0.1);
        b.sigma_max = Some(0.05);
        assert_eq!(time_step(&p, &b).1, DtLimit::Acoustic);
        b.mu_max = Some(100.0);
        let (dt, which) = time_step(&p, &b);
        assert_eq!(which, DtLimit::Viscous);
        assert!((dt - 0.125 * 1000.0 * h * h / 100.0).abs() < 1e-15);
        b.mu_max = None;
        p.c0 = 0.01;
        assert_eq!(time_step(&p, &b).1, DtLimit::Capillary);
        b.diffusivity_max = Some(1.0);
        assert_eq!(time_step(&p, &b).1, DtLimit::Thermal);
    }

    #[test]
    fn each_limit_has_the_value_of_eq_48() {
        // Each limit alone against its closed form (Eq. 48 with the paper's factors), at
        // parameters where it governs.
        let mut p = Physics::new(1e-4, 4000.0, 50.0);
        let h = p.h();
        let rho = 3900.0;
        let only = |sigma: Option<f64>, mu: Option<f64>, a: Option<f64>| StepBounds {
            rho_min: rho,
            sigma_max: sigma,
            mu_max: mu,
            diffusivity_max: a,
        };
        let close = |got: f64, want: f64| (got / want - 1.0).abs() < 1e-12;
        let (dt, which) = time_step(&p, &only(None, None, None));
        assert_eq!(which, DtLimit::Acoustic);
        assert!(close(dt, 0.25 * h / 50.0));
        p.c0 = 1e-3;
        let sigma = 1.5;
        let (dt, which) = time_step(&p, &only(Some(sigma), None, None));
        assert_eq!(which, DtLimit::Capillary);
        assert!(close(
            dt,
            0.25 * (rho * h * h * h / (2.0 * PI * sigma)).sqrt()
        ));
        let mu = 50.0;
        let (dt, which) = time_step(&p, &only(None, Some(mu), None));
        assert_eq!(which, DtLimit::Viscous);
        assert!(close(dt, 0.125 * rho * h * h / mu));
        let a = 1.0;
        let (dt, which) = time_step(&p, &only(None, None, Some(a)));
        assert_eq!(which, DtLimit::Thermal);
        assert!(close(dt, 0.125 * h * h / a));
        // A term that is off, or zero, sets no limit.
        let (dt, which) = time_step(&p, &only(Some(0.0), Some(0.0), Some(0.0)));
        assert_eq!(which, DtLimit::Acoustic);
        assert!(close(dt, 0.25 * h / 1e-3));
    }

    #[test]
    fn limit_names_are_the_report_spellings() {
        // The names the reports and params.json write (the kebab-case serde spelling).
        let names: Vec<&str> = DtLimit::ALL.iter().map(|l| l.name()).collect();
        assert_eq!(
            names,
            ["acoustic", "capillary", "viscous", "thermal", "end-time"]
        );
    }
}
