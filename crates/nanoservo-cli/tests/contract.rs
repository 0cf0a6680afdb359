//! The core's contract, over random and adversarial input sequences for every controller and
//! sensing mode (a seeded generator, so every failure replays):
//!
//! - every step returns a finite command inside the controller's limits;
//! - a held step (`last_step_fault` set) returns the last command and leaves every state as
//!   it was, checked on the whole controller (its `Debug`, which prints every value at
//!   round-trip precision), less the fault latch itself;
//! - `reset` refuses a non-finite operating point (an error, the controller as it was) and
//!   accepts a finite one (fault cleared);
//! - the PID's integral (PID and notch-PID) stays inside the actuator range, the PPF+I's stays
//!   finite.
//!
//! - a learned loop (`Learned<C>` of the core's `learn/`) keeps the same contract.
//!
//! Cases per controller and mode: `NANOSERVO_CONTRACT_CASES` (default 64: 128,000 steps in
//! about a second); a long run: `NANOSERVO_CONTRACT_CASES=10000 cargo test --release -p
//! nanoservo-cli --test all contract` (20 M steps, about two minutes). A failure names its seed;
//! `NANOSERVO_CONTRACT_SEED=S` replays that one case.

use nanoservo::control::{AnyController, ControllerKind, LoopBuilder, Params, SensingMode};
use nanoservo::fuzz_checks::{check_step, learned_pid, state};
use nanoservo::stage::StageConfig;
use nanoservo_core::{Controller, Fault, OperatingPoint, OutputLimits, StepInput};

const STEPS: usize = 200;

/// splitmix64: small, seedable, good enough to spread cases.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn normal(&mut self) -> f64 {
        // Box-Muller
        let (a, b) = (self.unit().max(1e-300), self.unit());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
    /// Something no sensor should give: NaN, infinities, huge, tiny, subnormal, signed zeros,
    /// or any magnitude from 1e-320 to 1e308.
    fn adversarial(&mut self) -> f64 {
        let sign = if self.chance(0.5) { 1.0 } else { -1.0 };
        match self.below(10) {
            0 => f64::NAN,
            1 => sign * f64::INFINITY,
            2 => sign * 1e302,
            3 => sign * f64::MAX,
            4 => sign * 5e-324,
            5 => sign * 1e-310,
            6 => sign * 0.0,
            7 => sign * 1e6 * self.unit(),
            8 => sign * 10f64.powf(-320.0 + 628.0 * self.unit()),
            _ => sign * 1e150,
        }
    }
}

/// How the sequence of a case is made.
#[derive(Clone, Copy, Debug)]
enum Style {
    /// Tracking, with a rare bad value.
    Sparse,
    /// Tracking, with bursts of bad values.
    Bursts,
    /// Bad values half the time, anywhere.
    Hostile,
    /// Finite but huge excursions of the measurement (the audit's |r - y| ~ 1e302).
    HugeFinite,
}

/// Reference and derivatives of a sine about `y0` at `t`, as a loop would give them.
fn smooth(y0: f64, t: f64, out: &mut [f64]) {
    let (a, w) = (2e-6, 2.0 * std::f64::consts::PI * 50.0);
    let mut scale = a;
    for (k, o) in out.iter_mut().enumerate() {
        let s = (w * t + k as f64 * std::f64::consts::FRAC_PI_2).sin();
        *o = if k == 0 { y0 + a * s } else { scale * s };
        scale *= w;
    }
}

struct Outcome {
    held: usize,
    steps: usize,
}

