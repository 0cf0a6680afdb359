//! The sliding-mode core stepped against eq. (12), (32)-(37) worked out by hand for the LSMC
//! on an order-2 design without zeros (ideal sensing): the TDE from the command `d` samples
//! back, the surface and its required `ē^(n)`, the command through `1/B̄ = 1/b̄_0`, clamping.

mod common;

use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams};
use nanoservo_core::controller::{Controller, OperatingPoint, OutputLimits, StepInput};
use nanoservo_core::filter::fractional::OustaloupParams;
use nanoservo_core::smc::design_model::DesignModel;
use nanoservo_core::smc::manifold::ManifoldParams;
use nanoservo_core::smc::observer::Observer;
use nanoservo_core::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
use nanoservo_core::smc::{
    DisturbanceEstimate, Fotsmc, FotsmcParams, InverseHysteresis, Lsmc, LsmcParams, Sensing,
    SmcCoreParams,
};

const T: f64 = 5e-5;
const WS: f64 = 4500.0;
const A: [f64; 2] = [1.0, 0.016];
const B0: f64 = 2.8e-6;
const UNIT: f64 = 1e-6;
const BETA: f64 = 2e-4;
const KL: f64 = 2.0;
const KS: f64 = 0.05;

/// The order-2 core of these tests under ideal sensing, in µm: `delay` samples, command
/// `limits` (V), with or without the inverse hysteresis.
fn ideal_core(delay: usize, limits: (f64, f64), hyst: bool) -> SmcCoreParams {
    let design = DesignModel::new(2, WS, &A, B0, &[], T).unwrap();
    let l = OutputLimits::new(limits.0, limits.1).unwrap();
    let inverse = hyst.then(|| InverseHysteresis {
        element: bouc_wen(),
        amp_gain: AMP_GAIN,
    });
    SmcCoreParams::new(design, l, Sensing::Ideal, delay, inverse)
        .unwrap()
        .with_position_unit(UNIT)
        .unwrap()
}

fn lsmc(delay: usize, limits: (f64, f64), hyst: bool) -> Lsmc {
    Lsmc::new(LsmcParams::new(ideal_core(delay, limits, hyst), BETA, KL, KS).unwrap())
}

/// The law by hand: scaled derivatives `ȳ^(k) = y^(k)/ω_s^k`, errors `ē_k = (ȳ^(k) - r̄^(k))/unit`,
/// `s = ē_0 + β ω_s ē_1`, `ds/dτ = k + β ω_s ē^(2)` with `k = ē_1`, the required
/// `ē^(2) = unit (rate/ω_s - k)/(β ω_s)` for `rate = -(k_l s + k_s sign s)`, and
/// `V̄ = r̄^(2) + ē^(2) + Σ ā_k ȳ^(k) + Δ̂` with `Δ̂ = V̄(k-1-max(d,1)) - ȳ^(2)(k-1) - Σ ā ȳ(k-1)`,
/// the wanted input `v = V̄/b̄_0`. With an inverse hysteresis the command's effect is what
/// a forward Bouc-Wen element (tested against RK4 in tests/oracles.rs) makes of it:
/// `v_applied = w(g u)/(d g)`; without, `v_applied = u`.
struct ByHand {
    v_bar: Vec<f64>, // applied V̄ history, newest last
    yn_prev: f64,
    sum_a_prev: f64,
    idx: usize,
    limits: (f64, f64),
    element: Option<(BoucWen, f64)>, // (element, amplifier gain)
}

