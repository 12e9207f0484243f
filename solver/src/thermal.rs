//! Heat transfer, Eqs. (39)-(40) of the paper, integrated in enthalpy form.
//!
//! Eq. (40) (Cleary & Monaghan 1999, J. Comput. Phys. 148:227, ref. [39]) is
//!
//! c_p,i m_i dT_i/dt = sum_j (m_i m_j / (rho_i rho_j)) (4 k_i k_j / (k_i + k_j))
//!                     ((T_i - T_j) / |r_ij|^2) r_ij . grad_i W_ij + Q_laser - Q_loss,
//!
//! with the harmonic mean of the conductivities, which keeps the flux continuous across a jump
//! of k. Sign: r_ij . grad_i W_ij = r dW/dr < 0, so a particle hotter than its neighbour cools.
//! The pair term is antisymmetric in i and j once multiplied by m_i: the heat one particle
//! gives, its neighbour takes, and conduction conserves energy to round-off. As printed the
//! term has no regularisation eta^2: (r_ij . grad W) / r^2 = (dW/dr) / r stays finite as
//! r -> 0 for the kernels here, so none is needed.
//!
//! **The enthalpy form.** The state is the specific enthalpy h (J/kg), h(T) = int c_p dT, and
//! the left side of Eq. (40) is m_i dh_i/dt: the predictor-corrector of Eqs. (44)-(47) steps h,
//! and T follows from it by inverting h(T) ([`EnthalpyCurve`]). The heat capacity of the
//! mushy band carries the latent heat as L_m / dT (the apparent heat capacity of Tables 3-4);
//! integrated, it is exactly the latent heat. Why not step T with the apparent c_p: a step
//! whose temperature change exceeds the band (a band of 1 K, or a particle under the beam)
//! would jump over it and never take the latent heat. Stepping h, a particle stays in the band
//! until it has taken the band's whole enthalpy, however large the step; with a constant c_p
//! the two forms are the same up to round-off.
//!
//! **Boundaries.** Walls are adiabatic: their conductivity is taken as 0, which zeroes the
//! harmonic mean. A wall marked Dirichlet ([`Particles::dirichlet`]) is held at its own
//! temperature and conducts with the material's k at that temperature: the three layers of
//! boundary particles of the paper's 300 K sides and bottom. A Dirichlet wall's own sum of the
//! pair terms is the heat it takes from the material (the pairs are antisymmetric), which the
//! energy audit books as the heat through the boundary.
//!
//! **The 2D convention.** The solver is two-dimensional and every extensive quantity is per
//! metre of the out-of-plane direction: mass in kg/m, volume in m^2, energy in J/m, the laser
//! power and the losses in W/m. The paper's areas are per unit depth: the top of a laser grid
//! cell A_g = w x 1 m (w its width), the top of a particle A_p = V_0 / dx = dx x 1 m. A slab
//! of thickness dx instead would multiply mass, power and losses alike by dx and change no
//! temperature; one convention for all of them is what makes the energy audit close.
//!
//! The pair sums are gathered: each particle sums its own rate and writes it once. In a step
//! they are computed inside the fluid pair loop ([`crate::fluid`]); [`conduction_rates`] here
//! is the same sum alone (for tests and benches; bitwise the same values).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::fluid::FluidPoint;
use crate::kernel::SphKernel;
use crate::laser::Absorption;
use crate::losses::LossPower;
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, Particles};
use crate::physics::Conduction;
use crate::property::{Piece, Property};
use crate::shifting::Shift;

/// The specific enthalpy h(T) = int_0^T c_p(T') dT' (J/kg) of a heat capacity, and its inverse.
///
/// On a piece where c_p = a + b (T - t0) the integral is quadratic in T; the inverse solves
/// the quadratic in the cancellation-free form dT = 2 dh / (c_1 + sqrt(c_1^2 + 2 b dh)), with
/// c_1 the heat capacity at the piece's start (exact dh / c_1 when b = 0). Below and above the
/// property's domain c_p holds its end value, so h is linear there. Jumps of c_p are kinks of
/// h: h is continuous and, with c_p > 0, strictly increasing, so the inverse exists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnthalpyCurve {
    /// The pieces of c_p with their start temperature and h there, ascending.
    nodes: Vec<Node>,
    /// Upper end of the domain (K) and h there.
    upper: f64,
    h_upper: f64,
    /// c_p below and above the domain (J/(kg K)).
    c_below: f64,
    c_above: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Node {
    piece: Piece,
    /// h at `piece.from` (J/kg).
    h: f64,
}

