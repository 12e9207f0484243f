//! Run-time checks that stop a run loudly instead of letting it write garbage.

use rayon::prelude::*;
use thiserror::Error;

use crate::Vec2;
use crate::particles::{Kind, Particles};

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimulationError {
    /// A particle's state became NaN or infinite.
    #[error(
        "step {step}, t = {time:.6e} s: particle {id} (index {index}) at ({x:.6e}, {y:.6e}) m has a non-finite {quantity}",
        x = position.x,
        y = position.y
    )]
    NonFinite {
        /// Step number (the step that produced the value).
        step: u64,
        /// Simulated time at the end of that step (s).
        time: f64,
        /// Current array index.
        index: usize,
        /// Stable particle id.
        id: u32,
        /// Particle position (m); may itself be non-finite.
        position: Vec2,
        /// Which quantity: "position", "velocity", "density", "temperature".
        quantity: &'static str,
    },
    /// The relative density error of a fluid particle passed the scene's limit.
    #[error(
        "step {step}, t = {time:.6e} s: particle {id} (index {index}) at ({x:.6e}, {y:.6e}) m has density error |rho - rho0|/rho0 = {value:.4e}, above the scene's limit {limit:.4e}",
        x = position.x,
        y = position.y
    )]
    DensityError {
        /// Step number.
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// Current array index.
        index: usize,
        /// Stable particle id.
        id: u32,
        /// Particle position (m).
        position: Vec2,
        /// The relative density error.
        value: f64,
        /// The scene's limit.
        limit: f64,
    },
    /// A fluid particle left the scene's domain box ([`crate::physics::DomainMonitor`]).
    #[error(
        "step {step}, t = {time:.6e} s: particle {id} (index {index}) at ({x:.6e}, {y:.6e}) m left the domain box [{lx:.6e}, {hx:.6e}] x [{ly:.6e}, {hy:.6e}] m ({outside} fluid particles outside)",
        x = position.x,
        y = position.y,
        lx = bounds[0].x,
        hx = bounds[1].x,
        ly = bounds[0].y,
        hy = bounds[1].y
    )]
    LeftDomain {
        /// Step number.
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// Current array index (the lowest of the particles outside).
        index: usize,
        /// Stable particle id.
        id: u32,
        /// Particle position (m).
        position: Vec2,
        /// The domain box `[lo, hi]` (m).
        bounds: [Vec2; 2],
        /// How many fluid particles are outside.
        outside: u64,
    },
    /// The stable time step of Eq. (48) fell below the scene's floor
    /// ([`crate::physics::TimeStepFloor`]).
    #[error(
        "step {step}, t = {time:.6e} s: the stable time step {dt:.4e} s ({limit} limit) is below the scene's floor {floor:.4e} s; the lowest fluid density is particle {id}'s (index {index}) at ({x:.6e}, {y:.6e}) m, density {rho:.6e} kg/m^3",
        x = position.x,
        y = position.y
    )]
    TimeStepFloor {
        /// Step number (the steps taken so far; the step that was refused is the next).
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// Array index of the fluid particle of the lowest density.
        index: usize,
        /// Its stable id.
        id: u32,
        /// Its position (m).
        position: Vec2,
        /// Its density (kg/m^3), which sets the capillary, viscous and thermal limits.
        rho: f64,
        /// The stable time step (s).
        dt: f64,
        /// Which limit of Eq. (48) set it.
        limit: &'static str,
        /// The floor (s).
        floor: f64,
    },
    /// A fluid particle came closer to a wall particle than the scene's fraction of dx
    /// ([`crate::physics::WallPenetration`]).
    #[error(
        "step {step}, t = {time:.6e} s: particle {id} (index {index}) at ({x:.6e}, {y:.6e}) m is {distance:.4e} m from wall particle {wall_id} at ({wx:.6e}, {wy:.6e}) m, closer than the scene's limit {limit:.4e} m (wall penetration)",
        x = position.x,
        y = position.y,
        wx = wall_position.x,
        wy = wall_position.y
    )]
    WallPenetration {
        /// Step number (the state the step ended with).
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// Array index of the fluid particle.
        index: usize,
        /// Its stable id.
        id: u32,
        /// Its position (m).
        position: Vec2,
        /// The wall particle's id.
        wall_id: u32,
        /// The wall particle's position (m).
        wall_position: Vec2,
        /// Their distance (m).
        distance: f64,
        /// The limit, fraction * dx (m).
        limit: f64,
    },
    /// The scene cannot be simulated as given.
    #[error("invalid scene: {0}")]
    InvalidScene(String),
}

