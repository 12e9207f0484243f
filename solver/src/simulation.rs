//! A running simulation: particles, the physics they obey, and the buffers of the step.
//!
//! [`Simulation`] is an orchestrator: each stage below is a function of the module that its
//! physics names, called in this order. One step (Eqs. 44-47):
//! 1. neighbours: the Verlet list is rebuilt when some particle has moved more than half the
//!    skin since the last build (checked before each evaluation of the rates: the predictor
//!    and the step end record it as they move the particles, a separate pass checks after
//!    any other change); every few rebuilds the particle arrays are re-ordered by cell first;
//! 2. an evaluation of the rates ([`Simulation::compute_rates`]):
//!    - boundary: the fixed particles (walls, and solid material) take the pressure, density
//!      and no-slip velocity extrapolated from the fluid ([`crate::boundary`], Adami et al.);
//!    - records: the fluid records and, with heat transfer, the heat records
//!      ([`crate::thermal::pack`]);
//!    - the pair pass ([`crate::fluid::pair_pass`]): continuity, momentum, XSPH, tensile
//!      correction, the surface moments and conduction (Eq. 40) in one traversal of the pairs;
//!    - surface: detection, curvature, tension, Marangoni, recoil ([`crate::surface`]), added
//!      to the accelerations;
//!    - heat sources: the laser grid ([`crate::laser`]) and the surface losses
//!      ([`crate::losses`]), added to dh/dt, over the interval of time the rate is for;
//! 3. predictor (Eq. 44), a second evaluation at the half step, corrector and step end
//!    (Eqs. 45-47), the enthalpy with the same scheme ([`crate::thermal::EnthalpyStep`]) and
//!    the energy audit's books;
//! 4. phase change ([`crate::phase`]): kinds from the temperature, the damping of Eq. (56),
//!    the highest temperatures;
//! 5. monitor: non-finite state, a density error above the scene's limit or a fluid particle
//!    outside the domain box stops the run (the step end's summary answers them without a
//!    pass of its own); the time-step floor is checked before each step, the wall
//!    penetration after the step's first evaluation (the wall extrapolation finds each wall
//!    particle's nearest fluid particle as it visits the pairs) ([`crate::physics::Monitors`]).
//!
//! Every buffer is allocated when the simulation is built or sized by its first step; the
//! steps after it do not allocate (`tests/tests/allocation.rs` counts the allocations of the
//! steps of the bench scenes, rebuilds and re-orderings included). The neighbour blocks
//! and the cell grid keep a quarter of headroom, so only a list whose pairs, or a grid whose
//! cells, outgrow that reallocate. A step called from outside every rayon pool is handed to
//! the global pool through rayon's injector queue, which allocates one block per 63
//! hand-overs (crossbeam-deque's block size); a run inside `ThreadPool::install`, as the
//! harness runs, has none.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

use crate::Vec2;
use crate::boundary::{self, WallState};
use crate::fluid::{self, FluidPoint, FluidTerms, PassOutputs, Rates};
use crate::integrate::{self, DtLimit, StepBounds};
use crate::kernel::Kernel;
use crate::monitor::{self, SimulationError};
use crate::neighbours::{CellList, NeighbourList};
use crate::particles::{Kind, Particles, PermuteBuffers};
use crate::physics::{DomainAction, Physics};
use crate::shifting::{self, Shift};
use crate::surface::{DetectionSettings, SurfaceState};
use crate::thermal::{self, EnergyBalance, EnthalpyStep, HeatState};
use crate::with_kernel;

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Time step taken (s).
    pub dt: f64,
    /// Which limit of Eq. (48) set it.
    pub limit: DtLimit,
    /// Whether the neighbour list was rebuilt during the step.
    pub rebuilt: bool,
}

/// Counters over a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunCounters {
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Re-orderings of the particle arrays.
    pub reorders: u64,
    /// How many steps each limit of Eq. (48) governed, in the order of [`DtLimit::ALL`].
    pub limit_counts: [u64; 5],
    /// Pairs (counted from both ends) closer than the barrier's threshold, summed over every
    /// evaluation of the rates (Eqs. 54-55).
    pub barrier_pairs: u64,
    /// Evaluations in which at least one pair was closer than the barrier's threshold.
    pub barrier_evaluations: u64,
    /// The largest shift of any particle in any step (m), Eqs. (49)-(53).
    pub largest_shift: f64,
    /// Fluid particles outside the domain box at the last step end (the domain monitor,
    /// [`crate::physics::DomainMonitor`]; 0 when it is off).
    pub outside_domain: u64,
    /// The most fluid particles outside the domain box at any step end.
    pub max_outside_domain: u64,
    /// The smallest distance (m) between a fluid and a wall particle seen by the
    /// wall-penetration monitor at the start of any step; `None` before any fluid particle
    /// came within a wall particle's support, or with the monitor off.
    pub closest_wall_approach: Option<f64>,
}

/// Wall-clock time spent in each phase of the step, accumulated over the run (a profile a
/// user can read without a profiler; a handful of clock reads per step).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Neighbour-list checks, rebuilds and re-orderings.
    pub neighbours: Duration,
    /// Wall extrapolation and packing of the neighbour records.
    pub walls: Duration,
    /// The surface pipeline after its pass 1 (normals, detection, curvature, gradients, forces).
    pub surface: Duration,
    /// The fused fluid pair loop, with pass 1 of the surface pipeline (the moments) when the
    /// scene has surface physics.
    pub fluid: Duration,
    /// Heat transfer: packing the heat records, the laser grid and the losses (conduction
    /// itself is summed in the fluid pair loop), the enthalpy stepping and the phase change.
    pub thermal: Duration,
    /// Predictor, corrector and step end.
    pub integrate: Duration,
    /// Non-finite and density-error checks.
    pub monitor: Duration,
}

