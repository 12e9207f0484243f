//! The same case with 1 and with 2 threads, and run twice, writes bitwise the same numbers:
//! metrics (timings left out), time series and, with `--vtk`, every VTK file.

use std::collections::BTreeMap;
use std::path::PathBuf;

use harness::case::Profile;
use harness::cases::registry;
use harness::run::{Options, run_cases};
use harness::vtk::VtkOptions;
use serde_json::{Map, Value, json};

/// What a run wrote that must not depend on the thread count or on the run.
#[derive(Debug, PartialEq)]
struct Written {
    metrics: Vec<String>,
    timeseries: String,
    /// Every file under CASE/vtk/ (the .pvd collections and the .vtu snapshots).
    vtk: BTreeMap<PathBuf, Vec<u8>>,
}

fn run_with(threads: usize, case: &str, layer: Value, vtk: Option<VtkOptions>) -> Written {
    let out = tempfile::tempdir().unwrap();
    let reg = registry();
    let selected: Vec<_> = reg.iter().copied().filter(|c| c.id() == case).collect();
    let layers: Vec<Map<String, Value>> = match layer {
        Value::Object(m) if !m.is_empty() => vec![m],
        _ => Vec::new(),
    };
    let opts = Options {
        profile: Profile::Quick,
        out: out.path().to_path_buf(),
        layers,
        threads,
        reference_root: harness::reference::default_root(),
        quiet: true,
        vtk,
        checkpoint_every: None,
    };
    let results = run_cases(&selected, &reg, &opts).unwrap();
    assert!(results[0].error.is_none(), "{:?}", results[0].error);
    let dir = out.path().join(case);
    let timeseries = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let metrics = std::fs::read_to_string(dir.join("metrics.csv"))
        .unwrap()
        .lines()
        // Timings (unit s) depend on the machine.
        .filter(|l| !l.contains(",s,") && !l.contains(",particle_steps_per_s,"))
        .map(String::from)
        .collect();
    let vtk = if dir.join("vtk").exists() {
        harness::output::read_tree(&dir.join("vtk")).unwrap()
    } else {
        BTreeMap::new()
    };
    Written {
        metrics,
        timeseries,
        vtk,
    }
}

fn run(threads: usize, case: &str) -> (String, Vec<String>) {
    let w = run_with(threads, case, json!({}), None);
    (w.timeseries, w.metrics)
}

/// One thread, two threads, and two threads again: the three runs are bitwise the same, VTK
/// files included.
fn assert_deterministic(case: &str, layer: Value, every: u64) {
    let vtk = Some(VtkOptions { every });
    let one = run_with(1, case, layer.clone(), vtk);
    let two = run_with(2, case, layer.clone(), vtk);
    let again = run_with(2, case, layer, vtk);
    assert!(
        one.vtk
            .keys()
            .any(|p| p.extension().is_some_and(|e| e == "vtu"))
            && one
                .vtk
                .keys()
                .any(|p| p.extension().is_some_and(|e| e == "pvd")),
        "{case} wrote no VTK series: {:?}",
        one.vtk.keys().collect::<Vec<_>>()
    );
    assert!(
        one.timeseries.lines().count() > 2,
        "{case}: empty time series"
    );
    for (name, other) in [("two threads", &two), ("the second run", &again)] {
        assert_eq!(
            one.metrics, other.metrics,
            "{case}: metrics differ on {name}"
        );
        assert_eq!(
            one.timeseries, other.timeseries,
            "{case}: time series differ on {name}"
        );
        assert_eq!(
            one.vtk.keys().collect::<Vec<_>>(),
            other.vtk.keys().collect::<Vec<_>>(),
            "{case}: other VTK files on {name}"
        );
        for (path, bytes) in &one.vtk {
            assert!(
                other.vtk[path] == *bytes,
                "{case}: {} differs on {name}",
                path.display()
            );
        }
    }
}

#[test]
fn dam_break_is_bitwise_identical_on_one_and_two_threads() {
    let one = run(1, "dam-break");
    let two = run(2, "dam-break");
    assert_eq!(one.0, two.0, "time series differ");
    assert_eq!(one.1, two.1, "metrics differ");
}

#[test]
fn circle_curvature_is_bitwise_identical_on_one_and_two_threads() {
    let one = run(1, "circle-curvature");
    let two = run(2, "circle-curvature");
    assert_eq!(one.1, two.1, "metrics differ");
}

#[test]
fn square_droplet_is_bitwise_identical_on_threads_and_reruns_vtk_included() {
    // A surface case: the paper's geometric curvature, without and with particle shifting,
    // for the first 50 ms of the quick profile's 150 ms (two of its twelve variants, a third
    // of its time: the CI cost of three runs stays near that of one quick run's variant).
    assert_deterministic(
        "square-droplet",
        json!({
            "schemes": ["geometric"],
            "shifting_schemes": ["geometric"],
            "shifting": ["nominal"],
            "end_time": 0.05,
        }),
        50,
    );
}

#[test]
fn texturing_is_bitwise_identical_on_threads_and_reruns_vtk_included() {
    // A thermal case with every term at once (laser, conduction, losses, melting, surface
    // tension, Marangoni, recoil, shifting): the paper's model at the quick profile's dx for the
    // first 3 us of the pulse (the melt starts near 1 us), not the whole pulse and its cooling.
    assert_deterministic(
        "texturing-ti6al4v",
        json!({"variants": ["recoil"], "max_time": 3.0e-6}),
        100,
    );
}
