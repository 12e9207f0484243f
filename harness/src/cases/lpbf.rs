//! `lpbf-316l`: Section 6.2, Fig. 15 and Table 4 of the paper. A continuous Gaussian beam
//! (Eq. 65, 1/e^2 radius 27 um, absorptivity 0.27) scans a single layer of 316L powder
//! (grains of 27 um diameter) on a 316L substrate at 2 m/s; the melt flows backward (the
//! Marangoni force of a surface tension that falls with temperature), and the track
//! resolidifies behind the beam. The paper's claims: the model is stable (no particle is
//! ejected, where earlier SPH models of LPBF ejected particles), the molten material moves
//! opposite to the scan, and the melt depth at 200 W is close to the micrograph of Khairallah
//! & Anderson (2014), for which the text gives no number (none is invented here).
//!
//! The scene ([`scene`]): the substrate fills x in [0, L], y in [-D, 0] on a square lattice of
//! spacing dx, L = track length + 2 margins; three layers of Dirichlet walls at 300 K under it
//! (the paper's bottom boundary; the sides are the adiabatic ends of the truncated kernel, far
//! from the track); a single row of powder grains on y > 0, each a disc of concentric rings
//! (smooth surfaces: the paper's geometric curvature scatters 2-14 times 1/R on lattice-sampled
//! discs, `circle-curvature`), resting on the substrate, with gaps drawn from a seeded
//! generator ([`powder_layout`]). The beam switches on at x = margin, moves along +x over the
//! track length and switches off; the run goes on until every particle of material is solid
//! again (or a cooling time has passed). Heat transfer (Eqs. 39-40, the latent heat in the
//! band), convection, radiation and evaporation at the surface (Eqs. 42-43), surface tension
//! (Eq. 26, geometric curvature Eq. 24) and the Marangoni force (Eq. 27, the gradient of
//! Eq. 33), no recoil pressure (as the paper), the phase change of Eq. (56) and particle
//! shifting (Eqs. 49-53).
//!
//! Variants: `50W`, `100W`, `150W`, `200W` (the paper's powers, Fig. 18), `bare-200W` (the
//! substrate alone, for the conduction estimate) and `200W-geometric-fit` (our unbiased
//! curvature and gradient beside the paper's schemes on the grains).
//!
//! What is measured over the steady part of the track ([`steady_window`]): the melt depth
//! (the lower edge of the deepest ever-melted particle below the substrate's top, column by
//! column: mean, standard deviation and maximum), the resolidified track's height, the
//! backward flow (the mean velocity along the scan of the liquid surface behind the beam,
//! negative when backward), and over the run the peak temperature, the largest speed and
//! density error, the particles ejected ([`ejected`]) and the energy audit.

use meltsph::laser::{AbsorptionGrid, Beam, Laser};
use meltsph::material::Material;
use meltsph::surface::{CurvatureScheme, GradientScheme, SurfaceClass};
use meltsph::{Kind, Particles, Physics, Simulation, Vec2, observe};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::time::{Duration, Instant};

use crate::analytic::{GaussianFlux, HalfSpace};
use crate::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext, RunStats, TimeSeries};
use crate::case_params;
use crate::consistency::{self, Checked};
use crate::melt::{self, Frame};
use crate::metrics::MetricRow;
use crate::params::Allowed;
use crate::plot::{Legend, LineChart, Mark, ParticleMap, Series};
use crate::random::SplitMix64;
use crate::scenes::DeltaChoice;
use crate::slab::{self, WALL_LAYERS};

/// One variant of the LPBF case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LpbfVariant {
    /// 50 W on the powder (Fig. 18a).
    #[serde(rename = "50W")]
    W50,
    /// 100 W on the powder (Fig. 18b).
    #[serde(rename = "100W")]
    W100,
    /// 150 W on the powder (Fig. 18c).
    #[serde(rename = "150W")]
    W150,
    /// 200 W on the powder (Figs. 16, 17, 18d): the paper's case against the micrograph.
    #[serde(rename = "200W")]
    W200,
    /// 200 W on the substrate alone: the case of the conduction estimate.
    #[serde(rename = "bare-200W")]
    Bare200,
    /// 200 W on the powder with our `geometric-fit` curvature and `interpolation-fit` gradient.
    #[serde(rename = "200W-geometric-fit")]
    GeometricFit200,
    /// 200 W on the substrate alone with the conduction estimate's model: the solid's constant
    /// properties at T0, no latent heat, no flow, no losses. Its melt depth checks the SPH
    /// heat transfer against [`conduction_depth`]; beside `bare-200W` it separates what the
    /// rest of the model (Table 4's liquid, the latent heat, the flow) does to the depth.
    #[serde(rename = "bare-200W-conduction")]
    BareConduction200,
    /// 300 W on the powder: beyond the paper's powers (the stress case `stress-lpbf-300w`).
    #[serde(rename = "300W")]
    W300,
}

impl LpbfVariant {
    /// Every variant: the paper's powers, the bare substrate, our schemes, the conduction-only
    /// model, and beyond the paper's powers.
    pub const ALL: [Self; 8] = [
        Self::W50,
        Self::W100,
        Self::W150,
        Self::W200,
        Self::Bare200,
        Self::GeometricFit200,
        Self::BareConduction200,
        Self::W300,
    ];
    /// The variants the case runs by default: all but the last, beyond the paper's powers.
    pub fn defaults() -> Vec<Self> {
        Self::ALL[..Self::ALL.len() - 1].to_vec()
    }
    /// The names, for the parameter spec.
    pub const NAMES: &'static [&'static str] = &[
        "50W",
        "100W",
        "150W",
        "200W",
        "bare-200W",
        "200W-geometric-fit",
        "bare-200W-conduction",
        "300W",
    ];

    /// The variant's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[Self::ALL.iter().position(|&v| v == self).expect("listed")]
    }

    /// Laser power P of Eq. (65) (W).
    pub fn power(self) -> f64 {
        match self {
            Self::W50 => 50.0,
            Self::W100 => 100.0,
            Self::W150 => 150.0,
            Self::W200 | Self::Bare200 | Self::GeometricFit200 | Self::BareConduction200 => 200.0,
            Self::W300 => 300.0,
        }
    }

    /// Whether the powder layer lies on the substrate.
    pub fn powder(self) -> bool {
        !matches!(self, Self::Bare200 | Self::BareConduction200)
    }

    /// The variants of the paper's schemes on the powder, whose melt depth must grow with power.
    fn in_power_series(self) -> bool {
        matches!(
            self,
            Self::W50 | Self::W100 | Self::W150 | Self::W200 | Self::W300
        )
    }

    /// The artificial speed of sound c0 (m/s): `geometric_fit_c0` for geometric-fit, else `c0`.
    fn sound_speed(self, p: &LpbfParams) -> f64 {
        match self {
            Self::GeometricFit200 => p.geometric_fit_c0,
            _ => p.c0,
        }
    }

    fn schemes(self) -> (CurvatureScheme, GradientScheme) {
        match self {
            Self::GeometricFit200 => (
                CurvatureScheme::GeometricFit,
                GradientScheme::InterpolationFit,
            ),
            _ => (CurvatureScheme::Geometric, GradientScheme::Interpolation),
        }
    }

    fn colour(self) -> plotters::style::RGBColor {
        let k = Self::ALL.iter().position(|&v| v == self).expect("listed");
        crate::plot::PALETTE[[0, 1, 2, 3, 6, 5, 4, 0][k]]
    }
}