impl EnthalpyCurve {
    /// The curve of a heat capacity (which must be positive over its domain).
    pub fn new(cp: &Property) -> Self {
        let (lo, upper) = cp.domain();
        let c_below = cp.at(lo);
        let c_above = cp.at(upper);
        // h = c_below T below the domain, from h(0) = 0.
        let mut h = c_below * lo;
        let mut nodes = Vec::with_capacity(cp.pieces().len());
        for (piece, from, to) in cp.intervals() {
            nodes.push(Node { piece, h });
            h += Self::piece_integral(&piece, from, to);
        }
        Self {
            nodes,
            upper,
            h_upper: h,
            c_below,
            c_above,
        }
    }

    /// int_{t1}^{t2} (a + b (T - t0)) dT.
    #[inline]
    fn piece_integral(p: &Piece, t1: f64, t2: f64) -> f64 {
        let c1 = p.at(t1);
        let dt = t2 - t1;
        dt * (c1 + 0.5 * p.b * dt)
    }

    /// h(T) (J/kg).
    pub fn enthalpy(&self, t: f64) -> f64 {
        let first = &self.nodes[0];
        if t <= first.piece.from {
            return self.c_below * t;
        }
        if t >= self.upper {
            return self.h_upper + self.c_above * (t - self.upper);
        }
        let k = self
            .nodes
            .iter()
            .rposition(|n| n.piece.from <= t)
            .unwrap_or(0);
        let n = &self.nodes[k];
        n.h + Self::piece_integral(&n.piece, n.piece.from, t)
    }

    /// T(h) (K), the inverse of [`enthalpy`](Self::enthalpy).
    #[inline]
    pub fn temperature(&self, h: f64) -> f64 {
        let first = &self.nodes[0];
        if h <= first.h {
            return h / self.c_below;
        }
        if h >= self.h_upper {
            return self.upper + (h - self.h_upper) / self.c_above;
        }
        let mut k = 0;
        while k + 1 < self.nodes.len() && self.nodes[k + 1].h <= h {
            k += 1;
        }
        let n = &self.nodes[k];
        let from = n.piece.from;
        let c1 = n.piece.at(from);
        let dh = h - n.h;
        let disc = (c1 * c1 + 2.0 * n.piece.b * dh).max(0.0);
        from + 2.0 * dh / (c1 + disc.sqrt())
    }
}

/// What the heat terms read of a particle besides its [`FluidPoint`], one record per particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeatPoint {
    /// Temperature (K).
    pub t: f64,
    /// Conductivity k(T) (W/(m K)): 0 for an adiabatic wall.
    pub k: f64,
    /// Dynamic viscosity mu(T) (Pa s) when the viscosity depends on the temperature (else 0).
    pub mu: f64,
    /// True for solid material (its surface moments are summed: its free surface loses heat).
    pub solid: bool,
}

/// Packs the temperature, the conductivity at that temperature (0 for adiabatic walls, the
/// material's k at their temperature for Dirichlet walls) and, when `viscosity` is given, the
/// viscosity of every particle into `out` (one parallel pass). Needs `particles.temperature`.
pub fn pack(
    particles: &Particles,
    conductivity: Option<&Property>,
    viscosity: Option<&Property>,
    out: &mut Vec<HeatPoint>,
) {
    let temperature = particles
        .temperature
        .as_deref()
        .expect("heat transfer needs the temperature field (checked when the simulation is built)");
    out.resize(particles.len(), HeatPoint::default());
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let t = temperature[i];
            let kind = particles.kind[i];
            let conducts = kind.is_material() || particles.is_dirichlet(i);
            *o = HeatPoint {
                t,
                k: match conductivity {
                    Some(k) if conducts => k.at(t),
                    _ => 0.0,
                },
                mu: viscosity.map_or(0.0, |m| m.at(t)),
                solid: kind == Kind::Solid,
            };
        });
}

