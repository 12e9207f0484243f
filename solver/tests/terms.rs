//! Every term of the solver against an analytic field: its size and its sign.
//!
//! Each test sets a field whose exact rate is known (a quadratic velocity, a linear pressure,
//! a parabolic density, a disc, a known temperature), evaluates the rates once through the
//! public API (`Simulation::compute_rates`, or the module's own function), and compares. A
//! flipped sign fails every test here; so does a lost or doubled factor, since each tolerance
//! is far below 50 %.
//!
//! Two kinds of comparison:
//! - against the continuum value (e.g. du/dt = 2 a nu for u = a y^2, the Laplace jump of a
//!   disc), with a tolerance from the discretisation (stated in each test);
//! - against what the SPH sum gives exactly on a lattice interior, derived by a Taylor
//!   expansion: for a field whose expansion ends at the order the sum sees, the lattice value
//!   is a known multiple of a lattice moment of the kernel: the first-moment matrix
//!   A_i = -sum_j V_j F(r) r_ij r_ij^T of Eq. (15) (the identity in the continuum), which
//!   `surface::moments` computes, or the second and fourth moments the tests sum over the
//!   lattice offsets. These hold to round-off, and each moment is compared with its continuum
//!   value with the lattice quadrature error as the tolerance;
//! - pair tests: two particles, whose rates are the paper's pair term written out by hand.
//!
//! Interior means the particle's whole support (2h = 3 dx) lies inside the block.

use std::f64::consts::PI;

use meltsph::fluid::Rates;
use meltsph::geometry::{lattice_block, lattice_disc, ring_disc};
use meltsph::kernel::{CubicSpline, SphKernel, WendlandC2};
use meltsph::physics::{ArtificialViscosity, DensityDiffusion, TensileCorrection, Viscosity, Xsph};
use meltsph::surface::moments::{Moments, moments};
use meltsph::surface::{
    CurvatureScheme, GradientScheme, Marangoni, Recoil, SigmaModel, SurfaceClass, SurfacePhysics,
};
use meltsph::{KernelKind, Kind, Particles, Physics, Simulation, Vec2};

const RHO0: f64 = 1000.0;
const C0: f64 = 10.0;

/// An n x n lattice block of fluid at rest with the origin at its lower left corner, each
/// particle of volume dx^2 at density rho0.
fn block(n: usize, dx: f64) -> Particles {
    let mut p = Particles::new();
    let side = n as f64 * dx;
    for x in lattice_block(Vec2::zeros(), Vec2::new(side, side), dx) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO0, RHO0 * dx * dx);
    }
    p
}

/// Builds the simulation (which re-orders the particles) and evaluates the rates once.
fn evaluate(p: Particles, physics: Physics) -> (Simulation, Vec<Rates>) {
    let mut sim = Simulation::new(p, physics).unwrap();
    let rates = sim.compute_rates().to_vec();
    (sim, rates)
}

/// The particles of `sim` whose support lies inside the block [0, side]^2.
fn interior(sim: &Simulation, side: f64) -> Vec<usize> {
    let p = sim.particles();
    let margin = sim.kernel().support();
    (0..p.len())
        .filter(|&i| {
            let x = p.pos[i];
            x.x > margin && x.x < side - margin && x.y > margin && x.y < side - margin
        })
        .collect()
}

/// The first-moment matrices A_i of Eq. (15) of the simulation's particles (cubic spline).
fn first_moments(sim: &Simulation) -> Vec<Moments> {
    let mut m = Vec::new();
    moments(
        &CubicSpline::new(sim.kernel().h()),
        sim.particles(),
        sim.neighbours(),
        &mut m,
    );
    m
}

fn viscous(dx: f64, mu: f64, kernel: KernelKind) -> Physics {
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.kernel = kernel;
    ph.viscosity = Some(Viscosity::Constant { mu });
    ph
}

/// The lattice fourth moments Q_xxyy and Q_xxxx of the viscous sum,
/// Q_kabc = -sum_j V_j F(r) s_k s_a s_b s_c / (r^2 + eta^2) over the lattice offsets s of a
/// full support (V = dx^2, eta^2 = 0.01 h^2). The continuum values are 1/4 and 3/4
/// (the isotropic -(delta delta + 2 perms) int F r^4 / r^2 / (n_D (n_D + 2)) with
/// int F r^2 dA = -n_D).
fn lattice_fourth_moments<K: SphKernel>(kernel: &K, dx: f64) -> (f64, f64) {
    let eta2 = 0.01 * kernel.h() * kernel.h();
    let (mut xxyy, mut xxxx) = (0.0, 0.0);
    for i in -4..=4 {
        for j in -4..=4 {
            let s = Vec2::new(i as f64, j as f64) * dx;
            let r = s.norm();
            if r == 0.0 || r >= kernel.support() {
                continue;
            }
            let w = -dx * dx * kernel.grad_factor(r) / (r * r + eta2);
            xxyy += w * s.x * s.x * s.y * s.y;
            xxxx += w * s.x.powi(4);
        }
    }
    (xxyy, xxxx)
}

/// The viscous rates of the interior for the velocity field `u(x)`, and the interior indices.
fn viscous_rates(
    n: usize,
    dx: f64,
    mu: f64,
    kernel: KernelKind,
    u: impl Fn(Vec2) -> Vec2,
) -> Vec<Vec2> {
    let mut p = block(n, dx);
    for i in 0..p.len() {
        p.vel[i] = u(p.pos[i]);
    }
    let (sim, rates) = evaluate(p, viscous(dx, mu, kernel));
    interior(&sim, n as f64 * dx)
        .into_iter()
        .map(|i| rates[i].acc)
        .collect()
}

/// Eq. (5), the Laplacian part, on u = (a y^2, 0): div u = 0 and lap u = (2a, 0), so
/// du/dt = 2 a nu in the continuum. Expanding u_j about r_i (the expansion of a quadratic field
/// ends at second order; the odd terms cancel on the lattice interior), the sum of Eq. (5) is
/// exactly (2 (n_D + 2) mu / rho) a Q_xxyy, Q the lattice fourth moment of
/// [`lattice_fourth_moments`]: checked to round-off, at two spacings (a quadratic field has no
/// truncation error, so the result does not depend on dx). The continuum limit of the form is
/// lap u + 2 grad div u; here 4 Q_xxyy = 1 + the lattice quadrature error of the kernel's
/// fourth moment at h = 1.5 dx (-6 % for the cubic spline, -12 % for Wendland C2, the
/// regularisation eta included), which is bounded by 15 %. A lost factor 2 is a 50 % error, a
/// flipped sign 200 %.
#[test]
fn viscosity_of_a_parabolic_shear_flow_is_2_a_nu() {
    let (a, mu) = (40.0, 0.1); // 1/(m s), Pa s
    let nu = mu / RHO0;
    let n = 16;
    for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
        for dx in [1e-3, 0.25e-3] {
            let yc = 0.5 * n as f64 * dx;
            let h = 1.5 * dx;
            let (q_xxyy, _) = match kind {
                KernelKind::CubicSpline => lattice_fourth_moments(&CubicSpline::new(h), dx),
                KernelKind::WendlandC2 => lattice_fourth_moments(&WendlandC2::new(h), dx),
            };
            assert!(
                (4.0 * q_xxyy - 1.0).abs() < 0.15,
                "{kind:?}: 4 Q_xxyy = {}",
                4.0 * q_xxyy
            );
            let exact = Vec2::new(2.0 * 4.0 * nu * a * q_xxyy, 0.0);
            let continuum = 2.0 * a * nu;
            let rates = viscous_rates(n, dx, mu, kind, |x| Vec2::new(a * (x.y - yc).powi(2), 0.0));
            assert_eq!(rates.len(), (n - 6) * (n - 6));
            for acc in rates {
                assert!(
                    (acc - exact).norm() < 1e-9 * exact.norm(),
                    "{kind:?} dx = {dx}: {acc:?} against {exact:?} (continuum {continuum})"
                );
            }
        }
    }
}

