//! armctl: command-line client for armd. Thin: every command lives in `armctl::cmd`.

use std::process::ExitCode;

use armctl::cmd;
use armctl::cmd::safety::SafetyVerb;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "armctl",
    version,
    about = "Command-line client for the armd motion-control service"
)]
struct Cli {
    /// Daemon instance to talk to (iceoryx2 service prefix armd/<instance>/...).
    #[arg(long, global = true, default_value = "arm0")]
    instance: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Kinematics and dynamics of a robot model at one state.
    Model(cmd::model::ModelArgs),
    /// The URDF of a robot model (world, base_link, link1..n, tool0; joint1..n).
    Urdf(cmd::urdf::UrdfArgs),
    /// The daemon's status: state, faults, controller, joint state, timing.
    Status(cmd::status::StatusArgs),
    /// In-process benchmarks.
    #[command(subcommand)]
    Bench(cmd::bench::BenchCommand),
    /// Offline (or live) runs of the papers' experiments (list, show, run --set, sweep), with metrics and plots.
    #[command(subcommand)]
    Scenario(cmd::scenario::ScenarioCommand),
    /// The README's first command: the Tan 2004 boundary-singularity experiment, live.
    Demo(cmd::demo::DemoArgs),
    /// Submit a trajectory file (CSV or JSON); --wait follows it to the end.
    Send(cmd::send::SendArgs),
    /// Decelerate along the path and wait there.
    Hold(cmd::safety::SafetyArgs),
    /// Continue after a hold.
    Resume(cmd::safety::SafetyArgs),
    /// Stop the running trajectory smoothly and hold.
    Cancel(cmd::safety::SafetyArgs),
    /// Bumpless switch to another controller.
    Switch(cmd::switch::SwitchArgs),
    /// Summarise, plot, export or re-verify MCAP recordings offline.
    Replay(cmd::replay::ReplayArgs),
}

fn main() -> ExitCode {
    // armctl reports every failure itself, in one line (armd_ipc::logging).
    armd_ipc::logging::init_client();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Model(args) => cmd::model::run(args),
        Command::Urdf(args) => cmd::urdf::run(args),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Scenario(args) => cmd::scenario::run(args, &cli.instance),
        Command::Status(args) => cmd::status::run(args, &cli.instance),
        Command::Demo(args) => cmd::demo::run(args, &cli.instance),
        Command::Send(args) => cmd::send::run(args, &cli.instance),
        Command::Hold(args) => cmd::safety::run(SafetyVerb::Hold, args, &cli.instance),
        Command::Resume(args) => cmd::safety::run(SafetyVerb::Resume, args, &cli.instance),
        Command::Cancel(args) => cmd::safety::run(SafetyVerb::Cancel, args, &cli.instance),
        Command::Switch(args) => cmd::switch::run(args, &cli.instance),
        Command::Replay(args) => cmd::replay::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("armctl: {err:#}");
            ExitCode::from(1)
        }
    }
}
