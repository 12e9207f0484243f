//! `texturing-ti6al4v`: Section 6.1, Fig. 10 and Table 3 of the paper. One Gaussian pulse of
//! Eq. (41) (8.6 us, 1.574 mJ, 1/e^2 radius 52.8 um, absorptivity 0.6) melts a flat Ti6Al4V
//! target at 300 K; Marangoni flow and surface tension push the melt outward, and the
//! resolidified surface keeps a crater with rims. The run goes through melting, flow and
//! resolidification until every particle of material is solid again.
//!
//! The scene: material fills x in [-W, W], y in [-D, 0] on a square lattice of spacing dx;
//! three layers of Dirichlet walls at 300 K on both sides and the bottom (the paper's blue
//! boundary of Fig. 10); the top is free, with convection, radiation and evaporation
//! (Eqs. 42-43), the recoil pressure (Eqs. 35-38), the Marangoni force (Eq. 27) and surface
//! tension (Eq. 26) with the paper's schemes (geometric curvature, Eq. 24; the interpolated
//! gradient of Eq. 33); the laser is absorbed by a grid of columns of width dx. Heat transfer
//! is Eqs. (39)-(40) with the latent heat in the mushy band; below the solidus particles are
//! fixed, in the band their velocity is damped (Eq. 56); particle shifting (Eqs. 49-53) keeps
//! the melt regular. The paper gives no domain size, particle size or sound speed: the
//! reference README says what we chose and why.
//!
//! Variants: `recoil` (the paper's model), `no-recoil` (the paper finds the peak-to-valley
//! height drops slightly without it), `geometric-fit` (our unbiased curvature with the
//! `interpolation-fit` gradient).
//!
//! What is measured (all lengths from the initial surface y = 0):
//! - `melt_depth_um`: the lower edge (centre + dx/2) of the deepest particle that ever reached
//!   the melting temperature T_m ([`meltsph::phase`]: "ever melted", Fig. 12a), the midpoint
//!   between it and the unmelted particle below;
//! - `melt_isotherm_depth_um`: the deepest point the isotherm T_m ever reached, interpolated
//!   linearly between the particles of each column (a continuous companion of the former);
//! - `peak_to_valley_um`: the resolidified surface h(x) (the top edge of the highest particle of
//!   each column of width dx, the laser grid's columns) from its highest rim to its lowest
//!   crater point, over the ever-melted width;
//! - the times of melt onset (the first particle at T_m) and of the deepest pool, the peak
//!   temperature at the end of the pulse, the largest speed and density error of the run, and
//!   the energy audit (absorbed = stored + lost through the walls and the surface).

use meltsph::laser::Beam;
use meltsph::material::Material;
use meltsph::shifting::Barrier;
use meltsph::surface::{CurvatureScheme, GradientScheme};
use meltsph::{Kind, Particles, Physics, Simulation, Vec2, observe};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::consistency::{self, Checked};
use crate::melt::{self, Frame};
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::report::{ReportSpec, Sweep};
use crate::scenes::DeltaChoice;
use crate::slab::{self, WALL_LAYERS};

/// One variant of the texturing case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TexturingVariant {
    /// The paper's model: geometric curvature (Eq. 24), the gradient of Eq. (33), recoil.
    Recoil,
    /// The paper's model without the recoil pressure (Fig. 13).
    NoRecoil,
    /// Our unbiased `geometric-fit` curvature and `interpolation-fit` gradient, with recoil.
    GeometricFit,
    /// The paper's model without particle shifting (Eqs. 49-53): what the shift changes.
    ShiftingOff,
}

impl TexturingVariant {
    /// Every variant, the paper's first.
    pub const ALL: [Self; 4] = [
        Self::Recoil,
        Self::NoRecoil,
        Self::GeometricFit,
        Self::ShiftingOff,
    ];
    /// The names, for the parameter spec.
    pub const NAMES: &'static [&'static str] =
        &["recoil", "no-recoil", "geometric-fit", "shifting-off"];

    /// The variant's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Recoil => "recoil",
            Self::NoRecoil => "no-recoil",
            Self::GeometricFit => "geometric-fit",
            Self::ShiftingOff => "shifting-off",
        }
    }

    fn curvature(self) -> CurvatureScheme {
        match self {
            Self::Recoil | Self::NoRecoil | Self::ShiftingOff => CurvatureScheme::Geometric,
            Self::GeometricFit => CurvatureScheme::GeometricFit,
        }
    }

    fn gradient(self) -> GradientScheme {
        match self {
            Self::Recoil | Self::NoRecoil | Self::ShiftingOff => GradientScheme::Interpolation,
            Self::GeometricFit => GradientScheme::InterpolationFit,
        }
    }

    fn recoil(self) -> bool {
        self != Self::NoRecoil
    }

    /// The variant's colour on the charts.
    fn colour(self) -> plotters::style::RGBColor {
        match self {
            Self::Recoil => crate::plot::PALETTE[0],
            Self::NoRecoil => crate::plot::PALETTE[1],
            Self::GeometricFit => crate::plot::PALETTE[2],
            Self::ShiftingOff => crate::plot::PALETTE[6],
        }
    }

    fn shifting(self) -> bool {
        self != Self::ShiftingOff
    }
}

