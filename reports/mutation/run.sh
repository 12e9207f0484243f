#!/usr/bin/env bash
# Mutation testing of the solver's physics modules with cargo-mutants (issue 17): plants each
# mutant of the physics modules (settings in .cargo/mutants.toml), runs the solver's own tests (its unit
# and integration tests, `-p meltsph --tests --profile mutants`) against it, and writes
# reports/mutation/summary.csv (file,mutants,caught,missed,unviable,timeout), missed.csv (every
# missed mutant, with the reason recorded in equivalent.csv when it is equivalent) and
# README.md (the commit, the command, the totals), merging the run into the committed record of
# every earlier run (outcomes.csv, listed.csv, runs.csv; summarise.py). Not run in CI: half a
# minute to two minutes per mutant on two shared cores (a rebuild of the solver and its tests
# at opt-level 1), some 1570 mutants: half a day or more.
#
#   reports/mutation/run.sh                      # every physics module
#   reports/mutation/run.sh solver/src/fluid.rs  # some files (each -f glob of cargo-mutants)
#   reports/mutation/run.sh --summarise [DIR...] # merge runs into the committed record, rewrite the summary
#
# Environment: MUTANTS_OUT (default target/mutation/run) is where cargo-mutants writes its
# mutants.out/; MUTANTS_JOBS (default 1) the number of parallel builds; MUTANTS_SHARD=k/n tests
# only every n-th mutant from the k-th (round-robin: a sample spread over every file, for a
# first look when the whole run does not fit); MUTANTS_RE=REGEX only the mutants whose name
# (FILE:LINE:COLUMN: what it does) matches. Needs cargo and python3.
set -euo pipefail
# The body is one function, read whole before it runs: editing this file during a run (hours)
# cannot change what the run does.
main() {
cd "$(dirname "$0")/../.."
version=27.1.0
here=reports/mutation

if [[ "${1:-}" == "--summarise" ]]; then
    shift
    exec python3 "$here/summarise.py" "$@"
fi

if ! cargo mutants --version 2>/dev/null | grep -qx "cargo-mutants $version"; then
    echo "== installing cargo-mutants $version"
    cargo install --locked cargo-mutants --version "$version"
fi
command -v python3 >/dev/null || { echo "python3 is needed for the summary" >&2; exit 2; }

out="${MUTANTS_OUT:-target/mutation/run}"
mkdir -p "$out"
git rev-parse HEAD > "$out/commit"
if ! git diff --quiet HEAD -- solver; then echo "dirty" >> "$out/commit"; fi
# The physics modules (issue 17); arguments replace the list.
physics=(solver/src/fluid.rs solver/src/boundary.rs solver/src/integrate.rs solver/src/thermal.rs
    'solver/src/surface/*.rs')
(( $# > 0 )) && physics=("$@")
files=()
for f in "${physics[@]}"; do files+=(--file "$f"); done
# Every mutant of the files, sampled or not (the summary counts how many a sample left out).
cargo mutants --list "${files[@]}" > "$out/list.txt"
if [[ -n "${MUTANTS_RE:-}" ]]; then
    files+=(--re "$MUTANTS_RE")
    echo "only: $MUTANTS_RE" >> "$out/commit"
fi
if [[ -n "${MUTANTS_SHARD:-}" ]]; then
    files+=(--shard "$MUTANTS_SHARD" --sharding round-robin)
    echo "sample: shard $MUTANTS_SHARD (round-robin)" >> "$out/commit"
fi
echo "== cargo mutants (output in $out/mutants.out)"
# cargo-mutants exits 2 when a mutant was missed and 3 when one timed out: the summary says so.
status=0
nice -n 10 cargo mutants --jobs "${MUTANTS_JOBS:-1}" --output "$out" \
    --no-shuffle "${files[@]}" || status=$?
if (( status != 0 && status != 2 && status != 3 )); then
    echo "cargo mutants failed (exit $status)" >&2
    exit "$status"
fi
python3 "$here/summarise.py" "$out"
}
main "$@"
