//! Smoothing kernels W(r, h) in two dimensions (Eq. 2-3 of Zhong et al. 2025).
//!
//! Both kernels have compact support of radius 2h. The paper uses the cubic spline of
//! Monaghan (1992) [49] with h = 1.5 dx; the Wendland C2 kernel is offered as the common
//! alternative that is free of the pairing instability.
//!
//! The hot loops are generic over [`SphKernel`], so the kernel choice is resolved once per
//! pass, not once per pair; [`Kernel`] is the run-time value a scene stores, and
//! [`with_kernel!`](crate::with_kernel) turns it into the concrete type.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use crate::Vec2;

/// Which kernel function a scene uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// Monaghan's cubic B-spline (the paper's choice, ref. [49]).
    #[default]
    CubicSpline,
    /// Wendland's C2 kernel (Wendland 1995; Dehnen & Aly 2012).
    WendlandC2,
}

impl KernelKind {
    /// The name a parameter file and a report use (the serde spelling).
    pub fn name(self) -> &'static str {
        match self {
            Self::CubicSpline => "cubic-spline",
            Self::WendlandC2 => "wendland-c2",
        }
    }
}

/// A kernel function of radius `r` with smoothing length `h`; support radius `2h`.
pub trait SphKernel: Copy + Send + Sync + std::fmt::Debug {
    /// Smoothing length h (m).
    fn h(&self) -> f64;
    /// Support radius (m): W(r) = 0 for r >= support.
    fn support(&self) -> f64 {
        2.0 * self.h()
    }
    /// Kernel value W(r) (1/m^2 in 2D).
    fn w(&self, r: f64) -> f64;
    /// Radial derivative dW/dr (1/m^3 in 2D); zero at r = 0 and beyond the support.
    fn dw_dr(&self, r: f64) -> f64;
    /// Value and radial derivative together (one evaluation of the polynomial pieces).
    fn w_and_dw(&self, r: f64) -> (f64, f64) {
        (self.w(r), self.dw_dr(r))
    }
    /// The gradient factor F(r) = (dW/dr) / r, so that grad_i W_ij = F(r) r_ij (1/m^4 in 2D);
    /// finite at r = 0 (its limit) and zero beyond the support.
    fn grad_factor(&self, r: f64) -> f64;
    /// W(r) and F(r) = (dW/dr) / r together.
    fn w_and_factor(&self, r: f64) -> (f64, f64) {
        (self.w(r), self.grad_factor(r))
    }
    /// Gradient with respect to r_i of W(|r_ij|), given r_ij = r_i - r_j and r = |r_ij|.
    #[inline]
    fn grad(&self, rij: Vec2, r: f64) -> Vec2 {
        if r <= 0.0 {
            Vec2::zeros()
        } else {
            rij * (self.dw_dr(r) / r)
        }
    }
}

/// The cubic spline of Monaghan (1992), normalised in 2D: sigma = 10 / (7 pi h^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicSpline {
    h: f64,
    inv_h: f64,
    sigma: f64,
}

impl CubicSpline {
    /// Cubic spline with smoothing length `h` (m).
    pub fn new(h: f64) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            sigma: 10.0 / (7.0 * PI * h * h),
        }
    }
}

impl SphKernel for CubicSpline {
    #[inline]
    fn h(&self) -> f64 {
        self.h
    }
    #[inline]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1.0 {
            self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            self.sigma * 0.25 * t * t * t
        } else {
            0.0
        }
    }
    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let s = self.sigma * self.inv_h;
        if q < 1.0 {
            s * (-3.0 * q + 2.25 * q * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * s * t * t
        } else {
            0.0
        }
    }
    #[inline]
    fn w_and_dw(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        let s = self.sigma * self.inv_h;
        if q < 1.0 {
            (
                self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q),
                s * (-3.0 * q + 2.25 * q * q),
            )
        } else if q < 2.0 {
            let t = 2.0 - q;
            (self.sigma * 0.25 * t * t * t, -0.75 * s * t * t)
        } else {
            (0.0, 0.0)
        }
    }
    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        let s = self.sigma * self.inv_h * self.inv_h;
        if q < 1.0 {
            s * (-3.0 + 2.25 * q)
        } else if q < 2.0 {
            let t = 2.0 - q;
            -0.75 * s * t * t / q
        } else {
            0.0
        }
    }
    #[inline]
    fn w_and_factor(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        let s = self.sigma * self.inv_h * self.inv_h;
        if q < 1.0 {
            (
                self.sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q),
                s * (-3.0 + 2.25 * q),
            )
        } else if q < 2.0 {
            let t = 2.0 - q;
            (self.sigma * 0.25 * t * t * t, -0.75 * s * t * t / q)
        } else {
            (0.0, 0.0)
        }
    }
}

