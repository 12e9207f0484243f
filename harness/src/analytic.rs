//! Exact solutions of heat conduction that the thermal cases compare with.
//!
//! **A half-space heated through its surface.** Material fills y < 0 (y = 0 is the surface,
//! adiabatic except for the absorbed flux q(x, t) it receives), with constant k, rho, c_p and
//! alpha = k / (rho c_p), at T0 initially. By the method of images the surface flux is a source
//! of strength 2 q on the line y = 0 of the whole plane, and with the plane's Green's function
//! exp(-r^2 / (4 alpha s)) / (4 pi alpha s):
//!
//! T - T0 = (2 / (rho c_p)) int_0^t ds int dx' q(x', t - s) exp(-((x - x')^2 + y^2) / (4 alpha s)) / (4 pi alpha s).
//!
//! For the Gaussian q = q0 exp(-2 (x' - x_c)^2 / r^2) the x' integral is Gaussian, and
//!
//! T - T0 = (q0 / (rho c_p)) int_0^t ds  r / (sqrt(pi alpha s) sqrt(r^2 + 8 alpha s))
//!          exp(-2 (x - x_c(t - s))^2 / (r^2 + 8 alpha s)) exp(-y^2 / (4 alpha s))
//!
//! over the times t - s at which the beam is on. With s = u^2 the integrand is smooth
//! (ds / sqrt(s) = 2 du), and a composite Gauss-Legendre rule evaluates it to round-off.
//! - Flat beam (r -> infinity): Carslaw & Jaeger's heated half-space,
//!   T - T0 = (2 q / k) sqrt(alpha t / pi) exp(-y^2 / (4 alpha t)) - (q |y| / k) erfc(|y| / (2 sqrt(alpha t))).
//! - A beam moving at speed v along x (x_c(tau) = x_0 + v tau), in its own frame xi = x - x_c(t):
//!   the quasi-steady field is the same integral over s from 0 to infinity, with
//!   x - x_c(t - s) = xi + v s (the integrand decays as exp(-v^2 s / (4 alpha))). It equals the
//!   doubled moving line source of the steady equation,
//!   T - T0 = int q(x') / (pi k) exp(-v (xi - x') / (2 alpha)) K0(v rho' / (2 alpha)) dx',
//!   which `reference-data/moving-source/steady_reference.py` evaluates independently.
//!
//! **A surface held at T_w** (the Dirichlet top): T - T0 = (T_w - T0) erfc(|y| / (2 sqrt(alpha t))).
//!
//! **The one-phase Stefan problem** (Neumann's solution): material at its melting temperature
//! T_m, its surface held at T_w > T_m from t = 0. The melt front is at depth
//! s(t) = 2 lambda sqrt(alpha_l t), lambda the root of lambda exp(lambda^2) erf(lambda) =
//! St / sqrt(pi), St = c_p (T_w - T_m) / L_m, and the liquid's temperature is
//! T = T_w - (T_w - T_m) erf(|y| / (2 sqrt(alpha_l t))) / erf(lambda).

/// The 8-point Gauss-Legendre rule on [-1, 1]: nodes and weights.
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// int_a^b f by the 8-point Gauss-Legendre rule on `panels` equal panels.
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    if !(b > a) {
        return 0.0;
    }
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for k in 0..panels {
        let mid = a + (k as f64 + 0.5) * h;
        for (x, w) in GL8 {
            sum += w * f(mid + 0.5 * h * x);
        }
    }
    0.5 * h * sum
}

/// Panels of the time integrals: enough for round-off on the smooth integrands here (the
/// tests check the flat limit against the closed form to 1e-12).
const PANELS: usize = 400;

/// A half-space of constant properties at T0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSpace {
    /// Conductivity k (W/(m K)).
    pub k: f64,
    /// Density rho (kg/m^3).
    pub rho: f64,
    /// Heat capacity c_p (J/(kg K)).
    pub cp: f64,
    /// Initial temperature T0 (K).
    pub t0: f64,
}

/// A Gaussian beam on the surface: absorbed flux q0 exp(-2 (x - x_c(t))^2 / r^2) while on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianFlux {
    /// Absorbed peak flux q0 (W/m^2).
    pub q0: f64,
    /// 1/e^2 radius r (m).
    pub radius: f64,
    /// Centre at `start` (m).
    pub x0: f64,
    /// Speed along x (m/s).
    pub speed: f64,
    /// On from `start` to `end` (s).
    pub start: f64,
    /// See `start`.
    pub end: f64,
}

impl GaussianFlux {
    fn centre(&self, tau: f64) -> f64 {
        self.x0 + self.speed * (tau - self.start)
    }
}

