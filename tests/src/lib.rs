//! End-to-end test harness: starts the real lfd binaries (`lfd-plant`, `lfdd`, `lfd-client`,
//! `lfdctl`) as separate processes on a unique iceoryx2 prefix and a private state directory,
//! waits for conditions by polling with deadlines (never by sleeping and hoping), and kills
//! whatever is left when a test ends.
//!
//! The launching, waiting and telemetry parsing are `lfd-stack`'s (the same code `lfdctl demo`
//! and `lfdctl soak` run); this crate adds the tests' policy: one stack at a time per test
//! binary ([`Stack::new`]), polite scheduling unless a test asks for real time
//! ([`POLITE_TOML`]), a private temporary folder per stack, and panics with the logs instead of
//! errors.

use std::path::{Path, PathBuf};
use std::process::{ExitStatus, Output, Stdio};
use std::time::Duration;

pub use lfd_stack::{Row, Telemetry};

/// The directory the workspace's binaries are built into (next to this test's `deps/`).
pub fn bin_dir() -> PathBuf {
    lfd_stack::test_bin_dir().unwrap_or_else(|e| panic!("{e}"))
}

/// Path of one of the workspace's binaries; panics with a clear message if it was not built.
pub fn bin(name: &str) -> PathBuf {
    let p = bin_dir().join(name);
    assert!(p.exists(), "{}", not_built(&p));
    p
}

fn not_built(path: &Path) -> String {
    format!(
        "{} is not built; run `cargo build --workspace --bins` (scripts/test.sh does)",
        path.display()
    )
}

/// Polls `f` every 5 ms until it returns `Some` or `timeout` passes.
pub fn wait_for<T>(timeout: Duration, f: impl FnMut() -> Option<T>) -> Option<T> {
    lfd_stack::wait_for(timeout, lfd_stack::DEFAULT_POLL, f)
}

/// One stack of processes on its own prefix and state directory, in a private temporary
/// folder (config, logs, state) that is removed when the stack is dropped, unless the test is
/// panicking (the folder is then left for a look at the logs).
pub struct Stack {
    stack: lfd_stack::Stack,
    dir: PathBuf,
    _serial: Option<std::sync::MutexGuard<'static, ()>>,
}

/// Stacks in one test binary run one at a time: each spins real-time-style loops and the
/// machines have two cores.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Config that keeps test stacks polite on a shared two-core machine: no SCHED_FIFO, no
/// pinning, no memory locking, sleeping waits.
pub const POLITE_TOML: &str = "\
[daemon.realtime]
cpu = -1
priority = 0
lock_memory = false

[plant_process.realtime]
cpu = -1
priority = 0
lock_memory = false
";

impl Stack {
    /// A new stack; `extra_toml` is appended to a config that points the state directory into
    /// a private temporary folder and turns off RT scheduling requests (tests run unprivileged
    /// too).
    pub fn new(tag: &str, extra_toml: &str) -> Stack {
        let serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
        Self::create(tag, extra_toml, true, Some(serial))
    }

    /// A stack with the real-time settings of the embedded defaults (SCHED_FIFO, pinning,
    /// memory locking) instead of the polite ones: for the load test, where only real-time
    /// scheduling keeps a 1 kHz loop alive, and the reliability tests, whose assertions a
    /// host stall would turn into a spurious plant-lost.
    pub fn new_realtime(tag: &str, extra_toml: &str) -> Stack {
        let serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
        Self::create(tag, extra_toml, false, Some(serial))
    }

    /// A second stack inside a test that already holds the serialization (side-by-side tests).
    pub fn new_unserialized(tag: &str, extra_toml: &str) -> Stack {
        Self::create(tag, extra_toml, true, None)
    }

    fn create(
        tag: &str,
        extra_toml: &str,
        polite: bool,
        serial: Option<std::sync::MutexGuard<'static, ()>>,
    ) -> Stack {
        let prefix = lfd_ipc::unique_prefix(tag);
        let dir = std::env::temp_dir().join(format!("lfd-e2e-{prefix}"));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let state_base = dir.join("state");
        let config = dir.join("lfd.toml");
        let toml = format!(
            "{}\n{extra_toml}\n[daemon]\nstate_dir = \"{}\"\n",
            if polite { POLITE_TOML } else { "" },
            state_base.display()
        );
        std::fs::write(&config, merge_daemon_section(&toml)).expect("write config");
        let stack = lfd_stack::Stack::new(lfd_stack::StackOptions {
            prefix,
            bin_dir: bin_dir(),
            log_dir: dir.clone(),
            config: Some(config),
            state_base,
            state_directory_env: None,
        })
        .unwrap_or_else(|e| panic!("{e}"));
        Stack {
            stack,
            dir,
            _serial: serial,
        }
    }

