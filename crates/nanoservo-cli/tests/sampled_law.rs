//! The sampled-loop analysis of the sliding-mode laws against the core controllers themselves,
//! and the identities the report states.

use nanoservo::analysis::{LawPlant, LawSensing, SampledLaw, sampled_law, sampled_loop};
use nanoservo::control::smc::{core_design_model, observer, observer_tuning, stage_design};
use nanoservo::control::{AnyController, ControllerKind, LoopBuilder, Params, fotsmc};
use nanoservo::lti::zoh;
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;
use nanoservo_core::smc::manifold::ManifoldParams;
use nanoservo_core::smc::reaching::ReachingKind;
use nanoservo_core::smc::{Fotsmc, FotsmcParams, Lsmc, LsmcParams, Sensing, SmcCoreParams};
use nanoservo_core::{Controller, OperatingPoint, OutputLimits, StepInput};

/// The core controller (its linear regime: `φ2 = 0`, `α = 1e-12`, `k_switch = 0`) closed around
/// the ZOH design model by hand, against the analysis's matrix: the positions agree sample by
/// sample. The hand loop shares nothing with the analysis but the design model's realisation.
fn core_matches_matrix(kind: ControllerKind, n: usize, beta: f64, sensing: LawSensing, comp: bool) {
    let stage = StageConfig::reference();
    let mut params = Params::paper();
    params.proposed.phi2 = 0.0;
    params.proposed.alpha = 1e-12;
    params.lsmc.k_switch = 0.0;
    params.lsmc.k_linear = 820.0;
    let t = stage.sample_period_s();
    let case = SampledLaw {
        controller: kind,
        order: n,
        beta_s: beta,
        plant: LawPlant::DesignModel,
        sensing,
        delay_compensated: comp,
        mode1_shift_pct: 0.0,
    };
    let m = sampled_loop(&params, &stage, &case).unwrap();
    // the controller, built by hand from the core's parts
    let spec = stage_design(&stage, n).unwrap();
    let design = core_design_model(&spec, t).unwrap();
    let sense = match sensing {
        LawSensing::ExactStates => Sensing::Ideal,
        LawSensing::Observer => Sensing::Measured {
            observer: observer(&spec, t, 1, &observer_tuning(&stage, &params.smc)).unwrap(),
            predict_steps: usize::from(comp),
        },
    };
    let limits = OutputLimits::new(-1e12, 1e12).unwrap();
    let core = SmcCoreParams::new(design, limits, sense, 1, None).unwrap();
    let mut ctrl: Box<dyn Controller> = match kind {
        ControllerKind::Fotsmc => {
            let p = &params.proposed;
            let k = p.p.len();
            let man =
                ManifoldParams::new(n, p.alpha, beta, &p.p[k - (n - 1)..], &p.q[k - (n - 1)..])
                    .unwrap();
            let law = fotsmc::reaching_law(
                ReachingKind::FractionalFastFixedTime,
                fotsmc::reaching_params(&params).unwrap(),
                &params.smc,
                t,
            )
            .unwrap();
            Box::new(Fotsmc::new(FotsmcParams::new(core, man, law).unwrap()))
        }
        _ => Box::new(Lsmc::new(LsmcParams::new(core, beta, 820.0, 0.0).unwrap())),
    };
    ctrl.reset(OperatingPoint { y: 0.0, u: 0.0 }).unwrap();
    // the plant: the design model, ZOH, one sample of delay unless perfectly compensated
    let ss = spec.model.realise().unwrap();
    let d = zoh(&ss, t).unwrap().ss;
    let np = ss.order();
    assert_eq!(np, m.plant_states);
    let plant_delay = usize::from(!(comp && sensing == LawSensing::ExactStates));
    let mut x = nalgebra::DVector::from_fn(np, |i, _| 1e-9 * if i % 2 == 0 { 1.0 } else { -0.5 });
    let mut big = nalgebra::DVector::zeros(m.matrix.nrows());
    big.rows_mut(0, np).copy_from(&x);
    let mut u_prev = 0.0;
    let zero = [0.0; 11];
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for _ in 0..120 {
        let y = (&ss.c * &x)[(0, 0)];
        // true derivatives with the input in force at the instant (the core's convention)
        let mut derivs = vec![0.0; n + 1];
        let mut row = ss.c.clone();
        for (k, dk) in derivs.iter_mut().enumerate() {
            *dk = (&row * &x)[(0, 0)];
            if k == n {
                *dk += (&prev_row(&ss, n) * &ss.b)[(0, 0)] * u_prev;
            }
            row = &row * &ss.a;
        }
        let u = ctrl.step(&StepInput {
            reference: &zero,
            y,
            reference_ahead: Some(&zero),
            derivatives: Some(&derivs),
        });
        assert_eq!(ctrl.fault(), None);
        let y_matrix = (&m.position * &big)[(0, 0)];
        worst = worst.max((y - y_matrix).abs());
        scale = scale.max(y.abs());
        let applied = if plant_delay == 0 { u } else { u_prev };
        x = &d.a * &x + &d.b * applied;
        u_prev = u;
        big = &m.matrix * &big;
    }
    assert!(
        worst <= 1e-7 * scale,
        "{kind:?} n {n} {sensing:?} comp {comp}: {worst:e} of {scale:e}"
    );
}

