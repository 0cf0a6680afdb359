//! Every capacity of the core, in one place.
//!
//! The core allocates nothing, so each bound below is the length of fixed arrays somewhere:
//! raising one costs memory in every value of the types it sizes (whether or not a controller
//! uses the room), lowering one refuses designs the host accepts. Each constant is still
//! re-exported where it was first defined (`smc::MAX_ORDER`, `smc::MAX_DELAY`,
//! `smc::observer::MAX_OBSERVER_DIM`, `smc::design_model::{MAX_B_SECTIONS, MAX_B_ZEROS}`,
//! `linear::notch_pid::MAX_NOTCHES`, `filter::fractional::MAX_OUSTALOUP_N`,
//! `learn::{MAX_PERIOD, MAX_Q_TAPS}`, `smc::jet::JET_CAPACITY`,
//! `reference::REFERENCE_DERIVATIVES`).
//!
//! A constructor given more than a capacity returns a [`ParamError`](crate::ParamError)
//! naming the field, and an export image that needs more than the loading build holds is
//! refused with a typed [`LoadError`](crate::deploy::LoadError), never a panic. The sizes
//! quoted are `size_of` on a 64-bit host (a 32-bit target such as the Cortex-M7 differs by a
//! few bytes of `usize` fields, not in the arrays).

/// Largest design order `n` of the sliding-mode controllers (`2..=MAX_ORDER`).
///
/// Why 10: the paper's controller is of order 10 (its printed parameters). Sizes the
/// design model's `ā` ([`DesignModel`](crate::smc::design_model::DesignModel): 416 B in
/// all), the manifold's `n - 1` exponents, the surfaces and errors of one step (`[f64; 10]`,
/// 80 B each) and, through [`JET_CAPACITY`], [`REFERENCE_DERIVATIVES`] and
/// [`MAX_OBSERVER_DIM`], the derivative vectors and the observer.
pub const MAX_ORDER: usize = 10;

/// Longest computational delay (samples) the sliding-mode controllers' TDE pairs its command
/// with, and the most samples a loop hands the reference ahead or an observer predicts.
///
/// Why 3: one sample is the usual delay of a digital loop (the command of sample `k` applies
/// at `k + 1`); 3 leaves room for a slower converter chain. Costs the TDE's history of
/// `MAX_DELAY + 1` commands (32 B) and 3 of the observer's [`MAX_OBSERVER_DIM`] states.
pub const MAX_DELAY: usize = 3;

/// Largest observer dimension (measured sensing): the design order, the lumped input
/// disturbance and the computational-delay line, `MAX_ORDER + 1 + MAX_DELAY` (14).
///
/// Follows from [`MAX_ORDER`] and [`MAX_DELAY`]. The biggest capacity of a controller: the
/// observer's matrices ([`ObserverParams`](crate::smc::observer::ObserverParams): `phi`
/// 14 x 14, `deriv` 11 x 14 and six vectors of 14, 3488 B) sit in every
/// [`SmcCoreParams`](crate::smc::SmcCoreParams), ideal sensing included (the sensing is held
/// by value); its state is 232 B.
pub const MAX_OBSERVER_DIM: usize = MAX_ORDER + 1 + MAX_DELAY;

/// Largest number of second-order sections of the sliding-mode controllers' `1/B(s)` filter
/// (eq. 33; real zeros are paired, so at most `2 MAX_B_SECTIONS` zeros).
///
/// Why 4: room for 8 zeros of `B(s)`, all but the last of the 9 that `m < n <= 10` would
/// allow. Each section is a biquad (40 B) in the design model and a 16 B state in the
/// controller.
pub const MAX_B_SECTIONS: usize = 4;

/// Largest number of zero entries of `B(s)` (one per real zero or conjugate pair): what the
/// design model stores for export, `2 MAX_B_SECTIONS` (8).
///
/// Follows from [`MAX_B_SECTIONS`] (eight real zeros fill four sections); 16 B each
/// (`(re, im)`), 128 B in the design model.
pub const MAX_B_ZEROS: usize = 2 * MAX_B_SECTIONS;

