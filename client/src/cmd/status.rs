//! `armctl status`: the daemon's status, once (`--json` for machines) or live (`--watch`).
//!
//! Exit codes (crate::exit_code): 0 status read; 1 error; 6 busy (every subscriber slot of the
//! status service in use); 7 no daemon answered (service missing or silent). `--watch` redraws
//! the block in place on a terminal, and prints one line per update otherwise.

use std::cell::RefCell;
use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Result;
use armd_core::trajectory::RejectCode;
use armd_core::wire::{
    from_wire_name, DaemonState, Faults, LastCommand, RequestKind, Status, StatusWarnings,
    TimingMode, TrajectoryState, PROTOCOL_VERSION,
};
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::exit_code;
use crate::socket::{SocketClient, SocketFailure};
use armd_core::wire::socket::status_from_bytes;
use armd_ipc::client::ConnectError;
use armd_ipc::services::{service_name, ServiceKind};

#[derive(clap::Args, Debug)]
pub struct StatusArgs {
    /// Print one JSON object (one per update with --watch).
    #[arg(long)]
    pub json: bool,
    /// Keep printing updates until interrupted.
    #[arg(long)]
    pub watch: bool,
    /// How long to wait for the daemon, s (0 < S <= 3600).
    #[arg(long, default_value = "2", value_parser = parse_status_seconds)]
    pub timeout: Duration,
}

fn parse_status_seconds(text: &str) -> Result<Duration, crate::cmd::send::BadSeconds> {
    crate::cmd::send::parse_seconds(text, 3600.0)
}

/// Failure reading an instance's status.
#[derive(Debug, thiserror::Error)]
pub enum StatusError {
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error("no armd instance {instance:?} is running (service {service} is silent)")]
    Silent { instance: String, service: String },
    #[error(
        "receiving the status of armd instance {instance:?} failed (its shared memory went away: the daemon stopped?)"
    )]
    Receive { instance: String },
    #[error(
        "armd instance {instance:?} publishes status in protocol version {got}, this armctl speaks {PROTOCOL_VERSION}"
    )]
    Protocol { instance: String, got: u32 },
}

impl StatusError {
    /// armctl's exit code for this failure ([`crate::exit_code`]).
    pub fn exit_code(&self) -> u8 {
        match self {
            StatusError::Connect(e) => exit_code::of_connect(e),
            StatusError::Silent { .. } => exit_code::NOT_ANSWERING,
            _ => exit_code::FAILURE,
        }
    }

    pub fn code_name(&self) -> &'static str {
        match self {
            StatusError::Connect(e) => e.code_name(),
            StatusError::Silent { .. } => "no_daemon",
            _ => "error",
        }
    }
}

/// A subscription to one instance's status (one subscriber slot of `armd/<i>/status`), or,
/// for an operator, polling the daemon's socket ([`crate::socket`]) at about the status rate.
pub struct StatusReader {
    source: Source,
    instance: String,
}

enum Source {
    Iceoryx {
        // The port before the node: it is dropped first.
        subscriber: Subscriber<armd_ipc::iceoryx::Service, Status, ()>,
        _node: Option<Node<armd_ipc::iceoryx::Service>>,
    },
    Socket {
        socket: SocketClient,
        /// The bytes of the status returned last: a poll that finds the same is no update.
        last: RefCell<Option<Vec<u8>>>,
    },
}

/// How often a socket reader asks for the status (the daemon publishes at `[status] rate`,
/// 50 Hz by default).
const SOCKET_POLL: Duration = Duration::from_millis(10);

impl StatusReader {
    /// Subscribe with a node of its own (or use the socket, chosen as [`ArmClient::connect`]
    /// does: crate::client::ArmClient).
    pub fn open(instance: &str) -> Result<Self, ConnectError> {
        if let Some(path) = crate::socket::forced_socket() {
            return Ok(Self::over_socket(
                SocketClient::open(path, instance)?,
                instance,
            ));
        }
        let subscribed = armd_ipc::client::client_node().and_then(|node| {
            let subscriber = armd_ipc::client::open_status_subscriber(&node, instance)?;
            Ok((node, subscriber))
        });
        match subscribed {
            Ok((node, subscriber)) => Ok(Self {
                source: Source::Iceoryx {
                    subscriber,
                    _node: Some(node),
                },
                instance: instance.into(),
            }),
            Err(e) => Ok(Self::over_socket(
                crate::socket::fallback(instance, e)?,
                instance,
            )),
        }
    }