/// Wendland's C2 kernel in 2D with support 2h: W = 7/(4 pi h^2) (1 - q/2)^4 (2q + 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WendlandC2 {
    h: f64,
    inv_h: f64,
    sigma: f64,
}

impl WendlandC2 {
    /// Wendland C2 kernel with smoothing length `h` (m).
    pub fn new(h: f64) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            sigma: 7.0 / (4.0 * PI * h * h),
        }
    }
}

impl SphKernel for WendlandC2 {
    #[inline]
    fn h(&self) -> f64 {
        self.h
    }
    #[inline]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t2 = t * t;
            self.sigma * t2 * t2 * (2.0 * q + 1.0)
        } else {
            0.0
        }
    }
    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            -5.0 * self.sigma * self.inv_h * q * t * t * t
        } else {
            0.0
        }
    }
    #[inline]
    fn w_and_dw(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t3 = t * t * t;
            (
                self.sigma * t3 * t * (2.0 * q + 1.0),
                -5.0 * self.sigma * self.inv_h * q * t3,
            )
        } else {
            (0.0, 0.0)
        }
    }
    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            -5.0 * self.sigma * self.inv_h * self.inv_h * t * t * t
        } else {
            0.0
        }
    }
    #[inline]
    fn w_and_factor(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            let t3 = t * t * t;
            (
                self.sigma * t3 * t * (2.0 * q + 1.0),
                -5.0 * self.sigma * self.inv_h * self.inv_h * t3,
            )
        } else {
            (0.0, 0.0)
        }
    }
}

/// The kernel a scene chose, as a run-time value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kernel {
    /// See [`CubicSpline`].
    CubicSpline(CubicSpline),
    /// See [`WendlandC2`].
    WendlandC2(WendlandC2),
}

impl Kernel {
    /// The kernel of the given kind with smoothing length `h` (m).
    pub fn new(kind: KernelKind, h: f64) -> Self {
        match kind {
            KernelKind::CubicSpline => Self::CubicSpline(CubicSpline::new(h)),
            KernelKind::WendlandC2 => Self::WendlandC2(WendlandC2::new(h)),
        }
    }
    /// Smoothing length h (m).
    pub fn h(&self) -> f64 {
        match self {
            Self::CubicSpline(k) => k.h(),
            Self::WendlandC2(k) => k.h(),
        }
    }
    /// Support radius 2h (m).
    pub fn support(&self) -> f64 {
        2.0 * self.h()
    }
    /// Kernel value W(r).
    pub fn w(&self, r: f64) -> f64 {
        match self {
            Self::CubicSpline(k) => k.w(r),
            Self::WendlandC2(k) => k.w(r),
        }
    }
    /// Radial derivative dW/dr.
    pub fn dw_dr(&self, r: f64) -> f64 {
        match self {
            Self::CubicSpline(k) => k.dw_dr(r),
            Self::WendlandC2(k) => k.dw_dr(r),
        }
    }
}

