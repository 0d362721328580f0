//! Trajectory files: CSV and JSON, parsed from bytes handed in by the caller (no file I/O here).
//!
//! CSV: a header row, then one point per row. Columns are named; order is free.
//! - joint space: `t,q1,...,qn`, optionally `qd1..qdn` and/or `qdd1..qddn`;
//! - task space: `t,x,y,z,qw,qx,qy,qz`, optionally `vx,vy,vz` and/or `ax,ay,az`;
//! - planar task space (robots moving in the base x-y plane, e.g. elbow2): `t,x,y`,
//!   optionally `vx,vy` and/or `ax,ay` (x and y without z or a quaternion).
//!
//! Column names are case-insensitive. Every column must be one of these (an unknown column is
//! refused, naming it and the accepted names, at the first one: a header with a million
//! unknown columns is refused as cheaply as one with one), none may appear twice (both
//! positions are named), and numbered columns run from 1 without gaps. Blank lines and lines
//! starting with `#` are skipped. The first data row is point 0.
//!
//! JSON joint points carry at most [`MAX_DOF`] values and all as many as point 0 (the wire
//! has one joint count per request), reported with the real count.
//!
//! JSON:
//! ```json
//! {"space": "joint", "points": [{"t": 0.0, "q": [0, 0.5], "qd": [0, 0], "qdd": [0, 0]}]}
//! {"space": "task", "points": [{"t": 0.0, "position": [0.4, 0.1, 0.3],
//!   "orientation": [1, 0, 0, 0], "velocity": [0, 0, 0], "acceleration": [0, 0, 0]}]}
//! {"space": "planar", "points": [{"t": 0.0, "position": [1.0, 1.0],
//!   "velocity": [0, 0], "acceleration": [0, 0]}]}
//! ```
//! (`qd`, `qdd`, `velocity`, `acceleration` optional; `space` defaults to `joint`.)
//!
//! Reach policy (task space, [`parse_trajectory_reach`]): CSV `# reach = boundary`, JSON
//! `"reach": "boundary"`; `strict` when not declared.

use super::reach::ReachPolicy;
use super::waypoint::{JointWaypoint, PlanarWaypoint, Space, TaskWaypoint, Waypoints};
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

/// Parses a trajectory file and the reach policy it declares ([`ReachPolicy::Strict`] when
/// it declares none). CSV: a comment line `# reach = boundary` (or `strict`) anywhere in the
/// file; JSON: a top-level `"reach": "boundary"`. Everything else as [`parse_trajectory`].
pub fn parse_trajectory_reach(
    bytes: &[u8],
    space: Option<Space>,
) -> Result<(Waypoints, ReachPolicy), FileError> {
    let waypoints = parse_trajectory(bytes, space)?;
    // parse_trajectory accepted the bytes as UTF-8 text.
    let text = std::str::from_utf8(bytes).unwrap_or_default();
    let trimmed = text.trim_start_matches('\u{feff}').trim_start();
    let reach = if trimmed.starts_with('{') {
        json_reach(trimmed)?
    } else {
        csv_reach(text)?
    };
    Ok((waypoints, reach.unwrap_or_default()))
}

fn unknown_reach(name: &str) -> String {
    format!("reach `{name}` is neither `strict` nor `boundary`")
}

/// The `# reach = NAME` comment of a CSV file, if any (declared at most once).
fn csv_reach(text: &str) -> Result<Option<ReachPolicy>, FileError> {
    let mut found: Option<(usize, ReachPolicy)> = None;
    for (n, line) in text.lines().enumerate() {
        let Some(comment) = line.trim().strip_prefix('#') else {
            continue;
        };
        let Some((key, value)) = comment.split_once('=') else {
            continue;
        };
        if !key.trim().eq_ignore_ascii_case("reach") {
            continue;
        }
        let name = value.trim().trim_matches('"');
        let Some(reach) = ReachPolicy::from_name(name) else {
            return Err(err(
                None,
                format!("line {}: {}", n + 1, unknown_reach(name)),
            ));
        };
        if let Some((first, _)) = found {
            return Err(err(
                None,
                format!(
                    "line {}: reach declared again (first on line {})",
                    n + 1,
                    first + 1
                ),
            ));
        }
        found = Some((n, reach));
    }
    Ok(found.map(|(_, r)| r))
}

