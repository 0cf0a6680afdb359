//! The six controllers of the core in one loop (20 kHz, 2e5 V/m, 0..10 V), for the tests of
//! the code that holds any of them ([`AnyController`], the deployment and its export image).
#![allow(dead_code)] // each test file uses its part

use nanoservo_core::AnyController;
use nanoservo_core::bouc_wen::BoucWenParams;
use nanoservo_core::controller::{OperatingPoint, OutputLimits};
use nanoservo_core::deploy::LoopSpec;
use nanoservo_core::filter::fractional::OustaloupParams;
use nanoservo_core::linear::{Irc, IrcParams, Notch, NotchPid, NotchPidParams, Pid, PidParams};
use nanoservo_core::linear::{PpfI, PpfIParams};
use nanoservo_core::reference::{AnyReference, Triangle};
use nanoservo_core::smc::design_model::DesignModel;
use nanoservo_core::smc::manifold::ManifoldParams;
use nanoservo_core::smc::observer::{Matrix, ObserverParams};
use nanoservo_core::smc::reaching::{ReachingKind, ReachingLaw, ReachingParams};
use nanoservo_core::smc::{
    Fotsmc, FotsmcParams, InverseHysteresis, Lsmc, LsmcParams, Sensing, SmcCoreParams,
};

pub const T: f64 = 5e-5;
pub const SENSOR_V_PER_M: f64 = 2e5;
/// The operating point every loop starts from: mid-range.
pub const OP: OperatingPoint = OperatingPoint { y: 1.4e-5, u: 5.0 };

pub fn limits() -> OutputLimits {
    OutputLimits::new(0.0, 10.0).unwrap()
}

pub fn pid_params() -> PidParams {
    PidParams::new(1.5, 6500.0, 5e-4, 5000.0, T, SENSOR_V_PER_M, limits()).unwrap()
}

/// Order 2 in scaled time (`ω_s = 4500 rad/s`), static gain 1.4e-5/5 m/V; ideal sensing.
fn smc_core() -> SmcCoreParams {
    let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], T).unwrap();
    SmcCoreParams::new(design, limits(), Sensing::Ideal, 1, None)
        .unwrap()
        .with_position_unit(1e-6)
        .unwrap()
}

/// A 9-state observer for the order-2 design (arbitrary stable matrices: the tests that use it
/// compare the controller with itself through an image, not with a plant). Nine states so that
/// its `deriv` matrix (3 x 9 = 27 entries) is larger than any shorter buffer for it would be.
pub fn observer() -> ObserverParams {
    observer_of(2, 9)
}

/// A `dim`-state observer for an order-`n` design (`dim > n`), built as [`observer`] is:
/// the derivative rows pick `y, y', ...` and the last state is the disturbance.
pub fn observer_of(n: usize, dim: usize) -> ObserverParams {
    let d = dim;
    let mut phi = vec![0.0; d * d];
    for i in 0..d {
        phi[i * d + i] = 0.5 + 0.36 * i as f64 / d as f64; // 0.5 + 0.04 i for 9 states
        if i + 1 < d {
            phi[i * d + i + 1] = 0.1;
            phi[(i + 1) * d + i] = -0.05;
        }
    }
    let mut deriv = vec![0.0; (n + 1) * d];
    for k in 0..n {
        deriv[k * d + k] = 1.0; // y^(k)
    }
    // y^(n) = -y - 0.016 y' + disturbance
    deriv[n * d] = -1.0;
    deriv[n * d + 1] = -0.016;
    deriv[n * d + d - 1] = 1.0;
    let unit = |i: usize| {
        let mut v = vec![0.0; d];
        v[i] = 1.0;
        v
    };
    let gain: Vec<f64> = (0..d).map(|i| 0.5 / (1.0 + i as f64)).collect();
    let gamma: Vec<f64> = (0..d).map(|i| 0.02 * i as f64).collect();
    let mut rest_d = unit(0);
    rest_d[d - 1] = 1.0;
    let rest_u: Vec<f64> = unit(0).iter().map(|v| 2.8e-6 * v).collect();
    ObserverParams::new(
        n,
        Matrix {
            rows: d,
            cols: d,
            data: &phi,
        },
        &gamma,
        &unit(0),
        &gain,
        Matrix {
            rows: n + 1,
            cols: d,
            data: &deriv,
        },
        &rest_u,
        &rest_d,
        &unit(d - 1),
    )
    .unwrap()
}