/// The conduction pair term of Eq. (40) for particle i and neighbour j, divided by m_i:
/// V_j (4 k_i k_j / (k_i + k_j)) (T_i - T_j) F(r), with F = (dW/dr) / r the kernel's gradient
/// factor, so that (r_ij . grad_i W_ij) / r^2 = F. Summed over j and divided by rho_i it is
/// dh_i/dt (W/kg). Zero when either conductivity is (an adiabatic wall).
#[inline]
pub fn conduction_pair(hi: &HeatPoint, hj: &HeatPoint, vol_j: f64, f: f64) -> f64 {
    let k_sum = hi.k + hj.k;
    if k_sum <= 0.0 {
        return 0.0;
    }
    vol_j * (4.0 * hi.k * hj.k / k_sum) * (hi.t - hj.t) * f
}

/// Eq. (40): the conduction part of dh/dt (W/kg) of every particle into `out`: for material
/// particles the rate of their enthalpy, for Dirichlet walls the heat they take from the
/// material (per unit of their mass), 0 for adiabatic walls. The same sum, in the same order,
/// as the fluid pass computes it (bitwise).
pub fn conduction_rates<K: SphKernel>(
    kernel: &K,
    points: &[FluidPoint],
    heat: &[HeatPoint],
    neighbours: &NeighbourList,
    out: &mut Vec<f64>,
) {
    out.resize(points.len(), 0.0);
    let support2 = kernel.support() * kernel.support();
    out.par_iter_mut()
        .enumerate()
        .with_min_len(crate::PAIR_LOOP_MIN_LEN)
        .for_each(|(i, o)| {
            let (pi, hi) = (&points[i], &heat[i]);
            if hi.k == 0.0 {
                *o = 0.0;
                return;
            }
            let mut sum = 0.0;
            for &j in neighbours.of(i) {
                let pj = &points[j as usize];
                let rij = pi.pos - pj.pos;
                let r2 = rij.norm_squared();
                if r2 >= support2 {
                    continue;
                }
                sum +=
                    conduction_pair(hi, &heat[j as usize], pj.vol, kernel.grad_factor(r2.sqrt()));
            }
            *o = sum / pi.rho;
        });
}

/// Sets the enthalpy of every particle from its temperature (`enthalpy` added if missing):
/// what a scene's initial temperatures mean.
pub fn init_enthalpy(particles: &mut Particles, curve: &EnthalpyCurve) {
    let t = particles
        .temperature
        .as_deref()
        .expect("the particles carry a temperature");
    particles.enthalpy = Some(t.iter().map(|t| curve.enthalpy(*t)).collect());
}

/// The enthalpy stepping of the predictor-corrector (Eqs. 44-47 with h for T): only material
/// particles (fluid and solid) change; walls keep their temperature.
#[derive(Clone, Copy, Debug)]
pub struct EnthalpyStep<'a> {
    /// The heat capacity's enthalpy curve.
    pub curve: &'a EnthalpyCurve,
    /// dh/dt of every particle (W/kg).
    pub rate: &'a [f64],
}

