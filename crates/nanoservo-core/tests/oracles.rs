//! The core against independent oracles: hand-computed sequences, closed forms, a separate
//! numerical integration, and formulas written out here rather than taken from the code.

use nanoservo_core::bouc_wen::{BoucWen, BoucWenParams};
use nanoservo_core::controller::{Controller, OperatingPoint, OutputLimits, StepInput};
use nanoservo_core::filter::Biquad;
use nanoservo_core::filter::fractional::OustaloupParams;
use nanoservo_core::linear::PpfIParams;
use nanoservo_core::metrics::ErrorAccumulator;
use nanoservo_core::smc::design_model::DesignModel;
use nanoservo_core::smc::jet::Jet;
use nanoservo_core::smc::{Lsmc, LsmcParams, Sensing, SmcCoreParams};
use std::f64::consts::PI;

/// `(re, im)` of a biquad at `z = e^{jθ}`.
fn biquad_response(b: &Biquad, theta: f64) -> (f64, f64) {
    let z1 = (theta.cos(), -theta.sin());
    let z2 = ((2.0 * theta).cos(), -(2.0 * theta).sin());
    let n = (
        b.b[0] + b.b[1] * z1.0 + b.b[2] * z2.0,
        b.b[1] * z1.1 + b.b[2] * z2.1,
    );
    let d = (
        1.0 + b.a[0] * z1.0 + b.a[1] * z2.0,
        b.a[0] * z1.1 + b.a[1] * z2.1,
    );
    div(n, d)
}

fn div(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let m = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / m, (a.1 * b.0 - a.0 * b.1) / m)
}

fn close(a: (f64, f64), b: (f64, f64), rel: f64) -> bool {
    let d = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    d <= rel * (b.0 * b.0 + b.1 * b.1).sqrt()
}

/// eq. (57)-(58) on a sequence worked out by hand: errors 3, -1, 0, 2 (m) against a reference
/// spanning 0..8 m: RMS = sqrt(14/4), MAX = 3, in % of the 8 m range.
#[test]
fn metrics_of_a_hand_computed_sequence() {
    let reference = [0.0, 8.0, 4.0, 2.0];
    let errors = [3.0, -1.0, 0.0, 2.0];
    let mut acc = ErrorAccumulator::new();
    for (r, e) in reference.iter().zip(errors) {
        acc.push(*r, r + e);
    }
    let m = acc.finish().unwrap();
    let rms = (14.0f64 / 4.0).sqrt();
    assert!((m.rms - rms).abs() < 1e-15, "{}", m.rms);
    assert_eq!(m.max_abs, 3.0);
    assert_eq!(m.range, 8.0);
    assert!((m.rms_pct - 100.0 * rms / 8.0).abs() < 1e-12);
    assert!((m.max_pct - 37.5).abs() < 1e-12);
    assert!(m.rms_pct < m.max_pct);
    assert_eq!(m.samples, 4);
}

/// The sign of the error does not matter to MAX: a single negative peak is found.
#[test]
fn metrics_max_takes_the_largest_magnitude_of_either_sign() {
    let mut acc = ErrorAccumulator::new();
    for (k, e) in [0.1, -0.7, 0.3, 0.2, -0.1].into_iter().enumerate() {
        acc.push(k as f64, k as f64 + e);
    }
    let m = acc.finish().unwrap();
    assert!((m.max_abs - 0.7).abs() < 1e-15);
    assert!((m.max_pct - 100.0 * 0.7 / 4.0).abs() < 1e-12);
}

