//! Eq. (27): the Marangoni force, the tangential part of the CSF force of Eq. (7),
//!
//! F_sm = (d sigma / dT) [ grad_s T - (grad_s T . n) n ] delta_f,
//!
//! a force per unit volume, added to the momentum equation as the acceleration F_sm / rho_i
//! (the b_i / rho_i of Eq. 4).
//!
//! - grad_s T comes from the chosen estimator of [`super::gradient`] (Eqs. 28-34).
//! - n is the unit normal of the curvature scheme when surface tension is on and the scheme
//!   gives one at the particle (n_i^* of Eq. 24 for `geometric`, as the paper writes Eq. 27),
//!   and the Eq. (8) normal otherwise (surface tension off, or a particle where the tension
//!   scheme has no normal, e.g. below the surface for `geometric`). Where neither exists
//!   (|grad c| below the floor, deep inside) the gradient is not projected, and delta_f
//!   vanishes there anyway.
//! - delta_f is the surface delta function of Eq. (25) ([`Moments::delta`]).
//! - d sigma / dT is [`SigmaModel::dsigma_dt`](super::SigmaModel): negative for the paper's
//!   metals (Tables 3-4 list the magnitude, 0.28e-3 and 0.3e-3 N/(m K); sigma decreases with
//!   T). The force then points towards lower temperature along the surface, where sigma is
//!   larger: liquid is pulled from hot to cold, outward from a beam centre.
//!
//! The temperature is [`Particles::temperature`]; a simulation with a Marangoni term and no
//! temperature field is rejected by `Simulation::new`.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::curvature::Curvature;
use super::gradient::{GradientOptions, GradientScheme};
use super::moments::Moments;
use crate::Vec2;
use crate::particles::{Kind, Particles};

/// The Marangoni force of Eq. (27) with a chosen surface temperature gradient estimator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Marangoni {
    /// The estimator of grad_s T.
    pub gradient: GradientScheme,
    /// Its constants.
    pub options: GradientOptions,
}

impl Marangoni {
    /// The force with `scheme` and the default constants.
    pub fn new(scheme: GradientScheme) -> Self {
        Self {
            gradient: scheme,
            options: GradientOptions::default(),
        }
    }
}

/// The unit normal Eq. (27) projects with (see the module doc): the tension scheme's normal
/// `curvature.normal` when it is given and not zero, else the Eq. (8) normal `n8` (may be zero).
#[inline]
pub fn force_normal(curvature: Option<&Curvature>, n8: Vec2) -> Vec2 {
    match curvature {
        Some(c) if c.normal != Vec2::zeros() => c.normal,
        _ => n8,
    }
}

/// Eq. (27) for one particle: the force per unit volume (N/m^3; N/m^2 per unit depth in 2D),
/// with `normal` a unit vector or zero (no projection).
#[inline]
pub fn marangoni_force(dsigma_dt: f64, grad_t: Vec2, normal: Vec2, delta: f64) -> Vec2 {
    let tangential = grad_t - normal * grad_t.dot(&normal);
    tangential * (dsigma_dt * delta)
}

/// Adds F_sm / rho to `acc` for every fluid particle with a gradient.
///
/// `curvature` is the tension scheme's result when surface tension is on (None otherwise);
/// `normal` holds the Eq. (8) normals.
pub fn add_marangoni(
    p: &Particles,
    moments: &[Moments],
    grad_t: &[Vec2],
    curvature: Option<&[Curvature]>,
    normal: &[Vec2],
    dsigma_dt: f64,
    acc: &mut [Vec2],
) {
    if dsigma_dt == 0.0 {
        return;
    }
    acc.par_iter_mut()
        .enumerate()
        .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
        .for_each(|(i, a)| {
            if p.kind[i] != Kind::Fluid || grad_t[i] == Vec2::zeros() {
                return;
            }
            let n = force_normal(curvature.map(|c| &c[i]), normal[i]);
            *a += marangoni_force(dsigma_dt, grad_t[i], n, moments[i].delta()) / p.rho[i];
        });
}

#[cfg(test)]
mod tests {
    use super::super::{
        DetectionSettings, GradientScheme, SigmaModel, SurfaceClass, SurfacePhysics, SurfaceState,
    };
    use super::*;
    use crate::geometry::lattice_block;
    use crate::kernel::{CubicSpline, SphKernel};
    use crate::neighbours::{CellList, NeighbourList};

    #[test]
    fn force_is_tangential() {
        let n = Vec2::new(0.6, -0.8);
        let f = marangoni_force(-1.0, Vec2::new(3.0, 1.0), n, 2.0);
        assert!(f.dot(&n).abs() < 1e-12);
        // Without a normal the whole gradient is kept.
        let f = marangoni_force(-1.0, Vec2::new(3.0, 1.0), Vec2::zeros(), 2.0);
        assert_eq!(f, Vec2::new(-6.0, -2.0));
    }

