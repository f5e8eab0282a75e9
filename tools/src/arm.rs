//! The configured arm for commands that handle joint arrays without knowing the joint count
//! at compile time: messages carry [`lfd_ipc::MAX_JOINTS`] values of which the arm uses the
//! first `joint_count`, telemetry rows carry `joint_count` columns per field.

use anyhow::Context as _;
use lfd_config::{Config, for_joint_count};
use lfd_ipc::{ArmIdentity, ArmMismatch};
use nalgebra::{SVector, Vector3};

/// A command-line mistake (wrong number of values, a missing goal, …): lfdctl exits with
/// status 2, as for a configuration it cannot load.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// The error for a joint count no validated configuration has (lfd-config allows 1 to 7).
pub fn unsupported_joint_count(n: usize) -> anyhow::Error {
    anyhow::anyhow!(
        "robot.joints has {n} joints: lfd runs arms of 1 to {} joints",
        lfd_ipc::MAX_JOINTS
    )
}

/// End-frame kinematics of an `N`-joint model behind a joint-count-free interface.
type PositionFn = Box<dyn Fn(&[f64]) -> Vector3<f64>>;

/// The configured arm: its joint names, identity on the wire, and end-frame position.
pub struct Arm {
    /// Joint names, root to tip.
    pub joint_names: Vec<String>,
    /// What the arm's messages carry (`joint_count`, `arm_names_hash`).
    pub identity: ArmIdentity,
    position: PositionFn,
}

impl Arm {
    /// Loads the model of `config`'s robot.
    pub fn load(config: &Config) -> anyhow::Result<Arm> {
        let n = config.robot.joint_count();
        for_joint_count!(n, load_arm(config), unsupported_joint_count(n))
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joint_names.len()
    }

    /// End-frame position in the URDF root frame, m, for the first
    /// [`joint_count`](Self::joint_count) values of `q_rad` (a message array or a telemetry
    /// row; panics if it is shorter).
    pub fn position_m(&self, q_rad: &[f64]) -> Vector3<f64> {
        (self.position)(q_rad)
    }

    /// Refuses a message from a stack that runs another arm: its joints would be read as
    /// this arm's.
    pub fn check_peer(&self, what: &str, joint_count: u32, names_hash: u64) -> anyhow::Result<()> {
        match self.identity.compare(joint_count, names_hash) {
            ArmMismatch::None => Ok(()),
            m => anyhow::bail!(
                "{what} is for another arm ({}: {joint_count} joints) than the configured one \
                 ({} joints: {}); start the stack with the same --robot and --config",
                m.as_str(),
                self.joint_count(),
                self.joint_names.join(", ")
            ),
        }
    }
}

fn load_arm<const N: usize>(config: &Config) -> anyhow::Result<Arm> {
    let model = config.robot.load_model::<N>(&config.source)?;
    let joint_names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    let identity = ArmIdentity::new(&joint_names).context("robot.joints")?;
    Ok(Arm {
        joint_names,
        identity,
        position: Box::new(move |q| {
            let q = SVector::<f64, N>::from_column_slice(&q[..N]);
            model.fk(&q).translation.vector
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_use_the_first_joint_count_values() {
        let config = Config::load_for(None, Some("ur5")).unwrap();
        let arm = Arm::load(&config).unwrap();
        assert_eq!(arm.joint_count(), 6);
        let neutral = config.robot.neutral_rad.clone().unwrap();
        let mut wire = [9.0; lfd_ipc::MAX_JOINTS];
        wire[..6].copy_from_slice(&neutral);
        // The preset's note: tool0 down at (0.49, 0.11, 0.43).
        let p = arm.position_m(&wire);
        assert!((p - Vector3::new(0.49, 0.11, 0.43)).norm() < 0.01, "{p}");
        assert_eq!(p, arm.position_m(&neutral));
        let id = arm.identity;
        assert!(arm.check_peer("x", id.joint_count, id.names_hash).is_ok());
        let e = arm.check_peer("arm state", 7, id.names_hash).unwrap_err();
        assert!(e.to_string().contains("joint-count"), "{e}");
    }
}
