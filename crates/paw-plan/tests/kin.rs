//! Kinematics and potential fields.

use core::f64::consts::PI;

use nalgebra::{Matrix4, Vector3};
use paw_plan::kin::field::{Descent, Field, Obstacle, Outcome};
use paw_plan::kin::planar::{Elbow, PlanarArm};
use paw_plan::kin::serial::{Dh, SerialChain};
use paw_plan::kin::unwrap_angles;
use paw_plan::PlanError;
use proptest::prelude::*;

fn arm() -> PlanarArm<3> {
    PlanarArm::new([400.0, 350.0, 100.0]).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn inverse_kinematics_undoes_forward_kinematics_on_both_branches(
        q1 in -PI..PI, q2 in 0.05..(PI - 0.05), q3 in -PI..PI, up in any::<bool>(),
    ) {
        let (q2, elbow) = if up { (-q2, Elbow::Up) } else { (q2, Elbow::Down) };
        let a = arm();
        let pose = a.forward(&[q1, q2, q3]);
        let q = a.inverse(&pose, elbow).unwrap();
        let back = a.forward(&q);
        prop_assert!((back - pose).abs().max() < 1e-9 * 1000.0, "{back} vs {pose}");
        prop_assert!((q[1] - q2).abs() < 1e-9, "branch kept: {} vs {q2}", q[1]);
    }

    #[test]
    fn the_jacobian_equals_finite_differences_of_forward_kinematics(q in prop::array::uniform3(-PI..PI)) {
        let a = arm();
        let j = a.jacobian(&q);
        let h = 1e-6;
        for k in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let d = (a.forward(&qp) - a.forward(&qm)) / (2.0 * h);
            for r in 0..3 {
                prop_assert!((j[(r, k)] - d[r]).abs() < 1e-5 * 1000.0, "J[{r},{k}]");
            }
        }
    }

    #[test]
    fn the_dh_chain_jacobian_equals_finite_differences(q in prop::array::uniform6(-PI..PI)) {
        let c = puma();
        let j = c.jacobian(&q);
        let h = 1e-6;
        for k in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let (tp, tm) = (c.forward(&qp), c.forward(&qm));
            for r in 0..3 {
                let d = (tp[(r, 3)] - tm[(r, 3)]) / (2.0 * h);
                prop_assert!((j[(r, k)] - d).abs() < 1e-4, "linear J[{r},{k}]: {} vs {d}", j[(r, k)]);
            }
        }
    }
}

/// A PUMA-560-like 6R chain (mm).
fn puma() -> SerialChain<6> {
    let h = PI / 2.0;
    let dh = [
        Dh {
            a: 0.0,
            alpha: h,
            d: 670.0,
            offset: 0.0,
        },
        Dh {
            a: 432.0,
            alpha: 0.0,
            d: 0.0,
            offset: 0.0,
        },
        Dh {
            a: 20.0,
            alpha: -h,
            d: 149.0,
            offset: 0.0,
        },
        Dh {
            a: 0.0,
            alpha: h,
            d: 433.0,
            offset: 0.0,
        },
        Dh {
            a: 0.0,
            alpha: -h,
            d: 0.0,
            offset: 0.0,
        },
        Dh {
            a: 0.0,
            alpha: 0.0,
            d: 56.0,
            offset: 0.0,
        },
    ];
    SerialChain {
        dh,
        limits: [(-PI, PI); 6],
    }
}

#[test]
fn damped_least_squares_reaches_a_reachable_pose_of_a_six_joint_chain() {
    let c = puma();
    let goal_q = [0.3, -0.4, 0.5, 0.2, 0.6, -0.1];
    let target: Matrix4<f64> = c.forward(&goal_q);
    let q = c
        .inverse(&target, [0.2, -0.3, 0.4, 0.1, 0.5, 0.0], 1e-6, 500)
        .unwrap();
    let reached = c.forward(&q);
    assert!((reached - target).abs().max() < 1e-5);
}