case_params! {
    /// Parameters of the texturing pulse (defaults: Table 3 of the paper; the scene's sizes and the sound speed are ours, reference README).
    pub struct TexturingParams {
        /// Initial particle spacing (the paper does not give it).
        dx: f64 = 1.0e-6, "m", Allowed::closed(0.1e-6, 10.0e-6);
        /// Half width W of the target: material from -W to W.
        half_width: f64 = 100.0e-6, "m", Allowed::positive();
        /// Depth D of the target below its top.
        depth: f64 = 40.0e-6, "m", Allowed::positive();
        /// The material (Table 3).
        material: String = "ti6al4v".to_string(), "-", Allowed::Material { constant: false };
        /// Pulse energy E_p of Eq. (41) (Table 3).
        pulse_energy: f64 = 1.574e-3, "J", Allowed::positive();
        /// Pulse duration tau_p (Table 3).
        pulse_duration: f64 = 8.6e-6, "s", Allowed::positive();
        /// 1/e^2 beam radius r_b (Table 3).
        beam_radius: f64 = 52.8e-6, "m", Allowed::positive();
        /// Absorption coefficient alpha (Table 3).
        absorptivity: f64 = 0.6, "1", Allowed::open_closed(0.0, 1.0);
        /// Beam centre x_c.
        beam_centre: f64 = 0.0, "m", Allowed::Any;
        /// Initial and ambient temperature, and the temperature of the Dirichlet walls.
        t0: f64 = 300.0, "K", Allowed::positive();
        /// Gravity g (downward).
        gravity: f64 = 9.81, "m/s^2", Allowed::non_negative();
        /// Artificial speed of sound c0 (not in the paper: the density error below 3 %, reference README; 150 m/s at the full profile).
        c0: f64 = 100.0, "m/s", Allowed::positive();
        /// delta-SPH coefficient delta (Eq. 4).
        delta: f64 = 0.1, "1", Allowed::closed(0.0, 1.0);
        /// XSPH coefficient epsilon (Section 4.4); 0 switches XSPH off.
        xsph: f64 = 0.5, "1", Allowed::closed(0.0, 1.0);
        /// Monaghan's (2000) tensile correction epsilon (the paper's ref. [43], used in its applications, Section 4.4; 0.2 and n = 4 as Monaghan); 0 switches it off.
        tensile_correction: f64 = 0.2, "1", Allowed::closed(0.0, 1.0);
        /// Barrier forces (Eqs. 54-55), which the paper's applications use (Section 4.4), with k_e = c0^2/h and k_v = c0/h: off, as measured in the reference README (on, they suppress the crater: peak-to-valley 1.3 um at quick against 5.1 um).
        barrier: bool = false, "-", Allowed::Any;
        /// Particle shifting (Eqs. 49-53) in the melt (every variant but `shifting-off`).
        shifting: bool = true, "-", Allowed::Any;
        /// Mach number that sets alpha_s = Ma (Sun et al. 2017): the largest melt speed over c0.
        shifting_mach: f64 = 0.04, "1", Allowed::open_closed(0.0, 1.0);
        /// Surface delta function of the tension force: each variant's scheme's default (Eq. 25 for the paper's scheme, the band delta for geometric-fit), or eq25, surface-layer, band, spread-layer (lpbf-316l README, the skin over the gap).
        surface_delta: DeltaChoice = DeltaChoice::Default, "-", Allowed::OneOf(DeltaChoice::NAMES);
        /// Variants to run.
        variants: Vec<TexturingVariant> = TexturingVariant::ALL.to_vec(), "-", Allowed::OneOf(TexturingVariant::NAMES);
        /// The longest run: it ends earlier, when every particle is solid again.
        max_time: f64 = 100.0e-6, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 0.1e-6, "s", Allowed::positive();
        /// Stop when the relative density error of a fluid particle passes this (the paper keeps it under 3 %, the gate `max_density_error`).
        density_error_limit: f64 = 0.1, "1", Allowed::open_closed(0.0, 1.0);
    }
    check = consistency;
}

/// The consistency check: the beam centred on the target, and the spacing against the
/// target's depth and half width.
fn consistency(p: &TexturingParams) -> Checked {
    consistency::inside(
        "beam_centre",
        p.beam_centre,
        -p.half_width,
        p.half_width,
        "m",
        &format!(
            "the target, from -half_width to half_width (half_width = {} m)",
            p.half_width
        ),
    )?;
    let half = p.depth.min(p.half_width);
    consistency::body_resolution(
        p.dx,
        half,
        &format!("the target's depth or half width, the smaller = {half} m"),
    )?;
    Ok(Vec::new())
}

fn profile(p: Profile) -> Value {
    match p {
        Profile::Quick => json!({"dx": 2.0e-6}),
        Profile::Standard => json!({}),
        // The capillary pressure of the curvature's scatter grows as 1 / dx: at half the
        // spacing the sound speed 100 m/s gives a density error near 5 % (reference README).
        Profile::Full => json!({"dx": 0.5e-6, "c0": 150.0}),
    }
}

