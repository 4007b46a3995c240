//! The lookahead as a file streams (`Streamer::exact`, what `paw send` and `paw check` plan
//! with) hands out every move exactly as planning each run whole does, holding few moves.

use paw_gcode::{parse_program, MachineConfig, Step, Streamer};

/// Every step of `text` planned whole (the old way: a window of `usize::MAX`) and as it
/// streams, and the most moves the streaming one held at once.
type Steps = Vec<(Step, usize)>;

fn both(text: &str, cfg: &MachineConfig) -> (Steps, Steps, usize) {
    let prog = parse_program("t.gcode", text, cfg);
    let run = |mut s: Streamer| {
        let mut out = Vec::new();
        let mut most = 0;
        for (op, &l) in prog.ops.iter().zip(&prog.lines) {
            s.push(op, l);
            most = most.max(s.waiting());
            while let Some(x) = s.pop() {
                out.push(x);
            }
        }
        s.flush();
        while let Some(x) = s.pop() {
            out.push(x);
        }
        (out, most)
    };
    let (whole, _) = run(Streamer::new(cfg, 200_000, usize::MAX));
    let (exact, most) = run(Streamer::exact(cfg, 200_000));
    (whole, exact, most)
}

/// A surfacing raster: short moves over a wavy Z, arcs at the row ends, tools between.
fn raster(rows: usize, per_row: usize, step: f64) -> String {
    let mut s = String::from("G21 G90\nM3 S1000\nG0 Z1\nG1 Z0 F300\n");
    for r in 0..rows {
        for i in 0..per_row {
            let k = if r % 2 == 0 { i } else { per_row - 1 - i };
            let x = k as f64 * step;
            let z = 0.2 * (x * 0.3).sin();
            s.push_str(&format!("G1 X{x:.3} Y{:.3} Z{z:.4} F3000\n", r as f64));
        }
        let x = if r % 2 == 0 {
            (per_row - 1) as f64 * step
        } else {
            0.0
        };
        s.push_str(&format!(
            "G2 X{x:.3} Y{:.3} I0 J0.5 F1500\n",
            r as f64 + 1.0
        ));
        if r == rows / 2 {
            s.push_str("M5\nG4 P10\nM3 S800\n");
        }
    }
    s
}

#[test]
fn a_raster_of_short_moves_streams_to_the_same_plan_as_planned_whole() {
    let cfg = MachineConfig::default();
    let (whole, exact, most) = both(&raster(12, 300, 0.1), &cfg);
    assert_eq!(whole.len(), exact.len());
    assert!(whole == exact, "a step differs");
    assert!(most < 2_000, "held {most} moves");
}

#[test]
fn tiny_moves_at_a_low_acceleration_stream_to_the_same_plan_as_planned_whole() {
    // 10 µm moves at 6 m/min with 10 mm/s²: the braking distance (1.25 m) spans every move,
    // so nothing settles until the end of the run — up to the window's cap.
    let mut cfg = MachineConfig::default();
    for a in &mut cfg.axes {
        a.max_accel = 10.0;
    }
    let (whole, exact, _) = both(&raster(2, 2_000, 0.01), &cfg);
    assert!(whole == exact, "a step differs");
}

#[test]
fn the_examples_stream_to_the_same_plan_as_planned_whole() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    let cfg = MachineConfig::default();
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "gcode") {
            let (whole, exact, _) = both(&std::fs::read_to_string(&p).unwrap(), &cfg);
            assert!(whole == exact, "{}: a step differs", p.display());
            n += 1;
        }
    }
    assert!(n >= 5, "{n} examples");
}
