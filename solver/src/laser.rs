//! The laser source of Eqs. (41) and (65), absorbed by a grid of columns.
//!
//! - Eq. (41), a Gaussian pulse of energy E_p, duration tau_p and 1/e^2 radius r_b, as the paper
//!   writes it for the texturing case: I(x, t) = E_p / (tau_p pi r_b^2) exp(-2 (x - x_c)^2 / r_b^2)
//!   for t_0 <= t < t_0 + tau_p;
//! - Eq. (65), a continuous Gaussian beam of power P moving at speed v, as the paper writes it
//!   for LPBF: I(x, t) = 2 P / (pi r_b^2) exp(-2 (x - x_c(t))^2 / r_b^2), x_c(t) = x_0 + v (t - t_0);
//! - a uniform intensity q over the whole grid (a verification source: the flux of
//!   Carslaw & Jaeger's heated half-space).
//!
//! Eq. (41)'s peak is E_p / (tau_p pi r_b^2) = P / (pi r_b^2) with P = E_p / tau_p, half of
//! Eq. (65)'s 2 P / (pi r_b^2) (the usual peak of a 1/e^2 Gaussian of power P). Each is
//! reproduced as written for its case; [`Beam::peak_intensity`] says which.
//!
//! **Absorption by a grid** (Zhong et al. 2024, ref. [16] of the paper: the scheme is cited, not
//! printed; these are our decisions). The line is cut into columns of width w from x_min to
//! x_max. In each column the topmost material particle (fluid or solid, not walls; the highest
//! y, ties to the lower id) takes the column's power alpha A_g <I>, with <I> the intensity
//! averaged over the column and A_g = w x 1 m per unit depth (the convention of
//! [`crate::thermal`]): the column integral of the Gaussian is exact (error functions), so the
//! grid does not change the power however coarse it is. Powder shades what lies below it: the
//! topmost particle of a column is on the powder when powder is above. A column that holds no
//! material particle passes its power to nothing: it is booked as missed, as is the beam
//! outside the grid.
//!
//! **Time.** A rate evaluation is told the interval of time its rate will be applied over
//! (the predictor: [t^n, t^n + dt/2]; the corrector: the whole step [t^n, t^n + dt]) and uses
//! the power averaged over it: the corrector's power times dt is then exactly the energy the
//! beam delivers in the step, wherever the pulse's start and end fall inside it. The moving
//! beam's centre is taken at the middle of the part of the interval it is on.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, SQRT_2};

use crate::particles::Particles;

/// The beam's intensity in space and time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Beam {
    /// Eq. (41): a Gaussian pulse.
    Pulse {
        /// Pulse energy E_p (J).
        energy: f64,
        /// Pulse duration tau_p (s).
        duration: f64,
        /// Start time t_0 (s).
        start: f64,
        /// Beam centre x_c (m).
        centre: f64,
        /// 1/e^2 radius r_b (m).
        radius: f64,
    },
    /// Eq. (65): a continuous Gaussian beam moving at constant speed along +x (or -x for a
    /// negative speed).
    Moving {
        /// Power P (W).
        power: f64,
        /// 1/e^2 radius r_b (m).
        radius: f64,
        /// Time t_0 at which the beam switches on (s).
        start: f64,
        /// Time at which it switches off (s).
        end: f64,
        /// Centre at t_0 (m).
        x0: f64,
        /// Scanning speed v (m/s).
        speed: f64,
    },
    /// A uniform intensity over the whole grid.
    Uniform {
        /// Intensity q (W/m^2).
        intensity: f64,
        /// Switch-on time (s).
        start: f64,
        /// Switch-off time (s).
        end: f64,
    },
}

/// The length of the overlap of [a0, a1] and [b0, b1] (0 if none).
#[inline]
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

/// int_{x0}^{x1} exp(-2 (x - c)^2 / r^2) dx.
#[inline]
fn gaussian_integral(x0: f64, x1: f64, c: f64, r: f64) -> f64 {
    let s = SQRT_2 / r;
    r * (PI / 8.0).sqrt() * (libm::erf(s * (x1 - c)) - libm::erf(s * (x0 - c)))
}

impl Beam {
    /// The peak intensity (W/m^2): E_p / (tau_p pi r_b^2) (Eq. 41), 2 P / (pi r_b^2) (Eq. 65), q.
    pub fn peak_intensity(&self) -> f64 {
        match *self {
            Self::Pulse {
                energy,
                duration,
                radius,
                ..
            } => energy / (duration * PI * radius * radius),
            Self::Moving { power, radius, .. } => 2.0 * power / (PI * radius * radius),
            Self::Uniform { intensity, .. } => intensity,
        }
    }

