//! Particle storage as a structure of arrays.
//!
//! Every particle has position, velocity, density, pressure, mass, a [`Kind`] and a
//! stable `id` (its index at creation; particles are re-ordered by cell for locality, the id
//! follows them). Fields that only some physics needs (temperature, ...) are `Option`s that
//! are `None` unless a term that reads them is switched on.

use rayon::prelude::*;

use crate::Vec2;

/// What a particle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// A fluid (or meltable material) particle that moves with the flow.
    Fluid,
    /// A fixed wall particle (Adami et al. 2012 boundary: pressure and velocity extrapolated).
    Wall,
}

/// The particle arrays. All vectors have the same length.
#[derive(Clone, Debug, Default, PartialEq)]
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
}

/// Scratch arrays of [`Particles::permute_with`], one per element type.
#[derive(Clone, Debug, Default)]
pub struct PermuteBuffers {
    vec2: Vec<Vec2>,
    real: Vec<f64>,
    kind: Vec<Kind>,
    id: Vec<u32>,
}

impl PermuteBuffers {
    /// Bytes held by the buffers.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        size_of::<Vec2>() * self.vec2.capacity()
            + 8 * self.real.capacity()
            + self.kind.capacity()
            + 4 * self.id.capacity()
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
        i
    }

    /// Adds the temperature field, every particle at `t0` (K).
    pub fn enable_temperature(&mut self, t0: f64) {
        self.temperature = Some(vec![t0; self.len()]);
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
        if let Some(t) = &mut self.temperature {
            apply(t, order, &mut b.real);
        }
    }

    /// Bytes of heap memory the arrays hold.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.pos.capacity() * size_of::<Vec2>() * 2
            + (self.rho.capacity() + self.pressure.capacity() + self.mass.capacity()) * 8
            + self.kind.capacity()
            + self.id.capacity() * 4
            + self.temperature.as_ref().map_or(0, |t| t.capacity() * 8)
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
        p.permute(&[4, 0, 3, 1, 2]);
        assert_eq!(p.id, vec![4, 0, 3, 1, 2]);
        assert_eq!(p.pos[0].x, 4.0);
        assert_eq!(p.rho[2], 1003.0);
        assert_eq!(p.kind[3], Kind::Wall);
        assert_eq!(p.temperature.as_ref().unwrap()[0], 400.0);
        assert_eq!(p.index_of_id(), vec![1, 3, 4, 2, 0]);
    }
}
