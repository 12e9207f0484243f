//! Every registered case at its quick profile: it must complete, every gate must hold
//! (recorded expected failures excepted), and its rounded metrics must match the snapshot.

use harness::case::Profile;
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
        out.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            r.variant,
            r.metric,
            num(Some(r.value)),
            r.unit,
            num(r.reference),
            num(r.threshold),
            r.pass.map(|p| p.to_string()).unwrap_or_default()
        ));
    }
    out
}

#[test]
fn every_case_passes_its_quick_gates() {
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
    };
    let results = run_cases(&reg, &reg, &opts).expect("the harness runs");
    let mut failures = Vec::new();
    for r in &results {
        if let Some(e) = &r.error {
            failures.push(format!("{}: {e}", r.id));
            continue;
        }
        for row in r.rows.iter().filter(|x| x.pass == Some(Verdict::Fail)) {
            failures.push(format!(
                "{} {} {} = {} (threshold {:?}, reference {:?})",
                r.id, row.variant, row.metric, row.value, row.threshold, row.reference
            ));
        }
        assert!(
            r.rows.iter().any(|x| x.threshold.is_some()),
            "case {} has no gate at the quick profile",
            r.id
        );
        // The contract's files exist.
        for f in ["metrics.csv", "params.json", "timeseries.csv"] {
            assert!(out.path().join(r.id).join(f).exists(), "{} lacks {f}", r.id);
        }
        for p in &r.plots {
            assert!(
                out.path().join(r.id).join(p).exists(),
                "{} lacks plot {p}",
                r.id
            );
        }
        // The scene estimate that guards against huge scenes is that of the scenes run: at
        // least the largest, and within 25 % of it (the disc estimates add a spacing to the
        // radius).
        let case = reg.iter().find(|c| c.id() == r.id).unwrap();
        let estimate = case
            .particles(&case.defaults(Profile::Quick).unwrap())
            .unwrap();
        let largest = r
            .rows
            .iter()
            .filter(|x| x.metric == "particles")
            .map(|x| x.value)
            .fold(0.0, f64::max);
        assert!(
            largest > 0.0 && estimate >= largest && estimate <= 1.25 * largest,
            "case {}: the scene estimate {estimate} particles is not that of the largest scene run ({largest})",
            r.id
        );
        insta::assert_snapshot!(format!("{}_quick_metrics", r.id), snapshot_text(&r.rows));
    }
    assert!(out.path().join("summary.csv").exists());
    assert!(
        failures.is_empty(),
        "gates failed:\n{}",
        failures.join("\n")
    );
}
