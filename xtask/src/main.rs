//! `cargo xtask test | bench | fuzz`: the project's task runner.
//!
//! `test` is the one command CI runs (`.ci/run`); it installs what a fresh machine lacks (the
//! thumb and Windows targets, qemu-system-arm, stm32flash) and says so. `qemu` serves the
//! STM32F405 firmware in QEMU on a pseudo-terminal; `size` checks every firmware's flash and RAM
//! budget.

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
/// The target the host CLI is checked for, to keep it building off Linux.
const WINDOWS_TARGET: &str = "x86_64-pc-windows-gnu";

/// One firmware: its folder under firmware/, its release ELF, and its budget.
struct Firmware {
    dir: &'static str,
    elf: &'static str,
    flash_budget: u64,
    ram_budget: u64,
}

/// Every board's firmware.
/// Static RAM each firmware may take: 32 KiB of the STM32F405's 128 KiB and the RP2040's
/// 264 KiB (16 KiB until input shaping's 10 KiB history per board, docs/firmware.md).
const RAM_BUDGET: u64 = 32 * 1024;

const FIRMWARES: &[Firmware] = &[
    Firmware {
        dir: "stm32f405",
        elf: "target/thumbv7em-none-eabihf/release/paw-firmware-stm32f405",
        flash_budget: 128 * 1024,
        ram_budget: RAM_BUDGET,
    },
    Firmware {
        dir: "rp2040",
        elf: "target/thumbv6m-none-eabi/release/paw-firmware-rp2040",
        flash_budget: 128 * 1024,
        ram_budget: RAM_BUDGET,
    },
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("bench") => bench(&args[1..]),
        Some("size") => size(),
        Some("qemu") => qemu(),
        Some("ticks") => ticks(),
        Some("fuzz") => fuzz(&args[1..]),
        Some("bigfile") => bigfile(&args[1..]),
        Some("ruckig-times") => xtask::ruckig::run(&repo()),
        _ => {
            eprintln!(
                "usage: cargo xtask <test | qemu | size | ticks | fuzz [--minutes N] | bigfile [--mb 10,100,1000] [--send-seconds S] [--against PAW] | ruckig-times | bench [criterion args]>"
            );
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

/// Adds the thumb and Windows targets when rustup lacks them (rustup does not add the targets
/// of an already-installed toolchain by itself).
fn ensure_targets() -> Result<(), String> {
    let out = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .map_err(|e| format!("rustup: {e}"))?;
    let installed = String::from_utf8_lossy(&out.stdout);
    for t in THUMB_TARGETS.iter().chain([&WINDOWS_TARGET]) {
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
    ensure_targets()?;
    ensure_qemu()?;
    ensure_tool("stm32flash", "-h", "stm32flash")?;
    // `script` gives the terminal-key test a pseudo-terminal of its own.
    ensure_tool("script", "--version", "bsdutils")?;
    // The memory-capped tests of big programs.
    ensure_tool("prlimit", "--version", "util-linux")?;
    // The front-door tests drive real senders: cncjs (npm) and printcore (pip).
    ensure_tool("npm", "--version", "npm")?;
    ensure_tool("python3", "--version", "python3-pip")?;
    // The Cortex-M pieces both boards share, linted for both cores.
    firmware("cortex-m", &["fmt", "--", "--check"])?;
    for target in THUMB_TARGETS {
        firmware(
            "cortex-m",
            &[
                "clippy",
                "--release",
                "--target",
                target,
                "--",
                "-D",
                "warnings",
            ],
        )?;
    }
    for fw in FIRMWARES {
        firmware(fw.dir, &["fmt", "--", "--check"])?;
        firmware(fw.dir, &["clippy", "--release", "--", "-D", "warnings"])?;
        firmware(fw.dir, &["build", "--release"])?;
    }
    // The STM32 build with three DC joints (encoder timers, bridges) keeps building and lint
    // clean; checked, not linked, so the ELF the QEMU tests run stays the default build's.
    firmware(
        "stm32f405",
        &[
            "clippy",
            "--release",
            "--features",
            "dc-joints",
            "--",
            "-D",
            "warnings",
        ],
    )?;
    size()?;
    // The host CLI and its libraries keep building off Linux (no pseudo-terminals there).
    cargo(&["check", "-p", "paw", "--target", WINDOWS_TARGET])?;
    for krate in NO_STD_CRATES {
        for target in THUMB_TARGETS {
            cargo(&["build", "--release", "-p", krate, "--target", target])?;
        }
    }
    let (passed, failed) = cargo_test(&["test", "--workspace"])?;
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

/// The repository root (xtask lives one level below it).
fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `cargo ARGS` inside firmware/DIR (its own workspace and target).
fn firmware(dir: &str, args: &[&str]) -> Result<(), String> {
    let line = format!("(firmware/{dir}) cargo {}", args.join(" "));
    eprintln!("xtask: {line}");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    match Command::new(cargo)
        .args(args)
        .current_dir(repo().join("firmware").join(dir))
        .env_remove("CARGO_TARGET_DIR")
        .status()
    {
        Ok(s) if s.success() => Ok(()),
        _ => Err(line),
    }
}

/// Installs qemu-system-arm with apt when it is missing (as root, as on CI).
fn ensure_qemu() -> Result<(), String> {
    ensure_tool("qemu-system-arm", "--version", "qemu-system-arm")
}

/// Installs Debian's package `package` when `tool` does not run (as root, as on CI).
fn ensure_tool(tool: &str, probe: &str, package: &str) -> Result<(), String> {
    // stm32flash has no --version: that it starts at all means it is there.
    if Command::new(tool).arg(probe).output().is_ok() {
        return Ok(());
    }
    eprintln!("xtask: {tool} is missing: installing it (apt-get install -y --no-install-recommends {package})");
    let _ = Command::new("apt-get").args(["update", "-qq"]).status();
    let ok = Command::new("apt-get")
        .args(["install", "-y", "-qq", "--no-install-recommends", package])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        Ok(())
    } else {
        Err(format!("apt-get install {package}"))
    }
}

/// Prints every firmware's flash and RAM use and fails above its budget.
fn size() -> Result<(), String> {
    use object::{Object, ObjectSection};
    let mut over = Vec::new();
    for fw in FIRMWARES {
        let elf = repo().join("firmware").join(fw.dir).join(fw.elf);
        let data = std::fs::read(&elf)
            .map_err(|e| format!("{}: {e} (build the firmware first)", elf.display()))?;
        let file = object::File::parse(&*data).map_err(|e| format!("{}: {e}", elf.display()))?;
        let (mut flash, mut ram) = (0u64, 0u64);
        for s in file.sections() {
            let name = s.name().unwrap_or("");
            let size = s.size();
            match name {
                ".vector_table" | ".boot2" | ".text" | ".rodata" => flash += size,
                ".data" => {
                    flash += size; // its initial values live in flash
                    ram += size;
                }
                ".bss" | ".uninit" => ram += size,
                _ => {}
            }
        }
        println!(
            "firmware {}: flash {flash} bytes ({:.1} KiB of {} KiB), static RAM {ram} bytes ({:.1} KiB of {} KiB)",
            fw.dir,
            flash as f64 / 1024.0,
            fw.flash_budget / 1024,
            ram as f64 / 1024.0,
            fw.ram_budget / 1024
        );
        if flash > fw.flash_budget || ram > fw.ram_budget {
            over.push(fw.dir);
        }
    }
    if over.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "firmware over its flash or RAM budget: {}",
            over.join(", ")
        ))
    }
}