/// Bouc-Wen (eq. 2) against RK4 on `dh/du = α1 - α2 σ h - α3 |h|`, integrated here with a small
/// step, for `α2 ≠ α3` and asymmetric excursions (growing, offset cycles): the element is exact
/// in closed form, so the two agree to the RK4 error.
#[test]
fn bouc_wen_matches_an_independent_rk4_integration() {
    let (d, a1, a2, a3) = (0.6, 0.06, 0.05, 0.015);
    let p = BoucWenParams::new(d, a1, a2, a3).unwrap();
    let rhs = |h: f64, sigma: f64| a1 - a2 * sigma * h - a3 * h.abs();
    // turning points of an asymmetric input: up to 9, down to 2, up to 7, down to -3, ...
    let turns: [f64; 9] = [0.0, 9.0, 2.0, 7.0, -3.0, 5.0, 1.0, 10.0, 4.0];
    let mut bw = BoucWen::new(p, 0.0);
    let mut h = 0.0f64;
    let mut worst = 0.0f64;
    let du = 1e-4;
    for w in turns.windows(2) {
        let (u0, u1) = (w[0], w[1]);
        let sigma = (u1 - u0).signum();
        let steps = ((u1 - u0).abs() / du).round() as usize;
        let step = (u1 - u0).abs() / steps as f64;
        for k in 0..steps {
            // RK4 in the travelled distance ξ, dh/dξ = σ rhs
            let f = |h: f64| sigma * rhs(h, sigma);
            let k1 = f(h);
            let k2 = f(h + 0.5 * step * k1);
            let k3 = f(h + 0.5 * step * k2);
            let k4 = f(h + step * k3);
            h += step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            let u = u0 + sigma * step * (k + 1) as f64;
            // the element, stepped at every 100th point only (it is exact between them)
            if k % 100 == 99 || k + 1 == steps {
                let y = bw.step(u);
                assert!((y - (d * u - bw.h())).abs() < 1e-15);
                worst = worst.max((bw.h() - h).abs());
            }
        }
    }
    assert!(worst < 1e-10, "max |h - h_rk4| = {worst:e}");
    // the loops really are asymmetric: α3 ≠ α2 changes h by far more than the tolerance
    let q = BoucWenParams::new(d, a1, a2, a2).unwrap();
    let mut swapped = BoucWen::new(q, 0.0);
    for &u in &turns[1..] {
        swapped.step(u);
    }
    assert!((swapped.h() - h).abs() > 1e-3, "{} vs {h}", swapped.h());
}

/// Jet `sig(f)^r` of a linear `f = a + b t` with `|a| ≠ 1`: the k-th derivative at 0 is
/// `r (r-1) ... (r-k+1) b^k a^(r-k)` (and the odd symmetry for `a < 0`).
#[test]
fn jet_powers_match_the_closed_form_derivatives() {
    for &(a, b, r) in &[
        (2.5, 0.7, 25.0 / 13.0),
        (0.3, -1.9, 3.0 / 7.0),
        (-4.0, 1.3, 1.6),
    ] {
        let f = Jet::from_derivatives(&[a, b, 0.0, 0.0, 0.0, 0.0]);
        let g = f.sig_pow(r);
        let (s, m) = (a.signum(), a.abs());
        let mut falling = 1.0;
        for k in 0..6 {
            // d^k/dt^k sign(f)|f|^r = sign(a) r..(r-k+1) (s b)^k |a|^(r-k) with s = sign(a)
            let want = s * falling * (s * b).powi(k as i32) * m.powf(r - k as f64);
            let got = g.derivative(k);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-300),
                "a {a} b {b} r {r} k {k}: {got} vs {want}"
            );
            falling *= r - k as f64;
        }
    }
}

/// The LSMC's surface is `s = sum_i binom(n-1, i) β^i e^(i)` (in the position unit): checked
/// at order 5 (coefficients 1, 4, 6, 4, 1) with errors that expose every coefficient.
#[test]
fn lsmc_surface_has_the_binomial_coefficients() {
    let t = 1e-6;
    let n = 5;
    let ws = 4500.0;
    let design = DesignModel::new(n, ws, &[1.0, 0.5, 0.4, 0.3, 0.2], 1.0, &[], t).unwrap();
    let limits = OutputLimits::new(-1e12, 1e12).unwrap();
    let unit = 1e-6;
    let core = SmcCoreParams::new(design, limits, Sensing::Ideal, 0, None)
        .unwrap()
        .with_position_unit(unit)
        .unwrap();
    let beta = 2e-4;
    let mut c = Lsmc::new(LsmcParams::new(core, beta, 2.0, 0.05).unwrap());
    c.reset(OperatingPoint { y: 0.0, u: 0.0 }).unwrap();
    let e = [1e-7, -3e-4, 2.0, 5e3, -1e7]; // e^(i) in m/s^i
    let r = [0.0; 11];
    let mut y = [0.0; 11];
    y[..n].copy_from_slice(&e);
    let _ = c.step(&StepInput {
        reference: &r,
        y: y[0],
        reference_ahead: None,
        derivatives: Some(&y[..=n]),
    });
    let binom = [1.0, 4.0, 6.0, 4.0, 1.0];
    let want: f64 = (0..n)
        .map(|i| binom[i] * beta.powi(i as i32) * e[i] / unit)
        .sum();
    assert!(
        (c.surface() - want).abs() < 1e-12 * want.abs(),
        "{} vs {want}",
        c.surface()
    );
}

