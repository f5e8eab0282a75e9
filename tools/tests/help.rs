//! Each subcommand's `--help` lists exactly the shared flags it uses, and every `lfdctl` line
//! of README.md still parses (run with `--help` appended, clap checks every flag and value
//! before it).

use std::collections::BTreeSet;
use std::process::{Command, Output};

fn lfdctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lfdctl"))
        .args(args)
        .output()
        .expect("lfdctl runs")
}

/// The flags shared between subcommands (`--config` … `--password-file`).
const SHARED: [&str; 6] = [
    "--config",
    "--robot",
    "--prefix",
    "--remote",
    "--user",
    "--password-file",
];

/// The shared flags that `lfdctl ARGS --help` lists.
fn shared_flags_in_help(args: &[&str]) -> BTreeSet<&'static str> {
    let mut with_help = args.to_vec();
    with_help.push("--help");
    let out = lfdctl(&with_help);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{args:?} --help: {:?}\n{text}",
        out.status
    );
    SHARED
        .into_iter()
        .filter(|flag| {
            text.lines().any(|l| {
                let l = l.trim_start();
                l.starts_with(&format!("{flag} ")) || l.split(", ").any(|p| p.starts_with(flag))
            })
        })
        .collect()
}

#[test]
fn each_subcommand_lists_only_the_shared_flags_it_uses() {
    let config = ["--config", "--robot"].as_slice();
    let target = [
        "--robot",
        "--prefix",
        "--remote",
        "--user",
        "--password-file",
    ]
    .as_slice();
    let cases: [(&[&str], &[&str]); 24] = [
        (&["demo"], config),
        (&["learn"], config),
        (&["rollout"], config),
        (&["soak"], config),
        (&["model"], config),
        (&["model", "info"], config),
        (&["model", "dynamics"], config),
        (&["sim"], config),
        (&["sim", "track"], config),
        (&["demos"], &[]),
        (&["demos", "synth"], &[]),
        (&["replay"], &[]),
        (&["record"], &["--config", "--robot", "--prefix"]),
        (&["view"], &["--config", "--robot", "--prefix"]),
        (&["goal"], target),
        (&["obstacle"], target),
        (&["obstacle", "add"], target),
        (&["obstacle", "remove"], target),
        (&["status"], target),
        (&["reset"], target),
        (&["stop"], target),
        (&["stats"], &SHARED),
        (&["fleet"], &["--remote", "--user", "--password-file"]),
        // Before a subcommand every shared flag is accepted, as it always was.
        (&[], &SHARED),
    ];
    for (args, expected) in cases {
        let expected: BTreeSet<&str> = expected.iter().copied().collect();
        assert_eq!(
            shared_flags_in_help(args),
            expected,
            "lfdctl {args:?} --help"
        );
    }
}

#[test]
fn learn_and_rollout_help_show_no_network_flag() {
    for sub in ["learn", "rollout"] {
        let out = lfdctl(&[sub, "--help"]);
        let text = String::from_utf8_lossy(&out.stdout);
        for flag in ["--remote", "--user", "--password-file", "--prefix"] {
            assert!(
                !text.contains(flag),
                "lfdctl {sub} --help shows {flag}:\n{text}"
            );
        }
    }
}

/// The `lfdctl …` command lines in README.md's code blocks, comments cut, optional parts'
/// brackets dropped; patterns (`a|b`, `…`) and the data-flow diagram's arrows are left out.
fn readme_lines() -> Vec<Vec<String>> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
        .expect("README.md");
    let mut in_code = false;
    let mut lines = Vec::new();
    for line in readme.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        let command = line.split(" #").next().unwrap_or("").trim();
        if !in_code || !command.starts_with("lfdctl ") {
            continue;
        }
        if command.contains(['|', '…', '─']) {
            continue;
        }
        let words = command
            .replace(['[', ']'], "")
            .split_whitespace()
            .skip(1)
            .map(str::to_owned)
            .collect();
        lines.push(words);
    }
    lines
}

#[test]
fn readme_command_lines_parse() {
    let lines = readme_lines();
    assert!(
        lines.len() >= 20,
        "{} lfdctl lines found in README.md",
        lines.len()
    );
    for words in lines {
        let mut args: Vec<&str> = words.iter().map(String::as_str).collect();
        args.push("--help");
        let out = lfdctl(&args);
        assert!(
            out.status.success(),
            "README's `lfdctl {}` no longer parses: {}",
            words.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
