//! The loop clock: absolute deadlines on CLOCK_MONOTONIC.

use std::hint::spin_loop;

/// How a loop waits for its next deadline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitStrategy {
    /// Absolute `clock_nanosleep` only: cheapest, wake-up error as the kernel gives it.
    Sleep,
    /// Sleep until `spin_window_ns` before the deadline, then spin: µs wake-up error for a
    /// fraction of a core.
    Hybrid {
        /// How long before the deadline the thread wakes to spin.
        spin_window_ns: u64,
    },
    /// Spin all the time: one core fully used, the smallest error.
    Spin,
}

impl WaitStrategy {
    /// The name used in config files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            WaitStrategy::Sleep => "sleep",
            WaitStrategy::Hybrid { .. } => "hybrid",
            WaitStrategy::Spin => "spin",
        }
    }
}

/// Nanoseconds on CLOCK_MONOTONIC (the clock every lfd timestamp uses).
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns`, resuming after signals.
#[inline]
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
        // TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        // EINTR: a signal (SIGTERM) arrived; the caller checks its stop flag after the tick.
        if rc != libc::EINTR {
            return;
        }
    }
}

/// How a wait for a deadline ended: two different measures, one for each part of the wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Woke {
    /// When the wait returned, ns: the start of the work the deadline begins (with `Hybrid`,
    /// the end of the spin). `start_ns` − deadline is the tick's start error.
    pub start_ns: u64,
    /// How late the wait's `clock_nanosleep` returned against the time it asked for (the
    /// deadline with `Sleep`, the deadline − the spin window with `Hybrid`), ns: the kernel's
    /// wake-up latency, the quantity cyclictest measures. `None` when the wait did not sleep
    /// (`Spin`, or a hybrid wait that began inside its window).
    pub sleep_wake_error_ns: Option<u64>,
}

/// Waits until `deadline_ns` with `strategy` and returns the time it woke.
#[inline]
pub fn wait_until(strategy: WaitStrategy, deadline_ns: u64) -> u64 {
    wait_until_warming(strategy, deadline_ns, || {}).start_ns
}

/// Sleeps until `until_ns`; returns when it woke and how late.
#[inline]
fn sleep_measured(until_ns: u64) -> (u64, u64) {
    sleep_until_ns(until_ns);
    let woke = monotonic_ns();
    (woke, woke.saturating_sub(until_ns))
}

/// Waits until `deadline_ns` with `strategy`, with `warm` run once when a
/// [`WaitStrategy::Hybrid`] wait wakes into its spin window (before spinning the rest of it),
/// so the work the deadline starts finds its data and code in the caches. `Sleep` and `Spin`
/// never call it; neither does a hybrid wait that wakes too late for a window.
#[inline]
pub fn wait_until_warming(strategy: WaitStrategy, deadline_ns: u64, warm: impl FnOnce()) -> Woke {
    match strategy {
        WaitStrategy::Sleep => {
            let (woke, late) = sleep_measured(deadline_ns);
            Woke {
                start_ns: woke,
                sleep_wake_error_ns: Some(late),
            }
        }
        WaitStrategy::Hybrid { spin_window_ns } => {
            let wake = deadline_ns.saturating_sub(spin_window_ns);
            let mut now = monotonic_ns();
            let mut sleep_wake_error_ns = None;
            if now < wake {
                let (woke, late) = sleep_measured(wake);
                (now, sleep_wake_error_ns) = (woke, Some(late));
            }
            if now < deadline_ns {
                warm();
            }
            spin_until(deadline_ns);
            Woke {
                start_ns: monotonic_ns(),
                sleep_wake_error_ns,
            }
        }
        WaitStrategy::Spin => {
            spin_until(deadline_ns);
            Woke {
                start_ns: monotonic_ns(),
                sleep_wake_error_ns: None,
            }
        }
    }
}

#[inline]
fn spin_until(deadline_ns: u64) {
    while monotonic_ns() < deadline_ns {
        spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_never_goes_back() {
        let mut last = monotonic_ns();
        for _ in 0..10_000 {
            let now = monotonic_ns();
            assert!(now >= last);
            last = now;
        }
    }

    #[test]
    fn every_strategy_wakes_at_or_after_the_deadline() {
        for s in [
            WaitStrategy::Sleep,
            WaitStrategy::Hybrid {
                spin_window_ns: 200_000,
            },
            WaitStrategy::Spin,
        ] {
            let deadline = monotonic_ns() + 2_000_000;
            let woke = wait_until(s, deadline);
            assert!(
                woke >= deadline,
                "{} woke {} ns early",
                s.name(),
                deadline - woke
            );
        }
    }

    #[test]
    fn the_hybrid_wait_warms_once_inside_its_window_and_still_wakes_on_time() {
        let window_ns = 200_000;
        let mut warmed = 0;
        // A loaded test host may oversleep a window now and then: then nothing is warmed.
        for _ in 0..20 {
            let deadline = monotonic_ns() + 1_000_000;
            let mut warmed_at = None;
            let woke = wait_until_warming(
                WaitStrategy::Hybrid {
                    spin_window_ns: window_ns,
                },
                deadline,
                || warmed_at = Some(monotonic_ns()),
            );
            assert!(woke.start_ns >= deadline);
            if let Some(at) = warmed_at {
                assert!(
                    at >= deadline - window_ns && at < deadline,
                    "warmed outside the window"
                );
                warmed += 1;
            }
        }
        assert!(warmed > 0, "never warmed in 20 windows");
        for s in [WaitStrategy::Sleep, WaitStrategy::Spin] {
            let mut called = false;
            wait_until_warming(s, monotonic_ns() + 100_000, || called = true);
            assert!(!called, "{} does not warm", s.name());
        }
    }

    #[test]
    fn the_sleep_is_measured_apart_from_the_tick_start() {
        let window_ns = 300_000;
        let hybrid = WaitStrategy::Hybrid {
            spin_window_ns: window_ns,
        };
        let deadline = monotonic_ns() + 2_000_000;
        let woke = wait_until_warming(hybrid, deadline, || {});
        assert!(woke.start_ns >= deadline);
        let late = woke
            .sleep_wake_error_ns
            .expect("a hybrid wait begun early sleeps");
        // The sleep returned `late` after deadline - window, before the tick's start.
        assert!(deadline - window_ns + late <= woke.start_ns, "{woke:?}");
        let deadline = monotonic_ns() + 1_000_000;
        let woke = wait_until_warming(WaitStrategy::Sleep, deadline, || {});
        let late = woke.sleep_wake_error_ns.expect("a sleep wait sleeps");
        assert_eq!(woke.start_ns, deadline + late);
        let woke = wait_until_warming(WaitStrategy::Spin, monotonic_ns() + 100_000, || {});
        assert_eq!(woke.sleep_wake_error_ns, None, "a spin never sleeps");
        // Begun inside its window, a hybrid wait only spins.
        let woke = wait_until_warming(hybrid, monotonic_ns() + window_ns / 2, || {});
        assert_eq!(woke.sleep_wake_error_ns, None);
    }

    #[test]
    fn past_deadline_returns_at_once() {
        let now = monotonic_ns();
        let woke = wait_until(WaitStrategy::Sleep, now.saturating_sub(1_000_000));
        assert!(woke >= now);
    }
}