/// The top-level `reach` of a JSON file, if any.
fn json_reach(text: &str) -> Result<Option<ReachPolicy>, FileError> {
    #[derive(serde::Deserialize)]
    struct Reach {
        #[serde(default)]
        reach: Option<String>,
    }
    let file: Reach = serde_json::from_str(text).map_err(|e| err(None, format!("JSON: {e}")))?;
    match file.reach.as_deref() {
        None => Ok(None),
        Some(name) => ReachPolicy::from_name(name)
            .map(Some)
            .ok_or_else(|| err(None, format!("JSON: {}", unknown_reach(name)))),
    }
}

/// Column layout found in a CSV header.
struct Columns {
    t: usize,
    /// Joint space: q, qd, qdd (per joint); task space: x..qz, v, a.
    main: Vec<usize>,
    first_derivative: Option<Vec<usize>>,
    second_derivative: Option<Vec<usize>>,
}

/// Task-space column names, in [`Column::Task`] order.
const TASK_NAMES: [&str; 13] = [
    "x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "ax", "ay", "az",
];

/// Every column name the parser accepts, for error messages.
const ACCEPTED: &str = "t, q1..q8, qd1..qd8, qdd1..qdd8 (joint space) or t, x, y, z, qw, qx, qy, qz, vx, vy, vz, ax, ay, az (task space)";

/// A column the parser knows. Names are case-insensitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    T,
    /// `q<k>`, `qd<k>`, `qdd<k>`: joint `k` (1-based, any number; more than [`MAX_DOF`] is
    /// reported as such).
    Q(usize),
    Qd(usize),
    Qdd(usize),
    /// Index into [`TASK_NAMES`].
    Task(usize),
}

impl Column {
    fn parse(name: &str) -> Option<Self> {
        if name.eq_ignore_ascii_case("t") {
            return Some(Column::T);
        }
        if let Some(k) = TASK_NAMES.iter().position(|n| n.eq_ignore_ascii_case(name)) {
            return Some(Column::Task(k));
        }
        let lower = name
            .get(..name.len().min(3))
            .unwrap_or("")
            .to_ascii_lowercase();
        let numbered = |prefix: usize| -> Option<usize> {
            let digits = name.get(prefix..)?;
            if digits.is_empty() || digits.len() > 9 || !digits.bytes().all(|b| b.is_ascii_digit())
            {
                return None;
            }
            digits.parse().ok().filter(|&k| k >= 1)
        };
        if lower.starts_with("qdd") {
            numbered(3).map(Column::Qdd)
        } else if lower.starts_with("qd") {
            numbered(2).map(Column::Qd)
        } else if lower.starts_with('q') {
            numbered(1).map(Column::Q)
        } else {
            None
        }
    }

    /// Slot in the duplicate table: t, q1..q8, qd1..qd8, qdd1..qdd8, then the task names.
    /// Joints beyond [`MAX_DOF`] have no slot (they are refused before it matters).
    fn slot(self) -> Option<usize> {
        match self {
            Column::T => Some(0),
            Column::Q(k) if k <= MAX_DOF => Some(k),
            Column::Qd(k) if k <= MAX_DOF => Some(MAX_DOF + k),
            Column::Qdd(k) if k <= MAX_DOF => Some(2 * MAX_DOF + k),
            Column::Task(k) => Some(3 * MAX_DOF + 1 + k),
            _ => None,
        }
    }
}

const SLOTS: usize = 3 * MAX_DOF + 1 + TASK_NAMES.len();

/// At most this many characters of a user-supplied name or line are echoed in a message.
const ECHO_MAX: usize = 40;

/// `text`, cut to [`ECHO_MAX`] characters (a megabyte-long column name is not echoed whole).
fn excerpt(text: &str) -> String {
    match text.char_indices().nth(ECHO_MAX) {
        Some((cut, _)) => format!("{}...", &text[..cut]),
        None => text.to_string(),
    }
}

