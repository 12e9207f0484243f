//! Slabs of material at rest, the scene of the thermal verification cases (`conduction-flux`,
//! `stefan-melting`, `moving-source`).
//!
//! The material fills x in [0, W], y in [-D, 0] on a square lattice of spacing dx (particle
//! centres at (i + 1/2) dx, so the volumes tile the slab and its top is y = 0). It does not
//! flow: no gravity, no viscosity, rho = rho0 everywhere, so p = 0 and u = 0 stay exact and
//! only heat transfer acts (the liquid of a phase change stays at rest too).
//!
//! Boundaries, each a choice of the layout:
//! - **mirror sides**: three columns of walls beyond a side copy the temperature of the
//!   material columns they mirror ([`meltsph::Particles::set_mirror`]): a plane of symmetry,
//!   so a strip a few columns wide is a slab of infinite width, and a Gaussian beam centred on
//!   x = 0 needs only the half x > 0;
//! - **held top**: three layers of Dirichlet walls above y = 0 holding T_w (the held surface
//!   of the Stefan problem and of the `temperature` top condition), either the paper's walls at
//!   T_w ([`HeldWalls::Layers`]) or image walls ([`HeldWalls::Image`]);
//! - everything else is the adiabatic free boundary of the truncated kernel (no walls).
//!
//! **The 2D convention** (used alike for mass, laser power and losses, so that the energy
//! audit closes): every quantity is per metre of depth out of the plane. A particle's mass
//! is rho dx^2 x 1 m, the laser column of width w receives its intensity times w x 1 m, a
//! surface loss acts over an area dx x 1 m, and the audit's energies are in J/m.

use meltsph::geometry::lattice_block;
use meltsph::phase::{PhaseChange, initial_kind};
use meltsph::{Kind, Particles, Simulation, Vec2};
use serde::{Deserialize, Serialize};

use crate::vtk::Snapshot;

/// Layers of walls at a held boundary, and columns of mirror walls at a side: the support of
/// the kernel at h = 1.5 dx is 2h = 3 dx.
pub const WALL_LAYERS: usize = 3;

/// How the walls of a held top hold its temperature T_w.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeldWalls {
    /// The paper's Dirichlet boundary (Section 6 of [ZKB25]): three layers of walls at T_w. A
    /// wall holds T_w at its centre, so the held surface is the first layer's centres, dx/2
    /// above the material's top: a first-order offset.
    Layers,
    /// Image walls ([`meltsph::Particles::set_image`]): each wall is at 2 T_w - T of the
    /// material particle it mirrors across y = 0 (point-reflected in the corners above a
    /// mirror side), so the field is T_w on y = 0 to second order.
    Image,
}

impl HeldWalls {
    /// The names, as `--set` takes them.
    pub const NAMES: &'static [&'static str] = &["layers", "image"];
    /// Both kinds.
    pub const ALL: [Self; 2] = [Self::Layers, Self::Image];
    /// The name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// The layout of a slab.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabLayout {
    /// Particle spacing dx (m).
    pub dx: f64,
    /// Columns of material (W = columns dx).
    pub columns: usize,
    /// Rows of material (D = rows dx).
    pub rows: usize,
    /// Mirror walls beyond x = 0.
    pub mirror_left: bool,
    /// Mirror walls beyond x = W.
    pub mirror_right: bool,
    /// Dirichlet walls holding this temperature (K) above y = 0.
    pub held_top: Option<f64>,
    /// How the walls of the held top hold it.
    pub held_walls: HeldWalls,
}

impl SlabLayout {
    /// Width W (m).
    pub fn width(&self) -> f64 {
        self.columns as f64 * self.dx
    }

    /// Depth D (m).
    pub fn depth(&self) -> f64 {
        self.rows as f64 * self.dx
    }

    /// Particles of the scene, walls included; saturating at `usize::MAX` (a layout from
    /// absurd parameters, which the particle limit then refuses, must not wrap round to a small
    /// count).
    pub fn particle_count(&self) -> usize {
        let sides = usize::from(self.mirror_left) + usize::from(self.mirror_right);
        let material = self.columns.saturating_mul(self.rows);
        let mirrors = (sides * WALL_LAYERS).saturating_mul(self.rows);
        let top = self.held_top.map_or(0, |_| {
            WALL_LAYERS.saturating_mul(self.columns.saturating_add(sides * WALL_LAYERS))
        });
        material.saturating_add(mirrors).saturating_add(top)
    }

