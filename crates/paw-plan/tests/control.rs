//! The joint PID and the units-to-steps conversion.

use paw_plan::{LengthUnit, Microstep, Pid, PidGains, PlanError, StepScale, StepTracker};

fn gains(kp: f64, ki: f64, kd: f64, lim: f64) -> PidGains<f64> {
    PidGains {
        kp,
        ki,
        kd,
        out_min: -lim,
        out_max: lim,
    }
}

#[test]
fn the_pid_sums_its_three_terms() {
    let mut pid = Pid::new(gains(2.0, 10.0, 0.5, 100.0)).unwrap();
    // e = 1, ė = 2, ∫e = 0.01 after one 10 ms step: u = 2 + 1 + 0.1.
    let u = pid.update((1.0, 2.0), (0.0, 0.0), 0.01).unwrap();
    assert!((u - 3.1).abs() < 1e-12);
}

#[test]
fn the_pid_clamps_its_output_and_stops_winding_up_while_saturated() {
    let mut pid = Pid::new(gains(1.0, 1.0, 0.0, 5.0)).unwrap();
    for _ in 0..1000 {
        assert_eq!(pid.update((100.0, 0.0), (0.0, 0.0), 0.01).unwrap(), 5.0);
    }
    // Saturated from the first update on: the integral never grew.
    assert_eq!(pid.integral(), 0.0);
    // When the error turns, the output leaves saturation at once.
    let u = pid.update((0.0, 0.0), (1.0, 0.0), 0.01).unwrap();
    assert!(u < 0.0);
}

#[test]
fn pid_errors_leave_the_controller_untouched() {
    assert!(Pid::new(gains(-1.0, 0.0, 0.0, 1.0)).is_err());
    assert!(Pid::new(PidGains {
        out_min: 1.0,
        out_max: 1.0,
        ..gains(1.0, 0.0, 0.0, 1.0)
    })
    .is_err());
    let mut pid = Pid::new(gains(1.0, 1.0, 0.0, 10.0)).unwrap();
    pid.update((1.0, 0.0), (0.0, 0.0), 0.1).unwrap();
    let before = pid;
    assert!(pid.update((f64::NAN, 0.0), (0.0, 0.0), 0.1).is_err());
    assert!(pid.update((1.0, 0.0), (0.0, 0.0), 0.0).is_err());
    assert_eq!(pid, before);
}

#[test]
fn microstep_divisors_are_the_powers_of_two_up_to_256() {
    for d in [1, 2, 4, 8, 16, 32, 64, 128, 256] {
        assert_eq!(Microstep::new(d).unwrap().divisor(), d);
    }
    for d in [0, 3, 6, 12, 100, 512, u32::MAX] {
        assert_eq!(
            Microstep::new(d),
            Err(PlanError::InvalidMicrostep { value: d })
        );
    }
    assert_eq!(Microstep::new(16).unwrap().log2(), 4);
}

#[test]
fn a_rotary_joint_at_1_8_degrees_and_half_stepping_has_400_steps_per_turn() {
    let s = StepScale::rotary(1.8, Microstep::new(2).unwrap(), 1.0).unwrap();
    assert_eq!(s.to_steps(360.0).unwrap(), 400);
    assert_eq!(s.to_steps(-90.0).unwrap(), -100);
}

#[test]
fn the_seeds_x_axis_at_4_steps_per_mm_half_stepping_turns_an_inch_into_203_steps() {
    let s = StepScale::linear(4.0, Microstep::new(2).unwrap()).unwrap();
    let inch = LengthUnit::Inch.to_mm(1.0);
    assert_eq!(s.to_steps(inch).unwrap(), 203); // 25.4 · 8 = 203.2
    assert_eq!(s.to_units(8), 1.0);
}

#[test]
fn out_of_range_and_non_finite_positions_are_errors() {
    let s = StepScale::linear(100.0, Microstep::new(256).unwrap()).unwrap();
    assert!(matches!(
        s.to_steps(1.0e6),
        Err(PlanError::StepsOutOfRange { .. })
    ));
    assert!(matches!(
        s.to_steps(f64::NAN),
        Err(PlanError::NonFinite { .. })
    ));
    assert!(StepScale::linear(0.0, Microstep::FULL).is_err());
}

#[test]
fn a_million_incremental_updates_add_up_to_exactly_the_final_step() {
    let scale = StepScale::linear(80.0, Microstep::new(16).unwrap()).unwrap();
    let mut tracker = StepTracker::new(scale);
    let mut sum: i64 = 0;
    let mut x = 0.0_f64;
    for i in 0..1_000_000 {
        // An uneven increment that is not a multiple of the step (1/1280 mm).
        x = f64::from(i) * 0.000_123_4;
        sum += i64::from(tracker.update(x).unwrap());
    }
    let expected = (x * 1280.0).round() as i64;
    assert_eq!(sum, expected);
    assert_eq!(i64::from(tracker.current()), expected);
}

#[test]
fn a_bad_position_does_not_move_the_tracker() {
    let mut tracker = StepTracker::new(StepScale::from_steps_per_unit(10.0).unwrap());
    tracker.update(1.0).unwrap();
    assert!(tracker.update(f64::INFINITY).is_err());
    assert_eq!(tracker.current(), 10);
}