/// The report's view: the melt depth's distance from the experiment; the convergence study
/// halves dx.
pub const REPORT: ReportSpec =
    ReportSpec::new("melt_depth_error", "wall_time_s").convergence(Sweep::Param {
        key: "dx",
        quick: &[4.0e-6, 2.0e-6],
        standard: &[4.0e-6, 2.0e-6, 1.0e-6],
        full: &[4.0e-6, 2.0e-6, 1.0e-6, 0.5e-6],
    });

/// The case.
pub fn case() -> CaseDef<TexturingParams> {
    CaseDef {
        id: "texturing-ti6al4v",
        description: "one laser pulse melts Ti6Al4V (Section 6.1, Table 3): melt depth and the resolidified crater against experiment",
        profile,
        run,
        particles: scene_particles,
    }
}

/// Columns and rows of material.
fn lattice(p: &TexturingParams) -> (usize, usize) {
    (
        (2.0 * p.half_width / p.dx).round() as usize,
        (p.depth / p.dx).round() as usize,
    )
}

pub(crate) fn scene_particles(p: &TexturingParams) -> f64 {
    let (c, r) = lattice(p);
    let l = WALL_LAYERS as f64;
    // In f64: from absurd sizes the counts saturate at usize::MAX, and the product must not
    // wrap round to a small number that the particle limit lets through.
    (c as f64 + 2.0 * l) * (r as f64 + l)
}

/// The target: material on the lattice, solid at `t0`, then the Dirichlet walls.
fn target(p: &TexturingParams, rho0: f64) -> Particles {
    let (c, r) = lattice(p);
    let dx = p.dx;
    let (w, d) = (c as f64 * dx, r as f64 * dx);
    let lo = Vec2::new(-0.5 * w, -d);
    let hi = Vec2::new(0.5 * w, 0.0);
    let mass = rho0 * dx * dx;
    let mut particles = Particles::new();
    for x in meltsph::geometry::lattice_block(lo, hi, dx) {
        particles.push(Kind::Solid, x, Vec2::zeros(), rho0, mass);
    }
    for x in meltsph::geometry::tank_walls(lo, hi, dx, WALL_LAYERS, true) {
        particles.push(Kind::Wall, x, Vec2::zeros(), rho0, mass);
    }
    particles.enable_temperature(p.t0);
    particles.set_dirichlet(|_| true);
    particles
}

/// The physics of one variant.
fn physics(p: &TexturingParams, mat: &Material, variant: TexturingVariant, rho0: f64) -> Physics {
    let (c, _) = lattice(p);
    let w = c as f64 * p.dx;
    let mut ph = melt::melt_physics(&melt::MeltModel {
        material: mat,
        dx: p.dx,
        rho0,
        c0: p.c0,
        gravity: p.gravity,
        t0: p.t0,
        delta: p.delta,
        xsph: p.xsph,
        tensile_correction: p.tensile_correction,
        beam: Beam::Pulse {
            energy: p.pulse_energy,
            duration: p.pulse_duration,
            start: 0.0,
            centre: p.beam_centre,
            radius: p.beam_radius,
        },
        absorptivity: p.absorptivity,
        grid: (-0.5 * w, 0.5 * w),
        curvature: variant.curvature(),
        gradient: variant.gradient(),
        recoil: variant.recoil(),
        shifting_mach: (p.shifting && variant.shifting()).then_some(p.shifting_mach),
        shifting_taylor: true,
        density_error_limit: p.density_error_limit,
    });
    ph.barrier = p.barrier.then(|| Barrier::for_scene(ph.h(), p.c0));
    if let Some(t) = ph.surface.as_mut().and_then(|s| s.tension.as_mut()) {
        t.delta = p.surface_delta.resolve(variant.curvature());
    }
    ph
}

/// The scene of one variant: the target and its physics.
pub fn scene(
    p: &TexturingParams,
    mat: &Material,
    variant: TexturingVariant,
) -> (Particles, Physics) {
    let rho0 = mat.reference_density(p.t0);
    (target(p, rho0), physics(p, mat, variant, rho0))
}

/// The paper's model with a melt pool already formed, for the benches: the scene of
/// [`scene`] with the temperature T0 + (3200 K - T0) exp(-2 (x - x_c)^2 / r_b^2 - (y / 10 um)^2)
/// (about the field at the end of the pulse), every particle above the solidus fluid, so that
/// a step runs every term: conduction, laser, losses, surface tension, Marangoni force,
/// recoil, shifting, phase change.
pub fn pool_scene(p: &TexturingParams, mat: &Material) -> (Particles, Physics) {
    let (mut particles, physics) = scene(p, mat, TexturingVariant::Recoil);
    let phase = physics.phase.clone().expect("phase change on");
    let depth = 10.0e-6;
    for i in 0..particles.len() {
        if !particles.kind[i].is_material() {
            continue;
        }
        let x = particles.pos[i];
        let r2 = (x.x - p.beam_centre).powi(2) / (p.beam_radius * p.beam_radius);
        let t = p.t0 + (3200.0 - p.t0) * (-2.0 * r2 - (x.y / depth).powi(2)).exp();
        particles.temperature.as_mut().expect("thermal")[i] = t;
        particles.kind[i] = meltsph::phase::initial_kind(Some(&phase), t);
    }
    (particles, physics)
}

