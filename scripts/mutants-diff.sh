#!/usr/bin/env bash
# Mutation testing of what a change touches: the mutants cargo-mutants generates in the lines
# of the core crate that `git diff BASE...HEAD` adds or changes, each tested by the core's own
# tests (.cargo/mutants.toml: unoptimised `mutants` profile, unit and integration tests).
# Fails (exit 2) when a mutant in the changed lines survives; docs/mutants.md has the rest.
#
#   scripts/mutants-diff.sh [BASE] [extra cargo-mutants arguments]    (BASE: default main)
#
# Needs cargo-mutants (`cargo install cargo-mutants --locked`). Niced, one job: the machine is
# shared. Results in target/mutants-diff/mutants.out (caught.txt, missed.txt, ...).
set -euo pipefail
cd "$(dirname "$0")/.."
base="${1:-main}"
shift || true
command -v cargo-mutants > /dev/null || {
    echo "cargo-mutants is not installed: cargo install cargo-mutants --locked" >&2
    exit 1
}
out="${CARGO_TARGET_DIR:-target}/mutants-diff"
mkdir -p "$out"
diff="$out/change.diff"
git diff "$base"...HEAD > "$diff"
if ! grep -q '^+++ b/crates/nanoservo-core/' "$diff"; then
    echo "mutants-diff: no change to crates/nanoservo-core since $base"
    exit 0
fi
exec nice -n 19 cargo mutants -p nanoservo-core --in-diff "$diff" --jobs 1 -o "$out" "$@"
