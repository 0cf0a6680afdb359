//! The learned feedforward: convergence against the analytic contraction, robustness to a
//! moving first mode with the nominal design, the acceptance figures, allocation-free steps,
//! the fault contract, and refusals.

use crate::alloc_counter::allocations;
use crate::run_cli;
use nanoservo::analysis::discrete_plant;
use nanoservo::control::{
    ControllerKind, DesignSource, LoopBuilder, Params, SensingMode, output_limits,
};
use nanoservo::learn::{self, LearnKind, LearnSpec, process_sensitivity};
use nanoservo::lti::C64;
use nanoservo::sim::{self, RunSpec};
use nanoservo::stage::StageConfig;
use nanoservo_core::learn::{LearnForm, Learned};
use nanoservo_core::{Controller, Fault, OperatingPoint, StepInput};
use std::f64::consts::PI;

/// The reference stage made linear and clean: hysteresis negligible (slope `d - α1` kept),
/// no sensor noise, 24-bit converters.
fn linear_twin() -> StageConfig {
    StageConfig::reference()
        .with("the test's stage", |s| {
            let h = &mut s.hysteresis;
            h.d_um_per_v -= h.alpha1_um_per_v;
            h.alpha1_um_per_v = 1e-9;
            s.sensor.noise_rms_nm = 0.0;
            s.dac.bits = 24;
            s.adc.bits = 24;
        })
        .unwrap()
}

fn dft(x: &[f64], m: usize) -> C64 {
    let n = x.len();
    x.iter()
        .enumerate()
        .fold(C64::new(0.0, 0.0), |acc, (k, v)| {
            let w = -2.0 * PI * ((m * k) % n) as f64 / n as f64;
            acc + C64::new(w.cos(), w.sin()) * *v
        })
}

/// On a linear plant (the PID on the linear twin), iterative learning with one model, gain
/// 0.3 and the Q-filter at 1.5 kHz, against the analytic loop (`discrete_plant`, the PID's
/// `K(z)`, the realised filters' responses): at each bin the error tends to
/// `E_inf = (1 - Q) E_0 / (1 - Q + Q L P_cl)` (exact: at the fixed point nothing changes
/// between trials), and `E_j - E_inf` contracts by `ρ = |Q (1 - L P_cl)|` per iteration, the
/// design's reported contraction, 0.7 where `Q = 1` (up to the trial boundary, where the loop
/// still carries the previous trial's feedforward).
#[test]
fn linear_plant_converges_at_the_analytic_contraction() {
    let (p, st) = (Params::paper(), linear_twin());
    let (f0, n, iters) = (50.0, 400, 60u32);
    let spec = RunSpec {
        record: true,
        ..RunSpec::triangle(&p.reference, f0)
    };
    let (models, src) = learn::models(
        ControllerKind::Pid,
        &p,
        &st,
        &DesignSource::default(),
        &spec,
        n,
        0.0,
    )
    .unwrap();
    assert_eq!((models.len(), src), (1, learn::ModelSource::Analytic));
    let form = LearnForm::Ilc { iterations: 0 };
    let d = learn::design(&models, form, 6, 0.3, Some(1500.0), 10.0).unwrap();
    let lp = LoopBuilder::new(ControllerKind::Pid, &p, &st)
        .build()
        .unwrap();
    let mut plant = lp.plant.instantiate(1).unwrap();
    let limits = output_limits(&st).unwrap();
    let mut c = Box::new(Learned::new(lp.controller.clone(), d.params, limits));
    let run = RunSpec {
        warmup_periods: 6 + iters,
        ..spec.clone()
    };
    let tr = sim::simulate(&mut plant, c.as_mut(), &run, &mut |_, _| {})
        .unwrap()
        .trace
        .unwrap();
    let period = |j: usize| &tr.e[(6 + j) * n..(7 + j) * n];
    let plant_z = discrete_plant(&st, st.hysteresis_slopes().1).unwrap();
    let k = ControllerKind::Pid
        .spec()
        .feedback(&p, &st)
        .unwrap()
        .unwrap();
    let q = d.params.q_filter();
    let (mut dist, mut worst_fixed, mut rho_max) = (vec![0.0; 13], 0.0f64, 0.0f64);
    for m in 1..=60 {
        let w = 2.0 * PI * m as f64 / n as f64;
        let z = C64::new(w.cos(), w.sin());
        let pz = plant_z.ss.eval(z).unwrap();
        let pcl = pz / (1.0 + k.eval(z).unwrap() * pz) / st.sensor_v_per_m();
        let qm = q.response(w).0;
        let (lr, li) = d.l.response(w);
        let ql = qm * C64::new(lr, li);
        rho_max = rho_max.max((qm - ql * pcl).norm());
        let e0 = dft(period(0), m);
        let einf = (1.0 - qm) * e0 / (1.0 - qm + ql * pcl);
        // the fixed point, to 0.3 % of the error without learning
        let fixed = (dft(period(iters as usize), m) - einf).norm() / e0.norm().max(1e-9 * n as f64);
        worst_fixed = worst_fixed.max(fixed);
        for (j, v) in dist.iter_mut().enumerate() {
            *v += (dft(period(j), m) - einf).norm_sqr();
        }
    }
    assert!(worst_fixed < 2e-3, "fixed point off by {worst_fixed}");
    assert!(
        (rho_max - d.convergence.max_nominal).abs() < 1e-9,
        "{rho_max}"
    );
    assert!((rho_max - 0.7).abs() < 2e-3, "{rho_max}");
    let rate = (dist[12] / dist[4]).sqrt().powf(1.0 / 8.0);
    assert!(
        (rate - rho_max).abs() < 0.01,
        "measured {rate} vs analytic {rho_max}"
    );
}