impl ByHand {
    fn at_rest(op: OperatingPoint, delay: usize, limits: (f64, f64), hyst: bool) -> Self {
        let mut element = hyst.then(|| (BoucWen::new(bouc_wen(), 0.0), AMP_GAIN));
        let v0 = match &mut element {
            Some((el, g)) => el.step(*g * op.u) / (el.params().d() * *g),
            None => op.u,
        };
        Self {
            v_bar: vec![B0 * v0; 8],
            yn_prev: 0.0,
            sum_a_prev: A[0] * op.y,
            idx: delay.max(1),
            limits,
            element,
        }
    }
    /// `(v wanted, v applied, s)` for the controller's command `u`.
    fn step(&mut self, r: [f64; 3], d: [f64; 3], u: f64) -> (f64, f64, f64) {
        let y = [d[0], d[1] / WS, d[2] / (WS * WS)];
        let rb = [r[0], r[1] / WS, r[2] / (WS * WS)];
        let e = [(y[0] - rb[0]) / UNIT, (y[1] - rb[1]) / UNIT];
        let sum_a = A[0] * y[0] + A[1] * y[1];
        let n = self.v_bar.len();
        let delta = self.v_bar[n - 1 - self.idx] - self.yn_prev - self.sum_a_prev;
        let c1 = BETA * WS;
        let s = e[0] + c1 * e[1];
        let sign = if s > 0.0 {
            1.0
        } else if s < 0.0 {
            -1.0
        } else {
            0.0
        };
        let rate = -(KL * s + KS * sign);
        let en = UNIT * (rate / WS - e[1]) / c1;
        let v = (rb[2] + en + sum_a + delta) / B0;
        let applied = match &mut self.element {
            Some((el, g)) => el.step(*g * u) / (el.params().d() * *g),
            None => v.clamp(self.limits.0, self.limits.1),
        };
        self.v_bar.push(B0 * applied);
        self.yn_prev = y[2];
        self.sum_a_prev = sum_a;
        (v, applied, s)
    }
}

const AMP_GAIN: f64 = 10.0;

/// Low & Guo's piezo set (µm/V), an element with visible hysteresis at tens of volts.
fn bouc_wen() -> BoucWenParams {
    BoucWenParams::new(1.0773, 0.40648, 0.00833, 0.00833).unwrap()
}

/// The paper's fractional fast fixed-time reaching law (eq. 23, `φ1 = 820`, `φ2 = 40`) at
/// 20 kHz: its parameters, its two Oustaloup operators (1-2000 Hz, 4 sections) and the law.
fn fractional_law() -> (ReachingParams, [OustaloupParams; 2], ReachingLaw) {
    let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7]).unwrap();
    let d1 = OustaloupParams::new(-p.mu1(), 1.0, 2000.0, 4, T).unwrap();
    let d2 = OustaloupParams::new(-p.mu2(), 1.0, 2000.0, 4, T).unwrap();
    let law = ReachingLaw::new(ReachingKind::FractionalFastFixedTime, p, d1, d2).unwrap();
    (p, [d1, d2], law)
}

#[test]
fn lsmc_steps_as_the_law_worked_out_by_hand() {
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    for hyst in [false, true] {
        for delay in [0, 1, 2] {
            for limits in [(-1e3, 1e3), (4.99, 5.01)] {
                let mut c = lsmc(delay, limits, hyst);
                c.reset(op).unwrap();
                let mut hand = ByHand::at_rest(op, delay, limits, hyst);
                let mut clamped = false;
                let case = format!("hysteresis {hyst} delay {delay} {limits:?}");
                for k in 0..12 {
                    let kf = k as f64;
                    let r = [op.y + 4e-9 * kf, 4e-4 + 1e-5 * kf, -0.2 * kf];
                    let d = [
                        op.y + 3e-9 * (0.7 * kf).sin(),
                        3e-4 * (0.3 * kf).cos(),
                        0.5 - 0.1 * kf,
                    ];
                    let u = c.step(&StepInput {
                        reference: &r,
                        y: d[0],
                        reference_ahead: None,
                        derivatives: Some(&d),
                    });
                    let (v, applied, s) = hand.step(r, d, u);
                    let at_limit = u == limits.0 || u == limits.1;
                    clamped |= at_limit;
                    if at_limit {
                        // the command stopped short of what the law wanted
                        assert!((v - applied) * (u - op.u) > 0.0, "{case} k {k}");
                    } else {
                        // the element (or the plain command) gives what the law wanted
                        let tol = if hyst { 1e-10 } else { 1e-13 } * v.abs().max(1.0);
                        assert!((applied - v).abs() <= tol, "{case} k {k}: {applied} vs {v}");
                    }
                    if !hyst {
                        let tol = 1e-13 * u.abs();
                        assert!((u - applied).abs() <= tol, "{case} k {k}: {u} vs {applied}");
                    }
                    let tol = 1e-12 * s.abs().max(1e-3);
                    assert!((c.surface() - s).abs() <= tol, "{case} k {k}");
                }
                assert_eq!(clamped, limits.1 < 100.0, "{case}");
            }
        }
    }
}

