//! Surface normals and curvature, one scheme per variant, all on the same particles.
//!
//! Conventions (the paper mixes them; see READING-NOTES.md and the harness README):
//! - n_i of Eq. (8) is the colour-gradient normal grad c / |grad c|. It points **into** the
//!   liquid.
//! - Curvature carries a sign: positive where the surface is convex (a droplet), negative where
//!   it is concave.
//! - Every scheme returns the curvature and an inward unit normal; the surface-tension force of
//!   Eq. (26) is then F = sigma kappa delta_f n, which pulls a convex surface inward.
//! - The divergence forms of Eqs. (10), (11), (17) and (19) are printed as
//!   sum (n_j - n_i) . gradW V_j; with the inward normal of Eq. (8) that is minus the
//!   curvature (a droplet would get kappa < 0 and be pulled apart by Eq. 26). We evaluate
//!   sum (n_i - n_j) . gradW V_j, i.e. kappa = -div n_in = div n_out, the convention of Morris
//!   (2000), PySPH and TrixiParticles.
//!
//! The schemes ([`CurvatureScheme`], in the paper's order): `plain` (Eq. 10), `kernel-correction`
//! (Eqs. 11-12 filtered as Eqs. 16-18), `kgc` (Eqs. 13-15 filtered as Eq. 19), `ccsf`
//! (Vergnaud et al. 2022), `geometric` (Eqs. 21-24, the paper's) and `geometric-fit` (a
//! least-squares circle through the surface neighbours, issue 6). The divergence schemes
//! evaluate every fluid particle with a (filtered) normal; the two geometric schemes only the
//! detected surface particles. Each is a gather over neighbours (a particle writes only its own
//! slot, in the fixed neighbour order), so the result is independent of the thread count.
//! The measured accuracy and cost of each are in `reference-data/circle-curvature/README.md`.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::detection::SurfaceClass;
use super::moments::Moments;
use super::sides::{same_face, sides, tangent};
use crate::DIM;
use crate::kernel::SphKernel;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles};
use crate::{Mat2, Vec2};

/// The curvature scheme of a run (the variant names of the harness).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CurvatureScheme {
    /// Eqs. (8)-(10): colour-gradient normals, plain divergence, no filter.
    Plain,
    /// Eqs. (11)-(12) in the filtered form of Eqs. (16)-(18) (Morris 2000): normals only where
    /// |grad c| > epsilon (Eq. 16), pair weights min(|n_i|, |n_j|), divided by the filtered
    /// Shepard sum Gamma*_i of Eq. (18). Sign fixed as in the module doc.
    KernelCorrection,
    /// Eqs. (13)-(15) in the filtered form of Eq. (19): the divergence of the Eq. (16) normals
    /// with the corrected kernel gradient L_i gradW_ij (Eq. 14), L_i from Eq. (15) with the
    /// SPHysics safeguard ([`Moments::correction_matrix`]). Sign fixed as in the module doc.
    Kgc,
    /// C-CSF of Vergnaud et al. (2022), the free-surface core: normals from the renormalised
    /// gradient of the smallest eigenvalue of A_i, a reliability filter on that gradient,
    /// the corrected divergence with an angular (thin-film) filter and no Shepard
    /// denominator. See [`CurvatureOptions`] for the constants.
    Ccsf,
    /// Eqs. (21)-(24): the paper's geometric scheme (circle through i and the two side means).
    Geometric,
    /// A weighted least-squares curve through particle i and its surface neighbours in the
    /// local frame of i (tangent, Eq. 8 normal): the remedy for the bias of Eq. (23)
    /// (issue 6). By default an algebraic circle over a stencil of radius 4h. See
    /// [`geometric_fit`].
    GeometricFit,
}

impl CurvatureScheme {
    /// Every scheme, in the order of the paper (and the fit last).
    pub const ALL: [CurvatureScheme; 6] = [
        CurvatureScheme::Plain,
        CurvatureScheme::KernelCorrection,
        CurvatureScheme::Kgc,
        CurvatureScheme::Ccsf,
        CurvatureScheme::Geometric,
        CurvatureScheme::GeometricFit,
    ];
    /// The names of [`CurvatureScheme::ALL`], in the same order.
    pub const NAMES: &'static [&'static str] = &[
        "plain",
        "kernel-correction",
        "kgc",
        "ccsf",
        "geometric",
        "geometric-fit",
    ];

    /// The variant name (kebab-case, as serialised).
    pub fn name(self) -> &'static str {
        match self {
            Self::Plain => "plain",
            Self::KernelCorrection => "kernel-correction",
            Self::Kgc => "kgc",
            Self::Ccsf => "ccsf",
            Self::Geometric => "geometric",
            Self::GeometricFit => "geometric-fit",
        }
    }

    /// The scheme of a variant name (the inverse of [`CurvatureScheme::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether the scheme needs the surface particle set (detection): the two geometric
    /// schemes work on the detected surface particles only; the divergence schemes filter
    /// their normals themselves.
    pub fn needs_detection(self) -> bool {
        matches!(self, Self::Geometric | Self::GeometricFit)
    }

    /// Whether the scheme gives a curvature to surface particles only.
    pub fn surface_only(self) -> bool {
        matches!(self, Self::Geometric | Self::GeometricFit)
    }
}

/// The curve that [`CurvatureScheme::GeometricFit`] fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FitForm {
    /// An algebraic circle y = alpha (x^2 + y^2) + beta x (+ gamma): exact on a circle, a
    /// straight line when alpha = 0.
    #[default]
    Circle,
    /// A parabola y = alpha x^2 + beta x (+ gamma): biased by O((L/R)^2) on a circle.
    Parabola,
}

/// Tunable constants of the schemes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CurvatureOptions {
    /// The radius within which surface neighbours enter the geometric scheme, in units of h
    /// (the kernel support, 2, by default).
    pub geometric_radius_h: f64,
    /// The cut-off epsilon of Eq. (16) for `kernel-correction` and `kgc`, in units of 1/h:
    /// a particle has a normal when |grad c| > normal_cutoff_h / h (Morris 2000: 0.01).
    pub normal_cutoff_h: f64,
    /// C-CSF: above this smallest eigenvalue of A_i the eigenvalue gradient is taken in
    /// difference form (lambda_j - lambda_i), below it in plain form (lambda_j) (0.7).
    pub ccsf_lambda_switch: f64,
    /// C-CSF: a normal is reliable when |grad lambda_i| > ccsf_normal_threshold lambda_i / h
    /// (0.1).
    pub ccsf_normal_threshold: f64,
    /// C-CSF: the angular filter keeps neighbour j when n_i . n_j >= ccsf_min_cos
    /// (-1 / n_D = -0.5 in 2D: the opposite face of a thin film or jet is left out).
    pub ccsf_min_cos: f64,
    /// C-CSF: B_i = A_i^{-1} unless |det A_i| < ccsf_det_floor, then B_i = I (1e-9).
    pub ccsf_det_floor: f64,
    /// `geometric-fit`: the stencil radius, in units of h (4: 6 dx at h = 1.5 dx). Beyond the
    /// kernel support 2h the stencil is gathered along the surface (neighbours of
    /// neighbours). On noisy rings the scatter falls as about L^-2.5 (2h: 108 %, 3h: 32 %,
    /// 4h: 17 %, 5h: 10 % at R/dx = 80, noise 0.05 dx); 4h halves 3h's scatter while the
    /// stencil (about 13 surface particles) stays within two kernel supports.
    pub fit_radius_h: f64,
    /// `geometric-fit`: the fitted curve (the circle: exact on a circle, where the parabola
    /// is biased by +4 % at R/dx = 10 with a 4h stencil).
    pub fit_form: FitForm,
    /// `geometric`: the largest |kappa| the scheme returns, in units of 1/h (`None`, the
    /// default: no bound, Eq. 24 as printed). The circle through a particle and its two side
    /// means of Eq. (23) resolves no radius below the kernel support, and on a lattice
    /// staircase it reads 2-14 times 1/R (circle-curvature README); a single particle that
    /// sticks out of the lattice (the tip of a lattice ellipse, a square's corner) gets
    /// kappa h near 1 and a capillary pressure many times the Laplace pressure
    /// (`reference-data/stress-ellipse/README.md`). A bound of 0.5 (a radius of 2h, the
    /// stencil's) leaves every surface whose circle of Eq. (24) has a radius above 2h bitwise
    /// unchanged.
    pub geometric_max_curvature_h: Option<f64>,
    /// `geometric-fit`: the fitted curve passes through particle i; otherwise (the default)
    /// i is one more data point and the curve may pass beside it, which halves the scatter
    /// on noisy and lattice surfaces (a pinned curve carries the full position error of i).
    pub fit_through_i: bool,
}