    /// The particles: material first (index = row-major lattice order, top row last), at
    /// `t0` and density `rho`, solid where `phase` says so; then the held top; then the
    /// mirrors. Every particle carries the temperature field.
    pub fn build(&self, rho: f64, t0: f64, phase: Option<&PhaseChange>) -> Particles {
        let dx = self.dx;
        let (w, d) = (self.width(), self.depth());
        let mass = rho * dx * dx;
        let mut p = Particles::new();
        let kind = initial_kind(phase, t0);
        for x in lattice_block(Vec2::new(0.0, -d), Vec2::new(w, 0.0), dx) {
            p.push(kind, x, Vec2::zeros(), rho, mass);
        }
        let material = p.len();
        p.enable_temperature(t0);
        if let Some(tw) = self.held_top {
            let lo = if self.mirror_left {
                -(WALL_LAYERS as f64) * dx
            } else {
                0.0
            };
            let hi = if self.mirror_right {
                w + WALL_LAYERS as f64 * dx
            } else {
                w
            };
            let top = WALL_LAYERS as f64 * dx;
            for x in lattice_block(Vec2::new(lo, 0.0), Vec2::new(hi, top), dx) {
                let k = p.push(Kind::Wall, x, Vec2::zeros(), rho, mass);
                p.temperature.as_mut().expect("enabled")[k] = tw;
                if self.held_walls == HeldWalls::Image {
                    p.set_image(k, self.image_partner(x), tw);
                }
            }
            p.set_dirichlet(|x| x.y > 0.0);
        }
        let reach = WALL_LAYERS as f64 * dx;
        for (on, edge, side) in [(self.mirror_left, 0.0, -1.0), (self.mirror_right, w, 1.0)] {
            if !on {
                continue;
            }
            for i in 0..material {
                let x = p.pos[i];
                let dist = (x.x - edge).abs();
                if dist < reach {
                    let image = Vec2::new(edge + side * dist, x.y);
                    let wall = p.push(Kind::Wall, image, Vec2::zeros(), rho, mass);
                    p.temperature.as_mut().expect("enabled")[wall] = t0;
                    p.set_mirror(wall, i);
                }
            }
        }
        p
    }

    /// The index of the material particle a top wall at `x` mirrors: reflected across y = 0,
    /// and across the side it lies beyond (a corner above a mirror side).
    fn image_partner(&self, x: Vec2) -> usize {
        let w = self.width();
        let rx = if x.x < 0.0 {
            -x.x
        } else if x.x > w {
            2.0 * w - x.x
        } else {
            x.x
        };
        let col = ((rx / self.dx).floor() as usize).min(self.columns - 1);
        let row_from_top = ((x.y / self.dx).floor() as usize).min(self.rows - 1);
        // Row-major from the bottom row.
        (self.rows - 1 - row_from_top) * self.columns + col
    }
}

