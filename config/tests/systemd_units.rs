//! The shipped systemd units (`config/systemd/*.service`) are valid and hardened.
//!
//! Each unit must pass `systemd-analyze verify` and
//! `systemd-analyze security --offline=yes --threshold=20` (overall exposure ≤ 2.0; the tool
//! exits non-zero above the threshold, so the test checks the exit status rather than parsing
//! the score, and prints the tool's table on failure).
//!
//! `verify` refuses a unit whose `ExecStart=` binary does not exist, and the binaries are only
//! installed to `/usr/local/bin` on a target machine. So each unit is verified as a temporary
//! copy whose `/usr/local/bin/` prefix is rewritten to a scratch directory holding symlinks to
//! `/bin/true` under the same names; nothing else in the unit changes, and the copies are
//! verified together so `After=`/`Requires=` between them resolve. `--man=no` keeps it from
//! looking up man pages. `security --offline=yes` needs no binary and runs on the shipped file.
//!
//! Where `systemd-analyze` is not installed the tests fail naming the package that brings it
//! (`systemd`, which scripts/test.sh installs), rather than pass without checking anything.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const UNITS: [&str; 4] = [
    "lfdd.service",
    "lfd-plant.service",
    "lfd-client.service",
    "lfd-gateway.service",
];

fn units_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("systemd")
}

/// Runs `systemd-analyze args`; panics naming the install command if it is not installed.
fn analyze(args: &[&str]) -> Output {
    match Command::new("systemd-analyze").args(args).output() {
        Ok(out) => out,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => panic!(
            "systemd-analyze is not installed: `bash scripts/test.sh` installs it (as root on \
             Debian); or: apt-get install systemd"
        ),
        Err(e) => panic!("running systemd-analyze: {e}"),
    }
}

fn show(out: &Output) -> String {
    format!(
        "exit status {}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn shipped_units_pass_the_security_threshold() {
    let mut failures = Vec::new();
    for unit in UNITS {
        let path = units_dir().join(unit);
        let path = path.to_str().expect("UTF-8 path");
        let out = analyze(&["security", "--offline=yes", "--threshold=20", path]);
        let overall = String::from_utf8_lossy(&out.stdout)
            .lines()
            .find(|l| l.contains("Overall exposure level"))
            .map(str::trim)
            .unwrap_or("(no overall line)")
            .to_owned();
        println!("{unit}: {overall}");
        if !out.status.success() {
            failures.push(format!(
                "{unit}: exposure above 2.0 (or the analysis failed)\n{}",
                show(&out)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn shipped_units_verify() {
    let scratch = std::env::temp_dir().join(format!("lfd-systemd-verify-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let bin = scratch.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let mut copies = Vec::new();
    for unit in UNITS {
        let text = std::fs::read_to_string(units_dir().join(unit)).unwrap();
        let exec = text
            .lines()
            .find_map(|l| l.strip_prefix("ExecStart="))
            .unwrap_or_else(|| panic!("{unit} has no ExecStart="));
        let program = exec.split_whitespace().next().unwrap();
        let name = program
            .strip_prefix("/usr/local/bin/")
            .unwrap_or_else(|| panic!("{unit}: ExecStart= is not under /usr/local/bin: {program}"));
        let link = bin.join(name);
        if !link.exists() {
            std::os::unix::fs::symlink("/bin/true", &link).unwrap();
        }
        let rewritten = text.replace("/usr/local/bin/", &format!("{}/", bin.display()));
        let copy = scratch.join(unit);
        std::fs::write(&copy, rewritten).unwrap();
        copies.push(copy.to_str().unwrap().to_owned());
    }
    let mut args = vec!["verify", "--man=no"];
    args.extend(copies.iter().map(String::as_str));
    let out = analyze(&args);
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(
        out.status.success() && out.stderr.is_empty(),
        "systemd-analyze verify failed\n{}",
        show(&out)
    );
}