impl PhaseTimes {
    /// (name, seconds) of every phase, in step order.
    pub fn entries(&self) -> [(&'static str, f64); 7] {
        [
            ("neighbours", self.neighbours.as_secs_f64()),
            ("walls", self.walls.as_secs_f64()),
            ("surface", self.surface.as_secs_f64()),
            ("fluid", self.fluid.as_secs_f64()),
            ("thermal", self.thermal.as_secs_f64()),
            ("integrate", self.integrate.as_secs_f64()),
            ("monitor", self.monitor.as_secs_f64()),
        ]
    }
}

/// A simulation in progress.
#[derive(Debug)]
pub struct Simulation {
    particles: Particles,
    physics: Physics,
    kernel: Kernel,
    terms: FluidTerms,
    time: f64,
    counters: RunCounters,
    phases: PhaseTimes,
    search: CellList,
    permute_buffers: PermuteBuffers,
    neighbours: NeighbourList,
    built_at: Vec<Vec2>,
    /// Whether some particle has moved more than half the skin since the last build, when the
    /// last position update recorded it; `None` after any other change (a separate check).
    moved: Option<bool>,
    /// What the step end found while it updated every particle (finiteness, the lowest fluid
    /// density, the largest density error); `None` after any other change to the particles.
    summary: Option<StateSummary>,
    /// The fixed particles (walls and solid material), whose state the boundary extrapolates.
    fixed: Vec<u32>,
    /// The particles' kinds have changed since `fixed` was listed (a phase change).
    kinds_changed: bool,
    /// The particles were changed from outside (`particles_mut`): kinds, temperatures.
    changed_outside: bool,
    wall_state: Vec<WallState>,
    pos0: Vec<Vec2>,
    vel0: Vec<Vec2>,
    rho0: Vec<f64>,
    rates: Vec<Rates>,
    points: Vec<FluidPoint>,
    surface: Option<SurfaceState>,
    body_acc: Vec<Vec2>,
    /// Heat transfer's buffers and books, when conduction is on.
    heat: Option<HeatState>,
    /// The heat records when only a temperature-dependent viscosity reads them.
    viscosity_points: Vec<thermal::HeatPoint>,
    /// The mirror walls: (index of the wall, id of its partner, the held temperature of an
    /// image wall or NaN for a wall that copies its partner).
    mirrors: Vec<(u32, u32, f64)>,
    /// The index of every id (rebuilt with the list of fixed particles).
    index_of_id: Vec<u32>,
    /// The shifts of the step (Eqs. 49-53), when shifting is on.
    shifts: Vec<Shift>,
    last: Option<StepInfo>,
    /// The domain box `[lo, hi]` (m) of the domain monitor, fixed when the simulation is built.
    domain: Option<[Vec2; 2]>,
    /// The stable time step of the first step (s), for the time-step floor.
    initial_dt: Option<f64>,
}

/// Everything a run carries from one step to the next, and nothing else: the particles, the
/// physics, the time, the counters and phase times, the positions the neighbour list was
/// built at (the list itself is rebuilt from them), what the last step end recorded of the
/// state (its lowest density sets the next time step), the pending re-listing flags, the
/// last step, the energy audit's books, and the monitors' references fixed at the start (the
/// domain box, the initial time step). [`Simulation::state`] takes it,
/// [`Simulation::resume`] continues from it bitwise (what a checkpoint holds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimulationState {
    particles: Particles,
    physics: Physics,
    time: f64,
    counters: RunCounters,
    phases: PhaseTimes,
    built_at: Vec<Vec2>,
    summary: Option<StateSummary>,
    kinds_changed: bool,
    changed_outside: bool,
    last: Option<StepInfo>,
    heat: Option<HeatBooks>,
    domain: Option<[Vec2; 2]>,
    initial_dt: Option<f64>,
}

impl SimulationState {
    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The physics.
    pub fn physics(&self) -> &Physics {
        &self.physics
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.counters.steps
    }
}

/// The energy audit's books: what crossed the material's boundary since the start, and the
/// reference the stored enthalpy is measured from (both fixed by the initial state).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct HeatBooks {
    audit: thermal::EnergyAudit,
    h_ref: f64,
    stored_initial: f64,
}

impl Simulation {
    /// Builds a simulation; pressures are set from the densities by the equation of state.
    pub fn new(mut particles: Particles, physics: Physics) -> Result<Self, SimulationError> {
        validate(&particles, &physics)?;
        for i in 0..particles.len() {
            particles.pressure[i] = fluid::pressure(particles.rho[i], physics.rho0, physics.c0);
        }
        let heat = physics.conduction.as_ref().map(|c| {
            let curve = c.enthalpy_curve();
            if particles.enthalpy.is_none() {
                thermal::init_enthalpy(&mut particles, &curve);
            }
            if let Some(ph) = &physics.phase {
                if particles.max_temperature.is_none() {
                    particles.max_temperature = particles.temperature.clone();
                }
                ph.apply(&mut particles);
            }
            HeatState::new(curve, &particles)
        });
        let mut sim = Self::assemble(particles, physics, heat);
        sim.rebuild_neighbours(true);
        Ok(sim)
    }

    /// The state the run carries from one step to the next (what a checkpoint holds): see
    /// [`SimulationState`].
    pub fn state(&self) -> SimulationState {
        SimulationState {
            particles: self.particles.clone(),
            physics: self.physics.clone(),
            time: self.time,
            counters: self.counters.clone(),
            phases: self.phases.clone(),
            built_at: self.built_at.clone(),
            summary: self.summary,
            kinds_changed: self.kinds_changed,
            changed_outside: self.changed_outside,
            last: self.last,
            heat: self.heat.as_ref().map(|h| HeatBooks {
                audit: h.audit,
                h_ref: h.h_ref,
                stored_initial: h.stored_initial,
            }),
            domain: self.domain,
            initial_dt: self.initial_dt,
        }
    }

    /// Continues a run from its [`SimulationState`]: the steps that follow are bitwise those
    /// the run would have taken had it not stopped. The buffers of the step are allocated
    /// anew (each is written before it is read in a step); the neighbour list is built from
    /// the positions it was last built at, in the particles' current order, which gives the
    /// same pairs in the same order as the list the run held.
    pub fn resume(state: SimulationState) -> Result<Self, SimulationError> {
        let SimulationState {
            particles,
            physics,
            time,
            counters,
            phases,
            built_at,
            summary,
            kinds_changed,
            changed_outside,
            last,
            heat: books,
            domain,
            initial_dt,
        } = state;
        validate(&particles, &physics)?;
        let n = particles.len();
        let consistent = built_at.len() == n
            && particles.enthalpy.is_some() == physics.conduction.is_some()
            && books.is_some() == physics.conduction.is_some();
        if !consistent {
            return Err(SimulationError::InvalidScene(
                "the saved state is inconsistent: its positions at the last neighbour build, \
                 enthalpies or energy books do not match its particles and physics"
                    .into(),
            ));
        }
        let heat = physics.conduction.as_ref().zip(books).map(|(c, b)| {
            let mut h = HeatState::new(c.enthalpy_curve(), &particles);
            h.audit = b.audit;
            h.h_ref = b.h_ref;
            h.stored_initial = b.stored_initial;
            h
        });
        let mut sim = Self::assemble(particles, physics, heat);
        sim.time = time;
        sim.counters = counters;
        sim.phases = phases;
        sim.built_at = built_at;
        let radius = sim.kernel.support() + sim.skin();
        sim.search.build(&sim.built_at, radius, &mut sim.neighbours);
        sim.list_fixed();
        sim.summary = summary;
        sim.kinds_changed = kinds_changed;
        sim.changed_outside = changed_outside;
        sim.last = last;
        sim.domain = domain;
        sim.initial_dt = initial_dt;
        Ok(sim)
    }

