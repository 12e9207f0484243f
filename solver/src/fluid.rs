//! The weakly-compressible fluid: Eqs. (4)-(6) of Zhong et al. (2025), with the optional
//! XSPH (ref. [42]) and tensile (ref. [43]) corrections.
//!
//! One fused gather loop computes, for every fluid particle i,
//! - continuity with delta-SPH, Eq. (4) and (6):
//!   drho_i/dt = rho_i sum_j u_ij . gradW_ij V_j + delta c0 h sum_j Y_ij . gradW_ij V_j,
//!   Y_ij = 2 (rho_i - rho_j) r_ij / |r_ij|^2. With r_ij = r_i - r_j and dW/dr < 0 the term
//!   lowers rho_i where rho_i > rho_j: it diffuses density (the sign of Antuono et al. 2010).
//!   Optionally the hydrostatic part of the difference is left out (Fourtakas et al. 2019),
//!   see [`DiffusionForm`].
//! - momentum, Eq. (4)-(5):
//!   du_i/dt = - sum_j (p_i + p_j)/rho_i gradW_ij V_j (pressure)
//!   plus sum_j (1/rho_i) (2 mu_i mu_j/(mu_i + mu_j)) pi_ij gradW_ij V_j (viscosity)
//!   plus g + b_i/rho_i, with
//!   pi_ij = 2 (n_D + 2) u_ij . r_ij / (|r_ij|^2 + eta^2), eta^2 = 0.01 h^2 (the usual
//!   regularisation, absent from the paper's Eq. 5, which is singular at r_ij = 0);
//! - optionally Monaghan's (1992) artificial viscosity - sum_j m_j Pi_ij gradW_ij, which the
//!   paper does not use (an option for scenes whose physical viscosity is too small to damp
//!   acoustic noise, e.g. metre-scale water);
//! - the XSPH velocity correction eps sum_j (m_j / rho_bar_ij) (u_j - u_i) W_ij, and
//!   Monaghan's tensile term - sum_j m_j R_ij f_ij^n gradW_ij.
//!
//! The same loop also sums, when asked, pass 1 of the surface pipeline (the moments of
//! [`crate::surface::moments`]) and heat conduction, Eq. (40) ([`crate::thermal`]): one
//! traversal of the pairs, one distance and one kernel evaluation per pair for all of them.
//! Fixed particles (walls, solids) get zero fluid rates; a solid still sums its moments (its
//! free surface loses heat) and its conduction, a Dirichlet wall its conduction (the heat it
//! takes, for the energy audit).
//!
//! Each term that is off is compiled out of the loop: the switches are const generics,
//! chosen once per call by [`pair_pass`].

use rayon::prelude::*;

use crate::kernel::SphKernel;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles};
use crate::physics::{DiffusionForm, Physics, Viscosity};
use crate::surface::Moments;
use crate::thermal::{self, HeatPoint};
use crate::{DIM, Vec2};

/// Linear equation of state of Eq. (4): p = c0^2 (rho - rho0).
#[inline]
pub fn pressure(rho: f64, rho0: f64, c0: f64) -> f64 {
    c0 * c0 * (rho - rho0)
}

/// Rates of one particle, written once per evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rates {
    /// du/dt (m/s^2).
    pub acc: Vec2,
    /// drho/dt (kg/m^3/s).
    pub drho: f64,
    /// XSPH correction added to the velocity that moves the particle (m/s).
    pub xsph: Vec2,
}

/// The constants of the fluid terms, derived once from [`Physics`].
#[derive(Clone, Copy, Debug)]
pub struct FluidTerms {
    gravity: Vec2,
    /// delta c0 h (m^2/s).
    diffusion: Option<f64>,
    /// rho0 g / c0^2 (kg/m^4) for the hydrostatic form of the diffusion; zero otherwise.
    hydrostatic_density: Vec2,
    /// mu (Pa s) times 2 (n_D + 2); 2 (n_D + 2) alone when the viscosity depends on the
    /// temperature (the pair's mu is then the harmonic mean of the particles' mu(T)).
    viscosity: Option<f64>,
    /// Whether mu depends on the temperature (read from the heat records).
    variable_viscosity: bool,
    /// alpha c0 h (m^2/s) of Monaghan's artificial viscosity.
    artificial_viscosity: Option<f64>,
    eta2: f64,
    xsph: Option<f64>,
    tensile: Option<(f64, i32, f64)>,
}