/// The times of the snapshots of Fig. 11 (s): 1, 4, 8.6 (the end of the pulse) and 11 us.
const SNAPSHOT_US: [f64; 4] = [1.0, 4.0, 8.6, 11.0];

/// When the melt's particle disorder is measured (us): the last snapshot of Fig. 11, the
/// pool at its largest and flowing (at the end every particle is solid).
const DISORDER_US: f64 = 11.0;

/// What a run records as it samples (a checkpoint holds it with the simulation's state).
#[derive(Serialize, Deserialize)]
struct Record {
    /// First time a particle reached the melting temperature (s; NaN before).
    melt_onset: f64,
    /// The hottest material at the end of the pulse (K).
    peak_at_pulse_end: f64,
    /// When the melting isotherm was deepest (s) and how deep (m).
    deepest_time: f64,
    deepest_isotherm: f64,
    /// Extrema over the samples: speed (m/s), density error, temperature (K).
    max_speed: f64,
    max_density_error: f64,
    max_temperature: f64,
    /// The frames of the snapshot times so far, and how many of them.
    frames: Vec<Frame>,
    snapshots_taken: usize,
    /// (t, hottest, isotherm depth) at each sample.
    history: Vec<(f64, f64, f64)>,
    /// The time of the next sample (s).
    next_sample: f64,
    /// No fluid is left after the pulse.
    resolidified: bool,
    /// Particle disorder at the disorder snapshot.
    disorder: f64,
    /// The time series' rows (time, values).
    rows: Vec<(f64, Vec<f64>)>,
}

impl Default for Record {
    fn default() -> Self {
        Self {
            melt_onset: f64::NAN,
            peak_at_pulse_end: f64::NAN,
            deepest_time: f64::NAN,
            deepest_isotherm: 0.0,
            max_speed: 0.0,
            max_density_error: 0.0,
            max_temperature: 0.0,
            frames: Vec::new(),
            snapshots_taken: 0,
            history: Vec::new(),
            next_sample: 0.0,
            resolidified: false,
            disorder: f64::NAN,
            rows: Vec::new(),
        }
    }
}

/// What a variant's run keeps for the plots.
struct Outcome {
    variant: TexturingVariant,
    end_time: f64,
    /// The lowest point of the resolidified surface below y = 0 (m).
    crater_depth: f64,
    /// Highest rim minus lowest crater point (m).
    peak_to_valley: f64,
    /// The snapshots of Fig. 11 and the end.
    frames: Vec<Frame>,
    /// (x, h) of the resolidified surface (m).
    surface: Vec<(f64, f64)>,
    /// (x, depth) of the melt-pool boundary (m).
    boundary: Vec<(f64, f64)>,
    /// (t, peak T, depth of the isotherm T_m) at every sample (s, K, m).
    history: Vec<(f64, f64, f64)>,
}

/// The case's run: every variant of `variants`.
pub(crate) fn run(p: &TexturingParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mat = crate::material::load(&p.material).map_err(|e| CaseError::Other(e.into()))?;
    let mut out = CaseOutput {
        timeseries: TimeSeries::new(&[
            "peak_temperature_K",
            "melt_isotherm_depth_m",
            "ever_melted_depth_m",
            "fluid_particles_1",
            "max_speed_m_per_s",
            "density_error_1",
            "energy_balance_error_1",
            crate::conservation::MASS,
        ]),
        ..Default::default()
    };
    let experiment: Experiment = ctx.reference.json("experiment.json")?;
    let paper: PaperResult = ctx.reference.json("paper.json")?;
    let mut outcomes = Vec::new();
    for &variant in &p.variants {
        let r = run_variant(p, &mat, variant, (&experiment, &paper), ctx, &mut out);
        if let Some(o) = out.keep_going(r)? {
            outcomes.push(o);
        }
    }
    // Fig. 13: the paper finds the peak-to-valley height "slightly reduced when the recoil
    // pressure is excluded".
    let pv = |v: TexturingVariant| {
        outcomes
            .iter()
            .find(|o| o.variant == v)
            .map(|o| o.peak_to_valley)
    };
    if let (Some(with), Some(without)) =
        (pv(TexturingVariant::Recoil), pv(TexturingVariant::NoRecoil))
    {
        out.metrics.push(MetricRow::info(
            TexturingVariant::NoRecoil.name(),
            "peak_to_valley_change_without_recoil",
            (without - with) / with,
            "1",
        ));
    }
    plots(p, &mat, (&experiment, &paper), &outcomes, ctx, &mut out)?;
    Ok(out)
}