    /// The simulation's buffers around `particles` (their pressures, enthalpies and kinds
    /// already set), before any neighbour list.
    fn assemble(particles: Particles, physics: Physics, heat: Option<HeatState>) -> Self {
        let kernel = Kernel::new(physics.kernel, physics.h());
        let terms = FluidTerms::new(&physics, kernel.w(physics.dx));
        let heat = heat.map(|mut h| {
            h.dirichlet.reserve(particles.len());
            h
        });
        let n = particles.len();
        let domain = physics.monitors.domain.as_ref().map(|d| {
            d.bounds.unwrap_or_else(|| {
                monitor::grown_bounding_box(&particles, d.margin, DOMAIN_MIN_MARGIN * physics.dx)
            })
        });
        Self {
            particles,
            kernel,
            terms,
            time: 0.0,
            counters: RunCounters::default(),
            phases: PhaseTimes::default(),
            search: CellList::new(),
            permute_buffers: PermuteBuffers::default(),
            neighbours: NeighbourList::default(),
            built_at: Vec::with_capacity(n),
            moved: None,
            summary: None,
            // Every particle could become fixed (solidify): the list never outgrows this.
            fixed: Vec::with_capacity(n),
            kinds_changed: false,
            changed_outside: false,
            wall_state: Vec::new(),
            pos0: vec![Vec2::zeros(); n],
            vel0: vec![Vec2::zeros(); n],
            rho0: vec![0.0; n],
            rates: vec![Rates::default(); n],
            points: Vec::with_capacity(n),
            surface: (physics.surface.is_some()
                || physics.losses.is_some()
                || physics.shifting.is_some())
            .then(SurfaceState::default),
            body_acc: if physics.surface.is_some() {
                vec![Vec2::zeros(); n]
            } else {
                Vec::new()
            },
            heat,
            viscosity_points: Vec::new(),
            mirrors: Vec::new(),
            index_of_id: Vec::with_capacity(n),
            shifts: Vec::new(),
            last: None,
            domain,
            initial_dt: None,
            physics,
        }
    }

