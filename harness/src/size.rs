//! Scene sizes. Every case estimates, from its parameters alone and without building anything,
//! the number of particles (fluid and walls) of the largest scene a run builds (the
//! `particles` hook of [`crate::case::CaseDef`]); [`crate::case::Case::resolve`] refuses a run
//! whose estimate passes the limit, so that the refusal comes before anything runs or is written
//! (exit status 2). A size parameter with no lower bound of its own (a spacing `dx > 0`, a domain
//! length) could otherwise ask for 10^10 particles and exhaust the memory.
//!
//! The limit is [`DEFAULT_MAX_PARTICLES`], or the value of the environment variable
//! [`MAX_PARTICLES_VAR`]. The helpers below count the particles of the layouts of
//! `meltsph::geometry` the way those builders place them.

use crate::params::ParamError;

/// The default limit on the particles of one scene: 25 times the largest scene of any profile
/// (`circle-curvature` at the full profile, a disc of R/dx = 160: 8 10^4 particles), and about
/// 2 GB at [`BYTES_PER_PARTICLE`].
pub const DEFAULT_MAX_PARTICLES: f64 = 2.0e6;

/// The environment variable that sets another limit (a positive number of particles).
pub const MAX_PARTICLES_VAR: &str = "MELTSPH_MAX_PARTICLES";

/// Memory per particle used for the estimate in the message: `harness bench` measures 527 B
/// per particle for the fluid core at h = 1.5 dx (`bytes_per_particle` of
/// `reports/performance.csv`); the surface pipeline and a larger h/dx add to it.
pub const BYTES_PER_PARTICLE: f64 = 1.0e3;

/// Why the default limit is what it is (for the message).
pub const LIMIT_WHY: &str =
    "25 times the largest scene of any profile, about 2 GB at 1 kB a particle";

/// The limit: [`MAX_PARTICLES_VAR`] if set, else [`DEFAULT_MAX_PARTICLES`].
pub fn max_particles() -> Result<f64, ParamError> {
    match std::env::var(MAX_PARTICLES_VAR) {
        Err(_) => Ok(DEFAULT_MAX_PARTICLES),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(n) if n.is_finite() && n >= 1.0 => Ok(n),
            _ => Err(ParamError::Malformed(format!(
                "{MAX_PARTICLES_VAR} = `{v}` must be a number of particles >= 1"
            ))),
        },
    }
}

/// The memory of `particles` at [`BYTES_PER_PARTICLE`], in words (`about 1.6 TB`).
pub fn memory_text(particles: f64) -> String {
    let bytes = particles * BYTES_PER_PARTICLE;
    let units = [(1e15, "PB"), (1e12, "TB"), (1e9, "GB"), (1e6, "MB")];
    for (scale, name) in units {
        if bytes >= scale {
            return format!("about {:.1} {name} of memory", bytes / scale);
        }
    }
    format!("about {:.0} kB of memory", bytes / 1e3)
}

/// Particles of `meltsph::geometry::lattice_block` over a box `w` x `h` at spacing `dx`.
pub fn lattice(w: f64, h: f64, dx: f64) -> f64 {
    (w / dx).round().max(0.0) * (h / dx).round().max(0.0)
}

/// Particles of `meltsph::geometry::tank_walls`: `layers` layers around a box `w` x `h`
/// (left, right, bottom, and the top unless `open_top`).
pub fn tank_walls(w: f64, h: f64, dx: f64, layers: usize, open_top: bool) -> f64 {
    let t = layers as f64 * dx;
    let top = if open_top { 0.0 } else { t };
    lattice(w + 2.0 * t, h + t + top, dx) - lattice(w, h, dx)
}

/// An upper estimate of the particles of a disc of radius `r` at spacing `dx` (the lattice
/// disc and the concentric rings of `meltsph::geometry`: pi (r/dx)^2 up to their outline, here
/// with one spacing of margin on the radius).
pub fn disc(r: f64, dx: f64) -> f64 {
    std::f64::consts::PI * (r / dx + 1.0).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use meltsph::Vec2;
    use meltsph::geometry;

    #[test]
    fn the_counts_are_those_of_the_builders() {
        let (w, h, dx) = (0.3, 0.17, 0.01);
        assert_eq!(
            lattice(w, h, dx) as usize,
            geometry::lattice_block(Vec2::zeros(), Vec2::new(w, h), dx).len()
        );
        for open in [true, false] {
            assert_eq!(
                tank_walls(w, h, dx, 3, open) as usize,
                geometry::tank_walls(Vec2::zeros(), Vec2::new(w, h), dx, 3, open).len(),
                "open top {open}"
            );
        }
        for n in [10.0, 20.0, 40.0] {
            let exact = geometry::lattice_disc(Vec2::zeros(), n * dx, dx).len() as f64;
            let rings = geometry::ring_disc(Vec2::zeros(), n * dx, dx).len() as f64;
            let est = disc(n * dx, dx);
            assert!(
                est >= exact.max(rings) && est <= 1.25 * exact,
                "{n}: {est} {exact} {rings}"
            );
        }
    }

    #[test]
    fn memory_reads_in_the_right_unit() {
        assert_eq!(memory_text(2.0e6), "about 2.0 GB of memory");
        assert_eq!(memory_text(1.6e11), "about 160.0 TB of memory");
    }
}