/// At rest at an operating point with a still reference, the command holds exactly, the
/// TDE carrying the static disturbance `b̄_0 u - ā_0 y` (6 V where the model needs 5).
#[test]
fn lsmc_holds_its_operating_point() {
    let op = OperatingPoint { y: 1.4e-5, u: 6.0 };
    for delay in [0, 1, 3] {
        let mut c = lsmc(delay, (0.0, 10.0), false);
        c.reset(op).unwrap();
        // the estimate at rest, before any step
        let at_rest = B0 * op.u - A[0] * op.y;
        assert!((c.disturbance_estimate() - at_rest).abs() < 1e-12 * at_rest);
        let r = [op.y, 0.0, 0.0];
        for k in 0..20 {
            let u = c.step(&StepInput {
                reference: &r,
                y: op.y,
                reference_ahead: Some(&r),
                derivatives: Some(&r),
            });
            assert!((u - op.u).abs() < 1e-12, "delay {delay} k {k}: {u}");
            // held by the law at s = 0, not by a fault's hold of the last command
            assert_eq!(c.last_step_fault(), None, "delay {delay} k {k}");
        }
        assert!(format!("{c:?}").contains("Work { .. }"));
        assert_eq!(c.observer_disturbance(), None); // ideal sensing has no observer
        let want = B0 * op.u - A[0] * op.y;
        assert!(
            (c.disturbance_estimate() - want).abs() < 1e-12 * want,
            "delay {delay}"
        );
    }
}

/// The proposed controller on the same core: at rest it holds the operating point, and its
/// TDE carries the same static disturbance `b̄_0 u - ā_0 y` as the LSMC's (the estimate is
/// the core's, from the command and output history alone).
#[test]
fn fotsmc_holds_its_operating_point_with_the_core_s_estimate() {
    let op = OperatingPoint { y: 1.4e-5, u: 6.0 };
    let core = ideal_core(1, (0.0, 10.0), false);
    let law = fractional_law().2;
    let manifold = ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13]).unwrap();
    let mut c = Fotsmc::new(FotsmcParams::new(core, manifold, law).unwrap());
    c.reset(op).unwrap();
    let r = [op.y, 0.0, 0.0];
    for k in 0..20 {
        let u = c.step(&StepInput {
            reference: &r,
            y: op.y,
            reference_ahead: Some(&r),
            derivatives: Some(&r),
        });
        assert!((u - op.u).abs() < 1e-12, "k {k}: {u}");
    }
    let want = B0 * op.u - A[0] * op.y;
    assert!(
        (c.disturbance_estimate() - want).abs() < 1e-12 * want,
        "{} vs {want}",
        c.disturbance_estimate()
    );
}

/// The highest design order (10, with y^(0..=10)) resets and holds its operating point.
#[test]
fn an_order_ten_lsmc_holds_its_operating_point() {
    // (s + 1)^10 in scaled time: ā_k = binom(10, k)
    let a: Vec<f64> = (0..10)
        .map(|k| (0..k).fold(1.0, |b, i| b * (10 - i) as f64 / (i + 1) as f64))
        .collect();
    let design = DesignModel::new(10, WS, &a, B0, &[], T).unwrap();
    let l = OutputLimits::new(0.0, 10.0).unwrap();
    let core = SmcCoreParams::new(design, l, Sensing::Ideal, 1, None)
        .unwrap()
        .with_position_unit(UNIT)
        .unwrap();
    let mut c = Lsmc::new(LsmcParams::new(core, BETA, KL, KS).unwrap());
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    c.reset(op).unwrap();
    let mut r = [0.0; 11];
    r[0] = op.y;
    for k in 0..5 {
        let u = c.step(&StepInput {
            reference: &r,
            y: op.y,
            reference_ahead: Some(&r),
            derivatives: Some(&r),
        });
        assert!((u - op.u).abs() < 1e-12, "k {k}: {u}");
    }
}

