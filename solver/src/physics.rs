//! The physics a scene switches on.
//!
//! Every optional term is an `Option` whose `None` means "off": an off term is not
//! evaluated, the fields it needs are not allocated, and the fused pair loop of
//! [`fluid`](crate::fluid) is compiled without it (the flags become const generics).

use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::kernel::KernelKind;
use crate::laser::Laser;
use crate::losses::Losses;
use crate::phase::PhaseChange;
use crate::shifting::{Barrier, Shifting};
use crate::surface::SurfacePhysics;

pub use crate::property::Property;

/// Everything a scene chooses about the equations it solves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Physics {
    /// Kernel function.
    pub kernel: KernelKind,
    /// Initial particle spacing dx (m).
    pub dx: f64,
    /// Smoothing length over particle spacing, h / dx (the paper: 1.5).
    pub h_over_dx: f64,
    /// Reference density rho_0 (kg/m^3) of the equation of state p = c0^2 (rho - rho0).
    pub rho0: f64,
    /// Artificial speed of sound c0 (m/s).
    pub c0: f64,
    /// Gravity g (m/s^2).
    pub gravity: Vec2,
    /// Viscous term of Eq. (4)-(5); `None` is inviscid.
    pub viscosity: Option<Viscosity>,
    /// Monaghan's artificial viscosity (not in the paper; off unless a scene asks).
    pub artificial_viscosity: Option<ArtificialViscosity>,
    /// delta-SPH density diffusion of Eq. (4) and (6).
    pub density_diffusion: Option<DensityDiffusion>,
    /// XSPH velocity correction (Monaghan 1989, ref. [42]).
    pub xsph: Option<Xsph>,
    /// Tensile-instability correction (Monaghan 2000, ref. [43]).
    pub tensile_correction: Option<TensileCorrection>,
    /// Surface physics (detection, surface tension, ...), Section 2.3.
    pub surface: Option<SurfacePhysics>,
    /// Heat transfer, Eqs. (39)-(40) in enthalpy form ([`crate::thermal`]): conduction and the
    /// heat capacity (latent heat included); `None` leaves the temperature (if any) as the
    /// scene sets it. The laser, the losses and the phase change need it.
    pub conduction: Option<Conduction>,
    /// The laser source, Eqs. (41) and (65), absorbed by a grid ([`crate::laser`]).
    pub laser: Option<Laser>,
    /// Convection, radiation and evaporation of the free surface, Eqs. (42)-(43)
    /// ([`crate::losses`]).
    pub losses: Option<Losses>,
    /// Melting and solidification, with the damping of Eq. (56) ([`crate::phase`]).
    pub phase: Option<PhaseChange>,
    /// Particle shifting of Eqs. (49)-(53), once per step (Eq. 47) ([`crate::shifting`]).
    #[serde(default)]
    pub shifting: Option<Shifting>,
    /// Barrier forces of Eqs. (54)-(55) ([`crate::shifting`]).
    #[serde(default)]
    pub barrier: Option<Barrier>,
    /// Time-step control (Eq. 48).
    pub time_step: TimeStepControl,
    /// Neighbour search settings.
    pub neighbours: NeighbourSettings,
    /// Stop the run when the relative density error of a fluid particle exceeds this.
    pub density_error_limit: Option<f64>,
    /// The run-time monitors of the domain, the time step and the walls ([`crate::monitor`]),
    /// each on by default with the threshold [`Monitors::default`] documents.
    #[serde(default)]
    pub monitors: Monitors,
}

impl Physics {
    /// Weakly-compressible fluid without optional terms.
    pub fn new(dx: f64, rho0: f64, c0: f64) -> Self {
        Self {
            kernel: KernelKind::CubicSpline,
            dx,
            h_over_dx: 1.5,
            rho0,
            c0,
            gravity: Vec2::zeros(),
            viscosity: None,
            artificial_viscosity: None,
            density_diffusion: None,
            xsph: None,
            tensile_correction: None,
            surface: None,
            conduction: None,
            laser: None,
            losses: None,
            phase: None,
            shifting: None,
            barrier: None,
            time_step: TimeStepControl::default(),
            neighbours: NeighbourSettings::default(),
            density_error_limit: None,
            monitors: Monitors::default(),
        }
    }

    /// Smoothing length h (m).
    pub fn h(&self) -> f64 {
        self.h_over_dx * self.dx
    }
}

/// Dynamic viscosity for the viscous term of Eq. (4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Viscosity {
    /// One dynamic viscosity mu (Pa s) for every particle; the harmonic mean of Eq. (4)
    /// then equals mu.
    Constant {
        /// mu (Pa s).
        mu: f64,
    },
    /// A viscosity mu(T) of each particle's temperature (the mushy ramps of Tables 3-4);
    /// neighbours at different temperatures interact through the harmonic mean
    /// 2 mu_i mu_j / (mu_i + mu_j) of Eq. (4). A fixed neighbour (wall or solid) takes the
    /// fluid particle's own viscosity, so that the no-slip wall shears the liquid with the
    /// liquid's viscosity. Needs the temperature field.
    Temperature {
        /// mu(T) (Pa s), >= 0.
        mu: Property,
    },
}