#[test]
fn joint_limits_hold_and_an_unreachable_pose_is_not_converged() {
    let mut c = puma();
    c.limits = [(-0.1, 0.1); 6];
    let target = c.forward(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    assert!(matches!(
        c.inverse(&target, [0.0; 6], 1e-6, 200),
        Err(PlanError::NotConverged { .. })
    ));
}

#[test]
fn an_unreachable_target_is_an_error_with_the_reach() {
    let e = arm()
        .inverse(&Vector3::new(2000.0, 0.0, 0.0), Elbow::Down)
        .unwrap_err();
    assert!(
        matches!(e, PlanError::Unreachable { max, .. } if max == 750.0),
        "{e:?}"
    );
}

#[test]
fn a_stretched_arm_is_singular_for_joint_velocities() {
    let a = arm();
    let q = [0.0, 0.0, 0.0];
    assert!(matches!(
        a.joint_velocity(&q, &Vector3::new(0.0, 10.0, 0.0)),
        Err(PlanError::Singular { .. })
    ));
    let q = [0.3, 1.0, -0.5];
    let v = Vector3::new(5.0, -3.0, 0.1);
    let qd = a.joint_velocity(&q, &v).unwrap();
    let back = a.jacobian(&q) * Vector3::from(qd);
    assert!((back - v).abs().max() < 1e-9);
}

#[test]
fn joint_torques_are_the_jacobian_transpose_times_the_force() {
    let a = arm();
    // Stretched along x, a vertical force F at the tool loads joint 1 with F · 850.
    let t = a.torques(&[0.0, 0.0, 0.0], &Vector3::new(0.0, 2.0, 0.0));
    assert!(
        (t[0] - 1700.0).abs() < 1e-9 && (t[1] - 900.0).abs() < 1e-9 && (t[2] - 200.0).abs() < 1e-9
    );
}

#[test]
fn unwrapping_never_lets_consecutive_angles_jump_by_a_turn() {
    let mut a = [3.0, -3.1, 3.05, -3.0, 0.1];
    unwrap_angles(&mut a);
    assert!(a.windows(2).all(|w| (w[1] - w[0]).abs() <= PI));
    assert!((a[1] - (-3.1 + 2.0 * PI)).abs() < 1e-12);
}

fn field(obstacles: &[([f64; 2], f64)]) -> Field<2> {
    let mut f = Field {
        goal: [10.0, 10.0],
        zeta: 1.0,
        d_star: 2.0,
        eta: 1.0,
        rho0: 2.0,
        obstacles: heapless::Vec::new(),
    };
    for &(center, radius) in obstacles {
        f.obstacles.push(Obstacle { center, radius }).unwrap();
    }
    f
}

#[test]
fn a_field_reaches_its_goal_around_two_obstacles_without_touching_them() {
    let f = field(&[([4.0, 6.0], 1.0), ([7.0, 5.0], 1.0)]);
    let mut closest = f64::INFINITY;
    let out = f.descend([0.0, 0.0], 0.05, 0.05, 2000, |_, q| {
        for o in &f.obstacles {
            closest = closest.min(((q[0] - o.center[0]).hypot(q[1] - o.center[1])) - o.radius);
        }
    });
    assert!(matches!(out, Outcome::Reached(_)), "{out:?}");
    assert!(closest > 0.0, "the path entered an obstacle ({closest})");
}

#[test]
fn an_obstacle_centred_on_the_start_goal_line_is_reported_as_a_local_minimum() {
    let f = field(&[([5.0, 5.0], 1.0)]);
    let out = f.descend([0.0, 0.0], 0.05, 0.05, 5000, |_, _| {});
    let Outcome::Stuck(at) = out else {
        panic!("{out:?}")
    };
    // Stuck in front of the obstacle, on the line.
    assert!((at[0] - at[1]).abs() < 1e-6 && at[0] < 5.0 - 1.0, "{at:?}");
}

#[test]
fn the_force_is_the_negative_gradient_of_the_potential() {
    let f = field(&[([4.0, 6.0], 1.0)]);
    for q in [[1.0, 1.0], [3.0, 4.0], [9.0, 9.5], [4.0, 3.5]] {
        let g = f.force(&q);
        let h = 1e-6;
        let dx = (f.potential(&[q[0] + h, q[1]]) - f.potential(&[q[0] - h, q[1]])) / (2.0 * h);
        let dy = (f.potential(&[q[0], q[1] + h]) - f.potential(&[q[0], q[1] - h])) / (2.0 * h);
        assert!(
            (g[0] + dx).abs() < 1e-5 && (g[1] + dy).abs() < 1e-5,
            "{q:?}"
        );
    }
}

#[test]
fn a_joint_space_field_brings_the_arm_to_its_goal_with_every_link_end_clear_of_the_obstacle() {
    let a = PlanarArm::new([500.0, 400.0, 100.0]).unwrap();
    let q0 = a
        .inverse(&Vector3::new(200.0, 300.0, -PI / 2.0), Elbow::Down)
        .unwrap();
    let q1 = a
        .inverse(&Vector3::new(600.0, 300.0, -PI / 2.0), Elbow::Down)
        .unwrap();
    let mut f = Field {
        goal: [0.0, 0.0],
        zeta: 1.0,
        d_star: 100.0,
        eta: 2e7,
        rho0: 80.0,
        obstacles: heapless::Vec::new(),
    };
    f.obstacles
        .push(Obstacle {
            center: [420.0, 480.0],
            radius: 40.0,
        })
        .unwrap();
    let mut clear = f64::INFINITY;
    let out = f.descend_arm(
        &a,
        (q0, q1),
        Descent {
            step: 0.005,
            tolerance: 0.01,
            max_iterations: 5000,
        },
        |_, q| {
            for p in a.link_ends(q) {
                clear = clear.min((p[0] - 420.0).hypot(p[1] - 480.0) - 40.0);
            }
        },
    );
    assert!(matches!(out, Outcome::Reached(_)), "{out:?}");
    assert!(clear > 0.0, "a link end entered the obstacle ({clear})");
}
