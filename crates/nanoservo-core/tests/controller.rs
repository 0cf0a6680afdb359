//! The loop's interface: the fault latch, the command limits and their conditional
//! integration, the fault codes, each against values worked out by hand.

use nanoservo_core::controller::{Fault, FaultLatch, OutputLimits};

#[test]
fn the_latch_keeps_the_first_fault_and_holds_the_last_good_command() {
    let mut l = FaultLatch::new(2.5);
    assert_eq!(
        (l.fault(), l.last_step_fault(), l.held()),
        (None, None, 2.5)
    );
    assert_eq!(l.trip(Fault::NonFiniteLaw), 2.5);
    assert_eq!(l.pass(3.5), 3.5);
    assert_eq!(l.held(), 3.5);
    assert_eq!(l.last_step_fault(), None);
    assert_eq!(l.trip(Fault::BadInput), 3.5);
    assert_eq!(l.fault(), Some(Fault::NonFiniteLaw));
    assert_eq!(l.last_step_fault(), Some(Fault::BadInput));
}

#[test]
fn fault_codes_are_the_stable_ones() {
    assert_eq!((Fault::BadInput.code(), Fault::NonFiniteLaw.code()), (1, 2));
    assert!(
        Fault::BadInput
            .to_string()
            .contains("non-finite or missing input")
    );
    assert!(Fault::NonFiniteLaw.to_string().contains("overflowed"));
}

#[test]
fn limits_clamp_and_refuse_an_empty_range() {
    let l = OutputLimits::new(-2.0, 3.0).unwrap();
    assert_eq!((l.min(), l.max()), (-2.0, 3.0));
    assert_eq!(
        [l.clamp(-5.0), l.clamp(1.0), l.clamp(7.0)],
        [-2.0, 1.0, 3.0]
    );
    assert!(l.clamp(f64::NAN).is_nan());
    assert!(OutputLimits::new(1.0, 1.0).is_err());
    assert!(OutputLimits::new(2.0, 1.0).is_err());
    assert!(OutputLimits::new(f64::NEG_INFINITY, 1.0).is_err());
    assert!(OutputLimits::new(0.0, f64::NAN).is_err());
}

/// Winding up is pushing an output that is already beyond a limit further out; at the limit
/// itself, or pushing back, is not.
#[test]
fn winding_up_is_pushing_further_out_of_range() {
    let l = OutputLimits::new(0.0, 10.0).unwrap();
    let cases = [
        (11.0, 1.0, true),
        (11.0, -1.0, false),
        (11.0, 0.0, false),
        (10.0, 1.0, false),
        (-1.0, -1.0, true),
        (-1.0, 1.0, false),
        (-1.0, 0.0, false),
        (0.0, -1.0, false),
        (5.0, 1.0, false),
        (5.0, -1.0, false),
    ];
    for (u, push, want) in cases {
        assert_eq!(l.winds_up(u, push), want, "u = {u}, push = {push}");
    }
}

/// Conditional integration, `integrate(integral, incr, rest, u_unclamped)` on [0, 10]:
/// free inside the range; beyond it, an increment pushing out only reaches the headroom
/// `limit - rest` and never moves the integral back; pushing back in is free.
#[test]
fn conditional_integration_stops_at_the_headroom() {
    let l = OutputLimits::new(0.0, 10.0).unwrap();
    let cases = [
        // inside: free
        ((2.0, 1.0, 3.0, 6.0), 3.0),
        ((2.0, -1.0, 3.0, 4.0), 1.0),
        // above, pushing up: up to the headroom 10 - 3 = 7
        ((6.5, 2.0, 3.0, 11.5), 7.0),
        // above, already past the headroom: held, not pulled back
        ((8.0, 2.0, 3.0, 13.0), 8.0),
        // above, pushing down: free (the output 3 + 8 - 2 = 9 would be back inside, or
        // still above with a larger rest)
        ((8.0, -2.0, 3.0, 9.0), 6.0),
        ((8.0, -2.0, 5.0, 11.0), 6.0),
        // below, pushing down: down to -3 (the headroom 0 - 3)
        ((-2.5, -2.0, 3.0, -1.5), -3.0),
        ((-4.0, -2.0, 3.0, -3.0), -4.0),
        // below, pushing up: free (back inside, or still below)
        ((-4.0, 2.0, 3.0, 1.0), -2.0),
        ((-4.0, 2.0, 1.0, -1.0), -2.0),
        // above with a small increment: the full increment (short of the headroom)
        ((5.0, 0.5, 3.0, 11.0), 5.5),
        ((5.0, 0.5, 4.0, 10.5), 5.5),
        // ... and with the headroom below the integral: held
        ((5.0, 0.5, 5.5, 11.0), 5.0),
        // below with a small increment
        ((-5.0, -0.5, 6.0, -1.5), -5.5),
        ((-3.0, -0.5, 4.0, -1.5), -3.5),
        ((-3.0, -0.5, 2.0, -1.5), -3.0),
    ];
    for ((i, incr, rest, u), want) in cases {
        let got = l.integrate(i, incr, rest, u);
        assert_eq!(got, want, "integrate({i}, {incr}, {rest}, {u})");
    }
}