fn run_variant(
    p: &TexturingParams,
    mat: &Material,
    variant: TexturingVariant,
    (experiment, paper): (&Experiment, &PaperResult),
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<Outcome, CaseError> {
    let name = variant.name();
    let rho0 = mat.reference_density(p.t0);
    let (particles, physics) = scene(p, mat, variant);
    let phase = physics.phase.clone().expect("phase change on");
    let dx = p.dx;
    let (columns, _) = lattice(p);
    let lo = -0.5 * columns as f64 * dx;
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(name))?;
    let tm = mat.melting_temperature;

    let started = Instant::now();
    let mut io = Duration::ZERO;
    let mut columns_scratch = Vec::new();
    let mut leg = ctx.begin_leg(name, &mut sim, Record::default())?;
    if !leg.done {
        ctx.progress.start(name, p.max_time);
    }
    // Each pass samples the state, then steps: a checkpoint written after the step resumes
    // at the sampling of the state it holds.
    while !leg.done {
        let rec = &mut leg.record;
        let t = sim.time();
        let pp = sim.particles();
        let (fluid, hottest) = melt::fluid_and_hottest(pp);
        rec.max_temperature = rec.max_temperature.max(hottest);
        if rec.melt_onset.is_nan() && hottest >= tm {
            rec.melt_onset = t;
        }
        let density_error = observe::max_density_error(pp, rho0);
        rec.max_speed = rec.max_speed.max(observe::max_speed(pp));
        rec.max_density_error = rec.max_density_error.max(density_error);
        if (t - p.pulse_duration).abs() <= 1e-12 * p.pulse_duration {
            rec.peak_at_pulse_end = hottest;
        }
        let next_snapshot = SNAPSHOT_US.get(rec.snapshots_taken).copied();
        if let Some(at_us) = next_snapshot
            && (t - at_us * 1e-6).abs() <= 1e-12 * at_us * 1e-6
        {
            rec.frames.push(Frame::of(&sim));
            if at_us == DISORDER_US {
                rec.disorder = observe::disorder(pp, dx);
            }
            rec.snapshots_taken += 1;
        }
        if t >= rec.next_sample * (1.0 - 1e-12) {
            let iso = melt::isotherm_depth(pp, lo, columns, dx, tm, &mut columns_scratch);
            if iso > rec.deepest_isotherm {
                rec.deepest_isotherm = iso;
                rec.deepest_time = t;
            }
            let ever = slab::melt_depth(pp, &phase);
            let eb = sim.energy_balance().map_or(f64::NAN, |b| b.error());
            rec.rows.push((
                t,
                vec![
                    hottest,
                    iso,
                    ever,
                    fluid as f64,
                    rec.max_speed,
                    density_error,
                    eb,
                    crate::conservation::material_mass(pp),
                ],
            ));
            rec.history.push((t, hottest, iso));
            rec.next_sample += p.output_dt;
        }
        io += melt::write_snapshot(ctx, name, &sim, false)?;
        if t > p.pulse_duration && fluid == 0 {
            rec.resolidified = true;
            break;
        }
        if t >= p.max_time * (1.0 - 1e-12) {
            break;
        }
        // Land exactly on the end of the pulse, the snapshot times and the samples.
        let mut stop = p.max_time.min(rec.next_sample.max(t));
        if t < p.pulse_duration {
            stop = stop.min(p.pulse_duration);
        }
        if let Some(at_us) = SNAPSHOT_US.get(rec.snapshots_taken) {
            stop = stop.min(at_us * 1e-6);
        }
        if stop <= t {
            stop = p.max_time.min(t + p.output_dt);
        }
        if let Err(e) = sim.step_until(stop) {
            // The rows sampled so far reach the time series also when the simulation stops,
            // and its state there ends the snapshot series.
            out.timeseries
                .push_rows(name, std::mem::take(&mut leg.record.rows));
            melt::write_snapshot(ctx, name, &sim, true)?;
            return Err(CaseError::sim(name)(e));
        }
        ctx.progress
            .update(sim.time(), sim.counters().steps - leg.first_step);
        ctx.save_if_due(&leg, &sim, leg.wall_before + started.elapsed() - io)?;
    }
    io += melt::write_snapshot(ctx, name, &sim, true)?;
    let wall = leg.wall_before + started.elapsed() - io;
    ctx.end_leg(&leg, &sim, wall)?;
    let steps = sim.counters().steps - leg.first_step;
    let Record {
        melt_onset,
        peak_at_pulse_end,
        deepest_time,
        deepest_isotherm,
        max_speed,
        max_density_error,
        max_temperature,
        mut frames,
        history,
        resolidified,
        disorder,
        rows,
        ..
    } = leg.record;
    out.timeseries.push_rows(name, rows);
    frames.push(Frame::of(&sim));
    let sp = sim.particles();
    let max_t = sp
        .max_temperature
        .as_deref()
        .expect("phase change records it");
    let melted: Vec<Vec2> = (0..sp.len())
        .filter(|&i| sp.kind[i].is_material() && phase.ever_melted(max_t[i]))
        .map(|i| sp.pos[i])
        .collect();
    let surface = melt::surface_height(sp, lo, columns, dx);
    let balance = sim.energy_balance().expect("heat transfer is on");

    let um = 1.0e6;
    let us = 1.0e6;
    // The lower edge of the deepest ever-melted particle.
    let melt_depth = slab::melt_depth(sp, &phase) + 0.5 * dx;
    let (x_lo, x_hi) = melted
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x.x), b.max(x.x))
        });
    let width = if melted.is_empty() {
        0.0
    } else {
        x_hi - x_lo + dx
    };
    // Over the ever-melted width and a column each side: the highest rim, the lowest crater
    // point, and the areas above and below y = 0. Mass is conserved and the density stays
    // within the density error of rho0, so the resolidified surface encloses the initial
    // volume: the area it gains above y = 0 (the rims) equals the area it loses below (the
    // crater) unless the melt has left voids.
    let (mut rim, mut valley) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut above, mut below) = (0.0, 0.0);
    for &(_, h) in surface
        .iter()
        .filter(|&&(x, _)| x >= x_lo - dx && x <= x_hi + dx)
    {
        rim = rim.max(h);
        valley = valley.min(h);
        above += h.max(0.0) * dx;
        below += (-h).max(0.0) * dx;
    }
    let peak_to_valley = if rim > valley { rim - valley } else { 0.0 };
    let a = &balance.audit;
    out.metrics.extend([
        MetricRow::info(name, crate::metrics::COMPLETED, 1.0, "1").with_reference(1.0),
        MetricRow::info(name, "resolidified", f64::from(u8::from(resolidified)), "1")
            .with_reference(1.0),
        MetricRow::info(name, "end_time_us", sim.time() * us, "us"),
        MetricRow::info(name, "dx_um", dx * um, "um"),
        MetricRow::info(name, "melt_onset_us", melt_onset * us, "us")
            .with_reference(paper.melt_onset_us),
        MetricRow::info(name, "peak_temperature_K", peak_at_pulse_end, "K")
            .with_reference(paper.peak_temperature_k),
        MetricRow::info(name, "max_temperature_K", max_temperature, "K"),
        MetricRow::info(name, "deepest_melt_us", deepest_time * us, "us")
            .with_reference(paper.deepest_melt_us),
        MetricRow::info(name, "melt_depth_um", melt_depth * um, "um")
            .with_reference(experiment.melt_depth_um),
        MetricRow::info(name, "melt_isotherm_depth_um", deepest_isotherm * um, "um"),
        MetricRow::info(name, "melt_width_um", width * um, "um"),
        MetricRow::info(name, "peak_to_valley_um", peak_to_valley * um, "um")
            .with_reference(experiment.peak_to_valley_um),
        MetricRow::info(name, "rim_height_um", rim * um, "um"),
        MetricRow::info(name, "crater_depth_um", -valley * um, "um"),
        MetricRow::info(
            name,
            "melt_depth_error",
            (melt_depth * um - experiment.melt_depth_um).abs() / experiment.melt_depth_um,
            "1",
        ),
        MetricRow::info(
            name,
            "peak_to_valley_error",
            (peak_to_valley * um - experiment.peak_to_valley_um).abs()
                / experiment.peak_to_valley_um,
            "1",
        ),
        MetricRow::info(
            name,
            "enclosed_area_excess",
            if below > 0.0 {
                (above - below) / below
            } else {
                f64::NAN
            },
            "1",
        ),
        MetricRow::info(name, "disorder_at_11us", disorder, "1"),
        MetricRow::info(name, "max_speed_m_s", max_speed, "m/s"),
        MetricRow::info(name, "max_density_error", max_density_error, "1"),
        MetricRow::info(name, "energy_balance_error", balance.error(), "1"),
        MetricRow::info(name, "absorbed_energy", a.laser, "J/m"),
        MetricRow::info(name, "wall_heat", a.dirichlet, "J/m"),
        MetricRow::info(
            name,
            "surface_losses",
            a.convection + a.radiation + a.evaporation,
            "J/m",
        ),
        MetricRow::info(name, "evaporated_mass", a.evaporated_mass, "kg/m"),
    ]);
    out.runs.push(RunStats {
        variant: name.into(),
        particles: sp.len(),
        steps,
        wall_time: wall,
    });
    Ok(Outcome {
        variant,
        end_time: sim.time(),
        crater_depth: -valley,
        peak_to_valley,
        frames,
        surface,
        boundary: melt::melt_boundary(&melted, lo, columns, dx),
        history,
    })
}

