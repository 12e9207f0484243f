//! What the laser cases measure on a target that melts and resolidifies (`texturing-ti6al4v`,
//! `lpbf-316l`): frames of the material's fields for the plots, the surface height and the
//! melt-pool boundary column by column, the deepest point of an isotherm, and the velocity
//! field as arrows. Lengths are measured from the initial top of the material, y = 0; the
//! columns are those of the laser grid, of width dx.

use meltsph::{Kind, Particles, Simulation, Vec2};
use serde::{Deserialize, Serialize};

use crate::slab;

/// A snapshot of the fields for the plots.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Frame {
    /// Time of the frame (s).
    pub time: f64,
    /// Every particle of material.
    pub material: Vec<FrameParticle>,
}

/// What a frame keeps of one particle of material.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FrameParticle {
    pub pos: Vec2,
    pub vel: Vec2,
    pub kind: Kind,
    /// Temperature (K).
    pub t: f64,
    /// The highest temperature reached so far (K).
    pub max_t: f64,
}

impl Frame {
    pub fn of(sim: &Simulation) -> Self {
        let p = sim.particles();
        let t = p.temperature.as_deref().expect("thermal");
        let max_t = p
            .max_temperature
            .as_deref()
            .expect("phase change records it");
        Self {
            time: sim.time(),
            material: (0..p.len())
                .filter(|&i| p.kind[i].is_material())
                .map(|i| FrameParticle {
                    pos: p.pos[i],
                    vel: p.vel[i],
                    kind: p.kind[i],
                    t: t[i],
                    max_t: max_t[i],
                })
                .collect(),
        }
    }
}

/// The surface height h(x) at the centres of the columns of width dx over [lo, lo + columns
/// dx]: the top edge (centre + dx/2) of the highest particle of material whose centre lies
/// within dx of the column's centre. The window is two columns wide so that the top layer,
/// whose particles the flow has moved off the lattice, always has one in it (a window of one
/// column misses the top particle where two neighbours straddle it, and reads the layer below
/// as a spurious pit of one dx).
pub fn surface_height(p: &Particles, lo: f64, columns: usize, dx: f64) -> Vec<(f64, f64)> {
    let mut top = vec![f64::NEG_INFINITY; columns];
    for i in 0..p.len() {
        if !p.kind[i].is_material() {
            continue;
        }
        let u = (p.pos[i].x - lo) / dx - 0.5;
        let h = p.pos[i].y + 0.5 * dx;
        // Columns c with |c - u| < 1.
        let first = u.floor().max(0.0) as usize;
        for c in [first, first + 1] {
            if c < columns && (c as f64 - u).abs() < 1.0 {
                top[c] = top[c].max(h);
            }
        }
    }
    top.iter()
        .enumerate()
        .filter(|(_, h)| h.is_finite())
        .map(|(c, &h)| (lo + (c as f64 + 0.5) * dx, h))
        .collect()
}

/// The melt-pool boundary: for each column of width dx, the lower edge (centre + dx/2, as a
/// depth below y = 0) of its deepest ever-melted particle; columns without one are left out.
pub fn melt_boundary(melted: &[Vec2], lo: f64, columns: usize, dx: f64) -> Vec<(f64, f64)> {
    let mut deepest = vec![f64::NAN; columns];
    for x in melted {
        let c = ((x.x - lo) / dx).floor();
        if c >= 0.0 && (c as usize) < columns {
            let d = -x.y + 0.5 * dx;
            let slot = &mut deepest[c as usize];
            if !(*slot >= d) {
                *slot = d;
            }
        }
    }
    deepest
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_finite())
        .map(|(c, &d)| (lo + (c as f64 + 0.5) * dx, d))
        .collect()
}

