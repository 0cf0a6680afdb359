//! The loop's reference clock: its phase comes from the integer sample index, so every
//! period of a long run is the same to the bit, and a turn-around that falls on a sample takes
//! the entering segment's one-sided values (issue 23: with the phase `frac(f k T + 1/4)` in
//! floating point, a few corners took the old segment's slope, a one-sample jump of the
//! fed-forward slope of the sliding-mode controllers).

use nanoservo_core::reference::{
    AnyReference, Cycles, REFERENCE_DERIVATIVES, Reference, ReferenceClock, RoundedTriangle, Sine,
    Triangle,
};

/// The loop's sample period (s): 20 kHz.
const T: f64 = 5e-5;

/// The three references at `freq_hz`, 2 um about 14 um.
fn waves(freq_hz: f64) -> [AnyReference; 3] {
    [
        AnyReference::Triangle(Triangle::new(1.4e-5, 2e-6, freq_hz).unwrap()),
        AnyReference::Sine(Sine::new(1.4e-5, 2e-6, freq_hz).unwrap()),
        AnyReference::Rounded(RoundedTriangle::new(1.4e-5, 2e-6, freq_hz, 0.2).unwrap()),
    ]
}

type Row = [f64; REFERENCE_DERIVATIVES];

fn fill(clock: &ReferenceClock, k: u64) -> (Row, Row) {
    let (mut now, mut ahead) = ([0.0; REFERENCE_DERIVATIVES], [0.0; REFERENCE_DERIVATIVES]);
    clock.fill(k, &mut now, &mut ahead);
    (now, ahead)
}

fn bits(r: &Row) -> [u64; REFERENCE_DERIVATIVES] {
    r.map(f64::to_bits)
}

/// Over 10^6 samples, at 25, 50 and 100 Hz (corners on samples: 800, 400, 200 samples a period)
/// and at 37.5 Hz and 20000/402 Hz (corners between samples): the reference and every
/// fed-forward derivative, now and one sample ahead, repeat to the bit after each period of
/// the sampled reference, and the sample ahead is the next sample's now.
#[test]
fn every_period_of_a_long_run_is_the_same_to_the_bit() {
    let cases = [
        (25.0, 800),
        (50.0, 400),
        (100.0, 200),
        (37.5, 1600), // 3 periods of the wave in 1600 samples
        (20_000.0 / 402.0, 402),
    ];
    for (f, q) in cases {
        for wave in waves(f) {
            let clock = ReferenceClock::new(wave, T, 1).unwrap();
            assert_eq!(clock.repeat_samples(), Some(q), "{f} Hz");
            let first: Vec<(Row, Row)> = (0..q).map(|k| fill(&clock, k)).collect();
            for k in q..1_000_000 {
                let (now, ahead) = fill(&clock, k);
                let (n0, a0) = &first[(k % q) as usize];
                assert_eq!(bits(&now), bits(n0), "{f} Hz {wave:?} sample {k}");
                assert_eq!(bits(&ahead), bits(a0), "{f} Hz {wave:?} sample {k} ahead");
            }
            for k in 0..q {
                let (_, ahead) = fill(&clock, k);
                let (next, _) = fill(&clock, k + 1);
                assert_eq!(bits(&ahead), bits(&next), "{f} Hz sample {k}");
            }
        }
    }
}

/// Every corner of the triangle that falls on a sample takes the entering segment's slope:
/// falling at each peak (a quarter period after `t = 0`, then every period), rising at each
/// trough, over the first 60 periods at 25, 50 and 100 Hz.
#[test]
fn a_corner_on_a_sample_takes_the_entering_segments_slope() {
    for (f, n) in [(25.0, 800u64), (50.0, 400), (100.0, 200)] {
        let tri = Triangle::new(1.4e-5, 2e-6, f).unwrap();
        let clock = ReferenceClock::new(AnyReference::Triangle(tri), T, 1).unwrap();
        let slope = 4.0 * 2e-6 * f;
        for period in 0..60u64 {
            let peak = period * n + n / 4;
            let trough = period * n + 3 * n / 4;
            let (at_peak, _) = fill(&clock, peak);
            let (at_trough, _) = fill(&clock, trough);
            assert_eq!(at_peak[0], 1.4e-5 + 2e-6, "{f} Hz peak of period {period}");
            assert_eq!(at_peak[1], -slope, "{f} Hz peak of period {period}");
            assert_eq!(
                at_trough[0],
                1.4e-5 - 2e-6,
                "{f} Hz trough of period {period}"
            );
            assert_eq!(at_trough[1], slope, "{f} Hz trough of period {period}");
        }
    }
}

/// The defect the clock removes, on both sides: at 50 Hz the peak of period 7 (sample 2900)
/// looked at one sample ahead from sample 2899 at the floating-point time `(k T + T)` (how the
/// clock computed it before) is on the rising side, the old segment's slope; the clock's exact
/// phase puts it on the falling side, now and ahead.
#[test]
fn the_floating_point_phase_put_a_corner_on_the_old_segment() {
    let tri = Triangle::new(1.4e-5, 2e-6, 50.0).unwrap();
    let k = 2899u64;
    let mut float = [0.0; 2];
    tri.eval_cycles(Cycles::Float(50.0 * (k as f64 * T + T)), &mut float);
    assert_eq!(
        float[1],
        4.0 * 2e-6 * 50.0,
        "the floating-point phase rises"
    );
    let clock = ReferenceClock::new(AnyReference::Triangle(tri), T, 1).unwrap();
    let (_, ahead) = fill(&clock, k);
    let (now, _) = fill(&clock, k + 1);
    assert_eq!(ahead[1], -4.0 * 2e-6 * 50.0, "the exact phase falls");
    assert_eq!(now[1], ahead[1]);
}

/// A frequency that is no fraction of the rate with a denominator up to 2^30 keeps the
/// floating-point phase, `f k T`, exactly as the waveform's own `eval` gives it.
#[test]
fn an_irrational_ratio_keeps_the_floating_point_phase() {
    let f = 50.0 * std::f64::consts::SQRT_2;
    let tri = Triangle::new(1.4e-5, 2e-6, f).unwrap();
    let clock = ReferenceClock::new(AnyReference::Triangle(tri), T, 1).unwrap();
    assert_eq!(clock.repeat_samples(), None);
    for k in [0u64, 1, 777, 123_456] {
        let (now, _) = fill(&clock, k);
        let mut want = [0.0; REFERENCE_DERIVATIVES];
        tri.eval_cycles(Cycles::Float(f * (k as f64 * T)), &mut want);
        assert_eq!(bits(&now), bits(&want), "sample {k}");
    }
}