impl Default for CurvatureOptions {
    fn default() -> Self {
        Self {
            geometric_radius_h: 2.0,
            geometric_max_curvature_h: None,
            normal_cutoff_h: 0.01,
            ccsf_lambda_switch: 0.7,
            ccsf_normal_threshold: 0.1,
            ccsf_min_cos: -1.0 / DIM,
            ccsf_det_floor: 1e-9,
            fit_radius_h: 4.0,
            fit_form: FitForm::Circle,
            fit_through_i: false,
        }
    }
}

/// Curvature and the inward unit normal of one particle (zero where the scheme gives none).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Curvature {
    /// Signed curvature (1/m): positive on a convex surface.
    pub kappa: f64,
    /// Inward unit normal used by the force (zero where undefined).
    pub normal: Vec2,
}

impl Curvature {
    /// The curvature with |kappa| at most `max` (1/m), the normal unchanged.
    #[inline]
    pub fn bounded(self, max: f64) -> Self {
        Self {
            kappa: self.kappa.clamp(-max, max),
            normal: self.normal,
        }
    }
}

/// Eq. (24): the circle through r_i and the two side means p1, p2.
///
/// Returns the signed curvature (positive when the centre lies on the side of the inward
/// normal `n_in`) and the inward unit normal. Nearly collinear points give a curvature that
/// goes to zero continuously and the normal falls back to `n_in` (Eq. 8); never NaN.
pub fn circle_through(ri: Vec2, p1: Vec2, p2: Vec2, n_in: Vec2) -> Curvature {
    let a = p1 - ri;
    let b = p2 - ri;
    let (la2, lb2) = (a.norm_squared(), b.norm_squared());
    let lab = (a - b).norm();
    let cross = a.x * b.y - a.y * b.x;
    let denom = la2.sqrt() * lb2.sqrt() * lab;
    if denom <= 0.0 {
        return Curvature {
            kappa: 0.0,
            normal: n_in,
        };
    }
    // Unsigned curvature of the circumcircle: 2 |a x b| / (|a| |b| |a - b|).
    let k = 2.0 * cross.abs() / denom;
    // Direction from r_i to the centre, times sign(cross); finite even for collinear points.
    let u = Vec2::new(b.y * la2 - a.y * lb2, a.x * lb2 - b.x * la2) * cross.signum();
    let un = u.norm();
    // Collinear (to round-off): zero curvature, the Eq. (8) normal.
    if k * la2.sqrt().max(lb2.sqrt()) < 1e-12 || un == 0.0 {
        return Curvature {
            kappa: 0.0,
            normal: n_in,
        };
    }
    let n_star = u / un;
    if n_in.dot(&n_star) >= 0.0 {
        Curvature {
            kappa: k,
            normal: n_star,
        }
    } else {
        Curvature {
            kappa: -k,
            normal: -n_star,
        }
    }
}

/// Inputs every scheme reads.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInputs<'a> {
    /// The particles.
    pub particles: &'a Particles,
    /// Their neighbours (at least the kernel support).
    pub neighbours: &'a NeighbourList,
    /// Pass-1 kernel sums.
    pub moments: &'a [Moments],
    /// Detected classes (may be all `Inner` for schemes that do not need detection).
    pub class: &'a [SurfaceClass],
    /// Eq. (8) unit normals (inward; zero where |grad c| vanishes).
    pub normal: &'a [Vec2],
}

impl SurfaceInputs<'_> {
    /// Visits the detected surface neighbours j of particle i inside the kernel support, with
    /// W_ij: the Shepard weights with which the band extensions carry a surface value to the
    /// transitional particles.
    #[inline]
    pub fn for_each_surface_neighbour<K: SphKernel>(
        &self,
        kernel: &K,
        i: usize,
        mut f: impl FnMut(usize, f64),
    ) {
        let support2 = kernel.support() * kernel.support();
        let ri = self.particles.pos[i];
        for &j in self.neighbours.of(i) {
            let j = j as usize;
            if self.class[j] != SurfaceClass::Surface {
                continue;
            }
            let r2 = (ri - self.particles.pos[j]).norm_squared();
            if r2 >= support2 {
                continue;
            }
            f(j, kernel.w(r2.sqrt()));
        }
    }
}

/// Eq. (8) unit normals with a cut-off on |grad c| (in 1/m).
pub fn unit_normals(moments: &[Moments], cutoff: f64, out: &mut Vec<Vec2>) {
    out.resize(moments.len(), Vec2::zeros());
    out.par_iter_mut()
        .zip(moments.par_iter())
        .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
        .for_each(|(n, m)| *n = m.normal(cutoff));
}

/// Evaluates `scheme` for every fluid particle (a gather: each particle writes its own slot).
pub fn curvature<K: SphKernel>(
    kernel: &K,
    scheme: CurvatureScheme,
    options: &CurvatureOptions,
    input: &SurfaceInputs<'_>,
    out: &mut Vec<Curvature>,
) {
    let p = input.particles;
    out.resize(p.len(), Curvature::default());
    let surface_only = |out: &mut Vec<Curvature>, f: &(dyn Fn(usize) -> Curvature + Sync)| {
        out.par_iter_mut()
            .enumerate()
            .with_min_len(crate::PAIR_LOOP_MIN_LEN)
            .for_each(|(i, o)| {
                *o = if p.kind[i] == Kind::Fluid && input.class[i] == SurfaceClass::Surface {
                    f(i)
                } else {
                    Curvature::default()
                };
            });
    };
    match scheme {
        CurvatureScheme::Plain => plain(kernel, input, out),
        CurvatureScheme::KernelCorrection => {
            filtered_divergence(kernel, options, input, false, out)
        }
        CurvatureScheme::Kgc => filtered_divergence(kernel, options, input, true, out),
        CurvatureScheme::Ccsf => ccsf(kernel, options, input, out),
        CurvatureScheme::Geometric => {
            let radius = options.geometric_radius_h * kernel.h();
            match options.geometric_max_curvature_h {
                None => surface_only(out, &|i| geometric(i, input, radius)),
                Some(bound) => {
                    let max = bound / kernel.h();
                    surface_only(out, &|i| geometric(i, input, radius).bounded(max))
                }
            }
        }
        CurvatureScheme::GeometricFit => {
            let fit = FitSettings::new(kernel, options);
            surface_only(out, &|i| geometric_fit(i, input, &fit));
        }
    }
}