/// The area of the holes in the melt (m^2, per unit depth): the points of a grid of spacing
/// dx/4 that lie more than dx below the top of the material in their column (the highest
/// particle centre within 0.75 dx in x) and above its lowest particle, are farther than
/// 0.9 dx from every particle of material, and whose nearest particle (within 2 dx) has
/// melted. No point of a square lattice is farther than dx / sqrt(2) = 0.71 dx from a particle,
/// so a lattice, or a liquid whose particles keep about that order, has none; a gap of one
/// missing row (two dx between rows) has a strip of them. The holes between powder grains
/// that have not melted are left out (their nearest particles have not melted).
pub fn melt_void_area(frame: &Frame, melted: impl Fn(&FrameParticle) -> bool, dx: f64) -> f64 {
    use std::collections::HashMap;
    let pts = &frame.material;
    if pts.is_empty() {
        return 0.0;
    }
    let cell_of = |x: Vec2| ((x.x / dx).floor() as i64, (x.y / dx).floor() as i64);
    let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, q) in pts.iter().enumerate() {
        cells.entry(cell_of(q.pos)).or_default().push(i);
    }
    let (mut x_lo, mut x_hi, mut y_lo) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
    for q in pts {
        x_lo = x_lo.min(q.pos.x);
        x_hi = x_hi.max(q.pos.x);
        y_lo = y_lo.min(q.pos.y);
    }
    let step = 0.25 * dx;
    let columns = ((x_hi - x_lo) / step).floor() as usize + 1;
    // The top of each grid column: the highest centre within 0.75 dx of it.
    let mut top = vec![f64::NEG_INFINITY; columns];
    for q in pts {
        let first = ((q.pos.x - 0.75 * dx - x_lo) / step).ceil().max(0.0) as usize;
        let mut c = first;
        while c < columns && x_lo + c as f64 * step - q.pos.x < 0.75 * dx {
            top[c] = top[c].max(q.pos.y);
            c += 1;
        }
    }
    let (hole2, reach2) = ((0.9 * dx).powi(2), (2.0 * dx).powi(2));
    let mut holes = 0usize;
    for (c, &t) in top.iter().enumerate() {
        let x = x_lo + c as f64 * step;
        let mut y = t - dx;
        while y >= y_lo {
            let q = Vec2::new(x, y);
            let (cx, cy) = cell_of(q);
            let mut nearest: Option<(f64, usize)> = None;
            for ox in -2..=2 {
                for oy in -2..=2 {
                    for &j in cells
                        .get(&(cx + ox, cy + oy))
                        .map_or(&[][..], |v| v.as_slice())
                    {
                        let d2 = (pts[j].pos - q).norm_squared();
                        if nearest.is_none_or(|(b, _)| d2 < b) {
                            nearest = Some((d2, j));
                        }
                    }
                }
            }
            if let Some((d2, j)) = nearest
                && d2 > hole2
                && d2 <= reach2
                && melted(&pts[j])
            {
                holes += 1;
            }
            y -= step;
        }
    }
    holes as f64 * step * step
}

/// The deepest point below y = 0 of the isotherm `level` (m): in each column of width dx, the
/// depth at which T falls below `level` from the top, linear between particle centres (0 when
/// no column reaches it). `scratch` holds (column, depth, T) of the particles between calls.
pub fn isotherm_depth(
    p: &Particles,
    lo: f64,
    columns: usize,
    dx: f64,
    level: f64,
    scratch: &mut Vec<(usize, f64, f64)>,
) -> f64 {
    let t = p.temperature.as_deref().expect("thermal");
    scratch.clear();
    for i in 0..p.len() {
        if !p.kind[i].is_material() {
            continue;
        }
        let c = ((p.pos[i].x - lo) / dx).floor();
        if c >= 0.0 && (c as usize) < columns {
            scratch.push((c as usize, -p.pos[i].y, t[i]));
        }
    }
    // Stable: by column, then from the top down.
    scratch.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut deepest = 0.0f64;
    for run in scratch.chunk_by(|a, b| a.0 == b.0) {
        if run[0].2 < level {
            continue;
        }
        if let Some(d) = slab::crossing_depth(run.iter().map(|&(_, d, t)| (d, t)), level) {
            deepest = deepest.max(d);
        }
    }
    deepest
}

/// The mean velocity of the fluid particles in cells of `cell` (m): one arrow per cell, from
/// the cell's mean position, `scale` (s) long per m/s.
pub fn velocity_arrows(frame: &Frame, cell: f64, scale: f64) -> Vec<((f64, f64), (f64, f64))> {
    let mut cells: std::collections::BTreeMap<(i64, i64), (Vec2, Vec2, f64)> =
        std::collections::BTreeMap::new();
    for q in frame.material.iter().filter(|q| q.kind == Kind::Fluid) {
        let key = (
            (q.pos.x / cell).floor() as i64,
            (q.pos.y / cell).floor() as i64,
        );
        let e = cells
            .entry(key)
            .or_insert((Vec2::zeros(), Vec2::zeros(), 0.0));
        e.0 += q.pos;
        e.1 += q.vel;
        e.2 += 1.0;
    }
    cells
        .values()
        .map(|&(x, u, n)| {
            let (x, u) = (x / n, u / n);
            ((x.x, x.y), (u.x * scale, u.y * scale))
        })
        .collect()
}

