//! The bad-input audit of the binary, as a test: a few hundred bad or edge-case invocations
//! over every subcommand and file type, each checked for
//!
//! - no panic or abort (exit status 101, 134, or death by a signal);
//! - no `NaN` or `inf` in the output (nor in messages, unless the arguments had one);
//! - no run over 60 s (each is killed there and counted);
//! - lost output (stdout on `/dev/full`) never exit 0; a closed pipe exits 141; a failed
//!   stderr (`2>/dev/full`) changes nothing but the message;
//! - the refusals the audit found missing (silent wrong successes) are refusals.
//!
//! `NANOSERVO_AUDIT_REPORT=1` prints the counts.

use crate::{reference_stage_with, scratch_dir, scratch_file};
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Where a case's stdout and stderr go.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Sink {
    /// Read by the test.
    Pipe,
    /// `/dev/full`: every write fails with ENOSPC.
    Full,
    /// A pipe whose reader has gone (stdout only).
    Closed,
}

#[derive(Debug)]
struct Case {
    args: Vec<String>,
    stdout: Sink,
    stderr: Sink,
    /// The status must be non-zero (a refusal).
    must_refuse: bool,
}

fn case(args: &[&str]) -> Case {
    Case {
        args: args.iter().map(|s| s.to_string()).collect(),
        stdout: Sink::Pipe,
        stderr: Sink::Pipe,
        must_refuse: true,
    }
}

#[derive(Default, Debug)]
struct Counts {
    runs: usize,
    panics: usize,
    aborts_or_signals: usize,
    over_60_s: usize,
    non_finite_output: usize,
    lost_output_exit_0: usize,
    closed_pipe_not_141: usize,
    silent_successes: usize,
    slowest_s: f64,
}

fn sink(s: Sink) -> Stdio {
    match s {
        Sink::Pipe => Stdio::piped(),
        // the reader closed before the child starts (closing it after would race the writes)
        // (`head -c 0` holds the reading end and exits without reading)
        Sink::Closed => {
            let mut reader = Command::new("head")
                .args(["-c", "0"])
                .stdin(Stdio::piped())
                .spawn()
                .expect("head runs");
            let writer = reader.stdin.take().expect("the pipe");
            reader.wait().expect("head exits");
            Stdio::from(writer)
        }
        Sink::Full => Stdio::from(std::fs::File::create("/dev/full").expect("/dev/full")),
    }
}

/// A word `nan`, `inf` or `infinity` (any case) in `s`.
fn non_finite_word(s: &str) -> bool {
    s.split(|c: char| !c.is_ascii_alphanumeric())
        .any(|w| ["nan", "inf", "infinity"].contains(&w.to_ascii_lowercase().as_str()))
}

fn run(c: &Case, n: &mut Counts, failures: &mut Vec<String>) {
    n.runs += 1;
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(&c.args)
        .stdin(Stdio::null())
        .stdout(sink(c.stdout))
        .stderr(sink(c.stderr))
        .spawn()
        .expect("the binary runs");
    // drain the pipes on threads so that a large output cannot block the child
    let drain = |p: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            if let Some(mut p) = p {
                let _ = p.read_to_end(&mut s);
            }
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let out = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let err = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let limit = Duration::from_secs(60);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let (out, err) = (out.join().unwrap(), err.join().unwrap());
    let secs = t0.elapsed().as_secs_f64();
    n.slowest_s = n.slowest_s.max(secs);
    let mut fail = |what: &str, count: &mut usize| {
        *count += 1;
        failures.push(format!("{what}: {:?}\n  stderr: {:.600}", c, err));
    };
    let Some(status) = status else {
        fail("over 60 s", &mut n.over_60_s);
        return;
    };
    let Some(code) = status.code() else {
        fail("killed by a signal", &mut n.aborts_or_signals);
        return;
    };
    if code == 101 || err.contains("panicked") {
        fail("panic", &mut n.panics);
    }
    if code == 134 {
        fail("abort", &mut n.aborts_or_signals);
    }
    // a message may quote a non-finite value the arguments or the files they name gave
    let args_non_finite = c.args.iter().any(|a| {
        non_finite_word(a)
            || std::fs::read(a)
                .map(|b| non_finite_word(&String::from_utf8_lossy(&b)))
                .unwrap_or(false)
    });
    if non_finite_word(&out) || (!args_non_finite && non_finite_word(&err)) {
        fail("NaN or inf in the output", &mut n.non_finite_output);
    }
    if c.stdout == Sink::Full && code == 0 {
        fail(
            "output lost to /dev/full, exit 0",
            &mut n.lost_output_exit_0,
        );
    }
    if c.stdout == Sink::Closed && code != 141 {
        fail(
            &format!("closed pipe exit {code}, not 141"),
            &mut n.closed_pipe_not_141,
        );
    }
    if c.must_refuse && code == 0 {
        fail("accepted", &mut n.silent_successes);
    }
}

