//! Trajectory files: CSV and JSON, parsed from bytes handed in by the caller (no file I/O here).
//!
//! CSV: a header row, then one point per row. Columns are named; order is free.
//! - joint space: `t,q1,...,qn`, optionally `qd1..qdn` and/or `qdd1..qddn`;
//! - task space: `t,x,y,z,qw,qx,qy,qz`, optionally `vx,vy,vz` and/or `ax,ay,az`.
//!
//! Blank lines and lines starting with `#` are skipped. The first data row is point 0.
//!
//! JSON:
//! ```json
//! {"space": "joint", "points": [{"t": 0.0, "q": [0, 0.5], "qd": [0, 0], "qdd": [0, 0]}]}
//! {"space": "task", "points": [{"t": 0.0, "position": [0.4, 0.1, 0.3],
//!   "orientation": [1, 0, 0, 0], "velocity": [0, 0, 0], "acceleration": [0, 0, 0]}]}
//! ```
//! (`qd`, `qdd`, `velocity`, `acceleration` optional; `space` defaults to `joint`.)

use super::waypoint::{JointWaypoint, Space, TaskWaypoint, Waypoints};
use crate::MAX_DOF;

/// A trajectory file that could not be read. `point` is the 0-based point (data row) at
/// fault, where there is one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct FileError {
    pub point: Option<usize>,
    pub message: String,
}

fn err(point: Option<usize>, message: String) -> FileError {
    FileError { point, message }
}

/// Parses a trajectory file. The format is detected from the content (`{` first: JSON, else
/// CSV). `space`, when given, is what the caller expects; a file of the other space is an
/// error.
pub fn parse_trajectory(bytes: &[u8], space: Option<Space>) -> Result<Waypoints, FileError> {
    if bytes.contains(&0) {
        return Err(err(
            None,
            "file contains NUL bytes: not a text trajectory file (binary?)".into(),
        ));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        err(
            None,
            format!(
                "file is not UTF-8 text (invalid byte at offset {}): binary file?",
                e.valid_up_to()
            ),
        )
    })?;
    let trimmed = text.trim_start_matches('\u{feff}').trim_start();
    if trimmed.is_empty() {
        return Err(err(None, "file is empty".into()));
    }
    let waypoints = if trimmed.starts_with('{') {
        parse_json(trimmed)?
    } else {
        parse_csv(trimmed)?
    };
    if let Some(expected) = space {
        if waypoints.space() != expected {
            return Err(err(
                None,
                format!(
                    "file holds a {}-space trajectory but --space {} was given",
                    waypoints.space().name(),
                    expected.name()
                ),
            ));
        }
    }
    Ok(waypoints)
}

/// Column layout found in a CSV header.
struct Columns {
    t: usize,
    /// Joint space: q, qd, qdd (per joint); task space: x..qz, v, a.
    main: Vec<usize>,
    first_derivative: Option<Vec<usize>>,
    second_derivative: Option<Vec<usize>>,
}

fn find(header: &[&str], name: &str) -> Option<usize> {
    header.iter().position(|h| h.eq_ignore_ascii_case(name))
}

/// Columns named `prefix1..prefixK` (consecutive from 1).
fn numbered(header: &[&str], prefix: &str) -> Vec<usize> {
    (1..)
        .map_while(|k| find(header, &format!("{prefix}{k}")))
        .collect()
}

fn named(header: &[&str], names: &[&str]) -> Result<Option<Vec<usize>>, FileError> {
    let found: Vec<Option<usize>> = names.iter().map(|n| find(header, n)).collect();
    if found.iter().all(Option::is_none) {
        return Ok(None);
    }
    match found.iter().position(Option::is_none) {
        Some(k) => Err(err(
            None,
            format!(
                "header: column {} missing (give all of {} or none)",
                names[k],
                names.join(",")
            ),
        )),
        None => Ok(Some(found.into_iter().flatten().collect())),
    }
}

