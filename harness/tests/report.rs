//! The report: generated from a synthetic output directory of surface-physics cases (the
//! method-comparison tables), regenerated identically by `harness report` after a run, and
//! the convergence study on a short dam break.

use harness::case::{Case, CaseDef, CaseError, CaseOutput, RunContext};
use harness::case_params;
use harness::metrics::{MetricRow, Verdict, write_csv};
use harness::params::Allowed;
use harness::report::{self, presets};
use serde_json::json;
use std::path::Path;
use std::process::Command;

case_params! {
    /// Stand-in parameters.
    pub struct StubParams {
        /// Spacing.
        dx: f64 = 0.01, "m", Allowed::positive();
    }
}

fn never(_: &StubParams, _: &mut RunContext) -> Result<CaseOutput, CaseError> {
    unreachable!("the report test runs nothing")
}

fn stub(id: &'static str) -> CaseDef<StubParams> {
    CaseDef {
        id,
        description: "a stand-in with the contract's variants and metrics",
        profile: |_| json!({}),
        run: never,
        particles: |_| 0.0,
    }
}

fn gated(variant: &str, metric: &str, value: f64, threshold: f64) -> MetricRow {
    let mut r = MetricRow::info(variant, metric, value, "1");
    r.threshold = Some(threshold);
    r.pass = Some(if value <= threshold {
        Verdict::Pass
    } else {
        Verdict::Fail
    });
    r
}

fn write_case(out: &Path, refs: &Path, id: &str, rows: &mut [MetricRow], plots: &[&str]) {
    let dir = out.join(id);
    std::fs::create_dir_all(&dir).unwrap();
    for r in rows.iter_mut() {
        r.case = id.into();
    }
    write_csv(&dir.join("metrics.csv"), rows).unwrap();
    let meta = json!({
        "case": id, "profile": "standard", "solver_version": "0.1.0", "threads": 2,
        "wall_time_s": 12.5, "params": {"dx": 0.01}, "plots": plots, "tables": [],
    });
    std::fs::write(dir.join("params.json"), meta.to_string()).unwrap();
    for p in plots {
        std::fs::write(dir.join(p), b"png").unwrap();
    }
    let r = refs.join(id);
    std::fs::create_dir_all(&r).unwrap();
    std::fs::write(
        r.join("README.md"),
        format!("# {id}: the reference\n\nAnalytic, after Brackbill et al. (1992).\n\n## Citations\n\n- **[B92]** J. U. Brackbill, *JCP* 100 (1992).\n"),
    )
    .unwrap();
}

