//! Test support: a controller's measured frequency response `u/y` (r = 0), for comparing the
//! discretised controllers with their transfer functions written out.

use crate::controller::{Controller, StepInput};

/// `(re, im)` of `a / b`.
pub(crate) fn cdiv(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let m = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / m, (a.1 * b.0 - a.0 * b.1) / m)
}

/// `u/y` at `f_hz` of `c` stepped every `t` s with `r = 0` and `y = amp sin(w k T)` (m): the
/// least-squares fit `u_k = a cos + b sin + const` over whole periods 20..40 (the basis is
/// orthogonal there; the constant takes an integrator's offset), `b = Re`, `a = Im`, over
/// `amp`. `f_hz` must divide the sample rate into a whole number of samples.
pub(crate) fn measured_u_over_y(
    c: &mut impl Controller,
    f_hz: f64,
    t: f64,
    amp: f64,
) -> (f64, f64) {
    let theta = 2.0 * core::f64::consts::PI * f_hz * t;
    let period = libm::round(1.0 / (f_hz * t)) as usize;
    let (mut a, mut b) = (0.0, 0.0);
    for k in 0..40 * period {
        let u = c.step(&StepInput::new(&[0.0], amp * libm::sin(theta * k as f64)));
        if k >= 20 * period {
            a += u * libm::cos(theta * k as f64);
            b += u * libm::sin(theta * k as f64);
        }
    }
    let n = (20 * period) as f64;
    (2.0 * b / n / amp, 2.0 * a / n / amp)
}

/// `|got - want| <= rel |want|` for complex values.
pub(crate) fn close(got: (f64, f64), want: (f64, f64), rel: f64) -> bool {
    libm::hypot(got.0 - want.0, got.1 - want.1) <= rel * libm::hypot(want.0, want.1)
}
