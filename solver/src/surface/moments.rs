//! Pass 1 of the surface pipeline: the kernel sums every surface scheme reads, gathered in one
//! neighbour loop per particle (fluid and wall neighbours alike, so that a liquid resting on
//! a wall has no free surface along it).
//!
//! - Eq. (9): colour gradient grad c_i = sum_j V_j gradW_ij (points into the fluid);
//! - Eq. (12): Shepard sum Gamma_i = sum_j V_j W_ij, the self term V_i W(0) included;
//! - Eq. (15): the first-moment matrix A_i = sum_j V_j gradW_ij (x) (r_j - r_i), whose inverse
//!   is the kernel-gradient-correction matrix L_i (symmetric for a radial kernel);
//! - Eq. (20): the position divergence div r_i = trace(A_i).
//!
//! A simulation step does not call this pass: the fluid pass sums the same terms in its own
//! neighbour loop ([`crate::fluid::fluid_rates_and_moments`], bitwise the same values).

use rayon::prelude::*;

use crate::fluid::{self, FluidPoint};
use crate::kernel::SphKernel;
use crate::neighbours::NeighbourList;
use crate::particles::Particles;
use crate::{Mat2, Vec2};

/// The kernel sums of one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// First-moment matrix A_i of Eq. (15) (dimensionless; the identity in a full support).
    pub a: Mat2,
    /// Colour gradient grad c_i of Eq. (9) (1/m).
    pub grad_c: Vec2,
    /// Shepard sum Gamma_i of Eq. (12) (dimensionless).
    pub gamma: f64,
}

impl Moments {
    /// The moments before any neighbour: the self term V_i W(0) of Gamma_i.
    #[inline]
    pub fn self_term(vol_i: f64, w0: f64) -> Self {
        Self {
            a: Mat2::zeros(),
            grad_c: Vec2::zeros(),
            gamma: vol_i * w0,
        }
    }

    /// Adds neighbour j at r_ij = r_i - r_j (not coincident, inside the support) with kernel
    /// value `w`, gradient factor `f` (gradW_ij = f r_ij) and volume `vol_j`.
    #[inline]
    pub fn add_neighbour(&mut self, rij: Vec2, w: f64, f: f64, vol_j: f64) {
        let g = rij * f;
        self.grad_c += g * vol_j;
        self.gamma += w * vol_j;
        // gradW_ij (x) (r_j - r_i) = -gradW_ij (x) r_ij
        self.a -= g * rij.transpose() * vol_j;
    }

    /// Eq. (20): div r_i = trace(A_i) (2 in a full support in 2D).
    pub fn div_r(&self) -> f64 {
        self.a.trace()
    }

    /// The smallest eigenvalue of A_i (Marrone et al. 2010's lambda).
    pub fn lambda_min(&self) -> f64 {
        let (a, b, d) = (
            self.a[(0, 0)],
            0.5 * (self.a[(0, 1)] + self.a[(1, 0)]),
            self.a[(1, 1)],
        );
        0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt()
    }

    /// The kernel-gradient-correction matrix L_i = A_i^{-1} of Eq. (15), with the safeguard of
    /// SPHysics (the code family the paper modified): A is symmetrised and inverted only when
    /// det A > 0.01 and both diagonal terms exceed 0.25; otherwise L = I (no correction), so a
    /// particle with a truncated or empty support never gets an exploding gradient.
    pub fn correction_matrix(&self) -> Mat2 {
        let b = 0.5 * (self.a[(0, 1)] + self.a[(1, 0)]);
        let (a, d) = (self.a[(0, 0)], self.a[(1, 1)]);
        let det = a * d - b * b;
        if det > 0.01 && a > 0.25 && d > 0.25 {
            Mat2::new(d, -b, -b, a) / det
        } else {
            Mat2::identity()
        }
    }

    /// Eq. (8): the unit normal grad c / |grad c| (inward), or zero when |grad c| <= `cutoff`.
    pub fn normal(&self, cutoff: f64) -> Vec2 {
        let n = self.grad_c.norm();
        if n > cutoff {
            self.grad_c / n
        } else {
            Vec2::zeros()
        }
    }

