//! LTI modelling against analytic results.
//!
//! Tolerance tiers (as in python-control's tests): 1e-13 for closed forms evaluated directly,
//! 1e-12 for eigenvalue maps through the matrix exponential, 1e-9 for frequency responses of
//! 10th-order realisations (condition of `sI - A` near lightly damped poles).

use nalgebra::DMatrix;
use nanoservo::lti::{C64, Modal, Section, StateSpace, Zpk, foh_blocks, zoh};
use std::f64::consts::PI;

const T: f64 = 5e-5; // 20 kHz

/// A 10th-order, lightly damped stage-like model: five pole pairs (716 Hz first), two zero pairs.
pub fn tenth_order() -> Zpk {
    let w = |f: f64| 2.0 * PI * f;
    let mut poles = Vec::new();
    for &(f, z) in &[
        (716.0, 0.01),
        (2150.0, 0.02),
        (3900.0, 0.015),
        (6500.0, 0.05),
        (9200.0, 0.08),
    ] {
        poles.extend(Zpk::pair(w(f), z));
    }
    let mut zeros = Vec::new();
    for &(f, z) in &[(1900.0, 0.03), (4300.0, 0.02)] {
        zeros.extend(Zpk::pair(w(f), z));
    }
    Zpk::with_dc_gain(zeros, poles, 0.7).unwrap()
}

fn rel(a: C64, b: C64) -> f64 {
    (a - b).norm() / b.norm()
}

/// Match each expected root to its nearest computed root; worst relative error.
fn match_roots(computed: &[C64], expected: &[C64]) -> f64 {
    assert_eq!(computed.len(), expected.len());
    let mut left: Vec<C64> = computed.to_vec();
    let mut worst: f64 = 0.0;
    for &e in expected {
        let (k, _) = left
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - e).norm().total_cmp(&(b.1 - e).norm()))
            .unwrap();
        worst = worst.max(rel(left[k], e));
        left.swap_remove(k);
    }
    worst
}

#[test]
fn zoh_of_double_integrator_is_exact() {
    let ss = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let t = 1e-3;
    let d = zoh(&ss, t).unwrap();
    let ad = DMatrix::from_row_slice(2, 2, &[1.0, t, 0.0, 1.0]);
    let bd = DMatrix::from_row_slice(2, 1, &[t * t / 2.0, t]);
    assert!((&d.ss.a - ad).amax() < 1e-15);
    assert!((&d.ss.b - bd).amax() < 1e-18);
}

#[test]
fn foh_of_integrator_integrates_a_ramp_exactly() {
    // x' = u, u linear from u0 to u1 over h: x(h) = x0 + h (u0 + u1)/2
    let a = DMatrix::zeros(1, 1);
    let b = DMatrix::from_element(1, 1, 1.0);
    let h = 2e-5;
    let f = foh_blocks(&a, &b, h).unwrap();
    assert!((f.phi[(0, 0)] - 1.0).abs() < 1e-15);
    assert!((f.gamma0[(0, 0)] - h / 2.0).abs() < 1e-20);
    assert!((f.gamma1[(0, 0)] - h / 2.0).abs() < 1e-20);
    // and on a first-order lag against the closed form
    let p = -3000.0;
    let f = foh_blocks(&DMatrix::from_element(1, 1, p), &b, h).unwrap();
    let e = (p * h).exp();
    // ∫0^h e^{p(h-τ)} (1 - τ/h) dτ and ∫0^h e^{p(h-τ)} τ/h dτ
    let g1 = (e - 1.0 - p * h) / (p * p * h);
    let g0 = (e - 1.0) / p - g1;
    assert!((f.gamma0[(0, 0)] - g0).abs() < 1e-13 * g0.abs());
    assert!((f.gamma1[(0, 0)] - g1).abs() < 1e-13 * g1.abs());
    // two inputs, weights 1 and -2 on the same lag: each input's column is its weight times
    // the single-input blocks (each input has its own slope state in the augmented matrix)
    let b2 = DMatrix::from_row_slice(1, 2, &[1.0, -2.0]);
    let f = foh_blocks(&DMatrix::from_element(1, 1, p), &b2, h).unwrap();
    for (j, w) in [1.0, -2.0].into_iter().enumerate() {
        assert!(
            (f.gamma0[(0, j)] - w * g0).abs() < 1e-13 * g0.abs(),
            "input {j}"
        );
        assert!(
            (f.gamma1[(0, j)] - w * g1).abs() < 1e-13 * g1.abs(),
            "input {j}"
        );
    }
    // an interval that is not a positive finite time is refused
    for bad in [0.0, -h, f64::INFINITY, f64::NAN] {
        assert!(foh_blocks(&a, &b, bad).is_err(), "h = {bad}");
    }
}