impl FluidTerms {
    /// The terms a scene's physics asks for; `w_dx` is W(dx) for the tensile correction.
    pub fn new(physics: &Physics, w_dx: f64) -> Self {
        let h = physics.h();
        Self {
            gravity: physics.gravity,
            diffusion: physics
                .density_diffusion
                .as_ref()
                .map(|d| d.delta * physics.c0 * h),
            hydrostatic_density: match physics.density_diffusion.as_ref().map(|d| d.form) {
                Some(DiffusionForm::Hydrostatic) => {
                    physics.gravity * (physics.rho0 / (physics.c0 * physics.c0))
                }
                _ => Vec2::zeros(),
            },
            viscosity: physics.viscosity.as_ref().map(|v| match v {
                Viscosity::Constant { mu } => mu * 2.0 * (DIM + 2.0),
                Viscosity::Temperature { .. } => 2.0 * (DIM + 2.0),
            }),
            variable_viscosity: physics
                .viscosity
                .as_ref()
                .is_some_and(|v| v.of_temperature().is_some()),
            artificial_viscosity: physics
                .artificial_viscosity
                .as_ref()
                .map(|a| a.alpha * physics.c0 * h),
            eta2: 0.01 * h * h,
            xsph: physics.xsph.as_ref().map(|x| x.eps),
            tensile: physics
                .tensile_correction
                .as_ref()
                .map(|t| (t.eps, t.exponent, 1.0 / w_dx)),
        }
    }
}

/// What the pair loop reads of a neighbour, packed in one record so that a neighbour costs one
/// cache-friendly load (and one bounds check) instead of one per array.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FluidPoint {
    /// Position (m).
    pub pos: Vec2,
    /// Velocity (m/s): the wall's own velocity for walls (continuity).
    pub vel: Vec2,
    /// Velocity seen by the viscous term (m/s): the no-slip ghost velocity for walls.
    pub visc_vel: Vec2,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Pressure (Pa).
    pub p: f64,
    /// Volume V = m / rho (m^2).
    pub vol: f64,
    /// 1 for fluid particles, 0 for walls (XSPH sums over fluid only).
    pub fluid: f64,
}

/// Packs the particle arrays into `out` (one pass, parallel). The velocity of the viscous term
/// is the velocity; the caller overwrites it for walls with their no-slip ghost velocities.
pub fn pack(particles: &Particles, out: &mut Vec<FluidPoint>) {
    out.resize(particles.len(), FluidPoint::default());
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let rho = particles.rho[i];
            *o = FluidPoint {
                pos: particles.pos[i],
                vel: particles.vel[i],
                visc_vel: particles.vel[i],
                rho,
                p: particles.pressure[i],
                vol: particles.mass[i] / rho,
                fluid: if particles.kind[i] == Kind::Fluid {
                    1.0
                } else {
                    0.0
                },
            };
        });
}

/// The optional outputs of the pair pass besides the rates.
#[derive(Debug, Default)]
pub struct PassOutputs<'a> {
    /// The surface moments of pass 1, when surface physics or the losses need them.
    pub moments: Option<&'a mut Vec<Moments>>,
    /// The conduction part of dh/dt (W/kg), when heat transfer is on ([`thermal`]).
    pub heat_rate: Option<&'a mut Vec<f64>>,
}

/// Evaluates the fluid rates of every particle (fixed particles get zero rates) from the
/// packed points; `body_acc`, when given, is added to du/dt (b_i / rho_i of Eq. 4).
pub fn fluid_rates<K: SphKernel>(
    kernel: &K,
    terms: &FluidTerms,
    points: &[FluidPoint],
    neighbours: &NeighbourList,
    body_acc: Option<&[Vec2]>,
    out: &mut [Rates],
) {
    pair_pass(
        kernel,
        terms,
        points,
        None,
        neighbours,
        body_acc,
        out,
        PassOutputs::default(),
    );
}

/// [`fluid_rates`] (without a body force) and, in the same neighbour loop, the kernel sums of
/// the surface pipeline's pass 1 ([`crate::surface::moments`], bitwise the same values).
/// The caller adds the surface forces to the rates once the pipeline has them.
pub fn fluid_rates_and_moments<K: SphKernel>(
    kernel: &K,
    terms: &FluidTerms,
    points: &[FluidPoint],
    neighbours: &NeighbourList,
    out: &mut [Rates],
    moments: &mut Vec<Moments>,
) {
    pair_pass(
        kernel,
        terms,
        points,
        None,
        neighbours,
        None,
        out,
        PassOutputs {
            moments: Some(moments),
            heat_rate: None,
        },
    );
}

