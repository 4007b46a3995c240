//! `paw plan` from the outside: output shape, exact values, exit codes and messages.

mod common;

use std::process::Output;

use common::{example, paw};

/// The seed's worked LSPB example as `paw` arguments.
const SEED_LSPB: &str = "plan lspb --from 20 --to 80 --duration 2 --blend 0.25";

/// Runs `paw` with a whitespace-separated argument line.
fn paw_line(line: &str) -> Output {
    paw(&line.split_whitespace().collect::<Vec<_>>())
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn rows(csv: &str) -> Vec<Vec<f64>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn lspb_prints_the_corrected_seed_example_at_the_given_times() {
    let o = paw_line(&format!("{SEED_LSPB} --at 0,0.5,1,2"));
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().next(), Some("t,q,qd,qdd"));
    let r = rows(&out);
    assert_eq!(r[2], vec![1.0, 50.0, 40.0, 0.0]);
    assert_eq!(r[3][1], 80.0);
}

#[test]
fn lspb_samples_every_three_hundredth_of_a_second_and_ends_exactly_at_tf() {
    let o = paw(&[
        "plan",
        "lspb",
        "--from",
        "0",
        "--to",
        "-10",
        "--velocity",
        "5",
        "--accel",
        "10",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = rows(&stdout(&o));
    // tf = 10/5 + 5/10 = 2.5 s: 750 samples before the end, then t = 2.5.
    assert_eq!(r.len(), 751);
    assert_eq!(r.last().unwrap()[0], 2.5);
    assert_eq!(r.last().unwrap()[1], -10.0);
    assert!(r.iter().all(|row| row[2].abs() <= 5.0 + 1e-12));
}

#[test]
fn an_lspb_combination_that_fixes_nothing_exits_2_naming_the_valid_ones() {
    for args in [
        &["--duration", "2"][..],
        &["--duration", "2", "--velocity", "40", "--accel", "3"],
    ] {
        let mut full = vec!["plan", "lspb", "--from", "0", "--to", "60"];
        full.extend_from_slice(args);
        let o = paw(&full);
        assert_eq!(o.status.code(), Some(2));
        assert!(
            stderr(&o).contains("--duration --velocity"),
            "{}",
            stderr(&o)
        );
        assert!(stdout(&o).is_empty());
    }
}

#[test]
fn an_infeasible_or_non_finite_argument_exits_2_naming_it() {
    let cases = [
        (
            "lspb --from 0 --to 60 --duration 2 --velocity 10",
            "--velocity",
        ),
        ("lspb --from nan --to 60 --duration 2 --blend 0.2", "--from"),
        (
            "lspb --from 0 --to 60 --duration -2 --blend 0.2",
            "--duration",
        ),
        ("lspb --from 0 --to 60 --duration 2 --blend 0.7", "--blend"),
        ("cubic --t0 1 --t1 1 --from 0 --to 1", "--t1"),
        ("cubic --t0 0 --t1 1 --from 0 --to 1 --rate 0", "--rate"),
    ];
    for (args, name) in cases {
        let o = paw_line(&format!("plan {args}"));
        assert_eq!(o.status.code(), Some(2), "{args}");
        assert!(stderr(&o).contains(name), "{args}: {}", stderr(&o));
    }
    let o = paw_line("plan cubic --t0 0 --t1 1 --from 0 --to 1 --format xml");
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn json_output_has_the_csv_columns_as_arrays() {
    let args = [
        "plan", "quintic", "--t0", "0", "--t1", "2", "--from", "1", "--to", "5", "--a0", "1",
        "--a1", "-1",
    ];
    let csv = rows(&stdout(&paw(&args)));
    let mut json_args = args.to_vec();
    json_args.extend(["--format", "json"]);
    let json: serde_json::Value = serde_json::from_str(&stdout(&paw(&json_args))).unwrap();
    let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["t", "q", "qd", "qdd"]);
    assert_eq!(json["q"].as_array().unwrap().len(), csv.len());
    let last = csv.last().unwrap();
    assert_eq!(last[0], 2.0);
    assert!((last[1] - 5.0).abs() < 1e-9 && last[2].abs() < 1e-9 && (last[3] + 1.0).abs() < 1e-9);
    assert!((csv[0][3] - 1.0).abs() < 1e-12);
}

#[test]
fn a_spline_file_prints_every_joint_and_passes_through_its_keypoints() {
    let o = paw(&[
        "plan",
        "spline",
        &example("spline.toml"),
        "--at",
        "0,1.1,2.1,3.1,4.1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(
        out.lines().next(),
        Some("t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3")
    );
    let r = rows(&out);
    let q1 = [30.0, 40.0, 55.0, 62.0, 70.0];
    let qd1 = [0.0, 12.0, 10.0, 8.0, 0.0];
    for i in 0..5 {
        assert!((r[i][1] - q1[i]).abs() < 1e-9 && (r[i][4] - qd1[i]).abs() < 1e-9);
    }
}

#[test]
fn a_c2_spline_file_needs_no_velocities() {
    let o = paw(&["plan", "spline", &example("spline-c2.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = rows(&stdout(&o));
    assert_eq!(r.last().unwrap()[0], 4.1);
}

#[test]
fn a_bad_spline_file_exits_2_naming_the_joint_and_the_problem() {
    let dir = common::scratch("plan-cli");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "times = [0.0, 1.0, 1.0]\nc2 = true\npositions = [[0.0, 1.0, 2.0]]\n",
    )
    .unwrap();
    let o = paw(&["plan", "spline", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("joint 1") && stderr(&o).contains("keypoint 2"),
        "{}",
        stderr(&o)
    );
    std::fs::write(&bad, "times = [0.0, 1.0]\npositions = [[0.0, 1.0]]\n").unwrap();
    let o = paw(&["plan", "spline", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("velocities are required"),
        "{}",
        stderr(&o)
    );
    std::fs::write(&bad, "times = [0.0, 1.0\n").unwrap();
    let o = paw(&["plan", "spline", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("line 1"), "{}", stderr(&o));
}

#[test]
fn plot_writes_png_and_svg_files_and_refuses_other_extensions() {
    let dir = common::scratch("plot-cli");
    let base: Vec<&str> = SEED_LSPB.split_whitespace().chain(["--plot"]).collect();
    for (name, magic) in [("p.png", &b"\x89PNG"[..]), ("p.svg", &b"<svg"[..])] {
        let path = dir.join(name);
        let mut args = base.clone();
        args.push(path.to_str().unwrap());
        let o = paw(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.len() > 1000 && bytes.windows(magic.len()).any(|w| w == magic));
    }
    let mut args = base.clone();
    args.push("p.pdf");
    let o = paw(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--plot"));
}

#[test]
fn a_reader_that_stops_early_ends_paw_plan_quietly_without_a_panic() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_paw"))
        .args([
            "plan",
            "lspb",
            "--from",
            "0",
            "--to",
            "100",
            "--velocity",
            "10",
        ])
        .args(["--accel", "5", "--rate", "50000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read the header and one row, as `| head -2` does, then close the pipe.
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "t,q,qd,qdd");
    drop(out);
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{:?}: {err}", o.status);
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn plan_scurve_prints_one_dof_from_rest_to_rest_in_its_time_optimal_duration() {
    // 10 units at V = A = J = 1: 1 s jerk up, 1 s down, 8 s cruise… 12 s.
    let o = paw_line("plan scurve --from 0 --to 10 --vmax 1 --amax 1 --jmax 1 --at 0,1,6,12");
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.lines().next(), Some("t,q,qd,qdd"));
    let r = rows(&out);
    assert_eq!(r[0], vec![0.0, 0.0, 0.0, 0.0]);
    // After the first second of jerk 1: q = 1/6, q̇ = 1/2, q̈ = 1.
    assert!((r[1][1] - 1.0 / 6.0).abs() < 1e-12 && (r[1][2] - 0.5).abs() < 1e-12);
    assert!((r[1][3] - 1.0).abs() < 1e-12);
    assert!(
        (r[2][1] - 5.0).abs() < 1e-12,
        "the middle at 6 s: {:?}",
        r[2]
    );
    assert_eq!(r[3], vec![12.0, 10.0, 0.0, 0.0]);
}

#[test]
fn plan_scurve_synchronises_several_dofs_from_moving_states_in_json() {
    let o = paw_line(
        "plan scurve --from 0,1,-2 --to 5,-3,0 --v0 0.5,0,-1 --a0 0,0.3,0 --vf 0,0.2,0 \
         --vmax 2 --amax 1,2,3 --jmax 4 --format json --rate 50",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let duration = v["duration"].as_f64().unwrap();
    let t = v["t"].as_array().unwrap();
    assert_eq!(t.last().unwrap().as_f64().unwrap(), duration);
    let last = |key: &str, k: usize| {
        v[key][k]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .as_f64()
            .unwrap()
    };
    let first = |key: &str, k: usize| v[key][k][0].as_f64().unwrap();
    for (k, (q0, qf, v0, vf)) in [
        (0.0, 5.0, 0.5, 0.0),
        (1.0, -3.0, 0.0, 0.2),
        (-2.0, 0.0, -1.0, 0.0),
    ]
    .into_iter()
    .enumerate()
    {
        assert_eq!(v["q"][k].as_array().unwrap().len(), t.len());
        assert!((first("q", k) - q0).abs() < 1e-12 && (first("qd", k) - v0).abs() < 1e-12);
        assert!(
            (last("q", k) - qf).abs() < 1e-9,
            "dof {k} ends on its target"
        );
        assert!((last("qd", k) - vf).abs() < 1e-9 && last("qdd", k).abs() < 1e-9);
        let speeds = v["qd"][k].as_array().unwrap();
        assert!(speeds
            .iter()
            .all(|s| s.as_f64().unwrap().abs() <= 2.0 + 1e-9));
    }
}

#[test]
fn plan_scurve_bad_arguments_exit_2_naming_the_argument() {
    for (line, arg) in [
        (
            "plan scurve --from 0 --to 1 --vmax 0 --amax 1 --jmax 1",
            "--vmax",
        ),
        (
            "plan scurve --from 0 --to 1 --vmax 1 --amax -1 --jmax 1",
            "--amax",
        ),
        (
            "plan scurve --from 0 --to 1 --vmax 1 --amax 1 --jmax nan",
            "--jmax",
        ),
        (
            "plan scurve --from 0 --to inf --vmax 1 --amax 1 --jmax 1",
            "--to",
        ),
        (
            "plan scurve --from 0,1,2 --to 1,2 --vmax 1 --amax 1 --jmax 1",
            "--to",
        ),
        (
            "plan scurve --from 0 --to 1 --vf 2 --vmax 1 --amax 1 --jmax 1",
            "--vf",
        ),
        (
            "plan scurve --from 0 --to 1 --af 3 --vmax 1 --amax 1 --jmax 1",
            "--af",
        ),
        (
            "plan scurve --from 0 --to 1 --v0 nan --vmax 1 --amax 1 --jmax 1",
            "--v0",
        ),
        (
            "plan scurve --from 0 --to 1 --vmax 1 --amax 1 --jmax 1 --rate 0",
            "--rate",
        ),
        (
            "plan scurve --from 0 --to 1 --vmax 1 --amax 1 --jmax 1 --compare",
            "--compare",
        ),
    ] {
        let o = paw_line(line);
        assert_eq!(o.status.code(), Some(2), "{line}: {}", stderr(&o));
        assert!(stderr(&o).contains(arg), "{line}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{line}: nothing printed");
    }
}

#[test]
fn plan_scurve_plots_the_s_curve_against_the_trapezoid() {
    let dir = common::scratch("scurve-plot");
    let png = dir.join("s.png");
    let o = paw(&[
        "plan",
        "scurve",
        "--from",
        "0",
        "--to",
        "10",
        "--vmax",
        "4",
        "--amax",
        "4",
        "--jmax",
        "16",
        "--compare",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::metadata(&png).unwrap().len() > 10_000,
        "a plot was drawn"
    );
}

#[test]
fn a_motion_far_shorter_than_a_sample_period_still_has_its_t_zero_row() {
    let o = paw(&[
        "plan",
        "lspb",
        "--from",
        "0",
        "--to",
        "10",
        "--velocity",
        "1e308",
        "--accel",
        "1e308",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<&str> = out.lines().collect();
    assert_eq!(rows.len(), 3, "the header, t = 0 and the end: {out}");
    assert!(rows[1].starts_with("0,0,"), "{out}");
    assert!(rows[2].split(',').nth(1) == Some("10"), "{out}");
}

#[test]
fn a_plot_into_a_folder_that_does_not_exist_fails_before_anything_is_computed() {
    let o = paw(&[
        "plan",
        "scurve",
        "--from",
        "0",
        "--to",
        "10",
        "--vmax",
        "1",
        "--amax",
        "1",
        "--jmax",
        "1",
        "--plot",
        "/nonexistent/x.png",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--plot") && err.contains("/nonexistent"),
        "{err}"
    );
    assert!(!err.contains("backend error"), "{err}");
    assert!(o.stdout.is_empty(), "nothing computed or printed");
}

#[test]
fn plan_scurve_sync_phase_keeps_a_straight_line_straight_and_says_when_it_cannot() {
    let line = "plan scurve --from 1,-2,0.5 --to 7,3,-4 --vmax 2,1.5,3 --amax 3,5,2 --jmax 9,7,12 \
                --format csv --rate 200";
    let off = |o: &std::process::Output| {
        let (d, a) = ([6.0, 5.0, -4.5], [1.0, -2.0, 0.5]);
        let len = (36.0f64 + 25.0 + 20.25).sqrt();
        rows(&stdout(o))
            .iter()
            .map(|r| {
                let p: [f64; 3] = core::array::from_fn(|k| r[1 + k] - a[k]);
                let along = (0..3).map(|k| p[k] * d[k] / len).sum::<f64>();
                (0..3)
                    .map(|k| (p[k] - along * d[k] / len).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
    };
    let phase = paw_line(&format!("{line} --sync phase"));
    assert!(phase.status.success(), "{}", stderr(&phase));
    assert!(off(&phase) < 1e-9, "phase: {} off the line", off(&phase));
    assert!(!stderr(&phase).contains("time-synchronised"));
    let time = paw_line(line);
    assert!(
        off(&time) > 1e-3,
        "time sync bends the path: {}",
        off(&time)
    );
    // A start moving off the line: time synchronised, and told.
    let off_line = paw_line(&format!("{line} --v0 0.5,0,0 --sync phase"));
    assert!(off_line.status.success(), "{}", stderr(&off_line));
    assert!(
        stderr(&off_line).contains("time-synchronised"),
        "{}",
        stderr(&off_line)
    );
}