impl EnthalpyStep<'_> {
    /// Predictor (Eq. 44): saves h^n in `h0`, then h^{n+1/2} = h^n + dt/2 H^n and T from it.
    pub fn predict(&self, p: &mut Particles, h0: &mut [f64], half_dt: f64) {
        let (temperature, enthalpy, kind) = fields(p);
        temperature
            .par_iter_mut()
            .zip(enthalpy.par_iter_mut())
            .zip(h0.par_iter_mut())
            .zip(kind.par_iter())
            .zip(self.rate.par_iter())
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .for_each(|((((t, h), h0), k), r)| {
                *h0 = *h;
                if k.is_material() {
                    *h = *h0 + r * half_dt;
                    *t = self.curve.temperature(*h);
                }
            });
    }

    /// Corrector and step end (Eqs. 45-46): h^{n+1} = 2 (h^n + dt/2 H^{n+1/2}) - h^n, carried to
    /// the shifted position by the Taylor correction when `shifts` are given
    /// ([`Shift::carry_enthalpy`]), and T from it; returns whether every material temperature
    /// is finite.
    pub fn correct(
        &self,
        p: &mut Particles,
        h0: &[f64],
        half_dt: f64,
        shifts: Option<&[Shift]>,
    ) -> bool {
        let (temperature, enthalpy, kind) = fields(p);
        temperature
            .par_iter_mut()
            .zip(enthalpy.par_iter_mut())
            .zip(h0.par_iter())
            .zip(kind.par_iter())
            .zip(self.rate.par_iter())
            .enumerate()
            .with_min_len(crate::ELEMENT_LOOP_MIN_LEN)
            .map(|(i, ((((t, h), h0), k), r))| {
                if !k.is_material() {
                    return true;
                }
                let h_half = *h0 + r * half_dt;
                *h = 2.0 * h_half - *h0;
                if let Some(s) = shifts {
                    s[i].carry_enthalpy(h);
                }
                *t = self.curve.temperature(*h);
                t.is_finite()
            })
            .reduce(|| true, |a, b| a & b)
    }
}

/// The temperature, the enthalpy (mutable) and the kinds of the particles.
fn fields(p: &mut Particles) -> (&mut Vec<f64>, &mut Vec<f64>, &[Kind]) {
    (
        p.temperature
            .as_mut()
            .expect("the particles carry a temperature"),
        p.enthalpy
            .as_mut()
            .expect("the simulation sets the enthalpy"),
        &p.kind,
    )
}

/// The energy that has crossed the material's boundary since the start, per unit depth (J/m):
/// what the energy audit compares with the change of the material's enthalpy.
///
/// Each entry adds dt times the power of the corrector's evaluation of the rates, which is the
/// power the predictor-corrector applies over the whole step (h^{n+1} = h^n + dt H^{n+1/2}),
/// so the audit closes to round-off when every term is booked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyAudit {
    /// Laser energy absorbed by the material (Eqs. 41, 65).
    pub laser: f64,
    /// Heat the Dirichlet walls took from the material (negative when they heat it).
    pub dirichlet: f64,
    /// Heat lost by convection (Eq. 42).
    pub convection: f64,
    /// Heat lost by radiation (Eq. 42).
    pub radiation: f64,
    /// Heat lost by evaporation, L_v m_dot (Eqs. 42-43).
    pub evaporation: f64,
    /// The mass that evaporation would have removed (kg/m): the particles keep their mass (the
    /// energy leaves, the mass does not), this says how much that is.
    pub evaporated_mass: f64,
}

impl EnergyAudit {
    /// The net energy into the material (J/m): laser - Dirichlet - losses.
    pub fn net_input(&self) -> f64 {
        self.laser - self.dirichlet - self.convection - self.radiation - self.evaporation
    }

    /// Adds `dt` times the powers of one evaluation.
    pub fn add(&mut self, powers: &HeatPowers, dt: f64) {
        self.laser += powers.laser * dt;
        self.dirichlet += powers.dirichlet * dt;
        self.convection += powers.convection * dt;
        self.radiation += powers.radiation * dt;
        self.evaporation += powers.evaporation * dt;
        self.evaporated_mass += powers.evaporation_mass_rate * dt;
    }
}

/// The total powers of one evaluation of the heat rates, per unit depth (W/m; kg/(m s) for
/// the evaporated mass).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HeatPowers {
    /// Laser power absorbed.
    pub laser: f64,
    /// Laser power that fell on no material (a column without a particle, or outside the grid).
    pub laser_missed: f64,
    /// Heat flow into the Dirichlet walls.
    pub dirichlet: f64,
    /// Convection loss.
    pub convection: f64,
    /// Radiation loss.
    pub radiation: f64,
    /// Evaporation loss.
    pub evaporation: f64,
    /// Evaporated mass flow.
    pub evaporation_mass_rate: f64,
}