const BAD_NUMBERS: [&str; 10] = [
    "0",
    "-1",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "18446744073709551615",
    "1e13",
    "abc",
    "",
];

/// Bad or edge-case files of every type the binary reads.
fn bad_files() -> Vec<String> {
    let dir = scratch_dir();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../nanoservo/data/reference_stage.toml"),
    )
    .unwrap();
    let mut v = vec![
        "/nonexistent/file".to_string(),
        dir.display().to_string(), // a directory
        "/dev/null".to_string(),   // empty
        scratch_file("audit_binary.toml", "\u{0}\u{1}\u{2}garbage\u{7f}")
            .display()
            .to_string(),
        scratch_file("audit_bom.toml", &format!("\u{feff}{text}"))
            .display()
            .to_string(),
        scratch_file("audit_cr.toml", &text.replace('\n', "\r"))
            .display()
            .to_string(),
        scratch_file("audit_huge.toml", &text.replace("0.15 ", "1e308 "))
            .display()
            .to_string(),
    ];
    let corpus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    for t in [
        "stage_toml",
        "params_toml",
        "model_toml",
        "hysteresis_toml",
        "record_csv",
    ] {
        for e in std::fs::read_dir(corpus.join(t)).unwrap() {
            v.push(e.unwrap().path().display().to_string());
        }
    }
    v
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    let out = scratch_dir().join("audit_out");
    let out = out.to_str().unwrap().to_string();
    // numeric flags, each with every bad number (refusals, except where a bad number is a
    // legal value, marked `false`)
    let numeric: Vec<(Vec<&str>, &str, bool)> = vec![
        (vec!["track", "--controller", "pid"], "--freq", true),
        (
            vec!["track", "--controller", "pid", "--freq", "50"],
            "--amplitude",
            true,
        ),
        (
            vec!["track", "--controller", "pid", "--freq", "50"],
            "--mode1-shift",
            false,
        ),
        (
            vec![
                "track",
                "--controller",
                "pid",
                "--freq",
                "50",
                "--learn",
                "ilc",
            ],
            "--iterations",
            true,
        ),
        (
            vec![
                "track",
                "--controller",
                "pid",
                "--freq",
                "50",
                "--learn",
                "ilc",
            ],
            "--learn-gain",
            true,
        ),
        (
            vec![
                "track",
                "--controller",
                "pid",
                "--freq",
                "50",
                "--learn",
                "rc",
            ],
            "--q-bandwidth",
            true,
        ),
        (
            vec!["track", "--controller", "fotsmc", "--freq", "50"],
            "--seed",
            false,
        ),
        // Δ̄ = 0 (an exact estimate) and a huge finite bound are legal
        (vec!["analyze"], "--delta-bar", false),
        (vec!["bench"], "--steps", true),
        (vec!["ensemble"], "--samples", true),
        (vec!["ensemble", "--samples", "4"], "--spread", false),
        (vec!["ensemble", "--samples", "4"], "--freq", true),
        (vec!["ensemble", "--samples", "4"], "--extra-delay", false),
        (vec!["tune", "--controller", "pid"], "--budget", true),
        (
            vec!["tune", "--controller", "pid", "--budget", "60000"],
            "--robust",
            true,
        ),
        (
            vec!["tune", "--controller", "pid", "--budget", "1"],
            "--freq",
            true,
        ),
        (vec!["reproduce", "--retune"], "--tune-budget", true),
        (
            vec!["experiment", "chirp", "--out", &out],
            "--duration",
            true,
        ),
        (
            vec!["experiment", "chirp", "--out", &out],
            "--amplitude",
            false,
        ),
        (vec!["experiment", "chirp", "--out", &out], "--fmin", true),
        (vec!["experiment", "chirp", "--out", &out], "--fmax", true),
        (
            vec!["experiment", "hysteresis", "--out", &out],
            "--period",
            true,
        ),
        (
            vec!["experiment", "hysteresis", "--out", &out],
            "--levels",
            true,
        ),
        (
            vec!["experiment", "hysteresis", "--out", &out],
            "--amplitude",
            true,
        ),
        (
            vec!["export", "--controller", "pid", "--out", &out],
            "--steps",
            true,
        ),
        (
            vec!["export", "--controller", "pid", "--out", &out],
            "--freq",
            true,
        ),
    ];
    for (base, flag, refuse) in &numeric {
        for x in BAD_NUMBERS {
            let mut a = base.clone();
            a.extend([*flag, x]);
            // a negative shift or spread or seed may be legal; 0 too
            let mut c = case(&a);
            c.must_refuse = *refuse || !["0", "-1"].contains(&x);
            // a seed may be any u64, the TDE bound any finite value the region survives
            let legal_huge = (*flag == "--seed" && x == "18446744073709551615")
                || (*flag == "--delta-bar" && ["1e13", "18446744073709551615"].contains(&x));
            if legal_huge {
                c.must_refuse = false;
            }
            v.push(c);
        }
    }
    // every file flag with every bad file
    let files = bad_files();
    let record = scratch_dir().join("audit_chirp.csv");
    let record = record.to_str().unwrap().to_string();
    let file_flags: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["track", "--controller", "pid", "--freq", "50"],
            "--stage",
        ),
        (
            vec!["track", "--controller", "pid", "--freq", "50"],
            "--params",
        ),
        (
            vec!["track", "--controller", "fotsmc", "--freq", "50"],
            "--design-model",
        ),
        (
            vec!["track", "--controller", "fotsmc", "--freq", "50"],
            "--hysteresis",
        ),
        (vec!["identify", "--poles", "4", "--zeros", "2"], "--data"),
        (vec!["identify-hysteresis"], "--data"),
    ];
    for (base, flag) in &file_flags {
        for f in &files {
            // the corpus has good files too: only the bad ones must be refused
            let good = [
                "reference.toml",
                "stage_b.toml",
                "default.toml",
                "override.toml",
            ]
            .iter()
            .chain(&["identified.toml", "chirp_head.csv", "hysteresis_head.csv"])
            .chain(&["alpha2_within_tolerance.toml"])
            .any(|g| f.ends_with(g));
            let wrong_kind = (flag.contains("stage") && !f.contains("stage_toml"))
                || (flag.contains("params") && !f.contains("params_toml"))
                || (flag.contains("model") && !f.contains("model_toml"))
                || (flag.contains("hysteresis") && !f.contains("hysteresis_toml"))
                || (flag.contains("data") && !f.contains("record_csv"));
            // identify-hysteresis fits for seconds: only on what it must refuse
            if *flag == "--data" && base[0] == "identify-hysteresis" && !wrong_kind {
                continue;
            }
            let mut a = base.clone();
            a.extend([*flag, f.as_str()]);
            let mut c = case(&a);
            // an empty parameter file overrides nothing: the defaults
            let empty_params = *flag == "--params" && f == "/dev/null";
            c.must_refuse = (wrong_kind || !good) && !empty_params;
            // records: what the reader accepts is issue 9's (BOM, CR-only, NaN)
            if f.contains("record_csv") {
                c.must_refuse = false;
            }
            // a stage C run of the PID is legal; the sliding mode on it is refused; a BOM
            // before valid TOML is valid UTF-8 text
            if f.ends_with("stage_c.toml") || f.ends_with("audit_bom.toml") {
                c.must_refuse = false;
            }
            v.push(c);
        }
    }
    // the audit's silent wrong successes
    let cutoff = scratch_file(
        "audit_cutoff.toml",
        "[pid]\nderivative_cutoff_hz = 15000.0\n",
    );
    let alpha1 = reference_stage_with(
        "audit_alpha1.toml",
        "alpha1_um_per_v = 0.015 ",
        "alpha1_um_per_v = 0.16 ",
    );
    for k in ["fotsmc", "lsmc", "ppfi", "irc", "notch-pid"] {
        v.push(case(&[
            "track",
            "--controller",
            k,
            "--freq",
            "50",
            "--params",
            cutoff.to_str().unwrap(),
        ]));
    }
    v.push(case(&[
        "track",
        "--controller",
        "pid",
        "--freq",
        "50",
        "--stage",
        alpha1.to_str().unwrap(),
    ]));
    v.push(case(&[
        "track",
        "--controller",
        "pid",
        "--freq",
        "0.0025",
        "--csv",
        &record,
    ]));
    // usage errors, unknown values
    for a in [
        vec!["track"],
        vec!["track", "--controller", "nope", "--freq", "50"],
        vec![
            "track",
            "--controller",
            "pid",
            "--freq",
            "50",
            "--sensing",
            "x",
        ],
        vec![
            "track",
            "--controller",
            "pid",
            "--freq",
            "50",
            "--reference",
            "x",
        ],
        vec!["nope"],
        vec!["table1", "--sensing", "nope"],
        vec!["tune"],
        vec!["export", "--controller", "pid"],
        vec![
            "export",
            "--controller",
            "pid",
            "--out",
            "/nonexistent/x.nsv",
        ],
        vec!["experiment", "chirp", "--out", "/nonexistent/x.csv"],
        vec!["experiment", "nope", "--out", "x"],
        vec![
            "identify",
            "--data",
            "/dev/null",
            "--poles",
            "1",
            "--zeros",
            "5",
        ],
        vec!["reproduce", "--tune-budget", "10"],
        vec!["reproduce", "--retune", "--tune-budget", "1"],
        vec![
            "track",
            "--controller",
            "pid",
            "--freq",
            "50",
            "--csv",
            "/nonexistent/x.csv",
        ],
    ] {
        v.push(case(&a));
    }
    // lost output and closed pipes on runs that succeed, and a failed stderr on refusals
    let good: Vec<Vec<&str>> = vec![
        vec!["--help"],
        vec!["--version"],
        vec!["track", "--controller", "pid", "--freq", "100"],
        vec!["track", "--controller", "pid", "--freq", "100", "--json"],
        vec!["track", "--controller", "fotsmc", "--freq", "100"],
        vec!["analyze", "--delta-bar", "1"],
        vec!["ensemble", "--samples", "2", "--controllers", "pid"],
        vec!["experiment", "chirp", "--duration", "0.5", "--out", &record],
        vec![
            "identify", "--data", &record, "--poles", "4", "--zeros", "2", "--fmax", "1000",
        ],
        vec!["export", "--controller", "pid", "--out", &out],
    ];
    for a in &good {
        for (o, e) in [(Sink::Full, Sink::Pipe), (Sink::Closed, Sink::Pipe)] {
            let mut c = case(a);
            c.stdout = o;
            c.stderr = e;
            c.must_refuse = o == Sink::Full;
            v.push(c);
        }
    }
    let n = v.len();
    for i in 0..n {
        if v[i].must_refuse && v[i].stdout == Sink::Pipe && i % 4 == 0 {
            let mut c = case(&v[i].args.iter().map(|s| s.as_str()).collect::<Vec<_>>());
            c.stderr = Sink::Full;
            v.push(c);
        }
    }
    v
}

#[test]
fn bad_input_audit_finds_no_panic_no_nan_no_hang_and_no_lost_output() {
    // the record the identify cases read, made first
    let record = scratch_dir().join("audit_chirp.csv");
    let (code, _, err) = crate::run_cli(&[
        "experiment",
        "chirp",
        "--duration",
        "0.5",
        "--out",
        record.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let cases = cases();
    let mut counts = Counts::default();
    let mut failures = Vec::new();
    for c in &cases {
        run(c, &mut counts, &mut failures);
    }
    if std::env::var_os("NANOSERVO_AUDIT_REPORT").is_some() {
        eprintln!("audit: {counts:?}");
    }
    assert!(counts.runs >= 300, "{} cases", counts.runs);
    assert!(failures.is_empty(), "{counts:?}\n{}", failures.join("\n"));
}
