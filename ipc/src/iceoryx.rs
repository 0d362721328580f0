//! The iceoryx2 configuration of every armd process, in one place.
//!
//! Every node is created with [`config`], and every look-up that needs a configuration
//! (service details, the node list) is given it: nothing asks iceoryx2 for its global
//! configuration, which searches for configuration files and warns on stderr ("No config file
//! was loaded, a config with default values will be used") when there is none. A user's first
//! line on the terminal is armd's own.
//!
//! Today this is iceoryx2's built-in default (root directory `/tmp/iceoryx2`, shared memory
//! under `/dev/shm`), so that processes of this build and of earlier builds find each other.

use std::sync::OnceLock;

use iceoryx2::config::Config;

/// The iceoryx2 configuration all armd nodes use.
pub fn config() -> &'static Config {
    static CONFIG: OnceLock<Config> = OnceLock::new();
    CONFIG.get_or_init(Config::default)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_configuration_is_built_once_with_the_default_root() {
        assert!(std::ptr::eq(config(), config()));
        assert_eq!(config().global.root_path().as_str(), "/tmp/iceoryx2/");
    }
}
