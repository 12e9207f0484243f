//! Checkpoint and resume through the command line: a run killed (SIGKILL, no clean-up) while
//! it writes checkpoints, resumed, writes metrics, time series, ParaView snapshots and plots
//! bitwise those of a run that never stopped (dam-break, and square-droplet, whose samples
//! read the surface pipeline's last evaluation); a truncated, corrupt or other-version
//! checkpoint, or none, is refused with exit status 2 and nothing written; the cases whose
//! loops are legs do not print the note of a case that writes no checkpoints.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_harness");

/// A short dam break (every variant of the case, to T = 1.2): long enough to be killed in
/// the middle of a leg, short enough for CI.
const RUN: &[&str] = &[
    "run",
    "dam-break",
    "--profile",
    "quick",
    "--set",
    "end_time=0.1",
    "--vtk-every",
    "40",
    "-q",
    "--threads",
    "2",
];

fn harness(args: &[&str]) -> (i32, String) {
    let o = Command::new(BIN)
        .args(args)
        .output()
        .expect("the harness runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A short square droplet (every scheme and shifting variant, 40 outputs each): its samples
/// and snapshots read the surface pipeline's last evaluation, which a resumed simulation
/// holds only once it has stepped.
const SQUARE: &[&str] = &[
    "run",
    "square-droplet",
    "--profile",
    "quick",
    "--set",
    "end_time=0.04",
    "--vtk-every",
    "40",
    "-q",
    "--threads",
    "2",
];

/// The note of a case whose loops are not legs (harness::run).
const NO_CHECKPOINTS: &str = "writes no checkpoints";

fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    case_args(RUN, out, extra)
}

fn case_args<'a>(run: &[&'a str], out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = run.to_vec();
    a.extend_from_slice(&["--out", out]);
    a.extend_from_slice(extra);
    a
}

/// The files of a case's report with what depends on the machine taken out: the wall-time
/// rows of `metrics.csv` (unit s, particle-steps per second), `params.json`'s wall time and
/// git state, and the README (it quotes the wall times).
fn comparable(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    harness::output::read_tree(dir)
        .unwrap()
        .into_iter()
        .map(|(p, bytes)| {
            let name = p.to_string_lossy().to_string();
            let text = || String::from_utf8(bytes.clone()).unwrap();
            let bytes = if name == "metrics.csv" {
                text()
                    .lines()
                    .filter(|l| !l.contains(",s,") && !l.contains(",particle_steps_per_s,"))
                    .collect::<Vec<_>>()
                    .join("\n")
                    .into_bytes()
            } else if name == "params.json" {
                let mut v: serde_json::Value = serde_json::from_str(&text()).unwrap();
                let o = v.as_object_mut().unwrap();
                o.remove("wall_time_s");
                o.remove("git");
                serde_json::to_vec_pretty(&v).unwrap()
            } else {
                bytes
            };
            (p, bytes)
        })
        .collect()
}

/// Starts the run `run` of `case` with checkpoints every 0.2 s, waits for its first
/// checkpoint and kills the process (SIGKILL) while it is still running. Returns the partial
/// directory.
fn killed_run(run: &[&str], case: &str, out: &Path) -> PathBuf {
    let out_s = out.to_str().unwrap();
    let mut child = Command::new(BIN)
        .args(case_args(run, out_s, &["--checkpoint-every", "0.2"]))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let partial = out.join(format!(".{case}.partial"));
    let file = partial.join("checkpoint.bin");
    let t0 = Instant::now();
    while !file.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "{case}: the run ended before its first checkpoint"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "{case}: no checkpoint"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // Let it write a few more and step on past the last.
    std::thread::sleep(Duration::from_millis(700));
    assert!(
        child.try_wait().unwrap().is_none(),
        "{case}: the run ended before it was killed: nothing to resume"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(file.exists());
    assert!(
        !out.join(case).exists(),
        "{case}: a killed run has no report"
    );
    partial
}

/// Runs `run` of `case` straight through, then killed and resumed: the resumed report is
/// bitwise the straight one (snapshots included), the resumed run removes its partial
/// directory and prints no note that the case writes no checkpoints. Returns a checkpoint
/// the killed run wrote.
fn killed_and_resumed(run: &[&str], case: &str, root: &Path) -> Vec<u8> {
    let straight = root.join("straight");
    let (code, err) = harness(&case_args(run, straight.to_str().unwrap(), &[]));
    assert!(code == 0 || code == 1, "{case}: {err}");

    let resumed = root.join("resumed");
    let partial = killed_run(run, case, &resumed);
    let saved = std::fs::read(partial.join("checkpoint.bin")).unwrap();
    let (rcode, err) = harness(&["resume", resumed.join(case).to_str().unwrap(), "-q"]);
    assert_eq!(rcode, code, "{case}: {err}");
    assert!(
        !err.contains(NO_CHECKPOINTS),
        "{case}: the resumed run says it writes no checkpoints: {err}"
    );
    assert!(
        !partial.exists(),
        "{case}: the completed run removes its partial directory"
    );
    assert!(!resumed.join(case).join("checkpoint.bin").exists());
    let a = comparable(&straight.join(case));
    let b = comparable(&resumed.join(case));
    let names = |v: &[(PathBuf, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b), "{case}");
    assert!(
        a.iter().any(|f| f.0.starts_with("vtk")),
        "{case}: snapshots compared"
    );
    assert!(
        a.iter().any(|f| f.0 == Path::new("timeseries.csv")),
        "{case}: time series compared"
    );
    for ((p, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{case}: {} differs after the resume", p.display());
    }
    saved
}

#[test]
fn a_killed_run_resumes_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    let saved = killed_and_resumed(RUN, "dam-break", dir.path());
    // The refusals below use the checkpoint of the killed run.
    refusals(dir.path(), &saved);
}

#[test]
fn a_killed_square_droplet_resumes_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    killed_and_resumed(SQUARE, "square-droplet", dir.path());
}