/// The experiment of Ma et al. (2013), as the paper quotes it (`experiment.json`).
#[derive(Clone, Debug, Deserialize)]
struct Experiment {
    melt_depth_um: f64,
    melt_depth_uncertainty_um: f64,
    peak_to_valley_um: f64,
    peak_to_valley_uncertainty_um: f64,
}

/// The paper's own simulation (`paper.json`).
#[derive(Clone, Debug, Deserialize)]
struct PaperResult {
    melt_onset_us: f64,
    peak_temperature_k: f64,
    deepest_melt_us: f64,
    melt_depth_um: f64,
    peak_to_valley_um: f64,
}

/// One line per variant of a quantity of the sampled history (t, peak T, isotherm depth).
fn history_lines(
    outcomes: &[Outcome],
    point: impl Fn(&(f64, f64, f64)) -> (f64, f64),
) -> Vec<Series> {
    outcomes
        .iter()
        .map(|o| {
            Series::new(
                o.variant.name(),
                o.history.iter().map(&point).collect(),
                Mark::Line,
            )
            .color(o.variant.colour())
        })
        .collect()
}

/// The colour of the paper's own simulated numbers on the charts.
const PAPER_COLOUR: plotters::style::RGBColor = plotters::style::RGBColor(120, 60, 160);

