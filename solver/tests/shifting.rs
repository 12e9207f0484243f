//! Particle shifting (Eqs. 49-53) and barrier forces (Eqs. 54-55): size and sign of the shift
//! against the lattice's analytic restoring rate, no shift on the surface and only a
//! tangential one below it, fixed particles never shifted, the Taylor correction exact for
//! linear fields, the barrier's size, sign and count, and in a simulation: a disordered block
//! made regular without losing volume, bitwise the same on 1 and 2 threads.

use meltsph::geometry::lattice_block;
use meltsph::kernel::{CubicSpline, SphKernel};
use meltsph::phase::PhaseChange;
use meltsph::shifting::{self, Barrier, Shift, Shifting};
use meltsph::surface::SurfaceClass;
use meltsph::surface::detection::{DetectionSettings, detect};
use meltsph::surface::moments::moments;
use meltsph::{Kind, Particles, Physics, Simulation, Vec2};

const DX: f64 = 1e-3;
const RHO: f64 = 1000.0;

/// A block of n x n fluid particles on the lattice, [0, n dx]^2.
fn block(n: usize) -> Particles {
    let mut p = Particles::new();
    let l = n as f64 * DX;
    for x in lattice_block(Vec2::zeros(), Vec2::new(l, l), DX) {
        p.push(Kind::Fluid, x, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    p
}

/// The index of the particle nearest x.
fn nearest(p: &Particles, x: Vec2) -> usize {
    (0..p.len())
        .min_by(|&a, &b| (p.pos[a] - x).norm().total_cmp(&(p.pos[b] - x).norm()))
        .unwrap()
}

/// The shifts of a scene and its detected surface set.
fn shifts_of(p: &Particles, s: &Shifting) -> (Vec<Shift>, Vec<SurfaceClass>) {
    shifts_with_kinds(p, s, &[], None)
}

/// [`shifts_of`] with the kinds of some particles (by id) changed after the neighbour search.
fn shifts_with_kinds(
    p: &Particles,
    s: &Shifting,
    kinds: &[(usize, Kind)],
    phase: Option<&PhaseChange>,
) -> (Vec<Shift>, Vec<SurfaceClass>) {
    let mut sim = Simulation::new(p.clone(), Physics::new(DX, RHO, 10.0)).unwrap();
    sim.compute_rates();
    let k = CubicSpline::new(1.5 * DX);
    let list = sim.neighbours();
    let mut q = sim.particles().clone();
    let index = q.index_of_id();
    for &(id, kind) in kinds {
        q.kind[index[id]] = kind;
    }
    let p = &q;
    let mut m = Vec::new();
    moments(&k, p, list, &mut m);
    let mut class = Vec::new();
    detect(&k, p, list, &m, &DetectionSettings::default(), &mut class);
    let mut out = Vec::new();
    shifting::shifts(&k, s, DX, RHO, p, &class, list, phase, &mut out);
    // The simulation may re-order: return in the order of `p`'s ids.
    let index = p.index_of_id();
    (
        (0..p.len()).map(|id| out[index[id]]).collect(),
        (0..p.len()).map(|id| class[index[id]]).collect(),
    )
}

#[test]
fn a_displaced_particle_is_shifted_back_at_the_lattice_rate() {
    // Moving particle i by eps off its site in a lattice that stays put, the sum over j != i of
    // grad W V is eps times sum_{j != i} Hess W V_j = eps (0 - Hess W(0) V_i): the continuum
    // integral of the Hessian vanishes, and the lattice misses only i's own term. For the
    // cubic spline Hess W(0) = -3 sigma / h^4 I (sigma = 10 / (7 pi)), so (without chi)
    // dr = -alpha h^2 * 3 sigma dx^2 / h^4 eps = -3 alpha sigma (dx / h)^2 eps = -0.0606 eps.
    // chi adds 0.2 (W / W(dx))^4 of each term: the nearest neighbours weigh up to 20 % more.
    let s = Shifting {
        taylor_correction: false,
        ..Shifting::default()
    };
    for dir in [Vec2::new(1.0, 0.0), Vec2::new(0.6, -0.8)] {
        let mut p = block(15);
        let i = nearest(&p, Vec2::new(7.5 * DX, 7.5 * DX));
        let eps = 0.02 * DX;
        p.pos[i] += dir * eps;
        let (sh, class) = shifts_of(&p, &s);
        assert_eq!(class[i], SurfaceClass::Inner);
        let dr = sh[i].dr;
        // The brute-force oracle: Eq. (49) summed over every particle, no neighbour list.
        let k = CubicSpline::new(1.5 * DX);
        let oracle: Vec2 = (0..p.len())
            .filter(|&j| j != i)
            .map(|j| {
                let rij = p.pos[i] - p.pos[j];
                let r = rij.norm();
                let chi = 0.2 * (k.w(r) / k.w(DX)).powi(4);
                k.grad(rij, r) * ((1.0 + chi) * DX * DX)
            })
            .sum::<Vec2>()
            * (-s.alpha * 2.25 * DX * DX);
        assert!(
            (dr - oracle).norm() < 1e-12 * oracle.norm(),
            "{dr:?} vs {oracle:?}"
        );
        let sigma = 10.0 / (7.0 * std::f64::consts::PI);
        let lattice = 3.0 * s.alpha * sigma / 2.25 * eps;
        // Against the displacement, and of the size of the continuum estimate (the lattice
        // sum of the Hessian and chi add 56 %: within a factor 2 either way, so a lost factor
        // 2 or h^2 fails).
        let along = -dr.dot(&dir);
        assert!(along > 0.0, "dr {dr:?} does not oppose {dir:?}");
        assert!(
            along / lattice > 1.0 && along / lattice < 2.0,
            "|dr| = {along:e} against the lattice estimate {lattice:e}"
        );
        assert!(
            (dr + dir * along).norm() < 0.05 * along,
            "off the axis: {dr:?}"
        );
        // Linear in alpha and in eps (well below the cap).
        let s2 = Shifting {
            alpha: 2.0 * s.alpha,
            ..s.clone()
        };
        let (sh2, _) = shifts_of(&p, &s2);
        assert!((sh2[i].dr - 2.0 * dr).norm() < 1e-12 * dr.norm());
        p.pos[i] += dir * eps;
        let (sh3, _) = shifts_of(&p, &s);
        assert!((sh3[i].dr.norm() / dr.norm() - 2.0).abs() < 0.02);
    }
}

#[test]
fn the_shift_is_capped_per_step() {
    let s = Shifting {
        max_shift_over_dx: 0.01,
        ..Shifting::default()
    };
    let mut p = block(15);
    let i = nearest(&p, Vec2::new(7.5 * DX, 7.5 * DX));
    p.pos[i].x += 0.3 * DX;
    let (sh, _) = shifts_of(&p, &s);
    assert!((sh[i].dr.norm() - 0.01 * DX).abs() < 1e-12 * DX);
    assert!(sh[i].dr.x < 0.0);
}

#[test]
fn the_surface_stays_and_the_layer_below_moves_only_along_it() {
    let s = Shifting::default();
    let mut p = block(15);
    let top = 15.0 * DX;
    // A particle one spacing below the flat top, displaced along and across the surface.
    let i = nearest(&p, Vec2::new(7.5 * DX, top - 1.5 * DX));
    p.pos[i] += Vec2::new(0.05 * DX, -0.05 * DX);
    // A surface particle displaced along it.
    let k = nearest(&p, Vec2::new(4.5 * DX, top - 0.5 * DX));
    p.pos[k].x += 0.05 * DX;
    let (sh, class) = shifts_of(&p, &s);
    assert_eq!(class[k], SurfaceClass::Surface);
    assert_eq!(sh[k].dr, Vec2::zeros());
    assert_eq!(class[i], SurfaceClass::Transitional);
    let dr = sh[i].dr;
    // Back along the surface, nothing across it (Eq. 52's n is the surface's normal to within
    // the displacement's tilt of the r_ij / r^3 sum).
    assert!(dr.x < 0.0, "{dr:?}");
    assert!(dr.y.abs() < 0.05 * dr.x.abs(), "{dr:?}");
    // An inner particle displaced the same way moves across too.
    let j = nearest(&p, Vec2::new(7.5 * DX, 7.5 * DX));
    let mut q = p.clone();
    q.pos[j] += Vec2::new(0.05 * DX, -0.05 * DX);
    let (sq, _) = shifts_of(&q, &s);
    assert!(sq[j].dr.y > 0.3 * sq[j].dr.x.abs());
}

#[test]
fn xi_damps_the_first_layer_below_the_surface() {
    // eta of Eq. (53) on the lattice under a flat surface (h = 1.5 dx, cubic spline): the
    // values Shifting::default's alpha_1, alpha_2 are chosen on.
    let p = block(15);
    let k = CubicSpline::new(1.5 * DX);
    let (_, class) = shifts_of(&p, &Shifting::default());
    let eta = |row: f64| {
        let i = nearest(&p, Vec2::new(7.5 * DX, 15.0 * DX - (row + 0.5) * DX));
        (0..p.len())
            .filter(|&j| class[j] == SurfaceClass::Surface && j != i)
            .map(|j| {
                let rij = p.pos[i] - p.pos[j];
                let r = rij.norm();
                (-rij).dot(&k.grad(rij, r)) * DX * DX
            })
            .sum::<f64>()
    };
    let (e1, e2) = (eta(1.0), eta(2.0));
    assert!((e1 - 0.568).abs() < 0.005, "eta one spacing below: {e1}");
    assert!((e2 - 0.2145).abs() < 0.005, "eta two spacings below: {e2}");
    // With alpha_1 = 1, alpha_2 = 2: the first layer keeps 76 % of its tangential shift, the
    // second 96 %.
    let s = Shifting::default();
    let xi = |e: f64| 1.0 / (1.0 + s.alpha_1 * e.powf(s.alpha_2));
    assert!((xi(e1) - 0.756).abs() < 0.005 && (xi(e2) - 0.956).abs() < 0.005);
}

#[test]
fn walls_and_solids_are_never_shifted() {
    let mut p = block(12);
    let w = nearest(&p, Vec2::new(4.5 * DX, 4.5 * DX));
    let s = nearest(&p, Vec2::new(7.5 * DX, 7.5 * DX));
    p.pos[w].x += 0.1 * DX;
    p.pos[s].x += 0.1 * DX;
    let (sh, _) = shifts_with_kinds(
        &p,
        &Shifting::default(),
        &[(w, Kind::Wall), (s, Kind::Solid)],
        None,
    );
    assert_eq!(sh[w].dr, Vec2::zeros());
    assert_eq!(sh[s].dr, Vec2::zeros());
    // As fluid they would move.
    let (sf, _) = shifts_of(&p, &Shifting::default());
    assert!(sf[w].dr.x < 0.0 && sf[s].dr.x < 0.0);
}

#[test]
fn the_taylor_correction_carries_a_linear_field_exactly() {
    // rho = 1000 (1 + 0.01 x / dx), u = (2 y, -x) 1/s, h = 5000 (x + 3 y) J/(kg m): after the
    // shift a particle holds the fields at its new position, to round-off, also at the edge.
    let mut p = block(12);
    let field = |x: Vec2| {
        (
            RHO * (1.0 + 10.0 * x.x),
            Vec2::new(2.0 * x.y, -x.x),
            5e3 * (x.x + 3.0 * x.y),
        )
    };
    p.enthalpy = Some(vec![0.0; p.len()]);
    let i = nearest(&p, Vec2::new(6.5 * DX, 6.5 * DX));
    p.pos[i] += Vec2::new(0.07 * DX, 0.03 * DX);
    let e = nearest(&p, Vec2::new(1.5 * DX, 6.5 * DX));
    p.pos[e] += Vec2::new(0.0, 0.06 * DX);
    for j in 0..p.len() {
        let (r, u, h) = field(p.pos[j]);
        p.rho[j] = r;
        p.vel[j] = u;
        p.enthalpy.as_mut().unwrap()[j] = h;
    }
    let s = Shifting {
        carry_velocity: true,
        ..Shifting::default()
    };
    let (sh, class) = shifts_of(&p, &s);
    assert_eq!(class[e], SurfaceClass::Transitional);
    let mut q = p.clone();
    shifting::apply(&s, &mut q, &sh);
    // Without carry_velocity (the default) the velocity stays the particle's own.
    let mut kept = p.clone();
    shifting::apply(&Shifting::default(), &mut kept, &sh);
    for j in [i, e] {
        assert!(sh[j].dr.norm() > 1e-4 * DX, "particle {j} was not shifted");
        let (r, u, h) = field(q.pos[j]);
        assert!((q.rho[j] - r).abs() < 1e-9 * RHO, "rho {} vs {r}", q.rho[j]);
        assert!((q.vel[j] - u).norm() < 1e-12, "u {:?} vs {u:?}", q.vel[j]);
        let hj = q.enthalpy.as_ref().unwrap()[j];
        assert!((hj - h).abs() < 1e-9 * h.abs().max(1.0), "h {hj} vs {h}");
        assert_eq!(kept.vel[j], p.vel[j]);
        assert_eq!((kept.pos[j], kept.rho[j]), (q.pos[j], q.rho[j]));
    }
}

#[test]
fn the_enthalpy_is_not_carried_across_the_phase_band() {
    // T = 1000 K + 100 K per spacing along x through the band [1600, 1700] K (at x = 6-7 dx),
    // h linear in x: a particle whose stencil (3 dx around it) lies on one side of the band
    // carries h exactly, one whose stencil reaches into the band keeps its own; the density
    // is carried in both. Also with a band [1695, 1705] K that no particle is in (between the
    // particles at 1650 and 1750 K): a stencil with particles on both sides reaches across it.
    for band in [
        PhaseChange::new(1650.0, 100.0, 2.7e5),
        PhaseChange::new(1700.0, 10.0, 2.7e5),
    ] {
        carries_on_one_side_of(&band);
    }
}

fn carries_on_one_side_of(band: &PhaseChange) {
    let mut p = block(12);
    let moved = [(2.5, true), (6.5, false), (10.5, true), (4.5, false)];
    let ids: Vec<usize> = moved
        .iter()
        .map(|&(x, _)| nearest(&p, Vec2::new(x * DX, 6.5 * DX)))
        .collect();
    for &i in &ids {
        p.pos[i] += Vec2::new(0.07 * DX, 0.03 * DX);
    }
    let h_of = |x: Vec2| 5e3 * (x.x + 3.0 * x.y) / DX;
    let rho_of = |x: Vec2| RHO * (1.0 + 10.0 * x.x);
    p.temperature = Some(p.pos.iter().map(|x| 1000.0 + 100.0 * x.x / DX).collect());
    p.enthalpy = Some(p.pos.iter().map(|&x| h_of(x)).collect());
    p.rho = p.pos.iter().map(|&x| rho_of(x)).collect();
    let s = Shifting::default();
    let (sh, _) = shifts_with_kinds(&p, &s, &[], Some(band));
    let (free, _) = shifts_of(&p, &s);
    let mut q = p.clone();
    shifting::apply(&s, &mut q, &sh);
    for (&i, &(x, carried)) in ids.iter().zip(&moved) {
        assert!(
            sh[i].dr.norm() > 1e-4 * DX,
            "the particle at {x} dx was not shifted"
        );
        let h = q.enthalpy.as_ref().unwrap()[i];
        let expected = if carried {
            h_of(q.pos[i])
        } else {
            p.enthalpy.as_ref().unwrap()[i]
        };
        assert!(
            (h - expected).abs() < 1e-9 * expected,
            "at {x} dx: h {h} vs {expected}"
        );
        assert!(
            (q.rho[i] - rho_of(q.pos[i])).abs() < 1e-9 * RHO,
            "rho at {x} dx"
        );
        // Without a phase change every stencil carries.
        assert!((free[i].grad_h - sh[i].grad_h).norm() == 0.0 || !carried);
        assert!(free[i].grad_h.norm() > 0.0);
    }
}

#[test]
fn the_barrier_pushes_close_pairs_apart_and_counts_them() {
    let h = 1.5 * DX;
    let b = Barrier::for_scene(h, 10.0);
    assert_eq!(b.threshold_over_dx, 0.9);
    let mut p = Particles::new();
    // A pair 0.8 dx apart approaching at 0.1 m/s, and a third 0.95 dx from the second.
    p.push(
        Kind::Fluid,
        Vec2::new(0.0, 0.0),
        Vec2::new(0.05, 0.0),
        RHO,
        1.0,
    );
    p.push(
        Kind::Fluid,
        Vec2::new(0.8 * DX, 0.0),
        Vec2::new(-0.05, 0.0),
        RHO,
        1.0,
    );
    p.push(
        Kind::Fluid,
        Vec2::new(0.8 * DX, 0.95 * DX),
        Vec2::zeros(),
        RHO,
        1.0,
    );
    let mut sim = Simulation::new(p, Physics::new(DX, RHO, 10.0)).unwrap();
    sim.compute_rates();
    let p = sim.particles();
    let mut acc = vec![Vec2::zeros(); 3];
    let n = shifting::barrier_accelerations(&b, DX, h, p, sim.neighbours(), &mut acc);
    assert_eq!(n, 2);
    let index = p.index_of_id();
    let (a0, a1, a2) = (acc[index[0]], acc[index[1]], acc[index[2]]);
    // D_b = 0.1 dx / h, Pi = -u_ij . e_ij = 0.1 m/s (approaching): a = D_b (k_e + k_v Pi).
    let expected = (0.1 * DX / h) * (b.k_e + b.k_v * 0.1);
    assert!(
        (a0.x + expected).abs() < 1e-12 * expected,
        "{a0:?} vs -{expected}"
    );
    assert!((a1.x - expected).abs() < 1e-12 * expected);
    assert!(a0.y == 0.0 && a1.y == 0.0);
    assert_eq!(a2, Vec2::zeros());
}

/// A jittered block of fluid at rest in a box of walls, with shifting on or off.
fn jittered_box(shift: bool) -> Simulation {
    let n = 20;
    let l = n as f64 * DX;
    let mut p = block(n);
    // A deterministic jitter of 0.15 dx.
    for i in 0..p.len() {
        let a = (i as f64 * 12.9898).sin() * 43758.5453;
        let b = (i as f64 * 78.233).sin() * 12345.6789;
        p.pos[i] += Vec2::new(a - a.floor() - 0.5, b - b.floor() - 0.5) * 0.3 * DX;
    }
    for x in meltsph::geometry::tank_walls(Vec2::zeros(), Vec2::new(l, l), DX, 3, false) {
        p.push(Kind::Wall, x, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    let mut ph = Physics::new(DX, RHO, 1.0);
    ph.viscosity = Some(meltsph::physics::Viscosity::Constant { mu: 1.0 });
    if shift {
        ph.shifting = Some(Shifting::default());
        ph.barrier = Some(Barrier::for_scene(ph.h(), ph.c0));
    }
    Simulation::new(p, ph).unwrap()
}

/// The standard deviation of the nearest-neighbour distance over dx among fluid particles, by
/// brute force: the oracle of `observe::disorder`.
fn disorder(p: &Particles) -> f64 {
    let fluid: Vec<Vec2> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.pos[i])
        .collect();
    let d: Vec<f64> = fluid
        .iter()
        .enumerate()
        .map(|(i, a)| {
            fluid
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, b)| (a - b).norm())
                .fold(f64::INFINITY, f64::min)
                / DX
        })
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
}

fn volume(p: &Particles) -> f64 {
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.mass[i] / p.rho[i])
        .sum()
}