/// Eq. (5), the bulk part, on u = (a x^2, 0): lap u = (2a, 0) and grad div u = (2a, 0), so the
/// form's continuum limit lap u + 2 grad div u gives 6 a nu, three times the shear value of the
/// same a (a form without the bulk term would give 2 a nu). On the lattice the sum is exactly
/// (2 (n_D + 2) mu / rho) a Q_xxxx, to round-off, with (4/3) Q_xxxx = 1 + the quadrature
/// error (+1.4 % cubic spline, +2.1 % Wendland C2), bounded by 5 %. A radial compression
/// (linear, no second derivative) has no viscous rate inside, to round-off.
#[test]
fn viscosity_of_a_parabolic_compression_carries_the_bulk_term() {
    let (a, mu) = (40.0, 0.1);
    let nu = mu / RHO0;
    let (n, dx) = (16, 1e-3);
    let xc = 0.5 * n as f64 * dx;
    let h = 1.5 * dx;
    for kind in [KernelKind::CubicSpline, KernelKind::WendlandC2] {
        let (_, q_xxxx) = match kind {
            KernelKind::CubicSpline => lattice_fourth_moments(&CubicSpline::new(h), dx),
            KernelKind::WendlandC2 => lattice_fourth_moments(&WendlandC2::new(h), dx),
        };
        assert!((q_xxxx * 4.0 / 3.0 - 1.0).abs() < 0.05);
        let exact = Vec2::new(2.0 * 4.0 * nu * a * q_xxxx, 0.0);
        for acc in viscous_rates(n, dx, mu, kind, |x| Vec2::new(a * (x.x - xc).powi(2), 0.0)) {
            assert!(
                (acc - exact).norm() < 1e-9 * exact.norm(),
                "{kind:?}: {acc:?} against {exact:?} (continuum {})",
                6.0 * a * nu
            );
        }
        let (b, c) = (5.0, Vec2::new(xc, xc));
        // Against the scale of one pair's term, nu b / dx.
        for acc in viscous_rates(n, dx, mu, kind, |x| -(x - c) * b) {
            assert!(acc.norm() < 1e-9 * nu * b / dx, "{acc:?}");
        }
    }
}

/// Eq. (4): -sum_j (p_i + p_j) / rho_i gradW_ij V_j on a linear pressure p = p_c + G . (x - c).
/// Expanding p_j = p_i + G . (r_j - r_i) on the interior of a lattice (uniform V, so that
/// sum_j V_j gradW_ij = 0 by symmetry), the sum is exactly -A_i G / rho_i, A_i the first-moment
/// matrix of Eq. (15): the form is first-order exact wherever A_i = I. Checked to round-off,
/// and A_i = I to 1 % (the lattice quadrature of the kernel's second moment). The (p_i + p_j)
/// form is not zeroth-order consistent: a uniform pressure p0 gives -2 p0 grad c_i / rho_i,
/// zero inside, outward at a free surface (checked on the top edge, to round-off).
#[test]
fn pressure_gradient_of_a_linear_pressure_field() {
    let (n, dx) = (16, 1e-3);
    let side = n as f64 * dx;
    let c = Vec2::new(0.5 * side, 0.5 * side);
    let grad = Vec2::new(3.0e4, -1.0e4); // Pa/m
    let mut p = block(n, dx);
    for i in 0..p.len() {
        let pr = grad.dot(&(p.pos[i] - c));
        p.rho[i] = RHO0 + pr / (C0 * C0);
        // Uniform volumes dx^2, as the expansion assumes.
        p.mass[i] = p.rho[i] * dx * dx;
    }
    let (sim, rates) = evaluate(p, Physics::new(dx, RHO0, C0));
    let m = first_moments(&sim);
    let sp = sim.particles();
    for i in interior(&sim, side) {
        let exact = -(m[i].a * grad) / sp.rho[i];
        assert!(
            (rates[i].acc - exact).norm() < 1e-9 * exact.norm(),
            "{:?} against {exact:?}",
            rates[i].acc
        );
        let continuum = -grad / sp.rho[i];
        assert!((rates[i].acc - continuum).norm() < 0.01 * continuum.norm());
    }

    // A uniform pressure p0 > 0: nothing inside, -2 p0 grad c / rho (upward) on the top row.
    let p0 = 200.0;
    let mut p = block(n, dx);
    for r in p.rho.iter_mut() {
        *r = RHO0 + p0 / (C0 * C0);
    }
    let (sim, rates) = evaluate(p, Physics::new(dx, RHO0, C0));
    let m = first_moments(&sim);
    let sp = sim.particles();
    for i in interior(&sim, side) {
        assert!(rates[i].acc.norm() < 1e-9 * p0 / (RHO0 * dx));
    }
    let mut top = 0;
    for i in 0..sp.len() {
        let x = sp.pos[i];
        if x.y > side - dx && x.x > 3.0 * dx && x.x < side - 3.0 * dx {
            top += 1;
            let exact = -m[i].grad_c * (2.0 * p0 / sp.rho[i]);
            assert!(exact.y > 0.0);
            assert!((rates[i].acc - exact).norm() < 1e-9 * exact.norm());
        }
    }
    assert_eq!(top, n - 6);
}

/// Eq. (4), continuity: drho_i/dt = rho_i sum_j u_ij . gradW_ij V_j on u = (a x, b y). For a
/// linear field u_ij = -(r_j - r_i) . grad u exactly, so the sum is -rho_i (A_xx a + A_yy b),
/// to round-off, against the continuum -rho div u = -rho (a + b) to the 1 % of A_i - I.
#[test]
fn continuity_of_a_linear_velocity_field_is_minus_rho_div_u() {
    let (n, dx) = (16, 1e-3);
    let side = n as f64 * dx;
    let (a, b) = (3.0, -1.0); // 1/s
    let mut p = block(n, dx);
    for i in 0..p.len() {
        p.vel[i] = Vec2::new(a * p.pos[i].x, b * p.pos[i].y);
    }
    let (sim, rates) = evaluate(p, Physics::new(dx, RHO0, C0));
    let m = first_moments(&sim);
    for i in interior(&sim, side) {
        let exact = -RHO0 * (m[i].a[(0, 0)] * a + m[i].a[(1, 1)] * b);
        assert!((rates[i].drho - exact).abs() < 1e-9 * exact.abs());
        let continuum = -RHO0 * (a + b);
        assert!(
            (rates[i].drho / continuum - 1.0).abs() < 0.01,
            "{} against {continuum}",
            rates[i].drho
        );
        // A velocity field gives no acceleration without pressure or viscosity.
        assert_eq!(rates[i].acc, Vec2::zeros());
    }
}

