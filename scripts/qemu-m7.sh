#!/usr/bin/env bash
# nanoservo on a Cortex-M7: exports every controller on the host (both sensing modes) with
# its closed-loop vectors, builds the firmware example (examples/firmware-m7, hardware double
# precision: target-cpu=cortex-m7), replays the vectors on QEMU's Cortex-M7 board
# (mps2-an500, -icount shift=0: one virtual nanosecond per instruction, counted by SysTick)
# and prints one JSON line per controller and sensing mode:
#
#   {"controller": ..., "sensing": ..., "steps": N, "max_abs_diff_v": x,
#    "insns_per_step": y, "insns_max_step": m, "insns_reference_per_step": z,
#    "faulted_steps": 0, "state_bytes": b}
#
# Then the learned cases (controller `K+ilc`, `K+rc`): `export --learn ilc|rc --freq 50` of the
# PID and the proposed controller under measured sensing, whose vectors are the whole run
# `track --learn` simulates from the reset (6 periods without the learner, trial 0, 30
# learning iterations, then for ILC 3 periods with the feedforward frozen: 16,000 samples),
# replayed by the firmware's LearnedDeployment (learner capacity 1024 samples per period).
#
# It fails (exit 1) on a case that does not load, replays fewer than 2000 steps, differs from
# the host by more than 1e-12 V, or exceeds its instruction budget (BUDGETS, from the registry: the mean
# step; LEARNED_BUDGETS: the costliest single step, the learner's update included).
# Needs qemu-system-arm (Debian: apt-get install qemu-system-arm) and the rustup target
# thumbv7em-none-eabihf (added here if missing).
#
# Environment: NANOSERVO_QEMU_DIR (work folder, default target/qemu-m7; the firmware keeps its
# own target folder in examples/firmware-m7 whatever CARGO_TARGET_DIR says),
# NANOSERVO_QEMU_STEPS (vector samples per case, default 4000).
#
# `scripts/qemu-m7.sh --single-precision` runs the same replay built without
# target-cpu=cortex-m7 (plain thumbv7em-none-eabihf: a Cortex-M4F's single-precision FPU, every
# f64 operation a software call) for comparison; its budgets are not enforced.
set -euo pipefail
single=0
if [ "${1:-}" = "--single-precision" ]; then
    single=1
elif [ -n "${1:-}" ]; then
    echo "usage: $0 [--single-precision]" >&2
    exit 2
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
target_dir="${CARGO_TARGET_DIR:-$root/target}"
work="${NANOSERVO_QEMU_DIR:-$target_dir/qemu-m7}"
steps="${NANOSERVO_QEMU_STEPS:-4000}"

# worst-case step of the learned cases (the control law plus the learner: len(Q) + len(QL)
# multiply-adds while learning; 37 + 400 for ILC, 37 + 436 for RC at 50 Hz here)
LEARNED_BUDGETS="pid+ilc:measured:2400 pid+rc:measured:2500
fotsmc+ilc:measured:5000 fotsmc+rc:measured:5000"

if ! command -v qemu-system-arm >/dev/null; then
    echo "error: qemu-system-arm not found (Debian: apt-get install qemu-system-arm)" >&2
    exit 2
fi
if ! rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf >&2
fi

cd "$root"
cargo build --release --quiet -p nanoservo-cli --bin nanoservo
nanoservo="$target_dir/release/nanoservo"
# the controllers and their instruction budgets per step (the control law: sensor reading in,
# command out) are the program's registry's (`nanoservo controllers`, each controller's
# `m7_instructions_per_step`): the PID's and PPF+I's are issue 10's acceptance, the others keep
# the rest from regressing unnoticed
controllers=$("$nanoservo" controllers)
BUDGETS=$("$nanoservo" controllers --budgets | tr '\n' ' ')
mkdir -p "$work"
: > "$work/manifest.txt"
for c in $controllers; do
    for s in measured ideal; do
        "$nanoservo" export --controller "$c" --sensing "$s" --steps "$steps" \
            --out "$work/$c-$s.nsv" --vectors "$work/$c-$s.csv" > /dev/null
        echo "$c $s $c-$s.nsv $c-$s.csv" >> "$work/manifest.txt"
    done
done
for c in pid fotsmc; do
    for l in ilc rc; do
        "$nanoservo" export --controller "$c" --learn "$l" --freq 50 \
            --out "$work/$c-$l-measured.nsv" --vectors "$work/$c-$l-measured.csv" > /dev/null
        echo "$c+$l measured $c-$l-measured.nsv $c-$l-measured.csv" >> "$work/manifest.txt"
    done
done

if [ "$single" -eq 1 ]; then
    # RUSTFLAGS replaces the rustflags of examples/firmware-m7/.cargo/config.toml
    (cd examples/firmware-m7 && RUSTFLAGS="-C link-arg=-Tlink.x" \
        CARGO_TARGET_DIR=target/single-precision cargo build --release --quiet)
    firmware="$root/examples/firmware-m7/target/single-precision/thumbv7em-none-eabihf/release/nanoservo-firmware-m7"
else
    (cd examples/firmware-m7 && CARGO_TARGET_DIR=target cargo build --release --quiet)
    firmware="$root/examples/firmware-m7/target/thumbv7em-none-eabihf/release/nanoservo-firmware-m7"
fi

set +e
(cd "$work" && timeout 900 qemu-system-arm -M mps2-an500 -icount shift=0 -nographic \
    -semihosting-config enable=on,target=native -kernel "$firmware") > "$work/results.jsonl"
qemu_status=$?
set -e
cat "$work/results.jsonl"
if [ "$single" -eq 1 ]; then
    [ "$qemu_status" -eq 0 ] || { echo "qemu-m7: FAILED (firmware exit status $qemu_status)" >&2; exit 1; }
    echo "qemu-m7 (single-precision build): replays exact; budgets not enforced" >&2
    exit 0
fi

# every case present, exact, long enough and within its budget (on the mean step for BUDGETS,
# on the costliest step for LEARNED_BUDGETS)
failed=0
check() {
    local measure="$1" b
    shift
    for b in "$@"; do
        IFS=: read -r c s limit <<< "$b"
        line=$(grep -F "\"controller\": \"$c\", \"sensing\": \"$s\"," "$work/results.jsonl" || true)
        field() { sed -n "s/.*\"$1\": \([^,}]*\).*/\1/p" <<< "$line"; }
        if [ -z "$line" ] || [ -z "$(field "$measure")" ]; then
            echo "FAIL $c $s: no result" >&2; failed=1; continue
        fi
        if ! awk -v d="$(field max_abs_diff_v)" -v n="$(field steps)" -v i="$(field "$measure")" \
            -v l="$limit" 'BEGIN { exit !(d <= 1e-12 && n >= 2000 && i <= l) }'; then
            echo "FAIL $c $s: max_abs_diff_v $(field max_abs_diff_v), steps $(field steps), $measure $(field "$measure") (budget $limit)" >&2
            failed=1
        fi
    done
}
# shellcheck disable=SC2086 # the budget lists split on whitespace
check insns_per_step $BUDGETS
# shellcheck disable=SC2086
check insns_max_step $LEARNED_BUDGETS
if [ "$qemu_status" -ne 0 ] || [ "$failed" -ne 0 ]; then
    echo "qemu-m7: FAILED (firmware exit status $qemu_status)" >&2
    exit 1
fi
echo "qemu-m7: every controller, with and without a learner, bit-exact with the host and within its instruction budget" >&2