/// Builds the firmware, starts it in QEMU with USART1 on a pseudo-terminal, prints the path.
fn qemu() -> Result<(), String> {
    ensure_qemu()?;
    let elf = xtask::qemu::build_firmware(&repo()).map_err(|e| e.to_string())?;
    let mut q = xtask::qemu::Qemu::start(&elf, std::time::Duration::from_secs(20))
        .map_err(|e| e.to_string())?;
    println!("{}", q.pty);
    eprintln!("xtask: the emulated board is on {} — e.g. cargo run -p paw -- send examples/weld.gcode --port {}; Ctrl-C stops it", q.pty, q.pty);
    while q.is_running() {
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    Ok(())
}

/// Measures instructions per engine tick on the thumb code: the firmware's `tickcount` build
/// under QEMU with `-icount shift=0` (1 ns of virtual time per instruction).
fn ticks() -> Result<(), String> {
    ensure_qemu()?;
    firmware(
        "stm32f405",
        &["build", "--release", "--features", "tickcount"],
    )?;
    let elf = xtask::qemu::firmware_elf(&repo());
    let status = Command::new("qemu-system-arm")
        .args([
            "-M",
            "netduinoplus2",
            "-nographic",
            "-icount",
            "shift=0",
            "-semihosting-config",
            "enable=on,target=native",
            "-serial",
            "null",
            "-monitor",
            "none",
            "-kernel",
        ])
        .arg(&elf)
        .status()
        .map_err(|e| format!("qemu-system-arm: {e}"))?;
    // Rebuild the normal firmware so the next run or test does not pick up the measuring one.
    firmware("stm32f405", &["build", "--release"])?;
    if status.success() {
        Ok(())
    } else {
        Err("tick measurement failed".into())
    }
}

fn bench(extra: &[String]) -> Result<(), String> {
    let mut args = vec!["bench", "--workspace"];
    if !extra.is_empty() {
        args.push("--");
        args.extend(extra.iter().map(String::as_str));
    }
    cargo(&args)
}

/// Every cargo-fuzz target: (folder, target).
const FUZZ_TARGETS: &[(&str, &str)] = &[
    ("fuzz", "gcode"),
    ("crates/paw-proto/fuzz", "decode"),
    ("fuzz", "machine_toml"),
    ("fuzz", "arm_toml"),
    ("fuzz", "field_toml"),
    ("fuzz", "spline_toml"),
];

/// `cargo xtask fuzz [--minutes N] [--target T]`: every target (or T) for N minutes (default 1),
/// two at a time
/// (the machine has two cores), with nightly cargo-fuzz (installed when missing); prints the
/// executions of each and fails on any crash.
fn fuzz(args: &[String]) -> Result<(), String> {
    let (mut minutes, mut only) = (1.0f64, None::<String>);
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next();
        match (flag.as_str(), value) {
            ("--minutes", Some(n)) => {
                minutes = n
                    .parse()
                    .ok()
                    .filter(|m: &f64| *m > 0.0 && *m <= 24.0 * 60.0)
                    .ok_or_else(|| format!("--minutes {n}: a number of minutes, at most a day"))?
            }
            ("--target", Some(t)) if FUZZ_TARGETS.iter().any(|f| f.1 == t) => {
                only = Some(t.clone())
            }
            _ => {
                return Err(format!(
                    "usage: cargo xtask fuzz [--minutes N] [--target {}]",
                    FUZZ_TARGETS
                        .iter()
                        .map(|f| f.1)
                        .collect::<Vec<_>>()
                        .join("|")
                ))
            }
        }
    }
    let targets: Vec<(&str, &str)> = FUZZ_TARGETS
        .iter()
        .copied()
        .filter(|t| only.as_deref().is_none_or(|o| o == t.1))
        .collect();
    let has_fuzz = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_fuzz {
        eprintln!("xtask: cargo-fuzz is missing: installing it (cargo install cargo-fuzz)");
        cargo(&["install", "cargo-fuzz", "--locked"])?;
    }
    let seconds = (minutes * 60.0).round() as u64;
    let mut results = Vec::new();
    for pair in targets.chunks(2) {
        let running: Vec<_> = pair
            .iter()
            .map(|&(dir, target)| {
                eprintln!("xtask: fuzzing {target} ({dir}) for {seconds} s");
                let child = Command::new("cargo")
                    // No sanitizer: paw's crates forbid `unsafe`, so AddressSanitizer has nothing to
                    // find that a panic would not show, and it costs most of the speed.
                    .args(["+nightly", "fuzz", "run", "-s", "none", target, "--"])
                    .arg("-print_final_stats=1")
                    .arg(format!("-max_total_time={seconds}"))
                    .current_dir(repo().join(dir))
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .env_remove("CARGO_TARGET_DIR")
                    .spawn();
                (target, child)
            })
            .collect();
        for (target, child) in running {
            let out = child
                .and_then(|c| c.wait_with_output())
                .map_err(|e| format!("cargo fuzz run {target}: {e}"))?;
            let log = String::from_utf8_lossy(&out.stderr);
            let execs = log
                .lines()
                .find_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
                .map_or("?".into(), |n| n.trim().to_string());
            let crashed = !out.status.success();
            println!(
                "fuzz {target}: {execs} executions in {seconds} s, {}",
                if crashed { "CRASHED" } else { "0 crashes" }
            );
            if crashed {
                eprintln!(
                    "{}",
                    log.lines()
                        .rev()
                        .take(40)
                        .collect::<Vec<_>>()
                        .into_iter()
                        .rev()
                        .collect::<Vec<_>>()
                        .join("\n")
                );
            }
            results.push((target, crashed));
        }
    }
    let crashed: Vec<&str> = results.iter().filter(|r| r.1).map(|r| r.0).collect();
    if crashed.is_empty() {
        Ok(())
    } else {
        Err(format!("fuzz targets crashed: {}", crashed.join(", ")))
    }
}

