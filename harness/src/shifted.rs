//! The shifting variants of a case (issue 13): the case's own scene with the particle shifting
//! of Eqs. (49)-(53) and the barrier forces of Eqs. (54)-(55) switched on, at the scene's
//! alpha_s and at half and twice it, and the rows that compare them with the run they change:
//! a shifting scheme must not move the free surface, lose volume or change the physics.

use meltsph::shifting::{Barrier, Shifting};
use meltsph::{Particles, Physics, observe};
use serde::{Deserialize, Serialize};

use crate::metrics::MetricRow;

/// One shifting variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShiftingRun {
    /// alpha_s of the scene (its Mach number: [`Shifting::at_mach`]).
    Nominal,
    /// Half the scene's alpha_s (insensitivity).
    Half,
    /// Twice the scene's alpha_s (insensitivity).
    Double,
}

impl ShiftingRun {
    /// Every run, nominal first.
    pub const ALL: [Self; 3] = [Self::Nominal, Self::Half, Self::Double];
    /// The names, for the parameter spec.
    pub const NAMES: &'static [&'static str] = &["nominal", "half", "double"];

    /// The factor on the scene's alpha_s.
    pub fn factor(self) -> f64 {
        match self {
            Self::Nominal => 1.0,
            Self::Half => 0.5,
            Self::Double => 2.0,
        }
    }

    /// The variant's name: `base-shifting`, `base-shifting-half`, `base-shifting-double`.
    pub fn variant(self, base: &str) -> String {
        match self {
            Self::Nominal => format!("{base}-shifting"),
            Self::Half => format!("{base}-shifting-half"),
            Self::Double => format!("{base}-shifting-double"),
        }
    }

    /// The name of the variant of `base` that `run` selects: `base` itself without shifting.
    pub fn variant_of(run: Option<Self>, base: &str) -> String {
        run.map_or_else(|| base.to_string(), |r| r.variant(base))
    }

    /// Switches shifting (at `factor` times the scene's Mach number `mach`) and, when
    /// `barrier`, the barrier forces (k_e, k_v of [`Barrier::for_scene`]) on in `physics`.
    pub fn switch_on(self, physics: &mut Physics, mach: f64, barrier: bool) {
        physics.shifting = Some(Shifting::at_mach(self.factor() * mach));
        physics.barrier = barrier.then(|| Barrier::for_scene(physics.h(), physics.c0));
    }
}

/// The rows of a run that ended in `sim`: its [`volume_rows`] and, when the run shifted, its
/// [`counter_rows`].
pub fn run_rows(
    variant: &str,
    sim: &meltsph::Simulation,
    initial_volume: f64,
    dx: f64,
) -> Vec<MetricRow> {
    let mut rows = volume_rows(variant, sim.particles(), initial_volume);
    if sim.physics().shifting.is_some() {
        rows.extend(counter_rows(variant, sim, dx));
    }
    rows
}

/// The rows every shifting variant adds: the barrier activations (distinct pairs closer than
/// r_b* = 0.9 dx, summed over every evaluation of the rates, and their mean per evaluation)
/// and the largest shift of one step over dx.
pub fn counter_rows(variant: &str, sim: &meltsph::Simulation, dx: f64) -> Vec<MetricRow> {
    let c = sim.counters();
    // The solver counts a pair from both ends.
    let pairs = 0.5 * c.barrier_pairs as f64;
    vec![
        MetricRow::info(variant, "barrier_pairs", pairs, "1"),
        MetricRow::info(
            variant,
            "barrier_pairs_per_evaluation",
            pairs / c.barrier_evaluations.max(1) as f64,
            "1",
        ),
        MetricRow::info(variant, "largest_shift_over_dx", c.largest_shift / dx, "1"),
    ]
}

/// The fluid's volume sum m / rho at the end (`volume`, m^2 per unit depth) and its relative
/// change since the start (`volume_change_from_start`): the compression the pressure causes
/// (p / (rho0 c0^2) of the weakly-compressible model) and whatever a scheme adds. The
/// shifting variants gate the change against the run without shifting (`volume_change`, from
/// [`change_rows`]).
pub fn volume_rows(variant: &str, p: &Particles, initial_volume: f64) -> Vec<MetricRow> {
    let v = observe::fluid_volume(p);
    vec![
        MetricRow::info(variant, "volume", v, "m^2"),
        MetricRow::info(
            variant,
            "volume_change_from_start",
            v / initial_volume - 1.0,
            "1",
        ),
    ]
}

/// How `changed` differs from `base` in each metric of `metrics`: rows `<metric>_change` in
/// `changed`'s variant, |value - base value| (in the metric's unit), or relative to |base| when
/// `relative` (unit 1). A metric that either run lacks gives no row (a gate on it then fails
/// for want of a row).
pub fn change_rows(
    changed: &[MetricRow],
    base: &[MetricRow],
    metrics: &[&str],
    relative: bool,
) -> Vec<MetricRow> {
    let find = |rows: &[MetricRow], m: &str| rows.iter().find(|r| r.metric == m).cloned();
    metrics
        .iter()
        .filter_map(|m| {
            let (c, b) = (find(changed, m)?, find(base, m)?);
            let d = (c.value - b.value).abs();
            let (value, unit) = if relative {
                (d / b.value.abs(), "1".to_string())
            } else {
                (d, c.unit.clone())
            };
            Some(MetricRow::info(
                c.variant,
                format!("{m}_change"),
                value,
                unit,
            ))
        })
        .collect()
}