    /// The iceoryx2 prefix.
    pub fn prefix(&self) -> &str {
        self.stack.prefix()
    }

    /// The config file all processes use.
    pub fn config(&self) -> &Path {
        self.stack
            .config()
            .expect("e2e stacks always have a config")
    }

    /// The stack's private temporary folder (config, logs, state; a place for sockets).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The daemon's state directory.
    pub fn state_dir(&self) -> PathBuf {
        self.stack.state_dir()
    }

    /// Starts `name` with `--config` and `--prefix` and extra arguments.
    pub fn spawn(&mut self, name: &str, args: &[&str]) -> u32 {
        self.spawn_env(name, args, &[])
    }

    /// Like [`Stack::spawn`] with environment variables.
    pub fn spawn_env(&mut self, name: &str, args: &[&str], env: &[(&str, &str)]) -> u32 {
        self.stack
            .spawn_env(name, args, env)
            .unwrap_or_else(|e| match e {
                lfd_stack::Error::MissingBinary { path, .. } => panic!("{}", not_built(&path)),
                e => panic!("{e}"),
            })
    }

    /// Where `name`'s standard output and error go (appended across restarts).
    pub fn log_path(&self, name: &str) -> PathBuf {
        self.stack.log_path(name)
    }

    /// Everything `name` printed so far (or why its log could not be read).
    pub fn log(&self, name: &str) -> String {
        self.stack.log(name).unwrap_or_else(|e| format!("<{e}>"))
    }

    /// Runs `lfdctl` with this stack's config and prefix to completion.
    pub fn lfdctl(&self, args: &[&str]) -> Output {
        let mut cmd = self.stack.command("lfdctl").unwrap_or_else(|e| match e {
            lfd_stack::Error::MissingBinary { path, .. } => panic!("{}", not_built(&path)),
            e => panic!("{e}"),
        });
        cmd.args(args)
            .stdin(Stdio::null())
            .output()
            .expect("running lfdctl")
    }

    /// `lfdctl status --json`, parsed, if a daemon answered.
    pub fn status(&self) -> Option<serde_json::Value> {
        let out = self.lfdctl(&["status", "--json"]);
        if !out.status.success() {
            return None;
        }
        serde_json::from_slice(&out.stdout).ok()
    }

    /// Polls the status until `pred` holds.
    pub fn wait_status(
        &self,
        timeout: Duration,
        pred: impl Fn(&serde_json::Value) -> bool,
    ) -> Option<serde_json::Value> {
        wait_for(timeout, || self.status().filter(|s| pred(s)))
    }

    /// A polite stack of lfd-plant and lfdd only (no client), waited on until lfdd holds: the
    /// base of the tests of the non-real-time consumers (recorder, live view).
    pub fn holding(tag: &str) -> Stack {
        let mut stack = Stack::new(tag, "");
        stack.spawn("lfd-plant", &[]);
        stack.spawn("lfdd", &[]);
        assert!(
            stack
                .wait_status(Duration::from_secs(20), |s| s["state"] == "holding")
                .is_some(),
            "lfdd did not reach holding:\n{}",
            stack.log("lfdd")
        );
        stack
    }

    /// Panics unless lfdd still holds: what a consumer did (crashed, was killed, ran out of
    /// disk) did not reach the loop.
    pub fn assert_still_holding(&self) {
        assert!(
            self.wait_status(Duration::from_secs(5), |s| s["state"] == "holding")
                .is_some(),
            "lfdd no longer holds:\n{}",
            self.log("lfdd")
        );
    }

    /// Sends `sig` to the earliest-started process named `name` the stack still owns; panics
    /// if there is none or it has exited.
    pub fn signal(&mut self, name: &str, sig: i32) {
        self.stack
            .signal(name, sig)
            .unwrap_or_else(|e| panic!("{e}"));
    }

