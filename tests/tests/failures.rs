//! A run that fails is recorded as failed and not forgotten: a NaN in the state names the case,
//! the step, the particle and the quantity, leaves an earlier good report in place and marks
//! the case (`last-run-failed.json`), which `summary.csv` and the report keep when other cases
//! run; a run that completes with a failing gate writes its report with the mark; a passing
//! run clears it. A run under overridden parameters is labelled non-standard.

use harness::case::{Case, CaseDef, CaseError, CaseOutput, Profile, RunContext};
use harness::case_params;
use harness::metrics::{MetricRow, Parameters, Verdict, read_csv};
use harness::params::Allowed;
use harness::run::{FAILURE_MARKER, FailureMarker, Options, exit_code, run_cases};
use meltsph::geometry::lattice_block;
use meltsph::{Kind, Particles, Physics, Simulation, Vec2};
use serde_json::{Value, json};
use std::path::Path;

case_params! {
    /// A case that poisons its own state, or reports a value.
    pub struct PoisonParams {
        /// Particle spacing.
        dx: f64 = 0.01, "m", Allowed::positive();
        /// Whether to inject the NaN.
        poison: bool = true, "-", Allowed::Any;
        /// The value reported as the gated metric `error` (the gate: at most 1).
        error: f64 = 0.5, "1", Allowed::Any;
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
    Ok(CaseOutput {
        metrics: vec![MetricRow::info("blob", "error", p.error, "1")],
        ..Default::default()
    })
}

fn case(id: &'static str) -> CaseDef<PoisonParams> {
    CaseDef {
        id,
        description: "a stand-in that can poison its state",
        profile: |_| json!({"poison": false}),
        run: poison_run,
        particles: |p| harness::size::lattice(0.1, 0.1, p.dx),
    }
}

/// A reference directory for the stand-ins: a README and one gate, `error` <= 1.
fn references(root: &Path, ids: &[&str]) {
    for id in ids {
        let dir = root.join(id);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("README.md"), format!("# {id}\n\nA stand-in.\n")).unwrap();
        std::fs::write(
            dir.join("gates.json"),
            r#"{"gates": [{"metric": "error", "variant": "blob", "threshold": 1, "justification": "a stand-in"}]}"#,
        )
        .unwrap();
    }
}

fn options(out: &Path, refs: &Path, set: Value) -> Options {
    Options {
        profile: Profile::Quick,
        out: out.to_path_buf(),
        layers: match set {
            Value::Object(m) if !m.is_empty() => vec![m],
            _ => Vec::new(),
        },
        threads: 1,
        reference_root: refs.to_path_buf(),
        quiet: true,
        vtk: None,
        checkpoint_every: None,
    }
}

#[test]
fn a_failure_is_marked_kept_in_the_summary_and_cleared_by_a_pass() {
    let dir = tempfile::tempdir().unwrap();
    let (out, refs) = (dir.path().join("reports"), dir.path().join("refs"));
    references(&refs, &["poison", "other"]);
    let (poison, other) = (case("poison"), case("other"));
    let registry: Vec<&dyn Case> = vec![&poison, &other];
    let run = |c: &dyn Case, set: Value| run_cases(&[c], &registry, &options(&out, &refs, set));
    let summary = || std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let readme = || harness::report::render(&out, &registry, &refs).unwrap();

    // A good run first: no marker.
    let good = run(&poison, json!({})).unwrap();
    assert_eq!(exit_code(&good), 0);
    let before = std::fs::read_to_string(out.join("poison/metrics.csv")).unwrap();
    assert!(!out.join("poison").join(FAILURE_MARKER).exists());

    // Then the poisoned one: it names the case, the step and the particle.
    let bad = run(&poison, json!({"poison": true})).unwrap();
    assert_eq!(exit_code(&bad), 1);
    let msg = bad[0].error.clone().expect("the case failed");
    for needle in [
        "case poison",
        "variant blob",
        "step 2",
        "particle ",
        " at (",
        " m has a non-finite ",
    ] {
        assert!(msg.contains(needle), "`{msg}` lacks `{needle}`");
    }
    let after = std::fs::read_to_string(out.join("poison/metrics.csv")).unwrap();
    assert_eq!(before, after, "the failed run overwrote the good report");
    let marker = FailureMarker::read(&out.join("poison")).unwrap().unwrap();
    assert_eq!(marker.stopped.as_deref(), Some(msg.as_str()));
    assert_eq!(marker.parameters, Parameters::Overridden);
    assert!(
        summary().contains("poison,,completed,0,1,1,0,fail,,overridden"),
        "{}",
        summary()
    );

    // Another case runs: the summary and the report keep the failure.
    assert_eq!(exit_code(&run(&other, json!({})).unwrap()), 0);
    assert!(summary().contains("poison,,completed,0,1,1,0,fail"));
    let text = readme();
    assert!(
        text.contains("The last run failed: [poison](#poison) (stopped).")
            && text.contains("> **The last run failed** (profile `quick`")
            && text.contains("The files below are those of an earlier run."),
        "{text}"
    );

    // A run that completes with a failing gate replaces the report, with the mark.
    let failing = run(&poison, json!({"error": 2.0})).unwrap();
    assert_eq!(exit_code(&failing), 1);
    let marker = FailureMarker::read(&out.join("poison")).unwrap().unwrap();
    assert_eq!(marker.stopped, None);
    assert_eq!(marker.failed_gates, vec!["blob error = 2"]);
    let text = readme();
    assert!(
        text.contains("(failing gates)") && text.contains("1 gate fails below: blob error = 2"),
        "{text}"
    );

    // A passing run clears it.
    assert_eq!(exit_code(&run(&poison, json!({})).unwrap()), 0);
    assert!(!out.join("poison").join(FAILURE_MARKER).exists());
    assert!(!summary().contains(",fail,"), "{}", summary());
    assert!(!readme().contains("The last run failed"));
}

