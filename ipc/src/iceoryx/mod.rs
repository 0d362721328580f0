//! The iceoryx2 configuration of every armd process, in one place.
//!
//! Every node is created with [`config`] and armd's own service type [`Service`] (every
//! resource a file under one private root directory, [`service`]); every look-up that needs a
//! configuration (service details, the node list) is given it. The configuration is built
//! here, never read from a file: not from `./config/iceoryx2.toml` in the working directory,
//! not from the user's or the system's iceoryx2 configuration (issue 17: a configuration file
//! planted in the daemon's working directory would have moved its resources). iceoryx2 falls
//! back to its process-wide configuration in one place (cleaning up a dead node whose details
//! cannot be read); [`use_root`] pins that configuration to this one too, so no path of
//! iceoryx2's looks for configuration files.
//!
//! The root directory is chosen once per process ([`use_root`]: the daemon and the plant at
//! start, from `[ipc] root`; clients on first use, [`root::default_root`]) and checked
//! ([`root::prepare`]) before any node exists.

pub mod root;
mod service;

use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, FilePath, SemanticString};

pub use root::RootError;
pub use service::Service;

/// Prefix of every file armd's iceoryx2 nodes create (iceoryx2's default is `iox2_`).
pub const PREFIX: &str = "armd_";

/// How long iceoryx2 waits for a resource another process is still creating before it gives
/// up (iceoryx2's default, written down so that no creation can wait longer).
pub const CREATION_TIMEOUT: Duration = Duration::from_secs(1);

/// File under the root holding the configuration iceoryx2's process-wide fallback is pinned
/// to.
const PINNED_CONFIG_FILE: &str = "iceoryx2.toml";

/// `[ipc]` of the daemon's and the plant's configuration files.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct IpcConfig {
    /// The private root directory of the instance's iceoryx2 resources (absolute; created
    /// 0700 if missing). Unset: `ARMD_IPC_ROOT`, else the default of [`root::default_root`].
    /// The daemon, its plant and its clients must name the same directory.
    pub root: Option<PathBuf>,
}

struct Chosen {
    root: PathBuf,
    config: Config,
}

static CHOSEN: OnceLock<Chosen> = OnceLock::new();
static CHOOSING: Mutex<()> = Mutex::new(());

/// Chooses `root` (`None`: [`root::default_root`]) as this process's iceoryx2 root: creates
/// and checks it, pins iceoryx2's process-wide configuration to it, and returns the
/// configuration every node is created with. Called before the first node; a second call
/// naming the same root returns the same configuration, another root is refused.
pub fn use_root(root: Option<&Path>) -> Result<&'static Config, RootError> {
    let wanted = root.map_or_else(root::default_root, Path::to_path_buf);
    let _choosing = CHOOSING.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(chosen) = CHOSEN.get() {
        if chosen.root == wanted {
            return Ok(&chosen.config);
        }
        return Err(RootError::AlreadyPinned {
            path: wanted,
            other: chosen.root.display().to_string(),
        });
    }
    root::prepare(&wanted)?;
    let config = build(&wanted)?;
    pin_process_wide(&wanted, &config)?;
    let chosen = CHOSEN.get_or_init(|| Chosen {
        root: wanted,
        config,
    });
    Ok(&chosen.config)
}

/// The configuration all armd nodes use: the root chosen by [`use_root`], or on first use the
/// default root.
pub fn config() -> Result<&'static Config, RootError> {
    match CHOSEN.get() {
        Some(chosen) => Ok(&chosen.config),
        None => use_root(None),
    }
}

/// Logs a warning when the chosen root is not on a RAM file system (the default roots are, on a
/// normal system: /run and $XDG_RUNTIME_DIR are tmpfs; on this project's VM /run is not).
pub fn warn_unless_on_ram_filesystem() {
    if let Some(root) = chosen_root() {
        if root::is_on_ram_filesystem(root) == Some(false) {
            tracing::warn!(
                root = %root.display(),
                "the IPC root is not on a RAM file system (tmpfs): its shared memory is file-backed and written back to disk (I/O, write faults on the loop's pages); give it a tmpfs directory ([ipc] root, or ARMD_IPC_ROOT)"
            );
        }
    }
}

/// The root directory chosen by [`use_root`], if one was.
pub fn chosen_root() -> Option<&'static Path> {
    CHOSEN.get().map(|c| c.root.as_path())
}

/// iceoryx2's default configuration with armd's root, prefix and creation timeout.
fn build(root: &Path) -> Result<Config, RootError> {
    let not_accepted = || RootError::NotAccepted {
        path: root.to_owned(),
    };
    let text = root.to_str().ok_or_else(not_accepted)?;
    let with_slash = format!("{}/", text.trim_end_matches('/'));
    let path = iceoryx2::prelude::Path::new(with_slash.as_bytes()).map_err(|_| not_accepted())?;
    let mut config = Config::default();
    config.global.set_root_path(&path);
    config.global.prefix = FileName::new(PREFIX.as_bytes()).map_err(|_| not_accepted())?;
    config.global.creation_timeout = CREATION_TIMEOUT;
    Ok(config)
}

/// Sets iceoryx2's process-wide configuration to `config`, through a file in the private root
/// (iceoryx2 sets it from a file only): its fallback then never searches the working
/// directory or the user's configuration directories.
fn pin_process_wide(root: &Path, config: &Config) -> Result<(), RootError> {
    let file = root.join(PINNED_CONFIG_FILE);
    let pin_error = |reason| RootError::PinConfig {
        path: root.to_owned(),
        reason,
    };
    let text = toml::to_string(config).map_err(|e| pin_error(std::io::Error::other(e)))?;
    // A fresh file each time (rename over the old one): a process reading it sees it whole.
    let tmp = root.join(format!(".{PINNED_CONFIG_FILE}.{}", std::process::id()));
    let mut out = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(&tmp)
        .map_err(pin_error)?;
    out.write_all(text.as_bytes()).map_err(pin_error)?;
    drop(out);
    std::fs::rename(&tmp, &file).map_err(pin_error)?;
    let file_str = file.to_str().ok_or_else(|| RootError::NotAccepted {
        path: root.to_owned(),
    })?;
    let path = FilePath::new(file_str.as_bytes()).map_err(|_| RootError::NotAccepted {
        path: root.to_owned(),
    })?;
    let pinned = Config::setup_global_config_from_file(&path)
        .map_err(|e| pin_error(std::io::Error::other(format!("iceoryx2 refused it: {e:?}"))))?;
    if pinned != config {
        return Err(RootError::AlreadyPinned {
            path: root.to_owned(),
            other: pinned.global.root_path().as_str().to_owned(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    // The choice is process-wide: other tests of this crate may have made it (with the
    // default root) before this one runs, so this test takes whichever root was chosen.
    #[test]
    fn the_configuration_is_chosen_once_and_pinned_process_wide() {
        let config = config().unwrap();
        let root = chosen_root().unwrap();
        assert!(std::ptr::eq(config, use_root(Some(root)).unwrap()));
        assert_eq!(
            config.global.root_path().as_str(),
            format!("{}/", root.display())
        );
        assert_eq!(config.global.prefix.as_str(), PREFIX);
        // iceoryx2's own fallback answers with armd's configuration, not with a file's.
        assert_eq!(Config::global_config(), config);
        let e = use_root(Some(Path::new("/elsewhere")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("already set to another root"), "{e}");
    }
}
