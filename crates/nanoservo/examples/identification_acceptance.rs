//! Acceptance figures of the identification (issue 4): on the reference stage and on the two
//! other stages of `tests/ident.rs`, the identified 10-pole 4-zero model against the true
//! small-signal plant, and the identified Bouc-Wen element against the true one.
//!
//! `cargo run --release --example identification_acceptance`

use nanoservo::analysis::discrete_plant;
use nanoservo::ident::frf::Estimator;
use nanoservo::ident::hysteresis_fit::{element_errors_pct, stage_element_in_record_units};
use nanoservo::ident::linear_model::{DEFAULT_ITERATIONS, median};
use nanoservo::ident::*;
use nanoservo::lti::C64;
use nanoservo::stage::StageConfig;
use std::f64::consts::PI;

/// Stage B: `data/stages/stage_b.toml` (its header says what it exercises).
fn stage_b() -> StageConfig {
    StageConfig::example("stage_b").expect("shipped example stage")
}

/// Stage C: `data/stages/stage_c.toml` (its header says what it exercises).
fn stage_c() -> StageConfig {
    StageConfig::example("stage_c").expect("shipped example stage")
}

/// (median, max) relative error of the sampled model against the exact discrete plant, and of
/// `G` against the continuous plant, at the nominal slope, 3000 log-spaced points.
fn frf_errors(stage: &StageConfig, m: &IdentifiedModel) -> [(f64, f64); 2] {
    let slope = stage.hysteresis_slopes().1;
    let truth = discrete_plant(stage, slope).unwrap();
    let lin = stage.linearised(slope);
    let (mut a, mut b) = (vec![], vec![]);
    for i in 0..3000 {
        let f = 10.0 * 150f64.powf(i as f64 / 2999.0);
        let t = truth.freq_response_hz(f).unwrap();
        a.push((m.sampled_response_hz(f) - t).norm() / t.norm());
        let tc = lin.eval(C64::new(0.0, 2.0 * PI * f)).unwrap();
        b.push((m.zpk.freq_response_hz(f) - tc).norm() / tc.norm());
    }
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    [(median(&a), max(&a)), (median(&b), max(&b))]
}

fn main() {
    let settings = |estimator| LinearSettings {
        poles: Some(10),
        zeros: Some(4),
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: DelaySpec::Samples(1),
        iterations: DEFAULT_ITERATIONS,
        estimator,
    };
    println!("FRF, 10 poles / 4 zeros, 10-1500 Hz, 12 s linear chirp 0.2 V; relative error in %");
    println!("(median / max against z^-1 ZOH(G) exact discrete plant | against G continuous)");
    for (name, st) in [
        ("reference", StageConfig::reference()),
        ("stage B", stage_b()),
        ("stage C", stage_c()),
    ] {
        let (rec, faults) = run_chirp(&st, 7, &Chirp::paper()).unwrap();
        for est in [Estimator::Fourier, Estimator::Welch] {
            let m = identify(&rec, &settings(est), name).unwrap();
            let [d, c] = frf_errors(&st, &m);
            println!(
                "  {name:9} {est:?}: {:.3} / {:.3} | {:.3} / {:.3}   (fit vs estimate {:.3} / {:.3}, \
                 ADC clipped {})",
                100.0 * d.0,
                100.0 * d.1,
                100.0 * c.0,
                100.0 * c.1,
                100.0 * m.fit.median_rel_error,
                100.0 * m.fit.max_rel_error,
                faults.adc_clipped
            );
        }
        // a plain record: the same sweep straight after settling, no preconditioning, no rests
        let cmds = Chirp::paper().commands(st.operating_point.bias_v, st.timing.sample_rate_hz);
        let (plain, _) = run_open_loop(&st, 7, st.operating_point.bias_v, &[], &cmds).unwrap();
        let m = identify(&plain, &settings(Estimator::Auto), name).unwrap();
        let [d, _] = frf_errors(&st, &m);
        println!(
            "  {name:9} plain record ({:?}): {:.3} / {:.3}",
            m.fit.estimator,
            100.0 * d.0,
            100.0 * d.1
        );
    }
    println!("Bouc-Wen, quasi-static record (4 levels x 2 periods of 1 s), DE seed 2");
    println!(
        "(loop fit RMS / max | element vs true, from virgin at 0 V then the input: RMS / max; % of range)"
    );
    for (name, st) in [
        ("reference", StageConfig::reference()),
        ("stage B", stage_b()),
        ("stage C", stage_c()),
    ] {
        let (rec, _) = run_hysteresis(&st, 5, &HysteresisCycle::for_stage(&st)).unwrap();
        let t = std::time::Instant::now();
        let m = identify_hysteresis(&rec, HysteresisSettings::with_seed(2), name, &|_| {}).unwrap();
        let took = t.elapsed().as_secs_f64();
        let truth = stage_element_in_record_units(&st).unwrap();
        let (rms, max) = element_errors_pct(truth, m.params, &rec.u);
        let p = m.params;
        println!(
            "  {name:9} {:.4} / {:.4} | {:.4} / {:.4}   d {:.5} ({:.5}) a1 {:.5} ({:.5}) a2 {:.5} ({:.5}) a3 {:.5} ({:.5}), {took:.2} s",
            m.fit.rms_error_pct,
            m.fit.max_error_pct,
            rms,
            max,
            p.d(),
            truth.d(),
            p.alpha1(),
            truth.alpha1(),
            p.alpha2(),
            truth.alpha2(),
            p.alpha3(),
            truth.alpha3()
        );
    }
}
