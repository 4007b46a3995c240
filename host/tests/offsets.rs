//! Work offsets through the front doors and `paw send`, as a CNC user meets them: a sender's
//! "zero" button (`G10 L20 P1`), `$#`, `WCO:`, a `G53` parking move, the offsets still there
//! after the door restarts, and a job in work coordinates ending on the machine's steps.

mod common;

use common::door::{mpos, steps, Door, Line};
use common::{paw, scratch};

fn config(dir: &std::path::Path) -> std::path::PathBuf {
    let p = dir.join("mill.toml");
    std::fs::write(&p, "").unwrap();
    p
}

#[test]
fn a_zeroed_work_origin_shows_in_dollar_hash_and_wco_survives_a_restart_and_drives_paw_send() {
    let dir = scratch("offsets-door");
    let cfg = config(&dir);
    let cfg_s = cfg.to_str().unwrap();
    let door = Door::start("--grbl", &["--config", cfg_s], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    for line in ["G0 X10 Y20 Z-1", "G10 L20 P1 X0 Y0 Z0", "G0 X5", "G4 P0"] {
        assert_eq!(l.ask(line).last().unwrap(), "ok", "{line}");
    }
    let hash = l.ask("$#");
    assert!(
        hash.contains(&"[G54:10.000,20.000,-1.000]".to_string()),
        "{hash:?}"
    );
    assert!(
        hash.contains(&"[G55:0.000,0.000,0.000]".to_string()),
        "{hash:?}"
    );
    let s = l.status();
    assert!(s.contains("WCO:10.000,20.000,-1.000"), "{s}");
    assert_eq!(mpos(&s), [15.0, 20.0, -1.0]);
    // A parking macro: machine Z0, whatever the work origin.
    for line in ["G53 G0 Z0", "G4 P0"] {
        assert_eq!(l.ask(line).last().unwrap(), "ok", "{line}");
    }
    assert_eq!(mpos(&l.status()), [15.0, 20.0, 0.0]);
    let (report, _) = door.finish();
    assert_eq!(steps(&report)[..3], [1200, 1600, 0], "80, 80, 400 steps/mm");
    assert_eq!(report["work_offsets"]["system"], "G54");
    // Kept beside the config, as Grbl keeps them in EEPROM.
    let kept = std::fs::read_to_string(dir.join("mill.offsets.toml")).unwrap();
    assert!(kept.contains("G54 = [10.0, 20.0, -1.0]"), "{kept}");
    let door = Door::start("--grbl", &["--config", cfg_s], &dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    assert!(l
        .ask("$#")
        .contains(&"[G54:10.000,20.000,-1.000]".to_string()));
    door.finish();
    // paw send plans in the same work coordinates: X1 Y1 Z0 is machine 11, 21, −1.
    let job = dir.join("job.nc");
    std::fs::write(&job, "G0 X1 Y1 Z0\nG10 L2 P2 X5\n").unwrap();
    let out_report = dir.join("send.json");
    let o = paw(&[
        "send",
        job.to_str().unwrap(),
        "--config",
        cfg_s,
        "--quiet",
        "--report",
        out_report.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("work offsets kept in"), "{err}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_report).unwrap()).unwrap();
    assert_eq!(r["final_position_steps"]["x"], 880);
    assert_eq!(r["final_position_steps"]["y"], 1680);
    assert_eq!(r["final_position_steps"]["z"], -400);
    assert_eq!(r["work_offsets"]["systems_mm"]["G55"][0], 5.0);
    let kept = std::fs::read_to_string(dir.join("mill.offsets.toml")).unwrap();
    assert!(kept.contains("G55 = [5.0, 0.0, 0.0]"), "{kept}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_job_that_is_refused_keeps_none_of_the_offsets_it_would_have_set() {
    let dir = scratch("offsets-refused");
    let cfg = config(&dir);
    let job = dir.join("bad.nc");
    std::fs::write(&job, "G10 L2 P1 X5\nG1 X1\n").unwrap();
    let o = paw(&[
        "send",
        job.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    assert!(!dir.join("mill.offsets.toml").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