/// The enthalpy of the material, sum m (h - h_ref) (J/m), summed in index order; `h_ref` is
/// subtracted per particle so that the change of a large sum keeps its digits.
pub fn material_enthalpy(particles: &Particles, h_ref: f64) -> f64 {
    let h = particles
        .enthalpy
        .as_deref()
        .expect("the particles carry an enthalpy");
    (0..particles.len())
        .filter(|&i| particles.kind[i].is_material())
        .map(|i| particles.mass[i] * (h[i] - h_ref))
        .sum()
}

/// The thermal energy sum_i m_i c_p (T_i - t_ref) (J per unit depth in 2D) of the fluid
/// particles above `t_ref`, for a constant heat capacity `cp` (measured from a reference, the
/// drift of a conserved sum is not lost in the digits of the absolute temperature); with a
/// temperature-dependent c_p the conserved quantity is the enthalpy ([`material_enthalpy`]).
pub fn thermal_energy(particles: &Particles, cp: f64, t_ref: f64) -> f64 {
    let t = particles
        .temperature
        .as_deref()
        .expect("the particles carry a temperature");
    (0..particles.len())
        .filter(|&i| particles.kind[i] == Kind::Fluid)
        .map(|i| particles.mass[i] * cp * (t[i] - t_ref))
        .sum()
}

/// The buffers and books of heat transfer in a simulation (allocated when it is built).
#[derive(Clone, Debug)]
pub struct HeatState {
    /// The enthalpy curve of the heat capacity.
    pub curve: EnthalpyCurve,
    /// The heat records of the last evaluation.
    pub points: Vec<HeatPoint>,
    /// dh/dt of every particle (W/kg) of the last evaluation: conduction, laser, losses.
    pub rate: Vec<f64>,
    /// h at the start of the step.
    pub h0: Vec<f64>,
    /// The surface losses of every particle of the last evaluation.
    pub losses: Vec<LossPower>,
    /// The laser grid's absorption of the last evaluation.
    pub absorption: Absorption,
    /// The total powers of the last evaluation.
    pub powers: HeatPowers,
    /// The energy that has crossed the material's boundary since the start.
    pub audit: EnergyAudit,
    /// The indices of the Dirichlet walls.
    pub dirichlet: Vec<u32>,
    /// The enthalpy every particle's is measured from in the audit's sums (J/kg): the
    /// enthalpy at the coldest initial temperature of the material.
    pub h_ref: f64,
    /// The material's enthalpy at the start, sum m (h - h_ref) (J/m).
    pub stored_initial: f64,
}

impl HeatState {
    /// The state for `particles` (their enthalpy already set), with empty books.
    pub fn new(curve: EnthalpyCurve, particles: &Particles) -> Self {
        let n = particles.len();
        let t = particles.temperature.as_deref().unwrap_or(&[]);
        let t_min = (0..n)
            .filter(|&i| particles.kind[i].is_material())
            .map(|i| t[i])
            .fold(f64::INFINITY, f64::min);
        let h_ref = if t_min.is_finite() {
            curve.enthalpy(t_min)
        } else {
            0.0
        };
        let stored_initial = material_enthalpy(particles, h_ref);
        Self {
            curve,
            points: Vec::with_capacity(n),
            rate: vec![0.0; n],
            h0: vec![0.0; n],
            losses: Vec::new(),
            absorption: Absorption::default(),
            powers: HeatPowers::default(),
            audit: EnergyAudit::default(),
            dirichlet: Vec::new(),
            h_ref,
            stored_initial,
        }
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        size_of::<HeatPoint>() * self.points.capacity()
            + 8 * (self.rate.capacity() + self.h0.capacity())
            + size_of::<LossPower>() * self.losses.capacity()
            + self.absorption.heap_bytes()
            + 4 * self.dirichlet.capacity()
    }

