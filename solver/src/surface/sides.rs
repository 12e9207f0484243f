//! Eqs. (21)-(23): the two sides of a surface particle.
//!
//! The tangent n_i^T of Eq. (21) is perpendicular to the Eq. (8) normal n_i. The paper writes
//! the classification of Eq. (22) with n_i^*, which is not known at that step (it is the result
//! of Eq. 24); what separates the two sides is the tangent, so neighbouring surface particle j
//! is in F1 when n_i^T . (r_j - r_i) > 0 and in F2 when it is < 0. Eq. (23) replaces each side
//! by the mean position of its particles (the paper uses a uniform particle size, so a plain
//! mean).
//!
//! Two kinds of surface neighbour are on neither side:
//! - one on the other face (n_i . n_j <= [`SAME_FACE_MIN`]): in a film, a neck or a filament
//!   thinner than the radius (2h: about 3 dx) the particles of the opposite face are surface
//!   neighbours too, and taken as side points they pull the interpolated points of Eq. (23)
//!   across the liquid (issue 17), as `geometric-fit`'s stencil leaves them out;
//! - one on i's normal line (|n_i^T . r_ji| <= [`SIDE_TIE`] |r_ji|): it carries no tangential
//!   position, and which side it falls on is decided by round-off. Where the scene is its own
//!   mirror image (two droplets colliding head-on), the particles on the mirror axis have their
//!   normals along it and their axis neighbours on that line; the paper's "otherwise" (F2) put
//!   them on one side or the other by the round-off sign, and the stencil of a particle and of
//!   its mirror image came out different (a jump of the mirror asymmetry from 3e-11 dx to
//!   3e-6 dx in one step at the 5 m/s collision's neck). The rule removes the round-off's
//!   say, not an instability's: where the symmetric state itself is unstable, its asymmetry
//!   grows until a tangential offset passes the margin (the same collision, at the step where
//!   the axis particles' normals had tilted by 1e-9; stress-collision-fast README).
//!
//! Off a lattice, off a symmetry and away from a film, neither happens, so both leave the
//! paper's scheme as it is on a smooth surface.

use crate::Vec2;
use crate::neighbours::NeighbourList;

use super::detection::SurfaceClass;

/// The surface neighbours of particle i split by the tangent, and their means (Eq. 23).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sides {
    /// Mean position of F1 (m); meaningful when `n1 > 0`.
    pub p1: Vec2,
    /// Number of particles in F1.
    pub n1: u32,
    /// Mean position of F2 (m); meaningful when `n2 > 0`.
    pub p2: Vec2,
    /// Number of particles in F2.
    pub n2: u32,
}

impl Sides {
    /// Both sides have at least one particle.
    pub fn complete(&self) -> bool {
        self.n1 > 0 && self.n2 > 0
    }
}

/// The tangent of Eq. (21) for the unit normal `n` (rotated by +90 degrees).
#[inline]
pub fn tangent(n: Vec2) -> Vec2 {
    Vec2::new(-n.y, n.x)
}

/// The least n_i . n_j (unit Eq. 8 normals) for which surface neighbour j counts as on the
/// same face as i. The face test is n_i . n_j > 0 (the other face of a thin film has
/// n_j = -n_i); a margin of 1e-9 instead of 0 keeps round-off from deciding it for normals
/// that are perpendicular in exact arithmetic, which a lattice makes exactly: on the square
/// droplet's edge, the particle three spacings from a corner has an x-symmetric neighbourhood
/// (its normal's x component is 0 to round-off), and with the bare sign a particle of the
/// adjacent edge and its mirror image took it into their `geometric-fit` stencils differently
/// (a 15 % difference of curvature between mirror images, and a net force on a symmetric
/// droplet). On a surface off the lattice an n_i . n_j within 1e-9 of 0 is as rare as any
/// other value, so the margin changes nothing there.
pub const SAME_FACE_MIN: f64 = 1e-9;

/// Whether unit Eq. (8) normals `ni` and `nj` are on the same face: n_i . n_j >
/// [`SAME_FACE_MIN`] (the face test of Eq. 22's sides and of `geometric-fit`'s stencil).
#[inline]
pub fn same_face(ni: Vec2, nj: Vec2) -> bool {
    ni.dot(&nj) > SAME_FACE_MIN
}

/// A surface neighbour with |n_i^T . r_ji| <= `SIDE_TIE` |r_ji| lies on i's normal line and is
/// on neither side of Eq. (22) (module doc): a relative 1e-9, far above the round-off of a
/// symmetric scene and far below any tangential offset of a neighbour off the line.
pub const SIDE_TIE: f64 = 1e-9;

