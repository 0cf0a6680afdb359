//! Criterion benchmarks: one control step per controller on replayed closed-loop inputs, one
//! step of the learned feedforward, and the closed-loop simulation. `cargo bench -p nanoservo` (the same figures as
//! `nanoservo bench`, with criterion's statistics).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nanoservo::control::{ControllerKind, LoopBuilder, Params};
use nanoservo::sim::ReferenceConfig;
use nanoservo::sim::{RunSpec, Shape};
use nanoservo::stage::StageConfig;
use nanoservo_cli::bench;

fn steps(c: &mut Criterion) {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let mut g = c.benchmark_group("control_step");
    for kind in ControllerKind::ALL {
        for &mode in bench::sensing_modes(kind) {
            let (inputs, ctl) = bench::record(
                kind,
                &params,
                &stage,
                mode,
                4,
                ReferenceConfig::DEFAULT_FREQ_HZ,
            )
            .expect("recording run");
            let mut c = bench::fresh(&ctl, &inputs);
            let mut at = 0;
            g.throughput(Throughput::Elements(1000));
            g.bench_function(format!("{}_{}_x1000", kind.name(), mode.name()), |b| {
                b.iter(|| bench::replay(&mut c, &inputs, &mut at, 1000))
            });
        }
    }
    g.finish();
}

/// One learner step (iterative learning and repetitive control designed for the PID at
/// 50 Hz: 400 samples per period, the full-period learning filter) on a synthetic error.
fn learner(c: &mut Criterion) {
    use nanoservo::control::DesignSource;
    use nanoservo::learn;
    use nanoservo_core::learn::{LearnForm, Learner};
    let params = Params::paper();
    let stage = StageConfig::reference();
    let spec = RunSpec::triangle(&params.reference, 50.0);
    let (models, _) = learn::models(
        ControllerKind::Pid,
        &params,
        &stage,
        &DesignSource::default(),
        &spec,
        400,
        10.0,
    )
    .expect("models");
    let mut g = c.benchmark_group("learner_step");
    for (name, form) in [
        ("ilc", LearnForm::Ilc { iterations: 0 }),
        ("rc", LearnForm::Rc),
    ] {
        let d = learn::design(&models, form, 0, 0.5, None, 10.0).expect("design");
        let mut l = Box::new(Learner::new(d.params));
        let mut k = 0u64;
        g.throughput(Throughput::Elements(1000));
        g.bench_function(format!("pid_50hz_{name}_x1000"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for _ in 0..1000 {
                    k += 1;
                    acc += l.step(1e-8 * ((k % 400) as f64 - 200.0));
                }
                acc
            })
        });
    }
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(20);
    let spec = RunSpec {
        shape: Shape::Triangle,
        freq_hz: 50.0,
        amplitude_m: 2e-6,
        warmup_periods: 0,
        measure_periods: 10,
        seed: 1,
        record: false,
    };
    let lp = LoopBuilder::new(ControllerKind::Fotsmc, &params, &stage)
        .build()
        .unwrap();
    g.throughput(Throughput::Elements(4000));
    g.bench_function("fotsmc_measured_4000_samples", |b| {
        b.iter(|| lp.run(&spec).unwrap())
    });
    g.finish();
}

criterion_group!(benches, steps, learner, closed_loop);
criterion_main!(benches);