#[test]
fn shifting_regularises_a_disordered_block_and_keeps_its_volume() {
    let steps = 200;
    let mut on = jittered_box(true);
    let mut off = jittered_box(false);
    let start = disorder(on.particles());
    let v0 = volume(on.particles());
    for _ in 0..steps {
        on.step().unwrap();
        off.step().unwrap();
    }
    let (d_on, d_off) = (disorder(on.particles()), disorder(off.particles()));
    for (oracle, p) in [(start, None), (d_on, Some(&on)), (d_off, Some(&off))] {
        let observed = match p {
            Some(s) => meltsph::observe::disorder(s.particles(), DX),
            None => meltsph::observe::disorder(jittered_box(true).particles(), DX),
        };
        assert!(
            (observed - oracle).abs() < 1e-12,
            "observe::disorder {observed} against the brute-force {oracle}"
        );
    }
    assert!(start > 0.05, "the jitter: {start}");
    assert!(
        d_on < 0.5 * d_off && d_on < 0.25 * start,
        "disorder {start} -> {d_on} with shifting, {d_off} without"
    );
    let dv = (volume(on.particles()) - v0).abs() / v0;
    println!(
        "disorder {start} -> {d_on} (shifting), {d_off} (off); volume change {dv:e}; barrier pairs {}",
        on.counters().barrier_pairs
    );
    assert!(dv < 1e-3, "volume changed by {dv}");
    assert!(on.counters().largest_shift <= 0.1 * DX * (1.0 + 1e-12));
    // No particle left the box.
    let l = 20.0 * DX;
    for i in (0..on.particles().len()).filter(|&i| on.particles().kind[i] == Kind::Fluid) {
        let x = on.particles().pos[i];
        assert!(x.x > 0.0 && x.x < l && x.y > 0.0 && x.y < l, "{x:?}");
    }
}

