use nanoservo::control::{ControllerKind, DesignSource, LoopBuilder, Params, output_limits};
use nanoservo::learn::{self, design};
use nanoservo::lti::C64;
use nanoservo::sim::{RunSpec, simulate};
use nanoservo::stage::StageConfig;
use nanoservo_core::learn::{LearnForm, Learned};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let kind = ControllerKind::from_name(&a[1]).unwrap();
    let f: f64 = a[2].parse().unwrap();
    let gain: f64 = a[3].parse().unwrap();
    let qbw: Option<f64> = a.get(4).and_then(|v| v.parse().ok());
    let params = Params::paper();
    let mut base = StageConfig::reference();
    base.hysteresis.alpha1_um_per_v = 1e-7;
    base.hysteresis.d_um_per_v = 0.135;
    base.sensor.noise_rms_nm = 0.0;
    base.adc.bits = 24;
    base.dac.bits = 24;
    let n = (20000.0 / f) as usize;
    let spec = RunSpec {
        record: true,
        warmup_periods: 6 + 12,
        ..RunSpec::triangle(&params.reference, f)
    };
    let (models, _) = learn::models(
        kind,
        &params,
        &base,
        &DesignSource::default(),
        &spec,
        n,
        0.0,
    )
    .unwrap();
    let d = design::design(
        &models,
        LearnForm::Ilc { iterations: 0 },
        6,
        gain,
        qbw,
        10.0,
    )
    .unwrap();
    println!(
        "fq {} rho_nom {:.3}",
        d.q_bandwidth_hz, d.convergence.max_nominal
    );
    if std::env::var("CMP").is_ok() {
        let lp = LoopBuilder::new(kind, &params, &base).build().unwrap();
        let sim = learn::process_sensitivity::simulated(
            &lp,
            &RunSpec::triangle(&params.reference, f),
            n,
            60,
        )
        .unwrap();
        for m in 1..=60 {
            let r = sim.values[m - 1] / models[0].p.values[m - 1];
            if m % 3 == 1 {
                println!(
                    "bin {m} {:.0} Hz sim/analytic {:.4} {:.2} deg",
                    sim.bin_hz(m),
                    r.norm(),
                    r.arg().to_degrees()
                );
            }
        }
        return;
    }
    let lp = LoopBuilder::new(kind, &params, &base).build().unwrap();
    let mut plant = lp.plant.instantiate(1).unwrap();
    let mut c = Box::new(Learned::new(
        lp.controller.clone(),
        d.params,
        output_limits(&base).unwrap(),
    ));
    let out = simulate(&mut plant, c.as_mut(), &spec, &mut |_, _| {}).unwrap();
    let tr = out.trace.unwrap();
    for m in [1usize, 3, 5, 7, 11, 13, 15, 21, 31] {
        let p = models[0].p.values[m - 1];
        let r = d.convergence.rho_nominal[m - 1];
        print!("bin {m:3} rho {r:.3} |E_j|: ");
        for j in 0..12 {
            let s = (6 + j) * n;
            let mut acc = C64::new(0.0, 0.0);
            for k in 0..n {
                let w = -2.0 * std::f64::consts::PI * (m * k) as f64 / n as f64;
                acc += C64::new(w.cos(), w.sin()) * tr.e[s + k];
            }
            print!("{:.2e} ", acc.norm() / n as f64 * 2.0);
        }
        let _ = p;
        println!();
    }
}