/// An operating point whose rest state overflows (`ā_0 y` with `ā_0 = 4`, `y = 1e308`) is
/// refused, the controller left as it was with the fault latched.
#[test]
fn an_operating_point_whose_rest_overflows_is_refused() {
    let design = DesignModel::new(2, WS, &[4.0, 0.016], B0, &[], T).unwrap();
    let l = OutputLimits::new(0.0, 10.0).unwrap();
    let core = SmcCoreParams::new(design, l, Sensing::Ideal, 1, None)
        .unwrap()
        .with_position_unit(UNIT)
        .unwrap();
    let mut c = Lsmc::new(LsmcParams::new(core, BETA, KL, KS).unwrap());
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    c.reset(op).unwrap();
    let before = c.disturbance_estimate();
    let huge = OperatingPoint { y: 1e308, u: 5.0 };
    assert_eq!(c.reset(huge), Err(nanoservo_core::Fault::BadInput));
    assert_eq!(c.fault(), Some(nanoservo_core::Fault::BadInput));
    assert_eq!(c.disturbance_estimate(), before);
}

/// A reading whose TDE terms are finite but would overflow the next estimate is refused at
/// the step that reads it, the state as it was: with `ω_s = 1` and `b̄_0 = 2` (so that `V̄`
/// and the command stay finite), `y'' = -1.7e308` then `+1.7e308` makes `Δ̂ = +1.7e308` (from
/// the first) and `Δ̂ + ȳ'' + Σ ā ȳ` overflow at the second, where the command is still finite
/// (clamped at 10 V): eq. (12) at the next step would be `inf - inf`.
#[test]
fn a_reading_that_would_overflow_the_next_estimate_is_refused() {
    let design = DesignModel::new(2, 1.0, &A, 2.0, &[], T).unwrap();
    let l = OutputLimits::new(0.0, 10.0).unwrap();
    let core = SmcCoreParams::new(design, l, Sensing::Ideal, 1, None).unwrap();
    let mut c = Lsmc::new(LsmcParams::new(core, BETA, KL, KS).unwrap());
    c.reset(OperatingPoint { y: 0.0, u: 5.0 }).unwrap();
    let r = [0.0; 3];
    let step = |c: &mut Lsmc, ydd: f64| {
        let d = [0.0, 0.0, ydd];
        c.step(&StepInput {
            reference: &r,
            y: 0.0,
            reference_ahead: None,
            derivatives: Some(&d),
        })
    };
    let u1 = step(&mut c, -1.7e308);
    assert_eq!(c.last_step_fault(), None);
    assert!(u1.is_finite());
    let estimate = c.disturbance_estimate();
    let u2 = step(&mut c, 1.7e308);
    assert_eq!(
        c.last_step_fault(),
        Some(nanoservo_core::Fault::NonFiniteLaw)
    );
    assert_eq!(u2, u1, "the last command held");
    assert_eq!(c.disturbance_estimate(), estimate, "the state as it was");
}

/// Under measured sensing, `Δ̂` from the observer when chosen (the ablation), from the TDE by
/// default: at rest with the reading held, the observer's correction is zero, so the step's
/// `Δ̂` is the settled observer's `Σ d_i z_i` (an observer settled here by hand at `V̄ = b̄_0 u`),
/// where the TDE's is `b̄_0 u - ā_0 y` and the estimate off gives 0; both controllers report
/// the observer's estimate.
#[test]
fn the_observer_s_disturbance_replaces_the_tde_when_chosen() {
    let obs_p = common::observer();
    // 6 V where the model needs 5: the TDE's estimate is not 0
    let op = OperatingPoint { y: 1.4e-5, u: 6.0 };
    let mut settled = Observer::new();
    assert!(settled.settle(&obs_p, B0 * op.u, op.y));
    let by_hand = settled.disturbance(&obs_p);
    let tde = B0 * op.u - A[0] * op.y;
    assert!(tde.abs() > 1e-6, "{tde}");
    assert!((by_hand - tde).abs() > 1e-6, "{by_hand} against {tde}");
    let core = |source| {
        let design = DesignModel::new(2, WS, &A, B0, &[], T).unwrap();
        let sensing = Sensing::Measured {
            observer: common::observer(),
            predict_steps: 1,
        };
        let l = OutputLimits::new(0.0, 10.0).unwrap();
        SmcCoreParams::new(design, l, sensing, 1, None)
            .unwrap()
            .with_position_unit(UNIT)
            .unwrap()
            .with_disturbance_estimate(source)
            .unwrap()
    };
    let r = [op.y, 0.0, 0.0];
    let input = StepInput {
        reference: &r,
        y: op.y,
        reference_ahead: Some(&r),
        derivatives: None,
    };
    for (source, want) in [
        (DisturbanceEstimate::Observer, by_hand),
        (DisturbanceEstimate::Tde, tde),
        (DisturbanceEstimate::Off, 0.0),
    ] {
        let mut c = Lsmc::new(LsmcParams::new(core(source), BETA, KL, KS).unwrap());
        c.reset(op).unwrap();
        assert_eq!(c.observer_disturbance(), Some(by_hand), "{source:?}");
        c.step(&input);
        assert_eq!(c.last_step_fault(), None);
        let got = c.disturbance_estimate();
        assert!(
            (got - want).abs() <= 1e-12 * by_hand.abs(),
            "{source:?}: {got} against {want}"
        );
    }
    let design = common::controller("fotsmc");
    let nanoservo_core::AnyController::Fotsmc(ideal) = design else {
        unreachable!()
    };
    let (m, law) = (*ideal.manifold(), *ideal.reaching());
    let fp = FotsmcParams::new(core(DisturbanceEstimate::Observer), m, law).unwrap();
    let mut f = Fotsmc::new(fp);
    f.reset(op).unwrap();
    assert_eq!(f.observer_disturbance(), Some(by_hand));
    assert_eq!(ideal.observer_disturbance(), None);
}