    #[test]
    fn flat_surface_is_pulled_towards_lower_temperature() {
        // A block 60 x 20 dx with its free surface at y = 0 and T increasing in +x.
        let dx = 1.0e-6;
        let mut p = Particles::new();
        for x in lattice_block(Vec2::new(0.0, -20.0 * dx), Vec2::new(60.0 * dx, 0.0), dx) {
            p.push(Kind::Fluid, x, Vec2::zeros(), 4420.0, 4420.0 * dx * dx);
        }
        let g = 1.0e7; // K/m
        p.enable_temperature(0.0);
        for (t, x) in p.temperature.as_mut().unwrap().iter_mut().zip(&p.pos) {
            *t = 2000.0 + g * x.x;
        }
        let k = CubicSpline::new(1.5 * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, k.support(), &mut list);
        let dsigma_dt = -0.28e-3; // Table 3's magnitude, with the sign of a metal
        for scheme in GradientScheme::ALL {
            let physics = SurfacePhysics {
                sigma: SigmaModel {
                    sigma: 1.0,
                    dsigma_dt,
                    t_ref: 1923.0,
                },
                detection: DetectionSettings::default(),
                tension: None,
                marangoni: Some(Marangoni::new(scheme)),
                recoil: None,
            };
            assert_eq!(physics.needs_detection(), scheme.needs_detection());
            let mut state = SurfaceState::default();
            let mut acc = vec![Vec2::zeros(); p.len()];
            state.evaluate(&k, &p, &list, &physics, &mut acc);
            let mut surface = 0;
            for i in 0..p.len() {
                let x = p.pos[i];
                if x.x < 5.0 * dx || x.x > 55.0 * dx {
                    continue;
                }
                if x.y > -dx {
                    surface += 1;
                    assert_eq!(
                        state.class[i] == SurfaceClass::Surface,
                        scheme.needs_detection()
                    );
                    assert!(acc[i].x < 0.0, "{}: {:?} at {:?}", scheme.name(), acc[i], x);
                    assert!(acc[i].y.abs() < 1e-9 * acc[i].x.abs());
                }
                if x.y < -5.0 * dx && x.y > -15.0 * dx {
                    assert!(acc[i].norm() < 1e-9 * (dsigma_dt * g / dx / 4420.0).abs());
                }
            }
            assert_eq!(surface, 50);
        }
        // With kgc (exact here) the top row gets dsigma/dT G delta_f / rho.
        let mut state = SurfaceState::default();
        let mut acc = vec![Vec2::zeros(); p.len()];
        let physics = SurfacePhysics {
            sigma: SigmaModel {
                sigma: 1.0,
                dsigma_dt,
                t_ref: 0.0,
            },
            detection: DetectionSettings::default(),
            tension: None,
            marangoni: Some(Marangoni::new(GradientScheme::Kgc)),
            recoil: None,
        };
        state.evaluate(&k, &p, &list, &physics, &mut acc);
        let i = (0..p.len())
            .find(|&i| (p.pos[i] - Vec2::new(30.5 * dx, -0.5 * dx)).norm() < 0.1 * dx)
            .unwrap();
        let expected = dsigma_dt * g * state.moments[i].delta() / 4420.0;
        assert!((acc[i].x / expected - 1.0).abs() < 1e-9);
        assert_eq!(state.grad_t.len(), p.len());
    }

    #[test]
    fn a_scene_without_temperature_is_rejected() {
        let dx = 1.0e-3;
        let mut p = Particles::new();
        for x in lattice_block(Vec2::zeros(), Vec2::new(10.0 * dx, 5.0 * dx), dx) {
            p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        let mut physics = crate::Physics::new(dx, 1000.0, 1.0);
        let mut surface = SurfacePhysics {
            sigma: SigmaModel::constant(0.07),
            detection: DetectionSettings::default(),
            tension: None,
            marangoni: Some(Marangoni::new(GradientScheme::Interpolation)),
            recoil: None,
        };
        physics.surface = Some(surface.clone());
        let err = crate::Simulation::new(p.clone(), physics.clone()).unwrap_err();
        assert!(err.to_string().contains("temperature"), "{err}");
        surface.marangoni = None;
        surface.recoil = Some(super::super::Recoil::new(1e6, 0.05, 3000.0));
        physics.surface = Some(surface);
        assert!(crate::Simulation::new(p.clone(), physics.clone()).is_err());
        p.enable_temperature(300.0);
        assert!(crate::Simulation::new(p, physics).is_ok());
    }

    #[test]
    fn the_tension_normal_is_used_where_it_exists() {
        let n8 = Vec2::new(0.0, -1.0);
        let c = Curvature {
            kappa: 0.5,
            normal: Vec2::new(0.6, -0.8),
        };
        assert_eq!(force_normal(Some(&c), n8), c.normal);
        assert_eq!(force_normal(Some(&Curvature::default()), n8), n8);
        assert_eq!(force_normal(None, n8), n8);
    }
}
