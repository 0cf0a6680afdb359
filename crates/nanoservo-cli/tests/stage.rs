//! The virtual stage: configuration errors, exactness of the integration, converters, delay.

use nanoservo::lti::{C64, zoh};
use nanoservo::stage::{StageConfig, VirtualStage};
use nanoservo_core::bouc_wen::BoucWen;

use crate::scratch_file as write_tmp;

/// A nearly linear copy of the reference stage: hysteresis 1e-13 of d, ideal converters, no noise.
fn linear_stage(substeps: u32) -> StageConfig {
    StageConfig::reference()
        .with("the test's stage", |st| {
            st.hysteresis.alpha1_um_per_v = 1e-13 * st.hysteresis.d_um_per_v;
            st.sensor.noise_rms_nm = 0.0;
            st.dac.bits = 24;
            st.adc.bits = 24;
            st.timing.substeps = substeps;
            st.timing.computational_delay_samples = 0;
        })
        .unwrap()
}

#[test]
fn embedded_reference_stage_is_valid_and_has_the_papers_figures() {
    let st = StageConfig::reference();
    assert_eq!(st.timing.sample_rate_hz, 20_000.0);
    assert_eq!(st.amplifier.gain_v_per_v, 20.0);
    assert_eq!(
        (st.amplifier.min_output_v, st.amplifier.max_output_v),
        (0.0, 200.0)
    );
    assert_eq!((st.dac.bits, st.adc.bits), (16, 16));
    assert_eq!(st.mechanics.modes.len(), 5, "10th-order mechanics");
    assert_eq!(st.mechanics.modes[st.first_mode_index()].freq_hz, 716.0);
    assert_eq!(st.timing.computational_delay_samples, 1);
}

