//! An identified model file against the stage its record came from (a virtual stage, so the
//! truth is known): the model's whole sampled response, `e^{-jωTd} ZOH G(jω)` with the delay it
//! states, against the stage's exact discrete plant (ZOH of the small-signal chain at the
//! centred hysteresis slope with the stage's loop delay) on 2000 log-spaced points of the
//! model's band; relative error in %.
//!
//! `cargo run --release --example model_vs_stage -- MODEL.toml STAGE.toml`

use nanoservo::analysis::discrete_plant;
use nanoservo::ident::sampling_factor;
use nanoservo::model::ModelFile;
use nanoservo::stage::StageConfig;
use std::path::Path;

/// Median (the 50th percentile with the library's interpolation; 0 for no value).
fn median(v: &[f64]) -> f64 {
    nanoservo::analysis::quantile(v, 0.5).unwrap_or(0.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, stage] = args.as_slice() else {
        eprintln!("usage: model_vs_stage MODEL.toml STAGE.toml");
        std::process::exit(2);
    };
    let m = ModelFile::from_file(Path::new(model)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let st = StageConfig::from_file(Path::new(stage)).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let truth = discrete_plant(&st, st.hysteresis_slopes().1).expect("a strictly proper plant");
    let g = m.zpk();
    let (lo, hi) = (m.fmin_hz, m.fmax_hz);
    let e: Vec<f64> = (0..2000)
        .map(|i| {
            let f = lo * (hi / lo).powf(i as f64 / 1999.0);
            let t = truth.freq_response_hz(f).expect("finite");
            let model =
                g.freq_response_hz(f) * sampling_factor(f, m.sample_rate_hz, m.delay_samples);
            (model - t).norm() / t.norm()
        })
        .collect();
    println!(
        "{model}: {} poles, {} zeros, delay {} sample(s) (stage: {} sample(s)); against {stage} \
         over {lo}-{hi} Hz: median {:.3} %, max {:.3} %",
        m.poles.len(),
        m.zeros.len(),
        m.delay_samples,
        st.timing.computational_delay_samples,
        100.0 * median(&e),
        100.0 * e.iter().cloned().fold(0.0, f64::max)
    );
}
