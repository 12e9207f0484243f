//! Builders for the particle layouts of the scenes: lattice blocks, discs and wall layers.
//!
//! Particles sit at the centres of the cells of a square lattice of spacing dx, so a block
//! [x0, x1] x [y0, y1] holds round((x1 - x0)/dx) x round((y1 - y0)/dx) particles whose
//! volumes (dx^2 each) tile it exactly.

use crate::Vec2;

/// Centres of the lattice cells of spacing `dx` that tile the box `[lo, hi]`.
pub fn lattice_block(lo: Vec2, hi: Vec2, dx: f64) -> Vec<Vec2> {
    let nx = ((hi.x - lo.x) / dx).round().max(0.0) as usize;
    let ny = ((hi.y - lo.y) / dx).round().max(0.0) as usize;
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            out.push(Vec2::new(
                lo.x + (i as f64 + 0.5) * dx,
                lo.y + (j as f64 + 0.5) * dx,
            ));
        }
    }
    out
}

/// Wall particles: `layers` lattice layers of spacing `dx` outside the box `[lo, hi]`, on
/// its left, right and bottom sides (and top unless `open_top`), corners included.
pub fn tank_walls(lo: Vec2, hi: Vec2, dx: f64, layers: usize, open_top: bool) -> Vec<Vec2> {
    let t = layers as f64 * dx;
    let top = if open_top { hi.y } else { hi.y + t };
    let outer = lattice_block(Vec2::new(lo.x - t, lo.y - t), Vec2::new(hi.x + t, top), dx);
    let eps = 1e-9 * dx;
    let inside =
        |p: &Vec2| p.x > lo.x + eps && p.x < hi.x - eps && p.y > lo.y + eps && p.y < hi.y - eps;
    outer.into_iter().filter(|p| !inside(p)).collect()
}

/// The n x n lattice nodes of spacing `dx` centred on the origin, row by row from the lower
/// left, exactly mirror-symmetric in x and in y: each coordinate is the integer 2k - (n - 1)
/// times dx / 2, and k (dx / 2) and -k (dx / 2) are exact negatives. (`i dx - (n - 1) dx / 2`
/// rounds differently for i and n - 1 - i: a 10^-18 m asymmetry at 0.25 mm, which the paper's
/// geometric scheme turned into a net momentum; stress-low-viscosity README.)
pub fn centred_lattice_square(n: usize, dx: f64) -> Vec<Vec2> {
    let (n, h) = (n as i64, 0.5 * dx);
    (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .map(|(i, j)| Vec2::new((2 * i - (n - 1)) as f64 * h, (2 * j - (n - 1)) as f64 * h))
        .collect()
}

/// Lattice points (spacing `dx`, one point at `centre`) inside the disc of radius `radius`.
pub fn lattice_disc(centre: Vec2, radius: f64, dx: f64) -> Vec<Vec2> {
    let n = (radius / dx).ceil() as i64 + 1;
    let mut out = Vec::new();
    for j in -n..=n {
        for i in -n..=n {
            let p = Vec2::new(i as f64 * dx, j as f64 * dx);
            if p.norm() <= radius {
                out.push(centre + p);
            }
        }
    }
    out
}

/// [`lattice_disc`] with each point moved by an offset uniform in [-spread/2, spread/2) in x and
/// in y, from a fixed linear congruential sequence: the same points on every call (tests of a
/// support without the lattice's symmetry).
#[cfg(test)]
pub(crate) fn jittered_lattice_disc(centre: Vec2, radius: f64, dx: f64, spread: f64) -> Vec<Vec2> {
    let mut s = 12345u64;
    let mut unit = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    lattice_disc(centre, radius, dx)
        .into_iter()
        .map(|x| x + Vec2::new(unit(), unit()) * spread)
        .collect()
}

/// A disc of concentric rings: radii `radius - k dx` (k = 0, 1, ... while above dx/2), ring k
/// holding round(2 pi r_k / dx) particles at equal angles from angle 0 (spacing about dx along
/// the arc and between rings, so every particle carries about dx^2), and one particle at the
/// centre. The particle centres of the outer ring lie on the circle of radius `radius`, so the
/// particles' volumes fill the disc of radius `radius + dx/2`. The outer ring comes first:
/// `out[..n_outer]` with `n_outer = round(2 pi radius / dx)`.
pub fn ring_disc(centre: Vec2, radius: f64, dx: f64) -> Vec<Vec2> {
    let mut out = Vec::new();
    let mut k = 0;
    loop {
        let r = radius - k as f64 * dx;
        if r <= 0.5 * dx {
            break;
        }
        let n = ((2.0 * std::f64::consts::PI * r / dx).round() as usize).max(1);
        for m in 0..n {
            let a = 2.0 * std::f64::consts::PI * m as f64 / n as f64;
            out.push(centre + Vec2::new(a.cos(), a.sin()) * r);
        }
        k += 1;
    }
    out.push(centre);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_tiles_its_box() {
        let b = lattice_block(Vec2::new(0.0, 0.0), Vec2::new(1.0, 2.0), 0.1);
        assert_eq!(b.len(), 200);
        assert!((b[0] - Vec2::new(0.05, 0.05)).norm() < 1e-12);
    }

    #[test]
    fn walls_surround_the_box_without_overlap() {
        let (lo, hi, dx) = (Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.5), 0.1);
        let closed = tank_walls(lo, hi, dx, 3, false);
        // (10 + 6) x (5 + 6) - 10 x 5
        assert_eq!(closed.len(), 16 * 11 - 50);
        let open = tank_walls(lo, hi, dx, 3, true);
        // (10 + 6) x (5 + 3) - 10 x 5
        assert_eq!(open.len(), 16 * 8 - 50);
        for p in &open {
            assert!(!(p.x > 0.0 && p.x < 1.0 && p.y > 0.0 && p.y < 0.5));
            assert!(p.y < 0.5);
        }
    }

    #[test]
    fn ring_disc_has_its_outer_ring_first() {
        let (r, dx) = (1.0, 0.1);
        let pts = ring_disc(Vec2::zeros(), r, dx);
        let n0 = (2.0 * std::f64::consts::PI * r / dx).round() as usize;
        for p in &pts[..n0] {
            assert!((p.norm() - r).abs() < 1e-12);
        }
        assert!(pts[n0..].iter().all(|p| p.norm() < r - 0.5 * dx));
        // About one particle per dx^2 of the disc of radius r + dx/2.
        let filled = std::f64::consts::PI * (r + 0.5 * dx).powi(2);
        let ratio = pts.len() as f64 * dx * dx / filled;
        assert!((ratio - 1.0).abs() < 0.05, "{ratio}");
    }
}
