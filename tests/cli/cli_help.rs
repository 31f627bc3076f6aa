//! The command line documents what it accepts: every effect name in `--effects`' help, and
//! the same choices for `--hdr` everywhere.

use std::process::Command;

use sylva_lighting::model::Effects;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sylva")).args(args).output().expect("running sylva");
    assert!(out.status.success(), "{args:?} --help failed");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn effects_help_names_every_effect() {
    let text = help(&["render", "--help"]);
    for name in Effects::NAMES {
        assert!(text.contains(name), "`render --help` does not name the effect `{name}`:\n{text}");
    }
}

#[test]
fn hdr_takes_on_or_off() {
    for cmd in ["render", "fly"] {
        let text = help(&[cmd, "--help"]);
        assert!(
            text.contains("--hdr <HDR>") && text.contains("- on:") && text.contains("- off:"),
            "`{cmd} --help`:\n{text}"
        );
    }
}
