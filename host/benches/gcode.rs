//! G-code lines parsed + planned + encoded per second, lines checked per second as they stream
//! (`paw check`'s pass), moves per second streamed to the simulated board, and the lexer on
//! megabyte lines (`cargo bench -p paw`).
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use paw_gcode::job;
use paw_gcode::parse_program;
use paw_gcode::MachineConfig;
use paw_host::{simulate, SIM_TICK_HZ};
use paw_proto::frame::{encode, Header, Kind, MAX_FRAME};

/// A slicer-like program: short extruding moves with comments, feed changes and arcs.
fn program(lines: usize) -> String {
    let mut s = String::from("G21 G90 M83\nG1 F3000\n");
    for i in 0..lines {
        let x = (i % 100) as f64 * 0.5;
        let y = (i / 100) as f64 * 0.4;
        if i % 50 == 49 {
            s.push_str(&format!("G2 X{x:.3} Y{y:.3} I0.2 J0.2 E0.01 ; arc\n"));
        } else {
            s.push_str(&format!(
                "G1 X{x:.3} Y{y:.3} E0.0123 F{}\n",
                2400 + (i % 3) * 600
            ));
        }
    }
    s
}

fn benches(c: &mut Criterion) {
    let cfg = MachineConfig::default();
    let text = program(10_000);
    let mut g = c.benchmark_group("gcode");
    g.sample_size(10);
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("parse_plan_encode_10k_lines", |b| {
        b.iter(|| {
            let prog = parse_program("bench.gcode", &text, &cfg);
            let job = job::build(&prog, &cfg, SIM_TICK_HZ);
            let mut out = [0u8; MAX_FRAME];
            let mut bytes = 0;
            for (i, cmd) in job.commands().iter().enumerate() {
                let h = Header {
                    kind: Kind::Data,
                    seq: (i % 16) as u8,
                    ack: 0,
                };
                bytes += encode(h, Some(cmd), &mut out).unwrap_or(0);
            }
            bytes
        })
    });
    let short = program(2_000);
    let prog = parse_program("bench.gcode", &short, &cfg);
    let job = job::build(&prog, &cfg, SIM_TICK_HZ);
    let moves = job.moves().count() as u64;
    g.throughput(Throughput::Elements(moves));
    g.bench_function("stream_moves_to_simulated_board", |b| {
        b.iter(|| simulate(&job).unwrap())
    });
    // What `paw check` runs over a file (on one thread): lines read, interpreted, planned as
    // they stream and checked against the board's rules.
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("check_10k_lines_as_they_stream", |b| {
        b.iter(|| {
            let lines = paw_gcode::LineReader::file("bench.gcode", text.as_bytes());
            paw_host::pass::check_lines(lines, &cfg, SIM_TICK_HZ, paw_sim::SIM_DRIVERS).moves
        })
    });
    g.finish();
    // Lexing is linear in line length: a line of 1, 2 and 4 MB of comments around one move.
    let mut g = c.benchmark_group("long_lines");
    g.sample_size(10);
    for mb in [1usize, 2, 4] {
        let line = format!("G1 X1 F100 {}\n", "(c)".repeat(mb * 1024 * 1024 / 3 - 5));
        g.throughput(Throughput::Bytes(line.len() as u64));
        g.bench_function(format!("{mb}_mb_line"), |b| {
            b.iter(|| parse_program("long.gcode", &line, &cfg).ops.len())
        });
    }
    g.finish();
}

criterion_group!(gcode, benches);
criterion_main!(gcode);
