//! Free-surface detection (Section 2.3.1, step 1, of the paper) and the three particle sets
//! of Fig. 2 (surface, transitional, inner).
//!
//! 1. Candidates: Eq. (20), div r_i < 0.8 n_D.
//! 2. The scan-region ("umbrella") test of Marrone et al. (2010) [36] on every candidate: with
//!    the outward unit normal n (the renormalised colour gradient -L_i grad c_i, normalised),
//!    the point T = r_i + h n and the tangent tau, a neighbour j (fluid or wall) lies in the
//!    umbrella when |r_ji| >= sqrt(2) h and |r_j - T| < h, or when |r_ji| < sqrt(2) h and
//!    |n . (r_j - T)| + |tau . (r_j - T)| < h. The candidate is a surface particle when no
//!    neighbour does. The comparisons accept equality up to a relative 1e-9, so that on a
//!    45-degree lattice staircase (where a neighbour sits exactly on the cone) the second layer
//!    is not flagged.
//! 3. Before the scan, a candidate whose support is nearly empty or one-dimensional (smallest
//!    eigenvalue of A_i at most 0.2: a lone particle, a film one particle thick) is a surface
//!    particle (Marrone's rule for isolated particles); a candidate with a symmetric
//!    neighbourhood and no normal (the middle of a thin film) is not.
//! 4. Transitional particles: the non-surface fluid particles with a surface particle within the
//!    kernel support 2h. Everything else is inner.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::moments::Moments;
use crate::DIM;
use crate::Vec2;
use crate::kernel::SphKernel;
use crate::neighbours::NeighbourList;
use crate::particles::Particles;

/// The set a particle belongs to (Fig. 2 of the paper).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum SurfaceClass {
    /// Away from the free surface (or a wall particle).
    #[default]
    Inner = 0,
    /// Within a kernel support of a surface particle.
    Transitional = 1,
    /// On the free surface.
    Surface = 2,
}

/// Settings of the detection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectionSettings {
    /// Candidate threshold on div r, as a fraction of n_D (Eq. 20: 0.8).
    pub div_r_fraction: f64,
    /// Marrone's threshold on the smallest eigenvalue of A for candidates without a normal.
    pub isolated_lambda: f64,
}

impl Default for DetectionSettings {
    fn default() -> Self {
        Self {
            div_r_fraction: 0.8,
            isolated_lambda: 0.2,
        }
    }
}

/// A neighbour exactly on the edge of the scan region (|r_j - T| = h, or the diamond's
/// |n . (r_j - T)| + |tau . (r_j - T)| = h) counts as inside: lattices put particles exactly
/// there (the row and column of a re-entrant corner, test
/// `a_neighbour_on_the_edge_of_the_scan_region_counts_as_inside`), and the factor keeps
/// round-off from deciding them.
const TIE: f64 = 1.0 + 1e-9;

/// Classifies every particle; `moments` from [`super::moments::moments`].
pub fn detect<K: SphKernel>(
    kernel: &K,
    p: &Particles,
    neighbours: &NeighbourList,
    moments: &[Moments],
    settings: &DetectionSettings,
    out: &mut Vec<SurfaceClass>,
) {
    detect_with(
        kernel,
        p,
        neighbours,
        moments,
        settings,
        out,
        &mut Vec::new(),
    );
}