#[test]
fn report_from_a_synthetic_output_dir() {
    let dir = tempfile::tempdir().unwrap();
    let (out, refs) = (
        dir.path().join("reports"),
        dir.path().join("reference-data"),
    );
    let circle = stub("circle-curvature").with_report(presets::CIRCLE_CURVATURE);
    let droplet = stub("square-droplet").with_report(presets::SQUARE_DROPLET);
    let grad = stub("gradient-linear").with_report(presets::GRADIENT);
    let marangoni = stub("marangoni-layer");
    let registry: Vec<&dyn Case> = vec![&circle, &droplet, &grad, &marangoni];

    let mut rows = Vec::new();
    for (scheme, e) in [("plain", 0.2), ("kgc", 0.03), ("geometric", 0.004)] {
        for n in [10, 20] {
            let v = format!("{scheme}/exact-ring/R_over_dx={n}");
            rows.push(gated(&v, "curvature_error", e * 20.0 / n as f64, 0.1));
            rows.push(MetricRow::info(&v, "curvature_scatter", 0.01, "1"));
            rows.push(MetricRow::info(
                &v,
                "time_per_evaluation_s",
                1e-4 * n as f64,
                "s",
            ));
        }
    }
    write_case(
        &out,
        &refs,
        "circle-curvature",
        &mut rows,
        &["curvature.png", "error.png"],
    );
    let mut rows = Vec::new();
    for (scheme, e) in [("ccsf", 0.05), ("geometric", 0.02)] {
        rows.push(gated(scheme, "pressure_error", e, 0.1));
        rows.push(MetricRow::info(scheme, "pressure_error_area", e, "1"));
        rows.push(MetricRow::info(scheme, "max_density_error", 0.01, "1"));
        for (m, v, u) in [
            ("particles", 1681.0, "1"),
            ("steps", 5000.0, "1"),
            ("wall_time_s", 30.0, "s"),
            ("particle_steps_per_s", 280166.7, "1/s"),
        ] {
            rows.push(MetricRow::info(scheme, m, v, u));
        }
    }
    // A scheme that stopped (its `completed` gate fails) and an expected failure that passes.
    let mut stopped = gated("kgc", "completed", 0.0, 0.0);
    stopped.reference = Some(1.0);
    stopped.pass = Some(Verdict::Fail);
    rows.push(stopped);
    let mut xpass = gated("geometric", "pressure_error_area", 0.01, 0.04);
    xpass.pass = Some(Verdict::Xpass);
    rows.push(xpass);
    write_case(&out, &refs, "square-droplet", &mut rows, &["pressure.png"]);
    let mut rows = vec![
        MetricRow::info("none", "l2_error", 0.4, "1"),
        MetricRow::info("none", "ratio", 0.6, "1"),
        MetricRow::info("interpolation-fit", "l2_error", 1e-3, "1"),
    ];
    write_case(&out, &refs, "gradient-linear", &mut rows, &[]);

    let text = report::render(&out, &registry, &refs).unwrap();
    // Summary: every gate, with its verdict.
    assert!(
        text.contains("10 gates: 6 pass, 3 fail, 0 expected failures (xfail: recorded, not counted; the reason is in the case's reference README), 1 xpass (an expected failure that passes: remove its xfail)."),
        "{text}"
    );
    assert!(text.contains(
        "| [circle-curvature](#circle-curvature) | plain/exact-ring/R_over_dx=10 | `curvature_error` | 0.4 |  | 0.1 | **fail** |"
    ));
    // Method comparison: both curvature cases side by side, in the family's scheme order.
    let curv =
        &text[text.find("### Curvature schemes").unwrap()..text.find("### Gradient").unwrap()];
    assert!(
        curv.contains("circle-curvature: `curvature_error` (1, largest magnitude of 2 variants)"),
        "{curv}"
    );
    assert!(curv.contains("square-droplet: `wall_time_s` (s)"), "{curv}");
    let lines: Vec<&str> = curv
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| scheme") && !l.starts_with("| ---"))
        .collect();
    assert_eq!(lines[0], "| plain | 0.4 fail | 0.0015 | - | - |", "{curv}");
    assert!(!text.contains("No case of this family"));
    // kgc stopped in square-droplet.
    assert_eq!(lines[1], "| kgc | 0.06 pass | 0.0015 | stopped | - |");
    assert_eq!(lines[2], "| ccsf | - | - | 0.05 pass | 30 |");
    assert_eq!(
        lines[3],
        "| geometric | 0.008 pass | 0.0015 | 0.02 pass | 30 |"
    );
    let grad_t = &text[text.find("### Gradient schemes").unwrap()..];
    assert!(
        grad_t.contains("| none | 0.4 | - |")
            && grad_t.contains("| interpolation-fit | 0.001 | - |")
    );
    // Sections: reference citation, cost table, plots in the listed order; a registered case
    // without files has no section.
    assert!(text.contains("**Reference** ([circle-curvature: the reference](../reference-data/circle-curvature/README.md)): Analytic, after Brackbill et al. (1992)."), "{text}");
    assert!(text.contains("- **[B92]** J. U. Brackbill, *JCP* 100 (1992)."));
    assert!(text.contains("| `particles` | `steps` | `wall_time_s` | `particle_steps_per_s` |"));
    assert!(
        text.contains("| ccsf | 1681 | 5000 | 30 | 2.802e5 |"),
        "{text}"
    );
    let a = text.find("(circle-curvature/curvature.png)").unwrap();
    let b = text.find("(circle-curvature/error.png)").unwrap();
    assert!(a < b);
    assert!(!text.contains("## marangoni-layer"));
    assert!(text.contains("Not run into this directory yet"));
    // The same files give the same text.
    assert_eq!(text, report::render(&out, &registry, &refs).unwrap());
}