/// `(name, controller)` for each of the six (the LSMC also under measured sensing, with the
/// observer's disturbance estimate, and with a delay of 2 and an inverse hysteresis), at rest
/// (not reset).
pub fn controllers() -> Vec<(&'static str, AnyController)> {
    let l = limits();
    let ppfi = PpfIParams::new(
        [0.0, 0.0, 6.320e7],
        [1.0, 11740.0, 4.855e7],
        1494.0,
        T,
        SENSOR_V_PER_M,
        l,
    )
    .unwrap();
    let lsmc = LsmcParams::new(smc_core(), 2e-4, 2.0, 0.05).unwrap();
    // a delay of 2 samples (the TDE pairs with the command two back, not the one every other
    // loop here has) and an inverse hysteresis: Low & Guo's element (µm/V) behind a gain of 10
    let delayed = {
        let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], T).unwrap();
        let inverse = InverseHysteresis {
            element: BoucWenParams::new(1.0773, 0.40648, 0.00833, 0.00833).unwrap(),
            amp_gain: 10.0,
        };
        let core = SmcCoreParams::new(design, limits(), Sensing::Ideal, 2, Some(inverse))
            .unwrap()
            .with_position_unit(1e-6)
            .unwrap();
        LsmcParams::new(core, 2e-4, 2.0, 0.05).unwrap()
    };
    let measured = {
        let design = DesignModel::new(2, 4500.0, &[1.0, 0.016], 2.8e-6, &[], T).unwrap();
        let sensing = Sensing::Measured {
            observer: observer(),
            predict_steps: 1,
        };
        let core = SmcCoreParams::new(design, limits(), sensing, 1, None)
            .unwrap()
            .with_position_unit(1e-6)
            .unwrap();
        LsmcParams::new(core, 2e-4, 2.0, 0.05).unwrap()
    };
    // the same with the observer's disturbance estimate in place of the TDE (the ablation)
    let observer_estimate = {
        let core = *measured.core();
        let core = core
            .with_disturbance_estimate(nanoservo_core::smc::DisturbanceEstimate::Observer)
            .unwrap();
        LsmcParams::new(core, 2e-4, 2.0, 0.05).unwrap()
    };
    let reaching = {
        let p = ReachingParams::new(820.0, 40.0, 0.0, [6, 115], [4, 115], [5, 3, 3, 7]).unwrap();
        let d1 = OustaloupParams::new(-p.mu1(), 1.0, 2000.0, 4, T).unwrap();
        let d2 = OustaloupParams::new(-p.mu2(), 1.0, 2000.0, 4, T).unwrap();
        ReachingLaw::new(ReachingKind::FractionalFastFixedTime, p, d1, d2).unwrap()
    };
    let manifold = ManifoldParams::new(2, 0.005, 1.25e-4, &[25], &[13]).unwrap();
    let fotsmc = FotsmcParams::new(smc_core(), manifold, reaching).unwrap();
    let notch = Notch {
        freq_hz: 716.0,
        zeta_zero: 0.01,
        zeta_pole: 0.4,
    };
    let notch_pid = NotchPidParams::new(pid_params(), &[notch], T).unwrap();
    let irc = IrcParams::new(3000.0, -1.5, 1.0, 1000.0, T, SENSOR_V_PER_M, l).unwrap();
    vec![
        ("pid", AnyController::Pid(Pid::new(pid_params()))),
        ("ppfi", AnyController::PpfI(PpfI::new(ppfi))),
        ("lsmc", AnyController::Lsmc(Lsmc::new(lsmc))),
        ("lsmc-measured", AnyController::Lsmc(Lsmc::new(measured))),
        (
            "lsmc-delayed-hysteresis",
            AnyController::Lsmc(Lsmc::new(delayed)),
        ),
        (
            "lsmc-observer-estimate-measured",
            AnyController::Lsmc(Lsmc::new(observer_estimate)),
        ),
        ("fotsmc", AnyController::Fotsmc(Fotsmc::new(fotsmc))),
        (
            "notch-pid",
            AnyController::NotchPid(NotchPid::new(notch_pid)),
        ),
        ("irc", AnyController::Irc(Irc::new(irc))),
    ]
}

/// The controller called `name` in [`controllers`].
pub fn controller(name: &str) -> AnyController {
    let found = controllers().into_iter().find(|(n, _)| *n == name);
    found.expect("a controller of tests/common").1
}

/// The paper's 50 Hz triangle of +-2 µm around the operating point, the command one sample
/// late.
pub fn loop_spec() -> LoopSpec {
    LoopSpec {
        sample_period_s: T,
        sensor_v_per_m: SENSOR_V_PER_M,
        limits: limits(),
        operating_point: OP,
        reference: AnyReference::Triangle(Triangle::new(OP.y, 2e-6, 50.0).unwrap()),
        ahead_samples: 1,
    }
}

/// The triangle of [`loop_spec`] at sample `k`, written out: `offset + 4 A f t` on the first
/// rise, and its slope.
pub fn triangle_at(k: usize) -> [f64; 2] {
    let t = k as f64 * T;
    assert!(t < 0.25 / 50.0, "first rise only");
    [OP.y + 4.0 * 2e-6 * 50.0 * t, 4.0 * 2e-6 * 50.0]
}

/// A position near the operating point that moves (m), for driving a loop open.
pub fn wobble(k: usize) -> f64 {
    OP.y + 3e-7 * (0.37 * k as f64).sin() + 2e-8 * k as f64
}
