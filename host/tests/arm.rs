//! `paw plan arm` and `paw plan field` from the outside.

mod common;

use common::{example, example_with, paw};

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Tool position of the example's arm (500/400/100 mm) for joint angles in degrees.
fn tool(q: &[f64]) -> (f64, f64) {
    let l = [500.0, 400.0, 100.0];
    let (mut x, mut y, mut th) = (0.0, 0.0, 0.0f64);
    for i in 0..3 {
        th += q[i].to_radians();
        x += l[i] * th.cos();
        y += l[i] * th.sin();
    }
    (x, y)
}

#[test]
fn the_seeds_line_is_sampled_at_300_hz_and_passes_through_every_keypoint() {
    let o = paw(&["plan", "arm", &example("arm-line.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        text.lines().next(),
        Some("t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3")
    );
    let r = rows(&text);
    assert_eq!(
        r.last().unwrap()[0],
        4.1,
        "the last sample is exactly the end"
    );
    assert_eq!(r.len(), 1231);
    for (t, x) in [
        (0.0, 200.0),
        (1.1, 300.0),
        (2.1, 400.0),
        (3.1, 500.0),
        (4.1, 600.0),
    ] {
        let row = r
            .iter()
            .min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs()))
            .unwrap();
        if (row[0] - t).abs() < 1e-9 {
            let (px, py) = tool(&row[1..4]);
            assert!(
                (px - x).abs() < 1e-9 && (py - 300.0).abs() < 1e-9,
                "t={t}: ({px}, {py})"
            );
        }
    }
    assert!(stderr(&o).contains("worst deviation"), "{}", stderr(&o));
}

#[test]
fn keypoints_lists_joint_states_and_the_a_kp_coefficients_that_reproduce_them() {
    keypoints_match_their_coefficients(&example("arm-line.toml"));
}

#[test]
fn keypoints_of_a_c2_spline_list_the_velocities_the_spline_runs_not_the_inverse_jacobians() {
    // The C² spline keeps only the end velocities: at keypoint 2 the elbow runs −7.980°/s,
    // where J⁻¹v of the keypoint's 100 mm/s says −6.167°/s (what was printed before).
    let file = example_with("arm-line.toml", "spline = \"hermite\"", "spline = \"c2\"");
    let kp = keypoints_match_their_coefficients(file.to_str().unwrap());
    let second = &kp[1][5..8];
    assert!(
        second.iter().any(|v| (v + 7.980).abs() < 5e-4),
        "keypoint 2 velocities {second:?}"
    );
    assert!(
        !second.iter().any(|v| (v + 6.167).abs() < 5e-4),
        "{second:?}"
    );
}

