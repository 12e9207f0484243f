//! The gates of `droplet-drift` catch a net force. On a mirror-symmetric sampling of the
//! droplet (centre on a lattice point) the per-particle tension forces cancel by symmetry, as a
//! conservative scheme's would: the drift rows are at round-off and pass. A planted uniform
//! acceleration, a net force much smaller than the scheme's own imbalance on the unsymmetric
//! sampling, makes both drift rows fail.

use harness::case::{Case, Profile};
use harness::cases::droplet_drift;
use harness::metrics::{MetricRow, Verdict};
use harness::run::{Options, run_cases};
use serde_json::{Value, json};

const GATED: [&str; 2] = ["centroid_drift_over_dx", "momentum_travel_over_dx"];

fn run(planted_acceleration: f64) -> Vec<MetricRow> {
    let case = droplet_drift::case();
    let out = tempfile::tempdir().unwrap();
    let layer = json!({
        "offset_x": 0.0,
        "offset_y": 0.0,
        "schemes": ["geometric"],
        "planted_acceleration": planted_acceleration,
    });
    let opts = Options {
        profile: Profile::Quick,
        out: out.path().to_path_buf(),
        layers: vec![layer.as_object().unwrap().clone()],
        threads: 2,
        reference_root: harness::reference::default_root(),
        quiet: true,
        vtk: None,
        checkpoint_every: None,
    };
    let results = run_cases(&[&case], &[&case], &opts).expect("the harness runs");
    assert!(results[0].error.is_none(), "{:?}", results[0].error);
    results[0].rows.clone()
}

fn row<'a>(rows: &'a [MetricRow], metric: &str) -> &'a MetricRow {
    rows.iter()
        .find(|r| r.metric == metric)
        .unwrap_or_else(|| panic!("no row {metric}"))
}

#[test]
fn the_drift_gates_pass_a_symmetric_droplet_and_catch_a_planted_net_force() {
    let quick: Value = droplet_drift::case().defaults(Profile::Quick).unwrap();
    let (dx, end_time, rho0) = (
        quick["dx"].as_f64().unwrap(),
        quick["end_time"].as_f64().unwrap(),
        quick["rho0"].as_f64().unwrap(),
    );

    let control = run(0.0);
    // By symmetry the net tension force vanishes to round-off (f64: 1e-16 of the magnitudes).
    assert!(row(&control, "net_force_ratio_initial").value < 1e-12);
    for m in GATED {
        let r = row(&control, m);
        // The gate holds (an expected failure that passes is `xpass`).
        assert!(
            matches!(r.pass, Some(Verdict::Pass | Verdict::Xpass)),
            "{r:?}"
        );
        // Round-off, far below the 0.1 dx the gate allows.
        assert!(r.value < 1e-6, "{r:?}");
    }

    // A uniform acceleration a that carries the droplet 0.3 dx over the run (a T^2 / 2), three
    // times the gate's bound: the drift is 0.3 dx, the momentum's travel a T^2 / dx = 0.6 dx.
    let a = 0.6 * dx / (end_time * end_time);
    // Its net force M a is a small fraction of the sum of the tension forces' magnitudes at the
    // start (the schemes' own imbalance on the unsymmetric sampling is 0.6 % to 3.6 % of it).
    let mass = rho0 * dx * dx * row(&control, "particles").value;
    let fraction = mass * a / row(&control, "force_magnitude_initial").value;
    assert!(
        fraction < 1e-3,
        "planted force {fraction} of the tension magnitudes"
    );
    let planted = run(a);
    for m in GATED {
        let r = row(&planted, m);
        assert!(
            r.pass.is_some() && !matches!(r.pass, Some(Verdict::Pass | Verdict::Xpass)),
            "the gate does not catch a planted net force: {r:?}"
        );
        assert!(r.value > 0.2, "{r:?}");
    }
}