/// Eq. (6), delta-SPH: delta c0 h sum_j 2 (rho_i - rho_j) F(r) V_j on a parabolic density
/// rho = rho_c + e (x - x_c)^2 (uniform volumes). The Taylor expansion of rho_j ends at second
/// order: the odd term cancels on the interior and the sum is exactly delta c0 h 2 e A_xx,
/// to round-off; the continuum value is delta c0 h lap rho = delta c0 h 2 e (the diffusion of
/// Molteni & Colagrossi), to the 1 % of A_xx - 1. The rate is positive where the density is
/// at a minimum: the term diffuses.
#[test]
fn delta_sph_diffuses_a_parabolic_density_at_delta_c0_h_lap_rho() {
    let (n, dx) = (16, 1e-3);
    let side = n as f64 * dx;
    let xc = 0.5 * side;
    let e = 1.0e5; // kg/m^5: 0.6 % over the block
    let delta = 0.1;
    let mut p = block(n, dx);
    for i in 0..p.len() {
        p.rho[i] = RHO0 + e * (p.pos[i].x - xc) * (p.pos[i].x - xc);
        p.mass[i] = p.rho[i] * dx * dx;
    }
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(delta));
    let h = ph.h();
    let (sim, rates) = evaluate(p, ph);
    let m = first_moments(&sim);
    for i in interior(&sim, side) {
        let exact = delta * C0 * h * 2.0 * e * m[i].a[(0, 0)];
        assert!(
            (rates[i].drho - exact).abs() < 1e-9 * exact,
            "{} against {exact}",
            rates[i].drho
        );
        let continuum = delta * C0 * h * 2.0 * e;
        assert!((rates[i].drho / continuum - 1.0).abs() < 0.01);
    }
}

/// The hydrostatic form (Fourtakas et al. 2019) diffuses rho - rho_H: a column at the
/// hydrostatic density rho0 + rho0 g (H - y) / c0^2 has no diffusion anywhere, its free top
/// included (to round-off against one pair's term), where Eq. (6) as printed raises the
/// density of the top layer, whose support holds only the denser fluid below it (the spurious
/// lift the form's doc describes).
#[test]
fn hydrostatic_delta_sph_leaves_a_hydrostatic_column_alone() {
    let (n, dx) = (16, 1e-3);
    let side = n as f64 * dx;
    let g = 9.81;
    let column = || {
        let mut p = block(n, dx);
        for i in 0..p.len() {
            p.rho[i] = RHO0 + RHO0 * g * (side - p.pos[i].y) / (C0 * C0);
        }
        p
    };
    let physics = |hydrostatic: bool| {
        let mut ph = Physics::new(dx, RHO0, C0);
        ph.gravity = Vec2::new(0.0, -g);
        ph.density_diffusion = Some(if hydrostatic {
            DensityDiffusion::hydrostatic(0.1)
        } else {
            DensityDiffusion::molteni_colagrossi(0.1)
        });
        ph
    };
    // One pair's term: delta c0 h 2 |rho_i - rho_j| |F| V with |rho_i - rho_j| ~ rho0 g dx / c0^2.
    let h = 1.5 * dx;
    let scale = 0.1 * C0 * h * RHO0 * g * dx / (C0 * C0) / (h * h);
    let (sim, rates) = evaluate(column(), physics(true));
    for r in &rates {
        assert!(r.drho.abs() < 1e-9 * scale, "{}", r.drho);
    }
    let (sim2, rates2) = evaluate(column(), physics(false));
    let top = |s: &Simulation| {
        (0..s.particles().len())
            .filter(|&i| {
                let x = s.particles().pos[i];
                x.y > side - dx && x.x > 3.0 * dx && x.x < side - 3.0 * dx
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(top(&sim).len(), n - 6);
    for i in top(&sim2) {
        assert!(rates2[i].drho > 0.1 * scale, "{}", rates2[i].drho);
    }
}

/// Gravity enters du/dt as itself: a uniform block at rest falls at g inside.
#[test]
fn gravity_accelerates_a_uniform_fluid_at_g() {
    let (n, dx) = (12, 1e-3);
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.gravity = Vec2::new(1.5, -9.81);
    ph.viscosity = Some(Viscosity::Constant { mu: 0.1 });
    ph.density_diffusion = Some(DensityDiffusion::molteni_colagrossi(0.1));
    let (sim, rates) = evaluate(block(n, dx), ph);
    for i in interior(&sim, n as f64 * dx) {
        assert!((rates[i].acc - Vec2::new(1.5, -9.81)).norm() < 1e-12);
        assert_eq!(rates[i].drho, 0.0);
    }
}

/// A fluid slab of height H (16 x 8 dx) on a floor of three wall layers.
fn slab_on_a_floor(dx: f64) -> (Particles, f64) {
    let (nx, ny) = (16, 8);
    let (w, h) = (nx as f64 * dx, ny as f64 * dx);
    let mut p = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(w, h), dx) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO0, RHO0 * dx * dx);
    }
    for x in lattice_block(Vec2::new(0.0, -3.0 * dx), Vec2::new(w, 0.0), dx) {
        p.push(Kind::Wall, x, Vec2::zeros(), RHO0, RHO0 * dx * dx);
    }
    (p, h)
}

/// The walls under the middle of the slab (their support sees no free side edge).
fn middle_walls(sim: &Simulation, dx: f64) -> Vec<usize> {
    let p = sim.particles();
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Wall && p.pos[i].x > 4.0 * dx && p.pos[i].x < 12.0 * dx)
        // The third layer is a support (3 dx) below the first fluid row: no fluid neighbour.
        .filter(|&i| p.pos[i].y > -2.0 * dx)
        .collect()
}

/// Adami et al. (2012), Eq. (27): under a hydrostatic slab p = rho0 g (H - y) the wall takes the
/// hydrostatic pressure continued to its own depth, rho0 g (H - y_w). The Shepard mean of a
/// linear p is p at the weighted mean height y_m, and the head term adds
/// g sum rho_f (y_f - y_w) W / sum W = rho g (y_m - y_w): exact, but for the density of the
/// fluid above rho0, rho_f - rho0 <= rho0 g H / c0^2, times the lever y_f - y_w < 2h. Its
/// density follows the equation of state, rho_w = rho0 + p_w / c0^2.
#[test]
fn walls_take_the_hydrostatic_pressure_at_their_depth() {
    let dx = 1e-3;
    let g = 9.81;
    let (mut p, height) = slab_on_a_floor(dx);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            p.rho[i] = RHO0 + RHO0 * g * (height - p.pos[i].y) / (C0 * C0);
        }
    }
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.gravity = Vec2::new(0.0, -g);
    let (sim, _) = evaluate(p, ph);
    let sp = sim.particles();
    let walls = middle_walls(&sim, dx);
    assert_eq!(
        walls.len(),
        2 * 8,
        "two layers of the floor within the support"
    );
    let bound = RHO0 * g * (g * height / (C0 * C0)) * 2.0 * sim.kernel().h();
    for &w in &walls {
        let exact = RHO0 * g * (height - sp.pos[w].y);
        assert!(
            (sp.pressure[w] - exact).abs() < bound,
            "wall at {:?}: {} Pa against {exact} Pa",
            sp.pos[w],
            sp.pressure[w]
        );
        assert!((sp.rho[w] - (RHO0 + sp.pressure[w] / (C0 * C0))).abs() < 1e-12 * RHO0);
    }
    // The bound is tight enough to mean something: 0.2 % of the shallowest wall's pressure.
    assert!(bound < 2e-3 * RHO0 * g * height);
    // The third layer has no fluid within its support: p = 0, rho = rho0.
    let deepest: Vec<usize> = (0..sp.len())
        .filter(|&i| sp.kind[i] == Kind::Wall && sp.pos[i].y < -2.0 * dx)
        .collect();
    assert_eq!(deepest.len(), 16);
    for w in deepest {
        assert_eq!((sp.pressure[w], sp.rho[w]), (0.0, RHO0));
    }
}