/// Visits the surface neighbours j of i within `radius` that are on i's face and off its
/// normal line (module doc), with `true` for F1 (the tangent's side). `normals` are the unit
/// Eq. (8) normals of every particle; a zero normal of i visits nothing.
#[inline]
pub fn for_each_side(
    i: usize,
    pos: &[Vec2],
    neighbours: &NeighbourList,
    class: &[SurfaceClass],
    normals: &[Vec2],
    radius: f64,
    mut f: impl FnMut(usize, bool),
) {
    let ni = normals[i];
    let t = tangent(ni);
    let ri = pos[i];
    let r2 = radius * radius;
    for &j in neighbours.of(i) {
        let j = j as usize;
        if class[j] != SurfaceClass::Surface || !same_face(ni, normals[j]) {
            continue;
        }
        let d = pos[j] - ri;
        let d2 = d.norm_squared();
        if d2 >= r2 {
            continue;
        }
        let along = t.dot(&d);
        if along * along <= SIDE_TIE * SIDE_TIE * d2 {
            continue;
        }
        f(j, along > 0.0);
    }
}

/// Eqs. (22)-(23) for particle i with the unit Eq. (8) normals `normals` (a zero normal of i:
/// empty sides).
pub fn sides(
    i: usize,
    pos: &[Vec2],
    neighbours: &NeighbourList,
    class: &[SurfaceClass],
    normals: &[Vec2],
    radius: f64,
) -> Sides {
    let mut s = Sides::default();
    for_each_side(i, pos, neighbours, class, normals, radius, |j, first| {
        if first {
            s.p1 += pos[j];
            s.n1 += 1;
        } else {
            s.p2 += pos[j];
            s.n2 += 1;
        }
    });
    if s.n1 > 0 {
        s.p1 /= s.n1 as f64;
    }
    if s.n2 > 0 {
        s.p2 /= s.n2 as f64;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::CellList;

    /// A row of surface particles at x = -3..3 (spacing 1) on y = 0, an inner particle below i.
    fn row() -> (Vec<Vec2>, Vec<SurfaceClass>, NeighbourList) {
        let mut pos: Vec<Vec2> = (-3..=3).map(|k| Vec2::new(k as f64, 0.0)).collect();
        let mut class = vec![SurfaceClass::Surface; pos.len()];
        pos.push(Vec2::new(0.0, -1.0));
        class.push(SurfaceClass::Inner);
        let mut list = NeighbourList::default();
        CellList::new().build(&pos, 3.5, &mut list);
        (pos, class, list)
    }

    /// The (j, side) pairs `for_each_side` visits, sorted.
    fn visits(
        i: usize,
        pos: &[Vec2],
        list: &NeighbourList,
        class: &[SurfaceClass],
        normals: &[Vec2],
        radius: f64,
    ) -> Vec<(usize, bool)> {
        let mut seen = Vec::new();
        for_each_side(i, pos, list, class, normals, radius, |j, first| {
            seen.push((j, first));
        });
        seen.sort_unstable();
        seen
    }

    #[test]
    fn the_tangent_is_the_normal_turned_by_plus_90_degrees() {
        assert_eq!(tangent(Vec2::new(0.0, -1.0)), Vec2::new(1.0, 0.0));
        assert_eq!(tangent(Vec2::new(0.6, 0.8)), Vec2::new(-0.8, 0.6));
    }

    #[test]
    fn eq22_splits_the_surface_neighbours_by_the_tangent_within_the_radius() {
        let (pos, class, list) = row();
        let i = 3; // at the origin
        let n = Vec2::new(0.0, -1.0); // inward: the liquid is below
        let down = vec![n; pos.len()];
        // Radius 2.5: x = +1, +2 on the tangent's side (F1), x = -1, -2 on the other; the inner
        // particle below and the surface particles at |x| = 3 are left out.
        let s = sides(i, &pos, &list, &class, &down, 2.5);
        assert_eq!((s.n1, s.n2), (2, 2));
        assert_eq!(s.p1, Vec2::new(1.5, 0.0));
        assert_eq!(s.p2, Vec2::new(-1.5, 0.0));
        assert!(s.complete());
        // A neighbour exactly at the radius is outside it.
        let s = sides(i, &pos, &list, &class, &down, 2.0);
        assert_eq!((s.n1, s.n2), (1, 1));
        assert_eq!((s.p1, s.p2), (Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.0)));
        // The opposite normal swaps the sides.
        let s = sides(i, &pos, &list, &class, &vec![-n; pos.len()], 2.5);
        assert_eq!((s.p1, s.p2), (Vec2::new(-1.5, 0.0), Vec2::new(1.5, 0.0)));
        // At the end of the row one side is empty; without a normal both are.
        let s = sides(0, &pos, &list, &class, &down, 2.5);
        assert_eq!((s.n1, s.n2), (2, 0));
        assert_eq!(s.p1, Vec2::new(-1.5, 0.0));
        assert!(!s.complete());
        let s = sides(6, &pos, &list, &class, &down, 2.5);
        assert_eq!((s.n1, s.n2), (0, 2));
        assert!(!s.complete());
        let mut none = down.clone();
        none[i] = Vec2::zeros();
        assert_eq!(sides(i, &pos, &list, &class, &none, 2.5), Sides::default());
        assert!(visits(i, &pos, &list, &class, &none, 2.5).is_empty());
        assert!(!Sides::default().complete());
    }

    #[test]
    fn for_each_side_visits_each_surface_neighbour_once() {
        let (pos, class, list) = row();
        let down = vec![Vec2::new(0.0, -1.0); pos.len()];
        assert_eq!(
            visits(3, &pos, &list, &class, &down, 3.5),
            [
                (0, false),
                (1, false),
                (2, false),
                (4, true),
                (5, true),
                (6, true)
            ]
        );
    }

    /// A film two particles thick (rows y = 0 and y = -1, x = -3..3, every particle on the
    /// surface): the particles of the lower face, inward normal +y, are surface neighbours of
    /// the upper face's particles (normal -y) within the radius, and are on neither side of
    /// them; a normal that is not quite opposite (n_i . n_j = 0.8) is the same face.
    #[test]
    fn the_other_face_of_a_film_is_on_neither_side() {
        let upper: Vec<Vec2> = (-3..=3).map(|k| Vec2::new(k as f64, 0.0)).collect();
        let mut pos = upper.clone();
        pos.extend(upper.iter().map(|p| p - Vec2::new(0.0, 1.0)));
        let class = vec![SurfaceClass::Surface; pos.len()];
        let mut list = NeighbourList::default();
        CellList::new().build(&pos, 3.5, &mut list);
        let mut normals = vec![Vec2::new(0.0, -1.0); 7];
        normals.extend(vec![Vec2::new(0.0, 1.0); 7]);
        let s = sides(3, &pos, &list, &class, &normals, 2.5);
        assert_eq!((s.n1, s.n2), (2, 2));
        assert_eq!((s.p1, s.p2), (Vec2::new(1.5, 0.0), Vec2::new(-1.5, 0.0)));
        // The lower face sees the upper one the same way.
        let s = sides(10, &pos, &list, &class, &normals, 2.5);
        assert_eq!((s.n1, s.n2), (2, 2));
        assert_eq!(s.p1.y, -1.0);
        assert_eq!(s.p2.y, -1.0);
        // Perpendicular normals (n_i . n_j = 0 exactly) are on neither face; 0.8 is the same.
        for (nj, counted) in [(Vec2::new(1.0, 0.0), false), (Vec2::new(0.6, -0.8), true)] {
            let mut turned = normals.clone();
            turned[11] = nj; // (1, -1), below and beside i = 3
            let seen = visits(3, &pos, &list, &class, &turned, 2.5);
            assert_eq!(
                seen.contains(&(11, true)),
                counted,
                "n_j = {nj:?}: {seen:?}"
            );
        }
    }

    /// A surface neighbour on i's normal line is on neither side, whatever the round-off sign
    /// of its tangential position; one off the line by a relative 1e-6 is on its side.
    #[test]
    fn a_neighbour_on_the_normal_line_is_on_neither_side() {
        let (mut pos, mut class, _) = row();
        // The inner particle below i becomes a surface particle on i's face (a filament
        // along the normal).
        class[7] = SurfaceClass::Surface;
        let mut list = NeighbourList::default();
        for (tilt, expect) in [
            (0.0, None),
            (1e-13, None),
            (-1e-13, None),
            (1e-6, Some(true)),
            (-1e-6, Some(false)),
        ] {
            pos[7] = Vec2::new(tilt, -1.0);
            CellList::new().build(&pos, 3.5, &mut list);
            let down = vec![Vec2::new(0.0, -1.0); pos.len()];
            let seen = visits(3, &pos, &list, &class, &down, 2.5);
            let side = seen.iter().find(|v| v.0 == 7).map(|v| v.1);
            assert_eq!(side, expect, "x offset {tilt}: {seen:?}");
            // The row's own split is unchanged.
            assert_eq!(seen.iter().filter(|v| v.0 != 7).count(), 4);
        }
    }
}
