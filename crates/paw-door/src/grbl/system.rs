//! Grbl's `$` commands: help, settings, parameters, parser state, build info, startup lines,
//! check mode, unlock, homing, jogging.

use std::time::Duration;

use paw_gcode::Op;
use paw_proto::msg::Command;
use paw_proto::transport::Transport;

use super::super::grbl_codes as code;
use super::super::grbl_settings as settings;
use super::super::Machine;
use super::{mm3, Grbl, Lock, RX_BUFFER};
use paw_host::client::ClientError;

/// A motion mode's code as `$G` shows it (G0, G1 … G81).
fn motion_name(tenths: u32) -> String {
    format!("G{}", tenths / 10)
}

impl Grbl {
    /// `$` commands.
    pub(super) fn system<T: Transport>(
        &mut self,
        m: &mut Machine<T>,
        cmd: &str,
    ) -> Result<(), ClientError> {
        let upper = cmd.to_ascii_uppercase();
        let idle = m.is_idle() && self.awaiting.is_none();
        match upper.as_str() {
            "" => {
                self.say("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $C $X $H ~ ! ? ctrl-x]");
                self.ok();
            }
            "$" => {
                for (n, v) in settings::list(m.interp.config()) {
                    self.say(&format!("${n}={}", fmt_setting(v)));
                }
                self.ok();
            }
            "#" => {
                // Grbl's six systems and its two stored positions (LinuxCNC's G59.1–G59.3
                // are set and used the same way, but Grbl's senders know only these).
                let o = m.interp.offsets();
                let xyz = |v: [f64; 3]| mm3([v[0], v[1], v[2], 0.0]);
                for (name, v) in paw_gcode::wcs::SYSTEMS.iter().zip(o.stored.systems).take(6) {
                    self.say(&format!("[{name}:{}]", xyz(v)));
                }
                self.say(&format!("[G28:{}]", xyz(o.stored.g28)));
                self.say(&format!("[G30:{}]", xyz(o.stored.g30)));
                self.say(&format!("[G92:{}]", mm3(o.g92)));
                self.say(&format!("[TLO:{:.3}]", o.tool_length));
                let (p, c) = m.probe.map_or(([0.0; 4], 0), |p| {
                    (paw_host::to_mm(p.position), u8::from(p.contact))
                });
                self.say(&format!("[PRB:{}:{c}]", mm3(p)));
                self.ok();
            }
            "G" => {
                let g = m.interp.modes();
                self.say(&format!(
                    "[GC:{} {} G{} G{} G{} G{} M{} M9 T0 F{} S{}]",
                    motion_name(g.motion),
                    paw_gcode::wcs::SYSTEMS[g.system],
                    17 + g.plane,
                    if g.inch { 20 } else { 21 },
                    if g.relative { 91 } else { 90 },
                    if g.inverse_time { 93 } else { 94 },
                    g.spindle,
                    fmt_setting(g.feed),
                    fmt_setting(g.spindle_speed)
                ));
                self.ok();
            }
            "I" => {
                self.say(&format!("[VER:1.1h.paw-{}:]", env!("CARGO_PKG_VERSION")));
                self.say(&format!("[OPT:VMH,{},{RX_BUFFER}]", super::super::BLOCKS));
                self.ok();
            }
            "N" => {
                self.say("$N0=");
                self.say("$N1=");
                self.ok();
            }
            "C" if !idle => self.error(code::IDLE_ERROR, ""),
            "C" => {
                self.check = !self.check;
                if self.check {
                    self.say("[MSG:Enabled]");
                    self.ok();
                } else {
                    self.say("[MSG:Disabled]");
                    self.ok();
                    self.soft_reset(m)?;
                }
            }
            "X" => {
                m.client.send(Command::Unlock, Duration::from_secs(5))?;
                // After an e-stop or an alarm the machine stands where it stopped.
                m.resync()?;
                if self.lock != Lock::Open {
                    self.say("[MSG:Caution: Unlocked]");
                }
                self.lock = Lock::Open;
                self.ok();
            }
            "H" | "HX" | "HY" | "HZ" => self.home(m, &upper[1..], idle),
            _ if upper.starts_with("J=") => self.jog(m, &cmd[2..]),
            _ if upper.starts_with('N') => self.error(
                code::INVALID_STATEMENT,
                "paw: startup lines are not stored (docs/frontends.md)",
            ),
            _ => self.setting(m, cmd, idle)?,
        }
        Ok(())
    }