/// eq. (23): the fractional fast fixed-time rate is `-(φ1 D^μ1 sig(s)^λ̌ + φ2 D^μ2 sig(s)^(λ3/λ4))`,
/// against two Oustaloup operators stepped here on the same surfaces (both terms matter:
/// `φ2 = 40` beside `φ1 = 820`).
#[test]
fn the_fractional_reaching_rate_is_eq_23() {
    use nanoservo_core::filter::fractional::Oustaloup;
    use nanoservo_core::smc::reaching::sig;
    let (p, [d1, d2], mut law) = fractional_law();
    let (mut o1, mut o2) = (Oustaloup::new(d1), Oustaloup::new(d2));
    for k in 0..40 {
        let s = 3.0 * (0.3 * k as f64).sin() - 0.2;
        let a = o1.step(sig(s, p.lambda_check(s)));
        let b = o2.step(sig(s, p.lambda34()));
        let want = -(p.phi1() * a + p.phi2() * b);
        let got = law.rate(s);
        assert!(
            (got - want).abs() <= 1e-13 * want.abs().max(1.0),
            "k {k}: {got} against {want}"
        );
        assert!(
            (p.phi2() * b).abs() > 1e-3 * want.abs(),
            "k {k}: the φ2 term is visible"
        );
    }
}

/// The proposed controller steps its reaching law on its last surface `s_{n-1}`: after each
/// step its law's fractional memory is that of a law stepped here on the surfaces it reports.
#[test]
fn fotsmc_steps_its_reaching_law_on_the_last_surface() {
    let core = ideal_core(1, (-1e3, 1e3), false);
    let law = fractional_law().2;
    let manifold = ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13]).unwrap();
    let mut c = Fotsmc::new(FotsmcParams::new(core, manifold, law).unwrap());
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    c.reset(op).unwrap();
    let mut by_hand = law;
    for k in 0..12 {
        let kf = k as f64;
        let r = [op.y + 4e-9 * kf, 4e-4, 0.0];
        let d = [op.y + 3e-9 * (0.7 * kf).sin(), 3e-4 * (0.3 * kf).cos(), 0.5];
        c.step(&StepInput {
            reference: &r,
            y: d[0],
            reference_ahead: None,
            derivatives: Some(&d),
        });
        assert_eq!(c.last_step_fault(), None);
        let s = c.surfaces()[1];
        assert!(s.abs() > 1e-3, "k {k}: a surface away from zero ({s})");
        by_hand.rate(s);
        assert_eq!(
            format!("{:?}", c.reaching()),
            format!("{by_hand:?}"),
            "k {k}"
        );
    }
}

