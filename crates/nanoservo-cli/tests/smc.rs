//! The sliding-mode controllers on the reference stage: acceptance figures, robustness,
//! sensing, allocation-free steps, analysis.

use crate::alloc_counter::allocations;
use nanoservo::analysis;
use nanoservo::control::smc::{self, DesignSpec, ObserverTuning};
use nanoservo::control::{
    AnyController, ClosedLoop, ControllerKind, DesignSource, LoopBuilder, Params, SensingMode,
    Setup,
};
use nanoservo::lti::{C64, Zpk};
use nanoservo::sim::RunSpec;
use nanoservo::stage::{StageConfig, VirtualStage};
use nanoservo_core::smc::observer::Observer;
use nanoservo_core::{Controller, StepInput};
use nanoservo_paper::protocol::FREQUENCIES_HZ;
use nanoservo_paper::table1::{self, Cell};

/// MAX (%) of the paper's 50 Hz triangle on a loop.
fn max_at_50_hz(lp: &ClosedLoop) -> f64 {
    let p = Params::paper();
    lp.run(&RunSpec::triangle(&p.reference, 50.0))
        .unwrap()
        .metrics
        .max_pct
}

fn cell(cells: &[Cell], k: ControllerKind, f: f64) -> &Cell {
    cells
        .iter()
        .find(|c| c.controller == k && c.freq_hz == f)
        .unwrap()
}

/// Acceptance: measured sensing, the proposed controller has lower MAX and RMS than PID,
/// PPF+I and LSMC at 25, 50, 100 Hz, and none of its figures exceeds twice the paper's.
#[test]
fn measured_sensing_table1_acceptance() {
    let reference = StageConfig::reference();
    let cells = table1::run(
        &Params::paper(),
        Setup::on(&reference),
        SensingMode::Measured,
        1,
    )
    .unwrap();
    for f in FREQUENCIES_HZ {
        let p = cell(&cells, ControllerKind::Fotsmc, f);
        assert_eq!(p.order, Some(Params::paper().smc.measured_order));
        for other in [
            ControllerKind::Pid,
            ControllerKind::Ppfi,
            ControllerKind::Lsmc,
        ] {
            let o = cell(&cells, other, f);
            assert!(
                p.max_pct.unwrap() < o.max_pct.unwrap() && p.rms_pct.unwrap() < o.rms_pct.unwrap(),
                "{f} Hz: proposed {p:?} vs {o:?}"
            );
        }
        let (paper_max, paper_rms) = (p.paper_max_pct.unwrap(), p.paper_rms_pct.unwrap());
        let (max, rms) = (p.max_pct.unwrap(), p.rms_pct.unwrap());
        assert!(
            max <= 2.0 * paper_max,
            "{f} Hz MAX {max} vs paper {paper_max}"
        );
        assert!(
            rms <= 2.0 * paper_rms,
            "{f} Hz RMS {rms} vs paper {paper_rms}"
        );
    }
}

/// Acceptance: ideal sensing, the paper's order-10 controller with its printed parameters
/// beats PID and PPF+I on both metrics at all three frequencies.
#[test]
fn ideal_sensing_paper_controller_beats_the_linear_benchmarks() {
    let p = Params::paper();
    let st = StageConfig::reference();
    for f in FREQUENCIES_HZ {
        let mut res = Vec::new();
        for kind in [
            ControllerKind::Fotsmc,
            ControllerKind::Pid,
            ControllerKind::Ppfi,
        ] {
            let lp = LoopBuilder::new(kind, &p, &st)
                .sensing(SensingMode::Ideal)
                .build()
                .unwrap();
            if kind == ControllerKind::Fotsmc {
                assert_eq!(lp.order, Some(10));
            }
            res.push(lp.run(&RunSpec::triangle(&p.reference, f)).unwrap().metrics);
        }
        for o in &res[1..] {
            assert!(
                res[0].max_pct < o.max_pct && res[0].rms_pct < o.rms_pct,
                "{f} Hz: {:?} vs {o:?}",
                res[0]
            );
        }
    }
}

