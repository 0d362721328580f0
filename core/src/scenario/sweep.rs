//! Parameter sweeps: `--set KEY=V1,V2,...` expanded into one assignment list per run.
//!
//! Values of a scalar parameter (number, choice, text, bool) are separated by `,`; values of
//! a vector, per-joint or tuples parameter (whose own syntax uses `,`) by `|`, e.g.
//! `--set gd=200,200|100,100`. Runs are the cartesian product of the keys' lists in the order
//! given (the first key varies slowest), or with `zip` element-wise (every list of more than
//! one value must have the same length; single values repeat). Every run's assignments are
//! checked against the table before anything runs.

use super::params::{ParamError, ParamTable};

/// How the keys' value lists combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SweepMode {
    Cartesian,
    Zip,
}

/// Why a sweep could not be expanded.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("--zip: {first} has {first_len} values but {other} has {other_len}")]
    ZipLength {
        first: String,
        first_len: usize,
        other: String,
        other_len: usize,
    },
    #[error("sweep: {runs} runs is more than the limit of {limit}")]
    TooMany { runs: usize, limit: usize },
}

/// Largest number of runs one sweep expands to.
pub const MAX_RUNS: usize = 1000;

/// One run of a sweep: its `KEY=VALUE` assignments (the sweep's keys only) and a label
/// (`alpha=20, beta=40`).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRun {
    pub assignments: Vec<String>,
    pub label: String,
}

/// Expand `sets` (each `KEY=V1,V2,...`) against `table`.
pub fn expand_sweep<S: AsRef<str>>(
    table: &ParamTable,
    sets: &[S],
    mode: SweepMode,
) -> Result<Vec<SweepRun>, SweepError> {
    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
    for s in sets {
        let (key, values) = ParamTable::split_assignment(s.as_ref())?;
        let Some(spec) = table.spec(key) else {
            return Err(table.unknown(key).into());
        };
        if axes.iter().any(|(k, _)| k == key) {
            return Err(ParamError::Repeated {
                key: key.to_string(),
            }
            .into());
        }
        let sep = if spec.kind.is_scalar() { ',' } else { '|' };
        // `split` yields at least one item; an empty one fails to parse below, by name.
        let list: Vec<String> = values.split(sep).map(|v| v.trim().to_string()).collect();
        axes.push((key.to_string(), list));
    }
    let count = match mode {
        SweepMode::Cartesian => axes
            .iter()
            .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
            .unwrap_or(usize::MAX),
        SweepMode::Zip => {
            let mut len = 1;
            let mut first: Option<(&str, usize)> = None;
            for (k, v) in &axes {
                if v.len() == 1 {
                    continue;
                }
                match first {
                    None => {
                        first = Some((k, v.len()));
                        len = v.len();
                    }
                    Some((fk, fl)) if fl != v.len() => {
                        return Err(SweepError::ZipLength {
                            first: fk.to_string(),
                            first_len: fl,
                            other: k.clone(),
                            other_len: v.len(),
                        })
                    }
                    Some(_) => {}
                }
            }
            len
        }
    };
    if count > MAX_RUNS {
        return Err(SweepError::TooMany {
            runs: count,
            limit: MAX_RUNS,
        });
    }
    let mut runs = Vec::with_capacity(count);
    for r in 0..count {
        let mut rest = r;
        let mut pairs = Vec::with_capacity(axes.len());
        // Cartesian: the last key varies fastest.
        let mut index = vec![0; axes.len()];
        match mode {
            SweepMode::Cartesian => {
                for (i, (_, v)) in axes.iter().enumerate().rev() {
                    index[i] = rest % v.len();
                    rest /= v.len();
                }
            }
            SweepMode::Zip => {
                for (i, (_, v)) in axes.iter().enumerate() {
                    index[i] = if v.len() == 1 { 0 } else { r };
                }
            }
        }
        for (i, (k, v)) in axes.iter().enumerate() {
            pairs.push((k.as_str(), v[index[i]].as_str()));
        }
        let assignments: Vec<String> = pairs.iter().map(|(k, v)| format!("{k}={v}")).collect();
        // Check the run now, so that a bad value stops the sweep before any run.
        table.apply(&assignments)?;
        runs.push(SweepRun {
            label: assignments.join(", "),
            assignments,
        });
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::params::{ParamSpec, Range};

    fn table() -> ParamTable {
        ParamTable::new(2)
            .with(ParamSpec::number("alpha", "m/s^2", 20.0, "robust gain").range(Range::Positive))
            .with(ParamSpec::number("beta", "1/s^2", 40.0, "position gain"))
            .with(ParamSpec::per_joint(
                "gd",
                "N m/rad",
                &[200.0, 200.0],
                "stiffness",
            ))
    }

    #[test]
    fn cartesian_product_in_key_order() {
        let runs = expand_sweep(
            &table(),
            &["alpha=20,60", "beta=40,75,100"],
            SweepMode::Cartesian,
        )
        .unwrap();
        let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "alpha=20, beta=40",
                "alpha=20, beta=75",
                "alpha=20, beta=100",
                "alpha=60, beta=40",
                "alpha=60, beta=75",
                "alpha=60, beta=100"
            ]
        );
    }

    #[test]
    fn zip_pairs_element_wise_and_repeats_single_values() {
        let runs = expand_sweep(
            &table(),
            &["alpha=20,60,100", "beta=40,75,100", "gd=100,100"],
            SweepMode::Zip,
        )
        .unwrap();
        assert_eq!(runs.len(), 3);
        assert_eq!(runs[2].assignments, ["alpha=100", "beta=100", "gd=100,100"]);
        let e =
            expand_sweep(&table(), &["alpha=20,60,100", "beta=40,75"], SweepMode::Zip).unwrap_err();
        assert_eq!(e.to_string(), "--zip: alpha has 3 values but beta has 2");
    }

    #[test]
    fn vector_values_split_on_the_bar_and_bad_values_fail_before_running() {
        let runs = expand_sweep(&table(), &["gd=200,200|100,50"], SweepMode::Cartesian).unwrap();
        assert_eq!(runs[1].assignments, ["gd=100,50"]);
        let e = expand_sweep(&table(), &["alpha=20,-1"], SweepMode::Cartesian).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter alpha = \"-1\": expected a number > 0 (m/s^2)"
        );
        let e = expand_sweep(&table(), &["gamma=1"], SweepMode::Cartesian).unwrap_err();
        assert!(
            e.to_string().starts_with("unknown parameter \"gamma\""),
            "{e}"
        );
        let e = expand_sweep(&table(), &["alpha=1", "alpha=2"], SweepMode::Cartesian).unwrap_err();
        assert_eq!(e.to_string(), "parameter alpha is set twice");
    }
}