/// Eqs. (21)-(24) at surface particle i.
pub fn geometric(i: usize, input: &SurfaceInputs<'_>, radius: f64) -> Curvature {
    let n = input.normal[i];
    let s = sides(
        i,
        &input.particles.pos,
        input.neighbours,
        input.class,
        input.normal,
        radius,
    );
    if !s.complete() {
        return Curvature {
            kappa: 0.0,
            normal: n,
        };
    }
    circle_through(input.particles.pos[i], s.p1, s.p2, n)
}

/// Eq. (10) with the curvature sign of the module doc: kappa_i = sum_j (n_i - n_j) . gradW_ij V_j
/// over every fluid particle with a normal.
fn plain<K: SphKernel>(kernel: &K, input: &SurfaceInputs<'_>, out: &mut [Curvature]) {
    let p = input.particles;
    let support2 = kernel.support() * kernel.support();
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let ni = input.normal[i];
            if p.kind[i] != Kind::Fluid || ni == Vec2::zeros() {
                *o = Curvature::default();
                return;
            }
            let ri = p.pos[i];
            let mut kappa = 0.0;
            for &j in input.neighbours.of(i) {
                let j = j as usize;
                if p.kind[j] != Kind::Fluid {
                    continue;
                }
                let rij = ri - p.pos[j];
                let r2 = rij.norm_squared();
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                let r = r2.sqrt();
                let g = rij * (kernel.dw_dr(r) / r);
                kappa += (ni - input.normal[j]).dot(&g) * p.mass[j] / p.rho[j];
            }
            *o = Curvature { kappa, normal: ni };
        });
}

/// Whether particle i has a reliable normal in the sense of Eq. (16): |grad c_i| > `cutoff`.
#[inline]
fn reliable(input: &SurfaceInputs<'_>, i: usize, cutoff: f64) -> bool {
    input.particles.kind[i] == Kind::Fluid && input.moments[i].grad_c.norm() > cutoff
}

/// Eqs. (16)-(18) (`kgc` false) or Eq. (16) with Eq. (19) (`kgc` true), signs fixed:
///
/// - kernel correction: kappa_i = (1/Gamma*_i) sum_j min(N_i, N_j) (n_i - n_j) . gradW_ij V_j,
///   Gamma*_i = sum_j min(N_i, N_j) V_j W_ij (self term included, so Gamma* = Gamma in a full
///   filtered support);
/// - KGC: kappa_i = sum_j min(N_i, N_j) (n_i - n_j) . (L_i gradW_ij) V_j, no denominator,
///
/// with N_i = 1 where |grad c_i| > epsilon (Eq. 16; epsilon = `normal_cutoff_h` / h) and 0
/// elsewhere, n_i the Eq. (8) unit normal where N_i = 1. A particle without a reliable normal,
/// or (kernel correction) with Gamma*_i = 0, gets zero curvature and no normal. Wall
/// neighbours have no normal and drop out through min(N_i, N_j).
fn filtered_divergence<K: SphKernel>(
    kernel: &K,
    options: &CurvatureOptions,
    input: &SurfaceInputs<'_>,
    kgc: bool,
    out: &mut [Curvature],
) {
    let p = input.particles;
    let support2 = kernel.support() * kernel.support();
    let cutoff = options.normal_cutoff_h / kernel.h();
    let w0 = kernel.w(0.0);
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let ni = input.normal[i];
            if !reliable(input, i, cutoff) || ni == Vec2::zeros() {
                *o = Curvature::default();
                return;
            }
            let l = if kgc {
                input.moments[i].correction_matrix()
            } else {
                Mat2::identity()
            };
            let ri = p.pos[i];
            let mut sum = 0.0;
            let mut gamma = p.mass[i] / p.rho[i] * w0;
            for &j in input.neighbours.of(i) {
                let j = j as usize;
                if !reliable(input, j, cutoff) {
                    continue;
                }
                let rij = ri - p.pos[j];
                let r2 = rij.norm_squared();
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                let r = r2.sqrt();
                let (w, dw) = kernel.w_and_dw(r);
                let vj = p.mass[j] / p.rho[j];
                let g = l * (rij * (dw / r));
                sum += (ni - input.normal[j]).dot(&g) * vj;
                gamma += w * vj;
            }
            let kappa = if kgc {
                sum
            } else if gamma > 0.0 {
                sum / gamma
            } else {
                0.0
            };
            *o = Curvature { kappa, normal: ni };
        });
}

/// C-CSF (Vergnaud et al. 2022), the single-fluid free-surface core as implemented in
/// TrixiParticles.jl PR #1268 (the note `surface-algorithms.md`, section 2.2):
///
/// 1. lambda_i = smallest eigenvalue of A_i (Eq. 15's matrix), B_i = A_i^{-1}, or I when
///    |det A_i| < `ccsf_det_floor`;
/// 2. g_i = sum_j c_ij V_j B_i gradW_ij over fluid neighbours, with c_ij = lambda_j - lambda_i
///    when lambda_i >= `ccsf_lambda_switch` and c_ij = lambda_j below it;
/// 3. reliable when |g_i| > `ccsf_normal_threshold` lambda_i / h; the outward normal is
///    -g_i / |g_i| (lambda falls towards the surface), so our inward normal is g_i / |g_i|;
/// 4. kappa_i = sum_j V_j (B_i (n_i - n_j)) . gradW_ij over reliable fluid neighbours with
///    n_i . n_j >= `ccsf_min_cos`, no Shepard denominator. With inward normals this is the
///    published sum_j V_j (B_i (n_j - n_i)_out) . gradW_ij, positive on a convex drop;
/// 5. the force (tension.rs) is Eq. (26) with the Eq. (25) delta and this inward normal,
///    i.e. C-CSF's -sigma kappa delta n_out.
///
/// Particles without a reliable normal get zero curvature and no normal. Two gathers; the
/// normals of the first are kept in one buffer per evaluation (not per particle).
fn ccsf<K: SphKernel>(
    kernel: &K,
    options: &CurvatureOptions,
    input: &SurfaceInputs<'_>,
    out: &mut [Curvature],
) {
    let p = input.particles;
    let support2 = kernel.support() * kernel.support();
    let h = kernel.h();
    let b_of = |m: &Moments| {
        let b = 0.5 * (m.a[(0, 1)] + m.a[(1, 0)]);
        let s = Mat2::new(m.a[(0, 0)], b, b, m.a[(1, 1)]);
        let det = s.determinant();
        if det.abs() < options.ccsf_det_floor {
            Mat2::identity()
        } else {
            Mat2::new(s[(1, 1)], -b, -b, s[(0, 0)]) / det
        }
    };
    let lambda = |j: usize| input.moments[j].lambda_min();
    let mut normals = vec![Vec2::zeros(); p.len()];
    normals
        .par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, n)| {
            *n = Vec2::zeros();
            if p.kind[i] != Kind::Fluid {
                return;
            }
            let m = &input.moments[i];
            let li = lambda(i);
            let b = b_of(m);
            let ri = p.pos[i];
            let mut g = Vec2::zeros();
            for &j in input.neighbours.of(i) {
                let j = j as usize;
                if p.kind[j] != Kind::Fluid {
                    continue;
                }
                let rij = ri - p.pos[j];
                let r2 = rij.norm_squared();
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                let r = r2.sqrt();
                let c = if li >= options.ccsf_lambda_switch {
                    lambda(j) - li
                } else {
                    lambda(j)
                };
                g += rij * (c * kernel.dw_dr(r) / r * p.mass[j] / p.rho[j]);
            }
            let g = b * g;
            let len = g.norm();
            if len > options.ccsf_normal_threshold * li / h && len > 0.0 {
                *n = g / len;
            }
        });
    let normals = &normals;
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let ni = normals[i];
            if ni == Vec2::zeros() {
                *o = Curvature::default();
                return;
            }
            let b = b_of(&input.moments[i]);
            let ri = p.pos[i];
            let mut kappa = 0.0;
            for &j in input.neighbours.of(i) {
                let j = j as usize;
                let nj = normals[j];
                if nj == Vec2::zeros() || ni.dot(&nj) < options.ccsf_min_cos {
                    continue;
                }
                let rij = ri - p.pos[j];
                let r2 = rij.norm_squared();
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                let r = r2.sqrt();
                let g = rij * (kernel.dw_dr(r) / r);
                kappa += (b * (ni - nj)).dot(&g) * p.mass[j] / p.rho[j];
            }
            *o = Curvature { kappa, normal: ni };
        });
}