impl HalfSpace {
    /// Thermal diffusivity alpha (m^2/s).
    pub fn alpha(&self) -> f64 {
        self.k / (self.rho * self.cp)
    }

    /// T at depth |y| below the surface at time t under the uniform absorbed flux q from t = 0
    /// (Carslaw & Jaeger).
    pub fn flat_flux(&self, q: f64, y: f64, t: f64) -> f64 {
        if t <= 0.0 {
            return self.t0;
        }
        let y = y.abs();
        let a = self.alpha();
        let d = (a * t).sqrt();
        self.t0
            + 2.0 * q / self.k * d / std::f64::consts::PI.sqrt() * (-y * y / (4.0 * d * d)).exp()
            - q * y / self.k * libm::erfc(y / (2.0 * d))
    }

    /// T at depth |y| at time t with the surface held at `tw` from t = 0.
    pub fn fixed_surface(&self, tw: f64, y: f64, t: f64) -> f64 {
        if t <= 0.0 {
            return self.t0;
        }
        self.t0 + (tw - self.t0) * libm::erfc(y.abs() / (2.0 * (self.alpha() * t).sqrt()))
    }

    /// The integrand of the Gaussian solution in u = sqrt(s), times du (see the module doc):
    /// 2 (q0 / (rho c_p)) r / sqrt(pi alpha) exp(...) / sqrt(r^2 + 8 alpha u^2).
    fn gaussian_integrand(&self, g: &GaussianFlux, dx_of_s: f64, y: f64, u: f64) -> f64 {
        let a = self.alpha();
        let s = u * u;
        let w2 = g.radius * g.radius + 8.0 * a * s;
        let depth = if s > 0.0 {
            (-y * y / (4.0 * a * s)).exp()
        } else if y == 0.0 {
            1.0
        } else {
            0.0
        };
        2.0 * g.q0 / (self.rho * self.cp) * g.radius / (std::f64::consts::PI * a).sqrt()
            * (-2.0 * dx_of_s * dx_of_s / w2).exp()
            * depth
            / w2.sqrt()
    }

    /// T at (x, y) at time t under the Gaussian beam `g` (on from `g.start` to `g.end`).
    pub fn gaussian(&self, g: &GaussianFlux, x: f64, y: f64, t: f64) -> f64 {
        // The beam is on at t - s for s in [t - end, t - start].
        let s_lo = (t - g.end).max(0.0);
        let s_hi = t - g.start;
        if !(s_hi > s_lo) {
            return self.t0;
        }
        let rise = integrate(
            |u| {
                let s = u * u;
                self.gaussian_integrand(g, x - g.centre(t - s), y, u)
            },
            s_lo.sqrt(),
            s_hi.sqrt(),
            PANELS,
        );
        self.t0 + rise
    }

    /// The quasi-steady T of a beam moving at `g.speed` (> 0), at xi = x - x_c(t) ahead of its
    /// centre and depth |y|: the integral over s from 0 to infinity, cut where the integrand
    /// has fallen below exp(-60).
    pub fn moving_steady(&self, g: &GaussianFlux, xi: f64, y: f64) -> f64 {
        let a = self.alpha();
        let v = g.speed.abs();
        // x - x_c(t - s) = xi + v s; beyond u_max the Gaussian exponent passes 60 (v^2 s / 4 alpha
        // grows past it even where xi + v s starts negative, with margin for |xi| and r).
        let s_max = 240.0 * a / (v * v) + 2.0 * (xi.abs() + 4.0 * g.radius) / v;
        integrate(
            |u| self.gaussian_integrand(g, xi + v * u * u, y, u),
            0.0,
            s_max.sqrt(),
            4 * PANELS,
        ) + self.t0
    }
}

