//! The checks the fuzz targets (`fuzz/`, `cargo +nightly fuzz run <target>`) apply to
//! arbitrary bytes, one per format the program reads and one for the core's `step`; the
//! seed corpus in `fuzz/corpus/` is replayed through the same functions by `cargo test`
//! (`tests/fuzz_corpus.rs`). Each panics on a broken promise, never on bad input:
//!
//! - a file is refused with a message (no number printed as hundreds of digits unless the
//!   input itself has them), or accepted with everything derived from it finite;
//! - a controller step returns a finite command inside the limits, or holds the last one
//!   and leaves every state exactly as it was ([`check_step`], the property tests' check).

use crate::control::{AnyController, ControllerKind, LoopBuilder, Params, SensingMode};
use crate::ident::Record;
use crate::model::{HysteresisFile, ModelFile};
use crate::stage::StageConfig;
use nanoservo_core::bouc_wen::BoucWen;
use nanoservo_core::deploy::Deployment;
use nanoservo_core::learn::Learned;
use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};
use std::fmt::Debug;
use std::sync::OnceLock;

/// Longest run of digits in `s`.
fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

/// An error message of `input`: numbers in exponent form when huge or tiny, so no run of
/// 25 digits or more unless the input had one (a parser quotes its input).
fn check_message(msg: &str, input: &str) {
    assert!(!msg.is_empty(), "empty error message");
    assert!(
        longest_digit_run(msg) < 25 || longest_digit_run(input) >= 25,
        "a number printed at length: {msg:.400}"
    );
}

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// A stage file: refused with a message, or accepted with finite hysteresis slopes and
/// loop settings, and the default parameters checked against it without a panic.
pub fn stage_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match StageConfig::from_toml_str(t, "fuzz.toml") {
        Ok(st) => {
            let (lo, mid, hi) = st.hysteresis_slopes();
            assert!(lo.is_finite() && mid > 0.0 && hi.is_finite() && lo <= hi);
            assert!(st.sample_period_s().is_finite() && st.sample_period_s() > 0.0);
            assert!(st.sensor_v_per_m().is_finite());
            if let Err(e) = Params::paper().check_against(&st, "the default parameters") {
                check_message(&e.to_string(), t);
            }
        }
        Err(e) => check_message(&e.to_string(), t),
    }
}

/// A parameter file (overrides of the defaults): refused with a message, or accepted,
/// checked against the reference stage without a panic, and written back identically.
pub fn params_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match Params::from_overrides(t, "fuzz.toml") {
        Ok(p) => {
            if let Err(e) = p.check_against(&reference_stage(), "fuzz.toml") {
                check_message(&e.to_string(), t);
            }
            let back = Params::from_toml_str(&p.to_toml(), "written")
                .expect("an accepted parameter set reads back");
            assert_eq!(back, p, "the parameters do not round-trip");
        }
        Err(e) => check_message(&e.to_string(), t),
    }
}

/// An identified model file: refused with a message, or accepted with a realisable model.
pub fn model_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match ModelFile::from_toml_str(t, "fuzz.toml") {
        Ok(m) => {
            let z = m.zpk();
            assert!(z.gain().is_finite());
            assert!(z.zeros().len() < z.poles().len());
        }
        Err(e) => check_message(&e.to_string(), t),
    }
}

/// An identified hysteresis file: refused with a message, or accepted with an element whose
/// output stays finite over a cycle through its operating point.
pub fn hysteresis_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match HysteresisFile::from_toml_str(t, "fuzz.toml") {
        Ok(h) => {
            let p = h.params();
            assert!(p.alpha1() < p.d());
            let mut bw = BoucWen::with_state(p, h.u0_v, h.h0_v);
            for k in 0..64 {
                let u = h.u0_v + 5.0 * (f64::from(k) * 0.3).sin();
                bw.step(u);
                assert!(bw.output().is_finite(), "{h:?}: output at u = {u}");
            }
        }
        Err(e) => check_message(&e.to_string(), t),
    }
}