/// Acceptance: first-mode shifts the controller was not tuned for keep it stable, MAX within
/// 1.5x of nominal at 50 Hz.
#[test]
fn robust_to_first_mode_shifts() {
    let p = Params::paper();
    let base = StageConfig::reference();
    let run = |st: &StageConfig| {
        // the controller is designed for the nominal stage and run on the shifted one
        let lp = LoopBuilder::new(ControllerKind::Fotsmc, &p, st)
            .design_stage(&base)
            .build()
            .unwrap();
        max_at_50_hz(&lp)
    };
    let nominal = run(&base);
    for pct in [15.0, -10.0] {
        let m = run(&base.with_mode1_shift(pct).unwrap());
        assert!(m <= 1.5 * nominal, "{pct} %: MAX {m} vs nominal {nominal}");
    }
}

#[test]
fn control_steps_do_not_allocate() {
    let p = Params::paper();
    let st = StageConfig::reference();
    for kind in ControllerKind::ALL {
        for mode in [SensingMode::Measured, SensingMode::Ideal] {
            let (inputs, c) = nanoservo_cli::bench::record(kind, &p, &st, mode, 2, 50.0).unwrap();
            let mut c = nanoservo_cli::bench::fresh(&c, &inputs);
            // replay recorded closed-loop inputs (with resets at the end of the recording)
            let mut at = 0;
            let before = allocations();
            let acc = nanoservo_cli::bench::replay(&mut c, &inputs, &mut at, 20_000);
            assert_eq!(allocations() - before, 0, "{kind:?} {mode:?}");
            assert!(acc.is_finite());
        }
    }
}

