//! LSPB: the seed's worked example (corrected), every parametrisation, and its errors.

use paw_plan::{Lspb, LspbSpec, PlanError, Trajectory};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn the_seeds_worked_example_gives_v40_a80_tb_half_and_q50_at_one_second() {
    let p = Lspb::with_duration_blend(20.0, 80.0, 2.0, 0.25).unwrap();
    assert!(close(p.velocity(), 40.0));
    assert!(close(p.acceleration(), 80.0));
    assert!(close(p.blend_time(), 0.5));
    assert!(close(p.at(1.0).q, 50.0));
    assert!(close(p.at(2.0).q, 80.0));
    assert!(close(p.at(0.0).q, 20.0));
}

#[test]
fn scenario_two_uses_the_distance_not_the_end_position() {
    // tf = (qf − q0) / (V (1 − p)) = 60 / (40 · 0.75) = 2, not 80 / 30.
    let p = Lspb::with_velocity_blend(20.0, 80.0, 40.0, 0.25).unwrap();
    assert!(close(p.duration(), 2.0));
    assert!(close(p.at(1.0).q, 50.0));
}

#[test]
fn a_negative_move_mirrors_the_positive_one() {
    let up = Lspb::with_duration_blend(0.0, 10.0, 3.0, 0.2).unwrap();
    let down = Lspb::with_duration_blend(10.0, 0.0, 3.0, 0.2).unwrap();
    for i in 0..=30 {
        let t = f64::from(i) * 0.1;
        assert!(close(up.at(t).q + down.at(t).q, 10.0));
        assert!(close(up.at(t).qd, -down.at(t).qd));
    }
}

#[test]
fn a_zero_length_move_holds_its_position() {
    for spec in [
        LspbSpec::DurationBlend {
            duration: 2.0,
            blend: 0.3,
        },
        LspbSpec::VelocityBlend {
            velocity: 5.0,
            blend: 0.3,
        },
        LspbSpec::DurationVelocity {
            duration: 2.0,
            velocity: 5.0,
        },
        LspbSpec::VelocityAccel {
            velocity: 5.0,
            accel: 2.0,
        },
        LspbSpec::DurationAccel {
            duration: 2.0,
            accel: 2.0,
        },
        LspbSpec::AccelBlend {
            accel: 2.0,
            blend: 0.3,
        },
    ] {
        let p = Lspb::new(7.0, 7.0, spec).unwrap();
        for t in [0.0, 0.5, 1.0, 2.0] {
            let s = p.at(t);
            assert_eq!((s.q, s.qd, s.qdd), (7.0, 0.0, 0.0), "{spec:?}");
        }
    }
}

#[test]
fn a_move_too_short_to_reach_the_velocity_is_triangular_with_peak_root_da() {
    let p = Lspb::with_velocity_accel(0.0, 1.0, 100.0, 4.0).unwrap();
    assert!(p.is_triangular());
    assert!(close(p.velocity(), 2.0)); // sqrt(1 · 4)
    assert!(close(p.duration(), 1.0)); // 2 sqrt(1/4)
    assert!(close(p.at(p.duration()).q, 1.0));
}

#[test]
fn a_long_move_with_velocity_and_accel_cruises_at_exactly_the_velocity() {
    let p = Lspb::with_velocity_accel(0.0, 100.0, 10.0, 5.0).unwrap();
    assert!(!p.is_triangular());
    assert!(close(p.velocity(), 10.0));
    assert!(close(p.blend_time(), 2.0));
    assert!(close(p.duration(), 12.0));
}

#[test]
fn duration_and_velocity_solve_the_blend_time() {
    let p = Lspb::new(
        0.0,
        60.0,
        LspbSpec::DurationVelocity {
            duration: 2.0,
            velocity: 40.0,
        },
    )
    .unwrap();
    assert!(close(p.blend_time(), 0.5));
    assert!(close(p.acceleration(), 80.0));
}

#[test]
fn duration_and_accel_solve_the_blend_time() {
    let p = Lspb::new(
        20.0,
        80.0,
        LspbSpec::DurationAccel {
            duration: 2.0,
            accel: 80.0,
        },
    )
    .unwrap();
    assert!(close(p.blend_time(), 0.5));
    assert!(close(p.velocity(), 40.0));
}

#[test]
fn accel_and_blend_solve_the_duration() {
    let p = Lspb::new(
        20.0,
        80.0,
        LspbSpec::AccelBlend {
            accel: 80.0,
            blend: 0.25,
        },
    )
    .unwrap();
    assert!(close(p.duration(), 2.0));
}

#[test]
fn a_blend_outside_zero_to_half_is_an_error() {
    for b in [0.0, -0.1, 0.5000001, 1.0] {
        assert_eq!(
            Lspb::with_duration_blend(0.0, 1.0, 1.0, b),
            Err(PlanError::BlendOutOfRange { value: b })
        );
    }
    assert!(Lspb::with_duration_blend(0.0, 1.0, 1.0, 0.5).is_ok());
}

#[test]
fn a_velocity_too_low_or_too_high_for_the_duration_names_its_bound() {
    let low = LspbSpec::DurationVelocity {
        duration: 2.0,
        velocity: 30.0,
    };
    assert_eq!(
        Lspb::new(0.0, 60.0, low),
        Err(PlanError::VelocityTooLow {
            value: 30.0,
            min: 30.0
        })
    );
    let high = LspbSpec::DurationVelocity {
        duration: 2.0,
        velocity: 61.0,
    };
    assert_eq!(
        Lspb::new(0.0, 60.0, high),
        Err(PlanError::VelocityTooHigh {
            value: 61.0,
            max: 60.0
        })
    );
}

#[test]
fn an_accel_too_low_for_the_duration_names_its_bound() {
    let spec = LspbSpec::DurationAccel {
        duration: 2.0,
        accel: 10.0,
    };
    assert_eq!(
        Lspb::new(0.0, 60.0, spec),
        Err(PlanError::AccelTooLow {
            value: 10.0,
            min: 60.0
        })
    );
}

#[test]
fn non_finite_and_non_positive_inputs_are_errors_that_name_the_input() {
    assert_eq!(
        Lspb::with_duration_blend(f64::NAN, 1.0, 1.0, 0.2),
        Err(PlanError::NonFinite { what: "q0" })
    );
    assert_eq!(
        Lspb::with_duration_blend(0.0, f64::INFINITY, 1.0, 0.2),
        Err(PlanError::NonFinite { what: "qf" })
    );
    assert_eq!(
        Lspb::with_duration_blend(0.0, 1.0, 0.0, 0.2),
        Err(PlanError::NotPositive {
            what: "duration",
            value: 0.0
        })
    );
    assert_eq!(
        Lspb::with_duration_blend(0.0, 1.0, -1.0, 0.2),
        Err(PlanError::NotPositive {
            what: "duration",
            value: -1.0
        })
    );
    assert_eq!(
        Lspb::with_velocity_accel(0.0, 1.0, 1.0, f64::NAN),
        Err(PlanError::NonFinite { what: "accel" })
    );
}

#[test]
fn an_lspb_in_f32_matches_the_seed_example_to_f32_precision() {
    let p = Lspb::<f32>::with_duration_blend(20.0, 80.0, 2.0, 0.25).unwrap();
    assert!((p.at(1.0).q - 50.0).abs() < 1e-4);
    assert!((p.velocity() - 40.0).abs() < 1e-4);
}
