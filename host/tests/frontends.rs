//! Real senders through the front doors, installed from their registries by the test: cncjs
//! (npm) on `paw serve --grbl`, Printrun's printcore (PyPI) on `paw serve --marlin`. Each job
//! must end on the steps `paw send` gives for the same file, with every line run once, in order.
//! No registry, no pass: the install failing fails the test with what to check.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use common::door::{send_steps, steps, Door};
use common::scratch;

/// cncjs and printrun versions the tests run (their APIs are the ones the drivers use).
const CNCJS: &str = "cncjs@1.11.5";
const PRINTRUN: [&str; 2] = ["printrun==2.2.0", "pyserial==3.5"];

static INSTALL: Mutex<()> = Mutex::new(());

fn clients() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/clients")
}

fn driver(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/clients")
        .join(name)
}

/// cncjs installed under target/clients/cncjs (once).
fn cncjs() -> PathBuf {
    let _g = INSTALL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = clients().join("cncjs");
    if !dir.join("node_modules/cncjs/package.json").is_file() {
        std::fs::create_dir_all(&dir).unwrap();
        let out = Command::new("npm")
            .args(["install", "--no-audit", "--no-fund", "--prefix"])
            .arg(&dir)
            .arg(CNCJS)
            .output()
            .expect("npm runs (install Node.js and npm)");
        assert!(
            out.status.success(),
            "npm could not install {CNCJS} (is the npm registry reachable?): {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    dir
}

/// printrun and pyserial installed under target/clients/py (once): the PYTHONPATH.
fn printrun() -> PathBuf {
    let _g = INSTALL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = clients().join("py");
    if !dir.join("printrun/printcore.py").is_file() {
        let out = Command::new("python3")
            .args(["-m", "pip", "install", "--no-deps", "--target"])
            .arg(&dir)
            .args(PRINTRUN)
            .output()
            .expect("python3 runs");
        assert!(
            out.status.success(),
            "pip could not install {PRINTRUN:?} (is PyPI reachable?): {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    dir
}

/// The lines of `text` that put something in the board's queue, trimmed (what the journal
/// must list, in order, once each).
fn queued_lines(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.split(';').next().unwrap().trim().to_string())
        .filter(|l| {
            let w = l.split_whitespace().next().unwrap_or("");
            matches!(w, "G0" | "G1" | "G2" | "G3" | "M3" | "M5" | "M106" | "M107")
        })
        .collect()
}

fn json_line(out: &std::process::Output) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    let last = text.lines().last().unwrap_or("");
    serde_json::from_str(last).unwrap_or_else(|_| {
        panic!(
            "the driver printed {text:?}; stderr {}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// A CAM-style job: spindle, plunge, lines and arcs both ways, retract.
const CAM: &str = "G21 G90 G17 G94\nM3 S800\nG0 Z5\nG0 X2 Y1\nG1 Z-1 F300\nG1 X20 Y1 F900\n\
G2 X30 Y11 I0 J10\nG1 X30 Y30\nG3 X20 Y40 I-10 J0\nG1 X2 Y40\nG2 X2 Y20 R10\nG1 X2 Y1.5\n\
G0 Z5\nM5\nG0 X0 Y0\n";

fn run_cncjs(file: &Path, pty: &str, mode: Option<&str>) -> serde_json::Value {
    let dir = cncjs();
    let mut cmd = Command::new("node");
    cmd.arg(driver("cncjs.js")).arg(&dir).arg(pty).arg(file);
    cmd.args(mode);
    let out = cmd.output().expect("node runs");
    let v = json_line(&out);
    assert!(v.get("error").is_none(), "cncjs: {v}");
    v
}

#[test]
fn cncjs_runs_a_cam_file_with_arcs_to_the_steps_paw_send_gives() {
    let dir = scratch("cncjs-cam");
    let file = dir.join("cam.nc");
    std::fs::write(&file, CAM).unwrap();
    let want = send_steps(&file, &[], &dir);
    let door = Door::start("--grbl", &[], &dir);
    let seen = run_cncjs(&file, &door.pty, None);
    let (report, journal) = door.finish();
    assert_eq!(steps(&report), want);
    let pos = &report["position_mm"];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let cncjs: f64 = seen["mpos"][axis].as_str().unwrap().parse().unwrap();
        assert_eq!(cncjs, pos[k].as_f64().unwrap(), "cncjs' machine {axis}");
    }
    let texts: Vec<String> = journal
        .iter()
        .map(|j| j.1.clone())
        .filter(|t| !t.starts_with("G4"))
        .collect();
    assert_eq!(texts, queued_lines(CAM), "every line once, in order");
}

#[test]
fn cncjs_zeroes_the_work_origin_runs_the_job_there_and_parks_in_machine_coordinates() {
    let dir = scratch("cncjs-zero");
    let file = dir.join("cam.nc");
    std::fs::write(&file, CAM).unwrap();
    let cfg = dir.join("mill.toml");
    std::fs::write(&cfg, "").unwrap();
    let door = Door::start("--grbl", &["--config", cfg.to_str().unwrap()], &dir);
    let seen = run_cncjs(&file, &door.pty, Some("zero"));
    let (report, _) = door.finish();
    // cncjs' "zero" at machine X10 Y20: WCO 10, 20, 0 and the work position 0, 0, 0.
    let zeroed = &seen["zeroed"];
    assert_eq!(zeroed["wco"]["x"], "10.000", "{seen}");
    assert_eq!(zeroed["wco"]["y"], "20.000", "{seen}");
    assert_eq!(zeroed["wpos"]["x"], "0.000", "{seen}");
    // The job ends at work X0 Y0 Z5: machine 10, 20, 5; the macro parks at machine Z0.
    assert_eq!(seen["jobEnd"]["wpos"]["z"], "5.000", "{seen}");
    assert_eq!(seen["jobEnd"]["mpos"]["x"], "10.000", "{seen}");
    assert_eq!(seen["parked"]["mpos"]["z"], "0.000", "{seen}");
    assert_eq!(seen["parked"]["wpos"]["y"], "0.000", "{seen}");
    assert_eq!(steps(&report)[..3], [800, 1600, 0], "80, 80, 400 steps/mm");
    let kept = std::fs::read_to_string(dir.join("mill.offsets.toml")).unwrap();
    assert!(kept.contains("G54 = [10.0, 20.0, 0.0]"), "{kept}");
}

#[test]
fn cncjs_holds_mid_job_stands_still_and_resumes_to_the_same_steps() {
    let dir = scratch("cncjs-hold");
    let mut text = String::from("G21 G90\nG0 Z2\nG1 Z-0.5 F300\n");
    for i in 1..60 {
        let a = f64::from(i) * 0.3;
        let r = f64::from(i) * 0.5;
        text += &format!(
            "G1 X{:.3} Y{:.3} F1500\n",
            10.0 + r * a.cos(),
            10.0 + r * a.sin()
        );
    }
    text += "G1 X10 Y10\nG0 Z5\n";
    let file = dir.join("spiral.nc");
    std::fs::write(&file, &text).unwrap();
    let want = send_steps(&file, &[], &dir);
    let door = Door::start("--grbl", &["--realtime"], &dir);
    let seen = run_cncjs(&file, &door.pty, Some("hold"));
    let (report, journal) = door.finish();
    let hold = &seen["holds"][0];
    assert_eq!(hold["state"], "Hold", "cncjs saw the hold: {seen}");
    assert_eq!(
        hold["before"], hold["after"],
        "the machine stood still while held"
    );
    assert_eq!(steps(&report), want);
    assert_eq!(report["starved"], 0);
    let texts: Vec<String> = journal
        .iter()
        .map(|j| j.1.clone())
        .filter(|t| !t.starts_with("G4"))
        .collect();
    assert_eq!(texts, queued_lines(&text));
}

/// A slicer-style print: temperatures (skipped), E moves, a retraction and its unretract,
/// `G92 E0`, relative E (`M83`), the fan.
const PRINT: &str = "; test print\nG21\nG90\nM82\nM104 S200\nM140 S60\nG92 E0\n\
G1 Z0.3 F3000\nG1 X10 Y10 F6000\nG1 X40 Y10 E1.5 F1800\nG1 X40 Y40 E3.0\n\
G1 E2.0 F2400 ; retract\nG0 X20 Y20 F6000\nG1 E3.0 F2400 ; unretract\nG1 X30 Y30 E3.7 F1800\n\
G92 E0\nM83\nG1 X35 Y32 E0.4\nM106 S128\nG1 X36 Y33 E0.1\nG1 E-0.8 F2400\nG0 Z2 F3000\nM107\n";

#[test]
fn printcore_prints_a_slicer_file_and_gets_a_corrupted_line_resent() {
    let dir = scratch("printcore");
    let file = dir.join("print.gcode");
    std::fs::write(&file, PRINT).unwrap();
    let want = send_steps(&file, &["--lenient"], &dir);
    let py = printrun();
    let door = Door::start("--marlin", &[], &dir);
    // printcore numbers the file's lines from 0; line 11 is `G0 X20 Y20 F6000`.
    let out = Command::new("python3")
        .arg(driver("printcore_run.py"))
        .arg(&door.pty)
        .arg(&file)
        .arg("11")
        .env("PYTHONPATH", &py)
        .output()
        .expect("python3 runs");
    let seen = json_line(&out);
    let (report, journal) = door.finish();
    assert!(seen.get("error").is_none(), "printcore: {seen}");
    assert_eq!(seen["corrupted"].as_array().unwrap().len(), 1, "{seen}");
    assert_eq!(seen["resends"][0], "Resend: 11\n", "{seen}");
    assert_eq!(report["resends"], 1);
    assert_eq!(steps(&report), want, "printcore: {seen}");
    let m114 = seen["m114"].as_str().unwrap();
    assert!(m114.starts_with("X:36.00 Y:33.00 Z:2.00 E:-0.30"), "{m114}");
    let texts: Vec<String> = journal.iter().map(|j| j.1.clone()).collect();
    assert_eq!(texts, queued_lines(PRINT), "every line once, in order");
}
