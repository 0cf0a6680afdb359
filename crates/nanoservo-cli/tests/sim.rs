//! Closed-loop simulator and the benchmark controllers on the reference stage.

use nanoservo::analysis;
use nanoservo::control::{AnyController, ControllerKind, LoopBuilder, Params};
use nanoservo::sim::{self, RunOutcome, RunSpec, StagePlant};
use nanoservo::stage::StageConfig;
use nanoservo_core::{Controller, OperatingPoint, StepInput};
use rayon::prelude::*;

fn spec(freq_hz: f64) -> RunSpec {
    let p = Params::paper();
    RunSpec {
        record: true,
        ..RunSpec::triangle(&p.reference, freq_hz)
    }
}

/// `c` on a fresh copy of `st`.
fn run<C: Controller>(
    st: &StageConfig,
    c: &mut C,
    spec: &RunSpec,
) -> nanoservo::Result<RunOutcome> {
    let mut plant = StagePlant::of(st).instantiate(spec.seed)?;
    sim::simulate(&mut plant, c, spec, &mut |_, _| {})
}

/// `kind` built for `st` with `p`, measured sensing.
fn build(kind: ControllerKind, p: &Params, st: &StageConfig) -> AnyController {
    LoopBuilder::new(kind, p, st).build().unwrap().controller
}

/// The controllers with a linear feedback `K(z)`, from the registry.
fn linear_kinds() -> Vec<ControllerKind> {
    let (p, st) = (Params::paper(), StageConfig::reference());
    ControllerKind::ALL
        .into_iter()
        .filter(|k| k.spec().feedback(&p, &st).unwrap().is_some())
        .collect()
}

#[test]
fn the_registry_knows_every_linear_controller() {
    assert_eq!(
        linear_kinds(),
        [
            ControllerKind::Pid,
            ControllerKind::Ppfi,
            ControllerKind::NotchPid,
            ControllerKind::Irc
        ]
    );
}

#[test]
fn embedded_parameters_are_the_papers() {
    let p = Params::paper();
    assert_eq!((p.pid.kp, p.pid.ki, p.pid.kd), (1.5, 6500.0, 0.0005));
    assert_eq!(p.ppf_i.num3(), [0.0, 0.0, 6.320e7]);
    assert_eq!(p.ppf_i.den3(), [1.0, 11740.0, 4.855e7]);
    assert_eq!(p.ppf_i.ki, 1494.0);
    assert_eq!(p.proposed.p, vec![129, 115, 103, 89, 77, 63, 51, 37, 25]);
}

#[test]
fn a_run_is_a_pure_function_of_its_inputs() {
    let st = StageConfig::reference();
    let p = Params::paper();
    let go = |seed: u64| {
        let mut c = build(ControllerKind::Pid, &p, &st);
        run(&st, &mut c, &RunSpec { seed, ..spec(50.0) }).unwrap()
    };
    let (a, b) = (go(7), go(7));
    assert_eq!(a, b, "bit-identical when repeated");
    let c = go(8);
    assert_ne!(
        a.trace.as_ref().unwrap().y,
        c.trace.as_ref().unwrap().y,
        "the seed drives the noise"
    );
}

#[test]
fn parallel_runs_equal_serial_runs() {
    let st = StageConfig::reference();
    let p = Params::paper();
    let specs: Vec<RunSpec> = [25.0, 50.0, 100.0]
        .iter()
        .map(|&f| RunSpec {
            record: false,
            ..spec(f)
        })
        .collect();
    let lp = LoopBuilder::new(ControllerKind::Ppfi, &p, &st)
        .build()
        .unwrap();
    let par: Vec<RunOutcome> = specs.par_iter().map(|s| lp.run(s).unwrap()).collect();
    for (s, r) in specs.iter().zip(par) {
        let mut c = build(ControllerKind::Ppfi, &p, &st);
        assert_eq!(r, run(&st, &mut c, s).unwrap());
    }
}

