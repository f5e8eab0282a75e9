//! The building blocks of the scenarios run against a real stack (`lfdctl demo`, `lfdctl
//! soak`): a report folder, the pick-and-place processes started in dependency order, waits
//! that fail as soon as a process exits, requests retried while their server starts, the stop
//! in dependency order, and the daemon's run files collected into the report folder.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::time::Duration;

use lfd_ipc::{GoalReply, GoalReplyReason};

use crate::error::{Error, Result};
use crate::stack::Stack;
use crate::wait::try_wait_for;

/// How often a scenario polls while it waits for a state.
pub const POLL: Duration = Duration::from_millis(10);

/// The pick-and-place processes in start order: each finds the one before over IPC.
pub const PICK_AND_PLACE: [&str; 3] = ["lfd-plant", "lfdd", "lfd-client"];

/// The stop order, with how long each may take to exit after SIGTERM: the client first (its
/// setpoints stop), then the daemon (it writes its final statistics on SIGTERM), the plant, and
/// last the recorder, which finalizes its file with every tick lfdd published.
pub const STOP_ORDER: [(&str, Duration); 4] = [
    ("lfd-client", Duration::from_secs(5)),
    ("lfdd", Duration::from_secs(10)),
    ("lfd-plant", Duration::from_secs(5)),
    ("lfd-foxglove", Duration::from_secs(10)),
];

/// `dir`, or `./<stem>-<unix seconds>` without it: created, returned absolute.
pub fn create_report_dir(dir: Option<&Path>, stem: &str) -> Result<PathBuf> {
    let report = match dir {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from(format!(
            "{stem}-{}",
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs())
        )),
    };
    let io = |what| {
        let path = report.clone();
        move |source| Error::Io { what, path, source }
    };
    std::fs::create_dir_all(&report).map_err(io("creating"))?;
    report.canonicalize().map_err(io("resolving"))
}

/// How a request retried while its server starts ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// Accepted.
    Accepted,
    /// Refused for a reason other than not being ready yet.
    Refused(GoalReply),
    /// Not accepted within the patience: the last not-ready answer or error.
    Unanswered(String),
}

/// Sends a request with `send` every [`POLL`] until it is answered other than not-ready, or
/// `patience` has passed. A client that is starting answers not-ready, or not at all.
pub fn send_until_answered<E: Display>(
    patience: Duration,
    mut send: impl FnMut() -> std::result::Result<GoalReply, E>,
) -> Answer {
    let mut last = String::new();
    let answer = try_wait_for(patience, POLL, || {
        Ok::<_, std::convert::Infallible>(match send() {
            Ok(r) if r.accepted == 1 => Some(Answer::Accepted),
            Ok(r) if r.reason() == Ok(GoalReplyReason::NotReady) => {
                "not-ready".clone_into(&mut last);
                None
            }
            Ok(r) => Some(Answer::Refused(r)),
            Err(e) => {
                last = format!("{e:#}");
                None
            }
        })
    });
    match answer {
        Ok(a) => a.unwrap_or(Answer::Unanswered(last)),
        Err(never) => match never {},
    }
}

impl Stack {
    /// Starts the pick-and-place processes ([`PICK_AND_PLACE`]), the client streaming
    /// `model`, each arm process given `--robot robot` if set (they all load the stack's
    /// configuration, so the same robot flag makes them run the same arm).
    pub fn spawn_pick_and_place(&mut self, model: &Path, robot: Option<&str>) -> Result<()> {
        self.set_robot(robot);
        let model = model.to_string_lossy();
        for name in PICK_AND_PLACE {
            let args: &[&str] = if name == "lfd-client" {
                &["--model", model.as_ref()]
            } else {
                &[]
            };
            self.spawn(name, args)?;
        }
        Ok(())
    }

    /// Polls `f` every [`POLL`] until it returns a value, while every process runs: a process
    /// that exits first ends the wait with [`Error::Exited`]; no value by `timeout` ends it
    /// with [`Error::NotUp`] saying `what` did not happen, pointing at `log_of`'s log.
    pub fn await_up<T, E: From<Error>>(
        &mut self,
        timeout: Duration,
        what: &str,
        log_of: &str,
        mut f: impl FnMut(&Stack) -> std::result::Result<Option<T>, E>,
    ) -> std::result::Result<T, E> {
        let value = try_wait_for(timeout, POLL, || {
            if let Some((name, status)) = self.first_exited() {
                let log = self.log_path(&name);
                return Err(E::from(Error::Exited { name, status, log }));
            }
            f(self)
        })?;
        value.ok_or_else(|| {
            E::from(Error::NotUp {
                what: what.to_owned(),
                log: self.log_path(log_of),
            })
        })
    }

    /// Stops each process of `order` that the stack owns, in that order (SIGTERM, SIGKILL
    /// after its timeout); whether every one exited by itself with status 0.
    pub fn shutdown(&mut self, order: &[(&str, Duration)]) -> bool {
        let mut clean = true;
        for (name, timeout) in order {
            if self.names().contains(name) {
                clean &= self.stop(name, *timeout).is_ok_and(|s| s.clean());
            }
        }
        clean
    }