/// The twin identification of `P_cl` (one bin at a time, on the simulated loop) agrees with
/// the analytic `P / (1 + K P)` on a linear stage: the identification the sliding-mode
/// controllers rely on is checked where an independent answer exists.
#[test]
fn simulated_identification_matches_the_analytic_loop() {
    let (p, st) = (Params::paper(), linear_twin());
    let n = 200;
    let lp = LoopBuilder::new(ControllerKind::Pid, &p, &st)
        .build()
        .unwrap();
    let spec = RunSpec::triangle(&p.reference, 100.0);
    let sim = process_sensitivity::simulated(&lp, &spec, n, 60).unwrap();
    let k = ControllerKind::Pid
        .spec()
        .feedback(&p, &st)
        .unwrap()
        .unwrap();
    let ana = process_sensitivity::analytic(&st, &k, st.hysteresis_slopes().1, n, 60).unwrap();
    let worst = (1..=60)
        .map(|m| (sim.at(m).unwrap() / ana.at(m).unwrap() - 1.0).norm())
        .fold(0.0, f64::max);
    assert!(worst < 2e-3, "{worst}");
}

/// Why the nominal inverse survives the moving first mode with the PID: in closed loop the
/// mode is flat, so `P_cl` at 700 Hz moves by at most 26 % and 0.2° for a ±10 % shift, while
/// the open-loop stage drops to a quarter and turns by up to 155°; the loops disagree instead
/// at the PID's own closed-loop resonance, where `P_cl` grows 3.9-fold at 1.5 kHz for +10 %.
#[test]
fn closed_loop_flattens_the_moving_mode() {
    let (p, st) = (Params::paper(), StageConfig::reference());
    let k = ControllerKind::Pid
        .spec()
        .feedback(&p, &st)
        .unwrap()
        .unwrap();
    let at = |s: &StageConfig, f: f64| {
        let w = 2.0 * PI * f / 20_000.0;
        let z = C64::new(w.cos(), w.sin());
        let pz = discrete_plant(s, s.hysteresis_slopes().1)
            .unwrap()
            .ss
            .eval(z)
            .unwrap();
        (pz, pz / (1.0 + k.eval(z).unwrap() * pz))
    };
    let (open0, closed0) = at(&st, 700.0);
    let mut worst_open_turn = 0.0f64;
    for shift in [-10.0, 10.0] {
        let (open, closed) = at(&st.with_mode1_shift(shift).unwrap(), 700.0);
        let (ro, rc) = (open / open0, closed / closed0);
        assert!(
            (rc.norm() - 1.0).abs() < 0.26 && rc.arg().abs().to_degrees() < 0.25,
            "{rc}"
        );
        assert!(ro.norm() < 0.26, "{ro}");
        worst_open_turn = worst_open_turn.max(ro.arg().abs().to_degrees());
    }
    assert!(worst_open_turn > 150.0, "{worst_open_turn}");
    let (_, c0) = at(&st, 1500.0);
    let (_, c1) = at(&st.with_mode1_shift(10.0).unwrap(), 1500.0);
    assert!(
        ((c1 / c0).norm() - 3.89).abs() < 0.01,
        "{}",
        (c1 / c0).norm()
    );
}

