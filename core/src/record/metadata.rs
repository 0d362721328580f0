//! The MCAP metadata record that makes a recording self-describing: which robot, which
//! configuration, which build, which controller table, which clock.

use std::collections::BTreeMap;
use thiserror::Error;

/// Name of the MCAP metadata record written at the start of every recording file.
pub const METADATA_NAME: &str = "armd";

/// Why a metadata record could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MetadataError {
    #[error("recording metadata `{METADATA_NAME}` has no key `{key}`")]
    Missing { key: &'static str },
    #[error("recording metadata key `{key}` = {value:?} is not a valid {what}")]
    Invalid {
        key: &'static str,
        value: String,
        what: &'static str,
    },
}

/// Everything needed to interpret and re-run a recording.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct RecordingMetadata {
    /// armd version (`CARGO_PKG_VERSION` of the daemon).
    pub armd_version: String,
    /// Git revision the daemon was built from (`unknown` when not built from a checkout).
    pub git_revision: String,
    /// Robot registry name (`puma560`, ...).
    pub robot: String,
    /// Joint names, in joint order.
    pub joint_names: Vec<String>,
    /// The controller table, by index (the `controller_index` of `/controller`).
    pub controllers: Vec<String>,
    /// Names of each controller's diagnostic slots (the `extra` of `/controller`), by the
    /// same index. Key `controller_diagnostics`: one `;`-separated group per controller, each
    /// a `,`-separated list (`;w1_nm,w2_nm` for a table `hold`, `sharifi2015`). Empty (and
    /// absent in files of older builds, where no controller had any).
    pub controller_diagnostics: Vec<Vec<String>>,
    /// The daemon's full effective configuration as TOML text.
    pub config_toml: String,
    /// `realtime` or `fast`.
    pub timing_mode: String,
    /// Control period, ns.
    pub period_ns: u64,
    /// Daemon instance name.
    pub instance: String,
    /// Wall-clock start of this file, ns since the Unix epoch.
    pub start_unix_ns: u64,
    /// 0 for the first file of a recording, then 1, 2, ... for each rotation.
    pub file_index: u32,
    /// Why this daemon's previous recording stopped on its own (disk full, I/O error), with
    /// its cycle, loop time and UTC time; only in the first file written after that fault.
    /// Key `previous_recorder_error`, absent when None (and in files of older builds).
    pub previous_recorder_error: Option<String>,
    /// Unix time of loop time 0, ns: every stamp in the file is this plus the loop time
    /// ([`super::LoopClock`]). Key `loop_epoch_unix_ns`; absent in files of older builds, whose
    /// stamps are the loop time itself.
    pub loop_epoch_unix_ns: Option<u64>,
}

fn list(v: &[String]) -> String {
    v.join(",")
}

fn unlist(s: &str) -> Vec<String> {
    if s.is_empty() {
        Vec::new()
    } else {
        s.split(',').map(str::to_owned).collect()
    }
}

impl RecordingMetadata {
    /// How this file's stamps map to loop time.
    pub fn clock(&self) -> super::LoopClock {
        super::LoopClock {
            epoch_unix_ns: self.loop_epoch_unix_ns,
        }
    }

    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        let mut put = |k: &str, v: String| {
            m.insert(k.to_owned(), v);
        };
        put("armd_version", self.armd_version.clone());
        put("git_revision", self.git_revision.clone());
        put("robot", self.robot.clone());
        put("joint_names", list(&self.joint_names));
        put("controllers", list(&self.controllers));
        if !self.controller_diagnostics.is_empty() {
            let groups: Vec<String> = self
                .controller_diagnostics
                .iter()
                .map(|d| list(d))
                .collect();
            put("controller_diagnostics", groups.join(";"));
        }
        put("config_toml", self.config_toml.clone());
        put("timing_mode", self.timing_mode.clone());
        put("period_ns", self.period_ns.to_string());
        put("instance", self.instance.clone());
        put("start_unix_ns", self.start_unix_ns.to_string());
        put("file_index", self.file_index.to_string());
        if let Some(e) = &self.previous_recorder_error {
            put("previous_recorder_error", e.clone());
        }
        if let Some(e) = self.loop_epoch_unix_ns {
            put("loop_epoch_unix_ns", e.to_string());
        }
        m
    }

    pub fn from_map(m: &BTreeMap<String, String>) -> Result<Self, MetadataError> {
        let get = |key: &'static str| {
            m.get(key)
                .map(String::as_str)
                .ok_or(MetadataError::Missing { key })
        };
        fn num<T: std::str::FromStr>(key: &'static str, v: &str) -> Result<T, MetadataError> {
            v.parse().map_err(|_| MetadataError::Invalid {
                key,
                value: v.to_owned(),
                what: "integer",
            })
        }
        Ok(Self {
            armd_version: get("armd_version")?.to_owned(),
            git_revision: get("git_revision")?.to_owned(),
            robot: get("robot")?.to_owned(),
            joint_names: unlist(get("joint_names")?),
            controllers: unlist(get("controllers")?),
            controller_diagnostics: m
                .get("controller_diagnostics")
                .map(|s| s.split(';').map(unlist).collect())
                .unwrap_or_default(),
            config_toml: get("config_toml")?.to_owned(),
            timing_mode: get("timing_mode")?.to_owned(),
            period_ns: num("period_ns", get("period_ns")?)?,
            instance: get("instance")?.to_owned(),
            start_unix_ns: num("start_unix_ns", get("start_unix_ns")?)?,
            file_index: num("file_index", get("file_index")?)?,
            previous_recorder_error: m.get("previous_recorder_error").cloned(),
            loop_epoch_unix_ns: m
                .get("loop_epoch_unix_ns")
                .map(|v| num("loop_epoch_unix_ns", v))
                .transpose()?,
        })
    }
}