fn harness(args: &[&str], out: &Path) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_harness"))
        .arg("--quiet")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn run_refreshes_the_readme_and_report_reproduces_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reports");
    let (code, _, err) = harness(
        &[
            "run",
            "dam-break",
            "--profile",
            "quick",
            "--set",
            "end_time=0.01",
        ],
        &out,
    );
    // The shortened run fails the surge-front gates: exit 1, report written.
    assert_eq!(code, 1, "{err}");
    let after_run = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(after_run.contains("## dam-break") && after_run.contains("**fail**"));
    assert!(after_run.contains("(dam-break/surge_front.png)"));
    let summary_after_run = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary_after_run.contains("dam-break,delta-sph,"));
    // `report` rewrites summary.csv from the files too: a stale one is replaced, bitwise as
    // the run wrote it.
    std::fs::write(out.join("summary.csv"), "stale\n").unwrap();
    let (code, stdout, err) = harness(&["report"], &out);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("README.md"));
    assert_eq!(
        after_run,
        std::fs::read_to_string(out.join("README.md")).unwrap()
    );
    assert_eq!(
        summary_after_run,
        std::fs::read_to_string(out.join("summary.csv")).unwrap()
    );
}

#[test]
fn convergence_of_a_short_dam_break() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reports");
    let args = [
        "convergence",
        "dam-break",
        "--profile",
        "quick",
        "--set",
        "end_time=0.02",
    ];
    for _ in 0..2 {
        // Twice: the second run replaces the case's rows instead of adding to them.
        let (code, stdout, err) = harness(&args, &out);
        assert_eq!(code, 0, "{err}");
        assert!(
            stdout.contains("convergence dam-break dx=0.0146"),
            "{stdout}"
        );
    }
    let conv = out.join("convergence");
    let csv = std::fs::read_to_string(conv.join("convergence.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    // The header, then two resolutions of the four variants (delta-sph and its three shifting
    // variants), once: the second run replaced the first one's rows.
    assert_eq!(lines.len(), 1 + 2 * 4, "{csv}");
    assert!(lines[0].starts_with("case,line,variant,profile,label,x_name,x_unit,x,"));
    assert!(lines[1].starts_with("dam-break,delta-sph,delta-sph,quick,dx=0.0146,dx,m,0.0146,front_error_vs_martin_moyce_shifted,"));
    let orders = std::fs::read_to_string(conv.join("orders.csv")).unwrap();
    assert!(
        orders.starts_with("case,line,x_name,points,order\ndam-break,delta-sph,dx,2,"),
        "{orders}"
    );
    for f in ["dam-break_error_vs_cost.png", "dam-break_error_vs_dx.png"] {
        assert!(conv.join(f).exists(), "{f}");
    }
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    let sec = &readme[readme.find("## Speed against error").unwrap()..];
    assert!(
        sec.contains("### dam-break") && sec.contains("(convergence/dam-break_error_vs_dx.png)"),
        "{sec}"
    );
    // The runs' scratch directories are gone, and no case report was written.
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        {
            let mut n = names.clone();
            n.sort();
            n
        },
        vec!["README.md", "convergence"],
        "{names:?}"
    );
    // A case without a sweep is bad usage.
    let (code, _, err) = harness(&["convergence", "hydrostatic"], &out);
    assert_eq!(code, 2);
    assert!(
        err.contains("declares no convergence sweep") && err.contains("dam-break"),
        "{err}"
    );
}
