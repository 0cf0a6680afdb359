//! The sliding-mode core stepped against eq. (12), (32)-(37) worked out by hand for the LSMC
//! on an order-2 design without zeros (ideal sensing): the TDE from the command `d` samples
//! back, the surface and its required `ē^(n)`, the command through `1/B̄ = 1/b̄_0`, clamping.

use nanoservo_core::controller::{Controller, OperatingPoint, OutputLimits, StepInput};
use nanoservo_core::smc::design_model::DesignModel;
use nanoservo_core::smc::{Lsmc, LsmcParams, Sensing, SmcCoreParams};

const T: f64 = 5e-5;
const WS: f64 = 4500.0;
const A: [f64; 2] = [1.0, 0.016];
const B0: f64 = 2.8e-6;
const UNIT: f64 = 1e-6;
const BETA: f64 = 2e-4;
const KL: f64 = 2.0;
const KS: f64 = 0.05;

fn lsmc(delay: usize, limits: (f64, f64)) -> Lsmc {
    let design = DesignModel::new(2, WS, &A, B0, &[], T).unwrap();
    let l = OutputLimits::new(limits.0, limits.1).unwrap();
    let core = SmcCoreParams::new(design, l, Sensing::Ideal, delay, None)
        .unwrap()
        .with_position_unit(UNIT)
        .unwrap();
    Lsmc::new(LsmcParams::new(core, BETA, KL, KS).unwrap())
}

/// The law by hand: scaled derivatives `ȳ^(k) = y^(k)/ω_s^k`, errors `ē_k = (ȳ^(k) - r̄^(k))/unit`,
/// `s = ē_0 + β ω_s ē_1`, `ds/dτ = k + β ω_s ē^(2)` with `k = ē_1`, the required
/// `ē^(2) = unit (rate/ω_s - k)/(β ω_s)` for `rate = -(k_l s + k_s sign s)`, and
/// `V̄ = r̄^(2) + ē^(2) + Σ ā_k ȳ^(k) + Δ̂` with `Δ̂ = V̄(k-1-max(d,1)) - ȳ^(2)(k-1) - Σ ā ȳ(k-1)`.
struct ByHand {
    v_bar: Vec<f64>, // applied V̄ history, newest last
    yn_prev: f64,
    sum_a_prev: f64,
    idx: usize,
    limits: (f64, f64),
}

impl ByHand {
    fn at_rest(op: OperatingPoint, delay: usize, limits: (f64, f64)) -> Self {
        let v0 = B0 * op.u;
        Self {
            v_bar: vec![v0; 8],
            yn_prev: 0.0,
            sum_a_prev: A[0] * op.y,
            idx: delay.max(1),
            limits,
        }
    }
    /// `(u, s)`.
    fn step(&mut self, r: [f64; 3], d: [f64; 3]) -> (f64, f64) {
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
        let v_bar = rb[2] + en + sum_a + delta;
        let u = (v_bar / B0).clamp(self.limits.0, self.limits.1);
        self.v_bar.push(B0 * u); // what the plant got
        self.yn_prev = y[2];
        self.sum_a_prev = sum_a;
        (u, s)
    }
}

#[test]
fn lsmc_steps_as_the_law_worked_out_by_hand() {
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    for delay in [0, 1, 2] {
        for limits in [(-1e3, 1e3), (4.99, 5.01)] {
            let mut c = lsmc(delay, limits);
            c.reset(op).unwrap();
            let mut hand = ByHand::at_rest(op, delay, limits);
            let mut clamped = false;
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
                let (want, s) = hand.step(r, d);
                let tol = 1e-13 * want.abs().max(1.0);
                assert!(
                    (u - want).abs() <= tol,
                    "d {delay} {limits:?} k {k}: {u} vs {want}"
                );
                assert!(
                    (c.surface() - s).abs() <= 1e-12 * s.abs().max(1e-3),
                    "k {k}"
                );
                clamped |= want == limits.0 || want == limits.1;
            }
            assert_eq!(clamped, limits.1 < 100.0, "d {delay} {limits:?}");
        }
    }
}

/// At rest at an operating point with a still reference, the command holds exactly, the
/// TDE carrying the static disturbance `b̄_0 u - ā_0 y` (6 V where the model needs 5).
#[test]
fn lsmc_holds_its_operating_point() {
    let op = OperatingPoint { y: 1.4e-5, u: 6.0 };
    for delay in [0, 1, 3] {
        let mut c = lsmc(delay, (0.0, 10.0));
        c.reset(op).unwrap();
        let r = [op.y, 0.0, 0.0];
        for k in 0..20 {
            let u = c.step(&StepInput {
                reference: &r,
                y: op.y,
                reference_ahead: Some(&r),
                derivatives: Some(&r),
            });
            assert!((u - op.u).abs() < 1e-12, "delay {delay} k {k}: {u}");
        }
        assert!(format!("{c:?}").contains("Work { .. }"));
        let want = B0 * op.u - A[0] * op.y;
        assert!(
            (c.disturbance_estimate() - want).abs() < 1e-12 * want,
            "delay {delay}"
        );
    }
}
