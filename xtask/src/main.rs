//! `cargo xtask test | bench | fuzz`: the project's task runner.
//!
//! `test` is the one command CI runs (`.ci/run`); it installs what a fresh machine lacks (the
//! thumb targets) and says so.

use std::io::{BufRead, BufReader};
use std::process::{exit, Command, Stdio};

/// The no_std crates proven to build for both microcontroller targets.
const NO_STD_CRATES: &[&str] = &[
    "paw-plan",
    "paw-proto",
    "paw-hal",
    "paw-motion",
    "paw-device",
];
/// The thumb targets named in rust-toolchain.toml.
const THUMB_TARGETS: &[&str] = &["thumbv7em-none-eabihf", "thumbv6m-none-eabi"];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("bench") => bench(&args[1..]),
        _ => {
            eprintln!("usage: cargo xtask <test | bench [criterion args]>");
            exit(2);
        }
    };
    if let Err(step) = result {
        eprintln!("xtask: FAILED at: {step}");
        exit(1);
    }
}

/// Runs `cargo ARGS`, echoing it; `Err` carries the command line for the failure message.
fn cargo(args: &[&str]) -> Result<(), String> {
    let line = format!("cargo {}", args.join(" "));
    eprintln!("xtask: {line}");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    match Command::new(cargo).args(args).status() {
        Ok(s) if s.success() => Ok(()),
        _ => Err(line),
    }
}

/// Adds the thumb targets when rustup lacks them (rustup does not add the targets of an
/// already-installed toolchain by itself).
fn ensure_targets() -> Result<(), String> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| format!("rustup: {e}"))?;
    let installed = String::from_utf8_lossy(&out.stdout);
    for t in THUMB_TARGETS {
        if !installed.lines().any(|l| l.trim() == *t) {
            eprintln!("xtask: installing missing target {t} (rustup target add {t})");
            let ok = Command::new("rustup")
                .args(["target", "add", t])
                .status()
                .is_ok_and(|s| s.success());
            if !ok {
                return Err(format!("rustup target add {t}"));
            }
        }
    }
    Ok(())
}

fn test() -> Result<(), String> {
    cargo(&["fmt", "--all", "--", "--check"])?;
    cargo(&[
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ])?;
    let (passed, failed) = cargo_test(&["test", "--workspace"])?;
    ensure_targets()?;
    for krate in NO_STD_CRATES {
        for target in THUMB_TARGETS {
            cargo(&["build", "--release", "-p", krate, "--target", target])?;
        }
    }
    eprintln!("xtask: all checks passed");
    println!("tests: {passed} passed, {failed} failed");
    Ok(())
}

/// Runs `cargo test ...`, passing its output through, and totals its `test result:` lines.
fn cargo_test(args: &[&str]) -> Result<(u64, u64), String> {
    let line = format!("cargo {}", args.join(" "));
    eprintln!("xtask: {line}");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut child = Command::new(cargo)
        .args(args)
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("{line}: {e}"))?;
    let (mut passed, mut failed) = (0, 0);
    if let Some(out) = child.stdout.take() {
        for l in BufReader::new(out).lines().map_while(Result::ok) {
            println!("{l}");
            if let Some(rest) = l.strip_prefix("test result: ") {
                passed += count(rest, " passed");
                failed += count(rest, " failed");
            }
        }
    }
    match child.wait() {
        Ok(s) if s.success() => Ok((passed, failed)),
        _ => Err(line),
    }
}

/// The number before `label` in a libtest summary such as `ok. 9 passed; 0 failed; ...`.
fn count(summary: &str, label: &str) -> u64 {
    summary
        .split(';')
        .find_map(|part| {
            part.trim()
                .trim_start_matches("ok. ")
                .trim_start_matches("FAILED. ")
                .strip_suffix(label.trim_start())
                .map(str::trim)
                .and_then(|n| n.trim_end().parse().ok())
        })
        .unwrap_or(0)
}

fn bench(extra: &[String]) -> Result<(), String> {
    let mut args = vec!["bench", "--workspace"];
    if !extra.is_empty() {
        args.push("--");
        args.extend(extra.iter().map(String::as_str));
    }
    cargo(&args)
}