/// Adami's no-slip ghost velocity 2 u_w - (Shepard mean of the fluid velocity): -U under a fluid
/// sliding at U over a wall at rest, 2 U under fluid at rest over a wall moving at U (exact for
/// a uniform field). The viscous term then drags the first fluid layer towards the wall's
/// velocity; continuity uses the wall's own velocity, so fluid moving towards a wall at rest
/// is compressed at rho_i U . sum_w V_w gradW_iw (not twice that, as the ghost would give).
#[test]
fn walls_are_no_slip_for_viscosity_and_impermeable_for_continuity() {
    let dx = 1e-3;
    let u = 0.2;
    let run = |fluid_vel: Vec2, wall_vel: Vec2| {
        let (mut p, _) = slab_on_a_floor(dx);
        for i in 0..p.len() {
            p.vel[i] = if p.kind[i] == Kind::Fluid {
                fluid_vel
            } else {
                wall_vel
            };
        }
        evaluate(p, viscous(dx, 0.1, KernelKind::CubicSpline))
    };
    let kernel = CubicSpline::new(1.5 * dx);
    let first_layer = |sim: &Simulation| {
        let p = sim.particles();
        (0..p.len())
            .filter(|&i| {
                p.kind[i] == Kind::Fluid
                    && p.pos[i].y < dx
                    && p.pos[i].x > 4.0 * dx
                    && p.pos[i].x < 12.0 * dx
            })
            .collect::<Vec<_>>()
    };
    // Ghost velocities from the state the simulation extrapolated.
    let ghosts = |sim: &Simulation| {
        let mut out = Vec::new();
        let walls: Vec<u32> = (0..sim.particles().len() as u32)
            .filter(|&i| sim.particles().kind[i as usize] == Kind::Wall)
            .collect();
        meltsph::boundary::extrapolate(
            &kernel,
            sim.particles(),
            sim.neighbours(),
            &walls,
            Vec2::zeros(),
            RHO0,
            C0,
            &mut out,
        );
        (walls, out)
    };

    // Fluid sliding at U over a wall at rest.
    let (sim, rates) = run(Vec2::new(u, 0.0), Vec2::zeros());
    let (walls, state) = ghosts(&sim);
    for (k, &w) in walls.iter().enumerate() {
        if middle_walls(&sim, dx).contains(&(w as usize)) {
            assert!((state[k].ghost_vel - Vec2::new(-u, 0.0)).norm() < 1e-12);
        }
    }
    for (k, &w) in walls.iter().enumerate() {
        if sim.particles().pos[w as usize].y < -2.0 * dx {
            // No fluid within the support: the wall's own velocity.
            assert_eq!(state[k].ghost_vel, Vec2::zeros());
        }
    }
    let layer = first_layer(&sim);
    assert_eq!(layer.len(), 8);
    for &i in &layer {
        assert!(rates[i].acc.x < 0.0, "the wall drags: {:?}", rates[i].acc);
        assert!(rates[i].acc.y.abs() < 1e-9 * rates[i].acc.x.abs());
    }

    // Fluid at rest over a wall moving at U: ghost 2U, the fluid is dragged along.
    let (sim, rates) = run(Vec2::zeros(), Vec2::new(u, 0.0));
    let (walls, state) = ghosts(&sim);
    for (k, &w) in walls.iter().enumerate() {
        if middle_walls(&sim, dx).contains(&(w as usize)) {
            assert!((state[k].ghost_vel - Vec2::new(2.0 * u, 0.0)).norm() < 1e-12);
        }
    }
    for i in first_layer(&sim) {
        assert!(rates[i].acc.x > 0.0, "{:?}", rates[i].acc);
    }

    // Fluid moving down onto a wall at rest: continuity sees the wall's own velocity.
    let v = Vec2::new(0.0, -u);
    let (sim, rates) = run(v, Vec2::zeros());
    let p = sim.particles();
    for i in first_layer(&sim) {
        let mut wall_grad = Vec2::zeros();
        for &j in sim.neighbours().of(i) {
            let j = j as usize;
            if p.kind[j] == Kind::Wall {
                let rij = p.pos[i] - p.pos[j];
                wall_grad += kernel.grad(rij, rij.norm()) * (p.mass[j] / p.rho[j]);
            }
        }
        let exact = p.rho[i] * v.dot(&wall_grad);
        assert!(exact > 0.0, "approaching a wall compresses");
        assert!(
            (rates[i].drho - exact).abs() < 1e-9 * exact,
            "{} against {exact}",
            rates[i].drho
        );
    }
}

/// Two fluid particles a distance r apart on the x axis, i at the origin with velocity `vi`,
/// j with velocity `vj`; densities `rho_i`, `rho_j`, masses rho0 dx^2. Returns (rates of the
/// particle at the origin, its density, j's volume and mass, the kernel).
fn pair(
    physics: Physics,
    r: f64,
    (vi, vj): (Vec2, Vec2),
    (rho_i, rho_j): (f64, f64),
) -> (Rates, CubicSpline) {
    let dx = physics.dx;
    let mut p = Particles::new();
    p.push(Kind::Fluid, Vec2::zeros(), vi, rho_i, RHO0 * dx * dx);
    p.push(Kind::Fluid, Vec2::new(r, 0.0), vj, rho_j, RHO0 * dx * dx);
    let h = physics.h();
    let (sim, rates) = evaluate(p, physics);
    let i = (0..2).find(|&i| sim.particles().id[i] == 0).unwrap();
    (rates[i], CubicSpline::new(h))
}

