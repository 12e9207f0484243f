//! The same case with 1 and with 2 threads writes bitwise the same numbers.

use harness::case::Profile;
use harness::cases::registry;
use harness::run::{Options, run_cases};

fn run(threads: usize, case: &str) -> (String, Vec<String>) {
    let out = tempfile::tempdir().unwrap();
    let reg = registry();
    let selected: Vec<_> = reg.iter().copied().filter(|c| c.id() == case).collect();
    let opts = Options {
        profile: Profile::Quick,
        out: out.path().to_path_buf(),
        layers: Vec::new(),
        threads,
        reference_root: harness::reference::default_root(),
        quiet: true,
        vtk: None,
        checkpoint_every: None,
    };
    let results = run_cases(&selected, &reg, &opts).unwrap();
    assert!(results[0].error.is_none(), "{:?}", results[0].error);
    let ts = std::fs::read_to_string(out.path().join(case).join("timeseries.csv")).unwrap();
    let metrics = std::fs::read_to_string(out.path().join(case).join("metrics.csv"))
        .unwrap()
        .lines()
        // Timings (unit s) depend on the machine.
        .filter(|l| !l.contains(",s,") && !l.contains(",particle_steps_per_s,"))
        .map(String::from)
        .collect();
    (ts, metrics)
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