/// A non-finite reference one sample ahead is bad input even where the law would not use it
/// (ideal sensing predicts nothing): refused with the state as it was.
#[test]
fn a_non_finite_reference_ahead_is_refused() {
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    let mut c = lsmc(1, (0.0, 10.0), false);
    c.reset(op).unwrap();
    let r = [op.y, 0.0, 0.0];
    let ahead = [f64::NAN, 0.0, 0.0];
    let before = c.disturbance_estimate();
    let u = c.step(&StepInput {
        reference: &r,
        y: op.y,
        reference_ahead: Some(&ahead),
        derivatives: Some(&r),
    });
    assert_eq!(c.last_step_fault(), Some(nanoservo_core::Fault::BadInput));
    assert_eq!(u, op.u, "the last command held");
    assert_eq!(c.disturbance_estimate(), before);
    // so is a non-finite entry anywhere in the reference's derivatives up to the order (each
    // from a fresh reset: a latched controller reports its fault whatever it reads)
    for (i, ahead_too) in [(0, false), (1, false), (2, false), (1, true), (2, true)] {
        c.reset(op).unwrap();
        assert_eq!(c.fault(), None);
        let mut bad = r;
        bad[i] = f64::NAN;
        let (now, next) = if ahead_too { (&r, &bad) } else { (&bad, &r) };
        c.step(&StepInput {
            reference: now,
            y: op.y,
            reference_ahead: Some(next),
            derivatives: Some(&r),
        });
        assert_eq!(
            c.last_step_fault(),
            Some(nanoservo_core::Fault::BadInput),
            "r^({i}), ahead: {ahead_too}"
        );
    }
}

/// A surface gain `(β ω_s)^(n-1)` that underflows (a subnormal `β`) is refused when the
/// controller is built, by name: every step divides by it.
#[test]
fn a_surface_gain_that_underflows_is_refused() {
    let design = DesignModel::new(2, WS, &A, B0, &[], T).unwrap();
    let l = OutputLimits::new(0.0, 10.0).unwrap();
    let core = SmcCoreParams::new(design, l, Sensing::Ideal, 1, None).unwrap();
    let law = fractional_law().2;
    let refused = |beta: f64| {
        let manifold = ManifoldParams::new(2, 0.005, beta, &[25], &[13]).unwrap();
        let f = FotsmcParams::new(core, manifold, law).map(|_| ());
        let l = LsmcParams::new(core, beta, KL, KS).map(|_| ());
        for r in [f, l] {
            match r {
                Err(nanoservo_core::ParamError::Constraint { name, .. }) => {
                    assert_eq!(name, "beta")
                }
                other => return other.is_err(),
            }
        }
        true
    };
    assert!(refused(1e-320), "a subnormal gain");
    assert!(!refused(1.25e-4), "the paper's");
}

/// Under ideal sensing the control instant is now: the reference one sample ahead, given or
/// not, changes nothing (only a predicting observer uses it).
#[test]
fn ideal_sensing_ignores_the_reference_ahead() {
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    let (mut with, mut without) = (lsmc(1, (0.0, 10.0), false), lsmc(1, (0.0, 10.0), false));
    with.reset(op).unwrap();
    without.reset(op).unwrap();
    for k in 0..10 {
        let kf = k as f64;
        let r = [op.y + 4e-9 * kf, 4e-4, 0.0];
        let ahead = [op.y + 4e-9 * (kf + 1.0) + 1e-9, 5e-4, 1.0];
        let d = [op.y + 3e-9 * (0.7 * kf).sin(), 3e-4, 0.5];
        let a = with.step(&StepInput {
            reference: &r,
            y: d[0],
            reference_ahead: Some(&ahead),
            derivatives: Some(&d),
        });
        let b = without.step(&StepInput {
            reference: &r,
            y: d[0],
            reference_ahead: None,
            derivatives: Some(&d),
        });
        assert_eq!(a.to_bits(), b.to_bits(), "k {k}");
        assert_eq!(with.last_step_fault(), None);
    }
}

/// Under measured sensing with a one-step prediction, the control instant is one sample
/// ahead: the reference given for it is the one tracked (two references ahead, two commands).
#[test]
fn a_predicting_observer_tracks_the_reference_ahead() {
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    let run = |ahead_offset: f64| {
        let mut c = common::controller("lsmc-measured");
        c.reset(op).unwrap();
        let r = [op.y, 0.0, 0.0];
        let ahead = [op.y + ahead_offset, 0.0, 0.0];
        let u = c.step(&StepInput {
            reference: &r,
            y: op.y,
            reference_ahead: Some(&ahead),
            derivatives: None,
        });
        assert_eq!(c.last_step_fault(), None);
        u
    };
    assert_ne!(run(0.0), run(2e-9));
}