    /// When the beam is on: [start, end) (s).
    pub fn on_interval(&self) -> (f64, f64) {
        match *self {
            Self::Pulse {
                start, duration, ..
            } => (start, start + duration),
            Self::Moving { start, end, .. } | Self::Uniform { start, end, .. } => (start, end),
        }
    }

    /// The fraction of [t0, t1] the beam is on and the middle of that part (the instant t0
    /// itself when t1 = t0).
    fn on_fraction(&self, t0: f64, t1: f64) -> (f64, f64) {
        let (s, e) = self.on_interval();
        if t1 <= t0 {
            return (if t0 >= s && t0 < e { 1.0 } else { 0.0 }, t0);
        }
        let on = overlap(t0, t1, s, e);
        (on / (t1 - t0), 0.5 * (t0.max(s) + t1.min(e)))
    }

    /// The beam's centre at time `t` (m); none for a uniform beam.
    pub fn centre(&self, t: f64) -> Option<f64> {
        match *self {
            Self::Pulse { centre, .. } => Some(centre),
            Self::Moving {
                x0, speed, start, ..
            } => Some(x0 + speed * (t - start)),
            Self::Uniform { .. } => None,
        }
    }

    /// The intensity integrated over [x0, x1] and averaged over [t0, t1] (W/m per unit depth):
    /// the power the column [x0, x1] receives before absorption.
    pub fn column_power(&self, x0: f64, x1: f64, t0: f64, t1: f64) -> f64 {
        let (fraction, t_mid) = self.on_fraction(t0, t1);
        if fraction == 0.0 {
            return 0.0;
        }
        let spatial = match *self {
            Self::Pulse { radius, .. } | Self::Moving { radius, .. } => {
                let c = self.centre(t_mid).expect("a Gaussian beam has a centre");
                self.peak_intensity() * gaussian_integral(x0, x1, c, radius)
            }
            Self::Uniform { intensity, .. } => intensity * (x1 - x0),
        };
        fraction * spatial
    }
}

/// The columns of the absorption grid: [x_min + c w, x_min + (c + 1) w) for c = 0 .. n.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AbsorptionGrid {
    /// Left end of the grid (m).
    pub x_min: f64,
    /// Column width w (m); the paper's grid is of the particle size.
    pub width: f64,
    /// Number of columns.
    pub columns: usize,
}

impl AbsorptionGrid {
    /// The grid of columns of width `width` that covers [x_min, x_max].
    pub fn covering(x_min: f64, x_max: f64, width: f64) -> Self {
        Self {
            x_min,
            width,
            columns: ((x_max - x_min) / width).ceil().max(1.0) as usize,
        }
    }

    /// The right end of the grid (m).
    pub fn x_max(&self) -> f64 {
        self.x_min + self.columns as f64 * self.width
    }

    /// The column holding `x`, if inside the grid.
    #[inline]
    pub fn column_of(&self, x: f64) -> Option<usize> {
        let c = (x - self.x_min) / self.width;
        if c >= 0.0 && c < self.columns as f64 {
            Some((c as usize).min(self.columns - 1))
        } else {
            None
        }
    }

    /// The ends of column `c` (m).
    pub fn column_ends(&self, c: usize) -> (f64, f64) {
        (
            self.x_min + c as f64 * self.width,
            self.x_min + (c + 1) as f64 * self.width,
        )
    }
}

/// A laser: the beam, the absorption coefficient alpha and the absorption grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Laser {
    /// The beam.
    pub beam: Beam,
    /// Energy absorption coefficient alpha (0.6 for the texturing case, 0.27 for LPBF).
    pub absorptivity: f64,
    /// The grid of columns.
    pub grid: AbsorptionGrid,
}

/// Particles per piece of the parallel search of the topmost particles (a fixed split, so
/// that the result does not depend on the thread count; it would not anyway, the reduction
/// being a maximum under a total order).
const TOP_CHUNK: usize = 4096;

/// The topmost particle of a column: its height, id and index.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Top {
    y: f64,
    id: u32,
    index: u32,
}

impl Top {
    const NONE: Self = Self {
        y: f64::NEG_INFINITY,
        id: u32::MAX,
        index: u32::MAX,
    };

    /// Higher wins; at the same height the lower id.
    #[inline]
    fn better(self, o: Self) -> Self {
        if o.y > self.y || (o.y == self.y && o.id < self.id) {
            o
        } else {
            self
        }
    }
}

/// What the grid absorbed in one evaluation: the particle of each column and its power.
#[derive(Clone, Debug, Default)]
pub struct Absorption {
    /// Per column: the index of the absorbing particle (`u32::MAX` when the column is empty)
    /// and the absorbed power (W/m).
    pub columns: Vec<(u32, f64)>,
    /// Scratch of the parallel search, one row of columns per piece of the particles.
    scratch: Vec<Top>,
}

