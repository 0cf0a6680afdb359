//! Loop margins against relations that hold whatever the loop: the gain margin is the factor
//! that puts a closed-loop pole on the unit circle at the phase crossover, and a sample of
//! delay takes `360 f_c T` degrees off the phase margin at an unchanged crossover (the margin
//! is the angle to the critical point, so the relation is checked where it stays positive).

use nanoservo::analysis::{self, LoopReport};
use nanoservo::control::{ControllerKind, Params};
use nanoservo::lti::{C64, StateSpace};
use nanoservo::stage::StageConfig;

fn nominal(stage: &StageConfig, k: &StateSpace) -> LoopReport {
    let (_, slope, _) = stage.hysteresis_slopes();
    analysis::analyse(stage, k, slope).unwrap()
}

/// Closed-loop spectral radius of `g K` on `stage` at the nominal slope.
fn radius_with_gain(stage: &StageConfig, k: &StateSpace, g: f64) -> (f64, Vec<C64>) {
    let (_, slope, _) = stage.hysteresis_slopes();
    let plant = analysis::discrete_plant(stage, slope).unwrap();
    let acl = StateSpace::negative_feedback_matrix(&plant.ss, &k.scaled(g)).unwrap();
    let eig = acl.complex_eigenvalues();
    let rho = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
    (rho, eig.iter().copied().collect())
}

#[test]
fn gain_margin_is_the_gain_that_reaches_the_unit_circle() {
    let (p, st) = (Params::paper(), StageConfig::reference());
    for kind in [ControllerKind::Pid, ControllerKind::Ppfi] {
        let k = kind.spec().feedback(&p, &st).unwrap().unwrap();
        let r = nominal(&st, &k);
        let gm = 10f64.powf(r.gain_margin_db.unwrap() / 20.0);
        let (below, _) = radius_with_gain(&st, &k, 0.995 * gm);
        let (above, eig) = radius_with_gain(&st, &k, 1.005 * gm);
        assert!(below < 1.0 && above > 1.0, "{kind:?}: {below} {above}");
        // the pole that leaves the unit circle sits at the phase-crossover frequency
        let t = st.sample_period_s();
        let f = eig
            .iter()
            .filter(|z| z.norm() > 1.0 && z.im > 0.0)
            .map(|z| z.arg() / (2.0 * std::f64::consts::PI * t))
            .fold(f64::NAN, f64::max);
        let f_gm = r.gain_margin_hz.unwrap();
        assert!(
            (f / f_gm - 1.0).abs() < 0.01,
            "{kind:?}: {f} Hz vs {f_gm} Hz"
        );
    }
}

#[test]
fn one_sample_of_delay_costs_360_fc_t_degrees_of_phase_margin() {
    let (p, st) = (Params::paper(), StageConfig::reference());
    let early = st
        .clone()
        .with("the test's stage", |early| {
            early.timing.computational_delay_samples -= 1;
        })
        .unwrap();
    let t = st.sample_period_s();
    // (the PPF+I loop has several gain crossovers, and the smallest margin moves between them)
    for kind in [ControllerKind::Pid, ControllerKind::NotchPid] {
        let k = kind.spec().feedback(&p, &st).unwrap().unwrap();
        let (a, b) = (nominal(&early, &k), nominal(&st, &k));
        let fc = a.phase_margin_hz.unwrap();
        assert!(
            (b.phase_margin_hz.unwrap() / fc - 1.0).abs() < 1e-6,
            "{kind:?}"
        );
        let lost = a.phase_margin_deg.unwrap() - b.phase_margin_deg.unwrap();
        let want = 360.0 * fc * t;
        assert!(
            (lost - want).abs() < 1e-6 * want,
            "{kind:?}: {lost} vs {want}"
        );
        // and margins in degrees, not radians: the printed PID is near 10 degrees
        if kind == ControllerKind::Pid {
            assert!((b.phase_margin_deg.unwrap() - 10.16).abs() < 0.05, "{b:?}");
        }
    }
}