/// The fused pair pass: the fluid rates into `out`, and each output of `extra` that is
/// given. `heat` holds the heat records ([`thermal::pack`]); it is needed for conduction and
/// for a temperature-dependent viscosity.
pub fn pair_pass<K: SphKernel>(
    kernel: &K,
    terms: &FluidTerms,
    points: &[FluidPoint],
    heat: Option<&[HeatPoint]>,
    neighbours: &NeighbourList,
    body_acc: Option<&[Vec2]>,
    out: &mut [Rates],
    extra: PassOutputs<'_>,
) {
    assert!(
        !(terms.variable_viscosity || extra.heat_rate.is_some()) || heat.is_some(),
        "conduction and a temperature-dependent viscosity read the heat records"
    );
    let pass = Pass {
        kernel,
        terms,
        points,
        heat: heat.unwrap_or(&[]),
        neighbours,
        body_acc,
        support2: kernel.support() * kernel.support(),
        w0: kernel.w(0.0),
    };
    let mom = extra.moments.is_some();
    let conduct = extra.heat_rate.is_some();
    let mut moments = extra.moments;
    let mut heat_rate = extra.heat_rate;
    if let Some(m) = moments.as_deref_mut() {
        m.resize(points.len(), Moments::default());
    }
    if let Some(h) = heat_rate.as_deref_mut() {
        h.resize(points.len(), 0.0);
    }
    let outs = Outputs {
        rates: out,
        moments: moments.map_or(&mut [][..], |m| m.as_mut_slice()),
        heat: heat_rate.map_or(&mut [][..], |h| h.as_mut_slice()),
    };
    macro_rules! dispatch {
        ([$($done:literal),*]) => {
            rates_pass::<K, $($done),*>(&pass, outs)
        };
        ([$($done:literal),*] $flag:expr $(, $rest:expr)*) => {
            if $flag {
                dispatch!([$($done,)* true] $($rest),*)
            } else {
                dispatch!([$($done,)* false] $($rest),*)
            }
        };
    }
    // A temperature-dependent viscosity is a case of the viscous term: dispatched only there.
    if terms.viscosity.is_some() {
        dispatch!(
            [true]
            terms.variable_viscosity,
            terms.artificial_viscosity.is_some(),
            terms.diffusion.is_some(),
            terms.tensile.is_some(),
            terms.xsph.is_some(),
            mom,
            conduct
        )
    } else {
        dispatch!(
            [false, false]
            terms.artificial_viscosity.is_some(),
            terms.diffusion.is_some(),
            terms.tensile.is_some(),
            terms.xsph.is_some(),
            mom,
            conduct
        )
    }
}

/// The output slices of one pass (empty when not asked for).
struct Outputs<'a> {
    rates: &'a mut [Rates],
    moments: &'a mut [Moments],
    heat: &'a mut [f64],
}

#[inline]
fn tensile_r(p: f64, rho: f64, eps: f64) -> f64 {
    if p < 0.0 { -eps * p / (rho * rho) } else { 0.0 }
}

/// What the pair loop of one particle reads.
struct Pass<'a, K> {
    kernel: &'a K,
    terms: &'a FluidTerms,
    points: &'a [FluidPoint],
    heat: &'a [HeatPoint],
    neighbours: &'a NeighbourList,
    body_acc: Option<&'a [Vec2]>,
    support2: f64,
    w0: f64,
}

/// What the pass computes of one particle.
type ParticleSums = (Rates, Moments, f64);