fn parse_csv(text: &str) -> Result<Waypoints, FileError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| {
        let l = l.trim();
        !l.is_empty() && !l.starts_with('#')
    });
    let Some((_, header_line)) = lines.next() else {
        return Err(err(None, "file has no header".into()));
    };
    let header: Vec<&str> = header_line.split(',').map(str::trim).collect();
    let Some(t) = find(&header, "t") else {
        return Err(err(
            None,
            format!(
                "header `{}` has no `t` column (expected `t,q1,...,qn` or `t,x,y,z,qw,qx,qy,qz`)",
                header_line.trim()
            ),
        ));
    };
    let q = numbered(&header, "q");
    let task_cols = named(&header, &["x", "y", "z", "qw", "qx", "qy", "qz"])?;
    let (space, cols) = match (q.is_empty(), task_cols) {
        (false, None) => {
            if q.len() > MAX_DOF {
                return Err(err(
                    None,
                    format!(
                        "header has {} joint columns, at most {MAX_DOF} are supported",
                        q.len()
                    ),
                ));
            }
            let n = q.len();
            let qd = numbered(&header, "qd");
            let qdd = numbered(&header, "qdd");
            for (name, c) in [("qd", &qd), ("qdd", &qdd)] {
                if !c.is_empty() && c.len() != n {
                    return Err(err(
                        None,
                        format!("header has {} {name} columns for {n} joints", c.len()),
                    ));
                }
            }
            let cols = Columns {
                t,
                main: q,
                first_derivative: (!qd.is_empty()).then_some(qd),
                second_derivative: (!qdd.is_empty()).then_some(qdd),
            };
            (Space::Joint, cols)
        }
        (true, Some(pose)) => {
            let cols = Columns {
                t,
                main: pose,
                first_derivative: named(&header, &["vx", "vy", "vz"])?,
                second_derivative: named(&header, &["ax", "ay", "az"])?,
            };
            (Space::Task, cols)
        }
        (false, Some(_)) => {
            return Err(err(
                None,
                "header mixes joint (q1..) and task (x,y,z,...) columns".into(),
            ))
        }
        (true, None) => {
            return Err(err(
                None,
                format!(
                    "header `{}`: expected `t,q1,...,qn` or `t,x,y,z,qw,qx,qy,qz`",
                    header_line.trim()
                ),
            ))
        }
    };

    let mut joint = Vec::new();
    let mut task = Vec::new();
    for (point, (line_no, line)) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != header.len() {
            return Err(err(
                Some(point),
                format!(
                    "line {} (point {point}): {} fields, the header has {}",
                    line_no + 1,
                    fields.len(),
                    header.len()
                ),
            ));
        }
        let value = |col: usize| -> Result<f64, FileError> {
            fields[col].parse::<f64>().map_err(|_| {
                err(
                    Some(point),
                    format!(
                        "line {} (point {point}), column {}: `{}` is not a number",
                        line_no + 1,
                        header[col],
                        fields[col]
                    ),
                )
            })
        };
        let values = |cols: &[usize]| -> Result<Vec<f64>, FileError> {
            cols.iter().map(|&c| value(c)).collect()
        };
        let t = value(cols.t)?;
        let main = values(&cols.main)?;
        let d1 = cols.first_derivative.as_deref().map(values).transpose()?;
        let d2 = cols.second_derivative.as_deref().map(values).transpose()?;
        match space {
            Space::Joint => {
                let mut p = JointWaypoint::new(t, &main);
                p.qd = d1.map(|v| to_array(&v));
                p.qdd = d2.map(|v| to_array(&v));
                joint.push(p);
            }
            Space::Task => {
                let mut p = TaskWaypoint::new(
                    t,
                    [main[0], main[1], main[2]],
                    [main[3], main[4], main[5], main[6]],
                );
                p.velocity = d1.map(|v| [v[0], v[1], v[2]]);
                p.acceleration = d2.map(|v| [v[0], v[1], v[2]]);
                task.push(p);
            }
        }
    }
    Ok(match space {
        Space::Joint => Waypoints::Joint(joint),
        Space::Task => Waypoints::Task(task),
    })
}