/// Monaghan's (2000) tensile correction on a pair: the artificial pressure adds
/// -m_j R_ij f^n gradW_ij to the pressure term -(p_i + p_j) V_j gradW_ij / rho_i, with
/// R_ij = eps (|p_i| / rho_i^2 + |p_j| / rho_j^2) for negative pressures, 0.01 (p_i/rho_i^2 +
/// p_j/rho_j^2) when both are positive, and f = W(r) / W(dx). For equal negative pressures at
/// r = dx the correction is exactly -eps times the (attractive) pressure force: a repulsion;
/// at r = dx/2 it is -eps f^4 times it, f^4 = (W(dx/2)/W(dx))^4. Both to round-off.
#[test]
fn tensile_correction_repels_a_stretched_pair_at_eps_f_to_the_n() {
    let dx = 1e-3;
    let tensile = |on: bool| {
        let mut ph = Physics::new(dx, RHO0, C0);
        ph.tensile_correction = on.then(TensileCorrection::default);
        ph
    };
    let stretched = RHO0 - 2.0; // p = -200 Pa
    for r in [dx, 0.5 * dx, 1.7 * dx] {
        let rho = (stretched, stretched);
        let v = (Vec2::zeros(), Vec2::zeros());
        let (off, k) = pair(tensile(false), r, v, rho);
        let (on, _) = pair(tensile(true), r, v, rho);
        // The pressure force alone pulls i towards j (+x) when the pressure is negative.
        assert!(off.acc.x > 0.0);
        let f = k.w(r) / k.w(dx);
        let correction = on.acc - off.acc;
        let expected = -off.acc * (0.2 * f.powi(4));
        assert!(
            (correction - expected).norm() < 1e-9 * expected.norm(),
            "r = {r}: {correction:?} against {expected:?}"
        );
    }
    // Both positive: 0.01 (p_i / rho_i^2 + p_j / rho_j^2), i.e. 0.01 f^n times the pressure
    // force, here repulsive already.
    let rho = (RHO0 + 2.0, RHO0 + 1.0);
    let v = (Vec2::zeros(), Vec2::zeros());
    let r = 0.8 * dx;
    let (off, k) = pair(tensile(false), r, v, rho);
    let (on, _) = pair(tensile(true), r, v, rho);
    let f4 = (k.w(r) / k.w(dx)).powi(4);
    let (pi, pj) = (200.0, 100.0);
    let m = RHO0 * dx * dx;
    // -(p_i + p_j) V_j F r_ij / rho_i against -m 0.01 (p_i/rho_i^2 + p_j/rho_j^2) f^4 F r_ij.
    let ratio = m * 0.01 * (pi / (rho.0 * rho.0) + pj / (rho.1 * rho.1)) * f4
        / ((pi + pj) * (m / rho.1) / rho.0);
    assert!(off.acc.x < 0.0, "positive pressure repels");
    assert!(((on.acc.x - off.acc.x) / (off.acc.x * ratio) - 1.0).abs() < 1e-9);
    // Mixed signs: only the negative one counts, eps |p_j| / rho_j^2.
    let rho = (RHO0 + 2.0, RHO0 - 1.0);
    let (off, _) = pair(tensile(false), r, v, rho);
    let (on, _) = pair(tensile(true), r, v, rho);
    let (pi, pj) = (200.0, -100.0);
    let grad_x = -k.dw_dr(r); // gradW_ij . e_x with r_ij = -r e_x
    let pressure = -(pi + pj) * (m / rho.1) * grad_x / rho.0;
    let correction = -m * 0.2 * (-pj / (rho.1 * rho.1)) * f4 * grad_x;
    assert!((off.acc.x - pressure).abs() < 1e-9 * pressure.abs());
    assert!((on.acc.x - off.acc.x - correction).abs() < 1e-9 * correction.abs());
    // One pressure exactly zero (rho = rho0), the other positive: not both positive and
    // neither negative, so R_ij = 0 and the correction adds nothing (bitwise), whichever of
    // the two is the zero one.
    for rho in [(RHO0, RHO0 + 1.0), (RHO0 + 1.0, RHO0)] {
        let (off, _) = pair(tensile(false), r, v, rho);
        let (on, _) = pair(tensile(true), r, v, rho);
        assert!(off.acc.x != 0.0);
        assert_eq!(on.acc, off.acc, "densities {rho:?}");
    }
}

/// XSPH (Monaghan 1989) on a pair: eps m_j / rho_bar (u_j - u_i) W_ij with
/// rho_bar = (rho_i + rho_j) / 2: particle i is carried towards its neighbour's velocity.
/// To round-off.
#[test]
fn xsph_carries_a_particle_towards_its_neighbours_velocity() {
    let dx = 1e-3;
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.xsph = Some(Xsph { eps: 0.5 });
    let (ui, uj) = (Vec2::new(0.1, 0.0), Vec2::new(-0.2, 0.3));
    let rho = (RHO0 + 1.0, RHO0 - 3.0);
    let r = 1.2 * dx;
    let (rates, k) = pair(ph, r, (ui, uj), rho);
    let m = RHO0 * dx * dx;
    let expected = (uj - ui) * (0.5 * m / (0.5 * (rho.0 + rho.1)) * k.w(r));
    assert!((rates.xsph - expected).norm() < 1e-12 * expected.norm());
}

/// XSPH on a quadratic field u = (a (x - c)^2, 0): the smoothing sum_j V_j (u_j - u_i) W_ij is,
/// the odd term cancelled on the lattice interior, exactly a sum_j V_j W_ij (x_j - x_i)^2 (the
/// lattice second moment of the kernel, summed here over the offsets), to round-off. That moment
/// approximates the continuum int W x^2 dA = (1/2) int W r^2 dA (integrated here by quadrature
/// from the kernel) to the lattice quadrature error at h = 1.5 dx (+0.8 % for the cubic
/// spline), bounded by 2 %. A uniform field (fluid moving as a whole) is left alone exactly.
#[test]
fn xsph_smooths_a_quadratic_velocity_by_the_kernels_second_moment() {
    let (n, dx) = (16, 1e-3);
    let side = n as f64 * dx;
    let xc = 0.5 * side;
    let (a, eps) = (40.0, 0.5);
    let mut p = block(n, dx);
    for i in 0..p.len() {
        p.vel[i] = Vec2::new(a * (p.pos[i].x - xc).powi(2), 0.0);
    }
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.xsph = Some(Xsph { eps });
    let k = CubicSpline::new(ph.h());
    let mut lattice = 0.0;
    for i in -3..=3 {
        for j in -3..=3 {
            let s = Vec2::new(i as f64, j as f64) * dx;
            lattice += dx * dx * k.w(s.norm()) * s.x * s.x;
        }
    }
    // 2 pi int_0^{2h} W(r) r^3 dr by the midpoint rule (10^4 points: 1e-8 relative).
    let steps = 10_000;
    let dr = k.support() / steps as f64;
    let m2: f64 = (0..steps)
        .map(|s| {
            let r = (s as f64 + 0.5) * dr;
            2.0 * PI * k.w(r) * r * r * r * dr
        })
        .sum();
    assert!((lattice / (0.5 * m2) - 1.0).abs() < 0.02);
    let exact = eps * a * lattice;
    let (sim, rates) = evaluate(p, ph.clone());
    for i in interior(&sim, side) {
        assert!(
            (rates[i].xsph.x / exact - 1.0).abs() < 1e-9,
            "{} against {exact}",
            rates[i].xsph.x
        );
        assert!(rates[i].xsph.y.abs() < 1e-9 * exact);
    }
    let mut p = block(n, dx);
    for v in p.vel.iter_mut() {
        *v = Vec2::new(0.3, -0.1);
    }
    let (_, rates) = evaluate(p, ph);
    assert!(rates.iter().all(|r| r.xsph == Vec2::zeros()));
}

/// Monaghan's (1992) artificial viscosity on a pair: approaching particles feel
/// -m_j Pi_ij gradW_ij with Pi_ij = -alpha c0 h u_ij . r_ij / (rho_bar (r^2 + eta^2)),
/// eta^2 = 0.01 h^2, which decelerates them; receding particles feel nothing. To round-off.
#[test]
fn artificial_viscosity_brakes_approaching_pairs_only() {
    let dx = 1e-3;
    let alpha = 0.05;
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.artificial_viscosity = Some(ArtificialViscosity { alpha });
    let h = ph.h();
    let r = 1.1 * dx;
    let rho = (RHO0, RHO0);
    let closing = (Vec2::new(0.5, 0.1), Vec2::new(-0.5, 0.0));
    let (rates, k) = pair(ph.clone(), r, closing, rho);
    let rij = Vec2::new(-r, 0.0);
    let uij = closing.0 - closing.1;
    let pi = -alpha * C0 * h * uij.dot(&rij) / (RHO0 * (r * r + 0.01 * h * h));
    let expected = -k.grad(rij, r) * (RHO0 * dx * dx * pi);
    assert!(rates.acc.x < 0.0, "i moves at +x towards j and is braked");
    assert!((rates.acc - expected).norm() < 1e-12 * expected.norm());
    let (rates, _) = pair(ph, r, (-closing.0, -closing.1), rho);
    assert_eq!(rates.acc, Vec2::zeros());
}