/// Reads the header: every column known, none twice. Stops at the first bad column, so a
/// header with a million unknown columns costs as much as one with a single unknown one.
fn header_columns(header_line: &str) -> Result<(Vec<Column>, Vec<&str>), FileError> {
    let mut seen: [Option<usize>; SLOTS] = [None; SLOTS];
    let mut columns = Vec::new();
    let mut names = Vec::new();
    for (i, raw) in header_line.split(',').enumerate() {
        let name = raw.trim();
        let Some(column) = Column::parse(name) else {
            return Err(err(
                None,
                format!(
                    "header: unknown column `{}` (column {}); accepted columns: {ACCEPTED}",
                    excerpt(name),
                    i + 1
                ),
            ));
        };
        let Some(slot) = column.slot() else {
            // q9 or beyond: count the joint columns for the message (a scan, no allocation).
            let joints = header_line
                .split(',')
                .filter(|n| matches!(Column::parse(n.trim()), Some(Column::Q(_))))
                .count();
            return Err(err(
                None,
                format!(
                    "header has {joints} joint columns (column {} is `{}`), at most {MAX_DOF} are supported",
                    i + 1,
                    excerpt(name)
                ),
            ));
        };
        if let Some(first) = seen[slot] {
            return Err(err(
                None,
                format!(
                    "header: column `{}` appears twice (columns {} and {})",
                    excerpt(name),
                    first + 1,
                    i + 1
                ),
            ));
        }
        seen[slot] = Some(i);
        columns.push(column);
        names.push(name);
    }
    Ok((columns, names))
}

/// Positions of the columns of one numbered family (`q1..qn`, given by `index`), which
/// must run from 1 without gaps.
fn numbered(
    columns: &[Column],
    index: fn(Column) -> Option<usize>,
    prefix: &str,
) -> Result<Vec<usize>, FileError> {
    let found: Vec<usize> = (1..=MAX_DOF)
        .map_while(|k| columns.iter().position(|&c| index(c) == Some(k)))
        .collect();
    let n = found.len();
    if let Some(k) = columns.iter().filter_map(|&c| index(c)).find(|&k| k > n) {
        return Err(err(
            None,
            format!(
                "header: column {prefix}{k} without {prefix}{} (columns must be {prefix}1..{prefix}n)",
                n + 1
            ),
        ));
    }
    Ok(found)
}

fn joint_index(c: Column) -> Option<usize> {
    match c {
        Column::Q(k) => Some(k),
        _ => None,
    }
}

fn velocity_index(c: Column) -> Option<usize> {
    match c {
        Column::Qd(k) => Some(k),
        _ => None,
    }
}

fn acceleration_index(c: Column) -> Option<usize> {
    match c {
        Column::Qdd(k) => Some(k),
        _ => None,
    }
}