/// (depth below y = 0, T) of the material particles of the column whose centre is nearest
/// `x`, from the top down.
pub fn column(p: &Particles, x: f64, dx: f64) -> Vec<(f64, f64)> {
    let t = p.temperature.as_deref().expect("a thermal scene");
    let mut out: Vec<(f64, f64)> = (0..p.len())
        .filter(|&i| p.kind[i].is_material() && (p.pos[i].x - x).abs() < 0.5 * dx)
        .map(|i| (-p.pos[i].y, t[i]))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The depth at which T first falls below `level` down a column of (depth, T) sorted from the
/// top, linear between the particle centres (None when it does not cross between two of them).
pub fn crossing_depth(column: impl IntoIterator<Item = (f64, f64)>, level: f64) -> Option<f64> {
    let mut points = column.into_iter();
    let mut upper = points.next()?;
    for lower in points {
        let ((d0, t0), (d1, t1)) = (upper, lower);
        if t0 >= level && t1 < level {
            return Some(d0 + (d1 - d0) * (t0 - level) / (t0 - t1));
        }
        upper = lower;
    }
    None
}

/// (x, T) of the top row of material (centres at depth dx/2), by x.
pub fn top_row(p: &Particles, dx: f64) -> Vec<(f64, f64)> {
    let t = p.temperature.as_deref().expect("a thermal scene");
    let mut row: Vec<(f64, f64)> = (0..p.len())
        .filter(|&i| p.kind[i].is_material() && (p.pos[i].y + 0.5 * dx).abs() < 0.25 * dx)
        .map(|i| (p.pos[i].x, t[i]))
        .collect();
    row.sort_by(|a, b| a.0.total_cmp(&b.0));
    row
}

/// The depth below y = 0 of the centre of the deepest material particle that has ever
/// reached the melting temperature (0 when none has): the melt depth of Figs. 12 and 18.
pub fn melt_depth(p: &Particles, phase: &PhaseChange) -> f64 {
    let Some(max_t) = p.max_temperature.as_deref() else {
        return 0.0;
    };
    (0..p.len())
        .filter(|&i| p.kind[i].is_material() && phase.ever_melted(max_t[i]))
        .map(|i| -p.pos[i].y)
        .fold(0.0, f64::max)
}

/// The melted thickness of a column (m): dx times the sum of the liquid fractions of its
/// particles, the depth the melt would fill if it were gathered at the top. It moves
/// continuously with the front, also when the band is narrower than the spacing (each
/// particle's fraction grows as it takes its latent heat), where the depth of the deepest
/// melted particle moves in steps of dx.
pub fn liquid_depth(p: &Particles, phase: &PhaseChange, x: f64, dx: f64) -> f64 {
    column(p, x, dx)
        .iter()
        .map(|&(_, t)| phase.liquid_fraction(t))
        .sum::<f64>()
        * dx
}

/// The thermal arrays of a VTK snapshot (beyond `temperature_K` and `max_temperature_K` of
/// [`Snapshot::of_particles`]): `phase` (0 solid, 1 mushy, 2 liquid; walls -1), `ever_melted`
/// (with a phase change) and `absorbed_power_W_per_m` (the laser grid's last evaluation).
pub fn thermal_fields(sim: &Simulation, snap: &mut Snapshot) {
    let p = sim.particles();
    if let (Some(ph), Some(t)) = (&sim.physics().phase, p.temperature.as_deref()) {
        let phase: Vec<i32> = (0..p.len())
            .map(|i| {
                if p.kind[i].is_material() {
                    i32::from(ph.phase_index(t[i]))
                } else {
                    -1
                }
            })
            .collect();
        snap.integer("phase", &phase);
        let max_t = p.max_temperature.as_deref().unwrap_or(t);
        let melted: Vec<bool> = (0..p.len())
            .map(|i| p.kind[i].is_material() && ph.ever_melted(max_t[i]))
            .collect();
        snap.flag("ever_melted", &melted);
    }
    if let Some(h) = sim.heat() {
        snap.scalar(
            "absorbed_power_W_per_m",
            &h.absorption.per_particle(p.len()),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_counts_what_it_builds() {
        for (ml, mr, top) in [
            (false, false, None),
            (true, true, None),
            (true, false, Some(400.0)),
        ] {
            let l = SlabLayout {
                dx: 1e-6,
                columns: 7,
                rows: 5,
                mirror_left: ml,
                mirror_right: mr,
                held_top: top,
                held_walls: HeldWalls::Layers,
            };
            let p = l.build(4000.0, 300.0, None);
            assert_eq!(p.len(), l.particle_count());
            assert_eq!(p.count(Kind::Fluid), 35);
            // The material's volumes tile [0, W] x [-D, 0].
            let (lo, hi) = p.pos[..35].iter().fold(
                (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY)),
                |(lo, hi), x| (lo.inf(x), hi.sup(x)),
            );
            assert!((lo - Vec2::new(0.5e-6, -4.5e-6)).norm() < 1e-15);
            assert!((hi - Vec2::new(6.5e-6, -0.5e-6)).norm() < 1e-15);
            let held = (0..p.len()).filter(|&i| p.is_dirichlet(i)).count();
            let mirrors = p
                .mirror
                .as_ref()
                .map_or(0, |m| m.iter().filter(|&&k| k != u32::MAX).count());
            assert_eq!(mirrors, 15 * (usize::from(ml) + usize::from(mr)));
            assert_eq!(held - mirrors, if top.is_some() { 3 * (7 + 3) } else { 0 });
        }
    }

    #[test]
    fn image_walls_mirror_the_material_across_the_top_and_the_sides() {
        let l = SlabLayout {
            dx: 1.0,
            columns: 4,
            rows: 5,
            mirror_left: true,
            mirror_right: false,
            held_top: Some(800.0),
            held_walls: HeldWalls::Image,
        };
        let p = l.build(1.0, 300.0, None);
        let (mirror, held) = (p.mirror.as_ref().unwrap(), p.image_held.as_ref().unwrap());
        let index = p.index_of_id();
        let mut images = 0;
        for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Wall) {
            let x = p.pos[i];
            let partner = p.pos[index[mirror[i] as usize]];
            if x.y > 0.0 {
                // Every top wall, corners included, is the point mirrored across y = 0 (and
                // across x = 0 beyond the left side), held at 800 K.
                images += 1;
                assert_eq!(held[i], 800.0);
                assert_eq!(partner, Vec2::new(x.x.abs(), -x.y), "{x:?}");
            } else {
                assert!(held[i].is_nan());
                assert_eq!(partner, Vec2::new(-x.x, x.y));
            }
        }
        assert_eq!(images, 3 * (4 + 3));
    }

    #[test]
    fn the_liquid_depth_sums_the_fractions() {
        let l = SlabLayout {
            dx: 1.0,
            columns: 1,
            rows: 4,
            mirror_left: false,
            mirror_right: false,
            held_top: None,
            held_walls: HeldWalls::Layers,
        };
        let mut p = l.build(1.0, 0.0, None);
        let ph = PhaseChange::new(10.0, 2.0, 1.0);
        // Top down: liquid, liquid, half melted, solid.
        for (i, t) in [(3, 20.0), (2, 12.0), (1, 10.0), (0, 5.0)] {
            p.temperature.as_mut().unwrap()[i] = t;
        }
        assert!((liquid_depth(&p, &ph, 0.5, 1.0) - 2.5).abs() < 1e-15);
        p.max_temperature = p.temperature.clone();
        assert_eq!(melt_depth(&p, &ph), 2.5);
    }
}