    /// Subscribe on `node` (which must outlive the reader).
    pub fn open_on(
        node: &Node<armd_ipc::iceoryx::Service>,
        instance: &str,
    ) -> Result<Self, ConnectError> {
        let subscriber = armd_ipc::client::open_status_subscriber(node, instance)?;
        Ok(Self {
            source: Source::Iceoryx {
                subscriber,
                _node: None,
            },
            instance: instance.into(),
        })
    }

    /// Read the status through the daemon's socket.
    pub fn over_socket(socket: SocketClient, instance: &str) -> Self {
        Self {
            source: Source::Socket {
                socket,
                last: RefCell::new(None),
            },
            instance: instance.into(),
        }
    }

    /// The error for a status service that publishes nothing.
    pub fn silent(&self) -> StatusError {
        let service = match &self.source {
            Source::Iceoryx { .. } => service_name(&self.instance, ServiceKind::Status),
            Source::Socket { socket, .. } => socket.service(),
        };
        StatusError::Silent {
            instance: self.instance.clone(),
            service,
        }
    }

    /// The newest status received within `timeout`.
    pub fn next(&self, timeout: Duration) -> Result<Option<Status>, StatusError> {
        let start = Instant::now();
        loop {
            let newest = match &self.source {
                Source::Iceoryx { subscriber, .. } => self.receive(subscriber)?,
                Source::Socket { socket, last } => self.poll_socket(socket, last, timeout)?,
            };
            if let Some(s) = newest {
                if s.protocol != PROTOCOL_VERSION {
                    return Err(StatusError::Protocol {
                        instance: self.instance.clone(),
                        got: s.protocol,
                    });
                }
                return Ok(Some(s));
            }
            if start.elapsed() >= timeout {
                return Ok(None);
            }
            std::thread::sleep(match self.source {
                Source::Iceoryx { .. } => Duration::from_millis(5),
                Source::Socket { .. } => SOCKET_POLL,
            });
        }
    }

    fn receive(
        &self,
        subscriber: &Subscriber<armd_ipc::iceoryx::Service, Status, ()>,
    ) -> Result<Option<Status>, StatusError> {
        let mut newest = None;
        loop {
            match subscriber.receive() {
                Ok(Some(sample)) => newest = Some(*sample.payload()),
                Ok(None) => return Ok(newest),
                Err(_) => {
                    return Err(StatusError::Receive {
                        instance: self.instance.clone(),
                    })
                }
            }
        }
    }

    /// One status request on the socket: a status not seen before, or `None`.
    fn poll_socket(
        &self,
        socket: &SocketClient,
        last: &RefCell<Option<Vec<u8>>>,
        timeout: Duration,
    ) -> Result<Option<Status>, StatusError> {
        let (header, bytes) = match socket.status_bytes(timeout.max(Duration::from_secs(1))) {
            Ok(answer) => answer,
            Err(SocketFailure::Connect(e)) => return Err(e.into()),
            Err(SocketFailure::NoAnswer) => return Ok(None),
            Err(SocketFailure::Broken(_)) => {
                return Err(StatusError::Receive {
                    instance: self.instance.clone(),
                })
            }
        };
        if header.protocol != PROTOCOL_VERSION {
            return Err(StatusError::Protocol {
                instance: self.instance.clone(),
                got: header.protocol,
            });
        }
        let Some(status) = status_from_bytes(&bytes).filter(|_| header.accepted != 0) else {
            return Err(StatusError::Receive {
                instance: self.instance.clone(),
            });
        };
        if last.borrow().as_deref() == Some(bytes.as_slice()) {
            return Ok(None);
        }
        *last.borrow_mut() = Some(bytes);
        Ok(Some(status))
    }
}

pub fn read_status(instance: &str, timeout: Duration) -> Result<Status, StatusError> {
    let reader = StatusReader::open(instance)?;
    reader.next(timeout)?.ok_or_else(|| reader.silent())
}

fn us(ns: u32) -> f64 {
    ns as f64 * 1e-3
}

