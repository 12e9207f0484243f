//! A run that fails (a NaN in the state) is recorded as failed, names the case, the step, the
//! particle and the quantity, and leaves an earlier good report in place.

use harness::case::{CaseDef, CaseError, CaseOutput, Profile, RunContext};
use harness::case_params;
use harness::params::Allowed;
use harness::run::{Options, exit_code, run_cases};
use meltsph::geometry::lattice_block;
use meltsph::{Kind, Particles, Physics, Simulation, Vec2};
use serde_json::json;

case_params! {
    /// A case that poisons its own state.
    pub struct PoisonParams {
        /// Particle spacing.
        dx: f64 = 0.01, "m", Allowed::positive();
        /// Whether to inject the NaN.
        poison: bool = true, "-", Allowed::Any;
    }
}

fn poison_run(p: &PoisonParams, _ctx: &mut RunContext) -> Result<CaseOutput, CaseError> {
    let mut parts = Particles::new();
    for x in lattice_block(Vec2::zeros(), Vec2::new(0.1, 0.1), p.dx) {
        parts.push(Kind::Fluid, x, Vec2::zeros(), 1000.0, 1000.0 * p.dx * p.dx);
    }
    let mut sim =
        Simulation::new(parts, Physics::new(p.dx, 1000.0, 10.0)).map_err(CaseError::sim("blob"))?;
    sim.step().map_err(CaseError::sim("blob"))?;
    if p.poison {
        sim.particles_mut().rho[7] = f64::NAN;
    }
    sim.step().map_err(CaseError::sim("blob"))?;
    Ok(CaseOutput::default())
}

fn poison_case() -> CaseDef<PoisonParams> {
    CaseDef {
        id: "hydrostatic",
        description: "poisoned stand-in (reuses the hydrostatic reference directory)",
        profile: |_| json!({}),
        run: poison_run,
        particles: |p| harness::size::lattice(0.1, 0.1, p.dx),
    }
}

#[test]
fn a_nan_fails_the_case_and_keeps_the_old_report() {
    let out = tempfile::tempdir().unwrap();
    let case = poison_case();
    let opts = |poison: bool| Options {
        profile: Profile::Quick,
        out: out.path().to_path_buf(),
        layers: vec![json!({ "poison": poison }).as_object().unwrap().clone()],
        threads: 1,
        reference_root: harness::reference::default_root(),
        quiet: true,
        vtk: None,
    };
    // A good run first.
    let good = run_cases(&[&case], &[&case], &opts(false)).unwrap();
    assert_eq!(exit_code(&good), 0);
    let before = std::fs::read_to_string(out.path().join("hydrostatic/metrics.csv")).unwrap();
    // Then the poisoned one.
    let bad = run_cases(&[&case], &[&case], &opts(true)).unwrap();
    assert_eq!(exit_code(&bad), 1);
    let msg = bad[0].error.clone().expect("the case failed");
    for needle in [
        "case hydrostatic",
        "variant blob",
        "step 2",
        "particle ",
        " at (",
        " m has a non-finite ",
    ] {
        assert!(msg.contains(needle), "`{msg}` lacks `{needle}`");
    }
    let after = std::fs::read_to_string(out.path().join("hydrostatic/metrics.csv")).unwrap();
    assert_eq!(before, after, "the failed run overwrote the good report");
    let summary = std::fs::read_to_string(out.path().join("summary.csv")).unwrap();
    assert!(
        summary.contains("hydrostatic,,completed,0,1,1,0,fail"),
        "{summary}"
    );
}