/// [`detect`] with the surface flags the second gather reads kept in `scratch` by the caller
/// (no allocation once it has grown).
pub fn detect_with<K: SphKernel>(
    kernel: &K,
    p: &Particles,
    neighbours: &NeighbourList,
    moments: &[Moments],
    settings: &DetectionSettings,
    out: &mut Vec<SurfaceClass>,
    scratch: &mut Vec<bool>,
) {
    let h = kernel.h();
    let support2 = kernel.support() * kernel.support();
    let threshold = settings.div_r_fraction * DIM;
    out.resize(p.len(), SurfaceClass::Inner);
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            *o = if p.kind[i].is_material()
                && is_surface(
                    i,
                    h,
                    support2,
                    threshold,
                    p,
                    neighbours,
                    &moments[i],
                    settings,
                ) {
                SurfaceClass::Surface
            } else {
                SurfaceClass::Inner
            };
        });
    // Second gather: transitional particles read the classes of their neighbours.
    scratch.clear();
    scratch.extend(out.iter().map(|c| *c == SurfaceClass::Surface));
    let surface = &*scratch;
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            if *o == SurfaceClass::Inner && p.kind[i].is_material() {
                let ri = p.pos[i];
                let near = neighbours.of(i).iter().any(|&j| {
                    surface[j as usize] && (p.pos[j as usize] - ri).norm_squared() < support2
                });
                if near {
                    *o = SurfaceClass::Transitional;
                }
            }
        });
}

fn is_surface(
    i: usize,
    h: f64,
    support2: f64,
    threshold: f64,
    p: &Particles,
    neighbours: &NeighbourList,
    m: &Moments,
    settings: &DetectionSettings,
) -> bool {
    if m.div_r() >= threshold {
        return false;
    }
    // Marrone's first step: a nearly empty or one-dimensional support is surface.
    if m.lambda_min() <= settings.isolated_lambda {
        return true;
    }
    // Outward normal for the scan: the renormalised colour gradient, negated.
    let nu = -(m.correction_matrix() * m.grad_c);
    let len = nu.norm();
    if len * h <= 1e-6 {
        // A symmetric neighbourhood that is not isolated (the middle of a thin film): inner.
        return false;
    }
    let n = nu / len;
    let tau = Vec2::new(-n.y, n.x);
    let ri = p.pos[i];
    let t = ri + n * h;
    let two_h2 = 2.0 * h * h;
    let inside = |j: usize| {
        let rj = p.pos[j];
        let rji2 = (rj - ri).norm_squared();
        if rji2 >= support2 || rji2 == 0.0 {
            return false;
        }
        let rjt = rj - t;
        if rji2 >= two_h2 {
            rjt.norm() < h * TIE
        } else {
            n.dot(&rjt).abs() + tau.dot(&rjt).abs() < h * TIE
        }
    };
    !neighbours.of(i).iter().any(|&j| inside(j as usize))
}

#[cfg(test)]
mod tests {
    use super::super::moments::moments;
    use super::*;
    use crate::geometry::{jittered_lattice_disc, lattice_block, lattice_disc};
    use crate::kernel::CubicSpline;
    use crate::neighbours::CellList;
    use crate::particles::Kind;