/// `cargo xtask bigfile`: writes generated CAM programs of 10, 100 and 1000 MB (or `--mb
/// N,M…`) and reports what `paw check` and `paw send` to the simulated board cost on each:
/// peak RSS, the check's lines/s, the time from the end of the check to the first move, and
/// moves/s (a send is stopped by SIGTERM `--send-seconds` after its check, default 60).
/// `--against OTHER_PAW` measures another build the same way, file by file, in the same run
/// (the figures before and after a change, on the same machine at the same time). `--write FILE
/// --mb N` only writes one.
fn bigfile(args: &[String]) -> Result<(), String> {
    let mut sizes = vec![10u64, 100, 1000];
    let mut send_seconds = 60u64;
    let mut write = None;
    let mut against = None;
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--mb" => {
                sizes = value
                    .split(',')
                    .map(|v| v.parse().map_err(|_| format!("--mb {v}: whole MB")))
                    .collect::<Result<_, _>>()?
            }
            "--send-seconds" => {
                send_seconds = value
                    .parse()
                    .map_err(|_| format!("--send-seconds {value}"))?
            }
            "--write" => write = Some(value.clone()),
            "--against" => against = Some(value.clone()),
            _ => return Err(format!("bigfile: unknown flag {flag}")),
        }
    }
    if let Some(file) = write {
        let mb = sizes[0];
        let n = xtask::cam::write(std::path::Path::new(&file), mb * 1_000_000, "")
            .map_err(|e| format!("{file}: {e}"))?;
        println!("{file}: {n} bytes");
        return Ok(());
    }
    cargo(&["build", "--release", "-p", "paw"])?;
    let mut binaries = vec![("paw", repo().join("target/release/paw"))];
    if let Some(other) = against {
        binaries.push(("against", std::path::PathBuf::from(other)));
    }
    let dir = std::env::temp_dir().join("paw-bigfile");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    for mb in sizes {
        let file = dir.join(format!("cam-{mb}mb.nc"));
        let bytes = xtask::cam::write(&file, mb * 1_000_000, "").map_err(|e| e.to_string())?;
        let lines = std::fs::read(&file).map_err(|e| e.to_string())?;
        let lines = lines.iter().filter(|&&b| b == b'\n').count();
        for (who, paw) in &binaries {
            measure(who, paw, (&file, mb, bytes, lines), send_seconds)?;
        }
        let _ = std::fs::remove_file(&file);
    }
    Ok(())
}

