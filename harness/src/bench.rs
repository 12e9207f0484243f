//! `harness bench`: fixed-length runs (a fixed number of steps, not an end time, so that two
//! versions of the code compare like with like) of the cases' scenes at several sizes and
//! thread counts, written to `performance.csv`:
//! `case,particles,steps,rebuilds,threads,wall_time_s,particle_steps_per_s,bytes_per_particle`.
//!
//! Each configuration is run after a few warm-up steps, at least `repeats` times and until its
//! timed runs add up to `min_seconds` (at most `MAX_REPEATS` runs), so that the small sizes,
//! whose runs last tens of milliseconds, get as many runs as it takes for a burst of load on a
//! shared machine not to set the median; the whole sweep is made `rounds` times (3), and the row
//! holds the median wall time of the runs of every round. The runs of one
//! thread count follow one another, as the steps of a long run do: when the thread counts took
//! turns run by run, the 2-thread runs were 5-15 % slower on this machine (2 vCPUs under KVM;
//! a vCPU left idle through a 1-thread run wakes slower at first), which a user's long run does
//! not see. `rebuilds` counts the neighbour-list rebuilds inside the timed steps (a
//! scene that starts at rest, like the dam break, may have none there, while a developed
//! flow rebuilds every few steps; `neighbours/rebuild` of the criterion benches prices one).
//! `bytes_per_particle` is the heap memory the simulation holds (particles, neighbour lists,
//! scratch buffers) divided by the particle count.

use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::{Duration, Instant};

use meltsph::surface::CurvatureScheme;
use meltsph::{Particles, Physics, Simulation};

use crate::cases::{dam_break, square_droplet, texturing};
use crate::output::write_atomic;

/// One row of `performance.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    /// Scene name.
    pub case: String,
    /// Particles (fluid and wall).
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Neighbour-list rebuilds during the timed steps.
    pub rebuilds: u64,
    /// Worker threads.
    pub threads: usize,
    /// Median wall time of the timed steps (s).
    pub wall_time_s: f64,
    /// particles x steps / wall time.
    pub particle_steps_per_s: f64,
    /// Heap bytes held by the simulation per particle.
    pub bytes_per_particle: f64,
}

/// Where the time of a configuration goes: the phase, its seconds over the timed steps of the
/// last repeat, and its fraction of the step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseRow {
    /// Scene name.
    pub case: String,
    /// Particles.
    pub particles: usize,
    /// Worker threads.
    pub threads: usize,
    /// Phase of the step (see `meltsph::simulation::PhaseTimes`).
    pub phase: String,
    /// Seconds spent in it.
    pub seconds: f64,
    /// Fraction of the summed phases.
    pub fraction: f64,
}

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Timed steps per run.
    pub steps: u64,
    /// Warm-up steps before timing (the first neighbour build, page faults).
    pub warmup: u64,
    /// Least number of repeats; the median is kept.
    pub repeats: usize,
    /// Repeats continue until the timed runs of a configuration add up to this (s), per round.
    pub min_seconds: f64,
    /// Sweeps over every configuration; a configuration's row is the median of its runs of
    /// every round, so that a burst of load on the machine, which lasts seconds, falls on the
    /// runs of one round only.
    pub rounds: usize,
    /// Thread counts to measure.
    pub threads: Vec<usize>,
    /// Approximate counts of particles of material (fluid, and solid where a scene melts).
    pub sizes: Vec<usize>,
    /// The scenes to measure, by name ([`scenes`]); empty: every scene.
    pub scenes: Vec<String>,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self {
            steps: 20,
            warmup: 3,
            repeats: 3,
            min_seconds: 1.0,
            rounds: 3,
            threads: vec![1, 2],
            sizes: vec![10_000, 40_000, 160_000, 400_000],
            scenes: Vec::new(),
        }
    }
}

/// A scene builder: the scene with about `n` particles of material (fluid, and solid where a
/// scene melts).
type Builder = fn(usize) -> (Particles, Physics);

/// The dam break (fluid core only) with about `n` fluid particles.
pub fn dam_break_scene(n: usize) -> (Particles, Physics) {
    let mut p = dam_break::DamBreakParams::default();
    p.dx = (2.0 * p.a * p.a / n as f64).sqrt();
    dam_break::scene(&p)
}