    /// Sums the powers of the evaluation into `self.powers`, serially in index order (so that
    /// they do not depend on the thread count): the absorbed and missed laser power as the
    /// laser stage gave them, the Dirichlet walls' heat, each loss.
    pub fn sum_powers(&mut self, particles: &Particles, laser: (f64, f64)) {
        let mut w = HeatPowers {
            laser: laser.0,
            laser_missed: laser.1,
            ..HeatPowers::default()
        };
        for &d in &self.dirichlet {
            let d = d as usize;
            w.dirichlet += particles.mass[d] * self.rate[d];
        }
        for l in &self.losses {
            w.convection += l.convection;
            w.radiation += l.radiation;
            w.evaporation += l.evaporation;
            w.evaporation_mass_rate += l.mass_rate;
        }
        self.powers = w;
    }

    /// The energy balance now.
    pub fn balance(&self, particles: &Particles) -> EnergyBalance {
        let stored = material_enthalpy(particles, self.h_ref) - self.stored_initial;
        EnergyBalance {
            audit: self.audit,
            stored,
        }
    }
}

/// The energy audit: what entered and left the material against the change of its enthalpy
/// (J per unit depth).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyBalance {
    /// The energy that crossed the boundary.
    pub audit: EnergyAudit,
    /// The change of the material's enthalpy, sensible and latent.
    pub stored: f64,
}

impl EnergyBalance {
    /// stored - (laser - Dirichlet - losses): zero when every term is booked.
    pub fn residual(&self) -> f64 {
        self.stored - self.audit.net_input()
    }

    /// |residual| over the largest energy that crossed the boundary (laser, heat through the
    /// Dirichlet walls, losses): the metric `energy_balance_error`. Zero when nothing crossed.
    pub fn error(&self) -> f64 {
        let a = &self.audit;
        let scale = a
            .laser
            .abs()
            .max(a.dirichlet.abs())
            .max(a.convection.abs() + a.radiation.abs() + a.evaporation.abs());
        if scale > 0.0 {
            self.residual().abs() / scale
        } else {
            self.residual().abs()
        }
    }
}

/// The latent heat stored in the material, sum m L_m f_l(T) (J/m), with f_l the liquid
/// fraction of `phase` ([`crate::phase::PhaseChange::liquid_fraction`]).
pub fn latent_heat(particles: &Particles, phase: &crate::phase::PhaseChange) -> f64 {
    let t = particles
        .temperature
        .as_deref()
        .expect("the particles carry a temperature");
    (0..particles.len())
        .filter(|&i| particles.kind[i].is_material())
        .map(|i| particles.mass[i] * phase.latent_heat * phase.liquid_fraction(t[i]))
        .sum()
}