/// Acceptance: every linear controller (the benchmarks with the exact printed gains, the
/// notch-PID with the PID's), stable on the reference stage at the three Table 1 frequencies:
/// finite metrics, no saturation, and stable linearised loops at every hysteresis slope.
#[test]
fn linear_controllers_are_stable_on_the_reference_stage() {
    let st = StageConfig::reference();
    let p = Params::paper();
    for kind in linear_kinds() {
        let margins = analysis::controller_margins(kind, &p, &st)
            .unwrap()
            .unwrap();
        for r in margins {
            assert!(r.stable(), "{kind:?}: {r:?}");
            assert!(
                r.gain_margin_db.unwrap() > 1.0 && r.phase_margin_deg.unwrap() > 5.0,
                "{kind:?}: {r:?}"
            );
        }
        for f in [25.0, 50.0, 100.0] {
            let mut c = build(kind, &p, &st);
            let out = run(&st, &mut c, &spec(f)).unwrap();
            let m = out.metrics;
            assert!(
                m.rms_pct.is_finite() && m.max_pct.is_finite(),
                "{kind:?} {f}"
            );
            assert!(m.max_pct < 50.0, "{kind:?} at {f} Hz: MAX {}", m.max_pct);
            assert_eq!(
                out.faults.amplifier_saturated + out.faults.dac_clipped + out.faults.adc_clipped,
                0
            );
            // type-1 loops: the error is dominated by the ramp lag, so it grows with frequency
            assert!(m.rms_pct > 0.0);
        }
    }
}

/// The linear analysis uses transfer functions rebuilt from the core controllers' sections;
/// they must be exactly what the core runs (an independent route: filter the same input
/// through the state-space model).
#[test]
fn analysis_model_of_the_controllers_is_what_the_core_runs() {
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            // no clamping in this comparison: the widest ranges a stage may have (the commands
            // of a 5 mV input stay within millivolts of them)
            st.dac.min_v = -1e3;
            st.dac.max_v = 1e3;
            st.amplifier.min_output_v = -2e4;
            st.amplifier.max_output_v = 2e4;
        })
        .unwrap();
    let p = Params::paper();
    let s = st.sensor_v_per_m();
    for kind in linear_kinds() {
        let mut c = build(kind, &p, &st);
        let k = kind.spec().feedback(&p, &st).unwrap().unwrap();
        c.reset(OperatingPoint { y: 0.0, u: 0.0 }).unwrap();
        let mut x = nalgebra::DMatrix::zeros(k.order(), 1);
        let mut seed = 12345u64;
        for i in 0..3000 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let y_v = ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.01; // sensor volts
            let u = c.step(&StepInput::new(&[0.0], y_v / s));
            // K acts on -y (u = -K y)
            let e = -y_v;
            let want = (&k.c * &x)[(0, 0)] + k.d[(0, 0)] * e;
            x = &k.a * &x + &k.b * e;
            assert!(
                (u - want).abs() < 1e-9 * (1.0 + want.abs()),
                "{kind:?} sample {i}: {u} vs {want}"
            );
        }
    }
}