/// A sample period that is not a positive finite time is refused.
#[test]
fn zoh_refuses_a_period_that_is_not_a_positive_time() {
    let ss = StateSpace::new(
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    for bad in [0.0, -T, f64::INFINITY, f64::NAN] {
        assert!(zoh(&ss, bad).is_err(), "T = {bad}");
    }
    assert!(zoh(&ss, T).is_ok());
}

#[test]
fn realisation_poles_are_the_model_poles() {
    let g = tenth_order();
    let ss = g.realise().unwrap();
    assert_eq!(ss.order(), 10);
    let err = match_roots(&ss.poles(), g.poles());
    assert!(err < 1e-13, "pole error {err:e}");
}

#[test]
fn discrete_poles_are_exp_of_continuous_poles() {
    let g = tenth_order();
    let d = zoh(&g.realise().unwrap(), T).unwrap();
    let expected: Vec<C64> = g.poles().iter().map(|p| (p * T).exp()).collect();
    let err = match_roots(&d.ss.poles(), &expected);
    eprintln!("section realisation: worst relative discrete-pole error {err:e}");
    assert!(err < 1e-12, "eig(Ad) vs exp(eig(A) T): {err:e}");
}

#[test]
fn zoh_preserves_dc_gain() {
    let g = tenth_order();
    let d = zoh(&g.realise().unwrap(), T).unwrap();
    let g0 = d.ss.eval(C64::new(1.0, 0.0)).unwrap();
    assert!((g0.re - 0.7).abs() < 1e-11 && g0.im.abs() < 1e-12, "{g0}");
}

#[test]
fn zoh_frequency_response_matches_the_sampled_step_invariant_map() {
    // Step invariance: the discrete step response equals the continuous one at the samples.
    // Compare y[k] for a unit step against the exact continuous step response from the modal
    // form, an independent route: y(t) = G(0) + sum r_i/p_i e^{p_i t}.
    let g = tenth_order();
    let d = zoh(&g.realise().unwrap(), T).unwrap();
    let modal = Modal::from_zpk(&g).unwrap();
    let mut x = DMatrix::zeros(10, 1);
    for k in 1..400 {
        x = &d.ss.a * &x + &d.ss.b;
        let y = (&d.ss.c * &x)[(0, 0)];
        let t = k as f64 * T;
        let mut yc = C64::new(g.eval(C64::new(0.0, 0.0)).re, 0.0);
        for &(p, r) in &modal.terms {
            let term = r / p * (p * t).exp();
            yc += if p.im != 0.0 {
                term + term.conj()
            } else {
                term
            };
        }
        assert!((y - yc.re).abs() < 1e-11, "k={k}: {y} vs {}", yc.re);
    }
}

#[test]
fn realisation_frequency_response_matches_zpk() {
    let g = tenth_order();
    let ss = g.realise().unwrap();
    let modal = Modal::from_zpk(&g).unwrap().realise().unwrap();
    assert_eq!(modal.order(), 10);
    for i in 0..200 {
        let f = 10.0 * 1000f64.powf(i as f64 / 199.0);
        let s = C64::new(0.0, 2.0 * PI * f);
        let want = g.eval(s);
        assert!(rel(ss.eval(s).unwrap(), want) < 1e-9, "cascade at {f} Hz");
        assert!(rel(modal.eval(s).unwrap(), want) < 1e-9, "modal at {f} Hz");
    }
}

#[test]
fn modal_sum_of_modes_has_the_given_static_gains() {
    let w1 = 2.0 * PI * 716.0;
    let w2 = 2.0 * PI * 3000.0;
    let m = Modal::from_modes(&[(w1, 0.01, 0.8), (w2, 0.05, 0.2)]);
    let g0 = m.eval(C64::new(0.0, 0.0));
    assert!((g0.re - 1.0).abs() < 1e-14 && g0.im.abs() < 1e-14);
    // at the first resonance the first mode dominates: |G| ≈ 0.8/(2ζ)
    let g = m.eval(C64::new(0.0, w1));
    assert!((g.norm() - 40.0).abs() < 0.2, "{}", g.norm());
}

#[test]
fn companion_form_route_gets_the_tenth_order_model_wrong() {
    // The naive route: expand the denominator in rad/s, build the controllable canonical form,
    // discretise by expm. Its coefficients span ~43 decades, and the discrete poles it produces
    // are far from exp(p T), while the section realisation is right to 1e-12 (test above).
    let g = tenth_order();
    let mut den = vec![C64::new(1.0, 0.0)];
    for &p in g.poles() {
        let mut next = vec![C64::new(0.0, 0.0); den.len() + 1];
        for (i, &c) in den.iter().enumerate() {
            next[i] += c;
            next[i + 1] -= c * p;
        }
        den = next;
    }
    let a0 = den[10].re;
    assert!(a0 > 1e42, "a0 = {a0:e}");
    let n = 10;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..n {
        a[(n - 1, j)] = -den[n - j].re;
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    let ss = StateSpace::new(a, b, DMatrix::zeros(1, n), DMatrix::zeros(1, 1)).unwrap();
    let expected: Vec<C64> = g.poles().iter().map(|p| (p * T).exp()).collect();
    let err = match zoh(&ss, T) {
        Ok(d) if d.ss.a.iter().all(|v| v.is_finite()) => match_roots(&d.ss.poles(), &expected),
        _ => f64::INFINITY,
    };
    eprintln!("companion-form route: worst relative discrete-pole error {err:e}");
    assert!(
        err > 1e-3,
        "the companion route unexpectedly worked: {err:e}"
    );
}

#[test]
fn unpaired_complex_root_is_rejected() {
    let r = Zpk::new(vec![], vec![C64::new(-1.0, 2.0)], 1.0);
    assert!(matches!(r, Err(nanoservo::lti::LtiError::Unpaired { .. })));
    let r = Zpk::new(
        vec![C64::new(-1.0, 0.0); 3],
        vec![C64::new(-1.0, 0.0); 2],
        1.0,
    );
    assert!(matches!(r, Err(nanoservo::lti::LtiError::Improper { .. })));
}

/// `n(s)/d(s)` written out.
fn ratio(num: [f64; 3], den: [f64; 3], s: C64) -> C64 {
    (s * s * num[0] + s * num[1] + num[2]) / (s * s * den[0] + s * den[1] + den[2])
}

/// Each kind of section (a complex pole pair, a real pair, one pole; proper and strictly
/// proper): its `eval` is the ratio of its polynomials, and its realisation's response is the
/// section's, at frequencies below, at and above its poles.
#[test]
fn sections_and_their_realisations_are_the_ratio_of_their_polynomials() {
    let sections = [
        ([0.0, 3.0, 7.0], [1.0, 0.4, 4.0]), // complex pair, strictly proper
        ([2.0, 3.0, 7.0], [1.0, 0.4, 4.0]), // complex pair, proper
        ([0.0, 3.0, 7.0], [1.0, 5.0, 4.0]), // real pair -1, -4
        ([0.5, -3.0, 7.0], [2.0, 10.0, 8.0]), // real pair, not monic
        ([0.0, 1.5, 3.0], [0.0, 1.0, 6.0]), // one pole
    ];
    for (num, den) in sections {
        let sec = Section { num, den };
        let ss = sec.realise().unwrap();
        for w in [0.1, 1.0, 2.0, 7.0, 50.0] {
            let s = C64::new(0.0, w);
            let want = ratio(num, den, s);
            let got = sec.eval(s);
            assert!(
                rel(got, want) < 1e-14,
                "{num:?}/{den:?} at {w}: {got} against {want}"
            );
            let got = ss.eval(s).unwrap();
            assert!(
                rel(got, want) < 1e-13,
                "realised {num:?}/{den:?} at {w}: {got} against {want}"
            );
        }
    }
}

/// A model with a zero at the origin, real zeros and a complex pair, over real and complex
/// poles: its sections multiply back to the model (every zero placed in a section, the
/// normalisation undone by the last one's gain), and so does their cascade's realisation.
#[test]
fn sections_multiply_back_to_the_model() {
    let w = |f: f64| 2.0 * PI * f;
    let mut zeros = vec![
        C64::new(0.0, 0.0),
        C64::new(-w(40.0), 0.0),
        C64::new(-w(900.0), 0.0),
    ];
    zeros.extend(Zpk::pair(w(1900.0), 0.03));
    let mut poles = vec![
        C64::new(-w(5.0), 0.0),
        C64::new(-w(300.0), 0.0),
        C64::new(-w(5e3), 0.0),
    ];
    poles.extend(Zpk::pair(w(716.0), 0.01));
    poles.extend(Zpk::pair(w(2150.0), 0.02));
    let model = Zpk::new(zeros, poles, 3.0e4).unwrap();
    let sections = model.to_sections().unwrap();
    let ss = StateSpace::from_sections(&sections).unwrap();
    for f in [1.0, 40.0, 716.0, 1900.0, 2150.0, 9000.0] {
        let s = C64::new(0.0, w(f));
        let want = model.eval(s);
        let got: C64 = sections.iter().map(|sec| sec.eval(s)).product();
        assert!(rel(got, want) < 1e-12, "{f} Hz: {got} against {want}");
        assert!(rel(ss.eval(s).unwrap(), want) < 1e-9, "realised, {f} Hz");
    }
}

/// A biquad of the core as a discrete state-space model: its response at `z = e^{jθ}` is
/// `(b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2)`, written out.
#[test]
fn a_biquad_s_state_space_model_has_its_response() {
    let bq = nanoservo_core::filter::Biquad {
        b: [0.3, -0.2, 0.15],
        a: [-1.1, 0.4],
    };
    let ss = StateSpace::from_biquad(&bq);
    for th in [0.01, 0.3, 1.0, 2.5] {
        let zi = C64::new(0.0, -th).exp();
        let want =
            (bq.b[0] + zi * bq.b[1] + zi * zi * bq.b[2]) / (1.0 + zi * bq.a[0] + zi * zi * bq.a[1]);
        let got = ss.eval(C64::new(0.0, th).exp()).unwrap();
        assert!(rel(got, want) < 1e-13, "θ = {th}: {got} against {want}");
    }
}

/// The scalar DARE `x = a² x/(1 + g x) + h` against its root
/// `x = (c + sqrt(c² + 4 g h))/(2 g) = 2 h/(sqrt(c² + 4 g h) - c)`, `c = h g + a² - 1`, for
/// solutions near 1, 3e6 and 5e-12 (the stopping test is relative: an absolute one would
/// stop the last at once).
#[test]
fn the_doubling_solves_the_scalar_riccati_equation() {
    for (a, g, h) in [
        (0.9, 0.5, 1.0),
        (0.999, 1e-8, 1e5),
        (1.2, 2.0, 0.3),
        (0.9, 0.5, 1e-12),
    ] {
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let x = nanoservo::lti::dare_doubling(&m(a), &m(g), &m(h)).unwrap()[(0, 0)];
        let c = h * g + a * a - 1.0;
        // the form without cancellation for either sign of c
        let root = (c * c + 4.0 * g * h).sqrt();
        let want = if c > 0.0 {
            (c + root) / (2.0 * g)
        } else {
            2.0 * h / (root - c)
        };
        assert!(
            (x - want).abs() < 1e-12 * want,
            "a {a} g {g} h {h}: {x} against {want}"
        );
    }
}

/// A section whose DC gain is infinite (an integrator) and which vanishes at its natural
/// frequency (an undamped zero pair there) is normalised by neither: its sections still
/// multiply back to the model, finite.
#[test]
fn a_section_infinite_at_dc_and_zero_at_its_frequency_multiplies_back() {
    let p2 = 2.0 * PI * 300.0;
    let zeros = vec![C64::new(0.0, p2), C64::new(0.0, -p2)];
    let mut poles = vec![C64::new(0.0, 0.0), C64::new(-p2, 0.0)];
    poles.extend(Zpk::pair(2.0 * PI * 2000.0, 0.1));
    let model = Zpk::new(zeros, poles, 5.0).unwrap();
    let sections = model.to_sections().unwrap();
    for f in [10.0, 150.0, 700.0, 3000.0] {
        let s = C64::new(0.0, 2.0 * PI * f);
        let want = model.eval(s);
        let got: C64 = sections.iter().map(|sec| sec.eval(s)).product();
        assert!(got.re.is_finite() && got.im.is_finite(), "{f} Hz: {got}");
        assert!(rel(got, want) < 1e-12, "{f} Hz: {got} against {want}");
    }
}

/// `scaled(k)` multiplies the output, direct feedthrough included: `k G(s)` at every `s`.
#[test]
fn a_scaled_model_is_k_times_the_model() {
    let sec = Section {
        num: [2.0, 3.0, 7.0],
        den: [1.0, 0.4, 4.0],
    };
    let ss = sec.realise().unwrap();
    let k = -2.5;
    let scaled = ss.scaled(k);
    for w in [0.0, 1.0, 2.0, 30.0] {
        let s = C64::new(0.0, w);
        let want = ss.eval(s).unwrap() * k;
        assert!(rel(scaled.eval(s).unwrap(), want) < 1e-15, "{w}");
    }
}
