use nanoservo::control::{ControllerKind, DesignSource, Params, SensingMode};
use nanoservo::learn::{self, LearnKind, LearnSpec};
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let kind = ControllerKind::from_name(&a[1]).unwrap();
    let f: f64 = a[2].parse().unwrap();
    let gain: f64 = a.get(3).map_or(0.5, |v| v.parse().unwrap());
    let qbw: Option<f64> = a.get(4).and_then(|v| v.parse().ok());
    let shift: f64 = a.get(5).map_or(0.0, |v| v.parse().unwrap());
    let iters: u32 = a.get(6).map_or(30, |v| v.parse().unwrap());
    let kindl = if a.get(7).map(|s| s.as_str()) == Some("rc") {
        LearnKind::Rc
    } else {
        LearnKind::Ilc
    };
    let params = Params::paper();
    let mut base = StageConfig::reference();
    if std::env::var("NOHYST").is_ok() {
        base.hysteresis.alpha1_um_per_v = 1e-7;
        base.hysteresis.d_um_per_v = 0.135;
    }
    if std::env::var("NONOISE").is_ok() {
        base.sensor.noise_rms_nm = 0.0;
        base.adc.bits = 24;
        base.dac.bits = 24;
    }
    let stage = base.with_mode1_shift(shift).unwrap();
    let spec = RunSpec::triangle(&params.reference, f);
    let mut ls = LearnSpec::new(kindl);
    ls.gain = gain;
    ls.q_bandwidth_hz = qbw;
    ls.iterations = iters;
    let t0 = std::time::Instant::now();
    match learn::run(
        kind,
        &params,
        &stage,
        &base,
        &DesignSource::default(),
        SensingMode::Measured,
        &spec,
        &ls,
    ) {
        Ok(o) => {
            let d = &o.design;
            println!(
                "{:?} f={f} fq={} auto={} lead={} taps={} rho_nom={:.3} rho_worst={:.3} at {:.0} Hz ({}) src={:?} t={:.2}s",
                kind,
                d.q_bandwidth_hz,
                d.q_bandwidth_auto,
                d.lead_samples,
                d.l.taps().len(),
                d.convergence.max_nominal,
                d.convergence.max_worst,
                d.convergence.worst_hz,
                d.convergence.worst_model,
                o.model_source,
                t0.elapsed().as_secs_f64()
            );
            let it: Vec<String> = o
                .iterations
                .iter()
                .map(|s| format!("{:.3}", s.max_pct))
                .collect();
            println!("  max/iter: {}", it.join(" "));
            let it: Vec<String> = o
                .iterations
                .iter()
                .map(|s| format!("{:.3}", s.rms_pct))
                .collect();
            println!("  rms/iter: {}", it.join(" "));
            println!(
                "  final MAX {:.3} RMS {:.3}  u [{:.3},{:.3}] fpeak {:.3}",
                o.run.metrics.max_pct,
                o.run.metrics.rms_pct,
                o.command_range_v.0,
                o.command_range_v.1,
                o.peak_feedforward_v
            );
        }
        Err(e) => println!("{kind:?} {f}: error {e}"),
    }
}