/// Runs `$body` with `$k` bound to the concrete kernel inside a [`Kernel`], so that the
/// body is compiled once per kernel type and the per-pair calls are static.
#[macro_export]
macro_rules! with_kernel {
    ($kernel:expr, |$k:ident| $body:expr) => {
        match $kernel {
            $crate::kernel::Kernel::CubicSpline($k) => $body,
            $crate::kernel::Kernel::WendlandC2($k) => $body,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn kernels(h: f64) -> [Kernel; 2] {
        [
            Kernel::new(KernelKind::CubicSpline, h),
            Kernel::new(KernelKind::WendlandC2, h),
        ]
    }

    /// Integral over the plane by a fine midpoint rule on polar rings: int W dA = 1.
    #[test]
    fn unit_integral() {
        for h in [1.0e-3, 0.37, 2.0] {
            for k in kernels(h) {
                let n = 20_000;
                let dr = k.support() / n as f64;
                let integral: f64 = (0..n)
                    .map(|i| {
                        let r = (i as f64 + 0.5) * dr;
                        2.0 * PI * r * k.w(r) * dr
                    })
                    .sum();
                assert_relative_eq!(integral, 1.0, max_relative = 1e-7);
            }
        }
    }

    /// The discrete sum over a square lattice with h = 1.5 dx is close to one too.
    #[test]
    fn lattice_partition_of_unity() {
        let dx = 0.01;
        for k in kernels(1.5 * dx) {
            let mut s = 0.0;
            for i in -5..=5 {
                for j in -5..=5 {
                    let r = ((i * i + j * j) as f64).sqrt() * dx;
                    s += k.w(r) * dx * dx;
                }
            }
            assert!((s - 1.0).abs() < 0.01, "{k:?}: sum {s}");
        }
    }

    #[test]
    fn compact_support_and_positivity() {
        for k in kernels(0.5) {
            let s = k.support();
            assert_eq!(k.w(s), 0.0);
            assert_eq!(k.w(1.5 * s), 0.0);
            assert_eq!(k.dw_dr(s), 0.0);
            assert_eq!(k.dw_dr(3.0 * s), 0.0);
            for i in 0..1000 {
                let r = s * i as f64 / 1000.0;
                assert!(k.w(r) > 0.0);
                assert!(k.dw_dr(r) <= 0.0);
            }
            assert_eq!(k.dw_dr(0.0), 0.0);
        }
    }

    #[test]
    fn derivative_matches_finite_differences() {
        for k in kernels(0.2) {
            let eps = 1e-7;
            for i in 1..400 {
                let r = k.support() * i as f64 / 400.0;
                let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
                let scale = k.w(0.0) / k.h();
                assert!(
                    (fd - k.dw_dr(r)).abs() < 1e-6 * scale,
                    "{k:?} r={r}: fd {fd} vs {}",
                    k.dw_dr(r)
                );
            }
        }
    }

    #[test]
    fn gradient_vector_matches_finite_differences() {
        let h = 0.3;
        let kc = CubicSpline::new(h);
        let kw = WendlandC2::new(h);
        let eps = 1e-7;
        let pts = [
            Vec2::new(0.1, 0.2),
            Vec2::new(-0.35, 0.1),
            Vec2::new(0.4, -0.3),
        ];
        for p in pts {
            for (w, g) in [
                (
                    &(|v: Vec2| kc.w(v.norm())) as &dyn Fn(Vec2) -> f64,
                    kc.grad(p, p.norm()),
                ),
                (&|v: Vec2| kw.w(v.norm()), kw.grad(p, p.norm())),
            ] {
                let gx = (w(p + Vec2::new(eps, 0.0)) - w(p - Vec2::new(eps, 0.0))) / (2.0 * eps);
                let gy = (w(p + Vec2::new(0.0, eps)) - w(p - Vec2::new(0.0, eps))) / (2.0 * eps);
                assert_relative_eq!(g.x, gx, max_relative = 1e-5, epsilon = 1e-9);
                assert_relative_eq!(g.y, gy, max_relative = 1e-5, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn gradient_factor_is_the_derivative_over_r() {
        for h in [0.1, 1.0] {
            let c = CubicSpline::new(h);
            let w = WendlandC2::new(h);
            for i in 1..300 {
                let r = 2.2 * h * i as f64 / 300.0;
                assert_relative_eq!(
                    c.grad_factor(r) * r,
                    c.dw_dr(r),
                    max_relative = 1e-12,
                    epsilon = 1e-300
                );
                assert_relative_eq!(
                    w.grad_factor(r) * r,
                    w.dw_dr(r),
                    max_relative = 1e-12,
                    epsilon = 1e-300
                );
                let (a, b) = c.w_and_factor(r);
                assert_relative_eq!(a, c.w(r), max_relative = 1e-14, epsilon = 1e-300);
                assert_relative_eq!(b, c.grad_factor(r), max_relative = 1e-14, epsilon = 1e-300);
                let (a, b) = w.w_and_factor(r);
                assert_relative_eq!(a, w.w(r), max_relative = 1e-14, epsilon = 1e-300);
                assert_relative_eq!(b, w.grad_factor(r), max_relative = 1e-14, epsilon = 1e-300);
            }
        }
    }

    #[test]
    fn fused_evaluation_agrees() {
        for h in [0.1, 1.0] {
            let c = CubicSpline::new(h);
            let w = WendlandC2::new(h);
            for i in 0..300 {
                let r = 2.2 * h * i as f64 / 300.0;
                assert_eq!(c.w_and_dw(r), (c.w(r), c.dw_dr(r)));
                let (a, b) = w.w_and_dw(r);
                assert_relative_eq!(a, w.w(r), max_relative = 1e-14);
                assert_relative_eq!(b, w.dw_dr(r), max_relative = 1e-14);
            }
        }
    }
}