/// `C A^(n-1)`.
fn prev_row(ss: &nanoservo::lti::StateSpace, n: usize) -> nalgebra::DMatrix<f64> {
    let mut row = ss.c.clone();
    for _ in 0..n - 1 {
        row = &row * &ss.a;
    }
    row
}

#[test]
fn the_sampled_loop_matrix_is_the_core_controller() {
    for kind in [ControllerKind::Fotsmc, ControllerKind::Lsmc] {
        for sensing in [LawSensing::ExactStates, LawSensing::Observer] {
            for comp in [true, false] {
                core_matches_matrix(kind, 2, 125e-6, sensing, comp);
            }
        }
    }
    for sensing in [LawSensing::ExactStates, LawSensing::Observer] {
        for comp in [true, false] {
            core_matches_matrix(ControllerKind::Fotsmc, 10, 35e-6, sensing, comp);
        }
    }
}

/// The figures the README states: the printed order-10 law on the 10th-order design model with
/// exact states is stable with the delay compensated (least damped pair near 900 Hz) and
/// unstable with one sample of delay (a growing pair near 8.5 kHz, radius 1.18).
#[test]
fn the_printed_law_samples_on_its_design_model_only_with_the_delay_compensated() {
    let params = Params::paper();
    let stage = StageConfig::reference();
    let case = |comp| SampledLaw {
        controller: ControllerKind::Fotsmc,
        order: 10,
        beta_s: 35e-6,
        plant: LawPlant::DesignModel,
        sensing: LawSensing::ExactStates,
        delay_compensated: comp,
        mode1_shift_pct: 0.0,
    };
    let c = sampled_law(&params, &stage, &case(true)).unwrap();
    assert!(c.stable, "{c:?}");
    let p = c.least_damped[0];
    assert!(
        (p.freq_hz - 900.0).abs() < 10.0 && p.zeta > 0.0 && p.zeta < 0.03,
        "{p:?}"
    );
    let u = sampled_law(&params, &stage, &case(false)).unwrap();
    assert!((u.spectral_radius - 1.1785).abs() < 1e-3, "{u:?}");
    let p = u.least_damped[0];
    assert!(p.zeta < 0.0 && (p.freq_hz - 8500.0).abs() < 100.0, "{p:?}");
    // a first mode 5 % stiffer (the controller designed for the nominal one) loses it; 5 %
    // softer does not
    let shifted = |pct| SampledLaw {
        mode1_shift_pct: pct,
        ..case(true)
    };
    assert!(!sampled_law(&params, &stage, &shifted(5.0)).unwrap().stable);
    assert!(sampled_law(&params, &stage, &shifted(-5.0)).unwrap().stable);
    // the shipped order-2 design with its observer holds on the stage either way, and with the
    // first mode shifted by 20 % both ways
    for (comp, pct) in [(true, 0.0), (false, 0.0), (true, 20.0), (true, -20.0)] {
        let r = sampled_law(
            &params,
            &stage,
            &SampledLaw {
                order: 2,
                beta_s: 125e-6,
                plant: LawPlant::Stage,
                sensing: LawSensing::Observer,
                delay_compensated: comp,
                mode1_shift_pct: pct,
                ..case(true)
            },
        )
        .unwrap();
        assert!(r.stable, "{r:?}");
    }
}

/// Under measured sensing the TDE of eq. (12) is the observer's disturbance estimate one sample
/// old, to rounding (the identity the report states).
#[test]
fn under_measured_sensing_the_tde_is_the_observers_estimate_one_sample_old() {
    let params = Params::paper();
    let stage = StageConfig::reference();
    for kind in [ControllerKind::Fotsmc, ControllerKind::Lsmc] {
        let lp = LoopBuilder::new(kind, &params, &stage).build().unwrap();
        let (mut prev, mut worst, mut scale): (Option<f64>, f64, f64) = (None, 0.0, 0.0);
        let mut steps = 0;
        lp.run_probed(&RunSpec::triangle(&params.reference, 50.0), &mut |_, c| {
            let (tde, obs) = match c {
                AnyController::Fotsmc(f) => (f.disturbance_estimate(), f.observer_disturbance()),
                AnyController::Lsmc(l) => (l.disturbance_estimate(), l.observer_disturbance()),
                _ => unreachable!(),
            };
            if let Some(p) = prev {
                worst = worst.max((tde - p).abs());
                scale = scale.max(tde.abs());
                steps += 1;
            }
            prev = obs;
        })
        .unwrap();
        assert!(steps > 1000 && scale > 0.0);
        assert!(worst <= 1e-9 * scale, "{kind:?}: {worst:e} of {scale:e}");
    }
}