impl Viscosity {
    /// The largest dynamic viscosity the model can produce (Pa s).
    pub fn max_mu(&self) -> f64 {
        match self {
            Self::Constant { mu } => *mu,
            Self::Temperature { mu } => mu.range().1,
        }
    }

    /// The temperature-dependent viscosity, if it is one.
    pub fn of_temperature(&self) -> Option<&Property> {
        match self {
            Self::Constant { .. } => None,
            Self::Temperature { mu } => Some(mu),
        }
    }
}

/// Monaghan's (1992) artificial viscosity Pi_ij = -alpha c0 h u_ij.r_ij / (rho_bar_ij (r_ij^2 + eta^2))
/// for approaching pairs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArtificialViscosity {
    /// alpha (dimensionless; 0.01-0.1 is usual).
    pub alpha: f64,
}

/// delta-SPH diffusive term of Molteni & Colagrossi (2009) as written in Eq. (6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DensityDiffusion {
    /// delta (dimensionless; 0.1 is the usual value).
    pub delta: f64,
    /// Which density difference is diffused.
    pub form: DiffusionForm,
}

impl DensityDiffusion {
    /// Eq. (6) as the paper writes it (Molteni & Colagrossi 2009).
    pub fn molteni_colagrossi(delta: f64) -> Self {
        Self {
            delta,
            form: DiffusionForm::MolteniColagrossi,
        }
    }

    /// Eq. (6) applied to the dynamic density (Fourtakas et al. 2019), for scenes with gravity.
    pub fn hydrostatic(delta: f64) -> Self {
        Self {
            delta,
            form: DiffusionForm::Hydrostatic,
        }
    }
}

/// The density difference of the delta-SPH term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiffusionForm {
    /// rho_i - rho_j (Eq. 6). Under gravity the hydrostatic density gradient makes this term
    /// non-zero at a free surface, where the support is one-sided: it lifts the top layer and
    /// sets off a slow spurious flow in a column at rest.
    MolteniColagrossi,
    /// (rho_i - rho_j) - (rho_i^H - rho_j^H), with the hydrostatic density of the linear
    /// equation of state rho^H_i - rho^H_j = rho0 g . r_ij / c0^2 (Fourtakas, Dominguez,
    /// Vacondio & Rogers 2019): zero for a column at rest, Eq. (6) without gravity.
    Hydrostatic,
}

/// XSPH: particles move with u_i + eps sum_j (m_j / rho_ij) (u_j - u_i) W_ij.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Xsph {
    /// eps (dimensionless; Monaghan uses 0.5).
    pub eps: f64,
}

/// Monaghan's artificial pressure R_ij f_ij^n with f_ij = W(r_ij) / W(dx).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TensileCorrection {
    /// epsilon for negative pressures (0.2 in ref. [43]).
    pub eps: f64,
    /// Exponent n (4 in ref. [43]).
    pub exponent: i32,
}

impl Default for TensileCorrection {
    fn default() -> Self {
        Self {
            eps: 0.2,
            exponent: 4,
        }
    }
}

/// Heat conduction by the SPH form of Eq. (40) (Cleary & Monaghan 1999) with the harmonic mean
/// 4 k_i k_j / (k_i + k_j) of the conductivities. Fluid particles exchange heat; walls are
/// adiabatic (they take no part in the sum and keep their temperature).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Conduction {
    /// Thermal conductivity k(T) (W/(m K)), >= 0.
    pub conductivity: Property,
    /// Specific heat capacity c_p(T) (J/(kg K)), > 0.
    pub heat_capacity: Property,
}

impl Conduction {
    /// Constant conductivity `k` (W/(m K)) and heat capacity `cp` (J/(kg K)).
    pub fn constant(k: f64, cp: f64) -> Self {
        Self {
            conductivity: Property::constant(k),
            heat_capacity: Property::constant(cp),
        }
    }

    /// An upper bound of the thermal diffusivity k / (rho c_p) (m^2/s) over every temperature,
    /// for densities of at least `rho_min` (the thermal limit of Eq. 48).
    pub fn max_diffusivity(&self, rho_min: f64) -> f64 {
        self.conductivity.range().1 / (rho_min * self.heat_capacity.range().0)
    }
}

