//! The configured arm for commands that handle joint arrays without knowing the joint count
//! at compile time: messages carry [`lfd_ipc::MAX_JOINTS`] values of which the arm uses the
//! first `joint_count`, telemetry rows carry `joint_count` columns per field.

use anyhow::Context as _;
use lfd_config::{Config, for_joint_count};
use lfd_ipc::{ArmIdentity, ArmMismatch};
use lfd_model::RobotSection;
use nalgebra::{Isometry3, SVector, Vector3};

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

/// `N` comma-separated finite numbers.
pub fn parse_n<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let cells: Vec<&str> = s.split(',').collect();
    if cells.len() != N {
        return Err(format!(
            "`{s}`: expected {N} comma-separated numbers, found {}",
            cells.len()
        ));
    }
    let mut out = [0.0; N];
    for (o, c) in out.iter_mut().zip(&cells) {
        *o = c
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{}` in `{s}` is not a finite number", c.trim()))?;
    }
    Ok(out)
}

/// A finite number > 0.
pub fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}`: expected a finite number > 0")),
    }
}

/// An orientation given as roll, pitch, yaw (rad, extrinsic X-Y-Z about the base frame's axes)
/// or as a unit quaternion w, x, y, z (refused, not normalized, unless within 1e-3 of unit);
/// `quat_flag` names the quaternion's option in the error.
pub fn orientation_arg(
    quat_flag: &str,
    rpy: Option<[f64; 3]>,
    quat: Option<[f64; 4]>,
) -> anyhow::Result<Option<nalgebra::UnitQuaternion<f64>>> {
    if let Some([r, p, y]) = rpy {
        return Ok(Some(nalgebra::UnitQuaternion::from_euler_angles(r, p, y)));
    }
    match quat {
        Some(q) => lfd_motion::quaternion::quaternion_from_wxyz(q)
            .map(Some)
            .map_err(|e| UsageError(format!("{quat_flag} {q:?}: {e}")).into()),
        None => Ok(None),
    }
}

/// The error for a joint count no validated configuration has (lfd-config allows 1 to 7).
pub fn unsupported_joint_count(n: usize) -> anyhow::Error {
    anyhow::anyhow!(
        "robot.joints has {n} joints: lfd runs arms of 1 to {} joints",
        lfd_ipc::MAX_JOINTS
    )
}

/// End-frame kinematics of an `N`-joint model behind a joint-count-free interface.
type PoseFn = Box<dyn Fn(&[f64]) -> Isometry3<f64>>;

/// The configured arm: its joint names, identity on the wire, and end-frame pose.
pub struct Arm {
    /// Joint names, root to tip.
    pub joint_names: Vec<String>,
    /// What the arm's messages carry (`joint_count`, `arm_names_hash`).
    pub identity: ArmIdentity,
    pose: PoseFn,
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
        (self.pose)(q_rad).translation.vector
    }

    /// End-frame pose in the URDF root frame for the first
    /// [`joint_count`](Self::joint_count) values of `q_rad` (panics if it is shorter).
    pub fn pose(&self, q_rad: &[f64]) -> Isometry3<f64> {
        (self.pose)(q_rad)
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
        pose: Box::new(move |q| model.fk(&SVector::<f64, N>::from_column_slice(&q[..N]))),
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
