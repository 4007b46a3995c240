//! Real G-code files from other projects, run through `paw check`, `paw send` and the GRBL door:
//! which are accepted, which refused and why, each refusal where Grbl 1.1 would refuse and with
//! its `error:N`.
//!
//! The corpus is the test fixtures that cncjs' own G-code libraries publish on npm —
//! `gcode-toolpath` 2.2.0 (16 files: arcs in every plane, G92 offsets, coordinate systems, a T2Laser
//! image, a CAM file with tool changes, helical thread milling) and `gcode-parser` 1.3.6 (4 files:
//! inch circles, spaces, checksums) — both MIT-licensed, © Cheton Wu. They are installed from the
//! npm registry by the test (as the front-door tests install cncjs), never kept in this repository.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::door::{Door, Line};
use common::{paw, scratch};

/// The packages, and the folder of each that holds its fixtures.
const PACKAGES: [(&str, &str); 2] = [
    ("gcode-toolpath@2.2.0", "gcode-toolpath-2.2.0"),
    ("gcode-parser@1.3.6", "gcode-parser-1.3.6"),
];

/// What a reader makes of a file: every line taken, or the first refused (1-based line, and
/// for the GRBL door the `error:N` Grbl 1.1 gives there).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Outcome {
    Ok,
    Refused(usize, u8),
}

use Outcome::{Ok as Taken, Refused};

/// Every file: what `paw check` (paw's dialect) and the GRBL door (Grbl's) make of it, and why.
const CASES: [(&str, Outcome, Outcome, &str); 20] = [
    ("arc-no-plane.nc", Taken, Taken, "G2/G3 by I J in the default plane"),
    ("arc-r.nc", Refused(3, 0), Refused(3, 22), "`G02` alone sets the mode; `X0Y20` is then an arc with no F ever given (Grbl: error:22, undefined feed rate)"),
    ("arc-xy-plane.nc", Taken, Taken, "G17 arcs"),
    ("arc-yz-plane.nc", Taken, Taken, "G19 arcs"),
    ("arc-zx-plane.nc", Taken, Taken, "G18 arcs"),
    ("circle.nc", Taken, Taken, "a full circle by I J"),
    ("coordinate.nc", Taken, Taken, "G54 … G59 selected in turn"),
    ("dwell.nc", Taken, Taken, "G4 P and G4 S (P: ms in paw's dialect, s in Grbl's)"),
    ("feedrate.nc", Taken, Taken, "G93 then G94"),
    ("g92offset.nc", Taken, Refused(28, 26), "a bare `g92`: paw's (and Marlin's) zeroes every axis, Grbl's needs axis words (error:26)"),
    ("helical-thread-milling.nc", Refused(2, 0), Refused(2, 20), "G42 cutter compensation: neither has it (Grbl: error:20)"),
    ("linear.nc", Taken, Taken, "G53 Z0., G55, S M3, M6 T2: the tool change skipped with a warning (Grbl 1.1 has no M6: paw's door is more lenient there)"),
    ("motion.nc", Refused(4, 0), Refused(1, 26), "paw: line 4, `G2 X0Y0 R0`, an R arc back to its start (Grbl's error:33); Grbl stops earlier, at the bare `G92` of line 1 (error:26)"),
    ("one-inch-circle.nc", Taken, Taken, "G20 arcs"),
    ("t2laser.nc", Taken, Taken, "a laser image: G92 X42.2 Y49.95 origin, S per move, M6 T1 skipped"),
    ("units.nc", Taken, Taken, "G20 then G21"),
    ("circle-inch.gcode", Taken, Taken, "G20 arcs"),
    ("circle.gcode", Taken, Taken, "a full circle"),
    ("spaces.gcode", Taken, Taken, "words with spaces inside"),
    ("special-fields.gcode", Refused(8, 0), Refused(3, 1), "`*` checksums: paw checks them (line 8's is wrong), Grbl has none (error:1 at the first `*`)"),
];