fn run_case<C: Controller + Clone + std::fmt::Debug>(
    base: &C,
    limits: OutputLimits,
    n_deriv: Option<usize>,
    seed: u64,
    integrals: fn(&C, &str),
) -> Outcome {
    let mut rng = Rng(seed);
    let style = [
        Style::Sparse,
        Style::Bursts,
        Style::Hostile,
        Style::HugeFinite,
    ][rng.below(4) as usize];
    let mut c = base.clone();
    let y0 = 1.4e-5;
    let dt = 5e-5;
    c.reset(OperatingPoint { y: y0, u: 5.0 }).unwrap();
    let mut last_u = limits.clamp(5.0);
    let (mut held, mut burst) = (0, 0);
    let ctx = |k: usize| format!("seed {seed} ({style:?}), step {k}");
    for k in 0..STEPS {
        let t = k as f64 * dt;
        let mut r = [0.0; 11];
        let mut ra = [0.0; 11];
        let mut d = [0.0; 11];
        smooth(y0, t, &mut r);
        smooth(y0, t + dt, &mut ra);
        smooth(y0, t, &mut d);
        for x in &mut d {
            *x += 1e-3 * rng.normal() * x.abs();
        }
        let mut y = r[0] + 2e-8 * rng.normal();
        // corrupt some of it
        let bad = match style {
            Style::Sparse => rng.chance(0.03),
            Style::Bursts => {
                if burst == 0 && rng.chance(0.05) {
                    burst = 1 + rng.below(8);
                }
                burst = burst.saturating_sub(1);
                burst > 0
            }
            Style::Hostile => rng.chance(0.5),
            Style::HugeFinite => rng.chance(0.05),
        };
        let mut ref_len = 11;
        let mut give_derivatives = n_deriv.is_some();
        if bad {
            let v = match style {
                Style::HugeFinite => (if rng.chance(0.5) { 1.0 } else { -1.0 }) * 1e302,
                _ => rng.adversarial(),
            };
            match rng.below(8) {
                0..=2 => y = v,
                3 => r[rng.below(11) as usize] = v,
                4 => ra[rng.below(11) as usize] = v,
                5 => d[rng.below(11) as usize] = v,
                6 => ref_len = rng.below(2) as usize, // no reference, or the position only
                _ => give_derivatives = !give_derivatives,
            }
        }
        let input = StepInput {
            reference: &r[..ref_len],
            y,
            reference_ahead: Some(&ra),
            derivatives: give_derivatives.then(|| &d[..=n_deriv.unwrap_or(0)]),
        };
        check_step(&mut c, limits, &input, &mut last_u)
            .unwrap_or_else(|e| panic!("{}: {e}", ctx(k)));
        if c.last_step_fault().is_some() {
            held += 1;
        }
        integrals(&c, &ctx(k));
        // now and then a reset, sometimes to a point that must be refused
        if rng.chance(0.02) {
            let op = if rng.chance(0.5) {
                OperatingPoint {
                    y: rng.adversarial(),
                    u: if rng.chance(0.5) {
                        rng.adversarial()
                    } else {
                        5.0
                    },
                }
            } else {
                OperatingPoint {
                    y: y0 + 1e-6 * rng.normal(),
                    u: 4.0 + 2.0 * rng.unit(),
                }
            };
            let finite = op.y.is_finite() && op.u.is_finite();
            let before = c.clone();
            match c.reset(op) {
                Ok(()) => {
                    assert!(finite, "{}: reset accepted {op:?}", ctx(k));
                    assert_eq!(c.fault(), None, "{}", ctx(k));
                    last_u = limits.clamp(op.u);
                }
                Err(f) => {
                    // non-finite, or finite but beyond the double range of a state
                    assert!(
                        !finite || op.y.abs() > 1e100,
                        "{}: reset refused {op:?}",
                        ctx(k)
                    );
                    assert_eq!(f, Fault::BadInput);
                    // latched (the first fault since the reset stays the one reported)
                    assert!(c.fault().is_some(), "{}", ctx(k));
                    assert_eq!(c.last_step_fault(), Some(Fault::BadInput), "{}", ctx(k));
                    let (a, b) = (state(&before), state(&c));
                    assert!(a == b, "{}: refused reset changed the state", ctx(k));
                }
            }
        }
    }
    Outcome { held, steps: STEPS }
}

fn integrals_in_range(c: &AnyController, ctx: &str) {
    let l = c.limits();
    let (integral, bounded) = match c {
        AnyController::Pid(p) => (p.state().integral(), true),
        AnyController::NotchPid(p) => (p.pid_state().integral(), true),
        AnyController::PpfI(p) => (p.integral(), false),
        _ => return,
    };
    assert!(integral.is_finite(), "{ctx}: integral {integral}");
    if bounded {
        assert!(
            integral >= l.min() && integral <= l.max(),
            "{ctx}: integral {integral} outside the actuator range [{}, {}]",
            l.min(),
            l.max()
        );
    }
}

