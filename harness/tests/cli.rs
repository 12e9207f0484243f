//! The command line's contract: exit status 2 and a message naming the bad value and what is
//! allowed, with nothing written, for bad usage or bad input.

use std::path::Path;
use std::process::Command;

fn harness(args: &[&str], out: &Path) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the harness runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn assert_rejected(args: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reports");
    let (code, _, err) = harness(args, &out);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr `{err}` lacks `{n}`");
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

#[test]
fn bad_input_exits_with_2_and_writes_nothing() {
    assert_rejected(
        &["run", "dam-break", "--set", "dx=-1"],
        &["`dx`", "dam-break", "(0, 0.05] m"],
    );
    assert_rejected(
        &["run", "dam-break", "--set", "rho0=0"],
        &["`rho0`", "(0, inf) kg/m^3"],
    );
    assert_rejected(
        &["run", "dam-break", "--set", "spacing=0.01"],
        &["unknown parameter `spacing`", "dx"],
    );
    assert_rejected(
        &["run", "dam-break", "--set", "kernel=gaussian"],
        &["`kernel`", "cubic-spline, wendland-c2"],
    );
    assert_rejected(&["run", "dam-break", "--set", "dx"], &["KEY=VALUE"]);
    assert_rejected(
        &["run", "no-such-case"],
        &["unknown case `no-such-case`", "dam-break"],
    );
    assert_rejected(&["run", "dam-break", "--profile", "huge"], &["huge"]);
    assert_rejected(&["run", "dam-break", "--threads", "0"], &["--threads"]);
    assert_rejected(
        &["run", "hydrostatic", "--params", "/no/such/file.json"],
        &["/no/such/file.json"],
    );
    assert_rejected(&["bench", "--sizes", "10"], &["--sizes", ">= 100"]);
    assert_rejected(&["bench", "--rounds", "0"], &["--rounds", ">= 1"]);
    assert_rejected(
        &["bench", "--sizes", "1000", "--min-seconds=-1"],
        &["--min-seconds", "[0, 600] s"],
    );
}

#[test]
fn an_empty_or_repeating_list_is_bad_input_for_every_list_parameter() {
    // Every list parameter of every case selects what runs: an empty one runs nothing.
    let mut lists = 0;
    for case in harness::cases::registry() {
        let defaults = case.base_defaults();
        for spec in case.specs() {
            let Some(items) = defaults[spec.key].as_array() else {
                continue;
            };
            lists += 1;
            let empty = format!("{}=[]", spec.key);
            assert_rejected(
                &["run", case.id(), "--profile", "quick", "--set", &empty],
                &[
                    &format!("`{}`", spec.key),
                    case.id(),
                    "an empty list",
                    "a non-empty list of distinct items",
                ],
            );
            let twice = format!("{}=[{},{}]", spec.key, items[0], items[0]);
            assert_rejected(
                &["run", case.id(), "--profile", "quick", "--set", &twice],
                &[&format!("`{}`", spec.key), "is listed twice"],
            );
        }
    }
    // schemes of six cases, r_over_dx and noise of circle-curvature.
    assert!(lists >= 8, "{lists} list parameters");
}

/// Parameters that ask each case for a scene above the particle limit (2 10^6).
const HUGE: &[(&str, &[&str])] = &[
    ("hydrostatic", &["depth=1000"]),
    ("dam-break", &["dx=1e-6"]),
    (
        "circle-curvature",
        &["r_over_dx=[10, 1000]", "slab_width=1000"],
    ),
    ("square-droplet", &["dx=1e-8"]),
    ("droplet-collision", &["dx=1e-8"]),
    ("droplet-drift", &["dx=1e-8"]),
    ("shifting-stress", &["dx=1e-8"]),
    ("gradient-linear", &["x_max=1"]),
    ("gradient-gaussian", &["depth=1"]),
    ("gradient-surface-gaussian", &["dx=1e-9"]),
    ("marangoni-layer", &["length=10"]),
    ("conduction-gaussian", &["half_side=1"]),
    ("conduction-flux", &["depth=1"]),
    ("stefan-melting", &["front_depth=1"]),
    ("moving-source", &["dx_over_length=0.01", "time_factor=10"]),
    ("texturing-ti6al4v", &["dx=1e-7", "half_width=1e-3"]),
    ("lpbf-316l", &["track_length=0.1"]),
    ("lpbf-process-map", &["track_length=0.5"]),
    ("stress-collision-fast", &["dx=1e-8"]),
    ("stress-sigma", &["dx=1e-8"]),
    ("stress-low-viscosity", &["dx=1e-8"]),
    ("stress-droplet-fine", &["dx=1e-8"]),
    ("stress-ellipse", &["dx=1e-8"]),
    ("stress-ellipse-bounded", &["dx=1e-8"]),
    ("stress-texturing-2x", &["dx=1e-7", "half_width=1e-3"]),
    ("stress-lpbf-300w", &["track_length=0.1"]),
];

#[test]
fn a_huge_scene_of_every_case_is_refused_before_anything_runs() {
    for case in harness::cases::registry() {
        let (_, sets) = HUGE
            .iter()
            .find(|(id, _)| *id == case.id())
            .unwrap_or_else(|| panic!("HUGE has no entry for case {}", case.id()));
        let mut args = vec!["run", case.id()];
        for s in *sets {
            args.extend(["--set", s]);
        }
        assert_rejected(
            &args,
            &[
                &format!("case {}", case.id()),
                "particles",
                "more than the limit of 2000000",
                "MELTSPH_MAX_PARTICLES",
            ],
        );
    }
    // circle-curvature's largest resolution alone is 3 10^6 particles: refused too.
    assert_rejected(
        &["run", "circle-curvature", "--set", "r_over_dx=[1000]"],
        &["about 3.148e6 particles"],
    );
}

fn run_quick(args: &[&str]) -> (i32, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let mut all = vec!["--quiet", "run"];
    all.extend(args);
    all.extend(["--profile", "quick"]);
    harness(&all, &dir.path().join("reports"))
}

#[test]
fn a_variant_with_gates_that_stops_fails_the_case() {
    // Issue 17: this stops at step 2 and exited 0 with "0 gates".
    let (code, out, err) = run_quick(&[
        "droplet-collision",
        "--set",
        r#"schemes=["geometric-fit"]"#,
        "--set",
        "density_error_limit=0.001",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    for needle in [
        "FAILED  droplet-collision",
        "variant geometric-fit stopped",
        "non-standard run",
        "gate `radius_mm` (variant `*`) of gates.json judged no row",
    ] {
        assert!(out.contains(needle), "`{out}` lacks `{needle}`");
    }
    let completed = out
        .lines()
        .find(|l| l.contains("geometric-fit") && l.contains(" completed "))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(completed.trim_start().starts_with("fail "), "{completed}");
}

#[test]
fn a_variant_that_stops_keeps_its_time_series_rows() {
    // A leg's rows live in its checkpointable record until the leg ends; a variant whose
    // simulation stops (the case goes on with the others) must still write the rows it
    // sampled, as it did when they were pushed as sampled. The density limit of 0.1 % stops
    // each of these runs once its melt moves, a few outputs in. (The cases whose loops are
    // `scenes::drive_leg` push their rows whatever it returns; these two have loops of their
    // own.)
    for (case, variant, set) in [
        ("texturing-ti6al4v", "recoil", r#"variants=["recoil"]"#),
        ("lpbf-316l", "200W", r#"variants=["200W"]"#),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out_dir = dir.path().join("reports");
        let (code, out, err) = harness(
            &[
                "--quiet",
                "run",
                case,
                "--profile",
                "quick",
                "--set",
                set,
                "--set",
                "density_error_limit=0.001",
            ],
            &out_dir,
        );
        assert_eq!(code, 1, "{case}: {out}{err}");
        assert!(
            out.contains(&format!("variant {variant} stopped")),
            "{case}: {out}"
        );
        let series = std::fs::read_to_string(out_dir.join(case).join("timeseries.csv"))
            .unwrap_or_else(|e| panic!("{case}: no time series: {e}"));
        let rows = series
            .lines()
            .skip(1)
            .filter(|l| l.split(',').nth(1) == Some(variant))
            .count();
        assert!(
            rows > 0,
            "{case}: the stopped variant {variant} has no rows:\n{series}"
        );
    }
}

#[test]
fn an_expected_failure_does_not_cover_another_profile() {
    // Issue 17: the drift of 0.474 dx was reported xfail at the quick profile, where the
    // expected failure of Wendland C2 was never measured.
    let (code, out, err) = run_quick(&["hydrostatic", "--set", "h_over_dx=1.2"]);
    assert_eq!(code, 1, "{out}{err}");
    let drift = out
        .lines()
        .find(|l| l.contains("wendland-c2") && l.contains("mean_displacement_over_dx"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(drift.trim_start().starts_with("fail "), "{drift}");
}

#[test]
fn list_prints_every_case_with_a_description() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_harness"))
        .arg("list")
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for id in ["hydrostatic", "dam-break"] {
        let line = text
            .lines()
            .find(|l| l.starts_with(id))
            .unwrap_or_else(|| panic!("{id} missing"));
        assert!(line.len() > id.len() + 10, "no description: {line}");
    }
    drop(dir);
}

#[test]
fn describe_writes_defaults_that_run_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("dam.json");
    let o = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["describe", "dam-break", "--profile", "quick", "--write"])
        .arg(&file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("dx") && text.contains(" m ") && text.contains("allowed"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(v["dx"], serde_json::json!(0.0073));
}

#[test]
fn a_laser_centred_outside_the_target_is_refused() {
    assert_rejected(
        &[
            "run",
            "texturing-ti6al4v",
            "--profile",
            "quick",
            "--set",
            "beam_centre=2e-4",
        ],
        &[
            "`beam_centre`",
            "texturing-ti6al4v",
            "outside the target",
            "[-0.0001, 0.0001] m",
        ],
    );
    // The target's half width is the other parameter of the range.
    assert_rejected(
        &[
            "run",
            "texturing-ti6al4v",
            "--set",
            "half_width=5e-5",
            "--set",
            "beam_centre=-6e-5",
        ],
        &["`beam_centre`", "[-0.00005, 0.00005] m"],
    );
}

#[test]
fn a_spacing_as_coarse_as_the_droplet_is_refused() {
    // Square droplet of side 2 mm at dx = 1 mm: one spacing across its half side.
    assert_rejected(
        &[
            "run",
            "square-droplet",
            "--set",
            "dx=1e-3",
            "--set",
            "length=2e-3",
        ],
        &[
            "`dx`",
            "square-droplet",
            "half the side, length / 2 = 0.001 m",
            "fewer than 3",
            "(0, 0.0003333333333333333] m",
        ],
    );
    assert_rejected(
        &[
            "run",
            "square-droplet",
            "--set",
            "shape=ellipse",
            "--set",
            "semi_b=5e-4",
        ],
        &["`dx`", "min(semi_a, semi_b) = 0.0005 m", "2.000 spacings"],
    );
    assert_rejected(
        &[
            "run",
            "droplet-collision",
            "--profile",
            "quick",
            "--set",
            "r0=2e-3",
        ],
        &[
            "`dx`",
            "droplet-collision",
            "r0 = 0.002 m",
            "(0, 0.0006666666666666666] m",
        ],
    );
    assert_rejected(
        &["run", "droplet-drift", "--set", "radius=5e-4"],
        &["`dx`", "droplet-drift", "radius = 0.0005 m"],
    );
    assert_rejected(
        &["run", "dam-break", "--set", "a=0.02", "--set", "dx=0.005"],
        &["`dx`", "dam-break", "a / 2 = 0.01 m"],
    );
}

#[test]
fn a_low_sound_speed_warns_with_its_estimate_and_the_run_goes_on() {
    // The capillary speed of droplet-drift's droplet is sqrt(sigma / (rho0 R)) = 3.16 m/s:
    // at c0 = 9 m/s the estimate (U / c0)^2 = 0.123 passes the limit 0.1. A few steps only.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reports");
    let (code, stdout, err) = harness(
        &[
            "--quiet",
            "run",
            "droplet-drift",
            "--profile",
            "quick",
            "--set",
            "c0=9",
            "--set",
            "end_time=2e-4",
            "--set",
            r#"schemes=["geometric"]"#,
        ],
        &out,
    );
    assert_ne!(code, 2, "{stdout}{err}");
    let needle = "(U / c0)^2 = 0.123";
    assert!(
        err.contains("warning: case droplet-drift: the sound speed c0 = 9 m/s")
            && err.contains(needle),
        "{err}"
    );
    assert!(
        stdout.contains("note: warning: the sound speed"),
        "{stdout}"
    );
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("droplet-drift/params.json")).unwrap(),
    )
    .unwrap();
    let notes = meta["notes"].as_array().unwrap();
    assert!(
        notes
            .iter()
            .any(|n| n.as_str().unwrap().starts_with("warning: ")
                && n.as_str().unwrap().contains(needle)),
        "{notes:?}"
    );
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains("**Warning**") && readme.contains(needle),
        "{readme}"
    );
}
