//! Particle storage as a structure of arrays.
//!
//! Every particle has position, velocity, density, pressure, mass, a [`Kind`] and a
//! stable `id` (its index at creation; particles are re-ordered by cell for locality, the id
//! follows them). Fields that only some physics needs (temperature, enthalpy, ...) are
//! `Option`s that are `None` unless a term that reads them is switched on.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Vec2;

/// What a particle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum Kind {
    /// A fluid particle: material that moves with the flow (liquid, or mushy when a phase
    /// change is on).
    Fluid,
    /// A fixed wall particle (Adami et al. 2012 boundary: pressure and velocity extrapolated).
    /// Thermally adiabatic, or a Dirichlet boundary at its own temperature
    /// ([`Particles::dirichlet`]).
    Wall,
    /// Material below the solidus ([`crate::phase`]): fixed in space and, for the liquid, a
    /// wall (its pressure and no-slip velocity extrapolated like a wall's); thermally it is
    /// material: it conducts, absorbs the laser, loses heat, and melts back into `Fluid`.
    Solid,
}

impl Kind {
    /// Material (fluid or solid), as opposed to a wall.
    #[inline]
    pub fn is_material(self) -> bool {
        self != Kind::Wall
    }

    /// Fixed in space (wall or solid): the boundary of the flow.
    #[inline]
    pub fn is_fixed(self) -> bool {
        self != Kind::Fluid
    }
}

/// The particle arrays. All vectors have the same length.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Position r (m).
    pub pos: Vec<Vec2>,
    /// Velocity u (m/s). For walls: the wall's own velocity.
    pub vel: Vec<Vec2>,
    /// Density rho (kg/m^3).
    pub rho: Vec<f64>,
    /// Pressure p (Pa).
    pub pressure: Vec<f64>,
    /// Mass per unit depth m (kg/m): the solver is 2D, every extensive quantity is per metre
    /// of the out-of-plane direction, and the volume V = m / rho is an area (m^2).
    pub mass: Vec<f64>,
    /// Fluid or wall.
    pub kind: Vec<Kind>,
    /// Index at creation; unchanged by re-ordering.
    pub id: Vec<u32>,
    /// Temperature T (K), present only when a thermal term is on.
    pub temperature: Option<Vec<f64>>,
    /// Specific enthalpy h (J/kg) of material particles, the state that heat transfer
    /// integrates (the temperature follows from it, [`crate::thermal::EnthalpyCurve`]);
    /// present when conduction is on (the simulation sets it from the temperature).
    pub enthalpy: Option<Vec<f64>>,
    /// The highest temperature each particle has reached (K), present when a phase change is
    /// on: the melt-pool boundary is where it passed the melting temperature.
    pub max_temperature: Option<Vec<f64>>,
    /// True for the wall particles held at their temperature: a Dirichlet boundary that
    /// conducts (three layers, as the paper's 300 K sides and bottom). Absent, or false: the
    /// wall is adiabatic.
    pub dirichlet: Option<Vec<bool>>,
    /// For Dirichlet walls on a plane of symmetry: the id of the material particle whose
    /// temperature the wall takes at every evaluation of the rates (`u32::MAX`: none). The
    /// pair terms across the plane are then those of the mirrored material, and the plane is
    /// adiabatic to the scheme's accuracy (exactly, for a field uniform along the plane's
    /// normal on a lattice).
    pub mirror: Option<Vec<u32>>,
    /// For mirror walls of a held boundary ([`Particles::set_image`]): the temperature T_b (K)
    /// held on the plane halfway between the wall and its partner. Such a wall takes the
    /// antisymmetric image 2 T_b - T_partner at every evaluation, so that the field is T_b on
    /// the plane to second order (a wall simply held at T_b holds it at its own centre, half a
    /// spacing beyond the plane of the material's volumes). NaN for the mirror walls of a plane
    /// of symmetry (they copy their partner); absent when there are none.
    pub image_held: Option<Vec<f64>>,
}