case_params! {
    /// Parameters of the LPBF track (defaults: Table 4 and Section 6.2 of the paper; the scene's sizes, the powder's gaps and the sound speed are ours, reference README).
    pub struct LpbfParams {
        /// Initial particle spacing (the paper's 1 um at the full profile).
        dx: f64 = 2.0e-6, "m", Allowed::closed(0.25e-6, 10.0e-6);
        /// Length of the beam's travel over the bed.
        track_length: f64 = 200.0e-6, "m", Allowed::positive();
        /// Substrate beyond the beam's start and end (the powder covers it from half this length).
        margin: f64 = 50.0e-6, "m", Allowed::positive();
        /// Depth D of the substrate below its top.
        depth: f64 = 100.0e-6, "m", Allowed::positive();
        /// The material (Table 4).
        material: String = "316l".to_string(), "-", Allowed::Material { constant: false };
        /// Diameter of the powder grains (Section 6.2).
        powder_diameter: f64 = 27.0e-6, "m", Allowed::positive();
        /// Largest gap between neighbouring grains, over the diameter: each gap is uniform in [0, this] (not in the paper; 0.5 gives a packing near 0.6).
        powder_gap: f64 = 0.5, "1", Allowed::closed(0.0, 5.0);
        /// Seed of the powder's gaps.
        seed: u64 = 2014, "-", Allowed::non_negative();
        /// 1/e^2 beam radius r_b of Eq. (65) (Section 6.2).
        beam_radius: f64 = 27.0e-6, "m", Allowed::positive();
        /// Absorption coefficient alpha (Table 4).
        absorptivity: f64 = 0.27, "1", Allowed::open_closed(0.0, 1.0);
        /// Scanning speed v (Section 6.2).
        speed: f64 = 2.0, "m/s", Allowed::closed(0.01, 100.0);
        /// Initial and ambient temperature, and the temperature of the Dirichlet walls.
        t0: f64 = 300.0, "K", Allowed::positive();
        /// Gravity g (downward).
        gravity: f64 = 9.81, "m/s^2", Allowed::non_negative();
        /// Artificial speed of sound c0 (not in the paper: the density error below 3 %, reference README).
        c0: f64 = 100.0, "m/s", Allowed::positive();
        /// The artificial speed of sound of the geometric-fit variant, chosen as the paper chooses c0 (the density error below 3 %): at c0 the transient where a grain meets the melt reaches 6.6 % with the unbiased curvature (README, the density transient of geometric-fit). Its shifting Mach number is shifting_mach c0 / geometric_fit_c0 (the same melt speed).
        geometric_fit_c0: f64 = 150.0, "m/s", Allowed::positive();
        /// delta-SPH coefficient delta (Eq. 4).
        delta: f64 = 0.1, "1", Allowed::closed(0.0, 1.0);
        /// XSPH coefficient epsilon (Section 4.4); 0 switches XSPH off.
        xsph: f64 = 0.5, "1", Allowed::closed(0.0, 1.0);
        /// Monaghan's (2000) tensile correction epsilon (Section 4.4, as texturing-ti6al4v); 0 switches it off.
        tensile_correction: f64 = 0.2, "1", Allowed::closed(0.0, 1.0);
        /// Particle shifting (Eqs. 49-53) in the melt.
        shifting: bool = true, "-", Allowed::Any;
        /// Mach number that sets alpha_s = Ma (Sun et al. 2017): the largest melt speed over c0.
        shifting_mach: f64 = 0.04, "1", Allowed::open_closed(0.0, 1.0);
        /// A shifted particle carries its density, and its enthalpy where its stencil lies on one side of the phase band, to its new position (first-order Taylor correction, as texturing-ti6al4v; README, 'Shifting and the energy audit').
        shifting_taylor: bool = true, "-", Allowed::Any;
        /// Surface delta function of the tension force: each variant's scheme's default (Eq. 25 for the paper's scheme, the band delta for geometric-fit), or eq25, surface-layer, band, spread-layer (README, the density transient of geometric-fit).
        surface_delta: DeltaChoice = DeltaChoice::Default, "-", Allowed::OneOf(DeltaChoice::NAMES);
        /// Variants to run.
        variants: Vec<LpbfVariant> = LpbfVariant::defaults(), "-", Allowed::OneOf(LpbfVariant::NAMES);
        /// The longest time after the beam switches off: the run ends earlier, when every particle is solid again.
        cooling_time: f64 = 20.0e-6, "s", Allowed::positive();
        /// Output interval of the time series.
        output_dt: f64 = 1.0e-6, "s", Allowed::positive();
        /// Stop when the relative density error of a fluid particle passes this (the paper keeps it under 3 %, the gate `max_density_error`).
        density_error_limit: f64 = 0.1, "1", Allowed::open_closed(0.0, 1.0);
    }
    check = consistency;
}

/// The consistency check: a grain must span the coarsest disc the curvature schemes are
/// measured on. (A track shorter than about 1.5 beam radii has no steady part: its rows of the
/// steady part are NaN and fail their gates; it is not refused here, since a check relating two
/// keys would blame `track_length` when `beam_radius` was the key set.)
fn consistency(p: &LpbfParams) -> Checked {
    consistency::body_resolution(
        p.dx,
        0.5 * p.powder_diameter,
        &format!(
            "a powder grain's radius, powder_diameter / 2 = {} m",
            0.5 * p.powder_diameter
        ),
    )?;
    Ok(Vec::new())
}

fn profile(p: Profile) -> Value {
    match p {
        // A coarse, short track: CI.
        Profile::Quick => json!({
            "dx": 4.0e-6, "track_length": 100.0e-6, "margin": 40.0e-6, "cooling_time": 10.0e-6,
            "c0": 150.0,
            "variants": ["50W", "100W", "200W", "bare-200W", "bare-200W-conduction"]
        }),
        Profile::Standard => json!({}),
        // The paper's particle size.
        // The paper's particle size; the capillary pressure of the curvature's scatter grows as
        // 1 / dx, so the sound speed rises with it (the density error below 3 %).
        Profile::Full => json!({"dx": 1.0e-6, "c0": 150.0, "variants": ["200W"]}),
    }
}

/// The case.
pub fn case() -> CaseDef<LpbfParams> {
    CaseDef {
        id: "lpbf-316l",
        description: "a Gaussian beam scans 316L powder on a substrate at 2 m/s, 50-200 W (Section 6.2, Table 4): melt depth, backward flow, no ejection",
        profile,
        run,
        particles: scene_particles,
    }
}

/// Length of the substrate (m): the track and a margin each side.
fn substrate_length(p: &LpbfParams) -> f64 {
    p.track_length + 2.0 * p.margin
}

/// Columns and rows of the substrate's lattice.
fn lattice(p: &LpbfParams) -> (usize, usize) {
    (
        (substrate_length(p) / p.dx).round() as usize,
        (p.depth / p.dx).round() as usize,
    )
}

pub(crate) fn scene_particles(p: &LpbfParams) -> f64 {
    let (c, r) = lattice(p);
    let l = WALL_LAYERS as f64;
    // The powder: at most one layer of grains a diameter high (a packing below 1).
    let powder = substrate_length(p) / p.dx * p.powder_diameter / p.dx;
    // In f64: absurd sizes saturate instead of wrapping round to a small count.
    c as f64 * r as f64 + (c as f64 + 2.0 * l) * l + powder
}

/// The powder bed: the grains' centres (m), left to right.
#[derive(Clone, Debug, PartialEq)]
pub struct PowderLayout {
    /// Centres of the grains, on y = R.
    pub centres: Vec<Vec2>,
    /// Grain radius R (m).
    pub radius: f64,
    /// Where the bed starts and ends along x (m).
    pub span: (f64, f64),
}

