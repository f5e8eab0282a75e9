//! One child process: started with its output in a log file, signalled, waited for with a
//! deadline, stopped by SIGTERM (SIGKILL after a timeout), killed on drop.

use std::fs::OpenOptions;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::Duration;

use crate::error::{Error, Result};
use crate::wait::{DEFAULT_POLL, try_wait_for};

/// How a [`Process::stop`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped {
    /// The exit status.
    pub status: ExitStatus,
    /// Whether it had to be killed with SIGKILL after the timeout.
    pub killed: bool,
}

impl Stopped {
    /// Exited by itself within the timeout, with status 0.
    pub fn clean(&self) -> bool {
        !self.killed && self.status.success()
    }
}

/// A child process owned by the caller; killed (SIGKILL) and reaped on drop if still running.
#[derive(Debug)]
pub struct Process {
    name: String,
    child: Child,
    log: PathBuf,
}

impl Process {
    /// Starts `cmd` under the name `name`, with standard input from /dev/null and standard
    /// output and error appended to `log` (created if missing).
    pub fn spawn(name: &str, mut cmd: Command, log: &Path) -> Result<Process> {
        let log_err = |source| Error::Log {
            path: log.to_path_buf(),
            source,
        };
        let out = OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .map_err(log_err)?;
        let err = out.try_clone().map_err(log_err)?;
        cmd.stdin(Stdio::null())
            .stdout(Stdio::from(out))
            .stderr(Stdio::from(err));
        let child = cmd.spawn().map_err(|source| Error::Spawn {
            name: name.to_owned(),
            path: PathBuf::from(cmd.get_program()),
            source,
        })?;
        Ok(Process {
            name: name.to_owned(),
            child,
            log: log.to_path_buf(),
        })
    }

    /// The name it was started under.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its pid.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The file its standard output and error go to.
    pub fn log_path(&self) -> &Path {
        &self.log
    }

    /// The exit status if it has exited (reaping it), `None` while it runs.
    pub fn try_status(&mut self) -> Result<Option<ExitStatus>> {
        self.child.try_wait().map_err(|source| Error::Wait {
            name: self.name.clone(),
            pid: self.pid(),
            source,
        })
    }

    /// Sends signal `sig`; [`Error::NotRunning`] if it has exited already.
    pub fn signal(&mut self, sig: i32) -> Result<()> {
        if let Some(status) = self.try_status()? {
            return Err(Error::NotRunning {
                name: self.name.clone(),
                status,
            });
        }
        let pid = self.pid();
        let pid_t = libc::pid_t::try_from(pid).map_err(|_| Error::Signal {
            name: self.name.clone(),
            pid,
            signal: sig,
            source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
        })?;
        // SAFETY: kill(2) has no memory-safety preconditions. The pid is our child's and it
        // has not been reaped (only this struct waits for it, and it was running just now),
        // so the pid cannot have been reused by another process.
        let rc = unsafe { libc::kill(pid_t, sig) };
        if rc != 0 {
            return Err(Error::Signal {
                name: self.name.clone(),
                pid,
                signal: sig,
                source: std::io::Error::last_os_error(),
            });
        }
        Ok(())
    }

    /// Waits up to `timeout` for it to exit (polled every [`DEFAULT_POLL`]); `None` if it
    /// still runs.
    pub fn wait_exit(&mut self, timeout: Duration) -> Result<Option<ExitStatus>> {
        try_wait_for(timeout, DEFAULT_POLL, || self.try_status())
    }

    /// SIGKILL, then waits for it (its status if it had exited already).
    pub fn kill(&mut self) -> Result<ExitStatus> {
        if let Some(status) = self.try_status()? {
            return Ok(status);
        }
        let wait_err = |p: &Process, source| Error::Wait {
            name: p.name.clone(),
            pid: p.pid(),
            source,
        };
        if let Err(source) = self.child.kill() {
            return Err(Error::Signal {
                name: self.name.clone(),
                pid: self.pid(),
                signal: libc::SIGKILL,
                source,
            });
        }
        self.child.wait().map_err(|e| wait_err(self, e))
    }

    /// SIGTERM, then waits up to `timeout`; SIGKILL after that. A process that had exited
    /// already reports its status, not killed.
    pub fn stop(&mut self, timeout: Duration) -> Result<Stopped> {
        match self.signal(libc::SIGTERM) {
            Ok(()) => {}
            Err(Error::NotRunning { status, .. }) => {
                return Ok(Stopped {
                    status,
                    killed: false,
                });
            }
            Err(e) => return Err(e),
        }
        if let Some(status) = self.wait_exit(timeout)? {
            return Ok(Stopped {
                status,
                killed: false,
            });
        }
        Ok(Stopped {
            status: self.kill()?,
            killed: true,
        })
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