/// Scratch arrays of [`Particles::permute_with`], one per element type.
#[derive(Clone, Debug, Default)]
pub struct PermuteBuffers {
    vec2: Vec<Vec2>,
    real: Vec<f64>,
    kind: Vec<Kind>,
    id: Vec<u32>,
    flag: Vec<bool>,
}

impl PermuteBuffers {
    /// Bytes held by the buffers.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        size_of::<Vec2>() * self.vec2.capacity()
            + 8 * self.real.capacity()
            + self.kind.capacity()
            + 4 * self.id.capacity()
            + self.flag.capacity()
    }
}

impl Particles {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Number of particles of the given kind.
    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|k| **k == kind).count()
    }

    /// Appends one particle with zero pressure; returns its index.
    pub fn push(&mut self, kind: Kind, pos: Vec2, vel: Vec2, rho: f64, mass: f64) -> usize {
        let i = self.len();
        self.pos.push(pos);
        self.vel.push(vel);
        self.rho.push(rho);
        self.pressure.push(0.0);
        self.mass.push(mass);
        self.kind.push(kind);
        self.id.push(i as u32);
        if let Some(t) = &mut self.temperature {
            t.push(0.0);
        }
        if let Some(h) = &mut self.enthalpy {
            h.push(0.0);
        }
        if let Some(t) = &mut self.max_temperature {
            t.push(0.0);
        }
        if let Some(d) = &mut self.dirichlet {
            d.push(false);
        }
        if let Some(m) = &mut self.mirror {
            m.push(u32::MAX);
        }
        if let Some(h) = &mut self.image_held {
            h.push(f64::NAN);
        }
        i
    }

    /// Adds the temperature field, every particle at `t0` (K).
    pub fn enable_temperature(&mut self, t0: f64) {
        self.temperature = Some(vec![t0; self.len()]);
    }

    /// Marks the wall particles for which `select(position)` holds as Dirichlet boundaries held
    /// at their temperature (the field is added if missing, every other particle adiabatic).
    pub fn set_dirichlet(&mut self, select: impl Fn(Vec2) -> bool) {
        let flags = self
            .dirichlet
            .get_or_insert_with(|| vec![false; self.pos.len()]);
        for (i, f) in flags.iter_mut().enumerate() {
            if self.kind[i] == Kind::Wall && select(self.pos[i]) {
                *f = true;
            }
        }
    }

    /// Makes wall `wall` a mirror of material particle `partner` (indices): a Dirichlet wall
    /// that takes the partner's temperature at every evaluation ([`Particles::mirror`]).
    pub fn set_mirror(&mut self, wall: usize, partner: usize) {
        assert!(
            self.kind[wall] == Kind::Wall && self.kind[partner].is_material(),
            "a mirror is a wall that copies a material particle"
        );
        let n = self.pos.len();
        self.dirichlet.get_or_insert_with(|| vec![false; n])[wall] = true;
        self.mirror.get_or_insert_with(|| vec![u32::MAX; n])[wall] = self.id[partner];
        if let Some(h) = &mut self.image_held {
            h[wall] = f64::NAN;
        }
    }

    /// Makes wall `wall` the antisymmetric image of material particle `partner` about a plane
    /// held at `held` (K), halfway between them: a Dirichlet wall at 2 held - T_partner at every
    /// evaluation ([`Particles::image_held`]). The held boundary of second order, as Adami et
    /// al. (2012) extrapolate the wall velocity for no-slip.
    pub fn set_image(&mut self, wall: usize, partner: usize, held: f64) {
        self.set_mirror(wall, partner);
        let n = self.pos.len();
        self.image_held.get_or_insert_with(|| vec![f64::NAN; n])[wall] = held;
    }

    /// Whether particle `i` is a Dirichlet wall.
    #[inline]
    pub fn is_dirichlet(&self, i: usize) -> bool {
        self.dirichlet.as_ref().is_some_and(|d| d[i])
    }

    /// Re-orders every array so that new index `k` holds old particle `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        self.permute_with(order, &mut PermuteBuffers::default());
    }

    /// [`permute`](Self::permute) in parallel, through `buffers` (kept by the caller between
    /// calls, so that a re-ordering allocates nothing once they have grown).
    pub fn permute_with(&mut self, order: &[u32], buffers: &mut PermuteBuffers) {
        assert_eq!(order.len(), self.len());
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32], buffer: &mut Vec<T>) {
            buffer.clear();
            buffer.par_extend(order.par_iter().with_min_len(4096).map(|&i| v[i as usize]));
            std::mem::swap(v, buffer);
        }
        let b = buffers;
        apply(&mut self.pos, order, &mut b.vec2);
        apply(&mut self.vel, order, &mut b.vec2);
        apply(&mut self.rho, order, &mut b.real);
        apply(&mut self.pressure, order, &mut b.real);
        apply(&mut self.mass, order, &mut b.real);
        apply(&mut self.kind, order, &mut b.kind);
        apply(&mut self.id, order, &mut b.id);
        for field in [
            &mut self.temperature,
            &mut self.enthalpy,
            &mut self.max_temperature,
        ]
        .into_iter()
        .flatten()
        {
            apply(field, order, &mut b.real);
        }
        if let Some(d) = &mut self.dirichlet {
            apply(d, order, &mut b.flag);
        }
        if let Some(m) = &mut self.mirror {
            apply(m, order, &mut b.id);
        }
        if let Some(h) = &mut self.image_held {
            apply(h, order, &mut b.real);
        }
    }

    /// Bytes of heap memory the arrays hold.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.pos.capacity() * size_of::<Vec2>() * 2
            + (self.rho.capacity() + self.pressure.capacity() + self.mass.capacity()) * 8
            + self.kind.capacity()
            + self.id.capacity() * 4
            + [&self.temperature, &self.enthalpy, &self.max_temperature]
                .iter()
                .map(|f| f.as_ref().map_or(0, |t| t.capacity() * 8))
                .sum::<usize>()
            + self.dirichlet.as_ref().map_or(0, |d| d.capacity())
            + self.mirror.as_ref().map_or(0, |m| 4 * m.capacity())
            + self.image_held.as_ref().map_or(0, |h| 8 * h.capacity())
    }

    /// The index of each id: `index_of_id()[id] = current index`.
    pub fn index_of_id(&self) -> Vec<usize> {
        let mut out = vec![usize::MAX; self.len()];
        for (i, &id) in self.id.iter().enumerate() {
            out[id as usize] = i;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_moves_every_field_and_keeps_ids() {
        let mut p = Particles::new();
        for k in 0..5 {
            let kind = if k % 2 == 0 { Kind::Fluid } else { Kind::Wall };
            p.push(
                kind,
                Vec2::new(k as f64, 0.0),
                Vec2::new(0.0, k as f64),
                1000.0 + k as f64,
                1.0,
            );
        }
        p.enable_temperature(300.0);
        p.temperature.as_mut().unwrap()[4] = 400.0;
        p.enthalpy = Some(vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        p.max_temperature = Some(vec![10.0, 11.0, 12.0, 13.0, 14.0]);
        p.set_dirichlet(|x| x.x == 3.0);
        p.permute(&[4, 0, 3, 1, 2]);
        assert_eq!(p.id, vec![4, 0, 3, 1, 2]);
        assert_eq!(p.pos[0].x, 4.0);
        assert_eq!(p.rho[2], 1003.0);
        assert_eq!(p.kind[3], Kind::Wall);
        assert_eq!(p.temperature.as_ref().unwrap()[0], 400.0);
        assert_eq!(p.enthalpy.as_ref().unwrap()[2], 3.0);
        assert_eq!(p.max_temperature.as_ref().unwrap()[4], 12.0);
        assert_eq!(
            p.dirichlet.as_ref().unwrap(),
            &vec![false, false, true, false, false]
        );
        assert_eq!(p.index_of_id(), vec![1, 3, 4, 2, 0]);
    }
}