    /// The particles (read only: the simulation owns their evolution).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Mutable access to the particles, for scenes that prescribe a state between steps.
    /// Changing positions is safe: the neighbour list is checked before every evaluation.
    ///
    /// With heat transfer on, the temperature is the field to change: before the next
    /// evaluation every material particle's enthalpy is set from its temperature again (and
    /// the kinds from the temperature, with a phase change), and the fixed particles are
    /// listed again.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.moved = None;
        self.summary = None;
        self.changed_outside = true;
        &mut self.particles
    }

    /// Heat transfer's state (buffers, the last evaluation's powers, the energy audit's
    /// books), when conduction is on.
    pub fn heat(&self) -> Option<&HeatState> {
        self.heat.as_ref()
    }

    /// The energy audit now: what the laser, the Dirichlet walls and the losses brought in
    /// or took since the start, against the change of the material's enthalpy.
    pub fn energy_balance(&self) -> Option<EnergyBalance> {
        self.heat.as_ref().map(|h| h.balance(&self.particles))
    }

    /// The physics.
    pub fn physics(&self) -> &Physics {
        &self.physics
    }

    /// The kernel.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The current neighbour list (pairs within the support plus the skin).
    pub fn neighbours(&self) -> &NeighbourList {
        &self.neighbours
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Run counters.
    pub fn counters(&self) -> &RunCounters {
        &self.counters
    }

    /// Time spent in each phase so far.
    pub fn phase_times(&self) -> &PhaseTimes {
        &self.phases
    }

    /// The surface pipeline's results of the last evaluation of the rates (at the half step
    /// of the last step), when surface physics is on. See [`Simulation::analyse_surface`].
    pub fn surface(&self) -> Option<&SurfaceState> {
        self.surface.as_ref()
    }

    /// Re-runs the surface pipeline at the current state (for output) and returns it.
    pub fn analyse_surface(&mut self) -> Option<&SurfaceState> {
        self.ensure_neighbours(false);
        if self.surface.is_some() {
            self.evaluate_rates(self.time, self.time, false);
        }
        self.surface.as_ref()
    }

    /// The last step, if any.
    pub fn last_step(&self) -> Option<StepInfo> {
        self.last
    }

    /// Bytes of heap memory held by particles and buffers.
    pub fn heap_bytes(&self) -> usize {
        let v2 = size_of::<Vec2>();
        self.particles.heap_bytes()
            + self.neighbours.heap_bytes()
            + self.search.heap_bytes()
            + self.permute_buffers.heap_bytes()
            + v2 * (self.built_at.capacity() + self.pos0.capacity() + self.vel0.capacity())
            + 8 * self.rho0.capacity()
            + size_of::<Rates>() * self.rates.capacity()
            + size_of::<FluidPoint>() * self.points.capacity()
            + size_of::<WallState>() * self.wall_state.capacity()
            + 4 * self.fixed.capacity()
            + v2 * self.body_acc.capacity()
            + size_of::<thermal::HeatPoint>() * self.viscosity_points.capacity()
            + self.heat.as_ref().map_or(0, |h| h.heap_bytes())
            + self.surface.as_ref().map_or(0, |s| s.heap_bytes())
    }

    /// The time step Eq. (48) allows now, and which limit sets it.
    pub fn stable_dt(&self) -> (f64, DtLimit) {
        let rho_min = match self.summary {
            Some(s) => s.rho_min,
            None => self
                .particles
                .rho
                .iter()
                .zip(&self.particles.kind)
                .filter(|(_, k)| **k == Kind::Fluid)
                .fold(f64::INFINITY, |a, (r, _)| a.min(*r)),
        };
        let bounds = StepBounds {
            rho_min: if rho_min.is_finite() {
                rho_min
            } else {
                self.physics.rho0
            },
            sigma_max: self.max_sigma(),
            mu_max: self.physics.viscosity.as_ref().map(|v| v.max_mu()),
            diffusivity_max: self
                .physics
                .conduction
                .as_ref()
                .map(|c| c.max_diffusivity(rho_min)),
        };
        integrate::time_step(&self.physics, &bounds)
    }

    /// The largest surface tension coefficient over the fluid (N/m) when surface tension is on,
    /// for the capillary limit of Eq. (48): sigma itself, or sigma(T) at the fluid's coldest or
    /// hottest temperature when sigma depends on T (a pass over the temperatures).
    fn max_sigma(&self) -> Option<f64> {
        let surface = self.physics.surface.as_ref()?;
        surface.tension.as_ref()?;
        let model = &surface.sigma;
        let Some(t) = self
            .particles
            .temperature
            .as_deref()
            .filter(|_| model.dsigma_dt != 0.0)
        else {
            return Some(model.sigma);
        };
        let (lo, hi) = t
            .iter()
            .zip(&self.particles.kind)
            .filter(|(_, k)| **k == Kind::Fluid)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (t, _)| {
                (lo.min(*t), hi.max(*t))
            });
        if !(lo <= hi) {
            return Some(model.sigma);
        }
        Some(model.at(Some(lo)).max(model.at(Some(hi))))
    }

    /// Advances by one step of the stable time step, shortened so as not to pass `t_stop`.
    pub fn step_until(&mut self, t_stop: f64) -> Result<StepInfo, SimulationError> {
        let (mut dt, mut limit) = self.stable_dt();
        self.check_time_step(dt, limit)?;
        let remaining = t_stop - self.time;
        if remaining <= dt {
            dt = remaining;
            limit = DtLimit::EndTime;
        }
        self.step_with(dt, limit)
    }

    /// Advances by one stable time step.
    pub fn step(&mut self) -> Result<StepInfo, SimulationError> {
        let (dt, limit) = self.stable_dt();
        self.check_time_step(dt, limit)?;
        self.step_with(dt, limit)
    }

    /// The domain box of the domain monitor `[lo, hi]` (m), when it is on.
    pub fn domain(&self) -> Option<[Vec2; 2]> {
        self.domain
    }

    /// The time-step floor (s) of [`crate::physics::TimeStepFloor`], once the first step has
    /// fixed the initial stable step.
    pub fn time_step_floor(&self) -> Option<f64> {
        let f = self.physics.monitors.time_step_floor.as_ref()?;
        Some((f.fraction * self.initial_dt?).max(f.absolute))
    }

    /// The time-step floor: the stable step `dt` (of limit `limit`) must not fall below
    /// `max(fraction * dt_initial, absolute)`; the first call records dt_initial.
    fn check_time_step(&mut self, dt: f64, limit: DtLimit) -> Result<(), SimulationError> {
        if self.physics.monitors.time_step_floor.is_none() {
            return Ok(());
        }
        if self.initial_dt.is_none() {
            self.initial_dt = Some(dt);
        }
        let floor = self.time_step_floor().unwrap_or(0.0);
        if dt >= floor {
            return Ok(());
        }
        let p = &self.particles;
        let index = monitor::lowest_density(p).unwrap_or(0);
        Err(SimulationError::TimeStepFloor {
            step: self.counters.steps,
            time: self.time,
            index,
            id: p.id[index],
            position: p.pos[index],
            rho: p.rho[index],
            dt,
            limit: limit.name(),
            floor,
        })
    }

    /// The wall-penetration monitor, from the nearest fluid particle of each wall particle
    /// that the wall extrapolation of the step's first evaluation found (the state the
    /// previous step ended with): records the closest approach, and stops the run when it is
    /// below the scene's fraction of dx.
    fn check_walls(&mut self) -> Result<(), SimulationError> {
        let Some(wp) = &self.physics.monitors.wall_penetration else {
            return Ok(());
        };
        let p = &self.particles;
        // (r2, fluid, wall): the smallest r2, then the lowest fluid index, then wall index.
        let better = |a: (f64, u32, u32), b: (f64, u32, u32)| {
            if b.0 < a.0 || (b.0 == a.0 && (b.1, b.2) < (a.1, a.2)) {
                b
            } else {
                a
            }
        };
        let Some((r2, fluid, wall)) = self
            .wall_state
            .par_iter()
            .zip(self.fixed.par_iter())
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .filter(|(s, w)| p.kind[**w as usize] == Kind::Wall && s.nearest != u32::MAX)
            .map(|(s, w)| (s.nearest_r2, s.nearest, *w))
            .reduce_with(better)
        else {
            return Ok(());
        };
        let distance = r2.sqrt();
        let closest = &mut self.counters.closest_wall_approach;
        *closest = Some(closest.map_or(distance, |c| c.min(distance)));
        let limit = wp.fraction * self.physics.dx;
        if distance >= limit {
            return Ok(());
        }
        let (f, w) = (fluid as usize, wall as usize);
        Err(SimulationError::WallPenetration {
            step: self.counters.steps,
            time: self.time,
            index: f,
            id: p.id[f],
            position: p.pos[f],
            wall_id: p.id[w],
            wall_position: p.pos[w],
            distance,
            limit,
        })
    }

    /// Runs the step on a worker of the current rayon pool (the global pool when called from
    /// outside every pool): a caller outside the pool hands the step over once, instead of
    /// waiting for the workers at each of the step's parallel loops.
    fn step_with(&mut self, dt: f64, limit: DtLimit) -> Result<StepInfo, SimulationError> {
        rayon::scope(|_| self.step_in_pool(dt, limit))
    }

    fn step_in_pool(&mut self, dt: f64, limit: DtLimit) -> Result<StepInfo, SimulationError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimulationError::InvalidScene(format!(
                "time step {dt:e} s is not positive and finite"
            )));
        }
        let rebuilds_before = self.counters.rebuilds;
        self.apply_outside_changes();
        self.ensure_neighbours(true);
        let t0 = self.time;

        // Predictor (Eq. 44), with the rates at t^n (the heat sources' over the half step it
        // applies them for); it saves q^n as it goes.
        self.evaluate_rates(t0, t0 + 0.5 * dt, false);
        let t = Instant::now();
        let walls = self.check_walls();
        self.phases.monitor += t.elapsed();
        walls?;
        let t = Instant::now();
        self.predict(dt);
        self.phases.integrate += t.elapsed();
        // Corrector (Eq. 45), with the rates at t^{n+1/2} (the heat sources' over the whole
        // step), and the step end (Eq. 46-47).
        self.ensure_neighbours(false);
        self.evaluate_rates(t0, t0 + dt, true);
        let t = Instant::now();
        self.compute_shifts();
        self.correct_and_finish(dt);
        self.phases.integrate += t.elapsed();
        self.change_phase();
        if let Some(s) = self.summary {
            self.counters.outside_domain = s.outside;
            self.counters.max_outside_domain = self.counters.max_outside_domain.max(s.outside);
        }

        self.time += dt;
        self.counters.steps += 1;
        self.counters.limit_counts[DtLimit::ALL.iter().position(|l| *l == limit).unwrap_or(0)] += 1;
        let info = StepInfo {
            dt,
            limit,
            rebuilt: self.counters.rebuilds != rebuilds_before,
        };
        self.last = Some(info);
        let t = Instant::now();
        let checked = self.check();
        self.phases.monitor += t.elapsed();
        checked?;
        Ok(info)
    }

    /// Checks the state: non-finite values, then the density error limit, then (with
    /// [`crate::physics::DomainAction::Stop`]) the domain box.
    /// After a step the step end's summary answers each in the common case (all finite, the
    /// error under the limit, nobody outside); only a failure, or a state changed since,
    /// searches the particles. (The time-step floor is checked before a step, the wall
    /// penetration at its first evaluation.)
    pub fn check(&self) -> Result<(), SimulationError> {
        let p = &self.particles;
        let summary = self.summary;
        if !summary.is_some_and(|s| s.finite)
            && let Some((index, quantity)) = monitor::first_non_finite(p)
        {
            return Err(SimulationError::NonFinite {
                step: self.counters.steps,
                time: self.time,
                index,
                id: p.id[index],
                position: p.pos[index],
                quantity,
            });
        }
        if let Some(limit) = self.physics.density_error_limit
            && !summary.is_some_and(|s| s.max_density_error <= limit)
            && let Some((index, value)) = monitor::max_density_error(p, self.physics.rho0)
            && value > limit
        {
            return Err(SimulationError::DensityError {
                step: self.counters.steps,
                time: self.time,
                index,
                id: p.id[index],
                position: p.pos[index],
                value,
                limit,
            });
        }
        if let (Some(d), Some(bounds)) = (&self.physics.monitors.domain, &self.domain)
            && d.action == DomainAction::Stop
            && summary.is_none_or(|s| s.outside != 0)
            && let (outside, Some(index)) = monitor::outside_domain(p, bounds)
        {
            return Err(SimulationError::LeftDomain {
                step: self.counters.steps,
                time: self.time,
                index,
                id: p.id[index],
                position: p.pos[index],
                bounds: *bounds,
                outside,
            });
        }
        Ok(())
    }

    fn skin(&self) -> f64 {
        self.physics.neighbours.skin * self.kernel.support()
    }

    fn ensure_neighbours(&mut self, may_reorder: bool) {
        let t = Instant::now();
        self.check_and_rebuild(may_reorder);
        self.phases.neighbours += t.elapsed();
    }

    fn check_and_rebuild(&mut self, may_reorder: bool) {
        let moved = match self.moved {
            Some(m) => m,
            None => {
                let half_skin2 = self.half_skin2();
                self.particles
                    .pos
                    .par_iter()
                    .zip(self.built_at.par_iter())
                    .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
                    .any(|(p, b)| moved_too_far(*p, *b, half_skin2))
            }
        };
        if moved {
            self.rebuild_neighbours(may_reorder);
        }
    }

    /// (half the skin)^2 (m^2): the displacement since the last build that calls a rebuild.
    fn half_skin2(&self) -> f64 {
        (0.5 * self.skin()).powi(2)
    }

    fn rebuild_neighbours(&mut self, may_reorder: bool) {
        let radius = self.kernel.support() + self.skin();
        let every = self.physics.neighbours.reorder_every as u64;
        if may_reorder && every > 0 && self.counters.rebuilds.is_multiple_of(every) {
            let order = self.search.cell_order(&self.particles.pos, radius);
            self.particles
                .permute_with(order, &mut self.permute_buffers);
            self.counters.reorders += 1;
        }
        self.search
            .build(&self.particles.pos, radius, &mut self.neighbours);
        self.built_at.clear();
        self.built_at.extend_from_slice(&self.particles.pos);
        self.moved = Some(false);
        self.list_fixed();
        self.counters.rebuilds += 1;
    }

    /// Lists the fixed particles (walls, solids) and the Dirichlet walls (their indices change
    /// with a re-ordering, the set with a phase change).
    fn list_fixed(&mut self) {
        let p = &self.particles;
        self.fixed.clear();
        self.fixed
            .extend((0..p.len() as u32).filter(|&i| p.kind[i as usize].is_fixed()));
        if let Some(h) = &mut self.heat {
            h.dirichlet.clear();
            h.dirichlet
                .extend((0..p.len() as u32).filter(|&i| p.is_dirichlet(i as usize)));
        }
        if let Some(m) = &p.mirror {
            self.mirrors.clear();
            let held = |i: usize| p.image_held.as_ref().map_or(f64::NAN, |h| h[i]);
            self.mirrors.extend(
                m.iter()
                    .enumerate()
                    .filter(|(_, id)| **id != u32::MAX)
                    .map(|(i, id)| (i as u32, *id, held(i))),
            );
            self.index_of_id.clear();
            self.index_of_id.resize(p.len(), u32::MAX);
            for (i, id) in p.id.iter().enumerate() {
                self.index_of_id[*id as usize] = i as u32;
            }
        }
        self.kinds_changed = false;
    }

    /// Mirror walls take their partner's temperature (a plane of symmetry), image walls its
    /// antisymmetric image about their held temperature (a held plane).
    fn update_mirrors(&mut self) {
        if self.mirrors.is_empty() {
            return;
        }
        let t = self
            .particles
            .temperature
            .as_mut()
            .expect("mirror walls copy a temperature");
        for &(w, id, held) in &self.mirrors {
            let partner = t[self.index_of_id[id as usize] as usize];
            t[w as usize] = if held.is_nan() {
                partner
            } else {
                2.0 * held - partner
            };
        }
    }

    /// After `particles_mut`: the enthalpy from the temperature, the kinds from the
    /// temperature (with a phase change), the fixed particles listed again.
    fn apply_outside_changes(&mut self) {
        if !self.changed_outside {
            return;
        }
        self.changed_outside = false;
        if let Some(h) = &self.heat {
            let curve = &h.curve;
            let p = &mut self.particles;
            if let (Some(t), Some(e)) = (&p.temperature, &mut p.enthalpy) {
                for i in 0..t.len() {
                    if p.kind[i].is_material() {
                        e[i] = curve.enthalpy(t[i]);
                    }
                }
            }
            if let Some(ph) = &self.physics.phase {
                ph.apply(&mut self.particles);
            }
        }
        self.list_fixed();
    }

    /// Evaluates the rates at the current state without stepping (for tests and probes).
    /// The heat sources are taken at the current instant.
    pub fn compute_rates(&mut self) -> &[Rates] {
        self.apply_outside_changes();
        self.ensure_neighbours(false);
        self.evaluate_rates(self.time, self.time, false);
        &self.rates
    }

    /// One evaluation of every rate at the current state; the heat sources are averaged over
    /// [t0, t1] (the interval the rate will be applied over) and, with `book`, their powers are
    /// summed for the energy audit.
    fn evaluate_rates(&mut self, t0: f64, t1: f64, book: bool) {
        if self.kinds_changed {
            self.list_fixed();
        }
        self.extrapolate_fixed();
        self.update_mirrors();
        self.pack_records();
        self.pair_pass();
        self.surface_forces();
        self.barrier_forces();
        self.heat_sources(t0, t1, book);
    }

    /// Eqs. (54)-(55): the barrier accelerations added to the fluid's, and the close pairs
    /// counted.
    fn barrier_forces(&mut self) {
        let Some(b) = &self.physics.barrier else {
            return;
        };
        let t = Instant::now();
        self.body_acc.clear();
        self.body_acc.resize(self.particles.len(), Vec2::zeros());
        let close = shifting::barrier_accelerations(
            b,
            self.physics.dx,
            self.physics.h(),
            &self.particles,
            &self.neighbours,
            &mut self.body_acc,
        );
        if close > 0 {
            self.counters.barrier_pairs += close as u64;
            self.counters.barrier_evaluations += 1;
            self.rates
                .par_iter_mut()
                .zip(self.body_acc.par_iter())
                .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
                .for_each(|(r, a)| r.acc += *a);
        }
        self.phases.fluid += t.elapsed();
    }

    /// Eqs. (49)-(53) at the state of the corrector's evaluation (t^{n+1/2}, Eq. 47), with the
    /// surface set that evaluation detected.
    fn compute_shifts(&mut self) {
        let Some(settings) = &self.physics.shifting else {
            return;
        };
        let class = &self
            .surface
            .as_ref()
            .expect("shifting keeps a surface state")
            .class;
        with_kernel!(self.kernel, |k| {
            shifting::shifts(
                &k,
                settings,
                self.physics.dx,
                self.physics.rho0,
                &self.particles,
                class,
                &self.neighbours,
                self.physics.phase.as_ref(),
                &mut self.shifts,
            )
        });
    }

    /// Boundary: the pressure, density and no-slip velocity of every fixed particle (wall or
    /// solid) extrapolated from the fluid (Adami et al. 2012).
    fn extrapolate_fixed(&mut self) {
        let t = Instant::now();
        let physics = &self.physics;
        with_kernel!(self.kernel, |k| {
            boundary::extrapolate(
                &k,
                &self.particles,
                &self.neighbours,
                &self.fixed,
                physics.gravity,
                physics.rho0,
                physics.c0,
                &mut self.wall_state,
            );
        });
        for (s, &w) in self.wall_state.iter().zip(&self.fixed) {
            self.particles.pressure[w as usize] = s.pressure;
            self.particles.rho[w as usize] = s.rho;
        }
        self.phases.walls += t.elapsed();
    }

    /// The records the pair pass reads: the fluid records (fixed particles with their no-slip
    /// velocity for the viscous term) and the heat records.
    fn pack_records(&mut self) {
        let t = Instant::now();
        fluid::pack(&self.particles, &mut self.points);
        if self.physics.viscosity.is_some() {
            for (s, &w) in self.wall_state.iter().zip(&self.fixed) {
                self.points[w as usize].visc_vel = s.ghost_vel;
            }
        }
        self.phases.walls += t.elapsed();
        let viscosity = self
            .physics
            .viscosity
            .as_ref()
            .and_then(|v| v.of_temperature());
        let t = Instant::now();
        match (&self.physics.conduction, &mut self.heat) {
            (Some(c), Some(h)) => {
                thermal::pack(
                    &self.particles,
                    Some(&c.conductivity),
                    viscosity,
                    &mut h.points,
                );
            }
            _ => {
                if viscosity.is_some() {
                    thermal::pack(&self.particles, None, viscosity, &mut self.viscosity_points);
                }
            }
        }
        self.phases.thermal += t.elapsed();
    }

    /// The fused pair pass: the fluid rates, the surface moments when a surface stage needs
    /// them, and conduction when heat transfer is on.
    fn pair_pass(&mut self) {
        let t = Instant::now();
        let terms = self.terms;
        let (heat_points, heat_rate) = match &mut self.heat {
            Some(h) => (Some(h.points.as_slice()), Some(&mut h.rate)),
            None => (
                (!self.viscosity_points.is_empty()).then_some(self.viscosity_points.as_slice()),
                None,
            ),
        };
        let extra = PassOutputs {
            moments: self.surface.as_mut().map(|s| &mut s.moments),
            heat_rate,
        };
        with_kernel!(self.kernel, |k| {
            fluid::pair_pass(
                &k,
                &terms,
                &self.points,
                heat_points,
                &self.neighbours,
                None,
                &mut self.rates,
                extra,
            );
        });
        self.phases.fluid += t.elapsed();
    }

    /// Surface: detection (when a scheme or the losses need the surface set), then the
    /// surface forces added to the fluid's accelerations (the same additions in the same order
    /// as a body force inside the pass).
    fn surface_forces(&mut self) {
        let Some(state) = &mut self.surface else {
            return;
        };
        let t = Instant::now();
        let physics = &self.physics;
        let default_detection = DetectionSettings::default();
        let detection = match &physics.surface {
            Some(sp)
                if sp.needs_detection()
                    || physics.losses.is_some()
                    || physics.shifting.is_some() =>
            {
                Some(&sp.detection)
            }
            Some(_) => None,
            None => Some(&default_detection),
        };
        with_kernel!(self.kernel, |k| {
            state.classify_from_moments(&k, &self.particles, &self.neighbours, detection)
        });
        if let Some(sp) = &physics.surface {
            self.body_acc.fill(Vec2::zeros());
            with_kernel!(self.kernel, |k| {
                state.apply_forces(
                    &k,
                    &self.particles,
                    &self.neighbours,
                    sp,
                    &mut self.body_acc,
                )
            });
            self.rates
                .par_iter_mut()
                .zip(self.body_acc.par_iter())
                .zip(self.particles.kind.par_iter())
                .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
                .for_each(|((r, b), k)| {
                    if *k == Kind::Fluid {
                        r.acc += *b;
                    }
                });
        }
        self.phases.surface += t.elapsed();
    }

    /// Heat sources: the laser's power over [t0, t1] into the columns' topmost particles, the
    /// surface losses; with `book`, the evaluation's total powers for the audit.
    fn heat_sources(&mut self, t0: f64, t1: f64, book: bool) {
        let Some(h) = &mut self.heat else {
            return;
        };
        let t = Instant::now();
        let physics = &self.physics;
        let laser = match &physics.laser {
            Some(l) => l.absorb(&self.particles, t0, t1, &mut h.absorption, &mut h.rate),
            None => (0.0, 0.0),
        };
        if let (Some(losses), Some(s)) = (&physics.losses, &self.surface) {
            losses.apply(
                &self.particles,
                &s.class,
                physics.rho0,
                physics.dx,
                &mut h.losses,
                &mut h.rate,
            );
        }
        if book {
            h.sum_powers(&self.particles, laser);
        }
        self.phases.thermal += t.elapsed();
    }

    /// Predictor (Eq. 44): q^{n+1/2} = q^n + dt/2 rate(q^n); positions move with u^n plus
    /// XSPH. It first saves the state q^n it starts from (for the corrector and Eq. 46-47), and
    /// records whether a particle has moved too far from where the list was built.
    fn predict(&mut self, dt: f64) {
        let half = 0.5 * dt;
        let (rho0, c0) = (self.physics.rho0, self.physics.c0);
        let half_skin2 = self.half_skin2();
        let p = &mut self.particles;
        let moved = p
            .pos
            .par_iter_mut()
            .zip(p.vel.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.pressure.par_iter_mut())
            .zip(p.kind.par_iter())
            .zip(self.rates.par_iter())
            .zip(
                self.pos0
                    .par_iter_mut()
                    .zip(self.vel0.par_iter_mut())
                    .zip(self.rho0.par_iter_mut()),
            )
            .zip(self.built_at.par_iter())
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .map(|(((((((x, u), r), pr), k), rt), ((x0, u0), r0)), b)| {
                (*x0, *u0, *r0) = (*x, *u, *r);
                if *k == Kind::Fluid {
                    *x = *x0 + (*u0 + rt.xsph) * half;
                    *u = *u0 + rt.acc * half;
                    *r = *r0 + rt.drho * half;
                    *pr = fluid::pressure(*r, rho0, c0);
                }
                moved_too_far(*x, *b, half_skin2)
            })
            .reduce(|| false, |a, b| a | b);
        if let Some(h) = &mut self.heat {
            let step = EnthalpyStep {
                curve: &h.curve,
                rate: &h.rate,
            };
            step.predict(p, &mut h.h0, half);
        }
        self.moved = Some(moved);
        self.summary = None;
    }

    /// Corrector (Eq. 45) and step end (Eq. 46-47) in one loop: q^{n+1/2} = q^n + dt/2
    /// rate(q^{n+1/2}), positions moving with the corrected u^{n+1/2} plus XSPH, then
    /// q^{n+1} = 2 q^{n+1/2} - q^n, then, with shifting on, Eq. (47)'s dr of the step and the
    /// Taylor correction of density, velocity and enthalpy ([`shifting::Shift::carry`]).
    /// Records, as reductions in the same loop, whether a particle has moved too far from
    /// where the list was built, the state's summary (finiteness, lowest fluid density,
    /// largest density error) that the time step and the check after the step read instead of
    /// passes of their own, and the largest shift.
    fn correct_and_finish(&mut self, dt: f64) {
        let half = 0.5 * dt;
        let (rho0, c0) = (self.physics.rho0, self.physics.c0);
        let half_skin2 = self.half_skin2();
        let shifting = self.physics.shifting.as_ref();
        let taylor = shifting.is_some_and(|s| s.taylor_correction);
        let shifts = shifting.map(|_| self.shifts.as_slice());
        let domain = self.domain.as_ref();
        let p = &mut self.particles;
        let (moved, summary, largest) = p
            .pos
            .par_iter_mut()
            .zip(p.vel.par_iter_mut())
            .zip(p.rho.par_iter_mut())
            .zip(p.pressure.par_iter_mut())
            .zip(p.kind.par_iter())
            .zip(self.rates.par_iter())
            .zip(
                self.pos0
                    .par_iter()
                    .zip(self.vel0.par_iter())
                    .zip(self.rho0.par_iter()),
            )
            .zip(self.built_at.par_iter())
            .enumerate()
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .map(|(i, (((((((x, u), r), pr), k), rt), ((x0, u0), r0)), b))| {
                let mut s = StateSummary::EMPTY;
                let mut shift = 0.0;
                if *k == Kind::Fluid {
                    let u_half = *u0 + rt.acc * half;
                    let x_half = *x0 + (u_half + rt.xsph) * half;
                    let r_half = *r0 + rt.drho * half;
                    *x = 2.0 * x_half - *x0;
                    *u = 2.0 * u_half - *u0;
                    *r = 2.0 * r_half - *r0;
                    if let (Some(v), Some(settings)) = (shifts, shifting) {
                        let sh = &v[i];
                        sh.carry(settings, x, u, r);
                        shift = sh.dr.norm();
                    }
                    *pr = fluid::pressure(*r, rho0, c0);
                    s = StateSummary::of_fluid(*x, *u, *r, rho0, domain);
                }
                (moved_too_far(*x, *b, half_skin2), s, shift)
            })
            .reduce(
                || (false, StateSummary::EMPTY, 0.0f64),
                |a, b| (a.0 | b.0, a.1.merge(b.1), a.2.max(b.2)),
            );
        self.counters.largest_shift = self.counters.largest_shift.max(largest);
        let mut summary = summary;
        if let Some(h) = &mut self.heat {
            let step = EnthalpyStep {
                curve: &h.curve,
                rate: &h.rate,
            };
            summary.finite &= step.correct(p, &h.h0, half, shifts.filter(|_| taylor));
            let powers = h.powers;
            h.audit.add(&powers, dt);
        }
        self.moved = Some(moved);
        self.summary = Some(summary);
    }

    /// Phase change at the step end ([`crate::phase`]): kinds from the new temperatures, the
    /// damping of Eq. (56), the highest temperatures. A change of kind lists the fixed
    /// particles again before the next evaluation.
    fn change_phase(&mut self) {
        let Some(ph) = &self.physics.phase else {
            return;
        };
        let t = Instant::now();
        if ph.apply(&mut self.particles) {
            self.kinds_changed = true;
        }
        self.phases.thermal += t.elapsed();
    }
}