impl Absorption {
    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        self.columns.capacity() * size_of::<(u32, f64)>()
            + self.scratch.capacity() * size_of::<Top>()
    }

    /// The absorbed power of every particle (W/m), for output: zero except on the columns'
    /// absorbing particles.
    pub fn per_particle(&self, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        for &(i, p) in &self.columns {
            if i != u32::MAX {
                out[i as usize] += p;
            }
        }
        out
    }
}

impl Laser {
    /// Finds the topmost material particle of each column and gives it the column's absorbed
    /// power averaged over [t0, t1]: adds power / m to `rate` (dh/dt, W/kg). Returns the
    /// absorbed and the missed power (W/m, summed over the columns in order).
    pub fn absorb(
        &self,
        p: &Particles,
        t0: f64,
        t1: f64,
        state: &mut Absorption,
        rate: &mut [f64],
    ) -> (f64, f64) {
        let grid = &self.grid;
        let nc = grid.columns;
        let n = p.len();
        let pieces = n.div_ceil(TOP_CHUNK).max(1);
        state.scratch.resize(pieces * nc, Top::NONE);
        state
            .scratch
            .par_chunks_mut(nc)
            .enumerate()
            .for_each(|(k, row)| {
                row.fill(Top::NONE);
                for i in k * TOP_CHUNK..((k + 1) * TOP_CHUNK).min(n) {
                    if !p.kind[i].is_material() {
                        continue;
                    }
                    if let Some(c) = grid.column_of(p.pos[i].x) {
                        let cand = Top {
                            y: p.pos[i].y,
                            id: p.id[i],
                            index: i as u32,
                        };
                        row[c] = row[c].better(cand);
                    }
                }
            });
        state.columns.resize(nc, (u32::MAX, 0.0));
        let scratch = &state.scratch;
        state
            .columns
            .par_iter_mut()
            .enumerate()
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .for_each(|(c, out)| {
                let top = (0..pieces).fold(Top::NONE, |b, k| b.better(scratch[k * nc + c]));
                let (x0, x1) = grid.column_ends(c);
                let power = self.absorptivity * self.beam.column_power(x0, x1, t0, t1);
                *out = (top.index, power);
            });
        // Serial: the scatter into the rates and the sums, in column order.
        let (mut absorbed, mut missed) = (0.0, 0.0);
        for &(i, power) in &state.columns {
            if i == u32::MAX {
                missed += power;
            } else {
                rate[i as usize] += power / p.mass[i as usize];
                absorbed += power;
            }
        }
        // The beam outside the grid (a Gaussian's tails, a beam that has left the domain).
        let total = self.absorptivity * self.beam_power_on_line(t0, t1);
        let on_grid: f64 = state.columns.iter().map(|c| c.1).sum();
        missed += (total - on_grid).max(0.0);
        for c in &mut state.columns {
            if c.0 == u32::MAX {
                c.1 = 0.0;
            }
        }
        (absorbed, missed)
    }

    /// The beam's whole power on the line averaged over [t0, t1] (W/m, before absorption).
    pub fn beam_power_on_line(&self, t0: f64, t1: f64) -> f64 {
        let (fraction, _) = self.beam.on_fraction(t0, t1);
        fraction
            * match self.beam {
                Beam::Pulse { radius, .. } | Beam::Moving { radius, .. } => {
                    self.beam.peak_intensity() * radius * (PI / 2.0).sqrt()
                }
                Beam::Uniform { intensity, .. } => {
                    intensity * self.grid.columns as f64 * self.grid.width
                }
            }
    }

