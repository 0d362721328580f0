//! armctl's scripting surface (issue 18 §3, part): `--version` names the version, the git
//! revision and the protocol; completions and man pages are generated from the command line.

mod support;
use support::armctl;

#[test]
fn long_version_names_the_git_revision_and_the_protocol() {
    let (code, out, _) = armctl(&["--version"]);
    assert_eq!(code, 0);
    let expected_tail = format!(", protocol {})", armd_core::wire::PROTOCOL_VERSION);
    let line = out.trim_end();
    assert!(
        line.starts_with(&format!("armctl {} (git ", env!("CARGO_PKG_VERSION"))),
        "{line}"
    );
    assert!(line.ends_with(&expected_tail), "{line}");
    let (code, out, _) = armctl(&["-V"]);
    assert_eq!(code, 0);
    assert_eq!(
        out.trim_end(),
        format!("armctl {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn completions_cover_every_subcommand() {
    for shell in ["bash", "zsh", "fish"] {
        let (code, out, err) = armctl(&["completions", shell]);
        assert_eq!(code, 0, "{shell}: {err}");
        for verb in ["send", "status", "replay", "scenario", "urdf", "switch"] {
            assert!(out.contains(verb), "{shell} completions lack {verb}");
        }
    }
    let (code, _, err) = armctl(&["completions", "tcsh"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn man_pages_are_generated_from_the_command_line() {
    let (code, out, _) = armctl(&["man"]);
    assert_eq!(code, 0);
    assert!(out.contains(".TH armctl 1"), "{out}");
    // The exit codes are in the man page as in --help (docs/cli.md).
    assert!(
        out.contains("Exit codes:") && out.contains("replay \\-\\-verify found a mismatch"),
        "{out}"
    );
    let dir = std::env::temp_dir().join(format!("armd-man-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (code, _, err) = armctl(&["man", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for page in [
        "armctl.1",
        "armctl-send.1",
        "armctl-replay.1",
        "armctl-urdf.1",
    ] {
        assert!(dir.join(page).is_file(), "{page}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
