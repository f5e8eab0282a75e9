//! A stack of named processes on one prefix, config file, state directory and log directory.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::time::Duration;

use crate::error::{Error, Result};
use crate::process::{Process, Stopped};
use crate::telemetry::Telemetry;

/// Where a [`Stack`]'s processes come from, what they are told, and where their output goes.
#[derive(Debug, Clone)]
pub struct StackOptions {
    /// The iceoryx2 service-name prefix, passed as `--prefix` to every process (make a unique
    /// one with `lfd_ipc::unique_prefix`).
    pub prefix: String,
    /// The directory holding the binaries ([`current_exe_dir`] for `lfdctl`, [`test_bin_dir`]
    /// for the end-to-end tests).
    pub bin_dir: PathBuf,
    /// Each process's standard output and error go to `<log_dir>/<name>.log`; created if
    /// missing.
    pub log_dir: PathBuf,
    /// The config file passed as `--config` to every process (none: the processes use their
    /// embedded defaults).
    pub config: Option<PathBuf>,
    /// The state-directory base the daemon uses (its configured `daemon.state_dir`, else
    /// `$STATE_DIRECTORY`); the daemon writes into `<state_base>/<prefix>`, see
    /// [`Stack::state_dir`]. The stack only reads it.
    pub state_base: PathBuf,
    /// `STATE_DIRECTORY` in every process's environment, if given.
    pub state_directory_env: Option<PathBuf>,
}

/// Processes started by name on one prefix; whatever still runs when it is dropped is killed.
///
/// Several processes may share a name (a restarted plant, a second daemon): the by-name
/// methods act on the earliest-started one the stack still owns. A process leaves the stack
/// through [`Stack::wait_exit`] (once it exited), [`Stack::stop`] or [`Stack::kill`].
#[derive(Debug)]
pub struct Stack {
    options: StackOptions,
    procs: Vec<Process>,
    /// Names whose log file this stack has started (truncated on the first start).
    logs_started: Vec<String>,
    /// The robot preset the arm processes get as `--robot`, if any.
    robot: Option<String>,
}

/// The processes that load the arm, and so take `--robot`.
const ARM_PROCESSES: [&str; 4] = ["lfdd", "lfd-plant", "lfd-client", "lfd-foxglove"];

impl Stack {
    /// A stack with no process running yet; creates the log directory.
    pub fn new(options: StackOptions) -> Result<Stack> {
        std::fs::create_dir_all(&options.log_dir).map_err(|source| Error::Io {
            what: "creating the log directory",
            path: options.log_dir.clone(),
            source,
        })?;
        Ok(Stack {
            options,
            procs: Vec::new(),
            logs_started: Vec::new(),
            robot: None,
        })
    }

    /// Gives lfdd, lfd-plant and lfd-client `--robot NAME` from now on (`None`: their config
    /// decides).
    pub fn set_robot(&mut self, robot: Option<&str>) {
        self.robot = robot.map(str::to_owned);
    }

    /// The iceoryx2 prefix.
    pub fn prefix(&self) -> &str {
        &self.options.prefix
    }

    /// Where the binaries are.
    pub fn bin_dir(&self) -> &Path {
        &self.options.bin_dir
    }

    /// Where the logs go.
    pub fn log_dir(&self) -> &Path {
        &self.options.log_dir
    }

    /// The config file every process gets, if any.
    pub fn config(&self) -> Option<&Path> {
        self.options.config.as_deref()
    }

    /// The daemon's state-directory base.
    pub fn state_base(&self) -> &Path {
        &self.options.state_base
    }

    /// The daemon's state directory: `<state_base>/<prefix>` (stats.json, *.hgrm,
    /// telemetry.csv).
    pub fn state_dir(&self) -> PathBuf {
        self.options.state_base.join(&self.options.prefix)
    }

    /// The daemon's telemetry file in [`Stack::state_dir`].
    pub fn telemetry_path(&self) -> PathBuf {
        self.state_dir().join("telemetry.csv")
    }

    /// Parses the daemon's telemetry file as it is now (see [`Telemetry::read`]).
    pub fn read_telemetry(&self) -> Result<Telemetry> {
        Telemetry::read(&self.telemetry_path())
    }