/// The viscous pair term with its regularisation: (1/rho_i) 2 (n_D + 2) mu V_j
/// (u_ij . r_ij) / (r^2 + eta^2) gradW_ij, eta^2 = 0.01 h^2, to round-off. Two particles
/// closing at 2U along x decelerate each other.
#[test]
fn viscous_pair_term_has_the_factor_2_n_plus_2_and_eta() {
    let dx = 1e-3;
    let mu = 0.1;
    let ph = viscous(dx, mu, KernelKind::CubicSpline);
    let h = ph.h();
    for r in [0.1 * dx, dx, 2.5 * dx] {
        let v = (Vec2::new(0.3, 0.2), Vec2::new(-0.3, 0.0));
        let (rates, k) = pair(ph.clone(), r, v, (RHO0, RHO0));
        let rij = Vec2::new(-r, 0.0);
        let uij = v.0 - v.1;
        let expected = k.grad(rij, r)
            * (2.0 * 4.0 * mu * dx * dx * uij.dot(&rij) / (r * r + 0.01 * h * h) / RHO0);
        assert!(rates.acc.x < 0.0);
        assert!(
            (rates.acc - expected).norm() < 1e-12 * expected.norm(),
            "r = {r}: {:?} against {expected:?}",
            rates.acc
        );
    }
}

/// A disc of radius `radius` centred at `c` (`ring` for concentric rings, else the lattice),
/// at rest at rho0 (no pressure), with surface physics `surface` and the temperature `t`.
fn disc(
    dx: f64,
    radius: f64,
    ring: bool,
    surface: SurfacePhysics,
    t: Option<f64>,
) -> (Simulation, Vec<Rates>, Vec2) {
    let c = Vec2::new(radius + 4.0 * dx, radius + 4.0 * dx);
    let points = if ring {
        ring_disc(c, radius, dx)
    } else {
        lattice_disc(c, radius, dx)
    };
    let mut p = Particles::new();
    for x in points {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO0, RHO0 * dx * dx);
    }
    if let Some(t) = t {
        p.enable_temperature(t);
    }
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.surface = Some(surface);
    let (sim, rates) = evaluate(p, ph);
    (sim, rates, c)
}

/// The tension forces F_i V_i = (F_i / rho_i) m_i of a disc's particles, with their positions
/// from the centre.
fn disc_forces(sim: &Simulation, rates: &[Rates], c: Vec2) -> Vec<(Vec2, Vec2)> {
    let p = sim.particles();
    (0..p.len())
        .map(|i| (p.pos[i] - c, rates[i].acc * p.mass[i]))
        .filter(|(_, f)| *f != Vec2::zeros())
        .collect()
}

/// Eq. (26) on a disc, against the Laplace jump. Per unit depth the force per unit length of
/// boundary is sigma kappa n; integrated against the position from the centre (the virial),
/// -sum_i F_i . (r_i - c) V_i = oint sigma kappa R dl = 2 pi R sigma = n_D A sigma / R: the
/// Laplace jump sigma / R times n_D times the area A = pi R^2 (what -int grad p . r dA gives
/// for a pressure sigma / R inside). The particles' area is that of the disc of radius
/// R_b = R + dx/2 (ring discs: the outer centres at R, each particle carrying dx^2), so the
/// reference is n_D pi R_b sigma, uncertain by the half spacing between the centres and the
/// boundary: the tolerance is dx / (2 R) (5 %, 2.5 %, 1.25 % at R = 10, 20, 40 dx).
/// `geometric-fit` with its band delta is the scheme whose curvature is unbiased on a ring; it
/// pulls every particle inward. The paper's schemes (biased, up to +17 % for `geometric`, and
/// noisy per particle: see `circle-curvature`) pull inward in total (positive virial and
/// inward normal force), and on a lattice disc the forces add up to zero (mirror symmetry), to
/// round-off, for every scheme but `geometric` (see the comment in the loop).
#[test]
fn tension_pulls_a_disc_inward_against_the_laplace_jump() {
    let sigma = 0.07;
    let dx = 1e-4;
    let fit = SurfacePhysics::tension(sigma, CurvatureScheme::GeometricFit);
    for n in [10.0, 20.0, 40.0] {
        let radius = n * dx;
        let (sim, rates, c) = disc(dx, radius, true, fit.clone(), None);
        let forces = disc_forces(&sim, &rates, c);
        assert!(forces.len() > 100);
        let mut virial = 0.0;
        for (r, f) in forces {
            assert!(f.dot(&r) < 0.0, "R = {n} dx: outward at {r:?}: {f:?}");
            virial -= f.dot(&r);
        }
        let rb = radius + 0.5 * dx;
        let laplace = 2.0 * PI * rb * rb * sigma / rb;
        assert!(
            (virial / laplace - 1.0).abs() < dx / (2.0 * radius),
            "R = {n} dx: virial {virial} N against n_D A sigma / R = {laplace} N"
        );
    }
    for scheme in CurvatureScheme::ALL {
        let surface = SurfacePhysics::tension(sigma, scheme);
        let (sim, rates, c) = disc(dx, 20.0 * dx, true, surface.clone(), None);
        let forces = disc_forces(&sim, &rates, c);
        let virial: f64 = forces.iter().map(|(r, f)| -f.dot(r)).sum();
        let inward: f64 = forces.iter().map(|(r, f)| -f.dot(&r.normalize())).sum();
        assert!(virial > 0.0 && inward > 0.0, "{}", scheme.name());
        if scheme == CurvatureScheme::Geometric {
            // Eq. (22) puts a surface neighbour on the normal line (n_i^T . (r_j - r_i) = 0,
            // which the diagonals of a lattice disc have) on side F2: the split is not mirror
            // symmetric, and the net force is 2.2e-4 of the total here (reported, issue 17).
            continue;
        }
        let (sim, rates, c) = disc(dx, 20.0 * dx, false, surface, None);
        let forces = disc_forces(&sim, &rates, c);
        let net: Vec2 = forces.iter().map(|(_, f)| *f).sum();
        let total: f64 = forces.iter().map(|(_, f)| f.norm()).sum();
        assert!(net.norm() < 1e-9 * total, "{}: net {net:?}", scheme.name());
    }
}

/// A slab 40 x 16 dx with its free surface at y = 0, temperature `t(x)`, and surface physics.
fn hot_slab(dx: f64, surface: SurfacePhysics, t: impl Fn(Vec2) -> f64) -> (Simulation, Vec<Rates>) {
    let mut p = Particles::new();
    for x in lattice_block(Vec2::new(0.0, -16.0 * dx), Vec2::new(40.0 * dx, 0.0), dx) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO0, RHO0 * dx * dx);
    }
    p.enable_temperature(0.0);
    let temperature: Vec<f64> = p.pos.iter().map(|x| t(*x)).collect();
    p.temperature = Some(temperature);
    let mut ph = Physics::new(dx, RHO0, C0);
    ph.surface = Some(surface);
    evaluate(p, ph)
}

