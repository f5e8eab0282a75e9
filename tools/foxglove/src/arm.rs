//! The configured arm as the recorder needs it: every URDF link's pose from lfd-model's
//! forward kinematics, the URDF text, and the arm's identity on the wire.

use std::borrow::Cow;

use anyhow::Context as _;
use lfd_config::{Config, UrdfSource, for_joint_count};
use lfd_ipc::{ArmIdentity, ArmMismatch};
use lfd_model::RobotSection;
use nalgebra::{Isometry3, SVector};

/// Link poses of an `N`-joint model behind a joint-count-free interface.
type LinkPosesFn = Box<dyn Fn(&[f64], &mut Vec<Isometry3<f64>>)>;

/// One URDF link and the link it hangs from.
#[derive(Debug, Clone)]
pub struct Link {
    /// URDF link name (the frame id in the recording).
    pub name: String,
    /// Its parent link (`None` for the root).
    pub parent: Option<usize>,
}

/// The arm being recorded.
pub struct RecordedArm {
    /// Joint names, root to tip.
    pub joint_names: Vec<String>,
    /// What the arm's messages carry.
    pub identity: ArmIdentity,
    /// Every URDF link, in URDF order.
    pub links: Vec<Link>,
    /// The chain's moving bodies as indices into `links`, root to tip, then the end frame:
    /// the arm's skeleton.
    pub chain: Vec<usize>,
    /// The URDF root frame.
    pub root_frame: String,
    /// The URDF text.
    pub urdf: Cow<'static, str>,
    /// Where the URDF came from (`builtin:baxter` or a path).
    pub urdf_source: String,
    link_poses: LinkPosesFn,
}

impl RecordedArm {
    /// Loads the model of `config`'s robot.
    pub fn load(config: &Config) -> anyhow::Result<RecordedArm> {
        let n = config.robot.joint_count();
        for_joint_count!(
            n,
            load_arm(config),
            anyhow::anyhow!("robot.joints has {n} joints: lfd runs arms of 1 to 7 joints")
        )
    }

    /// Every link's pose in the root frame (`links` order) for the first joint-count values
    /// of `q_rad` (a message array).
    pub fn link_poses(&self, q_rad: &[f64], out: &mut Vec<Isometry3<f64>>) {
        (self.link_poses)(q_rad, out);
    }

    /// Refuses messages of another arm: their joints would be read as this arm's.
    pub fn check_peer(&self, what: &str, joint_count: u32, names_hash: u64) -> anyhow::Result<()> {
        match self.identity.compare(joint_count, names_hash) {
            ArmMismatch::None => Ok(()),
            m => anyhow::bail!(
                "{what} is for another arm ({}: {joint_count} joints) than the configured one \
                 ({} joints: {}); record with the stack's --robot and --config",
                m.as_str(),
                self.joint_names.len(),
                self.joint_names.join(", ")
            ),
        }
    }
}

fn load_arm<const N: usize>(config: &Config) -> anyhow::Result<RecordedArm> {
    let model = config.robot.load_model::<N>(&config.source)?;
    let joint_names: Vec<String> = model.joints().iter().map(|j| j.name.clone()).collect();
    let identity = ArmIdentity::new(&joint_names).context("robot.joints")?;
    let index = |name: &str| model.links().iter().position(|l| l.name == name);
    let links: Vec<Link> = model
        .links()
        .iter()
        .map(|l| Link {
            name: l.name.clone(),
            parent: l.parent.as_deref().and_then(index),
        })
        .collect();
    // Each moving body's frame is the child link of its joint: the first link of that body
    // whose parent is on another body (or the root).
    let mut chain: Vec<usize> = (0..N)
        .filter_map(|i| {
            model.links().iter().position(|l| {
                l.body == Some(i)
                    && l.parent
                        .as_deref()
                        .and_then(index)
                        .is_none_or(|p| model.links()[p].body != Some(i))
            })
        })
        .collect();
    chain.extend(index(model.end_frame()));
    let urdf = match &config.robot.urdf {
        UrdfSource::Builtin(name) => Cow::Borrowed(
            lfd_config::preset::builtin_urdf(name)
                .with_context(|| format!("robot.urdf: no built-in URDF '{name}'"))?,
        ),
        UrdfSource::File(p) => Cow::Owned(
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
        ),
    };
    Ok(RecordedArm {
        joint_names,
        identity,
        links,
        chain,
        root_frame: model.root_frame().to_owned(),
        urdf,
        urdf_source: config.robot.urdf.to_string(),
        link_poses: Box::new(move |q, out| {
            model.link_poses(&SVector::<f64, N>::from_column_slice(&q[..N]), out)
        }),
    })
}
