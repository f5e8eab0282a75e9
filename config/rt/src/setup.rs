//! Scheduling set-up before a loop is armed: memory locking, SCHED_FIFO, CPU pinning — and
//! keeping a process's other threads off the loop's CPU ([`avoid_cpu`]).
//!
//! Each step is applied when the process is permitted to, and reported as one clear warning
//! when it is not (an unprivileged developer run still works, with worse latency).

/// What to ask of the kernel before arming.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RealtimeSetup {
    /// CPU to pin the calling thread to.
    pub cpu: Option<usize>,
    /// SCHED_FIFO priority (1–99) for the calling thread.
    pub priority: Option<i32>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`: no page faults after arming.
    pub lock_memory: bool,
}

/// What the set-up achieved.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SetupReport {
    /// Memory is locked.
    pub memory_locked: bool,
    /// The SCHED_FIFO priority in force, if any.
    pub fifo_priority: Option<i32>,
    /// The CPU the thread is pinned to, if any.
    pub pinned_cpu: Option<usize>,
    /// One line per step that was asked for and not granted.
    pub warnings: Vec<String>,
}

impl RealtimeSetup {
    /// Nothing asked: for tests and tools.
    pub const NONE: RealtimeSetup = RealtimeSetup {
        cpu: None,
        priority: None,
        lock_memory: false,
    };

    /// Applies the set-up to the calling thread (and, for memory, the process).
    pub fn apply(&self) -> SetupReport {
        let mut report = SetupReport::default();
        if self.lock_memory {
            // SAFETY: mlockall takes flags only; failure is reported through errno.
            let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
            if rc == 0 {
                report.memory_locked = true;
            } else {
                report.warnings.push(format!(
                    "mlockall failed ({}); page faults may stall the loop (raise LimitMEMLOCK or run with CAP_IPC_LOCK)",
                    std::io::Error::last_os_error()
                ));
            }
        }
        if let Some(cpu) = self.cpu {
            let available = core_affinity::get_core_ids().unwrap_or_default();
            match available.iter().find(|c| c.id == cpu) {
                Some(core) if core_affinity::set_for_current(*core) => {
                    report.pinned_cpu = Some(cpu)
                }
                Some(_) => report.warnings.push(format!(
                    "pinning to CPU {cpu} was refused; the loop may migrate"
                )),
                None => report.warnings.push(format!(
                    "CPU {cpu} is not available to this process ({} CPUs are); not pinned",
                    available.len()
                )),
            }
        }
        if let Some(priority) = self.priority {
            let param = libc::sched_param {
                sched_priority: priority,
            };
            // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
            let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
            if rc == 0 {
                report.fifo_priority = Some(priority);
            } else {
                report.warnings.push(format!(
                    "SCHED_FIFO priority {priority} was refused ({}); running SCHED_OTHER (raise LimitRTPRIO or run with CAP_SYS_NICE)",
                    std::io::Error::last_os_error()
                ));
            }
        }
        report
    }
}

/// Takes `cpu` (a real-time loop's) out of the CPUs the calling thread may run on, so the
/// process's other threads — lfdd's supervisor with its disk writes and system calls — never
/// share the loop's CPU. A thread spawned afterwards inherits it. Returns the CPUs left, or
/// `None` when `cpu` is the only one allowed (then nothing changes).
pub fn avoid_cpu(cpu: usize) -> std::io::Result<Option<Vec<usize>>> {
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: a zeroed cpu_set_t is a valid empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a valid, writable cpu_set_t of `size` bytes; pid 0 is this thread.
    if unsafe { libc::sched_getaffinity(0, size, &mut set) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    let cpus = |set: &libc::cpu_set_t| -> Vec<usize> {
        (0..libc::CPU_SETSIZE as usize)
            // SAFETY: `c` is below CPU_SETSIZE, the set's capacity.
            .filter(|&c| unsafe { libc::CPU_ISSET(c, set) })
            .collect()
    };
    let others: Vec<usize> = cpus(&set).into_iter().filter(|&c| c != cpu).collect();
    if others.is_empty() {
        return Ok(None);
    }
    if cpu < libc::CPU_SETSIZE as usize {
        // SAFETY: `cpu` is below CPU_SETSIZE.
        unsafe { libc::CPU_CLR(cpu, &mut set) };
    }
    // SAFETY: `set` is a valid cpu_set_t of `size` bytes with at least one CPU in it.
    if unsafe { libc::sched_setaffinity(0, size, &set) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(Some(others))
}

impl SetupReport {
    /// One line for logs and status.
    pub fn summary(&self) -> String {
        format!(
            "memory locked: {}, SCHED_FIFO: {}, CPU: {}",
            self.memory_locked,
            self.fifo_priority
                .map_or("no".to_owned(), |p| p.to_string()),
            self.pinned_cpu
                .map_or("not pinned".to_owned(), |c| c.to_string()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_asked_nothing_warned() {
        let r = RealtimeSetup::NONE.apply();
        assert!(r.warnings.is_empty());
        assert_eq!(r.fifo_priority, None);
    }

    #[test]
    fn a_thread_that_avoids_a_cpu_never_runs_on_it() {
        std::thread::spawn(|| {
            // SAFETY: sched_getcpu has no preconditions.
            let first = unsafe { libc::sched_getcpu() } as usize;
            match avoid_cpu(first).unwrap() {
                None => assert_eq!(core_affinity::get_core_ids().map(|c| c.len()), Some(1)),
                Some(left) => {
                    assert!(!left.contains(&first) && !left.is_empty());
                    for _ in 0..100 {
                        std::thread::yield_now();
                        // SAFETY: as above.
                        assert_ne!(unsafe { libc::sched_getcpu() } as usize, first);
                    }
                }
            }
        })
        .join()
        .unwrap();
    }

    #[test]
    fn unavailable_cpu_is_a_warning_not_a_failure() {
        let r = RealtimeSetup {
            cpu: Some(1000),
            ..RealtimeSetup::NONE
        }
        .apply();
        assert_eq!(r.pinned_cpu, None);
        assert_eq!(r.warnings.len(), 1);
        assert!(r.warnings[0].contains("CPU 1000"));
    }
}