fn to_array(v: &[f64]) -> [f64; MAX_DOF] {
    let mut a = [0.0; MAX_DOF];
    let n = v.len().min(MAX_DOF);
    a[..n].copy_from_slice(&v[..n]);
    a
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonFile {
    #[serde(default)]
    space: Option<String>,
    points: Vec<serde_json::Value>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonJointPoint {
    t: f64,
    q: Vec<f64>,
    qd: Option<Vec<f64>>,
    qdd: Option<Vec<f64>>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonTaskPoint {
    t: f64,
    position: [f64; 3],
    orientation: [f64; 4],
    velocity: Option<[f64; 3]>,
    acceleration: Option<[f64; 3]>,
}

fn parse_json(text: &str) -> Result<Waypoints, FileError> {
    let file: JsonFile = serde_json::from_str(text).map_err(|e| err(None, format!("JSON: {e}")))?;
    let space = match file.space.as_deref() {
        None | Some("joint") => Space::Joint,
        Some("task") => Space::Task,
        Some(other) => {
            return Err(err(
                None,
                format!("JSON: space `{other}` is neither `joint` nor `task`"),
            ))
        }
    };
    let bad =
        |point: usize, e: serde_json::Error| err(Some(point), format!("JSON point {point}: {e}"));
    match space {
        Space::Joint => {
            let mut out = Vec::with_capacity(file.points.len());
            for (i, v) in file.points.into_iter().enumerate() {
                let p: JsonJointPoint = serde_json::from_value(v).map_err(|e| bad(i, e))?;
                for (name, len) in [
                    ("qd", p.qd.as_ref().map(Vec::len)),
                    ("qdd", p.qdd.as_ref().map(Vec::len)),
                ] {
                    if let Some(len) = len {
                        if len != p.q.len() {
                            return Err(err(
                                Some(i),
                                format!(
                                    "JSON point {i}: {name} has {len} values, q has {}",
                                    p.q.len()
                                ),
                            ));
                        }
                    }
                }
                let mut w = JointWaypoint::new(p.t, &p.q);
                w.qd = p.qd.as_deref().map(to_array);
                w.qdd = p.qdd.as_deref().map(to_array);
                out.push(w);
            }
            Ok(Waypoints::Joint(out))
        }
        Space::Task => {
            let mut out = Vec::with_capacity(file.points.len());
            for (i, v) in file.points.into_iter().enumerate() {
                let p: JsonTaskPoint = serde_json::from_value(v).map_err(|e| bad(i, e))?;
                out.push(TaskWaypoint {
                    t: p.t,
                    position: p.position,
                    orientation: p.orientation,
                    velocity: p.velocity,
                    acceleration: p.acceleration,
                });
            }
            Ok(Waypoints::Task(out))
        }
    }
}

/// Writes joint waypoints as CSV (`t,q1..qn`), the format [`parse_trajectory`] reads.
pub fn joint_csv(points: &[JointWaypoint]) -> String {
    let n = points.first().map_or(0, |p| p.dof.min(MAX_DOF));
    let mut out = String::from("t");
    for j in 1..=n {
        out.push_str(&format!(",q{j}"));
    }
    out.push('\n');
    for p in points {
        out.push_str(&format!("{}", p.t));
        for j in 0..n {
            out.push_str(&format!(",{}", p.q[j]));
        }
        out.push('\n');
    }
    out
}

/// Writes task waypoints as CSV (`t,x,y,z,qw,qx,qy,qz`).
pub fn task_csv(points: &[TaskWaypoint]) -> String {
    let mut out = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for p in points {
        let [x, y, z] = p.position;
        let [w, qx, qy, qz] = p.orientation;
        out.push_str(&format!("{},{x},{y},{z},{w},{qx},{qy},{qz}\n", p.t));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_joint_round_trip() {
        let text = "# comment\nt,q1,q2\n0,0.1,0.2\n\n1.5,0.3,-0.4\n";
        let Waypoints::Joint(p) = parse_trajectory(text.as_bytes(), None).unwrap() else {
            panic!()
        };
        assert_eq!(p.len(), 2);
        assert_eq!(
            (p[1].t, p[1].dof, p[1].q[0], p[1].q[1]),
            (1.5, 2, 0.3, -0.4)
        );
        let again = parse_trajectory(joint_csv(&p).as_bytes(), Some(Space::Joint)).unwrap();
        assert_eq!(again, Waypoints::Joint(p));
    }

    #[test]
    fn csv_errors_name_line_point_and_column() {
        let e = parse_trajectory(b"t,q1,q2\n0,0,0\n1,abc,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3 (point 1), column q1: `abc` is not a number"
        );
        assert_eq!(e.point, Some(1));
        let e = parse_trajectory(b"t,q1,q2\n0,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 2 (point 0): 2 fields, the header has 3"
        );
        let e = parse_trajectory(b"t,x,y,z,qw,qx\n0,0,0,0,1,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "header: column qy missing (give all of x,y,z,qw,qx,qy,qz or none)"
        );
    }

    #[test]
    fn binary_and_wrong_space_are_refused() {
        let e = parse_trajectory(&[0x89, b'P', b'N', b'G', 0, 1, 2], None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "file contains NUL bytes: not a text trajectory file (binary?)"
        );
        let e = parse_trajectory(&[0xff, 0xfe, b'a'], None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "file is not UTF-8 text (invalid byte at offset 0): binary file?"
        );
        let e = parse_trajectory(b"t,q1\n0,0\n", Some(Space::Task)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "file holds a joint-space trajectory but --space task was given"
        );
    }

    #[test]
    fn json_task_points() {
        let text = r#"{"space": "task", "points": [{"t": 0, "position": [0.1, 0.2, 0.3], "orientation": [1, 0, 0, 0]}]}"#;
        let Waypoints::Task(p) = parse_trajectory(text.as_bytes(), None).unwrap() else {
            panic!()
        };
        assert_eq!(p[0].position, [0.1, 0.2, 0.3]);
        let e = parse_trajectory(br#"{"points": [{"t": 0, "q": [1, 2], "qd": [1]}]}"#, None)
            .unwrap_err();
        assert_eq!(e.to_string(), "JSON point 0: qd has 1 values, q has 2");
    }
}