impl Conduction {
    /// The enthalpy curve of the heat capacity.
    pub fn enthalpy_curve(&self) -> EnthalpyCurve {
        EnthalpyCurve::new(&self.heat_capacity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec2;
    use crate::fluid;
    use crate::geometry::lattice_block;
    use crate::kernel::CubicSpline;
    use crate::neighbours::CellList;

    fn block(n: usize, dx: f64) -> Particles {
        let mut p = Particles::new();
        for x in lattice_block(Vec2::zeros(), Vec2::new(n as f64 * dx, n as f64 * dx), dx) {
            p.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        p.enable_temperature(300.0);
        p
    }

    fn rates(p: &Particles, c: &Conduction, dx: f64) -> Vec<f64> {
        let k = CubicSpline::new(1.5 * dx);
        let mut list = NeighbourList::default();
        CellList::new().build(&p.pos, k.support(), &mut list);
        let mut points = Vec::new();
        fluid::pack(p, &mut points);
        let mut heat = Vec::new();
        pack(p, Some(&c.conductivity), None, &mut heat);
        let mut out = Vec::new();
        conduction_rates(&k, &points, &heat, &list, &mut out);
        // dT/dt = (dh/dt) / c_p for the constant heat capacities of these tests.
        out.iter()
            .zip(p.temperature.as_ref().unwrap())
            .map(|(r, t)| r / c.heat_capacity.at(*t))
            .collect()
    }

    #[test]
    fn heat_flows_from_hot_to_cold_and_energy_is_conserved() {
        let dx = 1e-3;
        let mut p = block(12, dx);
        let hot = 6 * 12 + 6;
        p.temperature.as_mut().unwrap()[hot] = 400.0;
        let c = Conduction::constant(20.0, 500.0);
        let r = rates(&p, &c, dx);
        assert!(r[hot] < 0.0, "the hot particle cools: {}", r[hot]);
        let t = p.temperature.as_ref().unwrap();
        for i in 0..p.len() {
            if i != hot && (p.pos[i] - p.pos[hot]).norm() < 2.9 * dx {
                assert!(r[i] > 0.0, "neighbour {i} warms: {}", r[i]);
            }
            if t[i] == 300.0 && (p.pos[i] - p.pos[hot]).norm() > 3.1 * dx {
                assert_eq!(r[i], 0.0);
            }
        }
        // sum_i m_i c_p dT_i/dt = 0 (antisymmetric pairs), to round-off.
        let power: f64 = (0..p.len()).map(|i| p.mass[i] * 500.0 * r[i]).sum();
        let scale = p.mass[hot] * 500.0 * r[hot].abs();
        assert!(power.abs() < 1e-12 * scale, "{power} against {scale}");
    }

    #[test]
    fn a_uniform_temperature_and_an_insulator_do_not_change() {
        let dx = 1e-3;
        let p = block(8, dx);
        let r = rates(&p, &Conduction::constant(20.0, 500.0), dx);
        assert!(r.iter().all(|&v| v == 0.0));
        let mut p = block(8, dx);
        p.temperature.as_mut().unwrap()[20] = 900.0;
        let r = rates(&p, &Conduction::constant(0.0, 500.0), dx);
        assert!(r.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_linear_profile_has_no_conduction_inside() {
        // d^2T/dx^2 = 0: the interior rates vanish to round-off (the lattice is symmetric).
        let dx = 1e-3;
        let mut p = block(16, dx);
        let x: Vec<f64> = p.pos.iter().map(|x| x.x).collect();
        for (t, x) in p.temperature.as_mut().unwrap().iter_mut().zip(&x) {
            *t = 300.0 + 1e4 * x;
        }
        let r = rates(&p, &Conduction::constant(20.0, 500.0), dx);
        let alpha = 20.0 / (1000.0 * 500.0);
        for i in 0..p.len() {
            let c = p.pos[i];
            if c.x > 3.0 * dx && c.x < 13.0 * dx && c.y > 3.0 * dx && c.y < 13.0 * dx {
                // Against the scale alpha * |dT/dx| / dx of one neighbour's flux.
                assert!(r[i].abs() < 1e-9 * alpha * 1e4 / dx, "{i}: {}", r[i]);
            }
        }
    }

    #[test]
    fn a_parabolic_profile_conducts_at_the_analytic_rate() {
        // T = T0 + a x^2: dT/dt = alpha * 2a everywhere; the interior SPH rate matches to the
        // kernel's second-moment accuracy on the lattice (a few percent for the cubic spline).
        let dx = 1e-3;
        let mut p = block(20, dx);
        let x: Vec<f64> = p.pos.iter().map(|x| x.x).collect();
        let a = 1e6;
        for (t, x) in p.temperature.as_mut().unwrap().iter_mut().zip(&x) {
            *t = 300.0 + a * (x - 0.01) * (x - 0.01);
        }
        let (k, cp) = (20.0, 500.0);
        let r = rates(&p, &Conduction::constant(k, cp), dx);
        let exact = k / (1000.0 * cp) * 2.0 * a;
        for i in 0..p.len() {
            let c = p.pos[i];
            if c.x > 4.0 * dx && c.x < 16.0 * dx && c.y > 4.0 * dx && c.y < 16.0 * dx {
                assert!(
                    (r[i] / exact - 1.0).abs() < 0.05,
                    "{i}: {} against {exact}",
                    r[i]
                );
            }
        }
    }

    #[test]
    fn an_adiabatic_wall_takes_no_heat_and_a_dirichlet_wall_books_what_it_takes() {
        let dx = 1e-3;
        let mut p = block(10, dx);
        for x in lattice_block(Vec2::new(0.0, -3.0 * dx), Vec2::new(10.0 * dx, 0.0), dx) {
            p.push(Kind::Wall, x, Vec2::zeros(), 1000.0, 1000.0 * dx * dx);
        }
        let n = p.len();
        let walls: Vec<usize> = (0..n).filter(|&i| p.kind[i] == Kind::Wall).collect();
        for &w in &walls {
            p.temperature.as_mut().unwrap()[w] = 1300.0;
        }
        let c = Conduction::constant(20.0, 500.0);
        // Adiabatic: the hot wall gives nothing.
        assert!(rates(&p, &c, dx).iter().all(|&r| r == 0.0));
        // Dirichlet: the fluid above warms, and the walls' own sums book the heat they give.
        p.set_dirichlet(|_| true);
        let r = rates(&p, &c, dx);
        let fluid_gain: f64 = (0..n)
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| p.mass[i] * 500.0 * r[i])
            .sum();
        let wall_gain: f64 = walls.iter().map(|&w| p.mass[w] * 500.0 * r[w]).sum();
        assert!(fluid_gain > 0.0 && wall_gain < 0.0);
        assert!((fluid_gain + wall_gain).abs() < 1e-12 * fluid_gain);
    }

    fn ti64_cp() -> Property {
        // Table 3's c_p with its jumps at 1268 K and at the band's edges.
        let ts = 1823.0;
        let mushy = 0.5 * ((412.70 + 0.18 * ts) + 831.0) + 2.86e5 / 200.0;
        Property::from_pieces(
            vec![
                Piece {
                    from: 300.0,
                    a: 483.04,
                    b: 0.22,
                    t0: 0.0,
                },
                Piece {
                    from: 1268.0,
                    a: 412.70,
                    b: 0.18,
                    t0: 0.0,
                },
                Piece {
                    from: ts,
                    a: mushy,
                    b: 0.0,
                    t0: 0.0,
                },
                Piece {
                    from: 2023.0,
                    a: 831.0,
                    b: 0.0,
                    t0: 0.0,
                },
            ],
            5000.0,
        )
        .unwrap()
    }

    #[test]
    fn the_enthalpy_integrates_the_heat_capacity_and_inverts() {
        let cp = ti64_cp();
        let curve = EnthalpyCurve::new(&cp);
        // Against the analytic integrals of the printed rows.
        let h = |t: f64| curve.enthalpy(t);
        let sensible_300_1268 = 483.04 * 968.0 + 0.11 * (1268.0f64.powi(2) - 300.0f64.powi(2));
        assert!((h(1268.0) - h(300.0) - sensible_300_1268).abs() < 1e-6);
        // Across the band: the mean sensible heat plus exactly the latent heat.
        let mean = 0.5 * ((412.70 + 0.18 * 1823.0) + 831.0);
        assert!((h(2023.0) - h(1823.0) - (200.0 * mean + 2.86e5)).abs() < 1e-6);
        // The inverse, across jumps and beyond the domain.
        for t in [
            1.0, 299.0, 300.0, 1000.0, 1268.0, 1500.0, 1823.0, 1900.0, 2023.0, 3000.0, 6000.0,
        ] {
            let back = curve.temperature(curve.enthalpy(t));
            assert!((back - t).abs() < 1e-9 * t, "{t} -> {back}");
        }
        // h is increasing: a step of enthalpy never moves T backwards.
        let mut last = f64::NEG_INFINITY;
        for k in 0..5000 {
            let t = curve.temperature(k as f64 * 1e3);
            assert!(t > last);
            last = t;
        }
    }

    #[test]
    fn a_constant_heat_capacity_is_h_over_cp() {
        let curve = EnthalpyCurve::new(&Property::constant(700.0));
        assert_eq!(curve.enthalpy(300.0), 700.0 * 300.0);
        assert_eq!(curve.temperature(700.0 * 450.0), 450.0);
    }
}
