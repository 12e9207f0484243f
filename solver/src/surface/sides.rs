//! Eqs. (21)-(23): the two sides of a surface particle.
//!
//! The tangent n_i^T of Eq. (21) is perpendicular to the Eq. (8) normal n_i. The paper writes
//! the classification of Eq. (22) with n_i^*, which is not known at that step (it is the result
//! of Eq. 24); what separates the two sides is the tangent, so neighbouring surface particle j
//! is in F1 when n_i^T . (r_j - r_i) > 0 and in F2 otherwise. Eq. (23) replaces each side by the
//! mean position of its particles (the paper uses a uniform particle size, so a plain mean).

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

/// Visits the surface neighbours j of i within `radius`, with `true` for F1 (tangent side).
#[inline]
pub fn for_each_side(
    i: usize,
    pos: &[Vec2],
    neighbours: &NeighbourList,
    class: &[SurfaceClass],
    normal: Vec2,
    radius: f64,
    mut f: impl FnMut(usize, bool),
) {
    let t = tangent(normal);
    let ri = pos[i];
    let r2 = radius * radius;
    for &j in neighbours.of(i) {
        let j = j as usize;
        if class[j] != SurfaceClass::Surface {
            continue;
        }
        let d = pos[j] - ri;
        if d.norm_squared() >= r2 {
            continue;
        }
        f(j, t.dot(&d) > 0.0);
    }
}

/// Eqs. (22)-(23) for particle i with unit normal `normal` (zero normal: empty sides).
pub fn sides(
    i: usize,
    pos: &[Vec2],
    neighbours: &NeighbourList,
    class: &[SurfaceClass],
    normal: Vec2,
    radius: f64,
) -> Sides {
    let mut s = Sides::default();
    if normal == Vec2::zeros() {
        return s;
    }
    for_each_side(i, pos, neighbours, class, normal, radius, |j, first| {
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
        // Radius 2.5: x = +1, +2 on the tangent's side (F1), x = -1, -2 on the other; the inner
        // particle below and the surface particles at |x| = 3 are left out.
        let s = sides(i, &pos, &list, &class, n, 2.5);
        assert_eq!((s.n1, s.n2), (2, 2));
        assert_eq!(s.p1, Vec2::new(1.5, 0.0));
        assert_eq!(s.p2, Vec2::new(-1.5, 0.0));
        assert!(s.complete());
        // A neighbour exactly at the radius is outside it.
        let s = sides(i, &pos, &list, &class, n, 2.0);
        assert_eq!((s.n1, s.n2), (1, 1));
        assert_eq!((s.p1, s.p2), (Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.0)));
        // The opposite normal swaps the sides.
        let s = sides(i, &pos, &list, &class, -n, 2.5);
        assert_eq!((s.p1, s.p2), (Vec2::new(-1.5, 0.0), Vec2::new(1.5, 0.0)));
        // At the end of the row one side is empty; without a normal both are.
        let s = sides(0, &pos, &list, &class, n, 2.5);
        assert_eq!((s.n1, s.n2), (2, 0));
        assert_eq!(s.p1, Vec2::new(-1.5, 0.0));
        assert!(!s.complete());
        let s = sides(6, &pos, &list, &class, n, 2.5);
        assert_eq!((s.n1, s.n2), (0, 2));
        assert!(!s.complete());
        assert_eq!(
            sides(i, &pos, &list, &class, Vec2::zeros(), 2.5),
            Sides::default()
        );
        assert!(!Sides::default().complete());
    }

    #[test]
    fn for_each_side_visits_each_surface_neighbour_once() {
        let (pos, class, list) = row();
        let mut seen = Vec::new();
        for_each_side(
            3,
            &pos,
            &list,
            &class,
            Vec2::new(0.0, -1.0),
            3.5,
            |j, first| {
                seen.push((j, first));
            },
        );
        seen.sort_unstable();
        assert_eq!(
            seen,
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
}
