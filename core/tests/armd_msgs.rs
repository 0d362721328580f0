//! The `armd_msgs` ROS 2 interface package (`ros2/armd_msgs/`) holds the custom message
//! definitions the recorder writes into every file's ros2msg schemas. This test fails when a
//! `.msg` file and the schema text of `armd_core::record::schema` diverge, when the package
//! lists a message it does not have (or lacks one), and when a field or constant name is not
//! valid for the ROS 2 code generators (rosidl: lower_snake_case fields, UPPER_CASE constants,
//! no keyword of the generated languages).
//!
//! `ARMD_WRITE_MSGS=1 cargo test -p armd-core --test armd_msgs` regenerates the `.msg` files
//! from the schema text (then review the diff).

use armd_core::record::schema::{
    MessageType, CONTROLLER_STATE_TYPE, CYCLE_TIMING_TYPE, EVENT_TYPE, JOINT_REFERENCE_TYPE,
    STATUS_TYPE,
};
use std::path::PathBuf;

const ARMD_MSGS: [MessageType; 5] = [
    JOINT_REFERENCE_TYPE,
    CONTROLLER_STATE_TYPE,
    CYCLE_TIMING_TYPE,
    EVENT_TYPE,
    STATUS_TYPE,
];

fn package_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../ros2/armd_msgs")
}

/// Keywords of C, C++ and Python (the languages rosidl generates) that fit the field-name
/// pattern; rosidl refuses or mangles them.
const RESERVED: &[&str] = &[
    "and",
    "as",
    "assert",
    "async",
    "await",
    "break",
    "class",
    "continue",
    "def",
    "del",
    "elif",
    "else",
    "except",
    "finally",
    "for",
    "from",
    "global",
    "if",
    "import",
    "in",
    "is",
    "lambda",
    "nonlocal",
    "not",
    "or",
    "pass",
    "raise",
    "return",
    "try",
    "while",
    "with",
    "yield",
    "none",
    "true",
    "false",
    "alignas",
    "alignof",
    "asm",
    "auto",
    "bool",
    "case",
    "catch",
    "char",
    "const",
    "constexpr",
    "default",
    "delete",
    "do",
    "double",
    "enum",
    "explicit",
    "export",
    "extern",
    "float",
    "friend",
    "goto",
    "inline",
    "int",
    "long",
    "mutable",
    "namespace",
    "new",
    "noexcept",
    "nullptr",
    "operator",
    "private",
    "protected",
    "public",
    "register",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "template",
    "this",
    "throw",
    "typedef",
    "typeid",
    "typename",
    "union",
    "unsigned",
    "using",
    "virtual",
    "void",
    "volatile",
];

fn valid_field(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !name.contains("__")
        && !name.ends_with('_')
        && !RESERVED.contains(&name)
}

fn valid_constant(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_uppercase())
        && chars.all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        && !name.contains("__")
        && !name.ends_with('_')
}

/// The names declared by a definition: (name, is a constant, line).
fn declared_names(def: &str) -> Vec<(String, bool, String)> {
    def.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let decl = l.split_whitespace().nth(1).expect("type and name");
            match decl.split_once('=') {
                Some((name, _)) => (name.to_owned(), true, l.to_owned()),
                None => (decl.to_owned(), false, l.to_owned()),
            }
        })
        .collect()
}

#[test]
fn msg_files_are_the_schema_text_the_recorder_writes() {
    let dir = package_dir().join("msg");
    if std::env::var_os("ARMD_WRITE_MSGS").is_some() {
        for ty in ARMD_MSGS {
            let path = dir.join(format!("{}.msg", ty.short_name()));
            std::fs::write(&path, ty.definition()).unwrap();
        }
    }
    for ty in ARMD_MSGS {
        assert!(ty.name.starts_with("armd_msgs/msg/"), "{}", ty.name);
        let path = dir.join(format!("{}.msg", ty.short_name()));
        let file =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            file,
            ty.definition(),
            "{} differs from the schema text of {} (regenerate with ARMD_WRITE_MSGS=1)",
            path.display(),
            ty.name
        );
    }
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut expected: Vec<String> = ARMD_MSGS
        .iter()
        .map(|t| format!("{}.msg", t.short_name()))
        .collect();
    expected.sort();
    assert_eq!(on_disk, expected, "msg/ holds exactly the recorded types");
}

#[test]
fn the_package_builds_every_msg_file_and_depends_on_what_they_use() {
    let cmake = std::fs::read_to_string(package_dir().join("CMakeLists.txt")).unwrap();
    let package = std::fs::read_to_string(package_dir().join("package.xml")).unwrap();
    assert!(package.contains("<name>armd_msgs</name>"));
    assert!(package.contains("<member_of_group>rosidl_interface_packages</member_of_group>"));
    for ty in ARMD_MSGS {
        let entry = format!("\"msg/{}.msg\"", ty.short_name());
        assert!(cmake.contains(&entry), "CMakeLists.txt lacks {entry}");
        for line in ty.definition().lines() {
            let Some(t) = line.split_whitespace().next() else {
                continue;
            };
            if let Some((pkg, _)) = t.split_once('/') {
                let dep = format!("<depend>{pkg}</depend>");
                assert!(package.contains(&dep), "package.xml lacks {dep} ({line})");
                assert!(cmake.contains(pkg), "CMakeLists.txt lacks {pkg}");
            }
        }
    }
}

#[test]
fn every_name_is_valid_for_the_ros2_generators() {
    for ty in ARMD_MSGS {
        for (name, constant, line) in declared_names(ty.definition()) {
            let ok = if constant {
                valid_constant(&name)
            } else {
                valid_field(&name)
            };
            assert!(ok, "{}: `{line}`: {name:?} is not a valid name", ty.name);
        }
    }
    // The check itself refuses what rosidl refuses.
    assert!(!valid_field("lambda") && !valid_field("jointError") && !valid_field("a__b"));
    assert!(!valid_constant("Mode_hold") && valid_constant("MODE_HOLD"));
}