/// The square droplet with the geometric scheme and about `n` particles. The first steps of a
/// finely resolved square compress its corners by more than the case's density-error limit
/// (a stop meant for accuracy runs); the bench measures cost, so the limit is lifted.
pub fn square_droplet_scene(n: usize) -> (Particles, Physics) {
    let mut p = square_droplet::SquareDropletParams::default();
    p.dx = p.length / (n as f64).sqrt();
    let (particles, mut physics) = square_droplet::scene(&p, CurvatureScheme::Geometric);
    physics.density_error_limit = None;
    (particles, physics)
}

/// The dam break with heat transfer on: conduction (fused into the fluid pair loop) and a
/// Gaussian beam of Eq. (65) moving over the column's top, absorbed by the laser grid; its
/// ratio to `dam-break` at the same size is the cost of the thermal terms.
pub fn dam_break_heated_scene(n: usize) -> (Particles, Physics) {
    let (mut particles, mut physics) = dam_break_scene(n);
    particles.enable_temperature(300.0);
    physics.conduction = Some(meltsph::physics::Conduction::constant(0.6, 4186.0));
    let p = dam_break::DamBreakParams::default();
    physics.laser = Some(meltsph::laser::Laser {
        beam: meltsph::laser::Beam::Moving {
            power: 100.0,
            radius: 0.1 * p.a,
            start: 0.0,
            end: f64::INFINITY,
            x0: 0.0,
            speed: 0.1,
        },
        absorptivity: 0.5,
        grid: meltsph::laser::AbsorptionGrid::covering(-0.1 * p.a, 4.1 * p.a, physics.dx),
    });
    (particles, physics)
}

/// The texturing pulse of Section 6.1 with about `n` particles (the case's domain, dx chosen
/// for the count) and a melt pool already formed ([`texturing::pool_scene`]): every term of a
/// melt-pool step at once.
pub fn texturing_scene(n: usize) -> (Particles, Physics) {
    let mut p = texturing::TexturingParams::default();
    p.dx = (2.0 * p.half_width * p.depth / n as f64).sqrt();
    let mat = crate::material::load(&p.material).expect("the material file of reference-data");
    texturing::pool_scene(&p, &mat)
}