/// Eq. (27) through the whole step's rates: a flat surface with T = T0 + G_t x + G_n y (a
/// tangential and a normal part). kgc is exact for a linear T on a lattice, so the top row
/// gets exactly dsigma/dT G_t delta_f / rho along the surface: towards the cold side for a
/// metal (dsigma/dT < 0), with the normal part G_n projected out. To round-off.
#[test]
fn marangoni_pulls_the_surface_from_hot_to_cold_at_dsigma_dt_grad_t_delta() {
    let dx = 1e-5;
    let (gt, gn) = (2.0e6, -5.0e6); // K/m
    let dsigma_dt = -0.3e-3;
    let surface = SurfacePhysics {
        sigma: SigmaModel {
            sigma: 1.5,
            dsigma_dt,
            t_ref: 1900.0,
        },
        tension: None,
        marangoni: Some(Marangoni::new(GradientScheme::Kgc)),
        recoil: None,
        ..SurfacePhysics::tension(1.5, CurvatureScheme::Plain)
    };
    let (sim, rates) = hot_slab(dx, surface, |x| 2000.0 + gt * x.x + gn * x.y);
    let p = sim.particles();
    let state = sim.surface().unwrap();
    let mut top = 0;
    for i in 0..p.len() {
        let x = p.pos[i];
        if x.y > -dx && x.x > 4.0 * dx && x.x < 36.0 * dx {
            top += 1;
            let exact = dsigma_dt * gt * state.moments[i].delta() / RHO0;
            assert!(rates[i].acc.x < 0.0, "hot (+x) to cold: {:?}", rates[i].acc);
            assert!((rates[i].acc.x / exact - 1.0).abs() < 1e-9);
            assert!(rates[i].acc.y.abs() < 1e-9 * exact.abs());
        }
    }
    assert_eq!(top, 32);
}

/// The band extension of the Marangoni gradient (`GradientOptions::band`) applies to the
/// schemes evaluated on the surface set only. On a slab with T = T0 + a (x - x0)^2 (a gradient
/// that changes along the surface), the paper's Eq. (33) interpolation with the band gives the
/// transitional particles its surface values (the Shepard mean of their surface neighbours')
/// and without it leaves them at zero, every other particle unchanged; kgc, evaluated at every
/// particle, gets the same gradient bit for bit with the band on and off.
#[test]
fn the_band_extension_applies_to_the_surface_set_schemes_only() {
    let dx = 1e-5;
    let (a, x0) = (1.0e10, 20.0 * dx); // K/m^2, m: grad T = 2 a (x - x0), 4e5 K/m at 2 dx
    let gradients = |scheme: GradientScheme, band: bool| {
        let mut marangoni = Marangoni::new(scheme);
        marangoni.options.band = band;
        let surface = SurfacePhysics {
            tension: None,
            marangoni: Some(marangoni),
            recoil: None,
            ..SurfacePhysics::tension(1.5, CurvatureScheme::Plain)
        };
        let (sim, _) = hot_slab(dx, surface, |x| 2000.0 + a * (x.x - x0).powi(2));
        let state = sim.surface().unwrap();
        (state.grad_t.clone(), state.class.clone())
    };
    let (kgc_band, _) = gradients(GradientScheme::Kgc, true);
    let (kgc_alone, _) = gradients(GradientScheme::Kgc, false);
    assert!(kgc_band == kgc_alone, "the band changed kgc's gradient");
    let (band, class) = gradients(GradientScheme::Interpolation, true);
    let (alone, _) = gradients(GradientScheme::Interpolation, false);
    let mut extended = 0;
    for i in 0..class.len() {
        if class[i] == SurfaceClass::Transitional {
            assert_eq!(alone[i], Vec2::zeros(), "particle {i} without the band");
            if band[i].x.abs() > 1e4 {
                extended += 1;
            }
        } else {
            assert_eq!(band[i], alone[i], "particle {i} ({:?})", class[i]);
        }
    }
    assert!(extended > 20, "{extended} transitional particles extended");
}

/// Eqs. (35)-(38) through the whole step's rates: a disc at a uniform 3800 K (above Ti6Al4V's
/// boiling point) is pushed inward, into the material, at P_r delta_f / rho with
/// P_r = (1 + 0.17) / 2 P_atm exp(L_v M (T - T_b) / (R T T_b)) evaluated here from Eq. (37);
/// the direction is the Eq. (8) normal (tension off), radial to the lattice's angular
/// resolution. To round-off in magnitude.
#[test]
fn recoil_pushes_a_hot_disc_into_the_material_at_p_r_delta() {
    let dx = 1e-5;
    let radius = 15.0 * dx;
    let (lv, molar, tb, t): (f64, f64, f64, f64) = (9.83e6, 0.0479, 3533.0, 3800.0);
    let p_r = 0.5 * 1.17 * 101_325.0 * (lv * molar * (t - tb) / (8.314_462_618 * t * tb)).exp();
    let surface = SurfacePhysics {
        tension: None,
        recoil: Some(Recoil::new(lv, molar, tb)),
        ..SurfacePhysics::tension(1.5, CurvatureScheme::Plain)
    };
    let (sim, rates, c) = disc(dx, radius, false, surface, Some(t));
    let p = sim.particles();
    let state = sim.surface().unwrap();
    let mut pushed = 0;
    for i in 0..p.len() {
        let out = p.pos[i] - c;
        if out.norm() < radius - 3.0 * dx {
            // Full support: no colour gradient, no delta.
            assert!(rates[i].acc.norm() < 1e-9 * p_r / (RHO0 * dx));
            continue;
        }
        if out.norm() > radius - dx {
            pushed += 1;
            let a = rates[i].acc;
            let exact = p_r * state.moments[i].delta() / RHO0;
            assert!((a.norm() / exact - 1.0).abs() < 1e-9);
            assert!(
                a.dot(&out) < -0.9 * a.norm() * out.norm(),
                "{a:?} at {out:?}"
            );
        }
    }
    assert!(pushed > 80);
}

/// Eq. (4)'s body force b_i / rho_i, when the caller gives one, adds to du/dt as itself: a
/// uniform block at rest with a per-particle body acceleration gets exactly that inside.
#[test]
fn a_body_acceleration_adds_to_the_momentum_rate() {
    use meltsph::fluid::{FluidTerms, fluid_rates, pack};
    let (n, dx) = (12, 1e-3);
    let sim = Simulation::new(block(n, dx), Physics::new(dx, RHO0, C0)).unwrap();
    let p = sim.particles();
    let kernel = CubicSpline::new(sim.kernel().h());
    let terms = FluidTerms::new(sim.physics(), kernel.w(dx));
    let mut points = Vec::new();
    pack(p, &mut points);
    let body: Vec<Vec2> = p.pos.iter().map(|x| Vec2::new(1e3 * x.y, -2.0)).collect();
    let mut out = vec![Rates::default(); p.len()];
    fluid_rates(
        &kernel,
        &terms,
        &points,
        sim.neighbours(),
        Some(&body),
        &mut out,
    );
    for i in interior(&sim, n as f64 * dx) {
        assert!((out[i].acc - body[i]).norm() < 1e-12, "{:?}", out[i].acc);
    }
}