/// The most surface neighbours a `geometric-fit` stencil holds (a fixed array on the stack;
/// a stencil that would be larger keeps the first ones found, in the fixed gather order).
pub const FIT_STENCIL_MAX: usize = 128;

/// The resolved constants of `geometric-fit` (lengths in m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitSettings {
    /// Stencil radius (m).
    pub radius: f64,
    /// Kernel support 2h (m): the distance within which the neighbour list is complete.
    pub support: f64,
    /// Fitted curve.
    pub form: FitForm,
    /// Whether the curve passes through i.
    pub through_i: bool,
}

impl FitSettings {
    /// From the options and the kernel.
    pub fn new<K: SphKernel>(kernel: &K, options: &CurvatureOptions) -> Self {
        Self {
            radius: options.fit_radius_h * kernel.h(),
            support: kernel.support(),
            form: options.fit_form,
            through_i: options.fit_through_i,
        }
    }
}

/// The stencil of `geometric-fit` at particle i: the surface particles j != i within
/// `fit.radius` of r_i whose Eq. (8) normal is on the same side as n_i ([`same_face`]: the
/// other face of a thin film is left out). Within the kernel support they come from i's
/// neighbour list; beyond it, along the surface: the surface neighbours (within 2h) of
/// particles already in the stencil, breadth first, until no new one is found. Writes the
/// indices into `buf` in that fixed order and returns how many; no heap allocation.
pub fn fit_stencil(
    i: usize,
    input: &SurfaceInputs<'_>,
    fit: &FitSettings,
    buf: &mut [u32; FIT_STENCIL_MAX],
) -> usize {
    let pos = &input.particles.pos;
    let ni = input.normal[i];
    let ri = pos[i];
    let r2 = fit.radius * fit.radius;
    let hop2 = r2.min(fit.support * fit.support);
    let usable = |j: usize| {
        j != i && input.class[j] == SurfaceClass::Surface && same_face(ni, input.normal[j])
    };
    let mut count = 0;
    for &j in input.neighbours.of(i) {
        if count == FIT_STENCIL_MAX {
            return count;
        }
        if usable(j as usize) && (pos[j as usize] - ri).norm_squared() < hop2 {
            buf[count] = j;
            count += 1;
        }
    }
    if r2 <= hop2 {
        return count;
    }
    let support2 = fit.support * fit.support;
    let mut next = 0;
    while next < count {
        let j = buf[next] as usize;
        next += 1;
        for &k in input.neighbours.of(j) {
            let kk = k as usize;
            if !usable(kk)
                || (pos[kk] - pos[j]).norm_squared() >= support2
                || (pos[kk] - ri).norm_squared() >= r2
                || buf[..count].contains(&k)
            {
                continue;
            }
            if count == FIT_STENCIL_MAX {
                return count;
            }
            buf[count] = k;
            count += 1;
        }
    }
    count
}

/// The weight of a stencil point at distance `d` from i: (1 - (d/L)^2)^2, smooth at the
/// stencil edge L so that a particle entering or leaving the stencil changes the fit
/// continuously.
#[inline]
fn fit_weight(d2_over_l2: f64) -> f64 {
    let s = 1.0 - d2_over_l2;
    if s > 0.0 { s * s } else { 0.0 }
}

/// `geometric-fit` at surface particle i (issue 6): a weighted least-squares curve through
/// the surface neighbours of i, instead of the circle through the two side means of
/// Eqs. (23)-(24), whose means lie inside the curve and make the circle too tight.
///
/// In the local frame of i (x along the tangent of Eq. 21, y along the inward Eq. 8 normal,
/// lengths in units of the stencil radius L), the stencil of [`fit_stencil`] is fitted by
/// linear least squares to y = alpha q + beta x + gamma, with weights (1 - (d/L)^2)^2 and
/// - q = x^2 + y^2: an algebraic circle, written with the coefficient of y set to one so that
///   alpha = 0 is a straight line and the fit stays regular as the curvature vanishes; exact
///   (to round-off) on a circle, whatever the stencil; or q = x^2: a parabola;
/// - gamma = 0 when the curve must pass through i (`fit_through_i`); otherwise i is one more
///   data point (weight 1), which is the default: measured on noisy rings and lattice discs it
///   halves the scatter, because a pinned curve takes up the whole position error of i.
///
/// Then:
/// - circle: kappa = 2 alpha / sqrt(1 + beta^2 - 4 alpha gamma) (one over the radius of the
///   circle; its centre is at (-beta, 1) / (2 alpha));
/// - parabola: kappa = 2 alpha / (1 + beta^2)^(3/2) at x = 0;
/// - inward normal n* = (n - beta t) / sqrt(1 + beta^2) for both (for the circle, the
///   direction from i towards the centre when convex, away from it when concave).
///
/// kappa > 0 when the curve bends towards the liquid (convex), the module's convention.
/// Fallbacks, as for `geometric`: no Eq. (8) normal, no stencil neighbour on one side of the
/// tangent, a singular fit, a straight line (|kappa| L < 1e-12) or a non-finite result give
/// zero curvature and the Eq. (8) normal.
pub fn geometric_fit(i: usize, input: &SurfaceInputs<'_>, fit: &FitSettings) -> Curvature {
    let n = input.normal[i];
    let fallback = Curvature {
        kappa: 0.0,
        normal: n,
    };
    if n == Vec2::zeros() {
        return fallback;
    }
    let mut buf = [0u32; FIT_STENCIL_MAX];
    let count = fit_stencil(i, input, fit, &mut buf);
    let t = tangent(n);
    let ri = input.particles.pos[i];
    let inv_l = 1.0 / fit.radius;
    // Normal equations of the weighted fit: unknowns (alpha, beta, gamma).
    let mut m = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    let (mut left, mut right) = (0u32, 0u32);
    let mut add = |x: f64, y: f64, w: f64| {
        let q = match fit.form {
            FitForm::Circle => x * x + y * y,
            FitForm::Parabola => x * x,
        };
        let phi = [q, x, 1.0];
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += w * phi[a] * phi[b];
            }
            rhs[a] += w * phi[a] * y;
        }
    };
    for &j in &buf[..count] {
        let d = (input.particles.pos[j as usize] - ri) * inv_l;
        let (x, y) = (t.dot(&d), n.dot(&d));
        if x > 0.0 {
            right += 1;
        } else {
            left += 1;
        }
        add(x, y, fit_weight(d.norm_squared()));
    }
    if left == 0 || right == 0 {
        return fallback;
    }
    let (alpha, beta, gamma) = if fit.through_i {
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if !(det > 1e-12 * m[0][0] * m[1][1]) {
            return fallback;
        }
        (
            (rhs[0] * m[1][1] - m[0][1] * rhs[1]) / det,
            (m[0][0] * rhs[1] - m[1][0] * rhs[0]) / det,
            0.0,
        )
    } else {
        // Particle i itself is a data point at the origin, weight 1.
        add(0.0, 0.0, 1.0);
        match solve3(&m, &rhs) {
            Some(s) => (s[0], s[1], s[2]),
            None => return fallback,
        }
    };
    let kappa = match fit.form {
        FitForm::Circle => {
            let s = 1.0 + beta * beta - 4.0 * alpha * gamma;
            if !(s > 0.0) {
                return fallback;
            }
            2.0 * alpha / s.sqrt()
        }
        FitForm::Parabola => 2.0 * alpha / (1.0 + beta * beta).powf(1.5),
    } * inv_l;
    let normal = (n - t * beta) / (1.0 + beta * beta).sqrt();
    // Collinear to round-off (|kappa| L < 1e-12, as in `circle_through`), or not finite.
    if !((kappa * fit.radius).abs() >= 1e-12 && normal.x.is_finite() && normal.y.is_finite()) {
        return fallback;
    }
    Curvature { kappa, normal }
}

