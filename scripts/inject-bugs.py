#!/usr/bin/env python3
"""Re-inject the audit's 14 plausible bugs (issue 16) one at a time and check a test catches each.

    python3 scripts/inject-bugs.py [--full] [--timeout S] [IDS...]    (IDS: default all)

For each selected bug: check its `old` text occurs exactly once in its file, write `new` in
its place, run the bug's targeted cargo command (`--full`: the whole workspace's tests), put
the file back (always: also on Ctrl-C or an error), and print one line: `caught` with the
failing tests, or `SURVIVED`. Exit 1 if any survived, 2 if a patch no longer applies (the code
moved) or the patched code does not build. Python 3 standard library only.
"""

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CORE = ["cargo", "test", "--release", "-p", "nanoservo-core", "--lib", "--tests", "--no-fail-fast"]


def std(filt, lib=False):
    """The integration tests (`nanoservo-cli`'s `all`; with `lib`, also the library's unit
    tests) matching `filt`."""
    unit = ["-p", "nanoservo", "--lib", "--no-fail-fast"] if lib else []
    return ["cargo", "test", "--release", *unit, "-p", "nanoservo-cli", "--test", "all", "--", filt]


FULL = ["cargo", "test", "--release", "--workspace", "--no-fail-fast"]

# (id, description, file, old, new, targeted command)
BUGS = [
    (
        1,
        "eq. (58) MAX computed as RMS",
        "crates/nanoservo-core/src/metrics.rs",
        "max_pct: 100.0 * self.max_abs / range,",
        "max_pct: 100.0 * rms / range,",
        CORE,
    ),
    (
        2,
        "alpha2 and alpha3 swapped in the Bouc-Wen step",
        "crates/nanoservo-core/src/bouc_wen.rs",
        "let k = self.alpha2 + sigma * s_h * self.alpha3;",
        "let k = self.alpha3 + sigma * s_h * self.alpha2;",
        CORE,
    ),
    (
        3,
        "Welch cross-spectrum conjugated",
        "crates/nanoservo/src/ident/frf.rs",
        "suy[k] += a.conj() * b;",
        "suy[k] += a * b.conj();",
        std("ident::"),
    ),
    (
        4,
        "LSMC binomial coefficient binom(n, i) instead of binom(n-1, i)",
        "crates/nanoservo-core/src/smc/lsmc.rs",
        "binom = binom * (n - 1 - i) as f64 / (i + 1) as f64;",
        "binom = binom * (n - i) as f64 / (i + 1) as f64;",
        CORE,
    ),
    (
        5,
        "phase margin in radians instead of degrees",
        "crates/nanoservo/src/analysis/loop_margins.rs",
        "let margin = 180.0 - l.arg().to_degrees().abs();",
        "let margin = std::f64::consts::PI - l.arg().abs();",
        std("analysis::"),
    ),
    (
        6,
        "metrics on the true instead of the measured position",
        "crates/nanoservo/src/sim/run.rs",
        "acc.push(rbuf[0], y_meas);",
        "acc.push(rbuf[0], plant.position_m());",
        std("sim::"),
    ),
    (
        7,
        "saturation divergence check disabled (limit 100 % of the window)",
        "crates/nanoservo/src/sim/run.rs",
        "if sat_window as f64 > SATURATION_LIMIT * window as f64 {",
        "if sat_window as f64 > window as f64 {",
        std("sim::"),
    ),
    (
        8,
        "tracking-lost check disabled (bound in um compared with an error in m)",
        "crates/nanoservo/src/sim/run.rs",
        "if (y_meas - rbuf[0]).abs() > range {",
        "if (y_meas - rbuf[0]).abs() > range * 1e6 {",
        std("sim::"),
    ),
    (
        9,
        "PPF Tustin prewarping removed",
        "crates/nanoservo-core/src/linear/ppf_i.rs",
        "let ppf = Biquad::tustin(ppf_num, ppf_den, t, prewarp)?;",
        "let ppf = Biquad::tustin(ppf_num, ppf_den, t, None)?;",
        CORE,
    ),
    (
        10,
        "Oustaloup section prewarping removed",
        "crates/nanoservo-core/src/filter/fractional.rs",
        "Biquad::tustin([0.0, g, g * wz], [0.0, 1.0, wp], t, Some(pre))?;",
        "Biquad::tustin([0.0, g, g * wz], [0.0, 1.0, wp], t, None)?;",
        CORE,
    ),
    (
        11,
        "observer ignoring the sensor (correction dropped)",
        "crates/nanoservo-core/src/smc/observer.rs",
        "out[i] = z[i] + p.gain[i] * r;",
        "out[i] = z[i];",
        CORE,
    ),
    (
        12,
        "sig_pow jet recurrence missing its division by f0",
        "crates/nanoservo-core/src/smc/jet.rs",
        "out[k] = (a - k as f64 * b) * inv_f0 * INV_K[k];",
        "out[k] = (a - k as f64 * b) * INV_K[k];",
        CORE,
    ),
    (
        13,
        "decade weighting sqrt(df/f) removed from the fit weights",
        "crates/nanoservo/src/ident/fit.rs",
        "(df / f).sqrt() / mag",
        "df.sqrt() / mag",
        std("ident::", lib=True),
    ),
    (
        14,
        "FRF smoother broken (sign of the slope term in the local linear fit)",
        "crates/nanoservo/src/ident/frf.rs",
        "((r0 * g11 - r1 * g01) / det, (r1 * g00 - r0 * g01) / det)",
        "((r0 * g11 + r1 * g01) / det, (r1 * g00 - r0 * g01) / det)",
        std("ident::"),
    ),
]

