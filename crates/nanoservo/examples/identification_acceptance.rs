//! Acceptance figures of the identification (issues 4 and 9): on the reference stage and on
//! the three example stages of `tests/ident.rs`, the model `identify` gives with its default
//! options (orders and delay from the data) against the true small-signal plant, for the
//! protocol's record and for one recorded without the preconditioning sweep, and the
//! identified Bouc-Wen element against the true one.
//!
//! `cargo run --release --example identification_acceptance`

use nanoservo::analysis::discrete_plant;
use nanoservo::ident::*;
use nanoservo::lti::C64;
use nanoservo::stage::StageConfig;
use std::f64::consts::PI;

/// Median (the 50th percentile with the library's interpolation; 0 for no value).
fn median(v: &[f64]) -> f64 {
    nanoservo::analysis::quantile(v, 0.5).unwrap_or(0.0)
}

/// (median, max) relative error (%) of the sampled model against the exact discrete plant,
/// and of `G` against the continuous plant, at the nominal slope, 3000 log-spaced points.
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
    let max = |v: &[f64]| 100.0 * v.iter().cloned().fold(0.0, f64::max);
    [(100.0 * median(&a), max(&a)), (100.0 * median(&b), max(&b))]
}

/// The protocol's rests and sweep, straight after settling (no preconditioning sweep).
fn unconditioned(st: &StageConfig) -> Record {
    let fs = st.timing.sample_rate_hz;
    let bias = st.operating_point.bias_v;
    let lead = vec![bias; (LEAD_IN_S * fs) as usize];
    let rest = vec![bias; (rest_duration_s(st) * fs) as usize];
    let cmds: Vec<f64> = lead
        .iter()
        .chain(&Chirp::paper().commands(bias, fs))
        .chain(&rest)
        .copied()
        .collect();
    run_open_loop(st, 7, bias, &[], &cmds).unwrap().0
}

fn main() {
    let settings = LinearSettings {
        poles: None,
        zeros: None,
        fmin_hz: 10.0,
        fmax_hz: 1500.0,
        delay: DelaySpec::Auto { max: 4 },
        iterations: DEFAULT_ITERATIONS,
        estimator: Estimator::Auto,
    };
    let stages = [
        ("reference", StageConfig::reference()),
        ("stage B", StageConfig::example("stage_b").unwrap()),
        ("stage C", StageConfig::example("stage_c").unwrap()),
        ("stage D", StageConfig::example("stage_d").unwrap()),
    ];
    println!(
        "FRF, default options (orders and delay from the data), 10-1500 Hz, 12 s chirp 0.2 V;"
    );
    println!(
        "relative error in %, median / max against z^-d ZOH(G) exact discrete plant | G continuous"
    );
    for (name, st) in &stages {
        let (rec, _) = run_chirp(st, 7, &Chirp::paper()).unwrap();
        let t = std::time::Instant::now();
        let m = identify(&rec, &settings, name).unwrap();
        let took = t.elapsed().as_secs_f64();
        let [d, c] = frf_errors(st, &m);
        println!(
            "  {name:9} {}/{} d={}: {:.3} / {:.3} | {:.3} / {:.3}   warnings {}, {took:.1} s",
            m.zpk.poles().len(),
            m.zpk.zeros().len(),
            m.delay_samples,
            d.0,
            d.1,
            c.0,
            c.1,
            m.warnings.len()
        );
        let u = identify(&unconditioned(st), &settings, name).unwrap();
        let [d, _] = frf_errors(st, &u);
        let named: Vec<&str> = u
            .warnings
            .iter()
            .map(|w| w.split(':').next().unwrap_or(""))
            .collect();
        println!(
            "  {name:9} unconditioned record: {}/{} d={}: {:.3} / {:.3}   warnings: {}",
            u.zpk.poles().len(),
            u.zpk.zeros().len(),
            u.delay_samples,
            d.0,
            d.1,
            named.join(", ")
        );
    }
    println!("Bouc-Wen, quasi-static record (4 levels x 2 periods of 1 s), DE seed 2");
    println!(
        "(loop fit RMS / max | element vs true, from virgin at 0 V then the input: RMS / max; % of range)"
    );
    for (name, st) in &stages {
        let (rec, _) = run_hysteresis(st, 5, &HysteresisCycle::for_stage(st)).unwrap();
        let t = std::time::Instant::now();
        let m = identify_hysteresis(&rec, HysteresisSettings::with_seed(2), name, &|_| {}).unwrap();
        let took = t.elapsed().as_secs_f64();
        let truth = stage_element_in_record_units(st).unwrap();
        let (rms, max) = element_errors_pct(truth, m.params, &rec.u);
        println!(
            "  {name:9} {:.4} / {:.4} | {:.4} / {:.4}   warnings {}, {took:.2} s",
            m.fit.rms_error_pct,
            m.fit.max_error_pct,
            rms,
            max,
            m.warnings.len()
        );
    }
}