#[test]
fn a_step_by_itself_allocates_nothing() {
    let p = Params::paper();
    let st = StageConfig::reference();
    for kind in ControllerKind::ALL {
        let mut c = LoopBuilder::new(kind, &p, &st).build().unwrap().controller;
        c.reset(nanoservo_core::OperatingPoint { y: 1.4e-5, u: 5.0 })
            .unwrap();
        let r = [1.4e-5, 4e-4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let before = allocations();
        let mut acc = 0.0;
        for k in 0..5000 {
            let y = 1.4e-5 + 1e-8 * ((k % 7) as f64 - 3.0);
            acc += c.step(&StepInput {
                reference: &r,
                y,
                reference_ahead: Some(&r),
                derivatives: None,
            });
        }
        assert!(acc.is_finite());
        assert_eq!(allocations() - before, 0, "{kind:?}");
    }
}

/// Faults: a NaN measurement, and a finite error so large that the order-10 terminal terms
/// overflow (|e| = 10 position units), each hold the last command, are reported, leave no NaN
/// in the state, and clear on reset.
#[test]
fn faults_hold_the_command_and_clear_on_reset() {
    use nanoservo_core::{Fault, OperatingPoint};
    let p = Params::paper();
    let st = StageConfig::reference();
    let op = OperatingPoint { y: 1.4e-5, u: 5.0 };
    let r = [1.4e-5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for kind in [ControllerKind::Fotsmc, ControllerKind::Lsmc] {
        for mode in [SensingMode::Measured, SensingMode::Ideal] {
            let lp = LoopBuilder::new(kind, &p, &st)
                .sensing(mode)
                .build()
                .unwrap();
            let n = lp.order.unwrap();
            let mut c = lp.controller;
            let mut d = [0.0; 11];
            let input = |y: f64, d: &mut [f64; 11]| {
                d[0] = y;
                y
            };
            let step = |c: &mut AnyController, y: f64, d: &[f64; 11]| {
                c.step(&StepInput {
                    reference: &r,
                    y,
                    reference_ahead: Some(&r),
                    derivatives: (mode == SensingMode::Ideal).then_some(&d[..=n]),
                })
            };
            c.reset(op).unwrap();
            let mut u = 0.0;
            for _ in 0..100 {
                let y = input(1.4e-5, &mut d);
                u = step(&mut c, y, &d);
            }
            assert_eq!(c.fault(), None, "{kind:?} {mode:?}");
            let held = step(&mut c, f64::NAN, &d);
            assert_eq!(c.fault(), Some(Fault::BadInput), "{kind:?} {mode:?}");
            assert_eq!(held, u, "{kind:?} {mode:?}: command not held");
            // back to good input: finite commands, the first fault stays reported
            for _ in 0..100 {
                let y = input(1.4e-5, &mut d);
                assert!(step(&mut c, y, &d).is_finite());
            }
            assert_eq!(c.fault(), Some(Fault::BadInput));
            c.reset(op).unwrap();
            assert_eq!(c.fault(), None);
            if kind == ControllerKind::Fotsmc {
                // |e| = 10 units: 10 m (ideal) or 10 um (measured); order 10 overflows in ideal
                // sensing, order 2 does not (its one terminal term is 10^9.9 at most)
                let unit = if mode == SensingMode::Ideal {
                    1.0
                } else {
                    1e-6
                };
                let y = input(1.4e-5 + 10.0 * unit, &mut d);
                let v = step(&mut c, y, &d);
                assert!(v.is_finite(), "{mode:?}: {v}");
                if n == 10 {
                    assert_eq!(c.fault(), Some(Fault::NonFiniteLaw), "{mode:?}");
                    assert_eq!(v, 5.0, "the operating-point command is held");
                }
                c.reset(op).unwrap();
                for _ in 0..100 {
                    let y = input(1.4e-5, &mut d);
                    let v = step(&mut c, y, &d);
                    assert!((v - 5.0).abs() < 1e-3, "{mode:?}: state poisoned, u = {v}");
                }
                assert_eq!(c.fault(), None);
            }
        }
    }
}

/// The observer's derivative estimates against the true derivatives of the plant it models
/// (the design model as a plant, known input, 1 nm noise).
#[test]
fn observer_estimates_the_derivatives() {
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.hysteresis.alpha1_um_per_v = 1e-9 * st.hysteresis.d_um_per_v; // linear plant
        })
        .unwrap();
    let spec: DesignSpec = smc::stage_design(&st, 2).unwrap();
    let ideal = smc::ideal_linear_part(&st, &spec).unwrap();
    let tuning = ObserverTuning {
        noise_nm: 1.1,
        disturbance_step_nm: 5.0,
        state_step_nm: 0.0,
    };
    let obs_p = smc::observer(&spec, st.sample_period_s(), 1, &tuning).unwrap();
    let design = smc::core_design_model(&spec, st.sample_period_s()).unwrap();
    let mut obs = Observer::new();
    let mut plant = VirtualStage::with_linear_part(&st, &ideal, 3).unwrap();
    plant.enable_derivatives(2).unwrap();
    let u0 = 5.0;
    plant.settle(u0);
    let y0 = plant.sensor_voltage() / st.sensor_v_per_m();
    let g = st.amplifier.gain_v_per_v * st.bouc_wen_params().unwrap().d();
    // the observer's input is the virtual control b̄0 v, v the linear-equivalent command
    let v_of = |u: f64| (u * g - st.hysteresis.alpha1_um_per_v * 0.0) / g;
    assert!(obs.settle(&obs_p, design.b0_bar() * v_of(u0), y0));
    let ws = spec.time_scale;
    let (mut err2, mut ref2) = (0.0, 0.0);
    let mut d = [0.0; 3];
    let mut est = [0.0; 3];
    for k in 0..4000 {
        let t = k as f64 * st.sample_period_s();
        let y = plant.read_adc() / st.sensor_v_per_m();
        let mut z = [0.0; nanoservo_core::smc::observer::MAX_OBSERVER_DIM];
        obs.correct_into(&obs_p, y, &mut z);
        plant.true_derivatives(&mut d);
        Observer::derivatives(&obs_p, &z, &mut est);
        if k > 1000 {
            err2 += (est[1] - d[1] / ws).powi(2);
            ref2 += (d[1] / ws).powi(2);
        }
        let u = u0
            + 0.2 * (2.0 * std::f64::consts::PI * 200.0 * t).sin()
            + 0.1 * (2.0 * std::f64::consts::PI * 530.0 * t).sin();
        assert!(obs.predict_pending(&obs_p, &z, design.b0_bar() * v_of(u)));
        obs.commit();
        plant.step(u);
    }
    let rel = (err2 / ref2).sqrt();
    assert!(rel < 0.05, "velocity estimate relative RMS error {rel}");
}

#[test]
fn non_minimum_phase_design_model_is_a_typed_error() {
    let poles: Vec<C64> = Zpk::pair(2.0 * std::f64::consts::PI * 716.0, 0.01)
        .into_iter()
        .chain(Zpk::pair(2.0 * std::f64::consts::PI * 3000.0, 0.1))
        .collect();
    let zeros = Zpk::pair(2.0 * std::f64::consts::PI * 2000.0, -0.05).to_vec(); // right half-plane
    let spec = DesignSpec {
        order: 4,
        model: Zpk::with_dc_gain(zeros, poles, 3e-6).unwrap(),
        time_scale: 2.0 * std::f64::consts::PI * 716.0,
    };
    let e = smc::core_design_model(&spec, 5e-5).unwrap_err();
    assert!(matches!(e, nanoservo::Error::Param { .. }), "{e}");
    assert!(e.to_string().contains("minimum phase"), "{e}");
}

