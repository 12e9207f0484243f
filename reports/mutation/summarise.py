#!/usr/bin/env python3
"""Summarises cargo-mutants runs into reports/mutation/ (called by run.sh).

Usage: summarise.py DIR [DIR...]

Each DIR holds a cargo-mutants `mutants.out/outcomes.json` (the --output directory) and the
`commit` file run.sh writes. Later directories override earlier ones mutant by mutant (a run with
--iterate after new tests re-tests only what an earlier run did not catch). Writes, next to this
script:
- summary.csv: file,mutants,caught,missed,unviable,timeout (one row per mutated file, then total);
- missed.csv: file,line,mutant,equivalent,reason: every missed mutant (cargo-mutants' name,
  FILE:LINE:COLUMN: what it does), with the reason from equivalent.csv (columns mutant,reason)
  when it is explained there as equivalent (the same behaviour for every input the solver can
  be given, or a difference no observable carries), or else the note from notes.csv (what a
  test would need to catch it);
- README.md: the commits, the cargo-mutants version, the command and the table with the caught
  fraction of the viable mutants per file.
Standard library only.
"""

import csv
import json
import os
import sys
from collections import OrderedDict

HERE = os.path.dirname(os.path.abspath(__file__))
STATUS = {
    "CaughtMutant": "caught",
    "MissedMutant": "missed",
    "Unviable": "unviable",
    "Timeout": "timeout",
}


def load(dirs):
    outcomes = OrderedDict()
    listed = set()
    commits, versions, times = [], [], []
    for d in dirs:
        path = os.path.join(d, "mutants.out", "outcomes.json")
        with open(path) as f:
            data = json.load(f)
        versions.append(data.get("cargo_mutants_version", "?"))
        times.append((data.get("start_time"), data.get("end_time")))
        list_file = os.path.join(d, "list.txt")
        if os.path.exists(list_file):
            with open(list_file) as f:
                for line in f:
                    if line.strip():
                        listed.add(line.strip())
        commit_file = os.path.join(d, "commit")
        if os.path.exists(commit_file):
            with open(commit_file) as f:
                commits.append(" ".join(f.read().split()))
        for o in data["outcomes"]:
            scenario = o["scenario"]
            if not isinstance(scenario, dict) or "Mutant" not in scenario:
                continue
            status = STATUS.get(o["summary"])
            if status is None:
                continue
            m = scenario["Mutant"]
            # The name is "FILE:LINE:COLUMN: what the mutant does", unique in a run.
            outcomes[m["name"]] = (m["file"], m["span"]["start"]["line"], m["name"], status)
    return outcomes, listed, commits, versions, times


def load_reasons(name):
    path = os.path.join(HERE, name)
    reasons = {}
    if os.path.exists(path):
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                reasons[row["mutant"]] = row["reason"]
    return reasons


def main(dirs):
    if not dirs:
        print(__doc__, file=sys.stderr)
        return 2
    outcomes, listed, commits, versions, times = load(dirs)
    in_file = {}
    for name in listed:
        file = name.split(":", 1)[0]
        in_file[file] = in_file.get(file, 0) + 1
    reasons = load_reasons("equivalent.csv")
    notes = load_reasons("notes.csv")
    per_file = OrderedDict()
    for file, _, _, status in sorted(outcomes.values()):
        row = per_file.setdefault(
            file, {"mutants": 0, "caught": 0, "missed": 0, "unviable": 0, "timeout": 0}
        )
        row["mutants"] += 1
        row[status] += 1
    columns = ["mutants", "caught", "missed", "unviable", "timeout"]
    total = {c: sum(r[c] for r in per_file.values()) for c in columns}

    with open(os.path.join(HERE, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["file"] + columns)
        for file, row in per_file.items():
            w.writerow([file] + [row[c] for c in columns])
        w.writerow(["total"] + [total[c] for c in columns])

    missed = sorted(
        (o for o in outcomes.values() if o[3] == "missed"), key=lambda o: (o[0], o[1], o[2])
    )
    explained = {file: 0 for file in per_file}
    with open(os.path.join(HERE, "missed.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["file", "line", "mutant", "equivalent", "reason"])
        for file, line, name, _ in missed:
            reason = reasons.get(name, "")
            explained[file] += bool(reason)
            w.writerow([file, line, name, "yes" if reason else "no", reason or notes.get(name, "")])

    def pct(a, b):
        return f"{100.0 * a / b:.1f} %" if b else "-"

    runs = "; ".join(f"{a} to {b or '(stopped before the end)'}" for a, b in times)
    lines = [
        "# Mutation testing of the physics modules",
        "",
        "Written by `reports/mutation/run.sh` (cargo-mutants over `solver/src/fluid.rs`, "
        "`boundary.rs`, `integrate.rs`, `thermal.rs` and `solver/src/surface/*.rs`, against the "
        "solver's own unit and integration tests, `cargo test -p meltsph --tests --profile fast`; "
        "settings in `.cargo/mutants.toml`). Not run in CI.",
        "",
        f"- commit(s): {'; '.join(OrderedDict.fromkeys(commits)) or 'unknown'}",
        f"- cargo-mutants: {', '.join(OrderedDict.fromkeys(versions))}",
        f"- runs: {runs}",
        "",
        "Caught counts a timeout (the tests did not pass). Viable = mutants - unviable (a mutant "
        "that does not compile). `missed.csv` lists every missed mutant; `equivalent.csv` gives "
        "the reason for each one that is equivalent (no test can tell it from the original). "
        "`notes.csv` says, for a missed mutant that is not equivalent, what a test needs to "
        "catch it. `mutants` counts the mutants the runs tested; `in file` every mutant cargo-mutants makes "
        "of the file (more when a run was a sample, or did not finish).",
        "",
        "| file | in file | mutants | viable | caught | missed | of which equivalent | timeout "
        "| caught / viable | (caught + equivalent) / viable |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    rows = list(per_file.items()) + [("total", total)]
    for file, row in rows:
        viable = row["mutants"] - row["unviable"]
        caught = row["caught"] + row["timeout"]
        eq = sum(explained.values()) if file == "total" else explained[file]
        listed_n = sum(in_file.values()) if file == "total" else in_file.get(file, "?")
        lines.append(
            f"| {file} | {listed_n} | {row['mutants']} | {viable} | {row['caught']} | {row['missed']} | {eq} "
            f"| {row['timeout']} | {pct(caught, viable)} | {pct(caught + eq, viable)} |"
        )
    lines.append("")
    tested, listed_total = total["mutants"], sum(in_file.values())
    if listed_total and tested < listed_total:
        lines += [
            f"These runs tested {tested} of the {listed_total} mutants of the files: a partial "
            "result (a sample, or a run stopped before its end); `reports/mutation/run.sh` with "
            "no argument tests them all.",
            "",
        ]
    with open(os.path.join(HERE, "README.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