#[test]
fn mode1_shift_scales_frequency_and_damping_only() {
    let st = StageConfig::reference();
    let i = st.first_mode_index();
    let s = st.with_mode1_shift(15.0).unwrap();
    assert!((s.mechanics.modes[i].freq_hz - 716.0 * 1.15).abs() < 1e-9);
    assert!((s.mechanics.modes[i].zeta - st.mechanics.modes[i].zeta * 1.15).abs() < 1e-15);
    let g0 = |c: &StageConfig| c.mechanics_zpk().eval(C64::new(0.0, 0.0)).re;
    assert!((g0(&s) - g0(&st)).abs() < 1e-12, "static gain kept");
    for bad in [-50.0, 50.1, f64::NAN] {
        let e = st.with_mode1_shift(bad).unwrap_err();
        assert!(
            matches!(
                e,
                nanoservo::Error::Argument {
                    setting: nanoservo::Setting::Mode1Shift,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("first-mode shift"), "{e}");
    }
    assert!(st.with_mode1_shift(50.0).is_ok() && st.with_mode1_shift(-49.9).is_ok());
}

#[test]
fn stage_file_errors_name_the_file_and_the_field() {
    let text = nanoservo::stage::REFERENCE_STAGE_TOML;
    // missing field
    let missing = text.replace("bandwidth_hz = 40000.0", "");
    let p = write_tmp("missing.toml", &missing);
    let e = StageConfig::from_file(&p).unwrap_err().to_string();
    assert!(
        e.contains("missing.toml") && e.contains("bandwidth_hz"),
        "{e}"
    );
    // mistyped field
    let typed = text.replace(
        "bits = 16                         # PCI-6221 analogue output",
        "bits = \"sixteen\"",
    );
    let p = write_tmp("typed.toml", &typed);
    let e = StageConfig::from_file(&p).unwrap_err().to_string();
    assert!(e.contains("typed.toml") && e.contains("bits"), "{e}");
    // unknown (misspelt) field
    let typo = text.replace("noise_rms_nm", "noise_rms_mn");
    let e = StageConfig::from_toml_str(&typo, "typo.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("typo.toml") && e.contains("noise_rms_mn"), "{e}");
    // out-of-range value
    let neg = text.replace("sensitivity_v_per_um = 0.2", "sensitivity_v_per_um = -0.2");
    let e = StageConfig::from_toml_str(&neg, "neg.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("neg.toml") && e.contains("sensor.sensitivity_v_per_um") && e.contains("-0.2"),
        "{e}"
    );
    let bw = text.replace("alpha3_per_v = 0.002", "alpha3_per_v = 0.01");
    let e = StageConfig::from_toml_str(&bw, "bw.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("hysteresis.alpha2_per_v") && e.contains("alpha2 >= alpha3"),
        "{e}"
    );
    // the small-signal slope d - alpha1 must be positive, with the reason
    let a1 = text.replace("alpha1_um_per_v = 0.015", "alpha1_um_per_v = 0.15");
    let e = StageConfig::from_toml_str(&a1, "a1.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("hysteresis.alpha1_um_per_v") && e.contains("below hysteresis.d_um_per_v"),
        "{e}"
    );
    // the reference stage sits on alpha2 = alpha3: 5 % below is inside the tolerance, 6 %
    // (of alpha2 + alpha3: alpha2 = 0.00177) is not
    let near = text.replace("alpha2_per_v = 0.002", "alpha2_per_v = 0.0019");
    let st = StageConfig::from_toml_str(&near, "near.toml").unwrap();
    let (lo, mid, _) = st.hysteresis_slopes();
    // past the boundary the lowest slope is the one at h = 0
    assert_eq!(lo, mid);
    let far = text.replace("alpha2_per_v = 0.002", "alpha2_per_v = 0.00177");
    let e = StageConfig::from_toml_str(&far, "far.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("within 5 %"), "{e}");
    // missing file
    let e = StageConfig::from_file(std::path::Path::new("/nonexistent/stage.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/stage.toml"), "{e}");
}

#[test]
fn settle_puts_the_stage_on_the_virgin_curve_at_rest() {
    let st = StageConfig::reference();
    let mut vs = VirtualStage::new(&st, 1).unwrap();
    vs.settle(5.0);
    let v = 100.0; // 5 V x 20
    let mut bw = BoucWen::new(st.bouc_wen_params().unwrap(), 0.0);
    let w = bw.step(v);
    let y = w * st.mechanics.dc_gain;
    assert!(
        (vs.position() - y).abs() < 1e-12 * y.abs(),
        "{} vs {y}",
        vs.position()
    );
    assert!((vs.sensor_voltage() - y * st.sensor_v_per_m()).abs() < 1e-9);
    // at rest: holding the command keeps it there
    for _ in 0..200 {
        vs.step(5.0);
    }
    assert!((vs.position() - y).abs() < 1e-12 * y.abs());
}

/// Without hysteresis the stage is exactly the ZOH discretisation of the continuous chain
/// amplifier -> mechanics -> sensor.
#[test]
fn linear_stage_is_the_exact_zoh_of_its_chain() {
    let st = linear_stage(4);
    let slope = st.bouc_wen_params().unwrap().d();
    let d = zoh(&st.linearised(slope), st.sample_period_s()).unwrap();
    let mut vs = VirtualStage::new(&st, 1).unwrap();
    vs.settle(5.0);
    let v0 = vs.sensor_voltage();
    let q = nanoservo::stage::Quantizer::new(&st.dac);
    let mut x = nalgebra::DMatrix::zeros(d.ss.order(), 1);
    let mut worst: f64 = 0.0;
    for k in 0..400 {
        let du = if k < 200 { 0.1 } else { -0.05 };
        vs.step(5.0 + du);
        let applied = q.quantize(5.0 + du).0 - q.quantize(5.0).0; // what the DAC holds
        x = &d.ss.a * &x + &d.ss.b * applied;
        let want = (&d.ss.c * &x)[(0, 0)];
        worst = worst.max((vs.sensor_voltage() - v0 - want).abs());
    }
    let final_v = d.ss.eval(C64::new(1.0, 0.0)).unwrap().re * 0.1;
    assert!(
        worst < 1e-9 * final_v.abs(),
        "relative error {:e}",
        worst / final_v
    );
}

/// With hysteresis, the linear interpolation of `h` between sub-steps is the only
/// approximation: the error against a 64-sub-step reference is below a nanometre at M = 4
/// and falls as M^-2 (between M^-1.85 and M^-2 measured).
#[test]
fn hysteretic_stage_converges_with_substeps() {
    let trace = |m: u32| {
        let st = linear_stage(m)
            .with("the test's stage", |st| {
                st.hysteresis = StageConfig::reference().hysteresis.clone();
            })
            .unwrap();
        let mut vs = VirtualStage::new(&st, 1).unwrap();
        vs.settle(5.0);
        (0..600)
            .map(|k| {
                let u = 5.0 + 0.5 * (k as f64 * 0.05).sin() + if k % 97 < 3 { 0.3 } else { 0.0 };
                vs.step(u);
                vs.position()
            })
            .collect::<Vec<f64>>()
    };
    let reference = trace(64);
    let err = |m| {
        trace(m)
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    // measured: 0.78 nm at M = 4, 0.21 nm at 8, 0.052 nm at 16 (orders 1.87 and 1.95)
    let (e4, e8, e16) = (err(4), err(8), err(16));
    assert!(e4 < 0.9e-9, "M = 4: {e4:e} m");
    assert!(
        e8 < e4 / 3.3,
        "not second order from 4 to 8: {e4:e} -> {e8:e}"
    );
    assert!(
        e16 < e4 / 13.0,
        "not second order from 4 to 16: {e4:e} -> {e16:e}"
    );
}

#[test]
fn computational_delay_postpones_the_response() {
    for delay in [0u32, 1, 3] {
        let st = linear_stage(4)
            .with("the test's stage", |st| {
                st.timing.computational_delay_samples = delay;
            })
            .unwrap();
        let mut vs = VirtualStage::new(&st, 1).unwrap();
        vs.settle(5.0);
        let v0 = vs.sensor_voltage();
        let mut first = None;
        for k in 0..10 {
            vs.step(if k == 0 { 6.0 } else { 5.0 });
            if first.is_none() && (vs.sensor_voltage() - v0).abs() > 1e-9 {
                first = Some(k);
            }
        }
        // an impulse applied in sample 0 moves the sensor at the end of sample `delay`
        assert_eq!(first, Some(delay as usize), "delay {delay}");
    }
}

#[test]
fn converters_quantise_and_count_clipping() {
    let st = StageConfig::reference();
    let q = nanoservo::stage::Quantizer::new(&st.adc);
    assert!((q.lsb() - 20.0 / 65536.0).abs() < 1e-15);
    let (v, c) = q.quantize(1.23456);
    assert!(!c && (v - 1.23456).abs() <= 0.5 * q.lsb() + 1e-15);
    assert!(q.quantize(10.5).1 && q.quantize(-10.5).1);
    let mut vs = VirtualStage::new(&st, 1).unwrap();
    vs.settle(5.0);
    vs.step(11.0); // beyond the DAC range
    vs.step(-1.0); // inside the DAC range, below the amplifier's 0 V
    let f = vs.faults();
    assert_eq!(
        (f.dac_clipped, f.amplifier_saturated),
        (1, 0),
        "delayed by one sample"
    );
    vs.step(5.0);
    let f = vs.faults();
    assert_eq!((f.dac_clipped, f.amplifier_saturated), (1, 1));
    assert!(vs.stack_voltage() >= 0.0);
}

#[test]
fn sensor_noise_has_its_configured_rms() {
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.adc.bits = 24;
        })
        .unwrap();
    let mut vs = VirtualStage::new(&st, 9).unwrap();
    vs.settle(5.0);
    let v = vs.sensor_voltage();
    let n = 20_000;
    let var = (0..n).map(|_| (vs.read_adc() - v).powi(2)).sum::<f64>() / n as f64;
    let want = st.sensor.noise_rms_nm * 1e-9 * st.sensor_v_per_m();
    assert!(
        (var.sqrt() / want - 1.0).abs() < 0.03,
        "{} vs {want}",
        var.sqrt()
    );
}

/// The reference stage's major loop (a quasi-static 0-10 V command cycle at 1 Hz, the second
/// cycle): its widest opening is 1.86 % of the stroke (README, "Calibration").
#[test]
fn reference_major_loop_opens_1_86_percent_of_the_stroke() {
    let st = StageConfig::reference()
        .with("the test's stage", |st| {
            st.sensor.noise_rms_nm = 0.0;
        })
        .unwrap();
    let mut vs = VirtualStage::new(&st, 1).unwrap();
    let (lo, hi) = vs.command_range_v();
    vs.settle(lo);
    let n = 20_000usize; // one cycle at 20 kHz
    let command = |k: usize| {
        let phase = (k % n) as f64 / n as f64;
        lo + (hi - lo) * (1.0 - (2.0 * phase - 1.0).abs())
    };
    let mut up = vec![0.0; n / 2];
    let mut down = vec![0.0; n / 2];
    for k in 0..2 * n {
        vs.step(command(k));
        if k >= n {
            let i = k - n;
            if i < n / 2 {
                up[i] = vs.position();
            } else {
                down[n - 1 - i] = vs.position();
            }
        }
    }
    let stroke = up.iter().chain(&down).fold(f64::MIN, |a, &b| a.max(b))
        - up.iter().chain(&down).fold(f64::MAX, |a, &b| a.min(b));
    let width = up
        .iter()
        .zip(&down)
        .map(|(u, d)| (d - u).abs())
        .fold(0.0, f64::max);
    let pct = 100.0 * width / stroke;
    assert!(
        (1.845..1.88).contains(&pct),
        "major loop {pct:.3} % of the stroke"
    );
    assert!((27.3e-6..27.8e-6).contains(&stroke), "stroke {stroke:e} m");
}