fn named(
    columns: &[Column],
    group: std::ops::Range<usize>,
) -> Result<Option<Vec<usize>>, FileError> {
    let found: Vec<Option<usize>> = group
        .clone()
        .map(|k| columns.iter().position(|&c| c == Column::Task(k)))
        .collect();
    if found.iter().all(Option::is_none) {
        return Ok(None);
    }
    match found.iter().position(Option::is_none) {
        Some(k) => Err(err(
            None,
            format!(
                "header: column {} missing (give all of {} or none)",
                TASK_NAMES[group.start + k],
                TASK_NAMES[group].join(",")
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
    let (columns, header) = header_columns(header_line)?;
    let Some(t) = columns.iter().position(|&c| c == Column::T) else {
        return Err(err(
            None,
            format!(
                "header `{}` has no `t` column (expected `t,q1,...,qn` or `t,x,y,z,qw,qx,qy,qz`)",
                excerpt(header_line.trim())
            ),
        ));
    };
    let q = numbered(&columns, joint_index, "q")?;
    let planar = planar_columns(&columns, t)?;
    let task_cols = if planar.is_some() {
        None
    } else {
        named(&columns, 0..7)?
    };
    let (space, cols) = match (q.is_empty(), task_cols) {
        _ if planar.is_some() => {
            if !q.is_empty()
                || columns
                    .iter()
                    .any(|c| matches!(c, Column::Qd(_) | Column::Qdd(_)))
            {
                return Err(err(
                    None,
                    "header mixes joint (q1..) and planar task (x,y) columns".into(),
                ));
            }
            (Space::Planar, planar.expect("checked"))
        }
        (false, None) => {
            let n = q.len();
            let qd = numbered(&columns, velocity_index, "qd")?;
            let qdd = numbered(&columns, acceleration_index, "qdd")?;
            for (name, c) in [("qd", &qd), ("qdd", &qdd)] {
                if !c.is_empty() && c.len() != n {
                    return Err(err(
                        None,
                        format!("header has {} {name} columns for {n} joints", c.len()),
                    ));
                }
            }
            if columns.iter().any(|c| matches!(c, Column::Task(_))) {
                return Err(err(
                    None,
                    "header mixes joint (q1..) and task (x,y,z,...) columns".into(),
                ));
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
            if columns
                .iter()
                .any(|c| matches!(c, Column::Qd(_) | Column::Qdd(_)))
            {
                return Err(err(
                    None,
                    "header mixes joint (q1..) and task (x,y,z,...) columns".into(),
                ));
            }
            let cols = Columns {
                t,
                main: pose,
                first_derivative: named(&columns, 7..10)?,
                second_derivative: named(&columns, 10..13)?,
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
                    excerpt(header_line.trim())
                ),
            ))
        }
    };
    let mut joint = Vec::new();
    let mut task = Vec::new();
    let mut plane = Vec::new();
    for (point, (line_no, line)) in lines.enumerate() {
        // At most one field more than the header is collected: a row with a million fields
        // is refused without a million-entry vector (and counted only then).
        let mut fields: Vec<&str> = Vec::with_capacity(header.len());
        let mut split = line.split(',');
        for field in split.by_ref().take(header.len() + 1) {
            fields.push(field.trim());
        }
        if fields.len() != header.len() {
            let count = fields.len() + split.count();
            return Err(err(
                Some(point),
                format!(
                    "line {} (point {point}): {count} fields, the header has {}",
                    line_no + 1,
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
                        excerpt(fields[col])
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
            Space::Planar => {
                let mut p = PlanarWaypoint::new(t, [main[0], main[1]]);
                p.velocity = d1.map(|v| [v[0], v[1]]);
                p.acceleration = d2.map(|v| [v[0], v[1]]);
                plane.push(p);
            }
        }
    }
    Ok(match space {
        Space::Joint => Waypoints::Joint(joint),
        Space::Task => Waypoints::Task(task),
        Space::Planar => Waypoints::Planar(plane),
    })
}

/// The planar task-space layout `t,x,y` (optionally `vx,vy` and/or `ax,ay`): x and y with none
/// of z, the quaternion, vz or az. `None` when the header is not planar.
fn planar_columns(columns: &[Column], t: usize) -> Result<Option<Columns>, FileError> {
    let has = |name: &str| {
        TASK_NAMES
            .iter()
            .position(|n| *n == name)
            .is_some_and(|k| columns.contains(&Column::Task(k)))
    };
    let spatial = ["z", "qw", "qx", "qy", "qz"].iter().any(|n| has(n));
    if !(has("x") && has("y")) || spatial {
        return Ok(None);
    }
    for name in ["vz", "az"] {
        if has(name) {
            return Err(err(
                None,
                format!(
                    "header: column {name} in a planar trajectory (t,x,y has no z; give vx,vy and ax,ay only, or the full pose t,x,y,z,qw,qx,qy,qz)"
                ),
            ));
        }
    }
    let position = |name: &str| {
        TASK_NAMES
            .iter()
            .position(|n| *n == name)
            .and_then(|k| columns.iter().position(|&c| c == Column::Task(k)))
    };
    let pair = |a: &str, b: &str| -> Result<Option<Vec<usize>>, FileError> {
        match (position(a), position(b)) {
            (Some(i), Some(j)) => Ok(Some(vec![i, j])),
            (None, None) => Ok(None),
            (found, _) => Err(err(
                None,
                format!(
                    "header: column {} missing (give both of {a},{b} or neither)",
                    if found.is_some() { b } else { a }
                ),
            )),
        }
    };
    Ok(Some(Columns {
        t,
        main: pair("x", "y")?.expect("x and y are present"),
        first_derivative: pair("vx", "vy")?,
        second_derivative: pair("ax", "ay")?,
    }))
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
    /// Read by [`json_reach`].
    #[serde(default, rename = "reach")]
    _reach: Option<String>,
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

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonPlanarPoint {
    t: f64,
    position: [f64; 2],
    velocity: Option<[f64; 2]>,
    acceleration: Option<[f64; 2]>,
}

fn parse_json(text: &str) -> Result<Waypoints, FileError> {
    let file: JsonFile = serde_json::from_str(text).map_err(|e| err(None, format!("JSON: {e}")))?;
    let space = match file.space.as_deref() {
        None | Some("joint") => Space::Joint,
        Some("task") => Space::Task,
        Some("planar") => Space::Planar,
        Some(other) => {
            return Err(err(
                None,
                format!("JSON: space `{other}` is neither `joint`, `task` nor `planar`"),
            ))
        }
    };
    let bad =
        |point: usize, e: serde_json::Error| err(Some(point), format!("JSON point {point}: {e}"));
    match space {
        Space::Joint => {
            let mut out = Vec::with_capacity(file.points.len());
            let mut joints = 0;
            for (i, v) in file.points.into_iter().enumerate() {
                let p: JsonJointPoint = serde_json::from_value(v).map_err(|e| bad(i, e))?;
                // The real count: the wire carries at most MAX_DOF values per point and one
                // joint count for all points, so a longer or inconsistent point would reach
                // the daemon truncated or padded.
                let n = p.q.len();
                if n > MAX_DOF {
                    return Err(err(
                        Some(i),
                        format!(
                            "JSON point {i}: {n} joint values, at most {MAX_DOF} are supported"
                        ),
                    ));
                }
                if i == 0 {
                    joints = n;
                } else if n != joints {
                    return Err(err(
                        Some(i),
                        format!("JSON point {i}: {n} joint values, point 0 has {joints}"),
                    ));
                }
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
        Space::Planar => {
            let mut out = Vec::with_capacity(file.points.len());
            for (i, v) in file.points.into_iter().enumerate() {
                let p: JsonPlanarPoint = serde_json::from_value(v).map_err(|e| bad(i, e))?;
                out.push(PlanarWaypoint {
                    t: p.t,
                    position: p.position,
                    velocity: p.velocity,
                    acceleration: p.acceleration,
                });
            }
            Ok(Waypoints::Planar(out))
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
    fn regression_duplicate_csv_columns_are_refused_with_both_positions() {
        let e = parse_trajectory(b"t,q1,q2,q1\n0,0,0,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "header: column `q1` appears twice (columns 2 and 4)"
        );
        // Names are case-insensitive, so `T` and `t` are the same column.
        let e = parse_trajectory(b"t,q1,T\n0,0,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "header: column `T` appears twice (columns 1 and 3)"
        );
    }

    #[test]
    fn regression_a_million_unknown_csv_columns_are_refused_at_the_first() {
        let mut text = String::from("t,q1,q2");
        for k in 0..1_000_000 {
            text.push_str(&format!(",extra{k}"));
        }
        text.push_str("\n0,0,0\n");
        let e = parse_trajectory(text.as_bytes(), None).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("header: unknown column `extra0` (column 4); accepted columns: {ACCEPTED}")
        );
        // A column name of a megabyte is not echoed whole.
        let long = format!("t,q1,{}\n0,0,0\n", "z".repeat(1_000_000));
        let e = parse_trajectory(long.as_bytes(), None).unwrap_err();
        assert!(e.to_string().len() < 400, "{}", e.to_string().len());
        assert!(e.to_string().starts_with(
            "header: unknown column `zzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzz...` (column 3)"
        ));
    }

    #[test]
    fn column_families_need_no_gaps_and_fit_the_wire() {
        let e = parse_trajectory(b"t,q1,q3\n0,0,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "header: column q3 without q2 (columns must be q1..qn)"
        );
        let header: Vec<String> = (1..=12).map(|k| format!("q{k}")).collect();
        let text = format!("t,{}\n", header.join(","));
        let e = parse_trajectory(text.as_bytes(), None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "header has 12 joint columns (column 10 is `q9`), at most 8 are supported"
        );
        let e = parse_trajectory(b"t,q1,vx,vy,vz\n0,0,0,0,0\n", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "header mixes joint (q1..) and task (x,y,z,...) columns"
        );
        // Order stays free and derivatives are still found.
        let Waypoints::Joint(p) = parse_trajectory(b"qd1,q1,t\n0,0.5,0\n", None).unwrap() else {
            panic!()
        };
        assert_eq!((p[0].q[0], p[0].qd), (0.5, Some([0.0; MAX_DOF])));
    }

    #[test]
    fn a_row_with_a_million_fields_reports_its_count() {
        let text = format!("t,q1\n0{}\n", ",0".repeat(1_000_000));
        let e = parse_trajectory(text.as_bytes(), None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 2 (point 0): 1000001 fields, the header has 2"
        );
    }

    #[test]
    fn regression_a_12_value_json_point_reports_12_joint_values() {
        let q = ["0.1"; 12].join(",");
        let text = format!(r#"{{"points": [{{"t": 0, "q": [{q}]}}]}}"#);
        let e = parse_trajectory(text.as_bytes(), None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "JSON point 0: 12 joint values, at most 8 are supported"
        );
        let e = parse_trajectory(
            br#"{"points": [{"t": 0, "q": [1, 2, 3]}, {"t": 1, "q": [1, 2]}]}"#,
            None,
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "JSON point 1: 2 joint values, point 0 has 3");
        assert_eq!(e.point, Some(1));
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

    #[test]
    fn planar_csv_and_json_give_planar_points() {
        let text = "t,x,y,vx,vy,ax,ay\n0,1,1,0,0,0,0\n0.5,1.2,1.1,0.1,0,0,0\n";
        let Waypoints::Planar(p) = parse_trajectory(text.as_bytes(), None).unwrap() else {
            panic!("not planar")
        };
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].position, [1.2, 1.1]);
        assert_eq!(p[1].velocity, Some([0.1, 0.0]));
        assert_eq!(p[1].acceleration, Some([0.0, 0.0]));
        let Waypoints::Planar(p) =
            parse_trajectory(b"y,t,x\n1,0,2\n", Some(Space::Planar)).unwrap()
        else {
            panic!("not planar")
        };
        assert_eq!(
            (p[0].t, p[0].position, p[0].velocity),
            (0.0, [2.0, 1.0], None)
        );
        let json = r#"{"space": "planar", "points": [{"t": 0, "position": [1, 1]}, {"t": 1, "position": [1.5, 0.5], "velocity": [0, 0]}]}"#;
        let Waypoints::Planar(p) = parse_trajectory(json.as_bytes(), None).unwrap() else {
            panic!("not planar")
        };
        assert_eq!(p[1].position, [1.5, 0.5]);
        // Point 0 has no velocity, point 1 has: the validator refuses the mix, as for task.
        assert_eq!(p[1].velocity, Some([0.0, 0.0]));
    }

    #[test]
    fn planar_headers_are_refused_with_what_is_wrong() {
        let e = |text: &str| {
            parse_trajectory(text.as_bytes(), None)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            e("t,x,y,vx\n0,0,0,0\n"),
            "header: column vy missing (give both of vx,vy or neither)"
        );
        assert_eq!(
            e("t,x,y,vx,vy,vz\n0,0,0,0,0,0\n"),
            "header: column vz in a planar trajectory (t,x,y has no z; give vx,vy and ax,ay only, or the full pose t,x,y,z,qw,qx,qy,qz)"
        );
        assert_eq!(
            e("t,x,y,q1\n0,0,0,0\n"),
            "header mixes joint (q1..) and planar task (x,y) columns"
        );
        // A 3-D header missing coordinates is still the task-space error.
        assert_eq!(
            e("t,x,y,z\n0,0,0,0\n"),
            "header: column qw missing (give all of x,y,z,qw,qx,qy,qz or none)"
        );
        assert_eq!(
            e("t,x,y\n0,1,1\n0.5,1,abc\n"),
            "line 3 (point 1), column y: `abc` is not a number"
        );
        let wrong = parse_trajectory(b"t,x,y\n0,1,1\n", Some(Space::Task)).unwrap_err();
        assert_eq!(
            wrong.to_string(),
            "file holds a planar-space trajectory but --space task was given"
        );
        assert_eq!(
            e(r#"{"space": "plane", "points": []}"#),
            "JSON: space `plane` is neither `joint`, `task` nor `planar`"
        );
    }
}
