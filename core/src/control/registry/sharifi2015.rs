//! Registering `sharifi2015` from `[controllers.sharifi2015]`.
//!
//! The controller's gains are checked against (or derived from) the bounds of the robot's
//! model, so building it samples the model (`model_bounds`, `bounds_samples`
//! configurations). It is registered for the paper's robot (`puma560`) by default, and for
//! any other robot only when its section is present (the default impedance is the PUMA's).
//! Bounds are computed once per (robot, samples) in a process and reused: the daemon, its
//! configuration check and `replay --verify` build the same table.

use super::RegistryError;
use crate::control::sharifi2015::params::BOUNDS_SAMPLES_MAX;
use crate::control::sharifi2015::{bounds_config, Sharifi2015, Sharifi2015Params};
use crate::control::Tan2004Params;
use crate::model::{
    model_bounds, robot_by_name, BoundsConfig, BoundsError, ModelBounds, RobotModel, RobotVisitor,
};
use std::sync::{Mutex, OnceLock};

/// The robot `sharifi2015` is registered for without a section.
pub const SHARIFI2015_DEFAULT_ROBOT: &str = "puma560";

struct Bounds<'a>(&'a BoundsConfig);

impl RobotVisitor for Bounds<'_> {
    type Output = Result<ModelBounds, BoundsError>;
    fn visit<const M: usize>(self, model: &dyn RobotModel<M>) -> Self::Output {
        model_bounds(model, self.0)
    }
}

type BoundsCache = Mutex<Vec<((String, usize), ModelBounds)>>;

fn cached_bounds(robot: &str, cfg: &BoundsConfig) -> Result<ModelBounds, RegistryError> {
    static CACHE: OnceLock<BoundsCache> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    let key = (robot.to_owned(), cfg.samples);
    if let Some((_, b)) = cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|(k, _)| *k == key)
    {
        return Ok(b.clone());
    }
    let error = |message: String| RegistryError::Sharifi2015 { message };
    let model = robot_by_name(robot).map_err(|e| error(e.to_string()))?;
    let bounds = model
        .visit(Bounds(cfg))
        .map_err(|e| error(format!("model bounds of {robot}: {e}")))?;
    cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((key, bounds.clone()));
    Ok(bounds)
}

/// The `sharifi2015` controller for `robot`, or `None` when it is not registered (another
/// robot and no section).
pub fn build<const N: usize>(
    section: Option<&toml::Value>,
    robot: &str,
    tan: &Tan2004Params,
) -> Result<Option<Sharifi2015<N>>, RegistryError> {
    let error = |message: String| RegistryError::Sharifi2015 { message };
    let params: Sharifi2015Params = match section {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| error(e.to_string().trim_end().to_owned()))?,
        None if robot == SHARIFI2015_DEFAULT_ROBOT => Sharifi2015Params::default(),
        None => return Ok(None),
    };
    if !(1..=BOUNDS_SAMPLES_MAX).contains(&params.bounds_samples) {
        return Err(RegistryError::OutOfRange {
            key: "controllers.sharifi2015.bounds_samples".into(),
            range: format!("1..={BOUNDS_SAMPLES_MAX} (sampled when the table is built)"),
            value: params.bounds_samples.to_string(),
        });
    }
    let bounds = cached_bounds(robot, &bounds_config(&params))?;
    Sharifi2015::<N>::new(&params, tan, &bounds)
        .map(Some)
        .map_err(|e| error(e.to_string()))
}

#[cfg(test)]
mod tests {

    use crate::control::registry::{build_table, ControllersConfig};

    fn config(section: &str) -> ControllersConfig {
        toml::from_str(section).unwrap()
    }

    #[test]
    fn registered_for_the_puma_by_default_and_elsewhere_only_with_a_section() {
        let t = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
        assert!(t.index_of("sharifi2015").is_some());
        let t = build_table::<2>(&ControllersConfig::default(), "elbow2").unwrap();
        assert!(t.index_of("sharifi2015").is_none());
        // The defaults are the PUMA's six joints: elbow2 needs its own per-joint values.
        let err = build_table::<2>(&config("[sharifi2015]\nphi = [0.03]\n"), "elbow2")
            .err()
            .unwrap();
        assert_eq!(
            err.to_string(),
            "[controllers.sharifi2015]: md: 6 values given, the robot has 2 joints (give 1 or 2)"
        );
        let two = "[sharifi2015]\nmd = [1.0]\ncd = [20.0]\ngd = [100.0]\nk = [10.0]\n";
        let t = build_table::<2>(&config(two), "elbow2").unwrap();
        assert!(t.index_of("sharifi2015").is_some());
    }

    #[test]
    fn bad_sections_are_refused_by_key_with_the_range() {
        let err = |s: &str| {
            build_table::<6>(&config(s), "puma560")
                .err()
                .unwrap()
                .to_string()
        };
        assert_eq!(
            err("[sharifi2015]\nbounds_samples = 0\n"),
            "controllers.sharifi2015.bounds_samples: must be in 1..=100000 (sampled when the \
             table is built), got 0"
        );
        assert_eq!(
            err("[sharifi2015]\nk1_margin = 0.5\n"),
            "[controllers.sharifi2015]: k1_margin: must be in [1, inf) (a factor over a \
             sampled bound), got 0.5"
        );
        assert_eq!(
            err("[sharifi2015]\nk = [0.0]\n"),
            "[controllers.sharifi2015]: k[1]: must be in finite values > 0 (K of (23) is \
             positive definite), got 0"
        );
        assert!(err("[sharifi2015]\ncd = [1.0]\n")
            .starts_with("[controllers.sharifi2015]: cd[1]: under-damped desired impedance"));
        assert!(err("[sharifi2015]\nstiffness = 3\n")
            .starts_with("[controllers.sharifi2015]: unknown field `stiffness`"));
    }
}
