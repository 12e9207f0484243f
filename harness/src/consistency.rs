//! Case-level consistency checks: parameters each inside their own range that do not fit
//! together. A case declares its check with `check = FUNCTION;` in [`crate::case_params!`];
//! [`crate::params::resolve`] calls it after the range checks, so that a refusal comes before
//! anything runs or is written (exit status 2).
//!
//! - An [`Inconsistent`] set is refused: the message names the key to change and the range it
//!   must be in given the other parameters (a laser centred outside the target, a spacing as
//!   large as the droplet).
//! - A warning is printed to stderr and kept in the case's notes and `params.json`, and the run
//!   goes on: a sound speed too low for the scene's density-error limit at the speed the scene is
//!   expected to reach ([`sound_speed`]).

use crate::params::Allowed;

/// Parameters that do not fit together: which key, its value, why, and what is allowed given
/// the other parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Inconsistent {
    /// The key to change.
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// What is wrong, naming the other parameters involved.
    pub reason: String,
    /// The range the key must be in given the other parameters, with its unit.
    pub allowed: String,
}

/// What a consistency check finds: a refusal, or the warnings of an accepted set.
pub type Checked = Result<Vec<String>, Inconsistent>;

/// The smallest half-extent of a droplet in spacings: the radius (or half side, or smaller
/// semi-axis) must be at least `MIN_BODY_RADIUS_DX` dx. It is the lower end of
/// `circle-curvature`'s `r_over_dx` range, the coarsest disc on which the curvature schemes are
/// measured; a coarser body has no interior and its surface is the whole of it.
pub const MIN_BODY_RADIUS_DX: f64 = 3.0;

/// Refuses a spacing `dx` (key `dx`) too coarse for a body whose smallest half-extent is
/// `half_extent` (m), described by `what` (e.g. "the droplet radius r0 = 0.01 m").
pub fn body_resolution(dx: f64, half_extent: f64, what: &str) -> Result<(), Inconsistent> {
    let largest = half_extent / MIN_BODY_RADIUS_DX;
    // `!(<=)`: NaN is refused too.
    if !(dx <= largest) {
        return Err(Inconsistent {
            key: "dx",
            value: dx,
            reason: format!(
                "the spacing is too coarse for the body: {what} spans {:.3} spacings, fewer than \
                 {MIN_BODY_RADIUS_DX} (the coarsest disc the curvature schemes are measured on, \
                 circle-curvature's r_over_dx)",
                half_extent / dx
            ),
            allowed: format!("{} m", Allowed::open_closed(0.0, largest)),
        });
    }
    Ok(())
}

/// Refuses a value of `key` (unit `unit`) outside `[lo, hi]`, the extent of something the other
/// parameters set (`what`, e.g. "the target, -half_width to half_width").
pub fn inside(
    key: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
    what: &str,
) -> Result<(), Inconsistent> {
    if !(value >= lo && value <= hi) {
        return Err(Inconsistent {
            key,
            value,
            reason: format!("outside {what}"),
            allowed: format!("{} {unit}", Allowed::closed(lo, hi)),
        });
    }
    Ok(())
}

/// The warning for a sound speed `c0` (m/s) too low for the scene's density-error limit
/// `limit` at the speed `speed` (m/s) the scene is expected to reach (`how`: where the speed
/// comes from, e.g. "sqrt(2 g 2a)"), or None.
///
/// In weakly-compressible SPH the relative density error of a flow at speed U is of the order
/// of the squared Mach number, (U / c0)^2 (Monaghan 1994; the paper's Section 4.1 chooses c0 so
/// that it stays near 1 %). When the estimate reaches the limit at which the run stops, the run
/// is likely to stop on its density error.
pub fn sound_speed(c0: f64, speed: f64, how: &str, limit: f64) -> Option<String> {
    let estimate = (speed / c0).powi(2);
    (estimate >= limit).then(|| {
        format!(
            "the sound speed c0 = {c0} m/s is low for the expected speed U = {speed:.3} m/s \
             ({how}): the density error is about (U / c0)^2 = {estimate:.3}, at or above \
             density_error_limit = {limit}, where the run stops; c0 >= {:.3} m/s keeps the \
             estimate below the limit (10 U = {:.3} m/s for the usual 1 %)",
            speed / limit.sqrt(),
            10.0 * speed
        )
    })
}

/// The capillary speed sqrt(sigma / (rho0 R)) (m/s) of a droplet of radius `radius`: the speed
/// at which surface tension moves a deformed droplet (the scale of its mode-2 oscillation,
/// R / period up to 2 pi sqrt(6)).
pub fn capillary_speed(sigma: f64, rho0: f64, radius: f64) -> f64 {
    (sigma / (rho0 * radius)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coarse_spacing_is_refused_with_its_range() {
        assert!(body_resolution(1.0e-3, 3.0e-3, "r").is_ok());
        let e = body_resolution(2.0e-3, 3.0e-3, "the droplet radius r0 = 0.003 m").unwrap_err();
        assert_eq!(e.key, "dx");
        assert!(
            e.reason.contains("r0 = 0.003 m") && e.reason.contains("1.500"),
            "{e:?}"
        );
        assert_eq!(e.allowed, "(0, 0.001] m");
        assert!(body_resolution(f64::NAN, 1.0, "r").is_err());
    }

    #[test]
    fn a_value_outside_the_extent_is_refused() {
        assert!(inside("x", 0.5, -1.0, 1.0, "m", "the target").is_ok());
        let e = inside("x", 1.5, -1.0, 1.0, "m", "the target").unwrap_err();
        assert_eq!(e.allowed, "[-1, 1] m");
        assert!(e.reason.contains("the target"));
    }

    #[test]
    fn the_sound_speed_warning_gives_the_estimate() {
        assert_eq!(sound_speed(20.0, 2.0, "u", 0.1), None);
        let w = sound_speed(2.0, 1.0, "sqrt(2 g H)", 0.1).unwrap();
        assert!(
            w.contains("(U / c0)^2 = 0.250") && w.contains("c0 >= 3.162 m/s"),
            "{w}"
        );
    }
}