/// An export image (NSVC v1, the core's parser): refused, or a loop that keeps its contract
/// over readings made of the remaining bytes.
pub fn export_image(data: &[u8]) {
    let Ok(mut d) = Deployment::from_bytes(data) else {
        return;
    };
    let limits = d.loop_spec().limits;
    if d.reset().is_err() {
        return;
    }
    let mut last = None;
    for (k, chunk) in data.chunks(8).take(256).enumerate() {
        let mut b = [0u8; 8];
        b[..chunk.len()].copy_from_slice(chunk);
        let y_v = if k % 2 == 0 {
            f64::from_le_bytes(b)
        } else {
            d.signal(nanoservo_core::deploy::Signal::SensorV) + 1e-3 * f64::from(b[0])
        };
        let o = d.step(y_v, None);
        assert!(
            o.u_v.is_finite() && o.u_v >= limits.min() && o.u_v <= limits.max(),
            "{o:?}"
        );
        match (o.fault, last) {
            (Some(_), Some(u)) => assert_eq!(o.u_v, u, "a held step changed the command"),
            (None, _) => last = Some(o.u_v),
            _ => {}
        }
    }
}

/// A record (`t,u,y`): refused with a message, or read with its columns of one length.
/// (The reader's own promises, non-finite values and line endings, are issue 9's.)
pub fn record_csv(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match Record::from_csv_str(t, "fuzz.csv") {
        Ok(r) => assert!(!r.is_empty() && r.sample_rate_hz() > 0.0),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

/// One step of `c` checked against the contract: a finite command within `limits`; when
/// held, the last command returned and every state (its `Debug`, round-trip precision)
/// unchanged less the fault latches. `last_u` is the last command passed.
///
/// # Errors
/// What was broken, as text.
pub fn check_step<C: Controller + Clone + Debug>(
    c: &mut C,
    limits: OutputLimits,
    input: &StepInput<'_>,
    last_u: &mut f64,
) -> Result<(), String> {
    let before = c.clone();
    let u = c.step(input);
    if !(u.is_finite() && u >= limits.min() && u <= limits.max()) {
        return Err(format!(
            "command {u} outside [{}, {}]",
            limits.min(),
            limits.max()
        ));
    }
    match c.last_step_fault() {
        Some(f) => {
            if u != *last_u {
                return Err(format!("{f:?} returned {u}, not the held {last_u}"));
            }
            if c.fault().is_none() {
                return Err(format!("{f:?} held the step but latched nothing"));
            }
            let (a, b) = (state(&before), state(c));
            if a != b {
                return Err(format!("{f:?} changed the state:\n{}", first_diff(&a, &b)));
            }
        }
        None => *last_u = u,
    }
    Ok(())
}

/// The controller's state as text, less its fault latches (which a held step sets).
pub fn state<C: Debug>(c: &C) -> String {
    let mut s = format!("{c:?}");
    while let Some(i) = s.find("latch: FaultLatch {") {
        let j = i + s[i..].find('}').expect("the latch's closing brace");
        s.replace_range(i..=j, "");
    }
    s
}

/// Where `a` and `b` first differ, with some context.
pub fn first_diff(a: &str, b: &str) -> String {
    let i = a
        .bytes()
        .zip(b.bytes())
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len()));
    let lo = i.saturating_sub(80);
    let cut = |s: &str| {
        let (mut l, mut h) = (lo.min(s.len()), (i + 80).min(s.len()));
        while !s.is_char_boundary(l) {
            l -= 1;
        }
        while !s.is_char_boundary(h) {
            h += 1;
        }
        s[l..h].to_string()
    };
    format!("before: ...{}\nafter:  ...{}", cut(a), cut(b))
}

fn reference_stage() -> StageConfig {
    static STAGE: OnceLock<StageConfig> = OnceLock::new();
    STAGE.get_or_init(StageConfig::reference).clone()
}

/// Every controller and sensing mode on the reference stage with the paper's parameters,
/// at rest (built once): the controller, its derivative order.
pub fn controllers() -> &'static [(String, AnyController, Option<usize>)] {
    static ALL: OnceLock<Vec<(String, AnyController, Option<usize>)>> = OnceLock::new();
    ALL.get_or_init(|| {
        let (p, st) = (Params::paper(), StageConfig::reference());
        let mut v = Vec::new();
        for kind in ControllerKind::ALL {
            for mode in SensingMode::ALL {
                let lp = LoopBuilder::new(kind, &p, &st)
                    .sensing(mode)
                    .build()
                    .expect("the paper's controllers build");
                let n = lp.controller.derivative_order();
                v.push((format!("{kind:?} {mode:?}"), lp.controller, n));
            }
        }
        v
    })
}