/// Every case whose time loops are legs, shortened: with --checkpoint-every it completes
/// without the note of a case that writes no checkpoints. A static evaluation (no time loop,
/// no leg) prints the note: the check sees it.
#[test]
fn cases_with_legs_print_no_note_that_they_write_no_checkpoints() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let out_s = out.to_str().unwrap();
    let cases: &[(&str, &[&str])] = &[
        ("hydrostatic", &["end_time=0.04"]),
        ("dam-break", &["end_time=0.004"]),
        ("square-droplet", &["end_time=0.002"]),
        ("droplet-collision", &["end_time=0.001"]),
        ("droplet-drift", &["end_time=0.001"]),
        ("shifting-stress", &["end_time=0.02"]),
        ("marangoni-layer", &["end_time=0.005"]),
        ("conduction-gaussian", &["end_time=2e-4"]),
        ("conduction-flux", &["end_time=2.8e-4"]),
        ("stefan-melting", &["front_depth=20e-6"]),
        ("moving-source", &["time_factor=0.05"]),
    ];
    for (case, sets) in cases {
        let mut args = vec!["run", case, "--profile", "quick", "-q", "--threads", "2"];
        for s in *sets {
            args.extend_from_slice(&["--set", s]);
        }
        args.extend_from_slice(&["--out", out_s, "--checkpoint-every", "1000"]);
        let (code, err) = harness(&args);
        assert!(code == 0 || code == 1, "{case}: {err}");
        assert!(
            out.join(case).join("metrics.csv").exists(),
            "{case} did not complete: {err}"
        );
        assert!(
            !err.contains(NO_CHECKPOINTS),
            "{case} says it writes no checkpoints: {err}"
        );
    }
    let (code, err) = harness(&[
        "run",
        "gradient-linear",
        "--profile",
        "quick",
        "-q",
        "--out",
        out_s,
        "--checkpoint-every",
        "1000",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    assert!(
        err.contains("case gradient-linear writes no checkpoints"),
        "the static case's note is missing: {err}"
    );
}

/// Resuming `bytes` as the checkpoint of a fresh directory: exit 2, the message, no report.
fn assert_refused(root: &Path, name: &str, bytes: &[u8], needle: &str) {
    let out = root.join(name);
    let partial = out.join(".dam-break.partial");
    std::fs::create_dir_all(&partial).unwrap();
    std::fs::write(partial.join("checkpoint.bin"), bytes).unwrap();
    let (code, err) = harness(&["resume", out.join("dam-break").to_str().unwrap(), "-q"]);
    assert_eq!(code, 2, "{name}: {err}");
    assert!(err.contains(needle), "{name}: `{err}` lacks `{needle}`");
    assert!(
        !out.join("dam-break").exists(),
        "{name}: a report was written"
    );
    assert!(
        partial.join("checkpoint.bin").exists(),
        "{name}: the refused checkpoint is left for inspection"
    );
}

fn refusals(root: &Path, good: &[u8]) {
    let (code, err) = harness(&["resume", root.join("none/dam-break").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no checkpoint"), "{err}");

    assert_refused(root, "truncated", &good[..good.len() - 1000], "truncated");
    assert_refused(root, "cut-header", &good[..20], "truncated");
    let mut flipped = good.to_vec();
    let k = flipped.len() - 5000;
    flipped[k] ^= 0x01;
    assert_refused(root, "flipped", &flipped, "CRC-32");
    assert_refused(root, "not-a-checkpoint", b"{\"dx\": 1}", "magic");

    // Another build: the header names another harness.
    let len = u32::from_le_bytes(good[8..12].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&good[12..12 + len]).unwrap();
    header["harness"] = "0.0.1 (0000000)".into();
    let head = serde_json::to_vec(&header).unwrap();
    let mut other = good[..8].to_vec();
    other.extend_from_slice(&(head.len() as u32).to_le_bytes());
    other.extend_from_slice(&head);
    other.extend_from_slice(&good[12 + len..]);
    assert_refused(
        root,
        "other-version",
        &other,
        "written by harness 0.0.1 (0000000)",
    );
    let mut format = header.clone();
    format["format"] = 99.into();
    let head = serde_json::to_vec(&format).unwrap();
    let mut other = good[..8].to_vec();
    other.extend_from_slice(&(head.len() as u32).to_le_bytes());
    other.extend_from_slice(&head);
    other.extend_from_slice(&good[12 + len..]);
    assert_refused(root, "other-format", &other, "format is 99");
}

#[test]
fn a_bad_checkpoint_interval_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    for bad in [
        "--checkpoint-every=-1",
        "--checkpoint-every=nan",
        "--checkpoint-every=1e9",
    ] {
        let (code, err) = harness(&run_args(out.to_str().unwrap(), &[bad]));
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--checkpoint-every"), "{bad}: {err}");
        assert!(!out.exists());
    }
}