    /// Waits for `name` to exit and returns its status; removes it from the stack. `None` if
    /// it still runs at the deadline or the stack has no such process.
    pub fn wait_exit(&mut self, name: &str, timeout: Duration) -> Option<ExitStatus> {
        match self.stack.wait_exit(name, timeout) {
            Ok(status) => status,
            Err(lfd_stack::Error::NoProcess { .. }) => None,
            Err(e) => panic!("{e}"),
        }
    }

    /// Kills `name` with SIGKILL and reaps it; `None` if the stack has no such process.
    pub fn kill(&mut self, name: &str) -> Option<ExitStatus> {
        match self.stack.kill(name) {
            Ok(status) => Some(status),
            Err(lfd_stack::Error::NoProcess { .. }) => None,
            Err(e) => panic!("{e}"),
        }
    }

    /// `lfdctl goal X Y Z --json [extra]`, retried while the client is still starting.
    pub fn goal(&self, xyz: [f64; 3], extra: &[&str]) -> Option<serde_json::Value> {
        let (x, y, z) = (xyz[0].to_string(), xyz[1].to_string(), xyz[2].to_string());
        wait_for(Duration::from_secs(20), || {
            let mut args = vec!["goal", x.as_str(), y.as_str(), z.as_str(), "--json"];
            args.extend_from_slice(extra);
            let out = self.lfdctl(&args);
            if !out.status.success() && out.stdout.is_empty() {
                return None;
            }
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).ok()?;
            // Not ready yet (daemon still waiting for the plant): try again.
            (v["reason"] != "not-ready").then_some(v)
        })
    }

    /// The daemon's telemetry as it is now (rows flushed so far); panics naming the file (and
    /// line and field) if it cannot be read.
    pub fn telemetry(&self) -> Telemetry {
        self.try_telemetry().unwrap_or_else(|e| panic!("{e}"))
    }

    /// The daemon's telemetry as it is now, or why not (e.g. not written yet).
    pub fn try_telemetry(&self) -> lfd_stack::Result<Telemetry> {
        self.stack.read_telemetry()
    }
}

impl Drop for Stack {
    fn drop(&mut self) {
        // Processes first, then their folder; the serialization is released last.
        self.stack.kill_all();
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// Folds repeated section headers (e.g. `[daemon]`) into one so tests can add daemon keys
/// freely.
fn merge_daemon_section(toml: &str) -> String {
    let mut sections: Vec<(String, Vec<String>)> = vec![(String::new(), Vec::new())];
    for line in toml.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            if let Some(s) = sections.iter().position(|(h, _)| h == t) {
                let moved = sections.remove(s);
                sections.push(moved);
            } else {
                sections.push((t.to_owned(), Vec::new()));
            }
            continue;
        }
        sections
            .last_mut()
            .expect("one section")
            .1
            .push(line.to_owned());
    }
    let mut out = String::new();
    for (h, lines) in sections {
        if !h.is_empty() {
            out.push_str(&h);
            out.push('\n');
        }
        for l in lines {
            out.push_str(&l);
            out.push('\n');
        }
    }
    out
}

/// A program a test runs that is not ours, and how it is installed: a test whose tool is
/// missing fails naming the command, never passes as a skip (scripts/test.sh installs every
/// one on a Debian machine, as root).
#[derive(Debug, Clone, Copy)]
pub struct Tool {
    /// The program as the tests run it (a name on PATH or an absolute path).
    pub program: &'static str,
    /// Arguments of a run that succeeds only when the tool is usable (e.g. its packages
    /// import).
    pub check: &'static [&'static str],
    /// The command that installs it, besides `bash scripts/test.sh`.
    pub install: &'static str,
}

/// PyPI's MCAP packages under python3: the independent writer and reader of MCAP files.
pub const PYTHON_MCAP: Tool = Tool {
    program: "python3",
    check: &[
        "-c",
        "import mcap, mcap_ros2, mcap_protobuf, foxglove_schemas_protobuf",
    ],
    install: "apt-get install python3 python3-pip; \
              python3 -m pip install -r tests/python/requirements.txt",
};