impl PowderLayout {
    /// The area fraction of the layer 0 <= y <= 2R over the bed's span taken by the grains.
    pub fn packing_fraction(&self) -> f64 {
        let grains = self.centres.len() as f64 * std::f64::consts::PI * self.radius * self.radius;
        grains / (2.0 * self.radius * (self.span.1 - self.span.0))
    }
}

/// The powder layout: from x = margin / 2 to L - margin / 2, grains of the diameter of the
/// parameters resting on the substrate (centres at y = R), each after a gap uniform in
/// [0, powder_gap x diameter] drawn from SplitMix64 of the seed (the same seed gives the same
/// bed on every machine).
pub fn powder_layout(p: &LpbfParams) -> PowderLayout {
    let r = 0.5 * p.powder_diameter;
    let span = (0.5 * p.margin, substrate_length(p) - 0.5 * p.margin);
    let mut rng = SplitMix64(p.seed);
    let mut centres = Vec::new();
    let mut x = span.0;
    loop {
        let gap = rng.uniform() * p.powder_gap * p.powder_diameter;
        let c = x + gap + r;
        if c + r > span.1 {
            break;
        }
        centres.push(Vec2::new(c, r));
        x = c + r;
    }
    PowderLayout {
        centres,
        radius: r,
        span,
    }
}

/// The bed: the substrate on the lattice, the powder grains (concentric rings whose
/// particles' volumes fill the disc of radius R: the outer ring at R - dx/2), every particle
/// of material solid at `t0`, then the Dirichlet walls under the substrate.
fn bed(p: &LpbfParams, rho0: f64, powder: bool) -> Particles {
    let (c, r) = lattice(p);
    let dx = p.dx;
    let lo = Vec2::new(0.0, -(r as f64) * dx);
    let hi = Vec2::new(c as f64 * dx, 0.0);
    let mut particles = Particles::new();
    for x in meltsph::geometry::lattice_block(lo, hi, dx) {
        particles.push(Kind::Solid, x, Vec2::zeros(), rho0, rho0 * dx * dx);
    }
    if powder {
        let layout = powder_layout(p);
        for &centre in &layout.centres {
            let pts = meltsph::geometry::ring_disc(centre, layout.radius - 0.5 * dx, dx);
            let mass =
                rho0 * std::f64::consts::PI * layout.radius * layout.radius / pts.len() as f64;
            for x in pts {
                particles.push(Kind::Solid, x, Vec2::zeros(), rho0, mass);
            }
        }
    }
    for x in meltsph::geometry::tank_walls(lo, hi, dx, WALL_LAYERS, true) {
        if x.y < lo.y {
            particles.push(Kind::Wall, x, Vec2::zeros(), rho0, rho0 * dx * dx);
        }
    }
    particles.enable_temperature(p.t0);
    particles.set_dirichlet(|_| true);
    particles
}

/// The moving beam of Eq. (65): on at t = 0 at x = margin, off at the end of the track.
fn beam(p: &LpbfParams, power: f64) -> Beam {
    Beam::Moving {
        power,
        radius: p.beam_radius,
        start: 0.0,
        end: p.track_length / p.speed,
        x0: p.margin,
        speed: p.speed,
    }
}

/// The physics of a track of `variant` at `power`.
fn physics(p: &LpbfParams, mat: &Material, power: f64, variant: LpbfVariant, rho0: f64) -> Physics {
    if variant == LpbfVariant::BareConduction200 {
        // The conduction estimate's model: heat transfer with constant properties, the melt
        // recorded (a phase change without latent heat, for "ever melted") and at rest (no
        // force acts: rho = rho0, p = 0 and u = 0 stay exact).
        let half = conduction_half_space(p, mat);
        let mut ph = Physics::new(p.dx, rho0, p.c0);
        ph.conduction = Some(meltsph::physics::Conduction::constant(half.k, half.cp));
        ph.laser = Some(Laser {
            beam: beam(p, power),
            absorptivity: p.absorptivity,
            grid: AbsorptionGrid::covering(0.0, substrate_length(p), p.dx),
        });
        ph.phase = Some(meltsph::phase::PhaseChange::new(
            mat.melting_temperature,
            mat.band,
            0.0,
        ));
        ph.density_error_limit = Some(p.density_error_limit);
        return ph;
    }
    let (curvature, gradient) = variant.schemes();
    let c0 = variant.sound_speed(p);
    let mut ph = melt::melt_physics(&melt::MeltModel {
        material: mat,
        dx: p.dx,
        rho0,
        c0,
        gravity: p.gravity,
        t0: p.t0,
        delta: p.delta,
        xsph: p.xsph,
        tensile_correction: p.tensile_correction,
        beam: beam(p, power),
        absorptivity: p.absorptivity,
        grid: (0.0, substrate_length(p)),
        curvature,
        gradient,
        recoil: false,
        // alpha_s = Ma: the same melt speed over this variant's sound speed.
        shifting_mach: p.shifting.then_some(p.shifting_mach * p.c0 / c0),
        shifting_taylor: p.shifting_taylor,
        density_error_limit: p.density_error_limit,
    });
    if let Some(t) = ph.surface.as_mut().and_then(|s| s.tension.as_mut()) {
        t.delta = p.surface_delta.resolve(curvature);
    }
    ph
}

/// The scene of one variant: the bed and its physics.
pub fn scene(p: &LpbfParams, mat: &Material, variant: LpbfVariant) -> (Particles, Physics) {
    let rho0 = mat.reference_density(p.t0);
    (
        bed(p, rho0, variant.powder()),
        physics(p, mat, variant.power(), variant, rho0),
    )
}

/// The steady part of the track (m): from a third of the track, past the start's transient,
/// to one beam radius before the beam's end, where the pool of the track's end begins.
pub fn steady_window(p: &LpbfParams) -> (f64, f64) {
    (
        p.margin + p.track_length / 3.0,
        p.margin + p.track_length - p.beam_radius,
    )
}