/// The outline of the band lo <= y <= hi over x in `span`: its two levels joined at the right.
fn band(span: (f64, f64), lo: f64, hi: f64) -> Vec<(f64, f64)> {
    vec![(span.0, lo), (span.1, lo), (span.1, hi), (span.0, hi)]
}

fn plots(
    p: &TexturingParams,
    mat: &Material,
    (experiment, paper): (&Experiment, &PaperResult),
    outcomes: &[Outcome],
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<(), CaseError> {
    let um = 1.0e6;
    let us = 1.0e6;
    let tm = mat.melting_temperature;
    // The view of the maps: the melt pool and a margin, from 1.5 melt depths below the initial
    // surface to above the rims; markers of about 0.7 dx on a plot 800 px wide.
    let view_x = 1.15 * p.beam_radius;
    let view_depth = 1.5 * experiment.melt_depth_um / um;
    let in_view = |x: &Vec2| (x.x - p.beam_centre).abs() <= view_x && x.y >= -view_depth;
    let radius = ((0.35 * p.dx / (2.0 * view_x) * 800.0).round() as u32).clamp(1, 8);
    // Arrows: 4 um per m/s, averaged over cells of 3 dx.
    let arrow_scale = 4.0e-6;
    for o in outcomes {
        let name = o.variant.name();
        for f in &o.frames {
            let map = ParticleMap {
                title: format!(
                    "T and fluid velocity at t = {:.1} us, {name} (arrows: 1 m/s = 4 um)",
                    f.time * us
                ),
                field_label: "T (K)".into(),
                particles: f
                    .material
                    .iter()
                    .filter(|q| in_view(&q.pos))
                    .map(|q| ((q.pos.x, q.pos.y), q.t))
                    .collect(),
                walls: Vec::new(),
                arrows: melt::velocity_arrows(f, 3.0 * p.dx, arrow_scale),
                range: Some((p.t0, mat.boiling_temperature)),
                length_unit: (1.0e-6, "um"),
                radius,
            };
            let file = format!("snapshot_{name}_{:04.1}us.png", f.time * us);
            map.save(&ctx.out.join(&file))?;
            out.plots.push(file);
        }
        let last = o.frames.last().expect("the end is a frame");
        let map = ParticleMap {
            title: format!(
                "Melt pool, {name}: max T reached, capped at T_m = {tm:.0} K (yellow: melted)"
            ),
            field_label: "max T (K)".into(),
            particles: last
                .material
                .iter()
                .filter(|q| in_view(&q.pos))
                .map(|q| ((q.pos.x, q.pos.y), q.max_t.min(tm)))
                .collect(),
            walls: Vec::new(),
            arrows: Vec::new(),
            range: Some((p.t0, tm)),
            length_unit: (1.0e-6, "um"),
            radius,
        };
        let file = format!("melt_pool_{name}.png");
        map.save(&ctx.out.join(&file))?;
        out.plots.push(file);
    }
    if outcomes.is_empty() {
        return Ok(());
    }

    // Fig. 12b and 13: the resolidified surface of every variant, with the experiment's
    // peak-to-valley band above the paper's model's valley.
    let x_span = (p.beam_centre - view_x, p.beam_centre + view_x);
    let clip = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
        pts.iter()
            .filter(|&&(x, _)| x >= x_span.0 && x <= x_span.1)
            .map(|&(x, y)| (x * um, y * um))
            .collect()
    };
    let mut chart = LineChart::new(
        "Resolidified surface: peak-to-valley against Ma et al. (2013)",
        "x (um)",
        "h (um), 0 = initial surface",
    );
    chart.legend = Legend::LowerLeft;
    chart.x_range = Some((x_span.0 * um, x_span.1 * um));
    // Room below the crater for the legend.
    let (lowest, highest) = outcomes
        .iter()
        .flat_map(|o| &o.surface)
        .fold((0.0f64, 0.0f64), |(a, b), &(_, h)| {
            (a.min(h * um), b.max(h * um))
        });
    let span = highest - lowest;
    chart.y_range = Some((lowest - 0.6 * span, highest + 0.15 * span));
    for o in outcomes {
        chart.add(
            Series::new(o.variant.name(), clip(&o.surface), Mark::Line).color(o.variant.colour()),
        );
    }
    let first = &outcomes[0];
    let valley = -first.crater_depth * um;
    chart.add(Series::new(
        format!(
            "experiment {} +/- {} um above the {} valley (paper: {} um)",
            experiment.peak_to_valley_um,
            experiment.peak_to_valley_uncertainty_um,
            first.variant.name(),
            paper.peak_to_valley_um,
        ),
        band(
            (x_span.0 * um, x_span.1 * um),
            valley + experiment.peak_to_valley_um - experiment.peak_to_valley_uncertainty_um,
            valley + experiment.peak_to_valley_um + experiment.peak_to_valley_uncertainty_um,
        ),
        Mark::Dashed,
    ));
    let file = "surface_profile.png".to_string();
    chart.save(&ctx.out.join(&file))?;
    out.plots.push(file);

    // Fig. 12a: the melt-pool boundary (ever-melted particles) of every variant, with the
    // experiment's melt depth band.
    let mut pool = LineChart::new(
        "Melt-pool boundary against Ma et al. (2013)",
        "x (um)",
        "deepest ever-melted particle's lower edge (um)",
    );
    pool.legend = Legend::LowerLeft;
    // Room below the pool for the legend.
    let deepest = outcomes.iter().flat_map(|o| &o.boundary).fold(
        experiment.melt_depth_um + experiment.melt_depth_uncertainty_um,
        |a, &(_, d)| a.max(d * um),
    );
    pool.y_range = Some((-1.9 * deepest, 0.25 * deepest));
    // The bands under the middle of the pool, where the depth is measured.
    let middle = (
        (p.beam_centre - 0.3 * view_x) * um,
        (p.beam_centre + 0.3 * view_x) * um,
    );
    pool.x_range = Some((x_span.0 * um, x_span.1 * um));
    for o in outcomes {
        let boundary: Vec<(f64, f64)> = o.boundary.iter().map(|&(x, d)| (x, -d)).collect();
        pool.add(
            Series::new(o.variant.name(), clip(&boundary), Mark::Line).color(o.variant.colour()),
        );
    }
    pool.add(Series::new(
        format!(
            "experiment: melt depth {} +/- {} um (Ma et al. 2013)",
            experiment.melt_depth_um, experiment.melt_depth_uncertainty_um
        ),
        band(
            middle,
            -experiment.melt_depth_um - experiment.melt_depth_uncertainty_um,
            -experiment.melt_depth_um + experiment.melt_depth_uncertainty_um,
        ),
        Mark::Dashed,
    ));
    pool.add(
        Series::new(
            format!("the paper's simulation: {} um", paper.melt_depth_um),
            vec![
                (middle.0, -paper.melt_depth_um),
                (middle.1, -paper.melt_depth_um),
            ],
            Mark::Dashed,
        )
        .color(PAPER_COLOUR),
    );
    let file = "melt_pool_boundary.png".to_string();
    pool.save(&ctx.out.join(&file))?;
    out.plots.push(file);

    // Peak temperature and melt depth against time.
    let mut peak = LineChart::new(
        "Peak temperature of the material against time",
        "t (us)",
        "max T (K)",
    );
    peak.legend = Legend::LowerRight;
    for s in history_lines(outcomes, |&(t, tmax, _)| (t * us, tmax)) {
        peak.add(s);
    }
    let t_end = outcomes.iter().map(|o| o.end_time).fold(0.0, f64::max) * us;
    for s in melt::phase_levels(mat, t_end) {
        peak.add(s);
    }
    peak.add(
        Series::new(
            format!(
                "the paper: about {:.0} K at the end of the pulse ({:.1} us), melting from {} us",
                paper.peak_temperature_k,
                p.pulse_duration * us,
                paper.melt_onset_us
            ),
            vec![(p.pulse_duration * us, paper.peak_temperature_k)],
            Mark::Circles,
        )
        .color(PAPER_COLOUR),
    );
    let file = "peak_temperature.png".to_string();
    peak.save(&ctx.out.join(&file))?;
    out.plots.push(file);

    let mut depth = LineChart::new(
        "Depth of the melting isotherm T_m against time",
        "t (us)",
        "depth below the initial surface (um)",
    );
    depth.legend = Legend::UpperLeft;
    for s in history_lines(outcomes, |&(t, _, d)| (t * us, d * um)) {
        depth.add(s);
    }
    depth.add(Series::new(
        format!(
            "experiment: final melt depth {} +/- {} um",
            experiment.melt_depth_um, experiment.melt_depth_uncertainty_um
        ),
        band(
            (paper.deepest_melt_us - 2.0, paper.deepest_melt_us + 2.0),
            experiment.melt_depth_um - experiment.melt_depth_uncertainty_um,
            experiment.melt_depth_um + experiment.melt_depth_uncertainty_um,
        ),
        Mark::Dashed,
    ));
    depth.add(
        Series::new(
            format!("the paper: deepest pool near {} us", paper.deepest_melt_us),
            vec![(paper.deepest_melt_us, paper.melt_depth_um)],
            Mark::Circles,
        )
        .color(PAPER_COLOUR),
    );
    let file = "melt_depth_history.png".to_string();
    depth.save(&ctx.out.join(&file))?;
    out.plots.push(file);
    Ok(())
}
