//! The measured-sensing observer on a plant that is NOT its model: the whole reference stage
//! (ten modes, amplifier and sensor lags, its hysteresis) under the order-2 design model, fed
//! the command as if the plant were linear. Only the measurement can tell it the rest.

use nanoservo::control::smc::{self, ObserverTuning};
use nanoservo::stage::{StageConfig, VirtualStage};
use nanoservo_core::smc::observer::{MAX_OBSERVER_DIM, Observer};

/// Relative RMS error of the velocity estimate over 0.15 s after a 50 ms start (1.5 % corrected,
/// 10.7 % open loop when this was written), with the
/// observer corrected by the sensor or not.
fn velocity_error(corrected: bool) -> f64 {
    let st = StageConfig::reference();
    let spec = smc::stage_design(&st, 2).unwrap();
    let tuning = ObserverTuning {
        noise_nm: 1.1,
        disturbance_step_nm: 5.0,
        state_step_nm: 0.0,
    };
    let t = st.sample_period_s();
    let obs_p = smc::observer(&spec, t, 1, &tuning).unwrap();
    let mut obs = Observer::new();
    let design = smc::core_design_model(&spec, t).unwrap();
    let mut plant = VirtualStage::new(&st, 3).unwrap();
    plant.enable_derivatives(2).unwrap();
    let u0 = 5.0;
    plant.settle(u0);
    let y0 = plant.sensor_voltage() / st.sensor_v_per_m();
    assert!(obs.settle(&obs_p, design.b0_bar() * u0, y0));
    let ws = spec.time_scale;
    let (mut err2, mut ref2) = (0.0, 0.0);
    let (mut d, mut est) = ([0.0; 3], [0.0; 3]);
    for k in 0..4000 {
        let time = k as f64 * t;
        let y = plant.read_adc() / st.sensor_v_per_m();
        let mut z = [0.0; MAX_OBSERVER_DIM];
        if corrected {
            obs.correct_into(&obs_p, y, &mut z);
        } else {
            z = *obs.state();
        }
        plant.true_derivatives(&mut d);
        Observer::derivatives(&obs_p, &z, &mut est);
        if k > 1000 {
            err2 += (est[1] - d[1] / ws).powi(2);
            ref2 += (d[1] / ws).powi(2);
        }
        // a slow large swing (the hysteresis works) and a faster small one
        let u = u0
            + 2.0 * (2.0 * std::f64::consts::PI * 20.0 * time).sin()
            + 0.1 * (2.0 * std::f64::consts::PI * 530.0 * time).sin();
        assert!(obs.predict_pending(&obs_p, &z, design.b0_bar() * u));
        obs.commit();
        plant.step(u);
    }
    (err2 / ref2).sqrt()
}

#[test]
fn observer_tracks_a_plant_that_is_not_its_model() {
    let with = velocity_error(true);
    let without = velocity_error(false);
    assert!(with < 0.02, "velocity estimate relative RMS error {with}");
    // the sensor is what makes it work: open loop, the hysteresis and the unmodelled modes
    // leave an error several times larger
    assert!(
        without > 4.0 * with,
        "open loop {without} vs corrected {with}"
    );
}
