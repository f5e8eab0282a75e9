//! The daemon's `telemetry.csv` for the configured arm: lfd-stack reads the joint count from
//! the header (`q_0`, `q_1`, …); here it is checked against the arm's, so a stack that ran
//! another arm is reported rather than plotted under the wrong joint names.

use anyhow::{Context as _, bail};
use lfd_stack::{JointTrace, Telemetry};

/// The trace of `t` (one row per recorded tick, `expected_joints` values per field).
pub fn joint_trace(t: &Telemetry, expected_joints: usize) -> anyhow::Result<JointTrace> {
    let joints = t.joint_count();
    if joints != expected_joints {
        bail!(
            "{}: the header has {joints} joints (q_0 …), the configured arm {expected_joints}",
            t.path().display()
        );
    }
    Ok(t.joint_trace()?)
}

/// Reads `path` and its trace (see [`joint_trace`]).
pub fn read_joint_trace(
    path: &std::path::Path,
    expected_joints: usize,
) -> anyhow::Result<JointTrace> {
    let t = Telemetry::read(path).with_context(|| format!("reading {}", path.display()))?;
    joint_trace(&t, expected_joints)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(joints: usize) -> String {
        let mut h = String::from("t_s,tick,state,fault");
        let mut row = String::from("0.5,500,tracking,none");
        for f in ["q", "q_d", "e1", "tau"] {
            for j in 0..joints {
                h.push_str(&format!(",{f}_{j}"));
                row.push_str(&format!(",{}", j as f64 * 0.1));
            }
        }
        format!("{h}\n{row}\n")
    }

    #[test]
    fn reads_any_joint_count_and_refuses_another_arms() {
        for n in [1, 6, 7] {
            let t = Telemetry::parse("t.csv", csv(n)).unwrap();
            let trace = joint_trace(&t, n).unwrap();
            assert_eq!(trace.q[0].len(), n);
            assert_eq!(trace.e1[0][n - 1], (n - 1) as f64 * 0.1);
            assert!(trace.tracking[0]);
            assert_eq!(trace.tick, vec![500]);
        }
        let t = Telemetry::parse("t.csv", csv(6)).unwrap();
        let e = joint_trace(&t, 7).unwrap_err().to_string();
        assert!(e.contains("6 joints") && e.contains("arm 7"), "{e}");
    }
}