/// What the step end records of the fluid state as it updates it. Every field is a reduction
/// that does not depend on the order (and, or, min, max), so it does not depend on the split.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct StateSummary {
    /// Every fluid position, velocity and density is finite, and the temperature when
    /// conduction steps it. (Otherwise the temperature changes only through
    /// [`Simulation::particles_mut`], which drops the summary.)
    finite: bool,
    /// The lowest fluid density (kg/m^3), for the time step.
    rho_min: f64,
    /// The largest |rho - rho0| / rho0 over fluid particles (NaN-free when `finite`).
    max_density_error: f64,
    /// Fluid particles outside the domain box (a sum of integers: exact in any order).
    outside: u64,
}

impl StateSummary {
    const EMPTY: Self = Self {
        finite: true,
        rho_min: f64::INFINITY,
        max_density_error: 0.0,
        outside: 0,
    };

    #[inline]
    fn of_fluid(x: Vec2, u: Vec2, rho: f64, rho0: f64, domain: Option<&[Vec2; 2]>) -> Self {
        Self {
            finite: x.x.is_finite()
                && x.y.is_finite()
                && u.x.is_finite()
                && u.y.is_finite()
                && rho.is_finite(),
            rho_min: rho,
            max_density_error: ((rho - rho0) / rho0).abs(),
            outside: domain.is_some_and(|b| !monitor::inside(x, b)) as u64,
        }
    }