/// The PPF section is the Tustin image of `C_PPF(s)` prewarped at its natural frequency:
/// exact there, and equal everywhere to the bilinear map written out here.
#[test]
fn ppf_section_is_the_prewarped_tustin_image() {
    let t = 5e-5;
    let (num, den) = ([0.0, 0.0, 6.320e7], [1.0, 11740.0, 4.855e7]);
    let limits = OutputLimits::new(0.0, 10.0).unwrap();
    let p = PpfIParams::new(num, den, 1494.0, t, 2e5, limits).unwrap();
    let s = p.ppf_section();
    let w0 = (den[2] / den[0]).sqrt();
    let analog = |w: f64| {
        div(
            (num[2] - num[0] * w * w, num[1] * w),
            (den[2] - w * w, den[1] * w),
        )
    };
    // exact at w0
    assert!(close(biquad_response(&s, w0 * t), analog(w0), 1e-10));
    // and the warped map at other frequencies: the digital frequency w is the analog
    // c tan(w T / 2), c = w0 / tan(w0 T / 2)
    let c = w0 / (0.5 * w0 * t).tan();
    for f in [10.0, 300.0, 2000.0, 6000.0] {
        let w = 2.0 * PI * f;
        let wa = c * (0.5 * w * t).tan();
        assert!(
            close(biquad_response(&s, w * t), analog(wa), 1e-10),
            "{f} Hz"
        );
    }
    // the integral section is the trapezoid `K_I T/2 (1 + z^-1)/(1 - z^-1)`
    let i = p.integral_section();
    let g = 0.5 * 1494.0 * t;
    assert_eq!((i.b, i.a), ([g, g, 0.0], [-1.0, 0.0]));
}

/// Oustaloup (FOMCON convention): section `k` is `(s + w'_k)/(s + w_k)`, the first scaled by
/// `wh^r`, with `w'_k = wb (wh/wb)^((k + (1 - r)/2)/(2N+1))`, `w_k` with `(1 + r)/2`, each
/// discretised by Tustin prewarped at `sqrt(w'_k w_k)`: the formulas written out here.
#[test]
fn oustaloup_sections_follow_the_fomcon_formulas_and_their_prewarping() {
    let (r, lo, hi, n, t) = (-6.0 / 115.0, 1.0, 5000.0, 4usize, 5e-5);
    let p = OustaloupParams::new(r, lo, hi, n, t).unwrap();
    let (wb, wh) = (2.0 * PI * lo, 2.0 * PI * hi);
    let m = (2 * n + 1) as f64;
    assert_eq!(p.sections().len(), 2 * n + 1);
    for (k, sec) in p.sections().iter().enumerate() {
        let wz = wb * (wh / wb).powf((k as f64 + (1.0 - r) / 2.0) / m);
        let wp = wb * (wh / wb).powf((k as f64 + (1.0 + r) / 2.0) / m);
        let g = if k == 0 { wh.powf(r) } else { 1.0 };
        let wm = (wz * wp).sqrt();
        let analog = div((g * wz, g * wm), (wp, wm));
        assert!(
            close(biquad_response(sec, wm * t), analog, 1e-10),
            "section {k}"
        );
    }
    // mid-band the whole filter is |jw|^r with arg r pi/2, to the approximation's ripple
    // (N = 4 over 3.7 decades: 1e-4 in gain and 3.2e-3 rad in phase at 30-300 Hz)
    for f in [30.0, 100.0, 300.0] {
        let w = 2.0 * PI * f;
        let (mag, ph) = p.continuous_response(w);
        assert!((mag / w.powf(r) - 1.0).abs() < 2e-4, "{f} Hz: {mag}");
        assert!((ph - r * PI / 2.0).abs() < 4e-3, "{f} Hz: {ph}");
    }
}
