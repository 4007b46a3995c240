//! What a careful user tripped on (issue 32), each as that user met it: errors that name the
//! wrong thing, a check that said it sent nothing, a byte-order mark, flags that were ignored.

mod common;

use common::{paw, scratch};

fn run(args: &[&str]) -> (bool, String, String) {
    let o = paw(args);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn an_unsupported_microstep_names_its_line_column_driver_and_divisors() {
    let dir = scratch("careful-microstep");
    let g = dir.join("t.gcode");
    std::fs::write(&g, "G1 X1 F100\nM350 X32\n").unwrap();
    let (ok, _, err) = run(&["check", g.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains(
            "t.gcode:2:6: 32 is not a divisor the a4988 driver can select (1, 2, 4, 8, 16)"
        ),
        "{err}"
    );
    let cfg = dir.join("m.toml");
    std::fs::write(&cfg, "[axis.x]\nmicrostep = 32\n").unwrap();
    let (ok, _, err) = run(&[
        "check",
        g.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("m.toml: axis.x.microstep: 32 is not a divisor the a4988 driver"),
        "{err}"
    );
    assert!(!err.contains(":0:"), "no line 0: {err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn paw_check_never_says_nothing_sent_and_prints_the_planned_time_as_paw_send_does() {
    let dir = scratch("careful-check");
    let bad = dir.join("bad.gcode");
    std::fs::write(&bad, "G1 X1 F100\nG1 X2 Q1\n").unwrap();
    let (ok, _, err) = run(&["check", bad.to_str().unwrap()]);
    assert!(!ok && err.contains("1 error(s) in"), "{err}");
    assert!(!err.contains("nothing sent"), "{err}");
    let good = dir.join("good.gcode");
    // A dwell of 0.85 s: `paw check` once said "planned 0.9 s".
    std::fs::write(&good, "G4 P850\n").unwrap();
    let (ok, out, _) = run(&["check", good.to_str().unwrap()]);
    assert!(ok && out.contains("planned 0.85 s"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_byte_order_mark_at_the_start_of_a_file_is_skipped() {
    let dir = scratch("careful-bom");
    let f = dir.join("bom.gcode");
    std::fs::write(&f, b"\xEF\xBB\xBFG21\nG1 X1 F100\n").unwrap();
    let (ok, out, err) = run(&["check", f.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("1 moves"), "{out}");
    let (ok, _, err) = run(&["send", f.to_str().unwrap(), "--quiet"]);
    assert!(ok, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn paw_jog_without_a_port_jogs_the_simulated_board_as_paw_send_would() {
    let o = common::paw_fed(&["jog"], &[(0, b"X 1\n"), (0, b"Y -2\n")]);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        err.contains("no --port: jogging the simulated board"),
        "{err}"
    );
    assert!(out.contains("at X1.000 Y-2.000 Z0.000"), "{out}");
}

#[test]
fn the_simulated_bootloader_writes_its_dump_when_it_is_stopped_by_a_signal() {
    let dir = scratch("careful-dump");
    let dump = dir.join("flash.bin");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_paw"))
        .args(["sim", "--bootloader", "--dump", dump.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let path = common::first_line(&mut child);
    assert!(path.starts_with("/dev/"), "{path}");
    let pid = child.id().to_string();
    assert!(std::process::Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    assert!(child.wait().unwrap().success());
    let mem = std::fs::read(&dump).unwrap();
    assert_eq!(mem.len(), 1024 * 1024, "the whole flash");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_arm_cartesian_honours_at_and_keypoints_honours_the_format() {
    let arm = common::example("arm-line.toml");
    let (ok, out, err) = run(&["plan", "arm", &arm, "--cartesian", "--at", "0,2.05,4.1"]);
    assert!(ok, "{err}");
    assert_eq!(
        out.lines().count(),
        4,
        "a header and the three times: {out}"
    );
    assert!(out.lines().nth(2).unwrap().starts_with("2.05,"), "{out}");
    let (ok, out, err) = run(&["plan", "arm", &arm, "--keypoints", "--format", "json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["keypoints"].as_array().unwrap().len(), 5);
    assert_eq!(
        v["segments"].as_array().unwrap().len(),
        12,
        "4 segments × 3 joints"
    );
    let (ok, out, _) = run(&["plan", "arm", &arm, "--keypoints"]);
    assert!(ok);
    let tables: Vec<&str> = out.split("\n\n").collect();
    assert_eq!(
        tables.len(),
        2,
        "two CSV tables parted by an empty line: {out}"
    );
    assert!(tables[1].starts_with("segment,joint,a0"), "{out}");
}

/// docs/math.md, as a `&str` to look figures up in.
fn math_md() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/math.md")).unwrap()
}

#[test]
fn the_dc_arm_and_pad_figures_in_the_docs_are_what_their_commands_print() {
    let dir = scratch("careful-figures");
    // The DC arm's loop updates.
    let r = dir.join("dc.json");
    let (ok, _, err) = run(&[
        "plan",
        "arm",
        &common::example("arm-dc.toml"),
        "--send",
        "--config",
        &common::example("arm-dc.machine.toml"),
        "--report",
        r.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    let updates = v["dc_joints"][0]["updates"].as_u64().unwrap();
    let thousands = format!("{} {:03} updates each", updates / 1000, updates % 1000);
    assert!(
        math_md().contains(&thousands),
        "docs/math.md should say {thousands}"
    );
    // The pad steering for 1 s at 50 mm/s.
    let pad = dir.join("pad.txt");
    std::fs::write(&pad, "0 ABS_X 32767\n1000 ABS_X 0\n500 BTN_START 1\n").unwrap();
    let r = dir.join("pad.json");
    let o = common::paw_fed(
        &[
            "jog",
            "--arm",
            &common::example("arm-line.toml"),
            "--t-nav",
            "0.1",
            "--speed",
            "50",
            "--gamepad-script",
            pad.to_str().unwrap(),
            "--report",
            r.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&r).unwrap()).unwrap();
    let x = format!("x = {:.3} mm", v["final_pose"][0].as_f64().unwrap());
    assert!(math_md().contains(&x), "docs/math.md should say {x}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_drivers_paw_plans_for_an_unset_driver_are_the_simulated_boards() {
    assert!(paw_sim::SIM_DRIVERS
        .iter()
        .all(|d| *d == paw_gcode::config::BOARD_DRIVER));
    let (ok, out, err) = run(&["check", &common::example("weld.gcode"), "--show-config"]);
    assert!(ok, "{err}");
    // The A4988's datasheet figures, as the simulated board times its pulses (was 1900/650).
    let x = out.lines().find(|l| l.starts_with("x ")).unwrap();
    let words: Vec<&str> = x.split_whitespace().collect();
    assert!(
        words
            .windows(3)
            .any(|w| w == ["board's", "(a4988)", "1000/200"]),
        "{out}"
    );
}