impl SimulationError {
    /// The monitor that stopped the run, by name (kebab-case), in the order of
    /// [`SimulationError::MONITORS`].
    pub fn monitor(&self) -> &'static str {
        match self {
            Self::NonFinite { .. } => "non-finite",
            Self::DensityError { .. } => "density-error",
            Self::LeftDomain { .. } => "left-domain",
            Self::TimeStepFloor { .. } => "time-step-floor",
            Self::WallPenetration { .. } => "wall-penetration",
            Self::InvalidScene(_) => "invalid-scene",
        }
    }

    /// Every monitor's name; a monitor's stable code is its position here plus one (the
    /// `stopped_by` row of the harness). New monitors are appended.
    pub const MONITORS: [&'static str; 6] = [
        "non-finite",
        "density-error",
        "left-domain",
        "time-step-floor",
        "wall-penetration",
        "invalid-scene",
    ];

    /// The stable code of the monitor that stopped the run (1-based, see
    /// [`SimulationError::MONITORS`]).
    pub fn code(&self) -> u32 {
        let name = self.monitor();
        Self::MONITORS
            .iter()
            .position(|m| *m == name)
            .expect("every monitor is listed") as u32
            + 1
    }

    /// The simulated time the run stopped at (s); 0 for a scene refused before it ran.
    pub fn time(&self) -> f64 {
        match self {
            Self::NonFinite { time, .. }
            | Self::DensityError { time, .. }
            | Self::LeftDomain { time, .. }
            | Self::TimeStepFloor { time, .. }
            | Self::WallPenetration { time, .. } => *time,
            Self::InvalidScene(_) => 0.0,
        }
    }
}

/// Whether `x` lies in the box `[lo, hi]` (a non-finite position does not).
#[inline]
pub fn inside(x: Vec2, bounds: &[Vec2; 2]) -> bool {
    x.x >= bounds[0].x && x.x <= bounds[1].x && x.y >= bounds[0].y && x.y <= bounds[1].y
}

/// The default domain box: the bounding box of every particle grown by `margin` times its
/// larger side on each side (a scene of one point gets a box of side 0 grown by nothing: it
/// is grown by `min_margin` at least).
pub fn grown_bounding_box(p: &Particles, margin: f64, min_margin: f64) -> [Vec2; 2] {
    let mut lo = Vec2::repeat(f64::INFINITY);
    let mut hi = Vec2::repeat(f64::NEG_INFINITY);
    for x in &p.pos {
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    let side = (hi - lo).max();
    let grow = (margin * side).max(min_margin);
    [lo - Vec2::repeat(grow), hi + Vec2::repeat(grow)]
}

/// The fluid particles outside `bounds`: how many, and the lowest index.
pub fn outside_domain(p: &Particles, bounds: &[Vec2; 2]) -> (u64, Option<usize>) {
    let out = |i: usize| p.kind[i] == Kind::Fluid && !inside(p.pos[i], bounds);
    let count = (0..p.len()).into_par_iter().filter(|&i| out(i)).count() as u64;
    let first = (0..p.len()).into_par_iter().position_first(out);
    (count, first)
}

/// The fluid particle of the lowest density (the lower index on ties).
pub fn lowest_density(p: &Particles) -> Option<usize> {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .min_by(|&a, &b| p.rho[a].total_cmp(&p.rho[b]))
}

/// The first fluid particle (lowest index) whose state is not finite, and which quantity.
pub fn first_non_finite(p: &Particles) -> Option<(usize, &'static str)> {
    let bad_pos = |i: usize| !(p.pos[i].x.is_finite() && p.pos[i].y.is_finite());
    let bad_vel = |i: usize| !(p.vel[i].x.is_finite() && p.vel[i].y.is_finite());
    let bad_rho = |i: usize| !p.rho[i].is_finite();
    let bad_t = |i: usize| p.temperature.as_ref().is_some_and(|t| !t[i].is_finite());
    let i = (0..p.len()).into_par_iter().position_first(|i| {
        p.kind[i] == Kind::Fluid && (bad_pos(i) || bad_vel(i) || bad_rho(i) || bad_t(i))
    })?;
    let quantity = if bad_pos(i) {
        "position"
    } else if bad_vel(i) {
        "velocity"
    } else if bad_rho(i) {
        "density"
    } else {
        "temperature"
    };
    Some((i, quantity))
}

/// The largest relative density error |rho - rho0| / rho0 over fluid particles, and where.
pub fn max_density_error(p: &Particles, rho0: f64) -> Option<(usize, f64)> {
    (0..p.len())
        .into_par_iter()
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| (i, ((p.rho[i] - rho0) / rho0).abs()))
        // Ties broken by the lower index, so the answer does not depend on the split.
        .reduce_with(|a, b| {
            if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                b
            } else {
                a
            }
        })
}