/// The JSON form (keys documented in docs/runtime.md).
pub fn status_json(s: &Status) -> serde_json::Value {
    let n = (s.dof as usize).min(armd_core::MAX_DOF);
    let t = &s.timing;
    let tr = &s.trajectory;
    serde_json::json!({
        "protocol": s.protocol,
        "state": DaemonState::from_u8(s.state).map_or("unknown", DaemonState::name),
        "faults": Faults(s.faults).names().collect::<Vec<_>>(),
        "warnings": StatusWarnings::names(s.warnings),
        "controller": from_wire_name(&s.controller),
        "contact_margin": s.contact_margin.is_finite().then_some(s.contact_margin),
        "obstacles": s.obstacles,
        "controller_index": s.controller_index,
        "robot": from_wire_name(&s.robot),
        "mode": TimingMode::from_u8(s.mode).map_or("unknown", TimingMode::name),
        "rt_active": s.rt_active != 0,
        "cycles": s.cycles,
        "t": s.t_ns as f64 * 1e-9,
        "q": &s.q[..n],
        "qd": &s.qd[..n],
        "tau": &s.tau[..n],
        "torque_step_max": s.torque_step_max,
        "last_state_cycle": s.last_state_cycle,
        "plant_lost_cycle": s.plant_lost_cycle,
        "reanchors": s.reanchors,
        "trajectory": {
            "id": tr.id,
            "state": TrajectoryState::from_u8(tr.state).map_or("unknown", TrajectoryState::name),
            "abort_reason": tr.abort_reason,
            "held": tr.held != 0,
            "fraction": tr.fraction,
            "tracking_error": tr.tracking_error,
        },
        "timing": {
            "wake_latency_us": {"p50": us(t.wake_latency_ns.p50), "p99": us(t.wake_latency_ns.p99), "p999": us(t.wake_latency_ns.p999), "max": us(t.wake_latency_ns.max)},
            "compute_us": {"p50": us(t.compute_ns.p50), "p99": us(t.compute_ns.p99), "p999": us(t.compute_ns.p999), "max": us(t.compute_ns.max)},
            "cycle_us": {"p50": us(t.cycle_ns.p50), "p99": us(t.cycle_ns.p99), "p999": us(t.cycle_ns.p999), "max": us(t.cycle_ns.max)},
            "deadline_misses": t.deadline_misses,
            "missing_samples": t.missing_samples,
            "skipped_samples": t.skipped_samples,
            "duplicate_samples": t.duplicate_samples,
            "recorder_drops": t.recorder_drops,
            "clamped_cycles": t.clamped_cycles,
            "rate_limited_cycles": t.rate_limited_cycles,
        },
        "last_command": last_command_json(&s.last_command),
    })
}

/// The request kind's name of a last command (`#k` for one this armctl does not know).
fn command_name(c: &LastCommand) -> String {
    RequestKind::from_u32(c.kind).map_or_else(|| format!("#{}", c.kind), |k| k.name().to_owned())
}

/// `last_command` of the JSON status: null before the first command.
fn last_command_json(c: &LastCommand) -> serde_json::Value {
    if c.count == 0 {
        return serde_json::Value::Null;
    }
    let client = &c.client;
    serde_json::json!({
        "request": command_name(c),
        "accepted": c.accepted == 1,
        "code": (c.accepted != 1).then(|| RejectCode::from_u16(c.code as u16).map_or("unknown", RejectCode::name)),
        "client": client.name(),
        "uid": client.uid,
        "gid": client.gid,
        "pid": client.pid,
        "transport": client.transport().name(),
        "verified": client.transport().verified(),
        "cycle": c.cycle,
        "t": c.t_ns as f64 * 1e-9,
        "count": c.count,
    })
}

/// `submit_trajectory from armctl (uid 1000, pid 42, socket): accepted at cycle 1200`.
fn last_command_text(c: &LastCommand) -> String {
    if c.count == 0 {
        return "none".into();
    }
    let answer = if c.accepted == 1 {
        "accepted".to_owned()
    } else {
        format!(
            "rejected ({})",
            RejectCode::from_u16(c.code as u16).map_or("unknown", RejectCode::name)
        )
    };
    format!(
        "{} from {}: {answer} at cycle {}",
        command_name(c),
        c.client.describe(),
        c.cycle
    )
}