impl<K: SphKernel> Pass<'_, K> {
    /// The sums of a fixed particle (wall or solid): no fluid rates; its conduction when it
    /// conducts, and its moments when it is solid material.
    #[inline(always)]
    fn fixed_particle<const MOM: bool, const HEAT: bool>(
        &self,
        i: usize,
        pi: &FluidPoint,
    ) -> ParticleSums {
        let (hi, solid) = if HEAT || MOM {
            self.heat
                .get(i)
                .map_or((HeatPoint::default(), false), |h| (*h, h.solid))
        } else {
            (HeatPoint::default(), false)
        };
        let moments = MOM && solid;
        let conducts = HEAT && hi.k != 0.0;
        if !moments && !conducts {
            return (Rates::default(), Moments::default(), 0.0);
        }
        let mut m = Moments::self_term(pi.vol, self.w0);
        let mut heat = 0.0;
        for &j in self.neighbours.of(i) {
            let pj = &self.points[j as usize];
            let rij = pi.pos - pj.pos;
            let r2 = rij.norm_squared();
            if r2 >= self.support2 {
                continue;
            }
            let r = r2.sqrt();
            if moments && r2 != 0.0 {
                let (wm, fm) = self.kernel.w_and_factor(r);
                m.add_neighbour(rij, wm, fm, pj.vol);
            }
            if conducts {
                let f = self.kernel.grad_factor(r);
                heat += thermal::conduction_pair(&hi, &self.heat[j as usize], pj.vol, f);
            }
        }
        (
            Rates::default(),
            if moments { m } else { Moments::default() },
            heat / pi.rho,
        )
    }

    /// The rates of particle i and, with `MOM`, its surface moments, with `HEAT` its
    /// conduction rate (else the defaults).
    #[inline(always)]
    fn particle<
        const VISC: bool,
        const VAR_MU: bool,
        const ART: bool,
        const DELTA: bool,
        const TENSILE: bool,
        const XSPH: bool,
        const MOM: bool,
        const HEAT: bool,
    >(
        &self,
        i: usize,
        pi: &FluidPoint,
    ) -> ParticleSums {
        let Self {
            kernel,
            terms,
            points,
            heat,
            neighbours,
            body_acc,
            support2,
            w0,
        } = *self;
        if pi.fluid == 0.0 {
            return self.fixed_particle::<MOM, HEAT>(i, pi);
        }
        let mu_c = terms.viscosity.unwrap_or(0.0);
        let dif_c = terms.diffusion.unwrap_or(0.0);
        let art_c = terms.artificial_viscosity.unwrap_or(0.0);
        let xsph_eps = terms.xsph.unwrap_or(0.0);
        let (t_eps, t_n, t_inv_wdx) = terms.tensile.unwrap_or((0.0, 4, 1.0));
        let eta2 = terms.eta2;
        let hydro = terms.hydrostatic_density;
        let hi = if HEAT || VAR_MU {
            heat[i]
        } else {
            HeatPoint::default()
        };
        // Pass 1 of the surface pipeline (Eqs. 9, 12, 15), when asked for.
        let mut m = Moments::self_term(pi.vol, w0);
        let ti = if TENSILE {
            tensile_r(pi.p, pi.rho, t_eps)
        } else {
            0.0
        };
        let mut div = 0.0;
        let mut dif = 0.0;
        let mut fp = Vec2::zeros();
        let mut fv = Vec2::zeros();
        let mut xs = Vec2::zeros();
        let mut conduction = 0.0;
        for &j in neighbours.of(i) {
            let pj = &points[j as usize];
            let rij = pi.pos - pj.pos;
            let r2 = rij.norm_squared();
            if r2 >= support2 {
                continue;
            }
            let r = r2.sqrt();
            // gradW_ij = F(r) r_ij with F = (dW/dr) / r.
            let (w, f) = if XSPH || TENSILE {
                kernel.w_and_factor(r)
            } else {
                (0.0, kernel.grad_factor(r))
            };
            let g = rij * f;
            let vj = pj.vol;
            if MOM && r2 != 0.0 {
                // As in `surface::moments` (coincident particles left out).
                let (wm, fm) = kernel.w_and_factor(r);
                m.add_neighbour(rij, wm, fm, vj);
            }
            if HEAT {
                conduction += thermal::conduction_pair(&hi, &heat[j as usize], vj, f);
            }
            let uij = pi.vel - pj.vel;
            div += uij.dot(&g) * vj;
            if DELTA {
                // Y_ij . gradW = 2 (rho_i - rho_j) (r_ij . r_ij) F / r^2 = 2 (rho_i - rho_j) F,
                // less the hydrostatic difference rho0 g . r_ij / c0^2 in the hydrostatic form.
                let drho = pi.rho - pj.rho - hydro.dot(&rij);
                dif += 2.0 * drho * f * vj;
            }
            let mut coef = (pi.p + pj.p) * vj;
            if TENSILE {
                let rr = if pi.p > 0.0 && pj.p > 0.0 {
                    0.01 * (pi.p / (pi.rho * pi.rho) + pj.p / (pj.rho * pj.rho))
                } else {
                    ti + tensile_r(pj.p, pj.rho, t_eps)
                };
                let fw = w * t_inv_wdx;
                coef += pi.rho * vj * pj.rho * rr * fw.powi(t_n);
            }
            if ART {
                let ur = uij.dot(&rij);
                if ur < 0.0 {
                    // Monaghan (1992): Pi_ij = -alpha c0 h u_ij.r_ij / (rho_bar (r^2 + eta^2)).
                    let pi_ij = -art_c * ur / (0.5 * (pi.rho + pj.rho) * (r2 + eta2));
                    coef += pi.rho * vj * pj.rho * pi_ij;
                }
            }
            fp -= g * coef;
            if VISC {
                let uvij = pi.visc_vel - pj.visc_vel;
                if VAR_MU {
                    // The harmonic mean of Eq. (4); a fixed neighbour takes mu_i.
                    let mu_j = if pj.fluid == 0.0 {
                        hi.mu
                    } else {
                        heat[j as usize].mu
                    };
                    let mu_sum = hi.mu + mu_j;
                    let mu_ij = if mu_sum > 0.0 {
                        2.0 * hi.mu * mu_j / mu_sum
                    } else {
                        0.0
                    };
                    fv += g * (uvij.dot(&rij) / (r2 + eta2) * vj * mu_ij);
                } else {
                    fv += g * (uvij.dot(&rij) / (r2 + eta2) * vj);
                }
            }
            if XSPH {
                // m_j / rho_bar_ij with m_j = V_j rho_j; fixed particles are left out.
                xs += (pj.vel - pi.vel) * (pj.fluid * vj * pj.rho * w / (0.5 * (pi.rho + pj.rho)));
            }
        }
        let inv_rho = 1.0 / pi.rho;
        let mut acc = (fp + fv * mu_c) * inv_rho + terms.gravity;
        if let Some(b) = body_acc {
            acc += b[i];
        }
        let rates = Rates {
            acc,
            drho: pi.rho * div + dif_c * dif,
            xsph: xs * xsph_eps,
        };
        // Divided (not times 1/rho) as `thermal::conduction_rates` does: the same bits.
        (rates, m, conduction / pi.rho)
    }
}