    fn home<T: Transport>(&mut self, m: &mut Machine<T>, which: &str, idle: bool) {
        if !idle {
            return self.error(code::IDLE_ERROR, "");
        }
        let cfg = m.interp.config();
        let axes: Vec<usize> = cfg
            .homing_order
            .iter()
            .copied()
            .filter(|&k| cfg.axes[k].endstop.is_some())
            .filter(|&k| which.is_empty() || "XYZ".find(which) == Some(k))
            .collect();
        if axes.is_empty() {
            return self.error(code::HOMING_DISABLED, "paw: no axis has an endstop ($22=0)");
        }
        self.lock = Lock::Open;
        self.homing = true;
        m.push(&Op::Home(axes), self.line_no);
        self.awaiting = Some(self.line_no);
    }

    fn jog<T: Transport>(&mut self, m: &mut Machine<T>, text: &str) {
        if self.lock != Lock::Open {
            return self.error(code::SYSTEM_GC_LOCK, "");
        }
        // As on Grbl: a jog starts from Idle, or follows another jog.
        if !(m.is_idle() || self.jogging) || self.awaiting.is_some() {
            return self.error(
                code::IDLE_ERROR,
                "paw: a jog waits for the program to finish",
            );
        }
        let upper = text.to_ascii_uppercase();
        if !upper.contains('F') || upper.contains(['M', 'S', 'T']) {
            return self.error(code::INVALID_JOG, "paw: a jog is X/Y/Z words and F");
        }
        // The jog's own G90/G91/G20/G21 do not stay: run it on a copy of the modes.
        let mut copy = m.interp.clone();
        match copy.line(self.line_no, Ok(&format!("G1 {text}"))) {
            Ok((ops, _)) => {
                let target = ops.iter().rev().find_map(|o| match o {
                    Op::Move(mv) => Some(mv.to),
                    _ => None,
                });
                for op in ops.iter().filter(|o| matches!(o, Op::Move(_))) {
                    m.push(op, self.line_no);
                }
                if let Some(to) = target {
                    m.interp.resync(to);
                    self.jogging = true;
                }
                self.ok();
            }
            Err(e) if code::is_soft_limit(&e.msg) => {
                self.error(code::TRAVEL_EXCEEDED, &format!("paw: {}", e.msg));
            }
            Err(e) => self.error(code::for_message(&e.msg), &format!("paw: {}", e.msg)),
        }
    }

    fn setting<T: Transport>(
        &mut self,
        m: &mut Machine<T>,
        cmd: &str,
        idle: bool,
    ) -> Result<(), ClientError> {
        let Some((n, v)) = cmd.split_once('=') else {
            self.error(code::INVALID_STATEMENT, "");
            return Ok(());
        };
        let (Ok(n), Ok(v)) = (n.trim().parse::<u32>(), v.trim().parse::<f64>()) else {
            self.error(code::INVALID_STATEMENT, "");
            return Ok(());
        };
        if !idle {
            self.error(code::IDLE_ERROR, "");
            return Ok(());
        }
        let mut cfg = m.interp.config().clone();
        match settings::write(&mut cfg, n, v) {
            Ok(edits) => {
                if let Some(p) = &self.config_path {
                    if let Err(e) = paw_gcode::config_edit::save(p, edits) {
                        self.error(code::INVALID_STATEMENT, &format!("paw: {e}"));
                        return Ok(());
                    }
                }
                m.set_config(cfg)?;
                self.ok();
            }
            Err(e) => self.error(code::INVALID_STATEMENT, &format!("paw: {e}")),
        }
        Ok(())
    }
}

/// A setting's value as Grbl prints it: integers bare, the rest to three decimals.
fn fmt_setting(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e9 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}