/// The packages' fixtures, installed under target/clients/corpus (once): file name → path.
fn corpus() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/clients/corpus");
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    for (spec, folder) in PACKAGES {
        let unpacked = dir.join(folder);
        if !unpacked.join("package.json").is_file() {
            let out = Command::new("npm")
                .args(["pack", "--silent", spec, "--pack-destination"])
                .arg(&dir)
                .output()
                .expect("npm runs (install Node.js and npm)");
            assert!(
                out.status.success(),
                "npm could not fetch {spec} (is the npm registry reachable?): {}",
                String::from_utf8_lossy(&out.stderr)
            );
            std::fs::create_dir_all(&unpacked).unwrap();
            let tgz = dir.join(format!("{folder}.tgz"));
            let untar = Command::new("tar")
                .arg("xzf")
                .arg(&tgz)
                .args(["--strip-components=1", "-C"])
                .arg(&unpacked)
                .status()
                .unwrap();
            assert!(untar.success());
            let licence = std::fs::read_to_string(unpacked.join("package.json")).unwrap();
            assert!(
                licence.contains("\"license\": \"MIT\""),
                "{spec}: {licence}"
            );
        }
        let fixtures = unpacked.join("test/fixtures");
        for e in std::fs::read_dir(&fixtures).unwrap() {
            files.push(e.unwrap().path());
        }
    }
    files.sort();
    files
}

/// What `paw check` makes of `file`.
fn checked(file: &Path) -> Outcome {
    let o = paw(&["check", file.to_str().unwrap()]);
    if o.status.success() {
        return Taken;
    }
    let err = String::from_utf8_lossy(&o.stderr);
    let name = file.display().to_string();
    let first = err
        .lines()
        .filter(|l| !l.contains("warning"))
        .find_map(|l| l.strip_prefix(&format!("{name}:")))
        .unwrap_or_else(|| panic!("{name}: no error line in {err}"));
    Refused(first.split(':').next().unwrap().parse().unwrap(), 0)
}

/// What the GRBL door answers `file`, line by line, up to its first refusal.
fn through_the_grbl_door(file: &Path, dir: &Path) -> Outcome {
    let door = Door::start("--grbl", &[], dir);
    let mut l = Line::open(&door.pty);
    l.reset();
    let text = std::fs::read_to_string(file).unwrap();
    let mut out = Taken;
    for (i, line) in text.lines().enumerate() {
        // A dwell's line is answered when it has run: dwell.nc's `G4 P2000` is 2000 s in
        // Grbl's reading, which the board runs in virtual time — in seconds of the machine's
        // time, more on a loaded one. The wait is for a hung door, not a measure of speed.
        let got = l.ask_within(line, std::time::Duration::from_secs(600));
        let last = got.last().unwrap();
        if let Some(n) = last.strip_prefix("error:") {
            out = Refused(i + 1, n.parse().unwrap());
            break;
        }
        assert_eq!(last, "ok", "{}:{}: {got:?}", file.display(), i + 1);
    }
    door.finish();
    out
}

#[test]
fn every_file_of_the_corpus_is_taken_or_refused_where_and_as_grbl_would() {
    let files = corpus();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let listed: Vec<&str> = CASES.iter().map(|c| c.0).collect();
    let mut sorted = listed.clone();
    sorted.sort();
    let mut found: Vec<&str> = names.iter().map(String::as_str).collect();
    found.sort();
    assert_eq!(found, sorted, "the corpus is the files listed");
    let dir = scratch("corpus");
    for (name, paws, grbls, why) in CASES {
        let file = &files[names.iter().position(|n| n == name).unwrap()];
        assert_eq!(checked(file), paws, "paw check {name}: {why}");
        let sent = paw(&["send", file.to_str().unwrap(), "--quiet"]);
        let err = String::from_utf8_lossy(&sent.stderr);
        match paws {
            Taken => assert!(sent.status.success(), "paw send {name}: {err}"),
            Refused(..) => assert!(
                !sent.status.success() && err.contains("nothing sent"),
                "paw send {name}: {err}"
            ),
        }
        assert_eq!(
            through_the_grbl_door(file, &dir),
            grbls,
            "the GRBL door on {name}: {why}"
        );
    }
}