/// The parallel loop over the particles: each writes its own rates (and moments, and
/// conduction rate) once.
fn rates_pass<
    K: SphKernel,
    const VISC: bool,
    const VAR_MU: bool,
    const ART: bool,
    const DELTA: bool,
    const TENSILE: bool,
    const XSPH: bool,
    const MOM: bool,
    const HEAT: bool,
>(
    pass: &Pass<'_, K>,
    outs: Outputs<'_>,
) {
    let particle = |i: usize, pi: &FluidPoint| {
        pass.particle::<VISC, VAR_MU, ART, DELTA, TENSILE, XSPH, MOM, HEAT>(i, pi)
    };
    let Outputs {
        rates,
        moments,
        heat,
    } = outs;
    let points = pass.points.par_iter();
    match (MOM, HEAT) {
        (true, true) => rates
            .par_iter_mut()
            .zip(moments.par_iter_mut())
            .zip(heat.par_iter_mut())
            .zip(points)
            .enumerate()
            .with_min_len(crate::PAIR_LOOP_MIN_LEN)
            .for_each(|(i, (((o, m), h), pi))| (*o, *m, *h) = particle(i, pi)),
        (true, false) => rates
            .par_iter_mut()
            .zip(moments.par_iter_mut())
            .zip(points)
            .enumerate()
            .with_min_len(crate::PAIR_LOOP_MIN_LEN)
            .for_each(|(i, ((o, m), pi))| (*o, *m, _) = particle(i, pi)),
        (false, true) => rates
            .par_iter_mut()
            .zip(heat.par_iter_mut())
            .zip(points)
            .enumerate()
            .with_min_len(crate::PAIR_LOOP_MIN_LEN)
            .for_each(|(i, ((o, h), pi))| (*o, _, *h) = particle(i, pi)),
        (false, false) => rates
            .par_iter_mut()
            .zip(points)
            .enumerate()
            .with_min_len(crate::PAIR_LOOP_MIN_LEN)
            .for_each(|(i, (o, pi))| *o = particle(i, pi).0),
    }
}