/// The factors of Eq. (48): dt = min(c_a h/c0, c_s sqrt(rho h^3 / (2 pi sigma)),
/// c_v rho h^2 / mu, c_t rho c_p h^2 / k). The paper's values are the defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeStepControl {
    /// Acoustic factor (0.25).
    pub acoustic: f64,
    /// Capillary factor (0.25).
    pub capillary: f64,
    /// Viscous factor (0.125).
    pub viscous: f64,
    /// Thermal-diffusion factor (0.125).
    pub thermal: f64,
}

impl Default for TimeStepControl {
    fn default() -> Self {
        Self {
            acoustic: 0.25,
            capillary: 0.25,
            viscous: 0.125,
            thermal: 0.125,
        }
    }
}

/// Verlet-list settings: the list holds pairs closer than 2h (1 + skin) and is rebuilt when
/// a particle has moved more than half the skin since the last build.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NeighbourSettings {
    /// Skin as a fraction of the support radius 2h.
    pub skin: f64,
    /// Re-order the particle arrays by cell every this many list rebuilds (0: never).
    pub reorder_every: u32,
}

impl Default for NeighbourSettings {
    fn default() -> Self {
        Self {
            skin: 0.1,
            reorder_every: 10,
        }
    }
}

/// The run-time monitors beside the non-finite check and the density-error limit
/// ([`crate::monitor`]); `None` switches one off. Every one is on by default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Monitors {
    /// Fluid particles leaving the domain box.
    pub domain: Option<DomainMonitor>,
    /// The stable time step of Eq. (48) falling below a floor.
    pub time_step_floor: Option<TimeStepFloor>,
    /// A fluid particle closer to a wall particle than a fraction of dx.
    pub wall_penetration: Option<WallPenetration>,
}

impl Default for Monitors {
    fn default() -> Self {
        Self {
            domain: Some(DomainMonitor::default()),
            time_step_floor: Some(TimeStepFloor::default()),
            wall_penetration: Some(WallPenetration::default()),
        }
    }
}

/// The domain box: a fluid particle outside it (at a step end) is counted
/// ([`crate::simulation::RunCounters::outside_domain`]) and, with [`DomainAction::Stop`],
/// stops the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DomainMonitor {
    /// The box `[lo, hi]` (m); `None`: the bounding box of every initial particle (fluid and
    /// walls) grown on each side by `margin` times its larger side.
    pub bounds: Option<[Vec2; 2]>,
    /// The growth of the initial bounding box on each side, as a fraction of its larger side
    /// (default 0.5: the box is twice the scene's size; a drop that flies off or a jet through
    /// a wall leaves it, a splash inside a tank does not). Unused when `bounds` is set.
    pub margin: f64,
    /// What a particle outside does to the run (default: stop).
    pub action: DomainAction,
}

impl Default for DomainMonitor {
    fn default() -> Self {
        Self {
            bounds: None,
            margin: 0.5,
            action: DomainAction::Stop,
        }
    }
}

/// What a particle outside the domain box does to the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DomainAction {
    /// Stop with [`crate::SimulationError::LeftDomain`].
    Stop,
    /// Count the particles outside and go on.
    Continue,
}

/// The floor of the stable time step: the run stops when Eq. (48) allows less than
/// `max(fraction * dt_initial, absolute)`, dt_initial being the stable step of the first step.
/// The acoustic limit is fixed; the others fall with the lowest fluid density (capillary as
/// its square root, viscous and thermal linearly) or rise with sigma(T): with the default
/// fraction 0.1 the floor trips when the lowest density has fallen to 1 % of its start (a
/// capillary limit) or 10 % (viscous, thermal), long after a density-error limit would.
/// The steps shortened to land on an output time are not judged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeStepFloor {
    /// Fraction of the first step's stable dt (default 0.1).
    pub fraction: f64,
    /// Absolute floor (s) (default 0: none).
    pub absolute: f64,
}

impl Default for TimeStepFloor {
    fn default() -> Self {
        Self {
            fraction: 0.1,
            absolute: 0.0,
        }
    }
}

/// Wall penetration: a fluid particle closer than `fraction * dx` to a wall particle
/// ([`crate::particles::Kind::Wall`]; solid material is not a wall). A fluid particle next to
/// a wall starts dx from its first layer, whose centres lie dx/2 behind the wall's surface,
/// and the wall's pressure keeps it near there (a dam break's surge front comes to 0.49 dx);
/// within dx/4 (the default) of a first-layer centre it is at least dx/4 inside the wall. The distance is
/// found by the wall extrapolation ([`crate::boundary::extrapolate`]), which visits every
/// wall-fluid pair anyway, at the first evaluation of each step (the state the previous step
/// ended with).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallPenetration {
    /// The distance, as a fraction of dx, below which a fluid particle has penetrated
    /// (default 0.25).
    pub fraction: f64,
}

impl Default for WallPenetration {
    fn default() -> Self {
        Self { fraction: 0.25 }
    }
}