    /// The energy the beam delivers to the line over [t0, t1] (J/m, before absorption).
    pub fn beam_energy(&self, t0: f64, t1: f64) -> f64 {
        if t1 <= t0 {
            return 0.0;
        }
        self.beam_power_on_line(t0, t1) * (t1 - t0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec2;
    use crate::geometry::lattice_block;
    use crate::particles::Kind;

    fn pulse() -> Beam {
        Beam::Pulse {
            energy: 1.574e-3,
            duration: 8.6e-6,
            start: 1e-6,
            centre: 0.0,
            radius: 52.8e-6,
        }
    }

    #[test]
    fn the_peaks_are_as_the_paper_writes_them() {
        let b = pulse();
        let i0 = 1.574e-3 / (8.6e-6 * PI * 52.8e-6 * 52.8e-6);
        assert!((b.peak_intensity() / i0 - 1.0).abs() < 1e-15);
        let m = Beam::Moving {
            power: 200.0,
            radius: 27e-6,
            start: 0.0,
            end: 1.0,
            x0: 0.0,
            speed: 2.0,
        };
        assert!((m.peak_intensity() / (400.0 / (PI * 27e-6 * 27e-6)) - 1.0).abs() < 1e-15);
        assert_eq!(m.centre(1e-4), Some(2e-4));
    }

    #[test]
    fn column_powers_add_up_to_the_beam_and_the_pulse_is_integrated_exactly() {
        let b = pulse();
        let r = 52.8e-6;
        // Columns much narrower and much wider than the beam: the same total.
        for w in [0.37e-6, 5e-6, 40e-6] {
            let grid = AbsorptionGrid::covering(-6.0 * r, 6.0 * r, w);
            let total: f64 = (0..grid.columns)
                .map(|c| {
                    let (x0, x1) = grid.column_ends(c);
                    b.column_power(x0, x1, 2e-6, 3e-6)
                })
                .sum();
            let line = b.peak_intensity() * r * (PI / 2.0).sqrt();
            assert!(
                (total / line - 1.0).abs() < 1e-12,
                "w = {w}: {total} vs {line}"
            );
        }
        // A window that holds the pulse's start: the power is the on-fraction of the window.
        let full = b.column_power(-r, r, 2e-6, 3e-6);
        let part = b.column_power(-r, r, 0.75e-6, 1.25e-6);
        assert!((part / full - 0.5).abs() < 1e-14);
        // Windows that tile [0, 20 us] in uneven steps deliver E_p-equivalent energy exactly.
        let mut t = 0.0;
        let mut energy = 0.0;
        let mut k = 0;
        while t < 20e-6 {
            let dt = 0.37e-6 * (1.0 + 0.5 * ((k % 7) as f64 / 7.0));
            energy += b.column_power(-10.0 * r, 10.0 * r, t, t + dt) * dt;
            t += dt;
            k += 1;
        }
        let exact = b.peak_intensity() * r * (PI / 2.0).sqrt() * 8.6e-6;
        assert!((energy / exact - 1.0).abs() < 1e-12, "{energy} vs {exact}");
        // Instantaneous: on during [start, start + duration).
        assert_eq!(b.column_power(-r, r, 0.5e-6, 0.5e-6), 0.0);
        assert!(b.column_power(-r, r, 1.0e-6, 1.0e-6) > 0.0);
        assert_eq!(b.column_power(-r, r, 9.61e-6, 9.61e-6), 0.0);
    }

    #[test]
    fn the_topmost_material_particle_of_each_column_takes_its_power() {
        let dx = 1e-6;
        let mut p = Particles::new();
        for x in lattice_block(Vec2::new(0.0, 0.0), Vec2::new(20.0 * dx, 10.0 * dx), dx) {
            p.push(Kind::Solid, x, Vec2::zeros(), 4420.0, 4420.0 * dx * dx);
        }
        // A wall particle above column 3 does not shade it; a fluid particle above column 5
        // does (powder on the surface).
        p.push(
            Kind::Wall,
            Vec2::new(3.5 * dx, 12.5 * dx),
            Vec2::zeros(),
            4420.0,
            1e-9,
        );
        let grain = p.push(
            Kind::Fluid,
            Vec2::new(5.5 * dx, 14.5 * dx),
            Vec2::zeros(),
            4420.0,
            4420.0 * dx * dx,
        );
        let laser = Laser {
            beam: Beam::Uniform {
                intensity: 1e9,
                start: 0.0,
                end: 1.0,
            },
            absorptivity: 0.5,
            grid: AbsorptionGrid::covering(0.0, 25.0 * dx, dx),
        };
        let mut state = Absorption::default();
        let mut rate = vec![0.0; p.len()];
        let (absorbed, missed) = laser.absorb(&p, 0.0, 1e-6, &mut state, &mut rate);
        let per_column = 0.5 * 1e9 * dx;
        assert!((absorbed / (20.0 * per_column) - 1.0).abs() < 1e-12);
        // Columns 20-24 hold no particle: their power is missed.
        assert!((missed / (5.0 * per_column) - 1.0).abs() < 1e-9);
        for c in 0..20 {
            let top = state.columns[c].0 as usize;
            let expected_y = if c == 5 { 14.5 * dx } else { 9.5 * dx };
            assert_eq!(p.pos[top].y, expected_y, "column {c}");
            assert!((rate[top] * p.mass[top] / per_column - 1.0).abs() < 1e-12);
        }
        assert_eq!(state.columns[5].0 as usize, grain);
        let under_grain = (0..p.len())
            .find(|&i| p.pos[i] == Vec2::new(5.5 * dx, 9.5 * dx))
            .unwrap();
        assert_eq!(rate[under_grain], 0.0);
        assert_eq!(rate.iter().filter(|r| **r != 0.0).count(), 20);
    }
}