/// `paw check` and `paw send` of one file by one binary, printed.
fn measure(
    who: &str,
    paw: &std::path::Path,
    (file, mb, bytes, lines): (&std::path::Path, u64, u64, usize),
    send_seconds: u64,
) -> Result<(), String> {
    let dir = file.parent().unwrap_or(std::path::Path::new("."));
    let check = measured(Command::new(paw).arg("check").arg(file), None)?;
    println!(
        "{who}: {mb} MB ({bytes} bytes, {lines} lines): paw check {:.2} s, {:.2} M lines/s, peak RSS {:.1} MB",
        check.seconds,
        lines as f64 / check.seconds / 1e6,
        check.peak_rss as f64 / 1e6
    );
    let report = dir.join(format!("send-{who}-{mb}mb.json"));
    let _ = std::fs::remove_file(&report);
    // The send checks the file first as `paw check` did: its budget starts after that.
    let budget = check.seconds.ceil() as u64 + send_seconds;
    let send = measured(
        Command::new(paw)
            .args(["send", "--quiet", "--report"])
            .arg(&report)
            .arg(file),
        Some(budget),
    )?;
    let r = std::fs::read_to_string(&report).unwrap_or_default();
    let field = |k: &str| {
        r.lines()
            .find_map(|l| l.trim().strip_prefix(&format!("\"{k}\": ")))
            .map(|v| v.trim_end_matches(',').to_string())
            .unwrap_or_else(|| "?".into())
    };
    println!(
        "{who}: {mb} MB: paw send: check {} s at {} lines/s, first move {} s after it, {} of {} moves finished in {} s, {} moves/s sent, peak RSS {:.1} MB",
        field("check_s"),
        field("check_lines_per_s"),
        field("first_move_s"),
        field("moves_finished"),
        field("moves"),
        field("elapsed_s"),
        field("send_rate_moves_per_s"),
        send.peak_rss as f64 / 1e6,
    );
    Ok(())
}

/// Runs `cmd` to its end (or SIGTERM after `limit` s): its wall time and peak RSS, read from
/// its /proc status (`VmHWM`) as it runs — the kernel's high-water mark, never lowered.
fn measured(cmd: &mut Command, limit: Option<u64>) -> Result<xtask::cam::Run, String> {
    let start = std::time::Instant::now();
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| e.to_string())?;
    let status = format!("/proc/{}/status", child.id());
    let mut run = xtask::cam::Run::default();
    let mut termed = false;
    loop {
        if let Ok(s) = std::fs::read_to_string(&status) {
            if let Some(kb) = s
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            {
                run.peak_rss = run.peak_rss.max(kb * 1024);
            }
        }
        if child.try_wait().map_err(|e| e.to_string())?.is_some() {
            break;
        }
        if limit.is_some_and(|l| !termed && start.elapsed().as_secs() >= l) {
            termed = true;
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    run.seconds = start.elapsed().as_secs_f64();
    Ok(run)
}
