#!/usr/bin/env python3
"""Summarises cargo-mutants runs into reports/mutation/ (called by run.sh).

Usage: summarise.py [DIR...]

Each DIR holds a cargo-mutants `mutants.out/outcomes.json` (the --output directory) and the
`commit` file run.sh writes. The runs are merged into the committed record of every earlier run,
next to this script:
- outcomes.csv: mutant,file,line,outcome,commit: one row per mutant ever tested, the newest run's
  outcome (the directories override the file, and later directories earlier ones, mutant by
  mutant: a run with --iterate after new tests re-tests only what an earlier run did not catch);
- listed.csv: file,in_file,commit: how many mutants cargo-mutants makes of each file, from the
  newest run's `--list` that covers the file;
- earlier.csv: the per-file totals of runs whose per-mutant outcomes were not kept (the sample
  before outcomes.csv existed); a file's row there counts only while no mutant of the file is in
  outcomes.csv;
- earlier_missed.csv: that sample's missed mutants (listed in missed.csv while its rows count),
  with `retested_as`, the mutant's current name when a later run re-tested it (its line moved):
  that outcome replaces the sample's "missed";
- runs.csv: commit,cargo_mutants,start,end: every run merged so far;
- moved.csv: mutant,now,reason: a mutant whose name changed since its outcome was recorded (the
  code above it moved, so its line did) is re-tested under its current name `now`, whose outcome
  then replaces the old one; `now` empty: the mutated code no longer exists, and the old outcome
  is dropped.
A run that tested every mutant its `--list` makes of a file (not a sample, not `--re`) replaces
all earlier outcomes of that file, so that names of an earlier version of the file (lines that
have moved, code that is gone) do not count twice.
With no DIR it only rewrites the summary from the committed record. Writes, next to this script:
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
from collections import Counter, OrderedDict

HERE = os.path.dirname(os.path.abspath(__file__))
STATUS = {
    "CaughtMutant": "caught",
    "MissedMutant": "missed",
    "Unviable": "unviable",
    "Timeout": "timeout",
}


def read_csv(name):
    path = os.path.join(HERE, name)
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_csv(name, header, rows):
    with open(os.path.join(HERE, name), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)


def load(dirs):
    """The committed record merged with the runs in `dirs`: outcomes (name -> (file, line,
    name, status, commit)), the mutants per file (file -> (count, commit)), and the runs'
    commits, versions and times (runs.csv and the directories')."""
    outcomes = OrderedDict()
    for r in read_csv("outcomes.csv"):
        outcomes[r["mutant"]] = (r["file"], int(r["line"]), r["mutant"], r["outcome"], r["commit"])
    in_file = {r["file"]: (int(r["in_file"]), r["commit"]) for r in read_csv("listed.csv")}
    runs = [(r["commit"], r["cargo_mutants"], r["start"], r["end"]) for r in read_csv("runs.csv")]
    for d in dirs:
        path = os.path.join(d, "mutants.out", "outcomes.json")
        with open(path) as f:
            data = json.load(f)
        commit, short = "unknown", "unknown"
        commit_file = os.path.join(d, "commit")
        if os.path.exists(commit_file):
            with open(commit_file) as f:
                commit = " ".join(f.read().split())
                short = commit.split()[0][:12]
        run = (commit, data.get("cargo_mutants_version", "?"), data.get("start_time") or "",
               data.get("end_time") or "")
        # A directory summarised again (or a run that went on) replaces its earlier row.
        runs = [r for r in runs if (r[0], r[2]) != (run[0], run[2])] + [run]
        list_file = os.path.join(d, "list.txt")
        if os.path.exists(list_file):
            counts = {}
            with open(list_file) as f:
                for line in f:
                    if line.strip():
                        file = line.strip().split(":", 1)[0]
                        counts[file] = counts.get(file, 0) + 1
            for file, n in counts.items():
                in_file[file] = (n, short)
        tested = []
        for o in data["outcomes"]:
            scenario = o["scenario"]
            if not isinstance(scenario, dict) or "Mutant" not in scenario:
                continue
            status = STATUS.get(o["summary"])
            if status is None:
                continue
            m = scenario["Mutant"]
            # The name is "FILE:LINE:COLUMN: what the mutant does", unique in a run.
            tested.append((m["file"], m["span"]["start"]["line"], m["name"], status, short))
        # Files this run tested whole: every mutant of its list, in a run that was neither a
        # sample nor restricted by --re.
        whole = set()
        if os.path.exists(list_file) and "sample:" not in commit and "only:" not in commit:
            per = Counter(t[0] for t in tested)
            whole = {f for f, n in per.items() if in_file.get(f, (None,))[0] == n}
        for name in [k for k, v in outcomes.items() if v[0] in whole]:
            del outcomes[name]
        for t in tested:
            outcomes[t[2]] = t
    return outcomes, in_file, runs


def apply_moves(outcomes):
    """Drops the outcomes that moved.csv says are superseded: re-tested under their current
    name, or of code that no longer exists."""
    for r in read_csv("moved.csv"):
        old, now = r["mutant"], r["now"]
        if old in outcomes and (not now or now in outcomes):
            del outcomes[old]


def load_reasons(name):
    return {r["mutant"]: r["reason"] for r in read_csv(name)}


def main(dirs):
    if any(d in ("-h", "--help") for d in dirs):
        print(__doc__, file=sys.stderr)
        return 2
    outcomes, in_file, runs = load(dirs)
    apply_moves(outcomes)
    write_csv(
        "outcomes.csv",
        ["mutant", "file", "line", "outcome", "commit"],
        [[o[2], o[0], o[1], o[3], o[4]] for o in sorted(outcomes.values(), key=lambda o: (o[0], o[1], o[2]))],
    )
    write_csv("listed.csv", ["file", "in_file", "commit"], [[f, n, c] for f, (n, c) in sorted(in_file.items())])
    write_csv("runs.csv", ["commit", "cargo_mutants", "start", "end"], runs)
    reasons = load_reasons("equivalent.csv")
    notes = load_reasons("notes.csv")
    # An earlier missed mutant re-tested under its current name (`retested_as`: the line moved)
    # stays part of the earlier sample while its file is known only from that sample.
    earlier_missed = read_csv("earlier_missed.csv")
    retested = {r["retested_as"]: r for r in earlier_missed if r.get("retested_as")}
    columns = ["mutants", "caught", "missed", "unviable", "timeout"]
    per_file = OrderedDict()

    def count(file, status):
        row = per_file.setdefault(file, {c: 0 for c in columns})
        row["mutants"] += 1
        row[status] += 1

    for file, _, name, status, _ in sorted(outcomes.values()):
        if name not in retested:
            count(file, status)
    # Files known only from runs whose per-mutant outcomes were not kept.
    aggregate = set()
    for r in read_csv("earlier.csv"):
        if r["file"] != "total" and r["file"] not in per_file:
            per_file[r["file"]] = {c: int(r[c]) for c in columns}
            aggregate.add(r["file"])
    # A re-tested mutant moves from missed to its new outcome in the earlier sample, or counts
    # among its file's outcomes when the file has newer ones.
    retested_now = set()
    for name, r in retested.items():
        if name not in outcomes:
            continue
        file, status = outcomes[name][0], outcomes[name][3]
        if file in aggregate:
            per_file[file]["missed"] -= 1
            per_file[file][status] += 1
            retested_now.add(r["mutant"])
        else:
            count(file, status)
    per_file = OrderedDict(sorted(per_file.items()))
    total = {c: sum(r[c] for r in per_file.values()) for c in columns}

    write_csv(
        "summary.csv",
        ["file"] + columns,
        [[file] + [row[c] for c in columns] for file, row in list(per_file.items()) + [("total", total)]],
    )

    missed = sorted(
        (o for o in outcomes.values() if o[3] == "missed"), key=lambda o: (o[0], o[1], o[2])
    )
    # The earlier sample's missed mutants (its missed list was kept, its other outcomes not).
    missed += sorted(
        (r["file"], int(r["line"]), r["mutant"], "missed", "earlier")
        for r in earlier_missed
        if r["file"] in aggregate and r["mutant"] not in retested_now
    )
    explained = {file: 0 for file in per_file}
    missed_rows = []
    for file, line, name, _, _ in missed:
        reason = reasons.get(name, "")
        explained[file] += bool(reason)
        missed_rows.append([file, line, name, "yes" if reason else "no", reason or notes.get(name, "")])
    write_csv("missed.csv", ["file", "line", "mutant", "equivalent", "reason"], missed_rows)

    def pct(a, b):
        return f"{100.0 * a / b:.1f} %" if b else "-"

    commits = OrderedDict.fromkeys(r[0] for r in runs)
    versions = OrderedDict.fromkeys(r[1] for r in runs)
    times = "; ".join(f"{a} to {b or '(stopped before the end)'}" for _, _, a, b in runs)
    lines = [
        "# Mutation testing of the physics modules",
        "",
        "Written by `reports/mutation/run.sh` (cargo-mutants over `solver/src/fluid.rs`, "
        "`boundary.rs`, `integrate.rs`, `thermal.rs` and `solver/src/surface/*.rs`, against the "
        "solver's own unit and integration tests, `cargo test -p meltsph --tests --profile mutants`; "
        "settings in `.cargo/mutants.toml`; the runs up to d88ad10 used the `fast` profile, "
        "which differs only in its optimisation level and computes the same numbers). Not run in CI.",
        "",
        f"- commit(s): {'; '.join(commits) or 'unknown'} (outcomes.csv names the commit of each mutant's outcome)",
        f"- cargo-mutants: {', '.join(versions)}",
        f"- runs: {times}",
        "",
        "Caught counts a timeout (the tests did not pass). Viable = mutants - unviable (a mutant "
        "that does not compile). `missed.csv` lists every missed mutant; `equivalent.csv` gives "
        "the reason for each one that is equivalent (no test can tell it from the original). "
        "`notes.csv` says, for a missed mutant that is not equivalent, what a test needs to "
        "catch it. `mutants` counts the mutants the runs tested; `in file` every mutant cargo-mutants makes "
        "of the file (more when a run was a sample, or did not finish). A file marked * is known "
        "only from the earlier sample, whose per-mutant outcomes were not kept (earlier.csv): "
        "its row stands until a run tests a mutant of the file.",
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
        listed_n = sum(n for n, _ in in_file.values()) if file == "total" else in_file.get(file, ("?", ""))[0]
        mark = " *" if file in aggregate else ""
        lines.append(
            f"| {file}{mark} | {listed_n} | {row['mutants']} | {viable} | {row['caught']} | {row['missed']} | {eq} "
            f"| {row['timeout']} | {pct(caught, viable)} | {pct(caught + eq, viable)} |"
        )
    lines.append("")
    tested, listed_total = total["mutants"], sum(n for n, _ in in_file.values())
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