#[test]
fn a_first_run_that_stops_leaves_only_the_marker() {
    let dir = tempfile::tempdir().unwrap();
    let (out, refs) = (dir.path().join("reports"), dir.path().join("refs"));
    references(&refs, &["poison"]);
    let poison = case("poison");
    let registry: Vec<&dyn Case> = vec![&poison];
    let bad = run_cases(
        &[&poison],
        &registry,
        &options(&out, &refs, json!({"poison": true})),
    )
    .unwrap();
    assert_eq!(exit_code(&bad), 1);
    let names: Vec<String> = std::fs::read_dir(out.join("poison"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec![FAILURE_MARKER]);
    let text = harness::report::render(&out, &registry, &refs).unwrap();
    assert!(
        text.contains("## poison") && text.contains("No earlier run left a report."),
        "{text}"
    );
}

#[test]
fn a_run_under_overridden_parameters_is_labelled_non_standard() {
    let dir = tempfile::tempdir().unwrap();
    let (out, refs) = (dir.path().join("reports"), dir.path().join("refs"));
    references(&refs, &["poison"]);
    let poison = case("poison");
    let registry: Vec<&dyn Case> = vec![&poison];
    let run = |set: Value| run_cases(&[&poison], &registry, &options(&out, &refs, set)).unwrap();
    let meta = || -> Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("poison/params.json")).unwrap())
            .unwrap()
    };

    // The profile's own parameters (the quick profile sets poison = false itself).
    let r = run(json!({}));
    assert!(r[0].overrides.is_empty());
    let rows = read_csv(&out.join("poison/metrics.csv")).unwrap();
    assert!(
        rows.iter()
            .all(|r| r.parameters == Some(Parameters::Profile))
    );
    let m = meta();
    assert_eq!(m["parameters"], "profile");
    assert_eq!(m["overrides"], json!({}));
    assert_eq!(
        m["non_default"],
        json!({"poison": {"value": false, "default": true}})
    );
    // The commit of the code: a hash under git, `unknown` without.
    let commit = m["git"]["commit"].as_str().unwrap();
    assert!(
        commit == "unknown"
            || (commit.len() == 40 && commit.chars().all(|c| c.is_ascii_hexdigit())),
        "{commit}"
    );

    // A parameter set for the run: every row and the summary say so.
    let r = run(json!({"dx": 0.02, "error": 0.25}));
    assert_eq!(
        r[0].overrides,
        json!({"dx": 0.02, "error": 0.25})
            .as_object()
            .unwrap()
            .clone()
    );
    let rows = read_csv(&out.join("poison/metrics.csv")).unwrap();
    let gate = rows.iter().find(|r| r.metric == "error").unwrap();
    assert_eq!(gate.pass, Some(Verdict::Pass));
    assert_eq!(gate.parameters, Some(Parameters::Overridden));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(
        summary.contains("poison,blob,error,0.25,1,,1,pass,,overridden"),
        "{summary}"
    );
    assert_eq!(meta()["overrides"], json!({"dx": 0.02, "error": 0.25}));
    let text = harness::report::render(&out, &registry, &refs).unwrap();
    assert!(
        text.contains("**pass** (non-standard)")
            && text.contains("> **Non-standard run**: parameters set for this run: `dx` = 0.02 m, `error` = 0.25.")
            && text.contains("1 gate was obtained under overridden parameters"),
        "{text}"
    );
}