#[test]
fn shifting_is_bitwise_identical_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = jittered_box(true);
            for _ in 0..30 {
                sim.step().unwrap();
            }
            (sim.particles().clone(), sim.counters().barrier_pairs)
        })
    };
    let (a, na) = run(1);
    let (b, nb) = run(2);
    assert_eq!(a.pos, b.pos);
    assert_eq!(a.vel, b.vel);
    assert_eq!(a.rho, b.rho);
    assert_eq!(na, nb);
}

#[test]
fn the_shift_of_a_mirror_symmetric_droplet_is_mirror_symmetric() {
    // A disc of radius 10 dx, displaced by a smooth field that is even in y for x and odd for
    // y: the scene is its own mirror image about y = 0, so the classes must agree between a
    // particle and its mirror and the shifts must be mirror images, to round-off.
    let r = 10.0 * DX;
    let mut p = Particles::new();
    for x in meltsph::geometry::lattice_disc(Vec2::zeros(), r, DX) {
        let d = Vec2::new(
            0.08 * DX * (3.0 * x.x / r).sin() * (2.0 * x.y / r).cos(),
            0.08 * DX * (2.0 * x.x / r).cos() * (3.0 * x.y / r).sin(),
        );
        p.push(Kind::Fluid, x + d, Vec2::zeros(), RHO, RHO * DX * DX);
    }
    let (sh, class) = shifts_of(&p, &Shifting::default());
    let mut checked = 0;
    for i in 0..p.len() {
        let m = Vec2::new(p.pos[i].x, -p.pos[i].y);
        let j = nearest(&p, m);
        assert!((p.pos[j] - m).norm() < 1e-12 * DX, "no mirror of {i}");
        assert_eq!(class[i], class[j], "classes of {i} and its mirror {j}");
        let (a, b) = (sh[i].dr, sh[j].dr);
        assert!(
            (a.x - b.x).abs() <= 1e-9 * a.norm().max(1e-6 * DX)
                && (a.y + b.y).abs() <= 1e-9 * a.norm().max(1e-6 * DX),
            "shift of {i} {a:?} and of its mirror {j} {b:?}"
        );
        checked += usize::from(a.norm() > 1e-4 * DX);
    }
    assert!(checked > p.len() / 2, "only {checked} particles shifted");
}