    /// The path of binary `name` in the bin directory; [`Error::MissingBinary`] if absent.
    pub fn bin(&self, name: &str) -> Result<PathBuf> {
        let path = self.options.bin_dir.join(name);
        if path.is_file() {
            Ok(path)
        } else {
            Err(Error::MissingBinary {
                name: name.to_owned(),
                path,
            })
        }
    }

    /// A command for binary `name` with `--config` (if any), `--prefix`, `--robot` (for the arm
    /// processes, if set) and the stack's environment, for running to completion (e.g. `lfdctl status`); add arguments and run.
    pub fn command(&self, name: &str) -> Result<Command> {
        let mut cmd = Command::new(self.bin(name)?);
        if let Some(c) = &self.options.config {
            cmd.arg("--config").arg(c);
        }
        cmd.arg("--prefix").arg(&self.options.prefix);
        if let Some(r) = &self.robot
            && ARM_PROCESSES.contains(&name)
        {
            cmd.arg("--robot").arg(r);
        }
        if let Some(dir) = &self.options.state_directory_env {
            cmd.env("STATE_DIRECTORY", dir);
        }
        Ok(cmd)
    }

    /// Starts `name` with `--config`, `--prefix` and `args`; returns its pid.
    pub fn spawn(&mut self, name: &str, args: &[&str]) -> Result<u32> {
        self.spawn_env(name, args, &[])
    }

    /// Like [`Stack::spawn`] with extra environment variables. Standard output and error go
    /// to [`Stack::log_path`]: truncated at the first start of `name` by this stack, appended
    /// to at restarts.
    pub fn spawn_env(&mut self, name: &str, args: &[&str], env: &[(&str, &str)]) -> Result<u32> {
        let mut cmd = self.command(name)?;
        cmd.args(args);
        for (k, v) in env {
            cmd.env(k, v);
        }
        let log = self.log_path(name);
        if !self.logs_started.iter().any(|n| n == name) {
            std::fs::File::create(&log).map_err(|source| Error::Log {
                path: log.clone(),
                source,
            })?;
            self.logs_started.push(name.to_owned());
        }
        let p = Process::spawn(name, cmd, &log)?;
        let pid = p.pid();
        self.procs.push(p);
        Ok(pid)
    }

    /// Where `name`'s standard output and error go: `<log_dir>/<name>.log`.
    pub fn log_path(&self, name: &str) -> PathBuf {
        self.options.log_dir.join(format!("{name}.log"))
    }

    /// Everything `name` printed so far (all its starts by this stack).
    pub fn log(&self, name: &str) -> Result<String> {
        let path = self.log_path(name);
        std::fs::read_to_string(&path).map_err(|source| Error::Log { path, source })
    }

    /// The earliest-started process named `name` the stack owns.
    pub fn process(&mut self, name: &str) -> Result<&mut Process> {
        self.procs
            .iter_mut()
            .find(|p| p.name() == name)
            .ok_or_else(|| Error::NoProcess {
                name: name.to_owned(),
            })
    }

    /// Names of the processes the stack owns, in start order.
    pub fn names(&self) -> Vec<&str> {
        self.procs.iter().map(Process::name).collect()
    }

    /// The first owned process (in start order) that has exited, with its status; it stays
    /// in the stack. `None` while all run.
    pub fn first_exited(&mut self) -> Option<(String, ExitStatus)> {
        self.procs.iter_mut().find_map(|p| match p.try_status() {
            Ok(Some(s)) => Some((p.name().to_owned(), s)),
            _ => None,
        })
    }

    /// Sends `sig` to `name`; [`Error::NotRunning`] if it has exited already.
    pub fn signal(&mut self, name: &str, sig: i32) -> Result<()> {
        self.process(name)?.signal(sig)
    }

    /// Waits up to `timeout` for `name` to exit; once it has, it leaves the stack and its
    /// status is returned. `Ok(None)`: still running at the deadline.
    pub fn wait_exit(&mut self, name: &str, timeout: Duration) -> Result<Option<ExitStatus>> {
        let status = self.process(name)?.wait_exit(timeout)?;
        if status.is_some() {
            self.remove(name);
        }
        Ok(status)
    }

    /// Stops `name`: SIGTERM, SIGKILL if it has not exited within `timeout`. It leaves the
    /// stack.
    pub fn stop(&mut self, name: &str, timeout: Duration) -> Result<Stopped> {
        let stopped = self.process(name)?.stop(timeout)?;
        self.remove(name);
        Ok(stopped)
    }

