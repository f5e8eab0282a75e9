//! Waiting for a condition: polling with a deadline.

use std::time::{Duration, Instant};

/// The poll interval the stack uses itself (process exits) and suggests to callers.
pub const DEFAULT_POLL: Duration = Duration::from_millis(5);

/// Calls `f` every `poll` until it returns `Some` or `timeout` has passed; `None` on timeout.
///
/// `f` is called at least once, and once more when the deadline is reached (the last sleep is
/// cut short to end at the deadline), so a condition that holds by the deadline is seen.
pub fn wait_for<T>(
    timeout: Duration,
    poll: Duration,
    mut f: impl FnMut() -> Option<T>,
) -> Option<T> {
    try_wait_for(timeout, poll, || Ok::<_, std::convert::Infallible>(f()))
        .unwrap_or_else(|never| match never {})
}

/// Like [`wait_for`] for a fallible condition: the first `Err` ends the wait and is returned.
pub fn try_wait_for<T, E>(
    timeout: Duration,
    poll: Duration,
    mut f: impl FnMut() -> Result<Option<T>, E>,
) -> Result<Option<T>, E> {
    let end = Instant::now() + timeout;
    loop {
        if let Some(v) = f()? {
            return Ok(Some(v));
        }
        let now = Instant::now();
        if now >= end {
            return Ok(None);
        }
        std::thread::sleep(poll.min(end - now));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_deadline_is_honoured_and_the_condition_polled() {
        let start = Instant::now();
        let mut calls = 0;
        let r: Option<()> = wait_for(
            Duration::from_millis(200),
            Duration::from_millis(10),
            || {
                calls += 1;
                None
            },
        );
        let took = start.elapsed();
        assert!(r.is_none());
        assert!(
            took >= Duration::from_millis(200),
            "returned early: {took:?}"
        );
        assert!(took < Duration::from_millis(400), "overran: {took:?}");
        assert!(calls >= 5, "polled {calls} times");
    }

    #[test]
    fn a_value_ends_the_wait_and_a_zero_timeout_still_polls_once() {
        let mut n = 0;
        let r = wait_for(Duration::from_secs(10), Duration::from_millis(1), || {
            n += 1;
            (n == 3).then_some(n)
        });
        assert_eq!(r, Some(3));
        assert_eq!(wait_for(Duration::ZERO, DEFAULT_POLL, || Some(7)), Some(7));
    }

    #[test]
    fn an_error_ends_the_wait() {
        let start = Instant::now();
        let r: Result<Option<()>, &str> =
            try_wait_for(Duration::from_secs(10), DEFAULT_POLL, || Err("gone"));
        assert_eq!(r, Err("gone"));
        assert!(start.elapsed() < Duration::from_secs(1));
    }
}