/// The compact human view (one block, redrawn in place with --watch).
pub fn status_text(s: &Status) -> String {
    let n = (s.dof as usize).min(armd_core::MAX_DOF);
    let faults: Vec<_> = Faults(s.faults).names().collect();
    let t = &s.timing;
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:+.4}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let tr = &s.trajectory;
    let warnings = StatusWarnings::names(s.warnings);
    let mut margin = if s.contact_margin.is_finite() {
        format!(" | contact margin {:.3}", s.contact_margin)
    } else {
        String::new()
    };
    if s.obstacles > 0 {
        margin.push_str(&format!(" | obstacles {}", s.obstacles));
    }
    format!(
        "{} {} | {} | controller {}{margin} | cycles {} | t {:.3} s{}\n\
         faults: {} | warnings: {}\n\
         q   [{}] rad\n\
         qd  [{}] rad/s\n\
         tau [{}] N m\n\
         trajectory {}: {}{} {:.0}% err {:.2e}\n\
         wake latency us p50 {:.1} p99 {:.1} p99.9 {:.1} max {:.1} | compute us p50 {:.1} p99 {:.1} max {:.1} | cycle us p50 {:.1} p99 {:.1}\n\
         deadline misses {} | missing samples {} | skipped {} | recorder drops {}\n\
         last command: {}",
        from_wire_name(&s.robot),
        TimingMode::from_u8(s.mode).map_or("unknown", TimingMode::name),
        DaemonState::from_u8(s.state).map_or("unknown", DaemonState::name),
        from_wire_name(&s.controller),
        s.cycles,
        s.t_ns as f64 * 1e-9,
        if s.rt_active != 0 { "" } else { " (no RT)" },
        if faults.is_empty() { "none".to_string() } else { faults.join(", ") },
        if warnings.is_empty() { "none".to_string() } else { warnings.join(", ") },
        fmt(&s.q[..n]),
        fmt(&s.qd[..n]),
        fmt(&s.tau[..n]),
        tr.id,
        TrajectoryState::from_u8(tr.state).map_or("unknown", TrajectoryState::name),
        if tr.held != 0 { " (held)" } else { "" },
        tr.fraction * 100.0,
        tr.tracking_error,
        us(t.wake_latency_ns.p50),
        us(t.wake_latency_ns.p99),
        us(t.wake_latency_ns.p999),
        us(t.wake_latency_ns.max),
        us(t.compute_ns.p50),
        us(t.compute_ns.p99),
        us(t.compute_ns.max),
        us(t.cycle_ns.p50),
        us(t.cycle_ns.p99),
        t.deadline_misses,
        t.missing_samples,
        t.skipped_samples,
        t.recorder_drops,
        last_command_text(&s.last_command),
    )
}

/// The text view on one line (the block's lines joined by ` | `), for `--watch` into a pipe
/// or a file: one line per update, no escape codes.
pub fn status_line(s: &Status) -> String {
    status_text(s).lines().collect::<Vec<_>>().join(" | ")
}

pub fn run(args: &StatusArgs, instance: &str) -> Result<ExitCode> {
    let timeout = args.timeout;
    let reader = StatusReader::open(instance).map_err(StatusError::from)?;
    // Redrawn in place only on a terminal.
    let live_view = args.watch && std::io::stdout().is_terminal();
    let mut first = true;
    loop {
        let s = reader
            .next(if first {
                timeout
            } else {
                Duration::from_secs(1)
            })?
            .ok_or_else(|| reader.silent())?;
        let mut out = std::io::stdout().lock();
        if args.json {
            writeln!(out, "{}", status_json(&s))?;
        } else if live_view {
            // Clear screen and home the cursor: a live view.
            writeln!(out, "\x1b[2J\x1b[H{}", status_text(&s))?;
        } else if args.watch {
            writeln!(out, "{}", status_line(&s))?;
        } else {
            writeln!(out, "{}", status_text(&s))?;
        }
        out.flush()?;
        if !args.watch {
            return Ok(ExitCode::SUCCESS);
        }
        first = false;
        std::thread::sleep(Duration::from_millis(100));
    }
}