/// Most notches of the notch-PID.
///
/// Why 2: the configuration of commercial nanopositioning controllers (PI E-727 and its
/// kind), enough for the first two lightly damped modes below Nyquist. Each costs a notch's
/// values (24 B) and a biquad (40 B) in the parameters and a 16 B state.
pub const MAX_NOTCHES: usize = 2;

/// Largest `N` of an Oustaloup approximation (its `2N + 1` sections, [`MAX_OUSTALOUP_SECTIONS`]).
///
/// Why 10: a wide band at a fine ripple (the shipped parameters use `N = 4`, 9 sections over
/// the band 1 Hz - 5 kHz, about two per decade, ripple far below 0.1 dB); each unit of `N`
/// adds two first-order sections to every step of an operator. Costs 21 biquads
/// (840 B) in [`OustaloupParams`](crate::filter::OustaloupParams) (896 B) and two banks of
/// 21 states in the operator (1576 B in all); the reaching law holds two (3248 B).
pub const MAX_OUSTALOUP_N: usize = 10;

/// Most sections of an Oustaloup approximation, `2 MAX_OUSTALOUP_N + 1` (21).
///
/// Follows from [`MAX_OUSTALOUP_N`].
pub const MAX_OUSTALOUP_SECTIONS: usize = 2 * MAX_OUSTALOUP_N + 1;

/// Default capacity `CAP` of a learned feedforward: most samples per period (the
/// [`Learner`](crate::learn::Learner)'s const generic, so a firmware can build another).
///
/// Why 4096: 0.2 s at 20 kHz, so references of 5 Hz and faster. The largest capacity of the
/// core: a learner stores `4 CAP` samples (two banks of feedforward and error, 128 KiB) and an
/// update filter of `CAP` taps (32 KiB), 166 KB in all; its parameters are 35 KB.
pub const MAX_PERIOD: usize = 4096;

/// Most taps of a learner's Q-filter (zero-phase, odd: 127 on each side of offset 0).
///
/// Why 255: a Blackman-windowed sinc of this length has a transition of about
/// `5.5/255` cycles per sample (430 Hz at 20 kHz; the host's Q-filter design,
/// `nanoservo::learn::filters::q_filter`, is clamped to this length), while each tap costs one
/// multiply-add per step. 2 KiB per filter (`[f64; 255]`).
pub const MAX_Q_TAPS: usize = 255;

/// Most coefficients of a truncated Taylor jet ([`Jet`](crate::smc::jet::Jet)): a value and
/// its derivatives up to the design order, `MAX_ORDER + 1` (11).
///
/// Follows from [`MAX_ORDER`] (the manifold's surfaces need the error's derivatives up to
/// order `n`). 96 B per jet; the manifold evaluates a handful per step, on the stack.
pub const JET_CAPACITY: usize = MAX_ORDER + 1;

/// Reference derivatives a loop hands to controllers: the position and derivatives
/// `1..=MAX_ORDER`, `MAX_ORDER + 1` (11).
///
/// Follows from [`MAX_ORDER`] (ideal sensing needs `y_d^(k)` up to the design order). 88 B
/// per vector; a deployed loop holds two (now and one sample ahead).
pub const REFERENCE_DERIVATIVES: usize = MAX_ORDER + 1;

// The export image writes these counts in one byte (`codec::Writer::count`).
const _: () = {
    let counts = [
        MAX_ORDER,
        MAX_DELAY,
        MAX_OBSERVER_DIM,
        MAX_B_ZEROS,
        MAX_NOTCHES,
        MAX_OUSTALOUP_N,
    ];
    let mut i = 0;
    while i < counts.len() {
        assert!(
            counts[i] <= u8::MAX as usize,
            "a capacity the image counts in a byte"
        );
        i += 1;
    }
};

/// Largest denominator of the exact phase of a [`ReferenceClock`](crate::reference::ReferenceClock), `2^24`: a period of up to
/// 1.6e7 samples (25, 37.5, 50 and 100 Hz at 20 kHz are 800, 1600, 400 and 200 samples for 1,
/// 3, 1 and 1 periods), while a frequency that is no such fraction (`50 sqrt 2` Hz) finds none
/// this close by accident (a denominator near `2^30` would be within four rounding units of
/// almost any ratio). `4 num + den` then fits in 64 bits with room.
pub const MAX_PHASE_DENOMINATOR: u64 = 1 << 24;
