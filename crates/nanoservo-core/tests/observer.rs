//! The observer's recursions (measurement update, derivatives, prediction, time update, rest)
//! against the same linear algebra written out naively here, on a 3-state observer with
//! arbitrary matrices (nothing in them is special, so a swapped index or sign shows).

use nanoservo_core::smc::observer::{Matrix, Observer, ObserverParams, ObserverVector};

const PHI: [[f64; 3]; 3] = [[0.9, 0.2, -0.1], [-0.3, 0.8, 0.05], [0.1, -0.2, 0.7]];
const GAMMA: [f64; 3] = [0.5, -0.25, 1.5];
const C: [f64; 3] = [1.0, 0.3, -0.2];
const GAIN: [f64; 3] = [0.4, -0.6, 0.2];
const DERIV: [[f64; 3]; 2] = [[1.0, 0.0, 0.5], [0.2, 1.0, -0.7]];
const REST_U: [f64; 3] = [2.0, 0.5, -1.0];
const REST_D: [f64; 3] = [-0.5, 1.5, 0.25];
const DIST: [f64; 3] = [0.1, 0.0, 0.9];

fn params() -> ObserverParams {
    let phi: Vec<f64> = PHI.iter().flatten().copied().collect();
    let deriv: Vec<f64> = DERIV.iter().flatten().copied().collect();
    ObserverParams::new(
        1,
        Matrix {
            rows: 3,
            cols: 3,
            data: &phi,
        },
        &GAMMA,
        &C,
        &GAIN,
        Matrix {
            rows: 2,
            cols: 3,
            data: &deriv,
        },
        &REST_U,
        &REST_D,
        &DIST,
    )
    .unwrap()
}

fn dot(a: &[f64; 3], z: &[f64]) -> f64 {
    a.iter().zip(z).map(|(a, z)| a * z).sum()
}

fn phi_times(z: &[f64]) -> [f64; 3] {
    [dot(&PHI[0], z), dot(&PHI[1], z), dot(&PHI[2], z)]
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.iter()
        .zip(b)
        .all(|(a, b)| (a - b).abs() <= 1e-14 * b.abs().max(1.0))
}

#[test]
fn the_observer_runs_the_recursions_written_out() {
    let p = params();
    assert_eq!((p.dim(), p.order()), (3, 1));
    let mut obs = Observer::new();
    // rest at v̄ = 0.8, y = 1.3: z = r_u v̄ + r_d d with d taking up c z = y
    let (v0, y0) = (0.8, 1.3);
    assert!(obs.settle(&p, v0, y0));
    let d = (y0 - dot(&C, &REST_U) * v0) / dot(&C, &REST_D);
    let mut z: Vec<f64> = (0..3).map(|i| REST_U[i] * v0 + REST_D[i] * d).collect();
    assert!(close(&obs.state()[..3], &z));
    assert!((dot(&C, &z) - y0).abs() < 1e-14);
    assert!((obs.disturbance(&p) - dot(&DIST, &z)).abs() < 1e-14);
    for (k, y) in [1.25, 1.4, 0.9, 1.1].into_iter().enumerate() {
        // measurement update
        let mut corrected: ObserverVector = Default::default();
        obs.correct_into(&p, y, &mut corrected);
        let r = y - dot(&C, &z);
        let zc: Vec<f64> = (0..3).map(|i| z[i] + GAIN[i] * r).collect();
        assert!(close(&corrected[..3], &zc), "k {k}");
        // derivatives now and 0..=3 samples ahead (phi^s z, no input)
        let mut out = [0.0; 2];
        Observer::derivatives(&p, &corrected, &mut out);
        assert!(
            close(&out, &[dot(&DERIV[0], &zc), dot(&DERIV[1], &zc)]),
            "k {k}"
        );
        let mut ahead = zc.clone();
        for steps in 0..=3 {
            let mut bank = [[0.0; 14]; 2];
            Observer::predicted_derivatives(&p, &corrected, steps, &mut bank, &mut out);
            let want = [dot(&DERIV[0], &ahead), dot(&DERIV[1], &ahead)];
            assert!(
                close(&out, &want),
                "k {k} steps {steps}: {out:?} vs {want:?}"
            );
            ahead = phi_times(&ahead).to_vec();
        }
        // time update with the command, pending until committed
        let v = 0.5 - 0.2 * k as f64;
        let before = *obs.state();
        assert!(obs.predict_pending(&p, &corrected, v));
        assert_eq!(obs.state(), &before);
        obs.commit();
        let pz = phi_times(&zc);
        z = (0..3).map(|i| pz[i] + GAMMA[i] * v).collect();
        assert!(close(&obs.state()[..3], &z), "k {k}");
        assert!((obs.disturbance(&p) - dot(&DIST, &z)).abs() < 1e-14);
    }
    // a time update that overflows is refused
    let mut corrected: ObserverVector = Default::default();
    obs.correct_into(&p, 1.0, &mut corrected);
    assert!(!obs.predict_pending(&p, &corrected, f64::MAX));
    // a rest that overflows is refused
    assert!(!obs.settle(&p, f64::INFINITY, 1.0));
    assert!(format!("{obs:?}").starts_with("Observer { z: ["));
}

#[test]
fn observer_matrices_must_fit_together() {
    let phi = [0.0; 9];
    let deriv = [0.0; 6];
    let ok = |rows: usize, n: usize, drows: usize, v: &[f64]| {
        ObserverParams::new(
            n,
            Matrix {
                rows,
                cols: 3,
                data: &phi,
            },
            v,
            &C,
            &GAIN,
            Matrix {
                rows: drows,
                cols: 3,
                data: &deriv,
            },
            &REST_U,
            &REST_D,
            &DIST,
        )
        .is_ok()
    };
    assert!(ok(3, 1, 2, &GAMMA));
    assert!(!ok(2, 1, 2, &GAMMA)); // not square
    assert!(!ok(3, 2, 2, &GAMMA)); // deriv rows != n + 1
    assert!(!ok(3, 1, 2, &GAMMA[..2])); // short vector
    assert!(!ok(3, 1, 2, &[0.0, f64::NAN, 0.0]));
}