    #[inline]
    fn merge(self, o: Self) -> Self {
        Self {
            finite: self.finite & o.finite,
            rho_min: self.rho_min.min(o.rho_min),
            max_density_error: self.max_density_error.max(o.max_density_error),
            outside: self.outside + o.outside,
        }
    }
}

/// The least growth of the default domain box on each side, in dx (a scene of a few
/// particles, or of one point, still gets a box).
const DOMAIN_MIN_MARGIN: f64 = 10.0;

/// True when `x` is more than half the skin (`half_skin2` its square) from `built_at`, or not
/// finite: the neighbour list must be rebuilt.
#[inline]
fn moved_too_far(x: Vec2, built_at: Vec2, half_skin2: f64) -> bool {
    (x - built_at).norm_squared() > half_skin2 || !(x.x.is_finite() && x.y.is_finite())
}

/// What a laser must satisfy: alpha in [0, 1], a grid of at least one column of positive
/// width, a beam of positive size and power, a finite speed.
fn validate_laser(l: &crate::laser::Laser) -> Result<(), String> {
    use crate::laser::Beam;
    if !(l.absorptivity >= 0.0 && l.absorptivity <= 1.0) {
        return Err(format!("absorptivity {} must be in [0, 1]", l.absorptivity));
    }
    if !(l.grid.width > 0.0
        && l.grid.width.is_finite()
        && l.grid.columns > 0
        && l.grid.x_min.is_finite())
    {
        return Err(format!(
            "the grid needs a positive column width (got {} m) and at least one column (got {})",
            l.grid.width, l.grid.columns
        ));
    }
    let (start, end) = l.beam.on_interval();
    if !(start.is_finite() && end >= start) {
        return Err(format!(
            "the beam is on from {start} s to {end} s: it must end after it starts"
        ));
    }
    let ok = match l.beam {
        Beam::Pulse {
            energy,
            duration,
            centre,
            radius,
            ..
        } => energy >= 0.0 && duration > 0.0 && radius > 0.0 && centre.is_finite(),
        Beam::Moving {
            power,
            radius,
            x0,
            speed,
            ..
        } => power >= 0.0 && radius > 0.0 && x0.is_finite() && speed.is_finite(),
        Beam::Uniform { intensity, .. } => intensity.is_finite() && intensity >= 0.0,
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "beam {:?}: energy or power >= 0, radius and duration > 0, finite",
            l.beam
        ))
    }
}