/// The scenes `bench` measures.
pub fn scenes() -> Vec<(&'static str, Builder)> {
    vec![
        ("dam-break", dam_break_scene as Builder),
        ("dam-break-heated", dam_break_heated_scene as Builder),
        ("square-droplet-geometric", square_droplet_scene as Builder),
        ("texturing", texturing_scene as Builder),
    ]
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// The most runs of one configuration.
pub const MAX_REPEATS: usize = 31;

/// One timed run: its wall time, and what the simulation reports after it.
struct Run {
    time: Duration,
    particles: usize,
    bytes: usize,
    rebuilds: u64,
    phases: Vec<(&'static str, f64)>,
}

fn run_once(case: &str, build: Builder, n: usize, opts: &BenchOptions) -> anyhow::Result<Run> {
    let (p, ph) = build(n);
    let mut sim = Simulation::new(p, ph).with_context(|| format!("building {case}"))?;
    for _ in 0..opts.warmup {
        sim.step().with_context(|| format!("{case} warm-up"))?;
    }
    let before = sim.phase_times().entries();
    let rebuilds_before = sim.counters().rebuilds;
    let t0 = Instant::now();
    for _ in 0..opts.steps {
        sim.step().with_context(|| format!("{case} timed steps"))?;
    }
    let time = t0.elapsed();
    let phases = sim
        .phase_times()
        .entries()
        .iter()
        .zip(before)
        .map(|(a, b)| (a.0, a.1 - b.1))
        .collect();
    Ok(Run {
        time,
        particles: sim.particles().len(),
        bytes: sim.heap_bytes(),
        rebuilds: sim.counters().rebuilds - rebuilds_before,
        phases,
    })
}

/// Times one scene at one size on every thread count of `opts`: the runs of each thread count.
fn measure_round(
    case: &str,
    build: Builder,
    n: usize,
    opts: &BenchOptions,
) -> anyhow::Result<Vec<Vec<Run>>> {
    let mut all = Vec::new();
    for &threads in &opts.threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let mut runs: Vec<Run> = Vec::new();
        let mut spent = Duration::ZERO;
        while runs.len() < opts.repeats.max(1)
            || (spent.as_secs_f64() < opts.min_seconds && runs.len() < MAX_REPEATS)
        {
            let run = pool.install(|| run_once(case, build, n, opts))?;
            spent += run.time;
            runs.push(run);
        }
        all.push(runs);
    }
    Ok(all)
}

/// The row of one configuration from its runs (the median time), and the phase rows of its
/// last run.
fn summarise(case: &str, threads: usize, runs: &[Run], steps: u64) -> (BenchRow, Vec<PhaseRow>) {
    let last = runs.last().expect("at least one run");
    let (particles, bytes, rebuilds) = (last.particles, last.bytes, last.rebuilds);
    let total: f64 = last.phases.iter().map(|s| s.1).sum();
    let phases = last
        .phases
        .iter()
        .map(|&(phase, seconds)| PhaseRow {
            case: case.to_string(),
            particles,
            threads,
            phase: phase.to_string(),
            seconds,
            fraction: seconds / total.max(1e-300),
        })
        .collect();
    let t = median(runs.iter().map(|r| r.time).collect()).as_secs_f64();
    let row = BenchRow {
        case: case.to_string(),
        particles,
        steps,
        rebuilds,
        threads,
        wall_time_s: t,
        particle_steps_per_s: particles as f64 * steps as f64 / t,
        bytes_per_particle: bytes as f64 / particles as f64,
    };
    (row, phases)
}

/// Refuses a scene name that [`scenes`] does not have, naming the allowed ones.
pub fn check_scenes(names: &[String]) -> Result<(), String> {
    let known: Vec<&str> = scenes().iter().map(|s| s.0).collect();
    match names.iter().find(|n| !known.contains(&n.as_str())) {
        Some(bad) => Err(format!(
            "bench: --scenes: no scene `{bad}` (one of {})",
            known.join(", ")
        )),
        None => Ok(()),
    }
}

/// Runs every scene at every size and thread count, `rounds` times over, and writes
/// `out/performance.csv` and `out/performance_phases.csv`.
pub fn run(out: &Path, opts: &BenchOptions) -> anyhow::Result<Vec<BenchRow>> {
    check_scenes(&opts.scenes).map_err(anyhow::Error::msg)?;
    let scenes: Vec<_> = scenes()
        .into_iter()
        .filter(|(s, _)| opts.scenes.is_empty() || opts.scenes.iter().any(|n| n == s))
        .collect();
    // runs[scene][size][thread count]
    let mut runs: Vec<Vec<Vec<Vec<Run>>>> = scenes
        .iter()
        .map(|_| {
            opts.sizes
                .iter()
                .map(|_| opts.threads.iter().map(|_| Vec::new()).collect())
                .collect()
        })
        .collect();
    for _ in 0..opts.rounds.max(1) {
        for ((case, build), per_size) in scenes.iter().zip(&mut runs) {
            for (&n, per_thread) in opts.sizes.iter().zip(per_size.iter_mut()) {
                for (done, new) in per_thread
                    .iter_mut()
                    .zip(measure_round(case, *build, n, opts)?)
                {
                    done.extend(new);
                }
            }
        }
    }
    let mut rows = Vec::new();
    let mut phase_rows = Vec::new();
    for ((case, _), per_size) in scenes.iter().zip(&runs) {
        for per_thread in per_size {
            for (&threads, runs) in opts.threads.iter().zip(per_thread) {
                let (row, phases) = summarise(case, threads, runs, opts.steps);
                phase_rows.extend(phases);
                println!(
                    "{:<26} {:>8} particles {:>2} threads {:>9.3e} particle-steps/s {:>6.0} B/particle",
                    row.case,
                    row.particles,
                    row.threads,
                    row.particle_steps_per_s,
                    row.bytes_per_particle
                );
                rows.push(row);
            }
        }
    }
    std::fs::create_dir_all(out)?;
    write_atomic(&out.join("performance.csv"), |tmp| {
        let mut w = csv::Writer::from_path(tmp)?;
        for r in &rows {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok(())
    })?;
    write_atomic(&out.join("performance_phases.csv"), |tmp| {
        let mut w = csv::Writer::from_path(tmp)?;
        for r in &phase_rows {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok(())
    })?;
    Ok(rows)
}

/// The report's performance section from `out/performance.csv` and
/// `out/performance_phases.csv` (empty text when `bench` has not written them).
pub fn report_section(out: &Path) -> anyhow::Result<String> {
    use std::fmt::Write as _;
    let path = out.join("performance.csv");
    if !path.exists() {
        return Ok(String::new());
    }
    let rows: Vec<BenchRow> = csv::Reader::from_path(&path)
        .with_context(|| format!("reading {}", path.display()))?
        .deserialize()
        .collect::<Result<_, _>>()
        .with_context(|| format!("parsing {}", path.display()))?;
    let phases_path = out.join("performance_phases.csv");
    let phases: Vec<PhaseRow> = if phases_path.exists() {
        csv::Reader::from_path(&phases_path)?
            .deserialize()
            .collect::<Result<_, _>>()
            .with_context(|| format!("parsing {}", phases_path.display()))?
    } else {
        Vec::new()
    };
    let mut s = String::new();
    s.push_str(
        "## Performance

",
    );
    s.push_str(
        "`harness bench`: fixed numbers of steps, the median of the runs of every round (at least `--repeats` per round, and until they add up to `--min-seconds`), particles counting \
         walls ([performance.csv](performance.csv), [performance_phases.csv](performance_phases.csv)). \
         The machine is shared; compare ratios within one run. `2 threads / 1` is the speed-up of \
         the same configuration; the phase columns are the fractions of the step.\n\n",
    );
    let names: Vec<String> = {
        let mut v: Vec<String> = phases.iter().map(|p| p.phase.clone()).collect();
        let mut seen = std::collections::HashSet::new();
        v.retain(|p| seen.insert(p.clone()));
        v
    };
    s.push_str(
        "| case | particles | steps | rebuilds | threads | particle-steps/s | B/particle | 2 threads / 1 |",
    );
    for n in &names {
        let _ = write!(s, " {n} |");
    }
    s.push_str("\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for _ in &names {
        s.push_str(" ---: |");
    }
    s.push('\n');
    for r in &rows {
        let single = rows
            .iter()
            .find(|o| o.case == r.case && o.particles == r.particles && o.threads == 1);
        let speedup = match single {
            Some(o) if r.threads > 1 => {
                format!("{:.2}", r.particle_steps_per_s / o.particle_steps_per_s)
            }
            _ => String::new(),
        };
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {:.3e} | {:.0} | {} |",
            r.case,
            r.particles,
            r.steps,
            r.rebuilds,
            r.threads,
            r.particle_steps_per_s,
            r.bytes_per_particle,
            speedup
        );
        for n in &names {
            let f = phases
                .iter()
                .find(|p| {
                    p.case == r.case
                        && p.particles == r.particles
                        && p.threads == r.threads
                        && &p.phase == n
                })
                .map(|p| format!("{:.1} %", 100.0 * p.fraction))
                .unwrap_or_default();
            let _ = write!(s, " {f} |");
        }
        s.push('\n');
    }
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_scale_with_the_requested_size() {
        for (name, build) in scenes() {
            for n in [2_000, 8_000] {
                let (p, _) = build(n);
                // Material: fluid, and solid where a scene melts (texturing).
                let material = (0..p.len()).filter(|&i| p.kind[i].is_material()).count() as f64;
                assert!(
                    (material / n as f64 - 1.0).abs() < 0.15,
                    "{name}: {material} particles of material for {n}"
                );
            }
        }
    }

    #[test]
    fn a_small_bench_writes_its_csv() {
        let dir = tempfile::tempdir().unwrap();
        let opts = BenchOptions {
            steps: 2,
            warmup: 1,
            repeats: 1,
            min_seconds: 0.0,
            rounds: 1,
            threads: vec![1],
            sizes: vec![1_000],
            scenes: Vec::new(),
        };
        let rows = run(dir.path(), &opts).unwrap();
        assert_eq!(rows.len(), scenes().len());
        let text = std::fs::read_to_string(dir.path().join("performance.csv")).unwrap();
        assert!(text.starts_with(
            "case,particles,steps,rebuilds,threads,wall_time_s,particle_steps_per_s,bytes_per_particle\n"
        ));
        assert!(
            rows.iter()
                .all(|r| r.particle_steps_per_s > 0.0 && r.bytes_per_particle > 100.0)
        );
        let section = report_section(dir.path()).unwrap();
        assert!(section.starts_with("## Performance"));
        for r in &rows {
            assert!(
                section.contains(&format!(
                    "| {} | {} | 2 | {} | 1 |",
                    r.case, r.particles, r.rebuilds
                )),
                "{section}"
            );
        }
        assert!(section.contains("| fluid |"), "{section}");
        assert_eq!(report_section(&dir.path().join("none")).unwrap(), "");
    }
}