/// Writes the VTK snapshot of a melt run (the particle, thermal and surface fields) when
/// `--vtk` asks for this step, or, with `last`, when the series lacks it (the run's end, or
/// where the simulation stopped). Returns the time spent writing.
pub fn write_snapshot(
    ctx: &mut crate::case::RunContext,
    name: &str,
    sim: &Simulation,
    last: bool,
) -> anyhow::Result<std::time::Duration> {
    let step = sim.counters().steps;
    if !(ctx.vtk_due(name, step) || (last && ctx.vtk_last_due(name, step))) {
        return Ok(std::time::Duration::ZERO);
    }
    let s = std::time::Instant::now();
    let mut snap = crate::vtk::Snapshot::of_particles(sim.particles());
    slab::thermal_fields(sim, &mut snap);
    crate::scenes::surface_fields(sim, &mut snap);
    ctx.write_vtk(name, sim.time(), step, &snap)?;
    Ok(s.elapsed())
}

/// How many particles are fluid, and the hottest temperature of the material (K): what the
/// laser cases read from the state at every pass of their sampling loops.
pub fn fluid_and_hottest(p: &Particles) -> (usize, f64) {
    let temp = p.temperature.as_deref().expect("thermal");
    let (mut fluid, mut hottest) = (0usize, 0.0f64);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            fluid += 1;
        }
        if p.kind[i].is_material() {
            hottest = hottest.max(temp[i]);
        }
    }
    (fluid, hottest)
}

/// The melting and boiling temperatures as dashed levels from t = 0 to `t_end` (the unit of
/// the chart's time axis), for a chart of the peak temperature against time.
pub fn phase_levels(mat: &meltsph::material::Material, t_end: f64) -> Vec<crate::plot::Series> {
    use crate::plot::{Mark, Series};
    let tm = mat.melting_temperature;
    let tb = mat.boiling_temperature;
    [
        (tm, format!("T_m = {tm:.0} K"), plotters::style::BLACK),
        (
            tb,
            format!("T_b = {tb:.0} K"),
            plotters::style::RGBColor(200, 30, 30),
        ),
    ]
    .into_iter()
    .map(|(level, label, colour)| {
        Series::new(label, vec![(0.0, level), (t_end, level)], Mark::Dashed).color(colour)
    })
    .collect()
}

/// The model of a laser-melted target, as the applications of Section 6 run it: the settings
/// that [`melt_physics`] assembles.
#[derive(Clone, Debug)]
pub struct MeltModel<'a> {
    /// The material (Tables 3-4).
    pub material: &'a meltsph::material::Material,
    /// Particle spacing (m), reference density (kg/m^3) and speed of sound (m/s).
    pub dx: f64,
    /// See `dx`.
    pub rho0: f64,
    /// See `dx`.
    pub c0: f64,
    /// Gravity, downward (m/s^2).
    pub gravity: f64,
    /// Initial and ambient temperature (K).
    pub t0: f64,
    /// delta-SPH coefficient (0: off), XSPH epsilon (0: off), Monaghan's tensile correction
    /// epsilon (0: off).
    pub delta: f64,
    /// See `delta`.
    pub xsph: f64,
    /// See `delta`.
    pub tensile_correction: f64,
    /// The beam, its absorptivity, and the extent [x_min, x_max] of the absorption grid of
    /// columns of width dx (m).
    pub beam: meltsph::laser::Beam,
    /// See `beam`.
    pub absorptivity: f64,
    /// See `beam`.
    pub grid: (f64, f64),
    /// The curvature and surface-gradient schemes.
    pub curvature: meltsph::surface::CurvatureScheme,
    /// See `curvature`.
    pub gradient: meltsph::surface::GradientScheme,
    /// The recoil pressure of Eqs. (35)-(38).
    pub recoil: bool,
    /// Particle shifting at alpha_s = this Mach number (None: off).
    pub shifting_mach: Option<f64>,
    /// Whether a shifted particle carries its density, and its enthalpy where its stencil lies
    /// on one side of the phase band, to its new position (the first-order Taylor correction of
    /// Sun et al. 2019; [`meltsph::shifting`]).
    pub shifting_taylor: bool,
    /// The density error that stops a run.
    pub density_error_limit: f64,
}