    /// The daemon's final statistics, `stats.json` in [`Stack::state_dir`].
    pub fn read_stats(&self) -> Result<serde_json::Value> {
        read_stats(&self.state_dir().join("stats.json"))
    }

    /// Copies the daemon's run files from [`Stack::state_dir`] into `report`: every `.hgrm`
    /// latency file, and each of `files` (`telemetry.csv`, …) that is there. Returns where
    /// each of `files` was copied to (`None`: not there).
    pub fn collect_run<const N: usize>(
        &self,
        report: &Path,
        files: [&str; N],
    ) -> Result<[Option<PathBuf>; N]> {
        let state_dir = self.state_dir();
        copy_hgrm(&state_dir, report)?;
        let mut copies = [const { None }; N];
        for (name, copy) in files.iter().zip(&mut copies) {
            let (from, to) = (state_dir.join(name), report.join(name));
            if from.is_file() {
                std::fs::copy(&from, &to).map_err(|source| Error::Io {
                    what: "copying",
                    path: from,
                    source,
                })?;
                *copy = Some(to);
            }
        }
        Ok(copies)
    }
}

/// Parses a daemon's `stats.json`.
pub fn read_stats(path: &Path) -> Result<serde_json::Value> {
    let stats_err = |reason: String| Error::Stats {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| stats_err(e.to_string()))?;
    serde_json::from_slice(&bytes).map_err(|e| stats_err(e.to_string()))
}