FAILED_TEST = re.compile(r"^test (\S+) \.\.\. FAILED")
BUILD_ERROR = re.compile(r"^error(\[E\d+\])?: ", re.M)
BINARY = re.compile(r"^\s+Running (\S+)")
CRASH = re.compile(r"error: test failed, to rerun pass `([^`]*)`.*\n\nCaused by:\n\s+process didn't exit successfully: .*\((signal: [^)]*)\)")


def failing_tests(out):
    """`binary:test` for every failing test in cargo's output (binary: `lib` or the test file)."""
    found, binary = [], "?"
    for line in out.splitlines():
        m = BINARY.match(line)
        if m:
            path = m.group(1)
            binary = "lib" if path.startswith("unittests") else Path(path).stem
            continue
        m = FAILED_TEST.match(line)
        if m and f"{binary}:{m.group(1)}" not in found:
            found.append(f"{binary}:{m.group(1)}")
    return found


def run(cmd, timeout):
    """(returncode or None on timeout, combined output, seconds)."""
    t0 = time.monotonic()
    p = subprocess.Popen(
        cmd,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        errors="replace",
        start_new_session=True,
    )
    try:
        out, _ = p.communicate(timeout=timeout)
        return p.returncode, out, time.monotonic() - t0
    except BaseException:
        # timeout, Ctrl-C or anything else: end cargo and the tests it started, then re-raise
        # unless it was the timeout
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, _ = p.communicate()
        if sys.exc_info()[0] is subprocess.TimeoutExpired:
            return None, out, time.monotonic() - t0
        raise


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ids", nargs="*", type=int, help="bug ids (default: all)")
    ap.add_argument("--full", action="store_true", help="run the whole workspace's tests")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds per bug (default 3600)")
    ap.add_argument("--list", action="store_true", help="print the table and exit")
    ap.add_argument("--log-dir", help="keep each bug's cargo output in DIR/bug-ID.log")
    args = ap.parse_args()

    known = {b[0]: b for b in BUGS}
    unknown = [i for i in args.ids if i not in known]
    if unknown:
        ap.error(f"unknown bug ids {unknown} (known: 1..{len(BUGS)})")
    selected = [known[i] for i in args.ids] if args.ids else BUGS

    if args.list:
        for bid, desc, path, old, new, cmd in selected:
            print(f"{bid:2}  {desc}\n    {path}\n    - {old}\n    + {new}\n    $ {' '.join(cmd)}")
        return 0

    # every patch must apply before anything runs
    moved = []
    for bid, desc, path, old, _new, _cmd in selected:
        f = ROOT / path
        count = f.read_text().count(old) if f.exists() else -1
        if count != 1:
            where = "file missing" if count < 0 else f"found {count} times"
            moved.append(f"bug {bid} ({desc}): `{old}` in {path}: {where}, expected once")
    if moved:
        for m in moved:
            print(f"PATCH DOES NOT APPLY: {m}", file=sys.stderr)
        return 2

    if args.log_dir:
        Path(args.log_dir).mkdir(parents=True, exist_ok=True)
    survived, broken = [], []
    for bid, desc, path, old, new, cmd in selected:
        cmd = FULL if args.full else cmd
        f = ROOT / path
        original = f.read_text()
        try:
            f.write_text(original.replace(old, new, 1))
            rc, out, secs = run(cmd, args.timeout)
        finally:
            f.write_text(original)
        if args.log_dir:
            (Path(args.log_dir) / f"bug-{bid}.log").write_text(out)
        failed = failing_tests(out)
        crashes = [f"{b} ({s})" for b, s in CRASH.findall(out)]
        head = f"bug {bid:2} {desc} [{path}] ({secs:.0f} s):"
        if rc is None:
            print(f"{head} TIMEOUT after {args.timeout:.0f} s (not counted as caught)", flush=True)
            survived.append(bid)
        elif rc == 0:
            print(f"{head} SURVIVED", flush=True)
            survived.append(bid)
        elif failed or crashes:
            print(f"{head} caught by {', '.join(failed + crashes)}", flush=True)
        elif BUILD_ERROR.search(out):
            print(f"{head} DOES NOT BUILD (fix the patch)", flush=True)
            broken.append(bid)
        else:
            tail = out.strip().splitlines()[-3:]
            print(f"{head} caught (cargo exit {rc}, no failing test named: {' | '.join(tail)})")
    if broken:
        return 2
    return 1 if survived else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("interrupted (the patched file was restored)", file=sys.stderr)
        sys.exit(130)
