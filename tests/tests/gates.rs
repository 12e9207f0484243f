//! Every registered case at its quick profile, one test per case (so that a failure names its
//! case): it must complete, every gate must hold (recorded expected failures excepted), its
//! scene estimate must match the particles it ran, and then its rounded metrics must match
//! the snapshot. `every_registered_case_has_a_test` fails when a case is registered without a
//! line in `case_tests!`.

use harness::case::{Case, Profile};
use harness::cases::registry;
use harness::metrics::{MetricRow, Verdict, round_sig};
use harness::run::{Options, run_cases};

/// Rows that depend on the machine's speed are not snapshotted.
const TIMING: [&str; 6] = [
    "wall_time_s",
    "particle_steps_per_s",
    "time_per_evaluation_s",
    "time_per_analysis_s",
    "moments_time_s",
    "detection_time_s",
];

fn snapshot_text(rows: &[MetricRow]) -> String {
    let mut out = String::from("variant,metric,value,unit,reference,threshold,pass\n");
    for r in rows.iter().filter(|r| !TIMING.contains(&r.metric.as_str())) {
        let num = |x: Option<f64>| {
            x.map(|v| format!("{}", round_sig(v, 4)))
                .unwrap_or_default()
        };
        // A band's bounds read `lower..upper`.
        let threshold = match r.lower {
            Some(lo) => format!("{}..{}", num(Some(lo)), num(r.threshold)),
            None => num(r.threshold),
        };
        out.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            r.variant,
            r.metric,
            num(Some(r.value)),
            r.unit,
            num(r.reference),
            threshold,
            r.pass.map(|p| p.to_string()).unwrap_or_default()
        ));
    }
    out
}

fn find(id: &str) -> &'static dyn Case {
    registry()
        .into_iter()
        .find(|c| c.id() == id)
        .unwrap_or_else(|| panic!("case {id} is not registered"))
}

/// Runs `id` at the quick profile and checks it, gates first, then the snapshot.
fn check_case(id: &str) {
    let case = find(id);
    let out = tempfile::tempdir().unwrap();
    let reg = registry();
    let opts = Options {
        profile: Profile::Quick,
        out: out.path().to_path_buf(),
        layers: Vec::new(),
        threads: 2,
        reference_root: harness::reference::default_root(),
        quiet: true,
        vtk: None,
        checkpoint_every: None,
    };
    let results = run_cases(&[case], &reg, &opts).expect("the harness runs");
    let r = &results[0];
    if let Some(e) = &r.error {
        panic!("case {id} did not complete: {e}");
    }
    let failures: Vec<String> = r
        .rows
        .iter()
        .filter(|x| x.pass == Some(Verdict::Fail))
        .map(|row| {
            format!(
                "{} {} = {} (threshold {:?}, lower {:?}, reference {:?})",
                row.variant, row.metric, row.value, row.threshold, row.lower, row.reference
            )
        })
        .collect();
    assert!(
        failures.is_empty(),
        "case {id}: gates failed at the quick profile:\n{}\nnotes:\n{}",
        failures.join("\n"),
        r.notes.join("\n")
    );
    assert!(
        r.rows.iter().any(|x| x.threshold.is_some()),
        "case {id} has no gate at the quick profile"
    );
    // The contract's files exist.
    for f in ["metrics.csv", "params.json", "timeseries.csv"] {
        assert!(out.path().join(id).join(f).exists(), "{id} lacks {f}");
    }
    for p in &r.plots {
        assert!(out.path().join(id).join(p).exists(), "{id} lacks plot {p}");
    }
    assert!(out.path().join("summary.csv").exists());
    // The scene estimate that guards against huge scenes is that of the scenes run: at least
    // the largest, and within 25 % of it (the disc estimates add a spacing to the radius).
    let params = case.defaults(Profile::Quick).unwrap();
    let estimate = case.particles(&params).unwrap();
    let largest = r
        .rows
        .iter()
        .filter(|x| x.metric == "particles")
        .map(|x| x.value)
        .fold(0.0, f64::max);
    assert!(largest > 0.0, "case {id} reports no particles");
    assert!(
        estimate >= largest && estimate <= 1.25 * largest,
        "case {id}: the scene estimate {estimate} particles is not that of the largest scene run ({largest})"
    );
    insta::assert_snapshot!(format!("{id}_quick_metrics"), snapshot_text(&r.rows));
}

macro_rules! case_tests {
    ($($test:ident => $id:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_case($id);
            }
        )*
        /// The cases with a test above.
        const TESTED: &[&str] = &[$($id),*];
    };
}

case_tests! {
    hydrostatic => "hydrostatic",
    dam_break => "dam-break",
    circle_curvature => "circle-curvature",
    square_droplet => "square-droplet",
    droplet_collision => "droplet-collision",
    droplet_drift => "droplet-drift",
    shifting_stress => "shifting-stress",
    gradient_linear => "gradient-linear",
    gradient_gaussian => "gradient-gaussian",
    gradient_surface_gaussian => "gradient-surface-gaussian",
    marangoni_layer => "marangoni-layer",
    conduction_gaussian => "conduction-gaussian",
    conduction_flux => "conduction-flux",
    stefan_melting => "stefan-melting",
    moving_source => "moving-source",
    texturing_ti6al4v => "texturing-ti6al4v",
    lpbf_316l => "lpbf-316l",
    lpbf_process_map => "lpbf-process-map",
    stress_collision_fast => "stress-collision-fast",
    stress_sigma => "stress-sigma",
    stress_low_viscosity => "stress-low-viscosity",
    stress_droplet_fine => "stress-droplet-fine",
    stress_ellipse => "stress-ellipse",
    stress_ellipse_bounded => "stress-ellipse-bounded",
    stress_texturing_2x => "stress-texturing-2x",
    stress_lpbf_300w => "stress-lpbf-300w",
}

#[test]
fn every_registered_case_has_a_test() {
    let missing: Vec<&str> = registry()
        .iter()
        .map(|c| c.id())
        .filter(|id| !TESTED.contains(id))
        .collect();
    assert!(
        missing.is_empty(),
        "registered cases without a line in case_tests! (tests/tests/gates.rs): {missing:?}"
    );
    for id in TESTED {
        find(id);
    }
}

#[test]
fn every_gates_file_loads() {
    // The schema is checked when a case's reference opens; every registered case's must.
    for case in registry() {
        harness::reference::Reference::open(&harness::reference::default_root(), case.id())
            .unwrap_or_else(|e| panic!("{}: {e:#}", case.id()));
    }
}