fn validate(particles: &Particles, physics: &Physics) -> Result<(), SimulationError> {
    let bad = |msg: String| Err(SimulationError::InvalidScene(msg));
    if !(physics.dx > 0.0 && physics.dx.is_finite()) {
        return bad(format!("dx = {} m must be positive and finite", physics.dx));
    }
    if !(physics.h_over_dx > 0.0) {
        return bad(format!("h/dx = {} must be positive", physics.h_over_dx));
    }
    if !(physics.rho0 > 0.0 && physics.c0 > 0.0) {
        return bad(format!(
            "rho0 = {} kg/m^3 and c0 = {} m/s must be positive",
            physics.rho0, physics.c0
        ));
    }
    let m = &physics.monitors;
    if let Some(d) = &m.domain {
        if !(d.margin >= 0.0 && d.margin.is_finite()) {
            return bad(format!(
                "domain monitor: margin {} must be >= 0 and finite",
                d.margin
            ));
        }
        if let Some([lo, hi]) = d.bounds
            && !(lo.x < hi.x && lo.y < hi.y && lo.iter().chain(hi.iter()).all(|v| v.is_finite()))
        {
            return bad(format!(
                "domain monitor: the box [{lo:?}, {hi:?}] must have lo < hi, finite"
            ));
        }
    }
    if let Some(f) = &m.time_step_floor
        && !(f.fraction >= 0.0 && f.fraction < 1.0 && f.absolute >= 0.0 && f.absolute.is_finite())
    {
        return bad(format!(
            "time-step floor: fraction {} must be in [0, 1) and absolute {} s >= 0",
            f.fraction, f.absolute
        ));
    }
    if let Some(w) = &m.wall_penetration
        && !(w.fraction >= 0.0 && w.fraction < 1.0)
    {
        return bad(format!(
            "wall-penetration monitor: fraction {} of dx must be in [0, 1)",
            w.fraction
        ));
    }
    if !(physics.neighbours.skin >= 0.0) {
        return bad(format!(
            "neighbour skin {} must be >= 0",
            physics.neighbours.skin
        ));
    }
    if physics
        .surface
        .as_ref()
        .is_some_and(|s| s.needs_temperature())
        && particles.temperature.is_none()
    {
        return bad(
            "the Marangoni force and the recoil pressure read the temperature, and the \
             particles have none (Particles::enable_temperature)"
                .into(),
        );
    }
    if let Some(c) = &physics.conduction {
        if particles.temperature.is_none() {
            return bad(
                "heat conduction steps the temperature, and the particles have none \
                 (Particles::enable_temperature)"
                    .into(),
            );
        }
        let (k_min, _) = c.conductivity.range();
        let (cp_min, _) = c.heat_capacity.range();
        if !(k_min >= 0.0) {
            return bad(format!(
                "conductivity {k_min} W/(m K) somewhere in its table: it must be >= 0"
            ));
        }
        if !(cp_min > 0.0) {
            return bad(format!(
                "heat capacity {cp_min} J/(kg K) somewhere in its table: it must be > 0"
            ));
        }
    }
    let needs_heat = [
        (physics.laser.is_some(), "the laser"),
        (physics.losses.is_some(), "the surface losses"),
        (physics.phase.is_some(), "the phase change"),
    ];
    for (on, what) in needs_heat {
        if on && physics.conduction.is_none() {
            return bad(format!(
                "{what} acts through the enthalpy: switch heat transfer (Physics::conduction) on"
            ));
        }
    }
    if let Some(mu) = physics.viscosity.as_ref().and_then(|v| v.of_temperature()) {
        if particles.temperature.is_none() {
            return bad(
                "the viscosity depends on the temperature, and the particles have none \
                 (Particles::enable_temperature)"
                    .into(),
            );
        }
        if !(mu.range().0 >= 0.0) {
            return bad(format!(
                "viscosity {} Pa s somewhere in its table: it must be >= 0",
                mu.range().0
            ));
        }
    }
    if let Some(l) = &physics.laser {
        validate_laser(l).map_err(|m| SimulationError::InvalidScene(format!("laser: {m}")))?;
    }
    if let Some(ph) = &physics.phase {
        if !(ph.solidus < ph.liquidus && ph.solidus > 0.0) {
            return bad(format!(
                "phase change: the solidus {} K must be above 0 K and below the liquidus {} K",
                ph.solidus, ph.liquidus
            ));
        }
        if !(ph.damping >= 0.0) {
            return bad(format!("phase change: damping {} must be >= 0", ph.damping));
        }
    }
    if let Some(l) = &physics.losses {
        if !(l.emissivity >= 0.0 && l.emissivity <= 1.0 && l.convection_coefficient >= 0.0) {
            return bad(format!(
                "losses: emissivity {} must be in [0, 1] and h_c {} W/(m^2 K) >= 0",
                l.emissivity, l.convection_coefficient
            ));
        }
        if !(l.ambient_temperature > 0.0) {
            return bad(format!(
                "losses: ambient temperature {} K must be positive",
                l.ambient_temperature
            ));
        }
    }
    if let Some(m) = &particles.mirror {
        if m.len() != particles.len() {
            return bad("the mirror ids must have one entry per particle".into());
        }
        let index = particles.index_of_id();
        for (i, &id) in m.iter().enumerate() {
            if id == u32::MAX {
                continue;
            }
            let partner = index.get(id as usize).filter(|j| **j != usize::MAX);
            let ok = particles.is_dirichlet(i)
                && partner.is_some_and(|&j| particles.kind[j].is_material());
            if !ok {
                return bad(format!(
                    "particle {i} mirrors id {id}: a mirror must be a Dirichlet wall and copy a \
                     fluid or solid particle"
                ));
            }
        }
    }
    if let Some(h) = &particles.image_held {
        if h.len() != particles.len() {
            return bad("the image temperatures must have one entry per particle".into());
        }
        for (i, &t) in h.iter().enumerate() {
            let mirrored = particles.mirror.as_ref().is_some_and(|m| m[i] != u32::MAX);
            let valid = t.is_nan() || (mirrored && t > 0.0 && t.is_finite());
            if !valid {
                return bad(format!(
                    "particle {i} is an image wall held at {t} K: an image must be a mirror wall \
                     held at a positive, finite temperature"
                ));
            }
        }
    }
    if let Some(d) = &particles.dirichlet {
        if d.len() != particles.len() {
            return bad("the Dirichlet flags must have one entry per particle".into());
        }
        if particles.temperature.is_none() && d.iter().any(|f| *f) {
            return bad("Dirichlet walls need the temperature field".into());
        }
    }
    let material = particles.kind.iter().filter(|k| k.is_material()).count();
    if material == 0 {
        return bad("the scene has no fluid or solid particle".into());
    }
    if physics.phase.is_none() && particles.count(Kind::Solid) > 0 {
        return bad("solid particles need a phase change (Physics::phase)".into());
    }
    for i in 0..particles.len() {
        if !(particles.mass[i] > 0.0 && particles.rho[i] > 0.0) {
            return bad(format!(
                "particle {i} has mass {} and density {}; both must be positive",
                particles.mass[i], particles.rho[i]
            ));
        }
    }
    Ok(())
}
