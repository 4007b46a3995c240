//! `cargo xtask ruckig-times`: paw's S-curve solve times beside Ruckig's own
//! (`calculation_duration`) on the same random states, in one run on the same machine: 1 and 3
//! degrees of freedom (synchronised), at rest at both ends, moving within the limits, and from
//! starts beyond them. Ruckig 0.19.4 comes from PyPI into target/clients/ruckig (as the tests
//! install it). Each figure is the median over 300 cases of each case's fastest of five solves.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// The Ruckig release compared with (the tests' reference too).
const RUCKIG: &str = "ruckig==0.19.4";
/// Cases per row.
const CASES: usize = 300;

/// Runs `cmd` with `input` on its standard input: its standard output.
fn piped(cmd: &mut Command, input: &str) -> Result<String, String> {
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let mut stdin = child.stdin.take().ok_or("no stdin")?;
    let input = input.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let _ = writer.join();
    if !out.status.success() {
        return Err(format!("{cmd:?} failed"));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The median ns and the cases solved, from a timer's `median solved given` line.
fn figures(line: &str) -> (f64, String) {
    let mut it = line.split_whitespace();
    let ns = it.next().and_then(|v| v.parse().ok()).unwrap_or(f64::NAN);
    let solved = it.next().unwrap_or("?").to_string();
    (ns, solved)
}

/// Prints the table; an error where a tool is missing or fails.
pub fn run(repo: &Path) -> Result<(), String> {
    let status = Command::new("cargo")
        .args([
            "build",
            "--release",
            "-p",
            "paw-plan",
            "--example",
            "solve_times",
        ])
        .current_dir(repo)
        .status()
        .map_err(|e| e.to_string())?;
    if !status.success() {
        return Err("building solve_times failed".into());
    }
    let clients = repo.join("target/clients/ruckig");
    if !clients.join("ruckig").exists() {
        let ok = Command::new("python3")
            .args(["-m", "pip", "install", "--no-deps", "--target"])
            .arg(&clients)
            .arg(RUCKIG)
            .status()
            .map_err(|e| e.to_string())?
            .success();
        if !ok {
            return Err(format!("pip could not install {RUCKIG}"));
        }
    }
    let paw = repo.join("target/release/examples/solve_times");
    println!("S-curve solve, median of {CASES} cases (each the fastest of five), ns");
    println!(
        "{:<34} {:>10} {:>10} {:>8}",
        "case", "paw", "Ruckig", "paw/R"
    );
    for (kind, what) in [
        ("rest", "at rest at both ends"),
        ("any", "moving, within the limits"),
        ("beyond", "from a start beyond the limits"),
    ] {
        for dofs in ["1", "3"] {
            let cases = Command::new(&paw)
                .args(["cases", kind, dofs, &CASES.to_string(), "2026"])
                .output()
                .map_err(|e| e.to_string())?;
            let cases = String::from_utf8_lossy(&cases.stdout).into_owned();
            let (p, p_ok) = figures(&piped(Command::new(&paw).args(["time", dofs]), &cases)?);
            let (r, r_ok) = figures(&piped(
                Command::new("python3")
                    .arg(repo.join("tests/ruckig_times.py"))
                    .arg(dofs)
                    .env("PYTHONPATH", &clients),
                &cases,
            )?);
            let label = format!("{dofs} DoF, {what}");
            println!(
                "{label:<34} {p:>10.0} {r:>10.0} {:>8.2}   (solved: paw {p_ok}, Ruckig {r_ok})",
                p / r
            );
        }
    }
    Ok(())
}