/// Eq. (26) particle by particle, through the whole step's rates: F_i / rho_i =
/// sigma(T_i) kappa_i delta_i n_i / rho_i with the scheme's curvature and normal and the delta
/// of the model, as the surface state records them; for the surface-layer delta the curvature
/// is that of the liquid's boundary half a particle size outside the centres,
/// kappa / (1 + kappa sqrt(V_i) / 2) (`tension` module doc). With sigma(T) = sigma_0 +
/// dsigma/dT (T - T_ref) the force scales with sigma at the particle's temperature. To
/// round-off.
#[test]
fn tension_is_sigma_kappa_delta_n_at_every_particle() {
    use meltsph::surface::{SurfaceDelta, Tension};
    let dx = 1e-4;
    let radius = 20.0 * dx;
    let sigma0 = 0.07;
    let cases = [
        (CurvatureScheme::GeometricFit, SurfaceDelta::Band, None),
        (CurvatureScheme::Kgc, SurfaceDelta::Eq25, Some(1900.0)),
        (
            CurvatureScheme::GeometricFit,
            SurfaceDelta::SurfaceLayer,
            Some(2100.0),
        ),
    ];
    for (scheme, delta, t) in cases {
        let mut surface = SurfacePhysics::tension(sigma0, scheme);
        let mut tension = Tension::new(scheme);
        tension.delta = delta;
        surface.tension = Some(tension);
        surface.sigma = SigmaModel {
            sigma: sigma0,
            dsigma_dt: -2e-4,
            t_ref: 2000.0,
        };
        let sigma = surface.sigma.at(t);
        assert_eq!(sigma, sigma0 - 2e-4 * (t.unwrap_or(2000.0) - 2000.0));
        let (sim, rates, _) = disc(dx, radius, true, surface, t);
        let p = sim.particles();
        let state = sim.surface().unwrap();
        let mut forced = 0;
        for i in 0..p.len() {
            let c = state.curvature[i];
            let kappa = if delta == SurfaceDelta::SurfaceLayer {
                c.kappa / (1.0 + c.kappa * 0.5 * dx)
            } else {
                c.kappa
            };
            let expected = c.normal * (sigma * kappa * state.delta[i] / p.rho[i]);
            forced += usize::from(expected != Vec2::zeros());
            assert!(
                (rates[i].acc - expected).norm() <= 1e-12 * expected.norm(),
                "{} {delta:?}: {:?} against {expected:?}",
                scheme.name(),
                rates[i].acc
            );
        }
        assert!(forced > 100, "{} {delta:?}: {forced}", scheme.name());
    }
}

/// The band delta carries only a surface-only curvature to the transitional particles: for
/// the schemes that give every particle its own curvature (plain, kernel-correction, kgc,
/// ccsf) it is Eq. (25), and the rates are bitwise those of Eq. (25).
#[test]
fn the_band_delta_changes_nothing_for_a_curvature_of_every_particle() {
    use meltsph::surface::{SurfaceDelta, Tension};
    let dx = 1e-4;
    let radius = 20.0 * dx;
    for scheme in [
        CurvatureScheme::Plain,
        CurvatureScheme::KernelCorrection,
        CurvatureScheme::Kgc,
        CurvatureScheme::Ccsf,
    ] {
        let rates_with = |delta| {
            let mut surface = SurfacePhysics::tension(0.07, scheme);
            let mut tension = Tension::new(scheme);
            tension.delta = delta;
            surface.tension = Some(tension);
            disc(dx, radius, true, surface, None).1
        };
        let (eq25, band) = (
            rates_with(SurfaceDelta::Eq25),
            rates_with(SurfaceDelta::Band),
        );
        assert!(eq25.iter().any(|r| r.acc.norm() > 0.0));
        for i in 0..eq25.len() {
            assert_eq!(eq25[i].acc, band[i].acc, "{} particle {i}", scheme.name());
        }
    }
}

/// Which terms need the surface set and the temperature: the geometric schemes and a delta
/// other than Eq. (25) detect the surface; the Marangoni force and the recoil read T.
#[test]
fn surface_physics_says_what_it_needs() {
    use meltsph::surface::{SurfaceDelta, Tension};
    for scheme in CurvatureScheme::ALL {
        let s = SurfacePhysics::tension(0.07, scheme);
        assert_eq!(
            s.needs_detection(),
            scheme.needs_detection(),
            "{}",
            scheme.name()
        );
        assert!(!s.needs_temperature());
        let expected = if scheme == CurvatureScheme::GeometricFit {
            SurfaceDelta::Band
        } else {
            SurfaceDelta::Eq25
        };
        assert_eq!(Tension::default_delta(scheme), expected);
    }
    let mut s = SurfacePhysics::tension(0.07, CurvatureScheme::Plain);
    s.tension.as_mut().unwrap().delta = SurfaceDelta::SurfaceLayer;
    assert!(s.needs_detection());
    s.tension = None;
    assert!(!s.needs_detection());
    for scheme in GradientScheme::ALL {
        s.marangoni = Some(Marangoni::new(scheme));
        assert_eq!(s.needs_detection(), scheme.needs_detection());
        assert!(s.needs_temperature());
    }
    s.marangoni = None;
    s.recoil = Some(Recoil::new(9.83e6, 0.0479, 3533.0));
    assert!(s.needs_temperature() && !s.needs_detection());
}

/// Eq. (27) with surface tension on: the surface particles project with the tension scheme's
/// normal, the layers below (where `geometric` gives none) with the Eq. (8) normal, so that on
/// a flat surface with T = T0 + G_t x + G_n y no particle keeps a normal component (kgc is
/// exact for a linear T), and each gets dsigma/dT G_t delta_f / rho. To round-off.
#[test]
fn marangoni_projects_with_the_eq8_normal_where_the_tension_scheme_has_none() {
    let dx = 1e-5;
    let (gt, gn) = (2.0e6, -5.0e6);
    let dsigma_dt = -0.3e-3;
    let mut surface = SurfacePhysics::tension(0.0, CurvatureScheme::Geometric);
    surface.sigma = SigmaModel {
        sigma: 0.0,
        dsigma_dt,
        t_ref: 1900.0,
    };
    surface.marangoni = Some(Marangoni::new(GradientScheme::Kgc));
    let (sim, rates) = hot_slab(dx, surface, |x| 2000.0 + gt * x.x + gn * x.y);
    let p = sim.particles();
    let state = sim.surface().unwrap();
    let mut below = 0;
    for i in 0..p.len() {
        let x = p.pos[i];
        // The two layers whose support reaches past the surface (the third sees a full
        // support: grad c and delta_f vanish to round-off there).
        if x.y > -2.0 * dx && x.x > 4.0 * dx && x.x < 36.0 * dx {
            let exact = dsigma_dt * gt * state.moments[i].delta() / RHO0;
            assert!(
                (rates[i].acc.x / exact - 1.0).abs() < 1e-9,
                "{:?}",
                rates[i].acc
            );
            assert!(
                rates[i].acc.y.abs() < 1e-9 * exact.abs(),
                "{:?}",
                rates[i].acc
            );
            if state.curvature[i].normal == Vec2::zeros() {
                below += 1;
            }
        }
    }
    assert_eq!(
        below, 32,
        "the layer under the surface has no geometric normal"
    );
}

/// Eq. (8) has no normal where |grad c| is round-off: inside a uniform block (full support) the
/// colour gradient cancels to round-off (about 1e-16 / h), below the floor of 1e-8 / h, and no
/// interior particle gets a normal, a curvature or a force. Checked at two spacings (the floor
/// scales with 1 / h as the gradient does).
#[test]
fn no_normal_inside_a_uniform_block() {
    for dx in [1e-6, 1e-3] {
        let n = 14;
        let mut ph = Physics::new(dx, RHO0, C0);
        ph.surface = Some(SurfacePhysics::tension(0.07, CurvatureScheme::Plain));
        let (sim, rates) = evaluate(block(n, dx), ph);
        let state = sim.surface().unwrap();
        let mut inside = 0;
        for i in interior(&sim, n as f64 * dx) {
            inside += 1;
            assert_eq!(state.normal[i], Vec2::zeros(), "dx = {dx}");
            assert_eq!(rates[i].acc, Vec2::zeros());
        }
        assert_eq!(inside, (n - 6) * (n - 6));
    }
}