    /// Kills `name` with SIGKILL and reaps it; it leaves the stack.
    pub fn kill(&mut self, name: &str) -> Result<ExitStatus> {
        let status = self.process(name)?.kill()?;
        self.remove(name);
        Ok(status)
    }

    /// Kills and reaps every process the stack still owns.
    pub fn kill_all(&mut self) {
        self.procs.clear();
    }

    fn remove(&mut self, name: &str) {
        if let Some(i) = self.procs.iter().position(|p| p.name() == name) {
            self.procs.remove(i);
        }
    }
}

/// The directory of the running executable: where `lfdctl`'s sibling binaries are.
pub fn current_exe_dir() -> Result<PathBuf> {
    let exe = current_exe()?;
    exe.parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| Error::Io {
            what: "the directory of",
            path: exe.clone(),
            source: std::io::ErrorKind::NotFound.into(),
        })
}

/// The directory cargo builds the workspace's binaries into, seen from a test executable:
/// `target/<profile>` for one in `target/<profile>/deps`, else the executable's own directory.
pub fn test_bin_dir() -> Result<PathBuf> {
    let dir = current_exe_dir()?;
    match dir.parent() {
        Some(parent) if dir.file_name() == Some(OsStr::new("deps")) => Ok(parent.to_path_buf()),
        _ => Ok(dir),
    }
}

fn current_exe() -> Result<PathBuf> {
    std::env::current_exe().map_err(|source| Error::Io {
        what: "finding the running executable",
        path: PathBuf::from("/proc/self/exe"),
        source,
    })
}

#[cfg(test)]
mod tests {
    use std::os::unix::fs::PermissionsExt;
    use std::os::unix::process::ExitStatusExt;
    use std::time::Instant;

    use super::*;
    use crate::wait::{DEFAULT_POLL, wait_for};

