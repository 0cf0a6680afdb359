//! [`AnyController`]: what it reports about each controller, and that it steps, resets and
//! latches exactly as the controller it holds.

mod common;

use common::{OP, SENSOR_V_PER_M, T, controller, controllers, limits, triangle_at, wobble};
use nanoservo_core::AnyController;
use nanoservo_core::controller::{Controller, Fault, OperatingPoint, StepInput};

#[test]
fn it_reports_the_period_limits_sensor_and_derivative_order_it_was_built_with() {
    for (name, c) in controllers() {
        assert_eq!(c.sample_period_s(), T, "{name}");
        assert_eq!(c.limits(), limits(), "{name}");
        let smc = matches!(c, AnyController::Lsmc(_) | AnyController::Fotsmc(_));
        // the sliding-mode controllers work in position units and, under ideal sensing, take
        // y, y' and y'' of their order-2 design (under measured sensing, the position only)
        let (sensor, order) = if smc {
            (None, (!name.ends_with("measured")).then_some(2))
        } else {
            (Some(SENSOR_V_PER_M), None)
        };
        assert_eq!(c.sensor_v_per_m(), sensor, "{name}");
        assert_eq!(c.derivative_order(), order, "{name}");
    }
}

/// Step by step, bit for bit, the enum against the controller it holds, through a bad input
/// (held, latched) and a refused reset.
#[test]
fn it_steps_resets_and_latches_as_the_controller_it_holds() {
    for ((name, mut any), (_, inner)) in controllers().into_iter().zip(controllers()) {
        let mut inner: Box<dyn Controller> = match inner {
            AnyController::Pid(c) => Box::new(c),
            AnyController::PpfI(c) => Box::new(c),
            AnyController::Lsmc(c) => Box::new(c),
            AnyController::Fotsmc(c) => Box::new(c),
            AnyController::NotchPid(c) => Box::new(c),
            AnyController::Irc(c) => Box::new(c),
        };
        assert_eq!(any.reset(OP), Ok(()), "{name}");
        inner.reset(OP).unwrap();
        let mut moved = false;
        for k in 0..60 {
            let r = triangle_at(k);
            let y = if k == 40 { f64::NAN } else { wobble(k) };
            let d = [y, 1e-4 * (0.2 * k as f64).cos(), 0.3];
            let input = StepInput {
                reference: &r,
                y,
                reference_ahead: Some(&r),
                derivatives: Some(&d),
            };
            let u = any.step(&input);
            assert_eq!(u.to_bits(), inner.step(&input).to_bits(), "{name} k = {k}");
            moved |= u != OP.u;
            assert_eq!(
                any.last_step_fault(),
                inner.last_step_fault(),
                "{name} k = {k}"
            );
            // the step that read NaN is the one that faulted, by its own account
            let expected = (k == 40).then_some(Fault::BadInput);
            assert_eq!(inner.last_step_fault(), expected, "{name} k = {k}");
            assert_eq!(any.fault(), inner.fault(), "{name} k = {k}");
        }
        assert!(moved, "{name}: the command never left the operating point");
        assert_eq!(any.fault(), Some(Fault::BadInput), "{name}");
        assert_eq!(any.last_step_fault(), None, "{name}");
        let bad = OperatingPoint {
            y: f64::INFINITY,
            u: 1.0,
        };
        assert_eq!(any.reset(bad), Err(Fault::BadInput), "{name}");
        assert_eq!(any.reset(bad), inner.reset(bad), "{name}");
    }
}

/// A `&mut` controller is the controller: reset, step, fault and the step's fault forwarded.
#[test]
fn a_mutable_reference_forwards_everything() {
    fn drive<C: Controller>(mut c: C) -> (Result<(), Fault>, f64, Option<Fault>, Option<Fault>) {
        let refused = c.reset(OperatingPoint {
            y: f64::NAN,
            u: 0.0,
        });
        c.reset(OP).unwrap();
        let u = c.step(&StepInput::new(&[OP.y + 1e-7], OP.y));
        let _ = c.step(&StepInput::new(&[OP.y], f64::NAN));
        (refused, u, c.fault(), c.last_step_fault())
    }
    let mut c = controller("pid");
    let (refused, u, fault, last) = drive(&mut c);
    assert_eq!(refused, Err(Fault::BadInput));
    assert!(u > OP.u, "{u}");
    assert_eq!(
        (fault, last),
        (Some(Fault::BadInput), Some(Fault::BadInput))
    );
    assert_eq!(c.fault(), Some(Fault::BadInput));
}