/// The largest distance over dx between a particle and the mirror image (about y = 0) of its
/// partner `mirror[id]`.
fn mirror_asymmetry(p: &Particles, mirror: &[usize]) -> f64 {
    let idx = p.index_of_id();
    (0..p.len())
        .map(|id| {
            let (i, j) = (idx[id], idx[mirror[id]]);
            (p.pos[i].x - p.pos[j].x).abs() + (p.pos[i].y + p.pos[j].y).abs()
        })
        .fold(0.0, f64::max)
        / DX
}

#[test]
fn the_collision_stays_mirror_symmetric_with_shifting() {
    // Two lattice discs of radius 10 dx meeting at 1 m/s (droplet-collision at its quick
    // resolution, the paper's geometric tension): the scene is its own mirror image about y = 0, and must
    // stay so to round-off. On the axis of the neck the surface neighbours of a transitional
    // particle surround it and the sum of Eq. (52) cancels; projecting the shift on the
    // direction of the remainder grew the round-off asymmetry tenfold per step (1e-9 dx after
    // 100 steps, against 1e-14 without shifting).
    let r0 = 10.0 * DX;
    let mut p = Particles::new();
    for side in [-1.0, 1.0] {
        let c = Vec2::new(side * (r0 + 0.5 * DX), 0.0);
        for x in meltsph::geometry::lattice_disc(c, r0, DX) {
            p.push(Kind::Fluid, x, Vec2::new(-x.x / r0, 0.0), 1.0, DX * DX);
        }
    }
    let mirror: Vec<usize> = (0..p.len())
        .map(|i| nearest(&p, Vec2::new(p.pos[i].x, -p.pos[i].y)))
        .collect();
    let mut ph = Physics::new(DX, 1.0, 50.0);
    ph.viscosity = Some(meltsph::physics::Viscosity::Constant { mu: 0.005 });
    ph.density_diffusion = Some(meltsph::physics::DensityDiffusion::molteni_colagrossi(0.1));
    ph.xsph = Some(meltsph::physics::Xsph { eps: 0.5 });
    ph.surface = Some(meltsph::surface::SurfacePhysics::tension(
        0.1,
        meltsph::surface::CurvatureScheme::Geometric,
    ));
    ph.shifting = Some(Shifting::at_mach(0.04));
    let mut sim = Simulation::new(p, ph).unwrap();
    for _ in 0..100 {
        sim.step().unwrap();
    }
    let a = mirror_asymmetry(sim.particles(), &mirror);
    assert!(sim.counters().largest_shift > 1e-3 * DX);
    println!("mirror asymmetry {a:e} dx after 100 steps");
    assert!(a < 1e-12, "mirror asymmetry {a:e} dx after 100 steps");
}