    /// A fresh temporary directory, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> TempDir {
            static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
            let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let p = std::env::temp_dir()
                .join(format!("lfd-stack-test-{tag}-{}-{n}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(&p).unwrap();
            TempDir(p)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn script(dir: &Path, name: &str, body: &str) {
        let path = dir.join(name);
        std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }

    fn stack(dir: &TempDir) -> Stack {
        Stack::new(StackOptions {
            prefix: "stack_test".to_owned(),
            bin_dir: dir.0.join("bin"),
            log_dir: dir.0.join("logs"),
            config: Some(dir.0.join("lfd.toml")),
            state_base: dir.0.join("state"),
            state_directory_env: Some(dir.0.join("state")),
        })
        .unwrap()
    }

    #[test]
    fn spawning_a_missing_binary_names_its_path() {
        let dir = TempDir::new("missing");
        let mut s = stack(&dir);
        let e = s.spawn("lfd-nothing", &[]).unwrap_err();
        let path = dir.0.join("bin").join("lfd-nothing");
        assert!(
            matches!(&e, Error::MissingBinary { name, path: p } if name == "lfd-nothing" && *p == path),
            "{e:?}"
        );
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        assert!(matches!(
            s.signal("lfd-nothing", libc::SIGTERM),
            Err(Error::NoProcess { .. })
        ));
    }

    #[test]
    fn processes_get_config_prefix_args_and_env_and_their_output_is_logged() {
        let dir = TempDir::new("args");
        std::fs::create_dir_all(dir.0.join("bin")).unwrap();
        script(
            &dir.0.join("bin"),
            "echoer",
            "echo \"args: $*\"; echo \"state: $STATE_DIRECTORY extra: $EXTRA\" >&2",
        );
        let mut s = stack(&dir);
        s.spawn_env("echoer", &["--model", "m.toml"], &[("EXTRA", "x1")])
            .unwrap();
        let status = s
            .wait_exit("echoer", Duration::from_secs(10))
            .unwrap()
            .expect("exits");
        assert!(status.success());
        let log = s.log("echoer").unwrap();
        let config = dir.0.join("lfd.toml");
        assert!(
            log.contains(&format!(
                "args: --config {} --prefix stack_test --model m.toml",
                config.display()
            )),
            "{log}"
        );
        assert!(
            log.contains(&format!(
                "state: {} extra: x1",
                dir.0.join("state").display()
            )),
            "{log}"
        );
        // A restart appends; a new stack starts the log afresh.
        s.spawn("echoer", &[]).unwrap();
        s.wait_exit("echoer", Duration::from_secs(10))
            .unwrap()
            .expect("exits");
        assert_eq!(s.log("echoer").unwrap().matches("args:").count(), 2);
        let mut again = stack(&dir);
        again.spawn("echoer", &[]).unwrap();
        again
            .wait_exit("echoer", Duration::from_secs(10))
            .unwrap()
            .expect("exits");
        assert_eq!(again.log("echoer").unwrap().matches("args:").count(), 1);
        assert!(matches!(s.log("nobody"), Err(Error::Log { .. })));
        assert_eq!(
            s.state_dir(),
            dir.0.join("state").join("stack_test"),
            "state dir"
        );
    }

    #[test]
    fn stop_of_a_sleeping_child_by_sigterm_returns_promptly() {
        let dir = TempDir::new("stop");
        std::fs::create_dir_all(dir.0.join("bin")).unwrap();
        script(&dir.0.join("bin"), "sleeper", "exec sleep 30");
        let mut s = stack(&dir);
        s.spawn("sleeper", &[]).unwrap();
        assert!(s.first_exited().is_none());
        let start = Instant::now();
        let stopped = s.stop("sleeper", Duration::from_secs(10)).unwrap();
        assert!(
            start.elapsed() < Duration::from_secs(2),
            "{:?}",
            start.elapsed()
        );
        assert!(!stopped.killed);
        assert_eq!(stopped.status.signal(), Some(libc::SIGTERM));
        assert!(!stopped.clean());
        assert!(s.names().is_empty(), "a stopped process leaves the stack");
    }

    #[test]
    fn a_child_ignoring_sigterm_is_killed_after_the_timeout() {
        let dir = TempDir::new("kill");
        std::fs::create_dir_all(dir.0.join("bin")).unwrap();
        // An ignored signal stays ignored across exec.
        script(
            &dir.0.join("bin"),
            "stubborn",
            "trap '' TERM; echo ready; exec sleep 30",
        );
        let mut s = stack(&dir);
        s.spawn("stubborn", &[]).unwrap();
        wait_for(Duration::from_secs(10), DEFAULT_POLL, || {
            s.log("stubborn").ok().filter(|l| l.contains("ready"))
        })
        .expect("the trap is set");
        let start = Instant::now();
        let stopped = s.stop("stubborn", Duration::from_millis(300)).unwrap();
        let took = start.elapsed();
        assert!(stopped.killed, "{stopped:?}");
        assert_eq!(stopped.status.signal(), Some(libc::SIGKILL));
        assert!(took >= Duration::from_millis(300) && took < Duration::from_secs(3));
    }

    #[test]
    fn an_exited_child_is_reported_and_cannot_be_signalled() {
        let dir = TempDir::new("exited");
        std::fs::create_dir_all(dir.0.join("bin")).unwrap();
        script(&dir.0.join("bin"), "quitter", "exit 3");
        let mut s = stack(&dir);
        s.spawn("quitter", &[]).unwrap();
        let (name, status) =
            wait_for(Duration::from_secs(10), DEFAULT_POLL, || s.first_exited()).expect("it exits");
        assert_eq!((name.as_str(), status.code()), ("quitter", Some(3)));
        let e = s.signal("quitter", libc::SIGTERM).unwrap_err();
        assert!(matches!(e, Error::NotRunning { .. }), "{e:?}");
        let stopped = s.stop("quitter", Duration::from_secs(1)).unwrap();
        assert_eq!((stopped.status.code(), stopped.killed), (Some(3), false));
    }

    #[test]
    fn dropping_the_stack_kills_its_processes() {
        let dir = TempDir::new("drop");
        std::fs::create_dir_all(dir.0.join("bin")).unwrap();
        script(&dir.0.join("bin"), "sleeper", "exec sleep 30");
        let mut s = stack(&dir);
        let pid = s.spawn("sleeper", &[]).unwrap() as libc::pid_t;
        drop(s);
        // SAFETY: kill(2) with signal 0 only checks whether the pid exists.
        let alive = unsafe { libc::kill(pid, 0) } == 0;
        assert!(!alive, "pid {pid} still exists");
    }
}