/// The paper's PID with a learned feedforward (`Learned<C>`, iterative learning over
/// 2 periods of a 100 Hz triangle, then frozen), at rest (built once).
pub fn learned_pid() -> &'static Learned<AnyController> {
    static L: OnceLock<Learned<AnyController>> = OnceLock::new();
    L.get_or_init(|| {
        let (p, st) = (Params::paper(), StageConfig::reference());
        let kind = ControllerKind::Pid;
        let spec = crate::sim::RunSpec::triangle(&p.reference, 100.0);
        let source = crate::control::DesignSource::default();
        let (models, _) = crate::learn::models(kind, &p, &st, &source, &spec, 200, 0.0)
            .expect("the learning models of the paper's PID");
        let form = nanoservo_core::learn::LearnForm::Ilc { iterations: 2 };
        let d = crate::learn::design(&models, form, 1, 0.5, None, 10.0)
            .expect("a learner for the paper's PID");
        let lp = LoopBuilder::new(kind, &p, &st)
            .build()
            .expect("the paper's PID");
        let limits = lp.controller.limits();
        Learned::new(lp.controller, d.params, limits)
    })
}

/// The core's `step` on arbitrary bytes, for every controller and sensing mode, and for a
/// learned loop ([`learned_pid`]): 10 bytes a step,
/// a selector and a value, make the measurement, the reference, its look-ahead and the
/// derivatives (near the operating point or anything an `f64` can hold), or a reset.
///
/// # Panics
/// On a broken contract, naming the controller and the step.
pub fn core_step(data: &[u8]) {
    for (name, base, n) in controllers() {
        let mut c = base.clone();
        let limits = c.limits();
        run_bytes(&mut c, limits, *n, data).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let mut c = learned_pid().clone();
    let limits = c.controller().limits();
    run_bytes(&mut c, limits, None, data).unwrap_or_else(|e| panic!("learned PID: {e}"));
}

fn run_bytes<C: Controller + Clone + Debug>(
    c: &mut C,
    limits: OutputLimits,
    n_deriv: Option<usize>,
    data: &[u8],
) -> Result<(), String> {
    let y0 = 1.4e-5;
    let op = OperatingPoint { y: y0, u: 5.0 };
    c.reset(op).map_err(|f| format!("reset refused: {f:?}"))?;
    let mut last_u = limits.clamp(5.0);
    let mut r = [y0; 11];
    let mut ra = [y0; 11];
    let mut d = [0.0; 11];
    d[0] = y0;
    for (k, chunk) in data.chunks(10).enumerate() {
        let sel = chunk[0];
        let mut b = [0u8; 8];
        let rest = &chunk[1..];
        b[..rest.len().min(8)].copy_from_slice(&rest[..rest.len().min(8)]);
        let raw = f64::from_le_bytes(b);
        let near = y0 + 1e-6 * f64::from(i16::from_le_bytes([b[0], b[1]])) / 32768.0;
        let v = if sel & 0x80 == 0 { near } else { raw };
        let i = usize::from(chunk.get(9).copied().unwrap_or(0)) % 11;
        let mut y = near;
        match sel & 0x07 {
            0 | 1 => y = v,
            2 => r[i] = v,
            3 => ra[i] = v,
            4 => d[i] = v,
            5 => {
                let op = OperatingPoint { y: v, u: 5.0 };
                let finite = v.is_finite();
                let before = state(c);
                match c.reset(op) {
                    Ok(()) if !finite => return Err(format!("reset accepted {op:?}")),
                    Ok(()) => last_u = limits.clamp(5.0),
                    Err(_) if finite && v.abs() < 1e-3 => {
                        return Err(format!("reset refused {op:?}"));
                    }
                    Err(_) => {
                        if state(c) != before {
                            return Err("a refused reset changed the state".into());
                        }
                    }
                }
                continue;
            }
            _ => {}
        }
        let ref_len = if sel & 0x40 != 0 { 1 } else { 11 };
        let input = StepInput {
            reference: &r[..ref_len],
            y,
            reference_ahead: (sel & 0x20 == 0).then_some(&ra[..]),
            derivatives: n_deriv.map(|n| &d[..=n]),
        };
        check_step(c, limits, &input, &mut last_u).map_err(|e| format!("step {k}: {e}"))?;
    }
    Ok(())
}