/// `kind` with learning `ls`, designed for the reference stage and run on it with its first
/// mode shifted by `shift` %, tracking `spec`.
fn learn_run(
    kind: ControllerKind,
    spec: &RunSpec,
    ls: &LearnSpec,
    shift: f64,
) -> learn::LearnOutcome {
    let (p, base) = (Params::paper(), StageConfig::reference());
    let plant = base.with_mode1_shift(shift).unwrap();
    let source = DesignSource::default();
    learn::run(
        kind,
        &p,
        &plant,
        &base,
        &source,
        SensingMode::Measured,
        spec,
        ls,
    )
    .unwrap()
}

/// ILC with `iterations` on the paper's triangle at `f`.
fn learned(kind: ControllerKind, f: f64, shift: f64, iterations: u32) -> learn::LearnOutcome {
    let ls = LearnSpec {
        iterations,
        ..LearnSpec::new(LearnKind::Ilc)
    };
    learn_run(
        kind,
        &RunSpec::triangle(&Params::paper().reference, f),
        &ls,
        shift,
    )
}

fn without_learning(kind: ControllerKind, f: f64, shift: f64) -> f64 {
    let (p, base) = (Params::paper(), StageConfig::reference());
    let plant = base.with_mode1_shift(shift).unwrap();
    let lp = LoopBuilder::new(kind, &p, &plant)
        .design_stage(&base)
        .build()
        .unwrap();
    lp.run(&RunSpec::triangle(&p.reference, f))
        .unwrap()
        .metrics
        .max_pct
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The acceptance, measured sensing on the reference stage, 30 iterations: with the
/// proposed controller and with the PID, 100 Hz MAX <= 1 % and RMS <= 0.2 %, 50 Hz MAX
/// <= 0.5 % (learning up to 6 kHz, past the 716 Hz mode, inverting the closed loop there).
#[test]
fn acceptance_with_the_proposed_controller_and_the_pid() {
    for kind in [ControllerKind::Fotsmc, ControllerKind::Pid] {
        let o = learned(kind, 100.0, 0.0, 30);
        let m = o.run.metrics;
        assert!(
            m.max_pct <= 1.0 && m.rms_pct <= 0.2,
            "{kind:?} 100 Hz: {m:?}"
        );
        assert_eq!(o.iterations.len(), 31);
        assert!(
            o.design.q_bandwidth_hz >= 2200.0,
            "{}",
            o.design.q_bandwidth_hz
        );
        let o = learned(kind, 50.0, 0.0, 30);
        assert!(
            o.run.metrics.max_pct <= 0.5,
            "{kind:?} 50 Hz: {:?}",
            o.run.metrics
        );
    }
}

/// With the first mode moved by -10 % and +10 % and the learner designed for the nominal
/// stage: over 200 iterations the error does not grow (the median of iterations 151-200 is
/// within 25 % of that of 21-50: the proposed controller has sporadic non-repeating bursts
/// of its own, so single periods are not the measure), and the 100 Hz MAX after the last
/// iteration is at least twice lower than without learning.
#[test]
fn nominal_design_survives_the_first_mode_moving() {
    for kind in [ControllerKind::Pid, ControllerKind::Fotsmc] {
        for shift in [-10.0, 10.0] {
            let o = learned(kind, 100.0, shift, 200);
            let per: Vec<f64> = o.iterations.iter().map(|s| s.max_pct).collect();
            assert_eq!(per.len(), 201);
            let (early, late) = (median(&per[21..=50]), median(&per[151..=200]));
            assert!(late <= 1.25 * early, "{kind:?} {shift}: {early} -> {late}");
            let before = without_learning(kind, 100.0, shift);
            let after = o.run.metrics.max_pct;
            assert!(
                2.0 * after <= before,
                "{kind:?} {shift}: {after} vs {before}"
            );
            assert!(o.design.convergence.max_worst < 1.0);
        }
    }
}

/// Repetitive control learns the same scan without a trial structure.
#[test]
fn repetitive_control_learns_the_scan() {
    let spec = RunSpec::triangle(&Params::paper().reference, 100.0);
    let o = learn_run(
        ControllerKind::Pid,
        &spec,
        &LearnSpec::new(LearnKind::Rc),
        0.0,
    );
    let m = o.run.metrics;
    assert!(m.max_pct < 0.1 * o.iterations[0].max_pct, "{m:?}");
}

/// The per-iteration figures are eq. (58) over each period of the run.
#[test]
fn per_iteration_errors_are_the_periods_of_the_run() {
    let spec = RunSpec {
        record: true,
        ..RunSpec::triangle(&Params::paper().reference, 100.0)
    };
    let ls = LearnSpec {
        iterations: 5,
        ..LearnSpec::new(LearnKind::Ilc)
    };
    let o = learn_run(ControllerKind::Pid, &spec, &ls, 0.0);
    let tr = o.run.trace.as_ref().unwrap();
    let n = 200;
    for (j, s) in o.iterations.iter().enumerate() {
        let e = &tr.e[(6 + j) * n..(7 + j) * n];
        let max = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            (s.max_pct - 100.0 * max / 4e-6).abs() < 1e-9,
            "iteration {j}"
        );
    }
    assert_eq!(o.run.samples, (6 + 5 + 4) * n as u64);
}

