//! armctl as a scripting surface (issue 18 §3): every verb that prints something prints, under
//! `--json` (global, before or after the verb), only JSON objects, one per line, on stdout;
//! an error is `{"error": CODE, "message": ...}` on stdout with the exit code of its class
//! (armctl::exit_code); 2 is only for a command line that does not parse.

mod support;
use support::armctl;

use armctl::exit_code;

/// The recording every offline test reads (tests/fixtures, never re-made).
fn fixture() -> String {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/replay-fast.mcap"
    )
    .to_string()
}

/// Every stdout line parsed as a JSON object (panics naming the line otherwise).
fn json_lines(what: &str, stdout: &str) -> Vec<serde_json::Map<String, serde_json::Value>> {
    assert!(!stdout.trim().is_empty(), "{what}: nothing on stdout");
    stdout
        .lines()
        .map(|l| match serde_json::from_str(l) {
            Ok(serde_json::Value::Object(m)) => m,
            _ => panic!("{what}: not a JSON object on one line: {l:?}"),
        })
        .collect()
}

#[test]
fn every_offline_verb_prints_json_lines_with_the_flag_before_or_after_the_verb() {
    let fixture = fixture();
    let q = "--q=0.1,0.2,0.3,0.4,0.5,0.6";
    let verbs: Vec<Vec<&str>> = vec![
        vec!["model", "puma560", q],
        vec!["model", "elbow2", "--bounds", "--samples", "20"],
        vec!["urdf", "elbow2"],
        vec!["scenario", "list"],
        vec!["scenario", "show", "tan2004-boundary"],
        vec![
            "scenario",
            "run",
            "soltanpour2009-circle",
            "--duration",
            "0.2",
        ],
        vec!["bench", "dynamics", "--robot", "elbow2", "--batches", "1"],
        vec!["replay", &fixture],
        vec!["replay", &fixture, "--verify"],
    ];
    for verb in &verbs {
        let mut before = vec!["--json"];
        before.extend(verb);
        let mut after = verb.clone();
        after.push("--json");
        for args in [before, after] {
            let (code, out, err) = armctl(&args);
            assert_eq!(code, 0, "{args:?}: {err}");
            let lines = json_lines(&format!("{args:?}"), &out);
            assert!(
                lines.iter().all(|l| !l.contains_key("error")),
                "{args:?}: {out}"
            );
        }
    }
}

#[test]
fn an_error_under_json_is_an_object_on_stdout_with_the_exit_code_of_its_class() {
    let cases: [(&[&str], u8, &str, &str); 4] = [
        (
            &["--json", "model", "puma600", "--q", "0"],
            exit_code::BAD_INPUT,
            "bad_input",
            "unknown robot 'puma600' (known robots: puma560, elbow2, ddarm, hyriso)",
        ),
        (
            &["urdf", "puma600", "--json"],
            exit_code::BAD_INPUT,
            "bad_input",
            "unknown robot 'puma600' (known robots: puma560, elbow2, ddarm, hyriso)",
        ),
        (
            &["--json", "--instance", "no-such-armd", "status"],
            exit_code::NOT_ANSWERING,
            "no_daemon",
            "no armd instance \"no-such-armd\" is running (service armd/no-such-armd/status does not exist)",
        ),
        (
            &["--instance", "no-such-armd", "record", "stop", "--json"],
            exit_code::NOT_ANSWERING,
            "no_daemon",
            "no armd instance \"no-such-armd\" is running (service armd/no-such-armd/control does not exist)",
        ),
    ];
    for (args, exit, code, message) in cases {
        let (got, out, err) = armctl(args);
        assert_eq!(got, i32::from(exit), "{args:?}: {out} {err}");
        let lines = json_lines(&format!("{args:?}"), &out);
        assert_eq!(lines.len(), 1, "{args:?}: {out}");
        assert_eq!(lines[0]["error"], code, "{args:?}");
        assert_eq!(lines[0]["message"], message, "{args:?}");
        assert!(err.is_empty(), "{args:?}: stderr {err}");
        // Without --json: the same exit code, the message on one stderr line, stdout empty.
        let plain: Vec<&str> = args.iter().copied().filter(|a| *a != "--json").collect();
        let (got, out, err) = armctl(&plain);
        assert_eq!(got, i32::from(exit), "{plain:?}");
        assert!(out.is_empty(), "{plain:?}: {out}");
        assert_eq!(err.lines().count(), 1, "{plain:?}: {err}");
        assert!(err.trim_end().ends_with(message), "{plain:?}: {err}");
    }
}

#[test]
fn exit_code_2_is_only_for_a_command_line_that_does_not_parse() {
    for args in [
        &["send"][..],
        &["frobnicate"],
        &["status", "--timeout", "nan"],
        &["record", "start", "--dri", "x"],
    ] {
        let (code, out, err) = armctl(args);
        assert_eq!(code, i32::from(exit_code::USAGE), "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}");
        let mut json = args.to_vec();
        json.push("--json");
        let (code, out, _) = armctl(&json);
        assert_eq!(code, i32::from(exit_code::USAGE), "{json:?}");
        let lines = json_lines(&format!("{json:?}"), &out);
        assert_eq!(lines[0]["error"], "usage", "{json:?}");
    }
    // --help lists every code.
    let (code, out, _) = armctl(&["--help"]);
    assert_eq!(code, 0);
    for (exit, meaning) in exit_code::ALL {
        assert!(out.contains(&format!("  {exit}  {meaning}")), "{out}");
    }
}

#[test]
fn the_exit_code_table_of_docs_cli_md_is_the_code() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/cli.md"))
        .expect("docs/cli.md");
    let rows: Vec<&str> = doc
        .lines()
        .skip_while(|l| *l != "| code | meaning |")
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    let expected: Vec<String> = exit_code::ALL
        .iter()
        .map(|(code, meaning)| format!("| {code} | {meaning} |"))
        .collect();
    assert_eq!(rows, expected);
}