/// Γ by the Lanczos approximation (g = 7, 9 terms; ~1e-15 relative for x > 0.5), an
/// implementation independent of the one the library uses.
fn gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, &g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

#[test]
fn stability_numbers_follow_eq_54_and_56() {
    let p = Params::paper();
    let r = analysis::stability_report(&p, &StageConfig::reference(), Some(1e36), 50.0).unwrap();
    // eq. (54) by hand
    let (l34, mu2) = (3.0 / 7.0, 4.0 / 115.0);
    let c = 40.0 * gamma(l34 + 1.0) / gamma(mu2 + l34 + 1.0);
    let sigma = (0.000035f64.powi(9) * 1e36 / c).powf(1.0 / (l34 + mu2));
    assert!((r.convergence_radius_m / sigma - 1.0).abs() < 1e-10);
    // eq. (56) by hand, lambda-check = 1
    let mu1 = 6.0 / 115.0;
    let p1 = 820.0 * gamma(2.0) / gamma(mu1 + 2.0);
    let t = 1.0 / (p1 * mu1) + 1.0 / (c * (1.0 - l34 - mu2));
    assert!((r.settling_time_bound_s.unwrap() / t - 1.0).abs() < 1e-10);
}

#[test]
fn emulation_analysis_has_the_first_order_closed_form() {
    // n = 1: x' = -phi1 x emulated by ZOH: x+ = (1 - phi1 T) x exactly
    for &(phi1, t) in &[(820.0, 5e-5), (3e4, 5e-5), (820.0, 1e-6)] {
        let rho = analysis::emulation_spectral_radius(1, 3.5e-5, phi1, t, 0).unwrap();
        assert!(
            (rho - (1.0f64 - phi1 * t).abs()).abs() < 1e-12,
            "{phi1} {t}: {rho}"
        );
    }
    // on the chain of integrators (the stand-in, not the loop: see tests/analysis.rs for the
    // design model) the order-10 law is unstable at 20 kHz and stable at 1 MHz
    assert!(analysis::emulation_spectral_radius(10, 3.5e-5, 820.0, 5e-5, 1).unwrap() > 1.0);
    assert!(analysis::emulation_spectral_radius(10, 3.5e-5, 820.0, 1e-6, 0).unwrap() < 1.0);
}

/// Acceptance (identification issue): identify the reference stage from its own experiments,
/// design the proposed controller from the identified models, track on the true stage: at most
/// 25 % more MAX error at 50 Hz than the design from the true models.
#[test]
fn designing_from_identified_models_costs_little() {
    use nanoservo::ident::{self, Chirp, HysteresisCycle, HysteresisSettings, LinearSettings};
    let st = StageConfig::reference();
    let p = Params::paper();
    let (chirp, _) = ident::run_chirp(&st, 1, &Chirp::paper()).unwrap();
    let settings = LinearSettings {
        poles: Some(10),
        zeros: Some(4),
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: ident::DelaySpec::Samples(1),
        iterations: ident::DEFAULT_ITERATIONS,
        estimator: ident::Estimator::Auto,
    };
    let model = ident::identify(&chirp, &settings, "chirp").unwrap();
    let (hyst, _) = ident::run_hysteresis(&st, 1, &HysteresisCycle::for_stage(&st)).unwrap();
    let element =
        ident::identify_hysteresis(&hyst, HysteresisSettings::with_seed(1), "cycle", &|_| {})
            .unwrap();
    let source = DesignSource {
        model: Some(model.to_file("chirp")),
        hysteresis: Some(element.to_file("cycle")),
    };
    let run = |source: &DesignSource| {
        let lp = LoopBuilder::new(ControllerKind::Fotsmc, &p, &st)
            .design_source(source)
            .build()
            .unwrap();
        max_at_50_hz(&lp)
    };
    let truth = run(&DesignSource::default());
    let identified = run(&source);
    assert!(
        identified <= 1.25 * truth,
        "identified {identified} % vs true {truth} %"
    );
    // and identified models are refused under ideal sensing (it simulates the design model)
    assert!(
        LoopBuilder::new(ControllerKind::Fotsmc, &p, &st)
            .sensing(SensingMode::Ideal)
            .design_source(&source)
            .build()
            .is_err()
    );
}
