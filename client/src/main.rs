//! armctl: command-line client for armd. Thin: every command lives in `armctl::cmd`.

use std::process::ExitCode;

use armctl::cmd;
use armctl::cmd::safety::SafetyVerb;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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
    /// Shell completions for bash, zsh, fish, elvish or powershell, on standard output.
    Completions { shell: clap_complete::Shell },
    /// Man pages generated from the command line: armctl(1) on standard output, or with
    /// --out DIR armctl.1 and one page per subcommand (armctl-send.1, ...) in DIR.
    Man {
        #[arg(long)]
        out: Option<std::path::PathBuf>,
    },
}

/// `armctl completions SHELL`.
fn completions(shell: clap_complete::Shell) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    use std::io::Write;
    let mut command = Cli::command();
    // Generated into memory first: clap_complete panics on a failed write (a closed pipe).
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut command, "armctl", &mut script);
    std::io::stdout()
        .write_all(&script)
        .context("writing the completions")?;
    Ok(ExitCode::SUCCESS)
}

/// `armctl man [--out DIR]`.
fn man_pages(out: Option<&std::path::Path>) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    let command = Cli::command();
    match out {
        None => clap_mangen::Man::new(command)
            .render(&mut std::io::stdout())
            .context("writing the man page")?,
        Some(dir) => clap_mangen::generate_to(command, dir)
            .with_context(|| format!("writing the man pages to {}", dir.display()))?,
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    // armctl reports every failure itself, in one line (armd_ipc::logging).
    armd_ipc::logging::init_client();
    // `--version` (long): the package version, the git revision it was built from (with
    // `-modified` when tracked files differed from it) and the wire protocol it speaks; `-V`
    // stays the bare version.
    let long_version: &'static str = Box::leak(
        format!(
            "{} (git {}, protocol {})",
            env!("CARGO_PKG_VERSION"),
            env!("ARMD_GIT_REVISION"),
            armd_core::wire::PROTOCOL_VERSION
        )
        .into_boxed_str(),
    );
    let matches = Cli::command().long_version(long_version).get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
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
        Command::Completions { shell } => completions(*shell),
        Command::Man { out } => man_pages(out.as_deref()),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("armctl: {err:#}");
            ExitCode::from(1)
        }
    }
}