/// A learned loop's step allocates nothing, through trial boundaries (iterative learning
/// swapping banks) and the repetitive ring.
#[test]
fn learned_steps_do_not_allocate() {
    let (p, st) = (Params::paper(), StageConfig::reference());
    let n = 200;
    let spec = RunSpec::triangle(&p.reference, 100.0);
    for (kind, form) in [
        (ControllerKind::Pid, LearnForm::Ilc { iterations: 2 }),
        (ControllerKind::Fotsmc, LearnForm::Rc),
    ] {
        let (models, _) =
            learn::models(kind, &p, &st, &DesignSource::default(), &spec, n, 0.0).unwrap();
        let d = learn::design(&models, form, 1, 0.5, None, 10.0).unwrap();
        let lp = LoopBuilder::new(kind, &p, &st).build().unwrap();
        let mut c = Box::new(Learned::new(
            lp.controller.clone(),
            d.params,
            output_limits(&st).unwrap(),
        ));
        c.reset(OperatingPoint { y: 1.4e-5, u: 5.0 }).unwrap();
        let mut r = [0.0; 11];
        let before = allocations();
        let mut acc = 0.0;
        for k in 0..6 * n {
            let ph = 2.0 * PI * k as f64 / n as f64;
            r[0] = 1.4e-5 + 1e-6 * ph.sin();
            r[1] = 1e-6 * 2.0 * PI * 100.0 * ph.cos();
            let y = r[0] + 2e-8 * (ph + 0.3).sin();
            acc += c.step(&StepInput {
                reference: &r,
                y,
                reference_ahead: Some(&r),
                derivatives: None,
            });
        }
        assert_eq!(allocations() - before, 0, "{kind:?}");
        assert!(acc.is_finite());
        assert_eq!(c.learner().iteration(), Some(5), "{kind:?}");
    }
}

/// A non-finite measurement holds the command, latches, and leaves the learner as it was;
/// reset clears it.
#[test]
fn learned_loop_holds_and_latches_on_a_bad_sample() {
    let (p, st) = (Params::paper(), StageConfig::reference());
    let spec = RunSpec::triangle(&p.reference, 100.0);
    let (models, _) = learn::models(
        ControllerKind::Pid,
        &p,
        &st,
        &DesignSource::default(),
        &spec,
        200,
        0.0,
    )
    .unwrap();
    let d = learn::design(
        &models,
        LearnForm::Ilc { iterations: 0 },
        0,
        0.5,
        None,
        10.0,
    )
    .unwrap();
    let lp = LoopBuilder::new(ControllerKind::Pid, &p, &st)
        .build()
        .unwrap();
    let mut c = Box::new(Learned::new(
        lp.controller.clone(),
        d.params,
        output_limits(&st).unwrap(),
    ));
    c.reset(OperatingPoint { y: 1.4e-5, u: 5.0 }).unwrap();
    let r = [1.4e-5; 1];
    let mut last = 0.0;
    for k in 0..450 {
        last = c.step(&StepInput::new(&r, 1.4e-5 + 1e-8 * (k as f64 * 0.1).sin()));
    }
    let (it, stats) = (c.learner().iteration(), c.learner().last_period());
    for y in [f64::NAN, 1.4e-5] {
        assert_eq!(c.step(&StepInput::new(&r, y)), last);
        assert_eq!(c.fault(), Some(Fault::BadInput));
        assert_eq!(
            (c.learner().iteration(), c.learner().last_period()),
            (it, stats)
        );
    }
    c.reset(OperatingPoint { y: 1.4e-5, u: 5.0 }).unwrap();
    assert_eq!(c.fault(), None);
    assert_eq!(c.step(&StepInput::new(&r, 1.4e-5)), 5.0);
}