/// Solves the symmetric 3 x 3 system `m s = rhs` by Cramer's rule; `None` when the
/// determinant is below 1e-12 of the product of the diagonal (a singular fit).
fn solve3(m: &[[f64; 3]; 3], rhs: &[f64; 3]) -> Option<[f64; 3]> {
    let det3 = |a: &[[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let det = det3(m);
    if !(det > 1e-12 * m[0][0] * m[1][1] * m[2][2]) {
        return None;
    }
    let mut s = [0.0; 3];
    for (k, sk) in s.iter_mut().enumerate() {
        let mut a = *m;
        for r in 0..3 {
            a[r][k] = rhs[r];
        }
        *sk = det3(&a) / det;
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn circle_through_three_points_on_a_circle() {
        let r = 2.5;
        let c = Vec2::new(1.0, -3.0);
        let at = |deg: f64| c + Vec2::new(deg.to_radians().cos(), deg.to_radians().sin()) * r;
        let ri = at(90.0);
        let n_in = (c - ri).normalize();
        let k = circle_through(ri, at(70.0), at(115.0), n_in);
        assert_relative_eq!(k.kappa, 1.0 / r, max_relative = 1e-12);
        assert_relative_eq!(k.normal, n_in, epsilon = 1e-12);
        // Seen from outside (concave: the inward normal points away from the centre).
        let k = circle_through(ri, at(70.0), at(115.0), -n_in);
        assert_relative_eq!(k.kappa, -1.0 / r, max_relative = 1e-12);
        assert_relative_eq!(k.normal, -n_in, epsilon = 1e-12);
        // The order of the side points does not matter.
        let k2 = circle_through(ri, at(115.0), at(70.0), n_in);
        assert_relative_eq!(k2.kappa, 1.0 / r, max_relative = 1e-12);
    }

    #[test]
    fn collinear_points_give_zero_curvature_and_the_eq8_normal() {
        let n_in = Vec2::new(0.0, -1.0);
        let k = circle_through(
            Vec2::zeros(),
            Vec2::new(1.0, 0.0),
            Vec2::new(-1.0, 0.0),
            n_in,
        );
        assert_eq!(k.kappa, 0.0);
        assert_eq!(k.normal, n_in);
        // Nearly collinear: small, finite, continuous.
        let k = circle_through(
            Vec2::zeros(),
            Vec2::new(1.0, -1e-9),
            Vec2::new(-1.0, -1e-9),
            n_in,
        );
        assert!(k.kappa.is_finite() && k.kappa.abs() < 1e-8);
        // Coincident points.
        let k = circle_through(Vec2::zeros(), Vec2::zeros(), Vec2::new(1.0, 0.0), n_in);
        assert_eq!(
            k,
            Curvature {
                kappa: 0.0,
                normal: n_in
            }
        );
    }

    use super::super::{DetectionSettings, SurfaceState};
    use crate::geometry::{
        centred_lattice_square, jittered_lattice_disc, lattice_block, lattice_disc, ring_disc,
    };
    use crate::kernel::CubicSpline;
    use crate::neighbours::CellList;

    /// Particles of volume dx^2 at `points`, the cubic spline at h = 1.5 dx, the neighbour
    /// list of the simulation (support plus a skin of 10 %) and the analysed surface.
    struct Scene {
        k: CubicSpline,
        p: Particles,
        list: NeighbourList,
        state: SurfaceState,
    }

    impl Scene {
        fn new(points: &[Vec2], dx: f64) -> Self {
            let mut p = Particles::new();
            for x in points {
                p.push(Kind::Fluid, *x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
            }
            let k = CubicSpline::new(1.5 * dx);
            let mut list = NeighbourList::default();
            CellList::new().build(&p.pos, 1.1 * k.support(), &mut list);
            let mut state = SurfaceState::default();
            state.analyse(&k, &p, &list, Some(&DetectionSettings::default()));
            Self { k, p, list, state }
        }

        fn eval(&self, scheme: CurvatureScheme, options: &CurvatureOptions) -> Vec<Curvature> {
            let mut out = Vec::new();
            curvature(
                &self.k,
                scheme,
                options,
                &self.state.inputs(&self.p, &self.list),
                &mut out,
            );
            out
        }

        fn surface(&self) -> Vec<usize> {
            (0..self.p.len())
                .filter(|&i| self.state.class[i] == SurfaceClass::Surface)
                .collect()
        }
    }

    fn mean(v: impl Iterator<Item = f64>) -> f64 {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
        s / n as f64
    }

    #[test]
    fn names_order_and_detection_needs() {
        let names: Vec<&str> = CurvatureScheme::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(
            names,
            [
                "plain",
                "kernel-correction",
                "kgc",
                "ccsf",
                "geometric",
                "geometric-fit"
            ]
        );
        assert_eq!(names, CurvatureScheme::NAMES);
        for s in CurvatureScheme::ALL {
            assert_eq!(CurvatureScheme::from_name(s.name()), Some(s));
            assert_eq!(
                s.needs_detection(),
                matches!(
                    s,
                    CurvatureScheme::Geometric | CurvatureScheme::GeometricFit
                )
            );
        }
    }

    #[test]
    fn every_scheme_is_positive_on_a_convex_disc() {
        let (dx, r) = (0.1, 1.0);
        let s = Scene::new(&lattice_disc(Vec2::zeros(), r, dx), dx);
        let surf = s.surface();
        assert!(surf.len() > 50);
        for scheme in CurvatureScheme::ALL {
            let c = s.eval(scheme, &CurvatureOptions::default());
            let k = mean(surf.iter().map(|&i| c[i].kappa)) * r;
            assert!(k > 0.5 && k < 3.0, "{}: mean kappa R = {k}", scheme.name());
            // The force normal points inward (towards the centre).
            for &i in &surf {
                if c[i].kappa != 0.0 {
                    assert!(c[i].normal.dot(&-s.p.pos[i]) > 0.0, "{}", scheme.name());
                }
            }
        }
    }

    #[test]
    fn every_scheme_is_negative_on_a_concave_hole() {
        let (dx, hole) = (0.1, 0.8);
        let pts: Vec<Vec2> = lattice_block(Vec2::new(-2.0, -2.0), Vec2::new(2.0, 2.0), dx)
            .into_iter()
            .filter(|x| x.norm() > hole)
            .collect();
        let s = Scene::new(&pts, dx);
        let rim: Vec<usize> = s
            .surface()
            .into_iter()
            .filter(|&i| s.p.pos[i].norm() < 1.0)
            .collect();
        assert!(rim.len() > 30);
        for scheme in CurvatureScheme::ALL {
            let c = s.eval(scheme, &CurvatureOptions::default());
            let k = mean(rim.iter().map(|&i| c[i].kappa)) * hole;
            // Eq. (10) unfiltered gets the sign but not the size (kappa R = -0.2 here).
            let bound = if scheme == CurvatureScheme::Plain {
                0.0
            } else {
                -0.5
            };
            assert!(
                k < bound && k > -3.0,
                "{}: mean kappa R = {k}",
                scheme.name()
            );
            for &i in &rim {
                if c[i].kappa != 0.0 {
                    // Inward = into the liquid = away from the hole's centre.
                    assert!(c[i].normal.dot(&s.p.pos[i]) > 0.0, "{}", scheme.name());
                }
            }
        }
    }

    #[test]
    fn exact_ring_fit_is_exact_and_geometric_is_biased() {
        let (dx, r) = (0.05, 1.0);
        let pts = ring_disc(Vec2::zeros(), r, dx);
        let n0 = (2.0 * std::f64::consts::PI * r / dx).round() as usize;
        let s = Scene::new(&pts, dx);
        assert_eq!(s.surface(), (0..n0).collect::<Vec<_>>(), "detection");
        for radius_h in [2.0, 4.0] {
            for form in [FitForm::Circle, FitForm::Parabola] {
                for through_i in [true, false] {
                    let o = CurvatureOptions {
                        fit_radius_h: radius_h,
                        fit_form: form,
                        fit_through_i: through_i,
                        ..Default::default()
                    };
                    let c = s.eval(CurvatureScheme::GeometricFit, &o);
                    for i in 0..n0 {
                        let err = c[i].kappa * r - 1.0;
                        let tol = if form == FitForm::Circle { 1e-9 } else { 0.02 };
                        assert!(err.abs() < tol, "{form:?} {through_i} {radius_h}: {err}");
                        assert!((c[i].normal + s.p.pos[i] / r).norm() < 1e-3);
                    }
                }
            }
        }
        // Eq. (23) replaces the three neighbours of each side (arc distances s = 1, 2, 3 dx,
        // chords < 3 dx = 2h) by their mean: kappa R = mean(s^2) / mean(s)^2 = 14/12.
        let c = s.eval(CurvatureScheme::Geometric, &CurvatureOptions::default());
        for i in 0..n0 {
            assert!(
                (c[i].kappa * r - 14.0 / 12.0).abs() < 2e-3,
                "{}",
                c[i].kappa * r
            );
        }
    }

    #[test]
    fn the_bound_on_the_geometric_curvature_caps_a_lattice_tip_and_leaves_a_ring_unchanged() {
        let dx = 1.0;
        let h = 1.5 * dx;
        let bounded = CurvatureOptions {
            geometric_max_curvature_h: Some(0.5),
            ..CurvatureOptions::default()
        };
        // The lattice ellipse of stress-ellipse (semi-axes 22 dx and 18 dx): its tip (22 dx, 0)
        // sticks out of the column x = 21 dx, which holds y = -5 dx ..= 5 dx.
        let (a, b) = (22.0 * dx, 18.0 * dx);
        let pts: Vec<Vec2> = (-22..=22)
            .flat_map(|j| (-22..=22).map(move |i| Vec2::new(i as f64 * dx, j as f64 * dx)))
            .filter(|x| (x.x / a).powi(2) + (x.y / b).powi(2) <= 1.0)
            .collect();
        let s = Scene::new(&pts, dx);
        let tip = pts.iter().position(|x| *x == Vec2::new(a, 0.0)).unwrap();
        assert!(s.surface().contains(&tip));
        let paper = s.eval(CurvatureScheme::Geometric, &CurvatureOptions::default());
        let capped = s.eval(CurvatureScheme::Geometric, &bounded);
        // The tip's surface neighbours within 2h = 3 dx are (21, +-1) and (21, +-2) dx: side
        // means (21, +-1.5) dx, and the circle of Eq. (24) through them and the tip has
        // kappa = 2 / (1 + 1.5^2) / dx = 8/13 / dx, 9 times the ellipse's a / b^2 = 0.068 / dx.
        assert!((paper[tip].kappa * dx - 8.0 / 13.0).abs() < 1e-12);
        assert!(paper[tip].kappa > 9.0 * a / (b * b));
        assert_eq!(capped[tip].kappa, 0.5 / h);
        assert_eq!(capped[tip].normal, paper[tip].normal);
        for (c, p) in capped.iter().zip(&paper) {
            assert!(c.kappa.abs() <= 0.5 / h);
            if p.kappa.abs() <= 0.5 / h {
                assert_eq!(c, p);
            }
        }
        // On an exact ring of radius 20 dx (kappa h = 7/6 x 0.075) nothing changes, bit for bit.
        let ring = Scene::new(&ring_disc(Vec2::zeros(), 20.0 * dx, dx), dx);
        assert_eq!(
            ring.eval(CurvatureScheme::Geometric, &bounded),
            ring.eval(CurvatureScheme::Geometric, &CurvatureOptions::default())
        );
    }

    #[test]
    fn wide_stencil_is_gathered_along_the_surface() {
        let (dx, r) = (0.05, 1.0);
        let pts = ring_disc(Vec2::zeros(), r, dx);
        let n0 = (2.0 * std::f64::consts::PI * r / dx).round() as usize;
        let s = Scene::new(&pts, dx);
        let input = s.state.inputs(&s.p, &s.list);
        let fit = FitSettings {
            radius: 4.0 * s.k.h(),
            support: s.k.support(),
            form: FitForm::Circle,
            through_i: true,
        };
        let mut buf = [0u32; FIT_STENCIL_MAX];
        for i in [0, 7, n0 - 1] {
            let count = fit_stencil(i, &input, &fit, &mut buf);
            let mut got: Vec<u32> = buf[..count].to_vec();
            got.sort_unstable();
            let want: Vec<u32> = (0..n0)
                .filter(|&j| j != i && (s.p.pos[j] - s.p.pos[i]).norm() < fit.radius)
                .map(|j| j as u32)
                .collect();
            assert_eq!(got, want);
            // Beyond the neighbour list (support + skin = 3.3 dx): 6 on each side.
            assert_eq!(count, 12);
            assert!(s.list.of(i).len() < 40);
        }
    }

    #[test]
    fn flat_surface_gives_zero_curvature_and_the_eq8_normal() {
        let dx = 0.1;
        let s = Scene::new(&lattice_block(Vec2::zeros(), Vec2::new(4.0, 1.0), dx), dx);
        let top: Vec<usize> = (0..s.p.len())
            .filter(|&i| {
                let x = s.p.pos[i];
                x.y > 1.0 - dx && x.x > 0.8 && x.x < 3.2
            })
            .collect();
        assert_eq!(top.len(), 24);
        // Not Eq. (10): without a filter, the interior particles (no normal) enter
        // (n_i - n_j) . gradW as n_i and give the top row kappa = 0.094 / dx.
        for scheme in &CurvatureScheme::ALL[1..] {
            let c = s.eval(*scheme, &CurvatureOptions::default());
            for &i in &top {
                assert!(
                    c[i].kappa.abs() * dx < 1e-9,
                    "{}: {}",
                    scheme.name(),
                    c[i].kappa
                );
                assert!((c[i].normal - Vec2::new(0.0, -1.0)).norm() < 1e-9);
            }
        }
        // The geometric schemes: exactly zero (collinear points), the Eq. (8) normal.
        for scheme in [CurvatureScheme::Geometric, CurvatureScheme::GeometricFit] {
            let c = s.eval(scheme, &CurvatureOptions::default());
            for &i in &top {
                assert_eq!(c[i].kappa, 0.0);
                assert_eq!(c[i].normal, s.state.normal[i]);
            }
        }
    }

    #[test]
    fn no_nan_on_a_lone_particle_a_pair_or_a_film() {
        let dx = 0.1;
        let configs: Vec<Vec<Vec2>> = vec![
            vec![Vec2::zeros()],
            vec![Vec2::zeros(), Vec2::new(dx, 0.0)],
            (0..30).map(|i| Vec2::new(i as f64 * dx, 0.0)).collect(),
            lattice_block(Vec2::zeros(), Vec2::new(3.0, 3.0 * dx), dx),
        ];
        for pts in &configs {
            let s = Scene::new(pts, dx);
            for scheme in CurvatureScheme::ALL {
                for o in [
                    CurvatureOptions::default(),
                    CurvatureOptions {
                        fit_through_i: false,
                        fit_form: FitForm::Parabola,
                        ..Default::default()
                    },
                ] {
                    let c = s.eval(scheme, &o);
                    for x in &c {
                        assert!(
                            x.kappa.is_finite() && x.normal.x.is_finite() && x.normal.y.is_finite(),
                            "{} on {} particles",
                            scheme.name(),
                            pts.len()
                        );
                    }
                    if pts.len() == 1 {
                        assert_eq!(c[0].kappa, 0.0, "{}", scheme.name());
                    }
                }
            }
        }
    }

    /// A flat film two and three particles thick (dx = 0.1 m, h = 1.5 dx, 4 m long): its
    /// faces are within the stencil radius 2h of each other, and the particles of the other
    /// face (the opposite Eq. 8 normal) must not enter the side points of Eqs. (22)-(23)
    /// (issue 17). Away from the film's ends both faces are flat: the geometric scheme and
    /// geometric-fit give zero curvature and the Eq. (8) normal. With the other face taken as
    /// side points the geometric scheme gave the two-particle film's faces kappa = 4 1/m (kappa dx = 0.4).
    #[test]
    fn a_thin_film_has_flat_faces() {
        let dx = 0.1;
        for layers in [2.0, 3.0] {
            let s = Scene::new(
                &lattice_block(Vec2::zeros(), Vec2::new(4.0, layers * dx), dx),
                dx,
            );
            for scheme in [CurvatureScheme::Geometric, CurvatureScheme::GeometricFit] {
                let c = s.eval(scheme, &CurvatureOptions::default());
                let mut faces = 0;
                for i in s.surface() {
                    let x = s.p.pos[i];
                    if x.x < 0.5 || x.x > 3.5 {
                        continue;
                    }
                    faces += 1;
                    let what = format!("{} film of {layers} layers, {x:?}", scheme.name());
                    assert!(c[i].kappa.abs() * dx < 1e-9, "{what}: kappa {}", c[i].kappa);
                    let n = if x.y > 0.5 * layers * dx { -1.0 } else { 1.0 };
                    assert!((c[i].normal - Vec2::new(0.0, n)).norm() < 1e-9, "{what}");
                }
                assert_eq!(faces, 2 * 30, "{} film of {layers} layers", scheme.name());
            }
        }
    }

    #[test]
    fn kgc_falls_back_to_the_plain_gradient_when_the_safeguard_trips() {
        // A pair: A is rank one (det 0), so L = I and Eq. (19) is the filtered sum with the
        // plain kernel gradient: kappa_0 = (n_0 - n_1) . gradW_01 V = -2 W'(dx) V.
        let dx = 0.1;
        let s = Scene::new(&[Vec2::zeros(), Vec2::new(dx, 0.0)], dx);
        assert_eq!(s.state.moments[0].correction_matrix(), Mat2::identity());
        assert_eq!(s.state.normal[0], Vec2::new(1.0, 0.0));
        let c = s.eval(CurvatureScheme::Kgc, &CurvatureOptions::default());
        let want = -2.0 * s.k.dw_dr(dx) * dx * dx;
        assert_relative_eq!(c[0].kappa, want, max_relative = 1e-12);
        assert_relative_eq!(c[1].kappa, want, max_relative = 1e-12);
        // On a full lattice the matrix is inverted and KGC differs from the plain sum.
        let s = Scene::new(&lattice_disc(Vec2::zeros(), 1.0, dx), dx);
        let inner = (0..s.p.len()).find(|&i| s.p.pos[i].norm() < 1e-9).unwrap();
        assert_ne!(s.state.moments[inner].correction_matrix(), Mat2::identity());
    }

    #[test]
    fn ccsf_normals_are_reliable_near_the_surface_only() {
        let (dx, r) = (0.1, 1.0);
        let s = Scene::new(&lattice_disc(Vec2::zeros(), r, dx), dx);
        let c = s.eval(CurvatureScheme::Ccsf, &CurvatureOptions::default());
        for i in 0..s.p.len() {
            let depth = r - s.p.pos[i].norm();
            if depth > 6.0 * dx {
                assert_eq!(c[i], Curvature::default(), "depth {depth}");
            }
        }
        for i in s.surface() {
            assert!(c[i].normal.norm() > 0.99);
        }
        // The sanity values of the research note's independent script (surface-algorithms.md,
        // section 2.2): 160 of the 317 particles have a reliable normal, and the
        // delta-weighted mean curvature is 0.124 / dx.
        let active = c.iter().filter(|x| x.normal != Vec2::zeros()).count();
        assert_eq!((active, s.p.len()), (160, 317));
        let delta = |i: usize| s.state.moments[i].delta();
        let weighted = (0..s.p.len()).map(|i| c[i].kappa * delta(i)).sum::<f64>()
            / (0..s.p.len()).map(delta).sum::<f64>();
        assert!((weighted * dx - 0.124).abs() < 5e-4, "{}", weighted * dx);
    }

    /// C-CSF's normals on a jittered disc against the steps of its doc comment written out
    /// (steps 1-3: B_i, the eigenvalue gradient with c_ij = lambda_j - lambda_i above the switch
    /// and lambda_j below it, the reliability threshold). On the lattice discs of the other
    /// tests the supports are symmetric and the gradient of lambda points radially whatever
    /// c_ij is; the jitter makes sum V_j gradW_ij nonzero in the bulk, so a wrong c_ij above the
    /// switch turns the normals (checked below on c_ij = lambda_j / lambda_i).
    #[test]
    fn ccsf_normals_follow_the_eigenvalue_gradient_on_a_jittered_disc() {
        let (dx, r) = (0.1, 1.0);
        let s = Scene::new(&jittered_lattice_disc(Vec2::zeros(), r, dx, 0.3 * dx), dx);
        let o = CurvatureOptions::default();
        let c = s.eval(CurvatureScheme::Ccsf, &o);
        let h = s.k.h();
        let lambda = |j: usize| s.state.moments[j].lambda_min();
        let normal_with = |i: usize, c_of: &dyn Fn(f64, f64) -> f64| {
            let a = s.state.moments[i].a;
            let off = 0.5 * (a[(0, 1)] + a[(1, 0)]);
            let sym = Mat2::new(a[(0, 0)], off, off, a[(1, 1)]);
            let b = if sym.determinant().abs() < o.ccsf_det_floor {
                Mat2::identity()
            } else {
                sym.try_inverse().unwrap()
            };
            let mut g = Vec2::zeros();
            for j in 0..s.p.len() {
                let rij = s.p.pos[i] - s.p.pos[j];
                let d = rij.norm();
                if j == i || d >= s.k.support() {
                    continue;
                }
                g += rij
                    * (c_of(lambda(i), lambda(j)) * s.k.dw_dr(d) / d * s.p.mass[j] / s.p.rho[j]);
            }
            let g = b * g;
            if g.norm() > o.ccsf_normal_threshold * lambda(i) / h {
                g / g.norm()
            } else {
                Vec2::zeros()
            }
        };
        let switch = o.ccsf_lambda_switch;
        let published = |li: f64, lj: f64| if li >= switch { lj - li } else { lj };
        let divided = |li: f64, lj: f64| if li >= switch { lj / li } else { lj };
        let (mut above, mut turned) = (0, 0.0f64);
        for i in 0..s.p.len() {
            let want = normal_with(i, &published);
            assert!(
                (c[i].normal - want).norm() < 1e-9,
                "particle {i}: {:?} against {want:?}",
                c[i].normal
            );
            if want != Vec2::zeros() && lambda(i) >= switch {
                above += 1;
                let other = normal_with(i, &divided);
                turned = turned.max((other - want).norm());
            }
        }
        // The premise: reliable normals above the switch, which the other c_ij would turn.
        assert!(above > 20, "{above} reliable normals above the switch");
        assert!(turned > 0.05, "largest turn {turned}");
    }

    #[test]
    fn kernel_correction_matches_the_research_note() {
        // Morris Eq. (17) with the sign fixed on the lattice disc R = 10 dx: delta-weighted
        // mean curvature 0.115 / dx (surface-algorithms.md, section 2.2).
        let dx = 0.1;
        let s = Scene::new(&lattice_disc(Vec2::zeros(), 1.0, dx), dx);
        let c = s.eval(
            CurvatureScheme::KernelCorrection,
            &CurvatureOptions::default(),
        );
        let delta = |i: usize| s.state.moments[i].delta();
        let weighted = (0..s.p.len()).map(|i| c[i].kappa * delta(i)).sum::<f64>()
            / (0..s.p.len()).map(delta).sum::<f64>();
        assert!((weighted * dx - 0.115).abs() < 5e-4, "{}", weighted * dx);
    }

    #[test]
    fn solve3_solves_a_symmetric_system_and_refuses_a_singular_one() {
        let m = [[4.0, 1.0, 2.0], [1.0, 3.0, 0.5], [2.0, 0.5, 5.0]];
        let x = [1.0, -2.0, 0.5];
        let rhs: [f64; 3] = std::array::from_fn(|r| (0..3).map(|c| m[r][c] * x[c]).sum());
        let s = solve3(&m, &rhs).unwrap();
        for k in 0..3 {
            assert!((s[k] - x[k]).abs() < 1e-14, "{s:?}");
        }
        // Rows 1 and 3 equal: singular.
        let singular = [[1.0, 2.0, 3.0], [0.5, 4.0, 1.0], [1.0, 2.0, 3.0]];
        assert!(solve3(&singular, &rhs).is_none());
    }

    /// The Eq. (8) normal needs |grad c| h above `NORMAL_FLOOR_H` (1e-8, round-off level), a
    /// floor relative to h: in the middle of a lattice (dx = 10 um), the neighbour two spacings
    /// away moved by 1e-11 dx leaves the particle without a normal (|grad c| h = 1.3e-12, while
    /// |grad c| itself is 9e-8 1/m, above an absolute 1e-8), moved by 1e-6 dx gives it a unit
    /// one. (Not the nearest neighbour: at q = dx / h = 2/3 the cubic spline's second
    /// derivative vanishes, so moving it changes grad c only to second order.)
    #[test]
    fn the_normal_floor_is_relative_to_h() {
        let dx = 1e-5;
        let lattice = centred_lattice_square(21, dx);
        let centre = 10 * 21 + 10;
        for (shift, has_normal) in [(1e-11, false), (1e-6, true)] {
            let mut points = lattice.clone();
            points[centre + 2].x += shift * dx;
            let s = Scene::new(&points, dx);
            let grad_h = s.state.moments[centre].grad_c.norm() * s.k.h();
            let n = s.state.normal[centre];
            let what = format!("shift {shift} dx: |grad c| h = {grad_h:e}, normal {n:?}");
            if has_normal {
                assert!((n.norm() - 1.0).abs() < 1e-12, "{what}");
            } else {
                assert_eq!(n, Vec2::zeros(), "{what}");
                assert!(grad_h > 0.0, "{what}");
            }
        }
    }

    /// On exactly mirror-symmetric particles (a 41 x 41 square of nodes k dx / 2, the square
    /// droplet's, and a lattice disc) the mirror image x -> -x of a particle gets the mirrored
    /// curvature: kappa equal and the normal mirrored, to round-off, for the paper's scheme
    /// and for `geometric-fit`. With the bare sign n_i . n_j > 0 as the stencil's face test
    /// (without the margin of `sides::SAME_FACE_MIN`), `geometric-fit` gave four particles on
    /// the square's edges three spacings from a corner a curvature 15 % from their mirror
    /// images'.
    #[test]
    fn mirror_images_get_mirrored_curvatures() {
        let dx = 0.25e-3;
        let square = centred_lattice_square(41, dx);
        let disc = lattice_disc(Vec2::zeros(), 5.0e-3, dx);
        for (shape, points) in [("square", square), ("disc", disc)] {
            let s = Scene::new(&points, dx);
            let mirror: Vec<usize> = points
                .iter()
                .map(|x| {
                    let found = points.iter().position(|y| y.x == -x.x && y.y == x.y);
                    found.expect("the points are mirror-symmetric")
                })
                .collect();
            for scheme in [CurvatureScheme::Geometric, CurvatureScheme::GeometricFit] {
                let c = s.eval(scheme, &CurvatureOptions::default());
                for i in s.surface() {
                    let (a, b) = (c[i], c[mirror[i]]);
                    let what = format!("{shape}, {}, particle {i}", scheme.name());
                    // kappa is of order 1/R = 200 1/m, or 0 on a straight edge.
                    let close = (a.kappa - b.kappa).abs() <= 1e-12 * a.kappa.abs().max(1.0);
                    assert!(close, "{what}: kappa {} against {}", a.kappa, b.kappa);
                    let mirrored = Vec2::new(-b.normal.x, b.normal.y);
                    assert!((a.normal - mirrored).norm() < 1e-12, "{what}: normals");
                }
            }
        }
    }

    #[test]
    fn fit_weights_fall_smoothly_to_zero_at_the_stencil_edge() {
        assert_eq!(fit_weight(0.0), 1.0);
        assert_eq!(fit_weight(0.5), 0.25);
        assert_eq!(fit_weight(0.75), 0.0625);
        assert_eq!(fit_weight(1.0), 0.0);
        assert_eq!(fit_weight(2.0), 0.0);
    }
}