/// eq. (57)-(58) are computed on the MEASURED position over the window: recomputed here from
/// the recorded trace (whose `e` is measured minus reference), on a stage whose sensor noise
/// makes measured and true position differ visibly.
#[test]
fn metrics_are_on_the_measured_position_over_the_window() {
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.sensor.noise_rms_nm = 30.0;
        })
        .unwrap();
    let p = Params::paper();
    let mut c = build(ControllerKind::Pid, &p, &st);
    let sp = spec(50.0);
    let out = run(&st, &mut c, &sp).unwrap();
    let tr = out.trace.as_ref().unwrap();
    let per = (tr.t.len() as u32 / (sp.warmup_periods + sp.measure_periods)) as usize;
    let from = per * sp.warmup_periods as usize;
    let e = &tr.e[from..];
    let r = &tr.y_ref[from..];
    let range = r.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - r.iter().copied().fold(f64::INFINITY, f64::min);
    let rms = (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
    let max = e.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!((out.metrics.rms_pct - 100.0 * rms / range).abs() < 1e-9);
    assert!((out.metrics.max_pct - 100.0 * max / range).abs() < 1e-9);
    // the command's mean and peak-to-peak over the same window, and the samples simulated
    let u = &tr.u[from..];
    let mean = u.iter().sum::<f64>() / u.len() as f64;
    let pp = u.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - u.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        (out.u_mean_v - mean).abs() < 1e-12 * mean.abs(),
        "{} against {mean}",
        out.u_mean_v
    );
    assert!(
        (out.u_pp_v - pp).abs() < 1e-12 * pp,
        "{} against {pp}",
        out.u_pp_v
    );
    assert_eq!(out.samples as usize, tr.t.len());
    // (warm-up + measured periods) x 20 kHz / 50 Hz
    let periods = f64::from(sp.warmup_periods + sp.measure_periods);
    assert_eq!(sim::run_samples(20e3, &sp), periods * 400.0);
    assert_eq!(tr.t.len() as f64, periods * 400.0);
    // 30 nm of noise on a 4 um range: the true-position figures are visibly different
    assert!(
        (out.metrics.max_pct - out.metrics_true.max_pct).abs() > 0.1,
        "{:?} vs {:?}",
        out.metrics,
        out.metrics_true
    );
}

/// A controller that holds a constant command: the run must end with the reason named.
struct Constant(f64);

impl Controller for Constant {
    fn step(&mut self, _: &StepInput<'_>) -> f64 {
        self.0
    }
    fn reset(&mut self, _: OperatingPoint) -> Result<(), nanoservo_core::Fault> {
        Ok(())
    }
    fn fault(&self) -> Option<nanoservo_core::Fault> {
        None
    }
    fn last_step_fault(&self) -> Option<nanoservo_core::Fault> {
        None
    }
}

#[test]
fn a_loop_that_lets_go_of_the_reference_is_reported_as_lost() {
    // 2 V above the 5 V bias moves the stage ~5.4 um: beyond the 4 um reference range, inside
    // the command range and the ADC range
    let st = StageConfig::reference();
    let e = run(&st, &mut Constant(7.0), &spec(50.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("tracking lost"), "{e}");
}

#[test]
fn a_command_held_at_its_limit_is_reported_as_saturated() {
    // an amplifier that tops out at 110 V: the 5.5 V limit is 1.35 um above the bias, so the
    // error stays inside the reference range while the command sits at its limit
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.amplifier.max_output_v = 110.0;
        })
        .unwrap();
    let (_, hi) = st.command_range();
    assert_eq!(hi, 5.5);
    let e = run(&st, &mut Constant(hi), &spec(50.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at its limits") && e.contains("100 %"), "{e}");
}

#[test]
fn divergence_is_reported_not_hidden() {
    // A stage with twice the gain puts the PPF's positive feedback beyond its static limit.
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.hysteresis.d_um_per_v *= 2.0;
            st.hysteresis.alpha1_um_per_v *= 2.0;
        })
        .unwrap();
    let p = Params::paper();
    let mut c = build(ControllerKind::Ppfi, &p, &st);
    let e = run(&st, &mut c, &spec(50.0)).unwrap_err();
    assert!(matches!(e, nanoservo::Error::Diverged { .. }), "{e}");
    assert!(e.to_string().contains("simulation failed at t ="), "{e}");
}

#[test]
fn non_finite_command_is_an_error() {
    struct Bad;
    impl Controller for Bad {
        fn step(&mut self, _: &StepInput<'_>) -> f64 {
            f64::NAN
        }
        fn reset(&mut self, _: OperatingPoint) -> Result<(), nanoservo_core::Fault> {
            Ok(())
        }
        fn fault(&self) -> Option<nanoservo_core::Fault> {
            None
        }
        fn last_step_fault(&self) -> Option<nanoservo_core::Fault> {
            None
        }
    }
    let st = StageConfig::reference();
    let e = run(&st, &mut Bad, &spec(50.0)).unwrap_err().to_string();
    assert!(e.contains("non-finite command"), "{e}");
}

