//! The committed report matches the committed files: `reports/README.md` exists and is what
//! `harness report` makes of `reports/` and `reference-data/` with the registered cases.

use harness::cases::registry;
use std::path::Path;

#[test]
fn committed_report_is_up_to_date() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = root.join("reports");
    let committed = std::fs::read_to_string(out.join("README.md")).unwrap_or_else(|e| {
        panic!(
            "reports/README.md cannot be read ({e}): the report is part of the repository; \
             make it with `cargo run --release -p harness -- all` (or `-- report`) and commit it"
        )
    });
    let fresh = harness::report::render(&out, &registry(), &root.join("reference-data"))
        .expect("the report renders");
    if fresh != committed {
        let line = fresh
            .lines()
            .zip(committed.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| fresh.lines().count().min(committed.lines().count()));
        panic!(
            "reports/README.md is stale (first difference at line {}: `{}` committed, `{}` now); \
             regenerate it with `cargo run --release -p harness -- report` (or `-- all` if the \
             cases changed) and commit it",
            line + 1,
            committed.lines().nth(line).unwrap_or(""),
            fresh.lines().nth(line).unwrap_or("")
        );
    }
}
