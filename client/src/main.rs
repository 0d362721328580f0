//! armctl: command-line client for armd. Thin: every command lives in `armctl::cmd`.

use std::process::ExitCode;

use armctl::cli_error::CliError;
use armctl::cmd;
use armctl::cmd::safety::SafetyVerb;
use armctl::exit_code;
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
    /// Machine-readable output: one JSON object per line on stdout, errors as
    /// {"error": CODE, "message": TEXT} on stdout (also accepted after the verb).
    #[arg(long, global = true)]
    json: bool,
    /// Talk to the daemon through its operators' socket at PATH (for members of the daemon's
    /// [access] group; also ARMD_SOCKET). Unset: iceoryx2 when this user may use the
    /// daemon's root, else the socket at its default place.
    #[arg(long, global = true, value_name = "PATH")]
    socket: Option<std::path::PathBuf>,
    /// The name this client declares in its requests (shown with its uid and pid in the
    /// daemon's status, log and recording): 1 to 32 printable ASCII characters, no spaces.
    #[arg(long, global = true, value_name = "NAME", default_value = armctl::client_name::DEFAULT_CLIENT_NAME, value_parser = parse_client_name)]
    client_name: String,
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
    /// Set or clear the point obstacles the active controller avoids (HyRiSo laws).
    #[command(subcommand)]
    Obstacles(cmd::obstacles::ObstaclesCommand),
    /// Summarise, plot, export or re-verify MCAP recordings offline.
    Replay(cmd::replay::ReplayArgs),
    /// Start, stop or ask about the daemon's MCAP recording.
    #[command(subcommand)]
    Record(cmd::record::RecordCommand),
    /// Shell completions for bash, zsh, fish, elvish or powershell, on standard output.
    Completions { shell: clap_complete::Shell },
    /// Man pages generated from the command line: armctl(1) on standard output, or with
    /// --out DIR armctl.1 and one page per subcommand (armctl-send.1, ...) in DIR.
    Man {
        #[arg(long)]
        out: Option<std::path::PathBuf>,
    },
}

impl Command {
    /// The verb's own `--json` flag (kept so `armctl VERB --json` parses as before; clap does
    /// not propagate the global flag into a verb that has its own), if it has one.
    fn json_flag(&mut self) -> Option<&mut bool> {
        use cmd::bench::BenchCommand;
        use cmd::scenario::ScenarioCommand;
        match self {
            Command::Model(a) => Some(&mut a.json),
            Command::Status(a) => Some(&mut a.json),
            Command::Bench(BenchCommand::Dynamics(a)) => Some(&mut a.json),
            Command::Scenario(ScenarioCommand::Run(a)) => Some(&mut a.json),
            Command::Scenario(ScenarioCommand::List(a)) => Some(&mut a.json),
            Command::Scenario(ScenarioCommand::Show(a)) => Some(&mut a.json),
            Command::Scenario(ScenarioCommand::Sweep(a)) => Some(&mut a.json),
            Command::Demo(a) => Some(&mut a.json),
            Command::Send(a) => Some(&mut a.json),
            Command::Hold(a) | Command::Resume(a) | Command::Cancel(a) => Some(&mut a.json),
            Command::Switch(a) => Some(&mut a.json),
            Command::Obstacles(a) => Some(a.json_flag()),
            Command::Replay(a) => Some(&mut a.json),
            Command::Urdf(_)
            | Command::Record(_)
            | Command::Completions { .. }
            | Command::Man { .. } => None,
        }
    }
}

/// `--client-name NAME`, checked as the daemon expects it.
fn parse_client_name(name: &str) -> Result<String, String> {
    armd_core::wire::check_client_name(name)
        .map(|()| name.to_owned())
        .map_err(|e| e.to_string())
}

/// A command line clap refused: its message and exit code 2, as JSON on stdout when `--json`
/// is among the arguments (help and version requests print as clap does).
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    let wants_json = std::env::args_os().any(|a| a == "--json");
    let informational = matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    );
    if !wants_json || informational {
        e.exit();
    }
    let message = e.render().to_string();
    let message = message.trim().trim_start_matches("error: ");
    println!(
        "{}",
        serde_json::json!({"error": "usage", "message": message})
    );
    ExitCode::from(exit_code::USAGE)
}

/// The command line with the exit-code table after the help (so `--help` and the man page
/// list every code).
fn cli_command() -> clap::Command {
    Cli::command().after_help(exit_code::help_text())
}

/// `armctl completions SHELL`.
fn completions(shell: clap_complete::Shell) -> anyhow::Result<ExitCode> {
    use anyhow::Context;
    use std::io::Write;
    let mut command = cli_command();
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
    let command = cli_command();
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
    let matches = match cli_command().long_version(long_version).try_get_matches() {
        Ok(m) => m,
        Err(e) => return usage_error(e),
    };
    let mut cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    // `armctl --json VERB` and `armctl VERB --json` mean the same.
    let json = match cli.command.json_flag() {
        Some(flag) => {
            *flag |= cli.json;
            *flag
        }
        None => cli.json,
    };
    // Checked by clap already.
    let _ = armctl::client_name::set_client_name(&cli.client_name);
    if let Some(path) = &cli.socket {
        armctl::socket::force_socket(path.clone());
    }
    let result = match &cli.command {
        Command::Model(args) => cmd::model::run(args),
        Command::Urdf(args) => cmd::urdf::run(args, json),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Scenario(args) => cmd::scenario::run(args, &cli.instance),
        Command::Status(args) => cmd::status::run(args, &cli.instance),
        Command::Demo(args) => cmd::demo::run(args, &cli.instance),
        Command::Send(args) => cmd::send::run(args, &cli.instance),
        Command::Hold(args) => cmd::safety::run(SafetyVerb::Hold, args, &cli.instance),
        Command::Resume(args) => cmd::safety::run(SafetyVerb::Resume, args, &cli.instance),
        Command::Cancel(args) => cmd::safety::run(SafetyVerb::Cancel, args, &cli.instance),
        Command::Switch(args) => cmd::switch::run(args, &cli.instance),
        Command::Obstacles(args) => cmd::obstacles::run(args, &cli.instance),
        Command::Replay(args) => cmd::replay::run(args),
        Command::Record(args) => cmd::record::run(args, &cli.instance, json),
        Command::Completions { shell } => completions(*shell),
        Command::Man { out } => man_pages(out.as_deref()),
    };
    // Every failure is reported here, once: one line on stderr, or the JSON error object on
    // stdout; the exit code is its class's (armctl::exit_code).
    match result {
        Ok(code) => code,
        Err(err) => {
            if json {
                println!("{}", CliError::json_of(&err));
            } else {
                eprintln!("{}", CliError::text_of(&err));
            }
            ExitCode::from(CliError::exit_of(&err))
        }
    }
}