/// Node.js with Foxglove's ws-protocol client library (and `ws`) from npm, pinned in
/// tests/node/package-lock.json.
pub const NODE_WS_PROTOCOL: Tool = Tool {
    program: "node",
    check: &[
        "-e",
        "const m = require('path').resolve(process.argv[1], 'node_modules');\
         require(m + '/@foxglove/ws-protocol'); require(m + '/ws');",
        concat!(env!("CARGO_MANIFEST_DIR"), "/node"),
    ],
    install: "apt-get install nodejs npm && npm ci --prefix tests/node",
};

/// stress-ng, the load test's load.
pub const STRESS_NG: Tool = Tool {
    program: "stress-ng",
    check: &["--version"],
    install: "apt-get install stress-ng",
};

/// Debian's Chromium, the report page's browser.
pub const CHROMIUM: Tool = Tool {
    program: "/usr/bin/chromium",
    check: &["--version"],
    install: "apt-get install chromium",
};

impl Tool {
    /// Panics unless `program check…` runs and succeeds, naming the program, what it printed
    /// and the commands that install it.
    pub fn require(&self) {
        let failed = match std::process::Command::new(self.program)
            .args(self.check)
            .stdin(Stdio::null())
            .output()
        {
            Ok(out) if out.status.success() => return,
            Ok(out) => format!(
                "`{}` failed ({}):\n{}",
                [&[self.program], self.check].concat().join(" "),
                out.status,
                String::from_utf8_lossy(&out.stderr).trim_end()
            ),
            Err(e) => format!("{} cannot be run: {e}", self.program),
        };
        panic!(
            "{failed}\nThis test needs it: `bash scripts/test.sh` installs it (as root on Debian); \
             or: {}",
            self.install
        );
    }
}

/// Runs headless Chromium on `args` after the flags that keep it from reaching the network
/// or a profile (a new empty user-data directory each run), its standard output into
/// `stdout_file`; panics if it is missing, fails, or runs past `timeout`.
pub fn headless_chromium(args: &[&std::ffi::OsStr], stdout_file: &Path, timeout: Duration) {
    CHROMIUM.require();
    let profile = std::env::temp_dir().join(format!(
        "lfd-e2e-chromium-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
    ));
    std::fs::create_dir_all(&profile).expect("chromium profile dir");
    let stdout = std::fs::File::create(stdout_file).expect("chromium output file");
    let stderr_file = stdout_file.with_extension("stderr");
    let stderr = std::fs::File::create(&stderr_file).expect("chromium stderr file");
    let mut child = std::process::Command::new(CHROMIUM.program)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .expect("starting chromium");
    let status = wait_for(timeout, || child.try_wait().expect("waiting for chromium"));
    if status.is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let _ = std::fs::remove_dir_all(&profile);
    let log = std::fs::read_to_string(&stderr_file).unwrap_or_default();
    match status {
        Some(s) if s.success() => {}
        Some(s) => panic!("chromium {args:?} failed ({s}):\n{log}"),
        None => panic!("chromium {args:?} still ran after {timeout:?}:\n{log}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[should_panic(
        expected = "lfd-e2e-no-such-tool cannot be run: No such file or directory (os error 2)\n\
                    This test needs it: `bash scripts/test.sh` installs it (as root on Debian); \
                    or: apt-get install no-such-tool"
    )]
    fn a_missing_tool_fails_naming_its_install() {
        Tool {
            program: "lfd-e2e-no-such-tool",
            check: &["--version"],
            install: "apt-get install no-such-tool",
        }
        .require();
    }

    #[test]
    #[should_panic(expected = "`false` failed (exit status: 1)")]
    fn a_tool_whose_check_fails_fails() {
        Tool {
            program: "false",
            check: &[],
            install: "apt-get install coreutils",
        }
        .require();
    }

    #[test]
    fn repeated_daemon_sections_are_merged() {
        let merged = merge_daemon_section(
            "[daemon]\ntelemetry_every_ticks = 1\n[timing]\nrate_hz = 5\n[daemon]\nstate_dir = \"/s\"\n",
        );
        assert_eq!(merged.matches("[daemon]").count(), 1, "{merged}");
        assert!(merged.contains("[daemon]\ntelemetry_every_ticks = 1\nstate_dir = \"/s\"\n"));
        assert!(merged.contains("[timing]\nrate_hz = 5\n"));
    }
}
