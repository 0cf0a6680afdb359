#!/usr/bin/env bash
# Time `nanoservo reproduce` as a user runs it: the whole process, wall and CPU (user + sys).
#
#   scripts/bench-reproduce.sh [RUNS] [--first-build]
#
# RUNS (default 5) runs of each of
#   reproduce                      everything, the auto-tuning included
#   reproduce --tune-budget 16     the same with a token tuning (16 evaluations per
#                                  controller instead of 240): everything but the tuning's cost
# after one warm-up run, each into a fresh temporary directory; prints min / median / max.
# --first-build also times `cargo build --release` into an empty target directory (every
# dependency compiled; several minutes).
#
# Uses hyperfine if it is installed (its statistics), else GNU time. Speed belongs here, never
# in a test: the figures depend on the machine and on what else runs on it, so say which
# machine and how loaded when you quote them.
set -euo pipefail
cd "$(dirname "$0")/.."

runs=5
first_build=0
for arg in "$@"; do
    case "$arg" in
        --first-build) first_build=1 ;;
        ''|*[!0-9]*) echo "usage: $0 [RUNS] [--first-build]" >&2; exit 2 ;;
        *) runs=$arg ;;
    esac
done

echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo '?')"

if [ "$first_build" = 1 ]; then
    cold=$(mktemp -d)
    echo "first build (empty target directory):"
    /usr/bin/time -f "  wall %e s, user %U s, sys %S s" \
        env CARGO_TARGET_DIR="$cold" cargo build --release --quiet
    rm -rf "$cold"
fi

cargo build --release --quiet
bin=target/release/nanoservo
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

if command -v hyperfine >/dev/null; then
    hyperfine --warmup 1 --runs "$runs" \
        "$bin reproduce --out $scratch/a" \
        "$bin reproduce --tune-budget 16 --out $scratch/b"
    exit 0
fi

if ! /usr/bin/time -f "" true 2>/dev/null; then
    echo "needs hyperfine or GNU time (/usr/bin/time)" >&2
    exit 1
fi

# min / median / max of the numbers on stdin
stats() { sort -g | awk '{v[NR]=$1} END {printf "%.2f / %.2f / %.2f", v[1], v[int((NR+1)/2)], v[NR]}'; }

measure() {
    local label=$1
    shift
    local log="$scratch/times"
    : >"$log"
    "$@" --out "$scratch/warm" >/dev/null 2>&1
    for _ in $(seq "$runs"); do
        rm -rf "$scratch/run"
        /usr/bin/time -a -o "$log" -f "%e %U %S" "$@" --out "$scratch/run" >/dev/null 2>&1
    done
    echo "$label ($runs runs, min / median / max):"
    echo "  wall $(cut -d' ' -f1 "$log" | stats) s"
    echo "  cpu  $(awk '{print $2 + $3}' "$log" | stats) s (user + sys)"
}

measure "reproduce" "$bin" reproduce
measure "reproduce --tune-budget 16" "$bin" reproduce --tune-budget 16
