//! meltsph: a weakly-compressible SPH solver for laser melt-pool dynamics, after
//! Zhong, Kulasegaram & Brousseau (2025), "A novel smooth particle hydrodynamics framework
//! for modelling melting pool dynamics in laser processing" (open access, CC BY 4.0).
//!
//! Two-dimensional, `f64`, SI units throughout. Each physical term lives in the module its
//! name says, with the paper's equation numbers in the doc comments:
//! [`kernel`], [`neighbours`], [`fluid`] (Eqs. 4-6), [`boundary`], [`integrate`] (Eqs. 44-48),
//! [`surface`] (Section 2.3: detection, curvature, surface tension), [`thermal`] (Eqs. 39-40:
//! heat transfer in enthalpy form, the energy audit), [`laser`] (Eqs. 41, 65 and the grid
//! absorption), [`losses`] (Eqs. 42-43), [`phase`] (melting, solidification, Eq. 56),
//! [`shifting`] (particle shifting and barrier forces, Eqs. 49-55),
//! [`property`] (temperature-dependent properties), [`material`] (Tables 3-4 as data), [`monitor`]. A scene is a set of [`Particles`] and the [`Physics`] it switches on;
//! [`Simulation`] advances it.

pub mod boundary;
pub mod fluid;
pub mod geometry;
pub mod integrate;
pub mod kernel;
pub mod laser;
pub mod losses;
pub mod material;
pub mod monitor;
pub mod neighbours;
pub mod observe;
pub mod particles;
pub mod phase;
pub mod physics;
pub mod property;
pub mod shifting;
pub mod simulation;
pub mod surface;
pub mod thermal;

/// Number of space dimensions n_D (the solver is two-dimensional). It lives here, below every
/// physics module, so that the fluid and the surface modules share it without importing each
/// other.
pub const DIM: f64 = 2.0;

/// A 2D vector (m, m/s, ... in SI units).
pub type Vec2 = nalgebra::Vector2<f64>;
/// A 2 x 2 matrix.
pub type Mat2 = nalgebra::Matrix2<f64>;

pub use kernel::{Kernel, KernelKind, SphKernel};
pub use monitor::SimulationError;
pub use particles::{Kind, Particles};
pub use physics::Physics;
pub use simulation::{Simulation, SimulationState, StepInfo};

/// The smallest piece of a parallel loop over particles whose body gathers over the neighbours
/// (tens of nanoseconds per particle and more). Fine pieces keep the threads' shares even to the
/// loop's end, so that neither thread waits long for the other, and falls asleep (a wake-up costs
/// tens of microseconds under a hypervisor). Measured: 64 against 512 made the 2-thread dam
/// break of 12 150 particles 9 % faster; 32 and 128 were no better than 64.
pub(crate) const PAIR_LOOP_MIN_LEN: usize = 64;

/// The smallest piece of a parallel loop whose body touches one particle (a few nanoseconds):
/// large enough that the split costs little against the work, small enough to balance. 1024
/// against 4096: 3 % faster at 12 150 particles on 2 threads; 256 was slower than 1024.
pub(crate) const ELEMENT_LOOP_MIN_LEN: usize = 1024;

/// The solver's version (recorded in every report's `params.json`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