/// Particles of material detached from the bed: those not connected to the substrate's
/// interior (material below y = -dx) by a chain of material particles less than 1.5 dx
/// apart (a liquid's neighbours sit about dx apart, a grain's lowest particle about dx above
/// the substrate's top row). A particle detached at the end of the run has been ejected (a
/// droplet or a single particle, however small; the paper claims none); one detached for a
/// while that rejoins the melt is counted apart ([`Track::detached`]).
pub fn detached(p: &Particles, dx: f64) -> usize {
    let link = 1.5 * dx;
    let cell_of = |x: Vec2| ((x.x / link).floor() as i64, (x.y / link).floor() as i64);
    let material: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i].is_material()).collect();
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for &i in &material {
        cells.entry(cell_of(p.pos[i])).or_default().push(i);
    }
    let mut reached = vec![false; p.len()];
    let mut stack: Vec<usize> = Vec::new();
    for &i in &material {
        if p.pos[i].y < -dx {
            reached[i] = true;
            stack.push(i);
        }
    }
    while let Some(i) = stack.pop() {
        let (cx, cy) = cell_of(p.pos[i]);
        for ox in -1..=1 {
            for oy in -1..=1 {
                let Some(list) = cells.get(&(cx + ox, cy + oy)) else {
                    continue;
                };
                for &j in list {
                    if !reached[j] && (p.pos[j] - p.pos[i]).norm() < link {
                        reached[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
    }
    material.iter().filter(|&&i| !reached[i]).count()
}

/// The mean velocity along the scan (m/s, negative backward) of the fluid surface particles
/// behind the beam, within 4 beam radii of its centre `xc`; None when there are none.
fn backward_flow(sim: &Simulation, xc: f64, p: &LpbfParams) -> Option<f64> {
    let s = sim.surface()?;
    let pp = sim.particles();
    if s.class.len() != pp.len() {
        return None;
    }
    let dir = p.speed.signum();
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..pp.len() {
        let behind = dir * (xc - pp.pos[i].x);
        if pp.kind[i] == Kind::Fluid
            && s.class[i] == SurfaceClass::Surface
            && behind > 0.0
            && behind < 4.0 * p.beam_radius
        {
            sum += dir * pp.vel[i].x;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// The fractions of the beam's travel at which the fields are kept (Fig. 16 shows the track
/// at 50, 150 and 450 us of a longer one).
const SNAPSHOT_FRACTIONS: [f64; 3] = [0.25, 0.5, 1.0];

/// What a run records as it samples (a checkpoint holds it with the simulation's state).
#[derive(Serialize, Deserialize)]
struct Record {
    max_temperature: f64,
    max_speed: f64,
    max_density_error: f64,
    max_detached: usize,
    /// The highest top of material over the run (m).
    max_height: f64,
    /// Sum and count of the backward-flow samples over the steady part.
    backward_sum: f64,
    backward_samples: usize,
    /// Samples in the steady part without a liquid surface behind the beam.
    backward_missing: usize,
    frames: Vec<Frame>,
    snapshots_taken: usize,
    /// (t, hottest, deepest ever-melted below y = 0) at each sample.
    history: Vec<(f64, f64, f64)>,
    next_sample: f64,
    resolidified: bool,
    rows: Vec<(f64, Vec<f64>)>,
}

impl Default for Record {
    fn default() -> Self {
        Self {
            max_temperature: 0.0,
            max_speed: 0.0,
            max_density_error: 0.0,
            max_detached: 0,
            max_height: f64::NEG_INFINITY,
            backward_sum: 0.0,
            backward_samples: 0,
            backward_missing: 0,
            frames: Vec::new(),
            snapshots_taken: 0,
            history: Vec::new(),
            next_sample: 0.0,
            resolidified: false,
            rows: Vec::new(),
        }
    }
}

/// What a track gives (the numbers of its metric rows and what its plots need).
#[derive(Clone, Debug)]
pub struct Track {
    /// The variant's name.
    pub name: String,
    /// Laser power (W) and speed (m/s).
    pub power: f64,
    /// See `power`.
    pub speed: f64,
    /// Mean, standard deviation and largest melt depth over the steady part (m).
    pub melt_depth: f64,
    /// See `melt_depth`.
    pub melt_depth_std: f64,
    /// See `melt_depth`.
    pub melt_depth_max: f64,
    /// Mean height of the resolidified track above y = 0 over the steady part (m).
    pub track_height: f64,
    /// Hottest material over the run (K).
    pub peak_temperature: f64,
    /// Mean backward flow over the steady part (m/s; NaN if never sampled).
    pub backward_flow: f64,
    /// Particles detached from the bed at the end of the run: ejected.
    pub ejected: usize,
    /// The largest number of particles detached at a sample (rejoined later, if `ejected` is
    /// smaller).
    pub detached: usize,
    /// The highest top of material over the run (m).
    pub max_height: f64,
    /// Largest speed (m/s) and density error of the run.
    pub max_speed: f64,
    /// See `max_speed`.
    pub max_density_error: f64,
    /// The energy audit's error, and the absorbed energy (J/m).
    pub energy_balance_error: f64,
    /// See `energy_balance_error`.
    pub absorbed: f64,
    /// Whether every particle is solid again at the end, and when it ended (s).
    pub resolidified: bool,
    /// See `resolidified`.
    pub end_time: f64,
    /// (x, melt depth) of every column of the track, and (x, height) of the surface (m).
    pub depth_profile: Vec<(f64, f64)>,
    /// See `depth_profile`.
    pub surface: Vec<(f64, f64)>,
    /// The frames at the snapshot fractions and the end.
    pub frames: Vec<Frame>,
    /// (t, peak T, deepest ever-melted) at each sample.
    pub history: Vec<(f64, f64, f64)>,
    /// Particles and steps of the run, and its wall time.
    pub stats: RunStats,
}

/// The per-column melt depth over [lo, lo + columns dx]: the lower edge of the deepest
/// ever-melted particle below y = 0, 0 in a column where no particle below the substrate's
/// top has melted (the melt did not reach the substrate).
fn depth_profile(sim: &Simulation, columns: usize, dx: f64) -> Vec<(f64, f64)> {
    let sp = sim.particles();
    let phase = sim.physics().phase.as_ref().expect("phase change on");
    let max_t = sp
        .max_temperature
        .as_deref()
        .expect("phase change records it");
    let melted: Vec<Vec2> = (0..sp.len())
        .filter(|&i| sp.kind[i].is_material() && phase.ever_melted(max_t[i]))
        .map(|i| sp.pos[i])
        .collect();
    let mut depth: Vec<(f64, f64)> = (0..columns).map(|c| ((c as f64 + 0.5) * dx, 0.0)).collect();
    for (x, d) in melt::melt_boundary(&melted, 0.0, columns, dx) {
        let c = (x / dx).floor() as usize;
        depth[c].1 = d.max(0.0);
    }
    depth
}

/// Mean and standard deviation of the values at x inside `window`, and their largest.
fn window_stats(points: &[(f64, f64)], window: (f64, f64)) -> (f64, f64, f64) {
    let inside: Vec<f64> = points
        .iter()
        .filter(|&&(x, _)| x >= window.0 && x <= window.1)
        .map(|&(_, v)| v)
        .collect();
    if inside.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let n = inside.len() as f64;
    let mean = inside.iter().sum::<f64>() / n;
    let var = inside.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let max = inside.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, var.sqrt(), max)
}

/// Runs one track of `variant` at the variant's power and the parameters' speed (the process
/// map passes its own power and speed through `p` and `power`). With `ctx`, the run writes its
/// time series, VTK files, progress and checkpoints; without, it only computes (the process
/// map's runs, in parallel).
pub fn run_track(
    p: &LpbfParams,
    mat: &Material,
    name: &str,
    power: f64,
    variant: LpbfVariant,
    mut ctx: Option<&mut RunContext>,
    timeseries: Option<&mut TimeSeries>,
) -> Result<Track, CaseError> {
    let rho0 = mat.reference_density(p.t0);
    let particles = bed(p, rho0, variant.powder());
    let physics = physics(p, mat, power, variant, rho0);
    let phase = physics.phase.clone().expect("phase change on");
    let laser_beam = physics.laser.as_ref().expect("laser on").beam.clone();
    let dx = p.dx;
    let (columns, _) = lattice(p);
    let window = steady_window(p);
    let beam_end = p.track_length / p.speed;
    let max_time = beam_end + p.cooling_time;
    let snapshot_times: Vec<f64> = SNAPSHOT_FRACTIONS.iter().map(|f| f * beam_end).collect();
    let mut sim = Simulation::new(particles, physics).map_err(CaseError::sim(name))?;

    let started = Instant::now();
    let mut io = Duration::ZERO;
    let mut leg = match ctx.as_deref_mut() {
        Some(c) => c.begin_leg(name, &mut sim, Record::default())?,
        None => crate::checkpoint::Leg::transient(name, Record::default(), sim.counters().steps),
    };
    if !leg.done
        && let Some(c) = ctx.as_deref_mut()
    {
        c.progress.start(name, max_time);
    }
    while !leg.done {
        let rec = &mut leg.record;
        let t = sim.time();
        let pp = sim.particles();
        let (fluid, hottest) = melt::fluid_and_hottest(pp);
        rec.max_temperature = rec.max_temperature.max(hottest);
        let density_error = observe::max_density_error(pp, rho0);
        rec.max_speed = rec.max_speed.max(observe::max_speed(pp));
        rec.max_density_error = rec.max_density_error.max(density_error);
        if let Some(&at) = snapshot_times.get(rec.snapshots_taken)
            && (t - at).abs() <= 1e-12 * at
        {
            rec.frames.push(Frame::of(&sim));
            rec.snapshots_taken += 1;
        }
        if t >= rec.next_sample * (1.0 - 1e-12) {
            let detached_now = detached(pp, dx);
            rec.max_detached = rec.max_detached.max(detached_now);
            let top = (0..pp.len())
                .filter(|&i| pp.kind[i].is_material())
                .map(|i| pp.pos[i].y + 0.5 * dx)
                .fold(f64::NEG_INFINITY, f64::max);
            rec.max_height = rec.max_height.max(top);
            if let Some(xc) = laser_beam.centre(t)
                && xc >= window.0
                && xc <= window.1 + p.beam_radius
            {
                match backward_flow(&sim, xc, p) {
                    Some(u) => {
                        rec.backward_sum += u;
                        rec.backward_samples += 1;
                    }
                    None => rec.backward_missing += 1,
                }
            }
            let deepest = slab::melt_depth(pp, &phase);
            let eb = sim.energy_balance().map_or(f64::NAN, |b| b.error());
            rec.rows.push((
                t,
                vec![
                    hottest,
                    deepest,
                    fluid as f64,
                    rec.max_speed,
                    density_error,
                    detached_now as f64,
                    eb,
                    crate::conservation::material_mass(pp),
                ],
            ));
            rec.history.push((t, hottest, deepest));
            rec.next_sample += p.output_dt;
        }
        if let Some(c) = ctx.as_deref_mut() {
            io += melt::write_snapshot(c, name, &sim, false)?;
        }
        if t > beam_end && fluid == 0 {
            rec.resolidified = true;
            break;
        }
        if t >= max_time * (1.0 - 1e-12) {
            break;
        }
        // Land exactly on the beam's end, the snapshot times and the samples.
        let mut stop = max_time.min(rec.next_sample.max(t));
        if t < beam_end {
            stop = stop.min(beam_end);
        }
        if let Some(&at) = snapshot_times.get(rec.snapshots_taken) {
            stop = stop.min(at);
        }
        if stop <= t {
            stop = max_time.min(t + p.output_dt);
        }
        if let Err(e) = sim.step_until(stop) {
            // The rows sampled so far reach the time series also when the simulation stops,
            // and its state there ends the snapshot series.
            if let Some(ts) = timeseries {
                ts.push_rows(name, std::mem::take(&mut leg.record.rows));
            }
            if let Some(c) = ctx.as_deref_mut() {
                melt::write_snapshot(c, name, &sim, true)?;
            }
            return Err(CaseError::sim(name)(e));
        }
        if let Some(c) = ctx.as_deref_mut() {
            c.progress
                .update(sim.time(), sim.counters().steps - leg.first_step);
            c.save_if_due(&leg, &sim, leg.wall_before + started.elapsed() - io)?;
        }
    }
    if let Some(c) = ctx.as_deref_mut() {
        io += melt::write_snapshot(c, name, &sim, true)?;
    }
    let wall = leg.wall_before + started.elapsed() - io;
    if let Some(c) = ctx {
        c.end_leg(&leg, &sim, wall)?;
    }
    let steps = sim.counters().steps - leg.first_step;
    let rec = leg.record;
    if let Some(ts) = timeseries {
        ts.push_rows(name, rec.rows);
    }
    let mut frames = rec.frames;
    frames.push(Frame::of(&sim));
    let profile = depth_profile(&sim, columns, dx);
    let (melt_depth, melt_depth_std, melt_depth_max) = window_stats(&profile, window);
    let surface = melt::surface_height(sim.particles(), 0.0, columns, dx);
    let (track_height, _, _) = window_stats(&surface, window);
    let balance = sim.energy_balance().expect("heat transfer is on");
    Ok(Track {
        name: name.to_string(),
        power,
        speed: p.speed,
        melt_depth,
        melt_depth_std,
        melt_depth_max,
        track_height,
        peak_temperature: rec.max_temperature,
        backward_flow: if rec.backward_samples > 0 && rec.backward_missing == 0 {
            rec.backward_sum / rec.backward_samples as f64
        } else {
            f64::NAN
        },
        ejected: detached(sim.particles(), dx),
        detached: rec.max_detached,
        max_height: rec.max_height,
        max_speed: rec.max_speed,
        max_density_error: rec.max_density_error,
        energy_balance_error: balance.error(),
        absorbed: balance.audit.laser,
        resolidified: rec.resolidified,
        end_time: sim.time(),
        depth_profile: profile,
        surface,
        frames,
        history: rec.history,
        stats: RunStats {
            variant: name.to_string(),
            particles: sim.particles().len(),
            steps,
            wall_time: wall,
        },
    })
}

/// The enthalpy per unit volume that brings the solid from `t0` to the melting temperature
/// (J/m^3): rho0 times the integral of c_p (the band's apparent heat capacity holds the latent
/// heat, so half of it is in), by the midpoint rule over 1 K steps.
pub fn melting_enthalpy(mat: &Material, t0: f64) -> f64 {
    let tm = mat.melting_temperature;
    let n = ((tm - t0).ceil() as usize).max(1);
    let step = (tm - t0) / n as f64;
    let integral: f64 = (0..n)
        .map(|k| mat.heat_capacity.at(t0 + (k as f64 + 0.5) * step) * step)
        .sum();
    mat.reference_density(t0) * integral
}

/// The energy bound on the mean melt depth of a bare substrate (m): the laser energy absorbed
/// per unit length of the track, alpha int I dx / v = alpha P sqrt(2 / pi) / (r_b v) (J/m^2 in
/// the 2D convention), spent on nothing but bringing the substrate under the track to T_m. In
/// the steady part of a track every unit of length receives this energy, so the mean depth that
/// reaches T_m cannot be deeper (losses, superheat and lateral conduction make it shallower).
pub fn energy_bound_depth(p: &LpbfParams, mat: &Material, power: f64) -> f64 {
    let per_length = p.absorptivity * power * (2.0 / std::f64::consts::PI).sqrt()
        / (p.beam_radius * p.speed.abs());
    per_length / melting_enthalpy(mat, p.t0)
}

/// The conduction-limited melt depth of a bare substrate over the steady part of the track
/// (m): the exact solution of the half-space heated by the same beam ([`HalfSpace::gaussian`],
/// the `moving-source` solution in the same 2D convention: on from t = 0 at x = margin, off at
/// the end of the track), with the solid's constant properties at `t0` and no latent heat. In
/// each of 9 columns spread over the steady window, the deepest point the isotherm T_m reaches
/// between the beam's passing and `end_time` (41 times, each depth by bisection to 1e-4 of
/// r_b); their mean. In 2D the heat of a line beam spreads slowly, so the isotherm keeps
/// deepening long after the beam has passed (the quasi-steady depth is reached hundreds of
/// micrometres behind it, README): the estimate is taken over the run's own time.
pub fn conduction_depth(p: &LpbfParams, mat: &Material, power: f64, end_time: f64) -> f64 {
    let half = conduction_half_space(p, mat);
    let r = p.beam_radius;
    let beam_end = p.track_length / p.speed.abs();
    let flux = GaussianFlux {
        q0: p.absorptivity * 2.0 * power / (std::f64::consts::PI * r * r),
        radius: r,
        x0: p.margin,
        speed: p.speed,
        start: 0.0,
        end: beam_end,
    };
    let tm = mat.melting_temperature;
    let window = steady_window(p);
    let depth_at = |x: f64, t: f64| -> f64 {
        if half.gaussian(&flux, x, 0.0, t) < tm {
            return 0.0;
        }
        let (mut lo, mut hi) = (0.0, r);
        while half.gaussian(&flux, x, hi, t) >= tm {
            hi *= 2.0;
        }
        while hi - lo > 1e-4 * r {
            let mid = 0.5 * (lo + hi);
            if half.gaussian(&flux, x, mid, t) >= tm {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let columns = 9;
    let deepest: Vec<f64> = (0..columns)
        .into_par_iter()
        .map(|c| {
            let x = window.0 + (window.1 - window.0) * c as f64 / (columns - 1) as f64;
            let passing = ((x - p.margin) / p.speed.abs()).max(0.0);
            (0..=40)
                .map(|k| passing + (end_time - passing) * k as f64 / 40.0)
                .map(|t| depth_at(x, t))
                .fold(0.0, f64::max)
        })
        .collect();
    deepest.iter().sum::<f64>() / columns as f64
}

/// The half-space of the conduction estimate: the solid's properties at `t0`.
fn conduction_half_space(p: &LpbfParams, mat: &Material) -> HalfSpace {
    HalfSpace {
        k: mat.conductivity.at(p.t0),
        rho: mat.reference_density(p.t0),
        cp: mat.heat_capacity.at(p.t0),
        t0: p.t0,
    }
}

/// The case's run: every variant of `variants`.
pub(crate) fn run(p: &LpbfParams, ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mat = crate::material::load(&p.material).map_err(|e| CaseError::Other(e.into()))?;
    let mut out = CaseOutput {
        timeseries: TimeSeries::new(&[
            "peak_temperature_K",
            "ever_melted_depth_m",
            "fluid_particles_1",
            "max_speed_m_per_s",
            "density_error_1",
            "detached_particles_1",
            "energy_balance_error_1",
            crate::conservation::MASS,
        ]),
        ..Default::default()
    };
    let layout = powder_layout(p);
    out.metrics.extend([
        MetricRow::info("powder", "packing_fraction", layout.packing_fraction(), "1"),
        MetricRow::info("powder", "grains", layout.centres.len() as f64, "1"),
    ]);
    let um = 1.0e6;
    let mut tracks = Vec::new();
    for &variant in &p.variants {
        let name = variant.name();
        let r = run_track(
            p,
            &mat,
            name,
            variant.power(),
            variant,
            Some(ctx),
            Some(&mut out.timeseries),
        );
        let Some(track) = out.keep_going(r)? else {
            continue;
        };
        out.metrics.extend(track_rows(&track));
        let phase = mat.phase_change();
        let end = track.frames.last().expect("the end's frame");
        out.metrics.push(MetricRow::info(
            name,
            "melt_void_area_um2",
            melt::melt_void_area(end, |q| phase.ever_melted(q.max_t), p.dx) * um * um,
            "um^2",
        ));
        if matches!(
            variant,
            LpbfVariant::Bare200 | LpbfVariant::BareConduction200
        ) {
            let conduction = conduction_depth(p, &mat, variant.power(), track.end_time);
            let bound = energy_bound_depth(p, &mat, variant.power());
            out.metrics.extend([
                MetricRow::info(name, "conduction_melt_depth_um", conduction * um, "um"),
                MetricRow::info(name, "energy_bound_melt_depth_um", bound * um, "um"),
                MetricRow::info(
                    name,
                    "melt_depth_over_conduction",
                    track.melt_depth / conduction,
                    "1",
                ),
                MetricRow::info(
                    name,
                    "melt_depth_over_energy_bound",
                    track.melt_depth / bound,
                    "1",
                ),
            ]);
            if variant == LpbfVariant::BareConduction200 {
                out.metrics.push(
                    MetricRow::info(
                        name,
                        "melt_depth_vs_conduction_um",
                        track.melt_depth * um,
                        "um",
                    )
                    .with_reference(conduction * um),
                );
            } else {
                out.metrics.push(MetricRow::info(
                    name,
                    "conduction_deficit",
                    (conduction - track.melt_depth) / conduction,
                    "1",
                ));
            }
        }
        out.runs.push(track.stats.clone());
        tracks.push((variant, track));
    }
    // Fig. 18: the melt depth grows with the power.
    let series: Vec<&Track> = tracks
        .iter()
        .filter(|(v, _)| v.in_power_series())
        .map(|(_, t)| t)
        .collect();
    if series.len() >= 2 {
        let mut sorted = series.clone();
        sorted.sort_by(|a, b| a.power.total_cmp(&b.power));
        let violations = sorted
            .windows(2)
            .filter(|w| !(w[1].melt_depth > w[0].melt_depth))
            .count();
        out.metrics.push(MetricRow::info(
            "50W-200W",
            "melt_depth_order_violations",
            violations as f64,
            "1",
        ));
    }
    plots(p, &mat, &tracks, ctx, &mut out)?;
    Ok(out)
}

/// The metric rows of one track.
pub fn track_rows(t: &Track) -> Vec<MetricRow> {
    let um = 1.0e6;
    let name = t.name.as_str();
    vec![
        MetricRow::info(name, crate::metrics::COMPLETED, 1.0, "1").with_reference(1.0),
        MetricRow::info(
            name,
            "resolidified",
            f64::from(u8::from(t.resolidified)),
            "1",
        )
        .with_reference(1.0),
        MetricRow::info(name, "end_time_us", t.end_time * 1.0e6, "us"),
        MetricRow::info(name, "power_W", t.power, "W"),
        MetricRow::info(name, "speed_m_s", t.speed, "m/s"),
        MetricRow::info(name, "melt_depth_um", t.melt_depth * um, "um"),
        MetricRow::info(name, "melt_depth_std_um", t.melt_depth_std * um, "um"),
        MetricRow::info(name, "melt_depth_max_um", t.melt_depth_max * um, "um"),
        MetricRow::info(name, "track_height_um", t.track_height * um, "um"),
        MetricRow::info(name, "peak_temperature_K", t.peak_temperature, "K"),
        MetricRow::info(name, "max_speed_m_s", t.max_speed, "m/s"),
        MetricRow::info(name, "backward_flow_m_s", t.backward_flow, "m/s"),
        MetricRow::info(name, "ejected_particles", t.ejected as f64, "1"),
        MetricRow::info(name, "detached_particles_max", t.detached as f64, "1"),
        MetricRow::info(name, "max_material_height_um", t.max_height * um, "um"),
        MetricRow::info(name, "max_density_error", t.max_density_error, "1"),
        MetricRow::info(name, "energy_balance_error", t.energy_balance_error, "1"),
        MetricRow::info(name, "absorbed_energy", t.absorbed, "J/m"),
    ]
}

fn plots(
    p: &LpbfParams,
    mat: &Material,
    tracks: &[(LpbfVariant, Track)],
    ctx: &mut RunContext,
    out: &mut CaseOutput,
) -> Result<(), CaseError> {
    let um = 1.0e6;
    let us = 1.0e6;
    let tm = mat.melting_temperature;
    let width = substrate_length(p);
    // Markers of about 0.7 dx on a plot 800 px wide.
    let radius = ((0.35 * p.dx / width * 800.0).round() as u32).clamp(1, 8);
    // The maps show the bed to 1.2 times the deepest melt below the substrate's top.
    let deepest = tracks
        .iter()
        .map(|(_, t)| t.melt_depth_max)
        .filter(|d| d.is_finite())
        .fold(2.0 * p.powder_diameter, f64::max);
    let view_depth = 1.2 * deepest;
    for (variant, t) in tracks {
        let name = variant.name();
        // Fig. 16: temperature snapshots (every variant: the powers differ in the pool's size).
        for f in &t.frames {
            let map = ParticleMap {
                title: format!(
                    "T at t = {:.0} us, {name}, v = {} m/s",
                    f.time * us,
                    p.speed
                ),
                field_label: "T (K)".into(),
                particles: f
                    .material
                    .iter()
                    .filter(|q| q.pos.y >= -view_depth)
                    .map(|q| ((q.pos.x, q.pos.y), q.t))
                    .collect(),
                walls: Vec::new(),
                arrows: Vec::new(),
                range: Some((p.t0, mat.boiling_temperature)),
                length_unit: (1.0e-6, "um"),
                radius,
            };
            let file = format!("snapshot_{name}_{:03.0}us.png", f.time * us);
            map.save(&ctx.out.join(&file))?;
            out.plots.push(file);
        }
        // Fig. 18: the ever-melted particles at the end.
        let last = t.frames.last().expect("the end is a frame");
        let map = ParticleMap {
            title: format!(
                "Melt track, {name}: max T reached, capped at T_m = {tm:.0} K (yellow: melted)"
            ),
            field_label: "max T (K)".into(),
            particles: last
                .material
                .iter()
                .filter(|q| q.pos.y >= -view_depth)
                .map(|q| ((q.pos.x, q.pos.y), q.max_t.min(tm)))
                .collect(),
            walls: Vec::new(),
            arrows: Vec::new(),
            range: Some((p.t0, tm)),
            length_unit: (1.0e-6, "um"),
            radius,
        };
        let file = format!("melt_track_{name}.png");
        map.save(&ctx.out.join(&file))?;
        out.plots.push(file);
        // Fig. 17: the velocity field behind the beam, half-way along the track.
        if let Some(f) = t
            .frames
            .iter()
            .find(|f| (f.time - 0.5 * p.track_length / p.speed).abs() < 1e-12)
        {
            let xc = p.margin + p.speed * f.time;
            let (x_lo, x_hi) = (xc - 5.0 * p.beam_radius, xc + 1.5 * p.beam_radius);
            let top_speed = f
                .material
                .iter()
                .filter(|q| q.kind == Kind::Fluid)
                .map(|q| q.vel.norm())
                .fold(0.0, f64::max)
                .max(1e-3);
            // The largest arrow is 4 dx long.
            let scale = 4.0 * p.dx / top_speed;
            let view_y = -0.6 * view_depth;
            let map = ParticleMap {
                title: format!(
                    "T and fluid velocity, t = {:.0} us, beam at {:.0} um, {name} (1 m/s = {:.2} um)",
                    f.time * us,
                    xc * um,
                    scale * um
                ),
                field_label: "T (K)".into(),
                particles: f
                    .material
                    .iter()
                    .filter(|q| q.pos.x >= x_lo && q.pos.x <= x_hi && q.pos.y >= view_y)
                    .map(|q| ((q.pos.x, q.pos.y), q.t))
                    .collect(),
                walls: Vec::new(),
                arrows: melt::velocity_arrows(f, 3.0 * p.dx, scale)
                    .into_iter()
                    .filter(|&((x, y), _)| x >= x_lo && x <= x_hi && y >= view_y)
                    .collect(),
                range: Some((p.t0, mat.boiling_temperature)),
                length_unit: (1.0e-6, "um"),
                radius: ((0.35 * p.dx / (x_hi - x_lo) * 800.0).round() as u32).clamp(1, 8),
            };
            let file = format!("velocity_{name}.png");
            map.save(&ctx.out.join(&file))?;
            out.plots.push(file);
        }
    }
    if tracks.is_empty() {
        return Ok(());
    }
    let window = steady_window(p);
    // The melt depth and the surface along the track, every variant on one chart.
    let mut profile = LineChart::new(
        format!(
            "Melt depth and resolidified surface along the track (steady part {:.0}-{:.0} um)",
            window.0 * um,
            window.1 * um
        ),
        "x (um)",
        "y (um), 0 = substrate top",
    );
    profile.legend = Legend::LowerRight;
    for (variant, t) in tracks {
        profile.add(
            Series::new(
                format!("{}: melt boundary", variant.name()),
                t.depth_profile
                    .iter()
                    .map(|&(x, d)| (x * um, -d * um))
                    .collect(),
                Mark::Line,
            )
            .color(variant.colour()),
        );
        profile.add(
            Series::new(
                format!("{}: surface", variant.name()),
                t.surface.iter().map(|&(x, h)| (x * um, h * um)).collect(),
                Mark::Dashed,
            )
            .color(variant.colour()),
        );
    }
    let file = "track_profile.png".to_string();
    profile.save(&ctx.out.join(&file))?;
    out.plots.push(file);

    // Melt depth against power, with the bare substrate's conduction estimate and energy bound.
    let mut chart = LineChart::new(
        format!(
            "Melt depth over the steady part against laser power, v = {} m/s",
            p.speed
        ),
        "P (W)",
        "melt depth below the substrate top (um)",
    );
    chart.legend = Legend::UpperLeft;
    let powder: Vec<(f64, f64)> = tracks
        .iter()
        .filter(|(v, _)| v.in_power_series())
        .map(|(_, t)| (t.power, t.melt_depth * um))
        .collect();
    chart.add(
        Series::new(
            "powder bed, the paper's schemes (mean)",
            powder,
            Mark::LineDots,
        )
        .color(LpbfVariant::W200.colour()),
    );
    for (variant, t) in tracks {
        if !variant.in_power_series() {
            chart.add(
                Series::new(
                    format!("{} (mean)", variant.name()),
                    vec![(t.power, t.melt_depth * um)],
                    Mark::Dots,
                )
                .color(variant.colour()),
            );
        }
    }
    let powers = [50.0, 100.0, 150.0, 200.0];
    let end_time = tracks[0].1.end_time;
    chart.add(
        Series::new(
            "bare substrate: conduction only (exact, solid properties, no latent heat)",
            powers
                .iter()
                .map(|&w| (w, conduction_depth(p, mat, w, end_time) * um))
                .collect(),
            Mark::Dashed,
        )
        .color(plotters::style::BLACK),
    );
    chart.add(
        Series::new(
            "bare substrate: energy bound (all absorbed heat melts the column)",
            powers
                .iter()
                .map(|&w| (w, energy_bound_depth(p, mat, w) * um))
                .collect(),
            Mark::Dashed,
        )
        .color(plotters::style::RGBColor(200, 30, 30)),
    );
    chart.x_range = Some((0.0, 225.0));
    let file = "melt_depth_vs_power.png".to_string();
    chart.save(&ctx.out.join(&file))?;
    out.plots.push(file);

    // Peak temperature against time.
    let mut peak = LineChart::new(
        "Peak temperature of the material against time",
        "t (us)",
        "max T (K)",
    );
    peak.legend = Legend::LowerRight;
    for (variant, t) in tracks {
        peak.add(
            Series::new(
                variant.name(),
                t.history
                    .iter()
                    .map(|&(s, tmax, _)| (s * us, tmax))
                    .collect(),
                Mark::Line,
            )
            .color(variant.colour()),
        );
    }
    let t_end = tracks.iter().map(|(_, t)| t.end_time).fold(0.0, f64::max) * us;
    for s in melt::phase_levels(mat, t_end) {
        peak.add(s);
    }
    let file = "peak_temperature.png".to_string();
    peak.save(&ctx.out.join(&file))?;
    out.plots.push(file);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick() -> LpbfParams {
        LpbfParams {
            dx: 4.0e-6,
            ..LpbfParams::default()
        }
    }

    #[test]
    fn the_powder_bed_is_the_same_for_a_seed_and_its_grains_rest_on_the_substrate_apart() {
        let p = quick();
        let a = powder_layout(&p);
        assert_eq!(a, powder_layout(&p));
        let mut q = p.clone();
        q.seed += 1;
        assert_ne!(a.centres, powder_layout(&q).centres);
        let r = a.radius;
        assert_eq!(r, 0.5 * p.powder_diameter);
        for w in a.centres.windows(2) {
            let gap = w[1].x - w[0].x - 2.0 * r;
            assert!(
                gap >= 0.0 && gap <= p.powder_gap * p.powder_diameter,
                "gap {gap}"
            );
        }
        for c in &a.centres {
            assert_eq!(c.y, r);
            assert!(c.x - r >= a.span.0 && c.x + r <= a.span.1);
        }
        // Gaps uniform in [0, 0.5 D]: a pitch of 1.25 D on average, a packing near
        // (pi / 4) / 1.25 = 0.63; the span's ends add a gap each.
        let f = a.packing_fraction();
        assert!(f > 0.5 && f < 0.7, "packing {f}");
        // No gap: the grains touch, a packing of (pi / 4) D N / span.
        q.powder_gap = 0.0;
        let b = powder_layout(&q);
        let ideal = std::f64::consts::PI / 4.0 * p.powder_diameter * b.centres.len() as f64
            / (b.span.1 - b.span.0);
        assert!((b.packing_fraction() - ideal).abs() < 1e-12);
    }

    /// The geometric-fit variant runs at its own sound speed with the shifting of the same
    /// melt speed (alpha_s = Ma, Sun et al. 2017); the paper's variants keep `c0`.
    #[test]
    fn the_geometric_fit_variant_has_its_own_sound_speed_and_the_same_melt_mach_number() {
        let p = LpbfParams {
            c0: 100.0,
            geometric_fit_c0: 150.0,
            shifting_mach: 0.04,
            ..quick()
        };
        let mat = crate::material::load("316l").unwrap();
        let alpha = |ph: &Physics| ph.shifting.as_ref().map(|s| s.alpha).unwrap();
        let (_, fit) = scene(&p, &mat, LpbfVariant::GeometricFit200);
        let (_, paper) = scene(&p, &mat, LpbfVariant::W200);
        assert_eq!(fit.c0, 150.0);
        assert_eq!(paper.c0, 100.0);
        // alpha_s = 4 CFL Ma with the acoustic CFL 0.25: Ma = 4 m/s / c0.
        assert!((alpha(&paper) - 0.04).abs() < 1e-15, "{}", alpha(&paper));
        assert!(
            (alpha(&fit) - 0.04 * 100.0 / 150.0).abs() < 1e-15,
            "{}",
            alpha(&fit)
        );
    }

    #[test]
    fn a_particle_apart_from_the_bed_is_detached_and_a_chain_to_it_joins_it() {
        let p = quick();
        let dx = p.dx;
        let mat = crate::material::load("316l").unwrap();
        let (mut particles, _) = scene(&p, &mat, LpbfVariant::W200);
        assert_eq!(detached(&particles, dx), 0, "the bed as built is connected");
        let top = particles
            .pos
            .iter()
            .map(|x| x.y)
            .fold(f64::NEG_INFINITY, f64::max);
        let x = Vec2::new(0.5 * substrate_length(&p), top + 1.6 * dx);
        particles.push(Kind::Fluid, x, Vec2::zeros(), 7500.0, 1.0);
        let n = particles.len();
        // The particle above the highest point of the bed, 1.6 dx away from it at least.
        let above = detached(&particles, dx);
        assert!(
            above >= 1,
            "a particle 1.6 dx above the bed is detached ({above})"
        );
        // Over the bare substrate before the powder's span (x < margin / 2): a particle
        // 1.6 dx above the substrate's top row (at -dx/2) is detached, one 1.4 dx above it is
        // joined to the bed.
        let layout = powder_layout(&p);
        let col = ((0.25 * p.margin) / dx).floor() * dx + 0.5 * dx;
        assert!(col + 2.0 * dx < layout.span.0);
        let mut q = particles.clone();
        q.push(
            Kind::Fluid,
            Vec2::new(col, 1.1 * dx),
            Vec2::zeros(),
            7500.0,
            1.0,
        );
        assert_eq!(detached(&q, dx), above + 1);
        let mut r = particles.clone();
        r.push(
            Kind::Fluid,
            Vec2::new(col, 0.9 * dx),
            Vec2::zeros(),
            7500.0,
            1.0,
        );
        assert_eq!(detached(&r, dx), above);
        assert_eq!(particles.len(), n);
    }

    #[test]
    fn the_energy_bound_is_the_absorbed_energy_per_length_over_the_melting_enthalpy() {
        let p = LpbfParams::default();
        let mat = crate::material::load("316l").unwrap();
        // Table 4: rho (c_p (T_s - 300) + the band's apparent c_p over its lower half).
        let h = 7500.0 * (711.2 * (1673.0 - 300.0) + (824.3 + 2.47e5 / 100.0) * 50.0);
        assert!((melting_enthalpy(&mat, 300.0) - h).abs() < 1e-9 * h);
        let e = 0.27 * 200.0 * (2.0 / std::f64::consts::PI).sqrt() / (27.0e-6 * 2.0);
        let d = energy_bound_depth(&p, &mat, 200.0);
        assert!((d - e / h).abs() < 1e-12, "{d}");
        // Twice the power, twice the bound; twice the speed, half of it.
        assert!((energy_bound_depth(&p, &mat, 400.0) - 2.0 * d).abs() < 1e-15);
        let mut fast = p.clone();
        fast.speed = 4.0;
        assert!((energy_bound_depth(&fast, &mat, 200.0) - 0.5 * d).abs() < 1e-15);
    }

    #[test]
    fn the_conduction_depth_grows_with_power_and_time_and_stays_under_the_energy_bound() {
        let mut p = quick();
        p.track_length = 100.0e-6;
        let mat = crate::material::load("316l").unwrap();
        let end = p.track_length / p.speed;
        let d100 = conduction_depth(&p, &mat, 100.0, end);
        let d200 = conduction_depth(&p, &mat, 200.0, end);
        let later = conduction_depth(&p, &mat, 200.0, end + 20.0e-6);
        assert!(
            d100 > 0.0 && d200 > d100 && later >= d200,
            "{d100} {d200} {later}"
        );
        // Conduction spreads the heat that the bound spends on melting alone.
        assert!(later < energy_bound_depth(&p, &mat, 200.0));
        // Too little power to reach T_m: no melt.
        assert_eq!(conduction_depth(&p, &mat, 1.0, end), 0.0);
    }
}