#[test]
fn cli_reports_learning_and_refuses_what_cannot_hold() {
    let (code, out, err) = run_cli(&[
        "track",
        "--controller",
        "pid",
        "--freq",
        "100",
        "--learn",
        "ilc",
        "--iterations",
        "5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let per = v["learning"]["max_pct_per_iteration"].as_array().unwrap();
    assert_eq!(per.len(), 6);
    assert!(per.iter().all(|x| x.as_f64().unwrap().is_finite()));
    assert!(v["max_pct"].as_f64().unwrap() < per[0].as_f64().unwrap());
    assert!(
        v["learning"]["u_max_v"].as_f64().unwrap() > v["learning"]["u_min_v"].as_f64().unwrap()
    );
    let (_, plain, _) = run_cli(&["track", "--controller", "pid", "--freq", "100", "--json"]);
    assert!(
        serde_json::from_str::<serde_json::Value>(&plain)
            .unwrap()
            .get("learning")
            .is_none()
    );
    for (extra, flag, why) in [
        (&["--freq", "30"][..], "--freq", "whole number of samples"),
        (
            &["--freq", "100", "--learn-gain", "2.5"],
            "--learn-gain",
            "(0, 2)",
        ),
        (
            &["--freq", "100", "--iterations", "0"],
            "--iterations",
            "1..=",
        ),
        (
            &["--freq", "100", "--q-bandwidth", "6500"],
            "--q-bandwidth",
            "6000 Hz",
        ),
        (
            &[
                "--freq",
                "100",
                "--learn-gain",
                "1.9",
                "--q-bandwidth",
                "6000",
            ],
            "--q-bandwidth",
            "monotone-convergence condition",
        ),
    ] {
        let mut args = vec!["track", "--controller", "pid", "--learn", "ilc"];
        args.extend_from_slice(extra);
        let (code, _, err) = run_cli(&args);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(err.contains(flag) && err.contains(why), "{extra:?}: {err}");
    }
    let (code, _, err) = run_cli(&[
        "track",
        "--controller",
        "fotsmc",
        "--freq",
        "100",
        "--learn",
        "rc",
        "--sensing",
        "ideal",
    ]);
    assert!(code == 1 && err.contains("--sensing"), "{err}");
    let (code, _, _) = run_cli(&[
        "track",
        "--controller",
        "pid",
        "--freq",
        "100",
        "--iterations",
        "3",
    ]);
    assert_eq!(code, 2, "--iterations needs --learn");
}

/// The Q-filter is zero-phase, 1/2 at its bandwidth, never above 1, 1 at DC to 1e-3 and below
/// 1e-3 past its transition (half the bandwidth wide, or what 255 taps allow).
#[test]
fn q_filter_is_what_it_says() {
    use nanoservo::learn::{q_filter, zero_phase_response};
    for (fc, fs) in [(6000.0, 20_000.0), (1500.0, 20_000.0), (300.0, 20_000.0)] {
        let q = q_filter(fc, fs).unwrap();
        let at = |f: f64| zero_phase_response(&q, 2.0 * PI * f / fs);
        let (_, im) = q.response(2.0 * PI * 0.37 * fc / fs);
        assert!(im.abs() < 1e-12, "zero phase");
        assert!((at(fc) - 0.5).abs() < 0.01, "{fc}: Q(fc) = {}", at(fc));
        assert!((at(0.0) - 1.0).abs() < 1e-3, "{fc}");
        let peak = (0..4000)
            .map(|i| at(0.5 * fs * i as f64 / 4000.0))
            .fold(0.0, f64::max);
        assert!(peak <= 1.0 + 1e-12, "{fc}: {peak}");
        // Blackman: the transition is 5.5 / taps cycles per sample wide, about fc; half the
        // bandwidth unless the 255 taps cannot make it that narrow
        let width = (0.5 * fc).max(5.5 * fs / 255.0);
        let stop = (fc + 0.55 * width).min(0.5 * fs);
        let beyond = (0..=100)
            .map(|i| at(stop + (0.5 * fs - stop) * i as f64 / 100.0).abs())
            .fold(0.0, f64::max);
        assert!(beyond < 1e-3, "{fc}: {beyond} beyond {stop} Hz");
    }
}