    /// Eq. (25): the surface delta function delta_f = 2 max(1, 0.5 / Gamma) |grad c| (1/m)
    /// of Vergnaud et al. (2022).
    pub fn delta(&self) -> f64 {
        let factor = if self.gamma > 0.0 {
            (0.5 / self.gamma).max(1.0)
        } else {
            1.0
        };
        2.0 * factor * self.grad_c.norm()
    }
}

/// Computes the moments of every fluid particle (walls get the default).
pub fn moments<K: SphKernel>(
    kernel: &K,
    p: &Particles,
    neighbours: &NeighbourList,
    out: &mut Vec<Moments>,
) {
    let mut points = Vec::new();
    fluid::pack(p, &mut points);
    moments_of_points(kernel, &points, neighbours, out);
}

/// [`moments`] from the packed pair records of [`fluid::pack`] (what a step has already built):
/// one record per neighbour, and the volume V_j = m_j / rho_j computed once per particle
/// instead of once per pair. The same sums, bitwise.
pub fn moments_of_points<K: SphKernel>(
    kernel: &K,
    points: &[FluidPoint],
    neighbours: &NeighbourList,
    out: &mut Vec<Moments>,
) {
    out.resize(points.len(), Moments::default());
    let support2 = kernel.support() * kernel.support();
    let w0 = kernel.w(0.0);
    out.par_iter_mut()
        .zip(points.par_iter())
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, (o, pi))| {
            if pi.fluid == 0.0 {
                *o = Moments::default();
                return;
            }
            let mut m = Moments::self_term(pi.vol, w0);
            for &j in neighbours.of(i) {
                let pj = &points[j as usize];
                let rij = pi.pos - pj.pos;
                let r2 = rij.norm_squared();
                if r2 >= support2 || r2 == 0.0 {
                    continue;
                }
                let (w, f) = kernel.w_and_factor(r2.sqrt());
                m.add_neighbour(rij, w, f, pj.vol);
            }
            *o = m;
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::lattice_block;
    use crate::kernel::CubicSpline;
    use crate::neighbours::CellList;
    use crate::particles::Kind;

    #[test]
    fn one_neighbour_adds_its_gradient_shepard_weight_and_moment() {
        let (vol_i, vol_j, w0) = (2.0, 3.0, 0.5);
        let mut m = Moments::self_term(vol_i, w0);
        assert_eq!(m.gamma, 1.0);
        assert_eq!((m.a, m.grad_c), (Mat2::zeros(), Vec2::zeros()));
        let rij = Vec2::new(1.0, -2.0);
        let (w, f) = (0.25, -0.5);
        m.add_neighbour(rij, w, f, vol_j);
        // grad c = V_j F r_ij; Gamma += V_j W; A = -V_j F r_ij r_ij^T.
        assert_eq!(m.grad_c, Vec2::new(-1.5, 3.0));
        assert_eq!(m.gamma, 1.75);
        assert_eq!(m.a, Mat2::new(1.5, -3.0, -3.0, 6.0));
        assert_eq!(m.div_r(), 7.5);
    }

    #[test]
    fn eigenvalue_inverse_normal_and_delta_in_closed_form() {
        let mut m = Moments {
            a: Mat2::new(2.0, 0.5, 0.3, 1.0),
            grad_c: Vec2::new(3.0, 4.0),
            gamma: 1.0,
        };
        // The symmetric part [[2, 0.4], [0.4, 1]]: lambda = 1.5 -+ sqrt(0.25 + 0.16).
        assert!((m.lambda_min() - (1.5 - 0.41_f64.sqrt())).abs() < 1e-15);
        m.a = Mat2::new(1.0, 0.0, 0.0, 0.3);
        assert!((m.lambda_min() - 0.3).abs() < 1e-15);
        m.a = Mat2::new(0.3, 0.0, 0.0, 1.0);
        assert!((m.lambda_min() - 0.3).abs() < 1e-15);
        // L = (sym A)^-1 when well conditioned.
        m.a = Mat2::new(2.0, 0.5, 0.3, 1.0);
        let s = Mat2::new(2.0, 0.4, 0.4, 1.0);
        assert!((m.correction_matrix() * s - Mat2::identity()).norm() < 1e-15);
        // The safeguard: a diagonal term at 0.25 (not above), or det A at most 0.01.
        m.a = Mat2::new(0.25, 0.0, 0.0, 1.0);
        assert_eq!(m.correction_matrix(), Mat2::identity());
        m.a = Mat2::new(1.0, 0.0, 0.0, 0.25);
        assert_eq!(m.correction_matrix(), Mat2::identity());
        m.a = Mat2::new(0.3, 0.29, 0.29, 0.3);
        assert_eq!(m.correction_matrix(), Mat2::identity());
        m.a = Mat2::new(0.3, 0.0, 0.0, 0.3);
        assert!((m.correction_matrix() - Mat2::identity() / 0.3).norm() < 1e-14);
        // Eq. (8): |grad c| = 5; no normal at or below the cut-off.
        assert_eq!(m.normal(4.9), Vec2::new(0.6, 0.8));
        assert_eq!(m.normal(5.0), Vec2::zeros());
        // Eq. (25): 2 max(1, 0.5 / Gamma) |grad c|.
        assert_eq!(m.delta(), 10.0);
        m.gamma = 0.5;
        assert_eq!(m.delta(), 10.0);
        m.gamma = 0.25;
        assert_eq!(m.delta(), 20.0);
        m.gamma = 0.0;
        assert_eq!(m.delta(), 10.0);
    }

    #[test]
    fn lattice_interior_has_the_full_support_moments_and_walls_none() {
        let dx = 1e-3;
        let mut p = Particles::new();
        for x in lattice_block(Vec2::zeros(), Vec2::new(12.0 * dx, 12.0 * dx), dx) {
            let kind = if x.y < dx { Kind::Wall } else { Kind::Fluid };
            p.push(kind, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        // A coincident copy of one interior particle is left out of the other's sums.
        let twin = 6 * 12 + 6;
        p.push(
            Kind::Fluid,
            p.pos[twin],
            Vec2::zeros(),
            1000.0,
            1000.0 * dx * dx,
        );
        let k = CubicSpline::new(1.5 * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, k.support(), &mut list);
        let mut m = Vec::new();
        moments(&k, &p, &list, &mut m);
        for i in 0..12 * 12 {
            let x = p.pos[i];
            if p.kind[i] == Kind::Wall {
                assert_eq!(m[i], Moments::default());
                continue;
            }
            let inside = [x.x, x.y].iter().all(|c| *c > 3.0 * dx && *c < 9.0 * dx);
            if inside && i != twin && (x - p.pos[twin]).norm() > k.support() {
                // The lattice sums of a cubic spline at h = 1.5 dx: 1 and I to 1 %.
                assert!((m[i].gamma - 1.0).abs() < 0.01, "{}", m[i].gamma);
                assert!((m[i].a - Mat2::identity()).norm() < 0.01);
                assert!(m[i].grad_c.norm() < 1e-9 / dx);
            }
        }
        // The twin and its copy: each other's W(0) V left out, the rest the same.
        let copy = p.len() - 1;
        assert_eq!(m[twin].gamma, m[copy].gamma);
        let mut single = p.clone();
        single.pos.pop();
        single.vel.pop();
        single.rho.pop();
        single.pressure.pop();
        single.mass.pop();
        single.kind.pop();
        single.id.pop();
        CellList::new().build(&single.pos, k.support(), &mut list);
        let mut alone = Vec::new();
        moments(&k, &single, &list, &mut alone);
        assert_eq!(m[twin].gamma, alone[twin].gamma);
        assert_eq!(m[twin].a, alone[twin].a);
    }
}