    fn classify(points: &[Vec2], walls: &[Vec2], dx: f64) -> (Particles, Vec<SurfaceClass>) {
        let mut p = Particles::new();
        for x in points {
            p.push(Kind::Fluid, *x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        for x in walls {
            p.push(Kind::Wall, *x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        let k = CubicSpline::new(1.5 * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, k.support(), &mut list);
        let mut m = Vec::new();
        moments(&k, &p, &list, &mut m);
        let mut c = Vec::new();
        detect(&k, &p, &list, &m, &DetectionSettings::default(), &mut c);
        (p, c)
    }

    fn surface_ids(c: &[SurfaceClass]) -> Vec<usize> {
        (0..c.len())
            .filter(|&i| c[i] == SurfaceClass::Surface)
            .collect()
    }

    /// Fluid particles at `points` (volume dx^2), the cubic spline at h = `h_over_dx` dx, the
    /// neighbour list with the simulation's skin (1.1 times the support), the moments and the
    /// classes with `settings`.
    struct Analysed {
        p: Particles,
        k: CubicSpline,
        list: NeighbourList,
        m: Vec<Moments>,
        c: Vec<SurfaceClass>,
    }

    fn analyse(points: &[Vec2], dx: f64, h_over_dx: f64, settings: &DetectionSettings) -> Analysed {
        let mut p = Particles::new();
        for x in points {
            p.push(Kind::Fluid, *x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        let k = CubicSpline::new(h_over_dx * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, 1.1 * k.support(), &mut list);
        let mut m = Vec::new();
        moments(&k, &p, &list, &mut m);
        let mut c = Vec::new();
        detect(&k, &p, &list, &m, settings, &mut c);
        Analysed { p, k, list, m, c }
    }

    #[test]
    fn square_block_flags_exactly_its_perimeter() {
        let dx = 0.1;
        let pts = lattice_block(Vec2::zeros(), Vec2::new(2.0, 2.0), dx);
        let (p, c) = classify(&pts, &[], dx);
        let ids = surface_ids(&c);
        assert_eq!(ids.len(), 76);
        for i in ids {
            let x = p.pos[i];
            let edge = x.x < dx || x.x > 2.0 - dx || x.y < dx || x.y > 2.0 - dx;
            assert!(edge, "{x:?} is not on the perimeter");
        }
        // Transitional: the next layers within 2h = 3 dx of the perimeter.
        let trans = c
            .iter()
            .filter(|k| **k == SurfaceClass::Transitional)
            .count();
        assert!(trans > 0);
        for i in 0..p.len() {
            let x = p.pos[i];
            let depth = x.x.min(x.y).min(2.0 - x.x).min(2.0 - x.y);
            if depth > 4.0 * dx {
                assert_eq!(c[i], SurfaceClass::Inner, "{x:?}");
            }
        }
    }

    /// Transitional particles are those with a surface particle within the kernel support 2h
    /// (strictly: W vanishes at 2h), not within the reach of the neighbour list. The list
    /// carries the simulation's skin (1.1 times the support), and the third row below a free
    /// top is 3 dx deep: outside 2h = 2.9 dx at h = 1.45 dx but inside the list, and at exactly
    /// 2h at h = 1.5 dx with dx = 0.25 m (every coordinate and distance exact in binary). Rows
    /// 1 and 2 below the top are transitional, rows 3 and deeper inner (away from the sides and
    /// the bottom).
    #[test]
    fn the_transitional_band_ends_at_the_kernel_support() {
        for (dx, h_over_dx) in [(0.1, 1.45), (0.25, 1.5)] {
            let (w, d) = (40.0 * dx, 20.0 * dx);
            let points = lattice_block(Vec2::zeros(), Vec2::new(w, d), dx);
            let Analysed { p, c, .. } =
                analyse(&points, dx, h_over_dx, &DetectionSettings::default());
            let mut checked = 0;
            for (i, x) in p.pos.iter().enumerate() {
                let rows_below_top = ((d - 0.5 * dx - x.y) / dx).round() as i64;
                let from_sides = x.x.min(w - x.x);
                if from_sides < 5.0 * dx || x.y < 5.0 * dx {
                    continue;
                }
                let expected = match rows_below_top {
                    0 => SurfaceClass::Surface,
                    1 | 2 => SurfaceClass::Transitional,
                    _ => SurfaceClass::Inner,
                };
                let at = format!("h = {h_over_dx} dx: {x:?}, {rows_below_top} rows below the top");
                assert_eq!(c[i], expected, "{at}");
                checked += 1;
            }
            assert!(checked > 400, "{checked} particles checked");
        }
    }

    /// Marrone's first test decides before the scan: a particle whose div r reaches
    /// `div_r_fraction` times the dimension (1.6) is not surface, whatever its scan region
    /// holds. On a jittered disc (spread dx / 2, h = 1.5 dx) one such particle, 1.65 in div r,
    /// has an empty scan region, so the scan alone would flag it; with the threshold it stays
    /// out of the surface (transitional).
    #[test]
    fn the_div_r_threshold_keeps_a_full_support_out_of_the_surface() {
        let dx = 0.1;
        let points = jittered_lattice_disc(Vec2::zeros(), 1.5, dx, 0.5 * dx);
        let settings = DetectionSettings::default();
        let Analysed { p, k, list, m, c } = analyse(&points, dx, 1.5, &settings);
        let threshold = settings.div_r_fraction * DIM;
        let support2 = k.support() * k.support();
        let mut scan_alone_flags = 0;
        for i in 0..p.len() {
            if m[i].div_r() < threshold {
                continue;
            }
            let at = format!("{:?}: div r {}", p.pos[i], m[i].div_r());
            assert_ne!(c[i], SurfaceClass::Surface, "{at}");
            let (h, inf) = (k.h(), f64::INFINITY);
            if is_surface(i, h, support2, inf, &p, &list, &m[i], &settings) {
                scan_alone_flags += 1;
            }
        }
        assert!(scan_alone_flags >= 1, "no particle tests the threshold");
    }

    /// A neighbour exactly on the edge of the scan region counts as inside (`TIE`): at the
    /// re-entrant corner of an L (a 4 m square less its upper right quarter, dx = 0.25 m, every
    /// coordinate exact in binary, symmetric about the diagonal) the corner particle's outward
    /// normal is diagonal, its scan region is the square of side sqrt(2) h over the empty
    /// quarter, and the particles of its own row and column lie exactly on two of its edges,
    /// nothing inside. They keep it out of the surface, and the surface layer goes round the
    /// corner through those neighbours. The corner's div r (1.7) passes Marrone's first test,
    /// so the threshold is raised to 1.98 here to let the scan decide.
    #[test]
    fn a_neighbour_on_the_edge_of_the_scan_region_counts_as_inside() {
        let dx = 0.25;
        let points: Vec<Vec2> = lattice_block(Vec2::zeros(), Vec2::new(4.0, 4.0), dx)
            .into_iter()
            .filter(|x| !(x.x > 2.0 && x.y > 2.0))
            .collect();
        let settings = DetectionSettings {
            div_r_fraction: 0.99,
            ..Default::default()
        };
        let Analysed { p, c, .. } = analyse(&points, dx, 1.5, &settings);
        let at = |x: f64, y: f64| {
            let found = p.pos.iter().position(|q| *q == Vec2::new(x, y));
            found.expect("a node of the L")
        };
        let corner = at(1.875, 1.875);
        assert_ne!(c[corner], SurfaceClass::Surface, "the re-entrant corner");
        for (x, y) in [
            (2.125, 1.875),
            (2.375, 1.875),
            (1.875, 2.125),
            (1.875, 2.375),
        ] {
            assert_eq!(c[at(x, y)], SurfaceClass::Surface, "({x}, {y})");
        }
    }

    /// Marrone's scan region beyond sqrt(2) h of the particle is the circle of radius h
    /// around T = r_i + h n, not the diamond: a particle on a flat free top is surface, and one
    /// more particle at r_i + (0.75, 1.45) h (1.63 h from r_i) takes it out of the surface.
    /// The extra particle tilts the normal by 0.03 rad, and lies 0.90 h from T (inside the
    /// circle) and at 1.22 h in the diamond's measure |n . (r_j - T)| + |tau . (r_j - T)|
    /// (outside it).
    #[test]
    fn the_scan_region_is_a_circle_beyond_sqrt2_h() {
        let dx = 0.1;
        let h = 1.5 * dx;
        let slab = lattice_block(Vec2::new(0.0, -1.0), Vec2::new(4.0, 0.0), dx);
        let ri = Vec2::new(2.05, -0.05);
        let i = slab
            .iter()
            .position(|x| (*x - ri).norm() < 1e-9)
            .expect("a top node");
        let normal = Vec2::new(0.0, 1.0);
        for (extra, surface) in [(None, true), (Some(Vec2::new(0.75, 0.45)), false)] {
            let mut points = slab.clone();
            if let Some(d) = extra {
                points.push(ri + (normal + d) * h);
            }
            let (p, c) = classify(&points, &[], dx);
            let what = format!("extra particle at T + {extra:?} h: {:?}", c[i]);
            assert_eq!(c[i] == SurfaceClass::Surface, surface, "{what}");
            assert!((p.pos[i] - ri).norm() < 1e-9);
        }
    }

    #[test]
    fn rotated_square_flags_exactly_its_perimeter() {
        let dx = 0.1;
        let (s, co) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        let pts: Vec<Vec2> = lattice_block(Vec2::zeros(), Vec2::new(2.0, 2.0), dx)
            .into_iter()
            .map(|x| Vec2::new(co * x.x - s * x.y, s * x.x + co * x.y))
            .collect();
        let (_, c) = classify(&pts, &[], dx);
        let ids = surface_ids(&c);
        assert_eq!(ids.len(), 76);
        for i in ids {
            let x0 = lattice_block(Vec2::zeros(), Vec2::new(2.0, 2.0), dx)[i];
            assert!(x0.x < dx || x0.x > 2.0 - dx || x0.y < dx || x0.y > 2.0 - dx);
        }
    }

    #[test]
    fn slab_on_a_wall_flags_only_its_free_top() {
        let dx = 0.1;
        // A slab 3 m wide, 1 m deep, periodic-like sides replaced by walls on three sides.
        let lo = Vec2::zeros();
        let hi = Vec2::new(3.0, 1.0);
        let fluid = lattice_block(lo, hi, dx);
        let walls = crate::geometry::tank_walls(lo, hi, dx, 3, true);
        let (p, c) = classify(&fluid, &walls, dx);
        for i in 0..fluid.len() {
            let top = p.pos[i].y > 1.0 - dx;
            assert_eq!(c[i] == SurfaceClass::Surface, top, "{:?}", p.pos[i]);
        }
        for i in fluid.len()..p.len() {
            assert_ne!(c[i], SurfaceClass::Surface, "wall particle flagged");
        }
    }

    #[test]
    fn lattice_disc_flags_its_outer_layer() {
        let dx = 0.1;
        let r = 1.0;
        let pts = lattice_disc(Vec2::zeros(), r, dx);
        let (p, c) = classify(&pts, &[], dx);
        let ids = surface_ids(&c);
        assert!(ids.len() >= 50, "only {} surface particles", ids.len());
        for &i in &ids {
            assert!(p.pos[i].norm() > r - 1.5 * dx, "{:?} is too deep", p.pos[i]);
        }
        // Closed: every boundary direction (angular bin of 10 degrees) has a surface particle.
        for bin in 0..36 {
            let has = ids.iter().any(|&i| {
                let a = p.pos[i].y.atan2(p.pos[i].x).to_degrees() + 180.0;
                (a / 10.0).floor() as i32 == bin
            });
            assert!(has, "no surface particle in bin {bin}");
        }
    }

    #[test]
    fn disc_with_a_hole_flags_both_boundaries() {
        let dx = 0.1;
        let pts: Vec<Vec2> = lattice_disc(Vec2::zeros(), 2.0, dx)
            .into_iter()
            .filter(|x| x.norm() > 0.8)
            .collect();
        let (p, c) = classify(&pts, &[], dx);
        let ids = surface_ids(&c);
        let inner = ids.iter().filter(|&&i| p.pos[i].norm() < 1.0).count();
        let outer = ids.iter().filter(|&&i| p.pos[i].norm() > 1.8).count();
        assert_eq!(
            inner + outer,
            ids.len(),
            "a surface particle away from both boundaries"
        );
        assert!(inner >= 30 && outer >= 90, "inner {inner}, outer {outer}");
    }

    #[test]
    fn jittered_disc_keeps_a_closed_one_particle_layer() {
        let dx = 0.1;
        let r = 1.5;
        let pts = jittered_lattice_disc(Vec2::zeros(), r, dx, 0.4 * dx);
        let (p, c) = classify(&pts, &[], dx);
        let ids = surface_ids(&c);
        for &i in &ids {
            assert!(p.pos[i].norm() > r - 2.0 * dx, "{:?} is too deep", p.pos[i]);
        }
        // Closed: in every angular bin of 10 degrees the outermost particle is a surface
        // particle, and every surface particle has surface neighbours on both sides.
        for bin in 0..36 {
            let in_bin = |i: &usize| {
                let a = p.pos[*i].y.atan2(p.pos[*i].x).to_degrees() + 180.0;
                (a / 10.0).floor() as i32 == bin
            };
            let outer = (0..p.len())
                .filter(in_bin)
                .max_by(|&a, &b| p.pos[a].norm().total_cmp(&p.pos[b].norm()))
                .unwrap();
            assert_eq!(
                c[outer],
                SurfaceClass::Surface,
                "outermost {:?} of bin {bin}",
                p.pos[outer]
            );
        }
        for &i in &ids {
            let t = Vec2::new(-p.pos[i].y, p.pos[i].x).normalize();
            let near = |sign: f64| {
                ids.iter().any(|&j| {
                    let d = p.pos[j] - p.pos[i];
                    j != i && d.norm() < 3.0 * dx && sign * t.dot(&d) > 0.0
                })
            };
            assert!(
                near(1.0) && near(-1.0),
                "surface chain broken at {:?}",
                p.pos[i]
            );
        }
        // Not thicker than one layer: the count stays near the perimeter 2 pi R / dx.
        let perimeter = 2.0 * std::f64::consts::PI * r / dx;
        assert!(
            (ids.len() as f64) < 1.5 * perimeter,
            "{} surface particles",
            ids.len()
        );
    }

    #[test]
    fn lone_particle_and_thin_film_are_surface() {
        let dx = 0.1;
        let (_, c) = classify(&[Vec2::zeros()], &[], dx);
        assert_eq!(c[0], SurfaceClass::Surface);
        let film: Vec<Vec2> = (0..30).map(|i| Vec2::new(i as f64 * dx, 0.0)).collect();
        let (_, c) = classify(&film, &[], dx);
        assert!(c.iter().all(|k| *k == SurfaceClass::Surface));
    }

    #[test]
    fn the_middle_of_a_symmetric_film_is_not_surface_at_any_scale() {
        // A film three particles thick: its middle row has a support that is not nearly empty
        // (lambda_min above Marrone's 0.2) and a colour gradient that cancels to round-off by
        // symmetry, so it has no normal to scan along and is not surface; both faces are.
        // The round-off floor |L grad c| h <= 1e-6 is dimensionless: the same answer at
        // dx = 1 um and 1 mm.
        for dx in [1e-6, 1e-3] {
            let film = lattice_block(Vec2::zeros(), Vec2::new(40.0 * dx, 3.0 * dx), dx);
            let (p, c) = classify(&film, &[], dx);
            for i in 0..p.len() {
                let x = p.pos[i];
                if x.x < 4.0 * dx || x.x > 36.0 * dx {
                    continue;
                }
                let middle = x.y > dx && x.y < 2.0 * dx;
                assert_eq!(
                    c[i] == SurfaceClass::Surface,
                    !middle,
                    "dx = {dx}: {:?} at {x:?}",
                    c[i]
                );
            }
        }
    }

    /// The round-off floor of the normal, |L grad c| h <= 1e-6, is dimensionless and sits
    /// where it says. Two filaments cross at 60 degrees (particles 0.7 dx apart along each,
    /// h = 1.5 dx): the crossing particle's support is not nearly empty (lambda_min 0.33,
    /// div r 1.30, a candidate), and the two 120-degree gaps between the filaments leave the
    /// scan region empty in their direction. Exactly at the crossing its colour gradient
    /// cancels to round-off (|L grad c| h ~ 3e-17) and it is not surface; moved by eps dx
    /// along a gap's bisector it gets |L grad c| h = 3.2 eps pointing into the gap, so it is
    /// not surface at eps = 1e-8 (30 times below the floor) and is surface at eps = 1e-5 (30
    /// times above), at dx = 1 um and at 1 mm alike.
    #[test]
    fn the_round_off_floor_of_the_normal_is_a_dimensionless_1e6() {
        let gap = 120f64.to_radians();
        let arm = 60f64.to_radians();
        for dx in [1e-6, 1e-3] {
            for (eps, surface) in [(0.0, false), (1e-8, false), (1e-5, true)] {
                let mut points = vec![Vec2::new(gap.cos(), gap.sin()) * (eps * dx)];
                for k in 1..=8 {
                    let r = k as f64 * 0.7 * dx;
                    for d in [Vec2::new(1.0, 0.0), Vec2::new(arm.cos(), arm.sin())] {
                        points.push(d * r);
                        points.push(-d * r);
                    }
                }
                let settings = DetectionSettings::default();
                let Analysed { m, c, k, .. } = analyse(&points, dx, 1.5, &settings);
                assert!(m[0].div_r() < settings.div_r_fraction * DIM);
                assert!(m[0].lambda_min() > settings.isolated_lambda);
                let nu_h = (m[0].correction_matrix() * m[0].grad_c).norm() * k.h();
                let what = format!(
                    "dx = {dx}, eps = {eps}: |L grad c| h = {nu_h:.2e}, {:?}",
                    c[0]
                );
                assert_eq!(c[0] == SurfaceClass::Surface, surface, "{what}");
            }
        }
    }

    /// A particle coincident with another (two particles at one point, as a collision or a
    /// failed barrier can leave them) does not hide the free surface: the scan skips a
    /// neighbour at zero distance, so on a flat free top both copies of a top particle stay
    /// surface. Counted, the copy would sit on the scan region's edge (r_j - T = -h n) and
    /// take them out of it.
    #[test]
    fn a_coincident_particle_does_not_hide_the_surface() {
        let dx = 0.25;
        let mut points = lattice_block(Vec2::zeros(), Vec2::new(4.0, 2.0), dx);
        let top = Vec2::new(2.125, 1.875);
        let i = points.iter().position(|x| *x == top).expect("a top node");
        points.push(top);
        let copy = points.len() - 1;
        let Analysed { c, .. } = analyse(&points, dx, 1.5, &DetectionSettings::default());
        assert_eq!(c[i], SurfaceClass::Surface, "the top particle");
        assert_eq!(c[copy], SurfaceClass::Surface, "its copy");
    }

    /// A neighbour exactly on the circle of the scan region beyond sqrt(2) h counts as inside
    /// (`TIE`), and one a relative 1e-6 beyond it does not. On a flat top (dx = 0.25 m,
    /// h = 0.375 m, every coordinate exact in binary) two particles at r_i + (+-h, h), mirror
    /// images about the top particle's column, lie at exactly sqrt(2) h from it (so the
    /// circle decides) and at exactly h from T = r_i + h n: they take the top particle out of
    /// the surface; moved out to r_i + (+-h, h) (1 + 1e-6) they leave it surface.
    #[test]
    fn a_neighbour_on_the_scan_circle_counts_as_inside() {
        let dx = 0.25;
        let h = 1.5 * dx;
        let slab = lattice_block(Vec2::new(0.0, -2.0), Vec2::new(4.0, 0.0), dx);
        let ri = Vec2::new(2.125, -0.125);
        let i = slab.iter().position(|x| *x == ri).expect("a top node");
        for (scale, surface) in [(1.0, false), (1.0 + 1e-6, true)] {
            let mut points = slab.clone();
            for side in [-1.0, 1.0] {
                points.push(ri + Vec2::new(side * h, h) * scale);
            }
            let Analysed { p, c, .. } = analyse(&points, dx, 1.5, &DetectionSettings::default());
            let rj = p.pos[p.len() - 1];
            if scale == 1.0 {
                assert_eq!((rj - ri).norm_squared(), 2.0 * h * h, "exactly sqrt(2) h");
                assert_eq!((rj - ri - Vec2::new(0.0, h)).norm(), h, "exactly h from T");
            }
            assert_eq!(
                c[i] == SurfaceClass::Surface,
                surface,
                "scale {scale}: {:?}",
                c[i]
            );
        }
    }
}