/// The physics of a laser-melted target: the cubic spline kernel, gravity, the material's
/// viscosity, delta-SPH (Eq. 4, hydrostatic form), XSPH, heat conduction (Eqs. 39-40), the
/// laser absorbed by the grid (Eqs. 41 or 65), convection, radiation and evaporation
/// (Eqs. 42-43), the phase change (Eq. 56), surface tension (Eq. 26) and the Marangoni force
/// (Eq. 27) with the model's schemes, the recoil pressure if asked, Monaghan's tensile
/// correction and particle shifting (Eqs. 49-53).
pub fn melt_physics(m: &MeltModel) -> meltsph::Physics {
    use meltsph::laser::{AbsorptionGrid, Laser};
    use meltsph::physics::{DensityDiffusion, TensileCorrection, Xsph};
    use meltsph::surface::{DetectionSettings, Marangoni, SurfacePhysics, Tension};
    let mat = m.material;
    let mut ph = meltsph::Physics::new(m.dx, m.rho0, m.c0);
    ph.kernel = meltsph::KernelKind::CubicSpline;
    ph.gravity = Vec2::new(0.0, -m.gravity);
    ph.viscosity = Some(mat.viscosity_model());
    ph.density_diffusion = (m.delta > 0.0).then(|| DensityDiffusion::hydrostatic(m.delta));
    ph.xsph = (m.xsph > 0.0).then_some(Xsph { eps: m.xsph });
    ph.conduction = Some(mat.conduction());
    ph.laser = Some(Laser {
        beam: m.beam.clone(),
        absorptivity: m.absorptivity,
        grid: AbsorptionGrid::covering(m.grid.0, m.grid.1, m.dx),
    });
    ph.losses = Some(mat.losses(m.t0, true));
    ph.phase = Some(mat.phase_change());
    ph.surface = Some(SurfacePhysics {
        sigma: mat.surface_tension.clone(),
        detection: DetectionSettings::default(),
        tension: Some(Tension::new(m.curvature)),
        marangoni: Some(Marangoni::new(m.gradient)),
        recoil: m.recoil.then(|| mat.vapour()),
    });
    ph.tensile_correction = (m.tensile_correction > 0.0).then(|| TensileCorrection {
        eps: m.tensile_correction,
        ..TensileCorrection::default()
    });
    ph.shifting = m.shifting_mach.map(|mach| meltsph::shifting::Shifting {
        taylor_correction: m.shifting_taylor,
        ..meltsph::shifting::Shifting::at_mach(mach)
    });
    ph.density_error_limit = Some(m.density_error_limit);
    ph
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square lattice block of n x n particles of spacing dx, every one at `max_t`, less
    /// those within `hole` of its centre.
    fn block(n: usize, dx: f64, max_t: f64, hole: f64) -> Frame {
        let centre = Vec2::new(0.5 * (n - 1) as f64 * dx, -0.5 * (n - 1) as f64 * dx);
        let material = (0..n * n)
            .map(|k| Vec2::new((k % n) as f64 * dx, -((k / n) as f64) * dx))
            .filter(|x| (x - centre).norm() >= hole)
            .map(|pos| FrameParticle {
                pos,
                vel: Vec2::zeros(),
                kind: Kind::Fluid,
                t: max_t,
                max_t,
            })
            .collect();
        Frame {
            time: 0.0,
            material,
        }
    }

    #[test]
    fn a_lattice_has_no_holes_and_a_removed_disc_is_one() {
        let dx = 2.0e-6;
        let melted = |q: &FrameParticle| q.max_t >= 1700.0;
        assert_eq!(melt_void_area(&block(21, dx, 2000.0, 0.0), melted, dx), 0.0);
        // The particles within 2.5 dx of the centre removed: every point within 1.6 dx of the
        // centre is farther than 0.9 dx from the rest, and no point beyond 2.5 + 0.71 dx is
        // (its nearest lattice site is still there).
        let hole = melt_void_area(&block(21, dx, 2000.0, 2.5 * dx), melted, dx) / (dx * dx);
        let pi = std::f64::consts::PI;
        assert!(
            hole >= pi * 1.6 * 1.6 - 1.0 && hole <= pi * 3.21 * 3.21,
            "hole area {hole} dx^2"
        );
        // The same hole in material that has not melted is not a hole in the melt.
        assert_eq!(
            melt_void_area(&block(21, dx, 900.0, 2.5 * dx), melted, dx),
            0.0
        );
        // A missing row under the top (a skin over a gap of two spacings): a strip of holes
        // along the block, the gap's points more than dx below the top that are farther than
        // 0.9 dx from both rows (the row y = -dx of the grid: a quarter of dx deep).
        let mut skin = block(21, dx, 2000.0, 0.0);
        skin.material.retain(|q| (q.pos.y + dx).abs() > 1e-3 * dx);
        let strip = melt_void_area(&skin, melted, dx) / (dx * dx);
        assert!(
            strip > 0.1 * 19.0 && strip < 0.5 * 21.0,
            "strip area {strip} dx^2"
        );
    }
}