/// The root lambda of lambda exp(lambda^2) erf(lambda) = St / sqrt(pi) (Neumann's one-phase
/// Stefan problem), by bisection to round-off; `st` > 0.
pub fn stefan_lambda(st: f64) -> f64 {
    let f = |l: f64| l * (l * l).exp() * libm::erf(l) - st / std::f64::consts::PI.sqrt();
    let (mut lo, mut hi) = (0.0, 1.0);
    while f(hi) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Neumann's solution: the liquid's temperature at depth |y| at time t (T_m below the front).
pub fn stefan_temperature(tw: f64, tm: f64, alpha_l: f64, lambda: f64, y: f64, t: f64) -> f64 {
    let s = 2.0 * lambda * (alpha_l * t).sqrt();
    if y.abs() >= s {
        return tm;
    }
    tw - (tw - tm) * libm::erf(y.abs() / (2.0 * (alpha_l * t).sqrt())) / libm::erf(lambda)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HS: HalfSpace = HalfSpace {
        k: 20.0,
        rho: 4000.0,
        cp: 700.0,
        t0: 300.0,
    };

    #[test]
    fn a_wide_gaussian_is_the_flat_closed_form() {
        let t = 1e-3;
        let q = 2e8;
        let wide = GaussianFlux {
            q0: q,
            radius: 1e3,
            x0: 0.0,
            speed: 0.0,
            start: 0.0,
            end: 1.0,
        };
        for y in [0.0, -20e-6, -100e-6, -300e-6] {
            let a = HS.flat_flux(q, y, t);
            let b = HS.gaussian(&wide, 0.0, y, t);
            assert!(
                ((a - 300.0) / (b - 300.0) - 1.0).abs() < 1e-9,
                "y = {y}: {a} vs {b}"
            );
        }
        // Surface: (2 q / k) sqrt(alpha t / pi).
        let exact = 300.0 + 2.0 * q / 20.0 * (HS.alpha() * t / std::f64::consts::PI).sqrt();
        assert!((HS.flat_flux(q, 0.0, t) - exact).abs() < 1e-9);
    }

    #[test]
    fn the_quadrature_is_exact_on_polynomials() {
        let v = integrate(|x| 3.0 * x * x - x + 2.0, -1.0, 2.0, 3);
        assert!((v - (8.0 + 1.0 - 1.5 + 6.0)).abs() < 1e-13);
    }

    #[test]
    fn a_long_moving_run_reaches_the_steady_field() {
        let g = GaussianFlux {
            q0: 1e9,
            radius: 30e-6,
            x0: 0.0,
            speed: 0.5,
            start: 0.0,
            end: 1.0,
        };
        let a = HS.alpha();
        // After travelling many diffusion lengths alpha / v the transient is the steady field.
        let t = 4000.0 * a / (g.speed * g.speed);
        let xc = g.speed * t;
        for (xi, y) in [(0.0, 0.0), (-40e-6, -10e-6), (30e-6, 0.0)] {
            let tr = HS.gaussian(&g, xc + xi, y, t) - 300.0;
            let st = HS.moving_steady(&g, xi, y) - 300.0;
            assert!((tr / st - 1.0).abs() < 1e-9, "({xi}, {y}): {tr} vs {st}");
        }
    }

    #[test]
    fn neumann_lambda_solves_its_equation() {
        // Known values: St = 1 gives lambda = 0.6201 (Carslaw & Jaeger's tables).
        let l = stefan_lambda(1.0);
        assert!((l - 0.6201).abs() < 1e-4, "{l}");
        for st in [0.1, 0.5, 2.0] {
            let l = stefan_lambda(st);
            let lhs = l * (l * l).exp() * libm::erf(l);
            assert!((lhs - st / std::f64::consts::PI.sqrt()).abs() < 1e-14);
        }
        // Small St: lambda ~ sqrt(St / 2).
        assert!((stefan_lambda(1e-4) / (0.5e-4f64).sqrt() - 1.0).abs() < 1e-4);
    }

    /// The steady field against `reference-data/moving-source/steady_reference.py` (the K0 form
    /// by scipy's adaptive quadrature): two independent evaluations of the same integral agree.
    #[test]
    fn the_steady_field_is_the_moving_line_source_of_the_reference_script() {
        for pe in ["1", "10"] {
            let path = format!(
                "{}/../reference-data/moving-source/steady_Pe={pe}.csv",
                env!("CARGO_MANIFEST_DIR")
            );
            let mut r = csv::Reader::from_path(&path).unwrap();
            let pe: f64 = pe.parse().unwrap();
            let rb = 50e-6;
            let g = GaussianFlux {
                q0: 0.5 * 2.0 * 3.5 / (std::f64::consts::PI * rb * rb),
                radius: rb,
                x0: 0.0,
                speed: 2.0 * HS.alpha() * pe / rb,
                start: 0.0,
                end: f64::INFINITY,
            };
            let rows: Vec<(f64, f64, f64)> = r
                .records()
                .map(|rec| {
                    let rec = rec.unwrap();
                    (
                        rec[1].parse().unwrap(),
                        rec[2].parse().unwrap(),
                        rec[3].parse().unwrap(),
                    )
                })
                .collect();
            // Within 1e-6 of the peak rise everywhere (the script writes 13 digits of T).
            let peak = rows.iter().map(|r| r.2 - 300.0).fold(0.0, f64::max);
            for &(xi, depth, t) in &rows {
                let ours = HS.moving_steady(&g, xi, depth);
                assert!(
                    (ours - t).abs() < 1e-6 * peak,
                    "Pe = {pe}, xi = {xi}, depth = {depth}: {ours} vs {t}"
                );
            }
            assert_eq!(rows.len(), 262);
        }
    }
}
