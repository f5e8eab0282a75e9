//! End-to-end test harness: starts the real lfd binaries (`lfd-plant`, `lfdd`, `lfd-client`,
//! `lfdctl`) as separate processes on a unique iceoryx2 prefix and a private state directory,
//! waits for conditions by polling with deadlines (never by sleeping and hoping), and kills
//! whatever is left when a test ends.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// The directory the workspace's binaries are built into (next to this test's `deps/`).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> → target/<profile>
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps")
        .to_path_buf()
}

/// Path of one of the workspace's binaries; panics with a clear message if it was not built.
pub fn bin(name: &str) -> PathBuf {
    let p = bin_dir().join(name);
    assert!(
        p.exists(),
        "{} is not built; run `cargo build --workspace --bins` (scripts/test.sh does)",
        p.display()
    );
    p
}

/// Polls `f` every 5 ms until it returns `Some` or `timeout` passes.
pub fn wait_for<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let end = Instant::now() + timeout;
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if Instant::now() >= end {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// One stack of processes on its own prefix and state directory.
pub struct Stack {
    /// The iceoryx2 prefix.
    pub prefix: String,
    /// State directory base (the daemon appends the prefix).
    pub state_base: PathBuf,
    /// Config file all processes use.
    pub config: PathBuf,
    children: Vec<(String, Child)>,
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
        Self::with_guard(tag, extra_toml, Some(serial))
    }

    /// A stack with the real-time settings of the embedded defaults (SCHED_FIFO, pinning,
    /// memory locking) instead of the polite ones: for the load test, where only real-time
    /// scheduling keeps a 1 kHz loop alive, and the reliability tests, whose assertions a
    /// host stall would turn into a spurious plant-lost.
    pub fn new_realtime(tag: &str, extra_toml: &str) -> Stack {
        let serial = SERIAL.lock().unwrap_or_else(|p| p.into_inner());
        let mut s = Self::with_guard(tag, extra_toml, Some(serial));
        let text = std::fs::read_to_string(&s.config).expect("config");
        std::fs::write(&s.config, text.replace(POLITE_TOML, "")).expect("config");
        s.children.clear();
        s
    }

    /// A second stack inside a test that already holds the serialization (side-by-side tests).
    pub fn new_unserialized(tag: &str, extra_toml: &str) -> Stack {
        Self::with_guard(tag, extra_toml, None)
    }

    fn with_guard(
        tag: &str,
        extra_toml: &str,
        serial: Option<std::sync::MutexGuard<'static, ()>>,
    ) -> Stack {
        let prefix = lfd_ipc::unique_prefix(tag);
        let base = std::env::temp_dir().join(format!("lfd-e2e-{prefix}"));
        std::fs::create_dir_all(&base).expect("temp dir");
        let state_base = base.join("state");
        let config = base.join("lfd.toml");
        let toml = format!(
            "{POLITE_TOML}\n{extra_toml}\n[daemon]\nstate_dir = \"{}\"\n",
            state_base.display()
        );
        let toml = merge_daemon_section(&toml);
        std::fs::write(&config, toml).expect("write config");
        Stack {
            prefix,
            state_base,
            config,
            children: Vec::new(),
            _serial: serial,
        }
    }

    /// The daemon's state directory.
    pub fn state_dir(&self) -> PathBuf {
        self.state_base.join(&self.prefix)
    }

    /// Starts `name` with `--config` and `--prefix` and extra arguments.
    pub fn spawn(&mut self, name: &str, args: &[&str]) -> u32 {
        self.spawn_env(name, args, &[])
    }

    /// Like [`Stack::spawn`] with environment variables.
    pub fn spawn_env(&mut self, name: &str, args: &[&str], env: &[(&str, &str)]) -> u32 {
        let log_path = self.log_path(name);
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .expect("log file");
        let mut cmd = Command::new(bin(name));
        cmd.arg("--config")
            .arg(&self.config)
            .arg("--prefix")
            .arg(&self.prefix)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::from(log.try_clone().expect("log file")))
            .stderr(Stdio::from(log));
        for (k, v) in env {
            cmd.env(k, v);
        }
        let child = cmd
            .spawn()
            .unwrap_or_else(|e| panic!("spawning {name}: {e}"));
        let pid = child.id();
        self.children.push((name.to_owned(), child));
        pid
    }

    /// Where `name`'s standard output and error go (appended across restarts).
    pub fn log_path(&self, name: &str) -> PathBuf {
        self.config.with_file_name(format!("{name}.log"))
    }

    /// Everything `name` printed so far.
    pub fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.log_path(name)).unwrap_or_default()
    }

    /// Runs `lfdctl` with this stack's config and prefix to completion.
    pub fn lfdctl(&self, args: &[&str]) -> Output {
        Command::new(bin("lfdctl"))
            .args(args)
            .arg("--config")
            .arg(&self.config)
            .arg("--prefix")
            .arg(&self.prefix)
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

    /// Sends `sig` to the first process named `name` still owned by the stack.
    pub fn signal(&mut self, name: &str, sig: i32) {
        let (_, child) = self
            .children
            .iter_mut()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no process {name}"));
        // SAFETY: kill(2) with a pid we spawned and own.
        unsafe { libc::kill(child.id() as i32, sig) };
    }

    /// Waits for `name` to exit and returns its status; removes it from the stack.
    pub fn wait_exit(&mut self, name: &str, timeout: Duration) -> Option<ExitStatus> {
        let i = self.children.iter().position(|(n, _)| n == name)?;
        let end = Instant::now() + timeout;
        loop {
            if let Ok(Some(status)) = self.children[i].1.try_wait() {
                self.children.remove(i);
                return Some(status);
            }
            if Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Kills `name` with SIGKILL and reaps it.
    pub fn kill(&mut self, name: &str) -> Option<ExitStatus> {
        self.signal(name, libc::SIGKILL);
        self.wait_exit(name, Duration::from_secs(5))
    }
}

/// Folds repeated `[daemon]` headers into one so tests can add daemon keys freely.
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

impl Drop for Stack {
    fn drop(&mut self) {
        for (_, child) in self.children.iter_mut() {
            let _ = child.kill();
            let _ = child.wait();
        }
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(self.state_base.parent().unwrap_or(&self.state_base));
        }
    }
}

impl Stack {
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

    /// The daemon's telemetry rows (header → column index, rows as strings).
    pub fn telemetry(&self) -> (Vec<String>, Vec<Vec<String>>) {
        let text =
            std::fs::read_to_string(self.state_dir().join("telemetry.csv")).unwrap_or_default();
        let mut lines = text.lines();
        let header = lines
            .next()
            .map(|h| h.split(',').map(str::to_owned).collect())
            .unwrap_or_default();
        let rows = lines
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect();
        (header, rows)
    }
}