/// `paw plan arm FILE --keypoints`: every segment's coefficients reproduce the listed keypoint
/// positions and velocities at both ends; the keypoint rows.
fn keypoints_match_their_coefficients(file: &str) -> Vec<Vec<f64>> {
    let o = paw(&["plan", "arm", file, "--keypoints"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let (kp, coef) = text.split_once("\nsegment,joint,a0,a1,a2,a3\n").unwrap();
    let kp = rows(kp);
    let coef = rows(&format!("h\n{coef}"));
    assert_eq!(kp.len(), 5);
    assert_eq!(coef.len(), 4 * 3, "4 segments × 3 joints");
    let times = [0.0, 1.1, 2.1, 3.1, 4.1];
    for c in &coef {
        let (seg, joint) = (c[0] as usize - 1, c[1] as usize);
        for (end, t) in [(seg, times[seg]), (seg + 1, times[seg + 1])] {
            let q = c[2] + c[3] * t + c[4] * t * t + c[5] * t * t * t;
            let qd = c[3] + 2.0 * c[4] * t + 3.0 * c[5] * t * t;
            assert!(
                (q - kp[end][1 + joint]).abs() < 1e-6,
                "segment {} joint {joint} position",
                seg + 1
            );
            assert!(
                (qd - kp[end][4 + joint]).abs() < 1e-6,
                "segment {} joint {joint} velocity",
                seg + 1
            );
        }
    }
    kp
}

#[test]
fn cartesian_mode_keeps_the_tool_on_the_line() {
    let o = paw(&["plan", "arm", &example("arm-line.toml"), "--cartesian"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for r in rows(&String::from_utf8_lossy(&o.stdout)) {
        let (_, y) = tool(&r[1..4]);
        assert!((y - 300.0).abs() < 1e-9, "t = {}: y = {y}", r[0]);
    }
}

#[test]
fn the_seeds_own_links_cannot_reach_and_the_error_names_the_keypoint() {
    let file = example_with(
        "arm-line.toml",
        "[500.0, 400.0, 100.0]",
        "[400.0, 300.0, 100.0]",
    );
    let o = paw(&["plan", "arm", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("keypoint 5") && stderr(&o).contains("unreachable"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn pid_tracks_the_trajectory_and_reports_errors_per_joint() {
    let o = paw(&["plan", "arm", &example("arm-line.toml"), "--pid"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    for j in 1..=3 {
        assert!(
            err.contains(&format!("joint {j}: tracking error RMS")),
            "{err}"
        );
    }
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.lines().next().unwrap().ends_with("qa1,qa2,qa3"));
    for r in rows(&text) {
        for j in 0..3 {
            assert!(
                (r[1 + j] - r[10 + j]).abs() < 0.1,
                "actual stays within 0.1° of desired"
            );
        }
    }
}

#[test]
fn send_streams_the_joint_segments_and_the_board_ends_at_the_last_keypoint() {
    let o = paw(&["plan", "arm", &example("arm-line.toml"), "--send"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    // Last keypoint: q = (1.4605°, 74.0380°, −165.4985°); 10:1 gear, 1.8°, 1/16 → 88.889
    // steps/° (sent as 88 889 thousandths): the nearest steps are 130, 6581, −14711.
    for (j, steps) in [
        (1, "x 1.462° (130 steps)"),
        (2, "y 74.036° (6581 steps)"),
        (3, "z -165.499° (-14711 steps)"),
    ] {
        assert!(out.contains(&format!("q{j} stepper {steps}")), "{out}");
    }
}

#[test]
fn a_field_reaches_its_goal_around_two_obstacles() {
    let o = paw(&["plan", "field", &example("field-two-obstacles.toml")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = rows(&String::from_utf8_lossy(&o.stdout));
    let last = r.last().unwrap();
    assert!((last[1] - 10.0).hypot(last[2] - 10.0) < 0.1);
    assert!(stderr(&o).contains("reached"));
}

#[test]
fn a_symmetric_field_reports_a_local_minimum_with_exit_status_3() {
    let o = paw(&["plan", "field", &example("field-local-minimum.toml")]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("local minimum at ("), "{}", stderr(&o));
}

#[test]
fn a_field_out_of_iterations_exits_with_status_4() {
    let file = example_with(
        "field-two-obstacles.toml",
        "max_iterations = 2000",
        "max_iterations = 20",
    );
    let o = paw(&["plan", "field", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
}

/// `paw plan field examples/field-arm.toml --arm examples/arm-line.toml EXTRA`, which must exit 0.
fn field_arm(extra: &[&str]) -> std::process::Output {
    let (field, arm) = (example("field-arm.toml"), example("arm-line.toml"));
    let mut args = vec!["plan", "field", &field, "--arm", &arm];
    args.extend_from_slice(extra);
    let o = paw(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    o
}

#[test]
fn a_joint_space_field_hands_its_path_to_the_arm_pipeline() {
    let o = field_arm(&[]);
    let r = rows(&String::from_utf8_lossy(&o.stdout));
    assert_eq!(r.last().unwrap()[0], 4.1);
    // Ends on the goal: the last keypoint's pose (600, 300, −90°), not where the descent
    // stopped within its tolerance (600.33, 298.47, −90.79° before).
    let end = &r.last().unwrap()[1..4];
    let (x, y) = tool(end);
    let phi: f64 = end.iter().sum();
    assert!(
        (x - 600.0).abs() < 1e-6 && (y - 300.0).abs() < 1e-6,
        "tool at ({x}, {y})"
    );
    assert!((phi + 90.0).abs() < 1e-6, "φ = {phi}");
    assert!(stderr(&o).contains("keypoints handed"));
}

#[test]
fn the_field_steers_every_link_end_clear_of_the_obstacle_a_plain_joint_move_would_hit() {
    use paw_plan::kin::field::Obstacle;
    let arm = paw_plan::kin::planar::PlanarArm::new([500.0, 400.0, 100.0]).unwrap();
    let obstacle = [Obstacle {
        center: [390.0, 455.0],
        radius: 30.0,
    }];
    let r = rows(&String::from_utf8_lossy(&field_arm(&[]).stdout));
    let q = |row: &Vec<f64>| [row[1], row[2], row[3]];
    let steered = r
        .iter()
        .map(|row| paw_arm::field_arm::clearance(&arm, &q(row), &obstacle))
        .fold(f64::INFINITY, f64::min);
    assert!(
        steered > 0.0,
        "a link end came {steered:.3} mm into the obstacle"
    );
    // The same ends, joined by a straight line in joint space: the wrist goes through it.
    let (a, b) = (q(&r[0]), q(r.last().unwrap()));
    let plain = (0..=200)
        .map(|k| {
            let s = f64::from(k) / 200.0;
            let p: [f64; 3] = core::array::from_fn(|j| a[j] + (b[j] - a[j]) * s);
            paw_arm::field_arm::clearance(&arm, &p, &obstacle)
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        plain < 0.0,
        "the plain move clears it by {plain:.3} mm: no test of the field"
    );
}

#[test]
fn a_joint_space_field_draws_its_plot_when_asked() {
    let png = std::env::temp_dir().join(format!("paw-field-arm-{}.png", std::process::id()));
    let _ = std::fs::remove_file(&png);
    field_arm(&["--plot", png.to_str().unwrap()]);
    let bytes = std::fs::read(&png).expect("the plot was written");
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 1000);
}