/// Copies the daemon's `.hgrm` files from its state directory into `out` (created if
/// missing); how many there were, [`Error::NoHgrm`] for none.
pub fn copy_hgrm(state_dir: &Path, out: &Path) -> Result<usize> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        what: "creating",
        path: out.to_path_buf(),
        source,
    })?;
    let mut n = 0;
    for name in lfd_ipc::HISTOGRAM_NAMES {
        let src = state_dir.join(format!("{name}.hgrm"));
        if src.exists() {
            std::fs::copy(&src, out.join(format!("{name}.hgrm"))).map_err(|source| Error::Io {
                what: "copying",
                path: src.clone(),
                source,
            })?;
            n += 1;
        }
    }
    if n == 0 {
        return Err(Error::NoHgrm {
            dir: state_dir.to_path_buf(),
        });
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use std::os::unix::fs::PermissionsExt;
    use std::time::Instant;

    use super::*;
    use crate::stack::StackOptions;

    /// A fresh temporary directory with `bin/`, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> TempDir {
            let p = std::env::temp_dir()
                .join(format!("lfd-scenario-test-{tag}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(p.join("bin")).unwrap();
            TempDir(p)
        }

        fn script(&self, name: &str, body: &str) {
            let path = self.0.join("bin").join(name);
            std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        }

        fn stack(&self) -> Stack {
            Stack::new(StackOptions {
                prefix: "scenario_test".to_owned(),
                bin_dir: self.0.join("bin"),
                log_dir: self.0.join("logs"),
                config: None,
                state_base: self.0.join("state"),
                state_directory_env: None,
            })
            .unwrap()
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// Exits 0 on SIGTERM (as lfd's processes do), printing its arguments first.
    const POLITE: &str = "echo \"args: $*\"; trap 'exit 0' TERM; while :; do sleep 0.05; done";

    #[test]
    fn pick_and_place_starts_in_order_and_stops_cleanly() {
        let dir = TempDir::new("pnp");
        for name in PICK_AND_PLACE {
            dir.script(name, POLITE);
        }
        let mut s = dir.stack();
        s.spawn_pick_and_place(Path::new("/m/model.toml"), Some("ur5"))
            .unwrap();
        assert_eq!(s.names(), PICK_AND_PLACE);
        let log = s
            .await_up(Duration::from_secs(10), "no args", "lfd-client", |s| {
                Ok::<_, Error>(s.log("lfd-client")?.contains("args:").then_some(()))
            })
            .map(|()| s.log("lfd-client").unwrap())
            .unwrap();
        assert!(
            log.contains("--prefix scenario_test --robot ur5 --model /m/model.toml"),
            "{log}"
        );
        // lfd-foxglove was never started: the shutdown skips it.
        assert!(s.shutdown(&STOP_ORDER));
        assert!(s.names().is_empty());
    }

    #[test]
    fn a_process_killed_by_the_stop_is_not_clean() {
        let dir = TempDir::new("unclean");
        dir.script("lfdd", "exec sleep 30");
        dir.script("lfd-plant", POLITE);
        let mut s = dir.stack();
        s.spawn("lfd-plant", &[]).unwrap();
        s.spawn("lfdd", &[]).unwrap();
        assert!(!s.shutdown(&STOP_ORDER), "sleep dies of SIGTERM");
        assert!(s.names().is_empty(), "both stopped");
    }

    #[test]
    fn a_process_exiting_while_waiting_ends_the_wait_naming_its_log() {
        let dir = TempDir::new("exit");
        dir.script("lfd-plant", "echo bad config; exit 2");
        dir.script("lfdd", POLITE);
        let mut s = dir.stack();
        s.spawn("lfdd", &[]).unwrap();
        s.spawn("lfd-plant", &[]).unwrap();
        let start = Instant::now();
        let e = s
            .await_up(Duration::from_secs(20), "never", "lfdd", |_| {
                Ok::<Option<()>, Error>(None)
            })
            .unwrap_err();
        assert!(start.elapsed() < Duration::from_secs(10));
        let log = dir.0.join("logs").join("lfd-plant.log");
        assert!(
            matches!(&e, Error::Exited { name, status, log: l }
                if name == "lfd-plant" && status.code() == Some(2) && *l == log),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("lfd-plant exited early ("), "{e}");
    }

    #[test]
    fn a_state_that_does_not_come_times_out_naming_what_and_the_log() {
        let dir = TempDir::new("timeout");
        dir.script("lfdd", POLITE);
        let mut s = dir.stack();
        s.spawn("lfdd", &[]).unwrap();
        let mut polls = 0;
        let e = s
            .await_up(
                Duration::from_millis(200),
                "lfdd did not reach holding within 0.2 s",
                "lfdd",
                |_| {
                    polls += 1;
                    Ok::<Option<()>, Error>(None)
                },
            )
            .unwrap_err();
        assert!(polls >= 5, "polled {polls} times");
        let log = dir.0.join("logs").join("lfdd.log");
        assert_eq!(
            e.to_string(),
            format!(
                "lfdd did not reach holding within 0.2 s; see {}",
                log.display()
            )
        );
        assert!(s.shutdown(&STOP_ORDER));
    }

    fn reply(reason: GoalReplyReason) -> std::result::Result<GoalReply, String> {
        Ok(GoalReply::new(reason, 0))
    }

    #[test]
    fn requests_are_retried_while_the_client_is_not_ready_or_silent() {
        let mut answers = vec![
            reply(GoalReplyReason::Accepted),
            reply(GoalReplyReason::NotReady),
            Err("no lfd-client listens".to_owned()),
        ];
        let a = send_until_answered(Duration::from_secs(10), || answers.pop().unwrap());
        assert_eq!(a, Answer::Accepted);
        assert!(answers.is_empty());
        let mut answers = vec![reply(GoalReplyReason::Unreachable), Err("x".to_owned())];
        let a = send_until_answered(Duration::from_secs(10), || answers.pop().unwrap());
        assert_eq!(
            a,
            Answer::Refused(GoalReply::new(GoalReplyReason::Unreachable, 0))
        );
        let a = send_until_answered(Duration::from_millis(50), || {
            reply(GoalReplyReason::NotReady)
        });
        assert_eq!(a, Answer::Unanswered("not-ready".to_owned()));
        let a = send_until_answered(Duration::from_millis(50), || {
            Err::<GoalReply, _>("no answer")
        });
        assert_eq!(a, Answer::Unanswered("no answer".to_owned()));
    }

    #[test]
    fn the_run_files_are_collected_and_missing_ones_reported() {
        let dir = TempDir::new("collect");
        let s = dir.stack();
        let report = dir.0.join("report");
        let e = s.collect_run(&report, ["telemetry.csv"]).unwrap_err();
        assert!(matches!(e, Error::NoHgrm { .. }), "{e:?}");
        let state = s.state_dir();
        std::fs::create_dir_all(&state).unwrap();
        std::fs::write(state.join("wake_error_ns.hgrm"), "h").unwrap();
        std::fs::write(state.join("telemetry.csv"), "t").unwrap();
        std::fs::write(state.join("stats.json"), "{\"ticks\": 7}").unwrap();
        let [telemetry, replay] = s
            .collect_run(&report, ["telemetry.csv", "replay.lfdlog"])
            .unwrap();
        assert_eq!(telemetry, Some(report.join("telemetry.csv")));
        assert_eq!(replay, None);
        assert_eq!(
            std::fs::read(report.join("wake_error_ns.hgrm")).unwrap(),
            b"h"
        );
        assert_eq!(s.read_stats().unwrap()["ticks"], 7);
        std::fs::write(state.join("stats.json"), "{").unwrap();
        let e = s.read_stats().unwrap_err().to_string();
        assert!(e.contains("stats.json") && e.contains("EOF"), "{e}");
    }

    #[test]
    fn the_report_folder_is_created_and_absolute() {
        let dir = TempDir::new("report");
        let d = create_report_dir(Some(&dir.0.join("a/b")), "lfd-demo").unwrap();
        assert!(d.is_absolute() && d.is_dir());
        std::fs::write(dir.0.join("file"), "").unwrap();
        let e = create_report_dir(Some(&dir.0.join("file/x")), "x").unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("creating {}", dir.0.join("file/x").display())),
            "{e}"
        );
    }
}