fn cases() -> u64 {
    std::env::var("NANOSERVO_CONTRACT_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

#[test]
fn every_controller_keeps_its_contract_on_random_and_adversarial_input() {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let only_seed: Option<u64> = std::env::var("NANOSERVO_CONTRACT_SEED")
        .ok()
        .and_then(|v| v.parse().ok());
    for kind in ControllerKind::ALL {
        for mode in SensingMode::ALL {
            let lp = LoopBuilder::new(kind, &params, &stage)
                .sensing(mode)
                .build()
                .unwrap();
            let n_deriv = lp.controller.derivative_order();
            let (mut held, mut steps) = (0, 0);
            let seeds: Vec<u64> = match only_seed {
                Some(s) => vec![s],
                None => (0..cases())
                    .map(|i| 1_000_003 * (kind as u64 + 1) + 7919 * i + mode as u64)
                    .collect(),
            };
            for seed in seeds {
                let limits = lp.controller.limits();
                let o = run_case(&lp.controller, limits, n_deriv, seed, integrals_in_range);
                held += o.held;
                steps += o.steps;
            }
            // the sequences do reach the faults (else the checks above check nothing)
            assert!(
                only_seed.is_some() || (held > steps / 100 && held < steps),
                "{kind:?} {mode:?}: {held} held steps of {steps}"
            );
        }
    }
}

/// A learned loop (`Learned<C>`: the paper's PID with an iterative-learning feedforward)
/// keeps the same contract: finite and inside the limits, or held with the controller and
/// the learner untouched; the PID inside it keeps its integral in the actuator range.
#[test]
fn a_learned_loop_keeps_the_contract_on_random_and_adversarial_input() {
    let l = learned_pid();
    let limits = l.controller().limits();
    let (mut held, mut steps) = (0, 0);
    for i in 0..cases() {
        let o = run_case(l, limits, None, 77_777 + 7919 * i, |c, ctx| {
            integrals_in_range(c.controller(), ctx)
        });
        held += o.held;
        steps += o.steps;
    }
    assert!(held > steps / 100 && held < steps, "{held} held of {steps}");
}

/// The audit's cases, one by one, on every controller: a huge finite error, a NaN, an
/// infinite reference; each is held with the state untouched, and the controller resumes.
#[test]
fn audit_cases_hold_and_resume() {
    let params = Params::paper();
    let stage = StageConfig::reference();
    for kind in ControllerKind::ALL {
        let mut c = LoopBuilder::new(kind, &params, &stage)
            .build()
            .unwrap()
            .controller;
        let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
        c.reset(op).unwrap();
        let r = [1.4e-5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let good = StepInput::new(&r, 1.4e-5);
        let mut u0 = c.step(&StepInput {
            reference_ahead: Some(&r),
            ..good
        });
        for y in [1e302, -1e302, f64::NAN, f64::INFINITY] {
            let before = state(&c);
            let u = c.step(&StepInput {
                y,
                reference_ahead: Some(&r),
                ..good
            });
            if c.last_step_fault().is_some() {
                assert_eq!(u, u0, "{kind:?} y = {y}");
                assert_eq!(state(&c), before, "{kind:?} y = {y}: state changed");
            } else {
                // a huge finite reading the law survives: saturated, finite
                assert!(
                    u == c.limits().min() || u == c.limits().max(),
                    "{kind:?}: {u}"
                );
                u0 = u;
            }
        }
        // a NaN operating point is refused, a good one accepted again
        assert_eq!(
            c.reset(OperatingPoint {
                y: f64::NAN,
                u: 5.0
            }),
            Err(Fault::BadInput)
        );
        assert!(c.fault().is_some());
        assert_eq!(c.last_step_fault(), Some(Fault::BadInput));
        c.reset(op).unwrap();
        assert_eq!(c.fault(), None);
        let u = c.step(&StepInput {
            reference_ahead: Some(&r),
            ..good
        });
        assert!((u - 5.0).abs() < 0.5, "{kind:?}: {u} after the reset");
    }
}