#[test]
fn bad_run_specs_are_rejected() {
    let st = StageConfig::reference();
    let p = Params::paper();
    let mut c = build(ControllerKind::Pid, &p, &st);
    for (f, a) in [
        (0.0, 2e-6),
        (-5.0, 2e-6),
        (f64::NAN, 2e-6),
        (50.0, 0.0),
        (50.0, f64::INFINITY),
        (6000.0, 2e-6),
    ] {
        let s = RunSpec {
            freq_hz: f,
            amplitude_m: a,
            ..spec(50.0)
        };
        assert!(run(&st, &mut c, &s).is_err(), "{f} Hz, {a} m accepted");
    }
}

/// A controller fault (here: the measurement turns NaN after 0.1 s, as a broken sensor link
/// would) stops the run with the fault named, at the sample it happened.
#[test]
fn a_controller_fault_stops_the_run_and_is_named() {
    struct BrokenSensor {
        inner: AnyController,
        k: u64,
    }
    impl Controller for BrokenSensor {
        fn step(&mut self, input: &StepInput<'_>) -> f64 {
            self.k += 1;
            let mut i = *input;
            if self.k > 2000 {
                i.y = f64::NAN;
            }
            self.inner.step(&i)
        }
        fn reset(&mut self, op: OperatingPoint) -> Result<(), nanoservo_core::Fault> {
            self.inner.reset(op)
        }
        fn fault(&self) -> Option<nanoservo_core::Fault> {
            self.inner.fault()
        }
        fn last_step_fault(&self) -> Option<nanoservo_core::Fault> {
            self.inner.last_step_fault()
        }
    }
    let st = StageConfig::reference();
    let p = Params::paper();
    for kind in ControllerKind::ALL {
        let inner = build(kind, &p, &st);
        let mut c = BrokenSensor { inner, k: 0 };
        match run(&st, &mut c, &spec(50.0)) {
            Err(nanoservo::Error::Diverged { t_s, reason }) => {
                assert!(reason.contains("controller fault"), "{kind:?}: {reason}");
                assert!(
                    (t_s - 2000.0 / 20_000.0).abs() < 1e-9,
                    "{kind:?}: t = {t_s}"
                );
            }
            other => panic!("{kind:?}: {other:?}"),
        }
    }
}

/// The stage hands a controller its true derivatives only when asked, up to the order asked.
#[test]
fn the_stage_offers_true_derivatives_up_to_the_order_enabled() {
    use nanoservo::sim::Plant;
    let st = StageConfig::reference();
    let mut plant = StagePlant::of(&st).instantiate(1).unwrap();
    assert_eq!(Plant::derivative_order(&plant), None);
    plant.enable_derivatives(2).unwrap();
    assert_eq!(Plant::derivative_order(&plant), Some(2));
}

/// The reference's settings are checked when parameters are read, each refusal naming its
/// field: an amplitude past a nanopositioner's travel, no measured period, too many periods.
#[test]
fn reference_settings_out_of_range_are_refused_by_name() {
    use nanoservo::control::DEFAULT_PARAMETERS_TOML;
    let with = |from: &str, to: &str| {
        assert!(DEFAULT_PARAMETERS_TOML.contains(from), "{from}");
        Params::from_toml_str(&DEFAULT_PARAMETERS_TOML.replacen(from, to, 1), "test")
    };
    assert!(with("amplitude_um = 2.0", "amplitude_um = 2.0").is_ok());
    for (from, to, field) in [
        (
            "amplitude_um = 2.0",
            "amplitude_um = 1500.0",
            "reference.amplitude_um",
        ),
        (
            "amplitude_um = 2.0",
            "amplitude_um = -1.0",
            "reference.amplitude_um",
        ),
        (
            "measure_periods = ",
            "measure_periods = 0 #",
            "reference.measure_periods",
        ),
        (
            "warmup_periods = ",
            "warmup_periods = 4000000000 #",
            "reference.warmup_periods",
        ),
    ] {
        let err = with(from, to).unwrap_err().to_string();
        assert!(err.contains(field), "{to}: {err}");
    }
}
