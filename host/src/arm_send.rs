//! `paw plan arm --send`: the arm's joint trajectory to a board (the simulated one unless
//! `--port`), every joint on what `[joints]` says drives it, and the report of where they ended.

use std::path::Path;
use std::time::Duration;

use anyhow::{anyhow, Result};
use paw_arm::arm::{ArmFile, ArmPlan};
use paw_arm::joints::Drive;
use paw_host::arm::{plan_commands, query_joints, ArmOutputs, JointReport};
use paw_host::SimOptions;
use serde::Serialize;

use crate::UsageError;

/// What drives each of `file`'s joints, with `cfg`'s settings for them.
pub fn outputs(file: &ArmFile, cfg: &paw_gcode::MachineConfig) -> Result<ArmOutputs, UsageError> {
    ArmOutputs::new(file.drives()?, file.steps(), cfg).map_err(UsageError::new)
}

/// What `--report` writes for an arm run.
#[derive(Debug, Clone, Serialize)]
struct ArmReport {
    /// Per joint: its drive and where it ended (degrees; a servo's last pulse in µs).
    joints: Vec<paw_host::arm_run::JointEnd>,
    /// The DC joints' loops.
    dc_joints: Vec<JointReport>,
    /// Final steps per axis.
    steps: [i32; 4],
    /// The board's step-trace checksum.
    trace_checksum: u32,
    /// Commands the board refused.
    errors: Vec<String>,
}

/// Streams `plan` to the board on `port` (simulated without), its machine from `config`.
pub fn send(
    plan: &ArmPlan,
    file: &ArmFile,
    port: Option<&str>,
    config: Option<&Path>,
    report: Option<&Path>,
) -> Result<()> {
    if let Some(p) = report {
        crate::send::writable(p, "--report")?;
    }
    let cfg = crate::config::load_config(config)?;
    let outputs = outputs(file, &cfg)?;
    let drives = outputs.drives();
    // Checked whole before the board is even opened: a joint out of range moves nothing.
    let cmds = plan_commands(plan, &outputs, paw_host::SIM_TICK_HZ).map_err(UsageError::new)?;
    let t = Duration::from_secs(30);
    let mut conn = paw_host::Board::open(port, cfg.baud, SimOptions::machine(&cfg))?;
    let client = &mut conn.client;
    let info = client.connect(t)?;
    // Never on top of another sender's job.
    let idle = std::sync::atomic::AtomicBool::new(false);
    paw_host::claim::claim(client, paw_host::claim::Leftover::Refuse, &idle)?;
    let cmds = if info.tick_hz == paw_host::SIM_TICK_HZ {
        cmds
    } else {
        plan_commands(plan, &outputs, info.tick_hz).map_err(UsageError::new)?
    };
    let segments = cmds
        .iter()
        .filter(|c| matches!(c, paw_proto::msg::Command::Segment(_)))
        .count();
    // Ctrl-C (or SIGTERM, SIGHUP) stops the arm at its acceleration limits, whatever the
    // board's queue holds.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::Relaxed));
    let controls = paw_host::operator::OperatorInput::new(stop);
    let s = paw_host::arm_run::run(client, cmds, &controls)?
        .map_err(|_| anyhow!("stopped: the arm stands where it was stopped"))?;
    let dc: Vec<u8> = drives
        .iter()
        .filter_map(|d| match d {
            Drive::Dc(n) => Some(*n),
            _ => None,
        })
        .collect();
    let dc_joints = query_joints(client, dc)?;
    let errors: Vec<String> = client.refusals();
    conn.close();
    let last = plan.q[plan.q.len() - 1].map(f64::to_degrees);
    let joints = paw_host::arm_run::joint_ends(&outputs, &s, last, &dc_joints);
    let words: Vec<String> = joints.iter().map(|j| j.to_string()).collect();
    for e in &errors {
        eprintln!("board refused {e}");
    }
    println!(
        "sent {segments} joint segments; {}; trace {:#010x}",
        words.join(", "),
        s.trace_checksum
    );
    if let Some(p) = report {
        let r = ArmReport {
            joints,
            dc_joints,
            steps: s.steps,
            trace_checksum: s.trace_checksum,
            errors: errors.clone(),
        };
        std::fs::write(p, serde_json::to_string_pretty(&r)? + "\n")?;
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(anyhow!("the board refused {} command(s)", errors.len()))
    }
}
