//! Errors of model construction and mutation.

use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong while building or mutating an [`crate::ArmModel`].
///
/// Each variant names the URDF source (file path or the name given to
/// [`crate::ArmModel::from_urdf_str`]) and the offending item.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// The URDF file does not exist or cannot be read.
    FileUnreadable {
        /// The path that was tried.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The text is not a URDF that urdf-rs can parse.
    BadXml {
        /// File path or source name.
        source_name: String,
        /// urdf-rs's message.
        message: String,
    },
    /// The links and joints do not form a tree (duplicate names, a joint naming a missing
    /// link, several roots, a link with two parents, a cycle).
    MalformedTree {
        /// File path or source name.
        source_name: String,
        /// What is wrong.
        detail: String,
    },
    /// A joint named in the [`crate::ArmSpec`] is not in the URDF.
    UnknownJoint {
        /// File path or source name.
        source_name: String,
        /// The joint name that was asked for.
        joint: String,
    },
    /// The end frame named in the [`crate::ArmSpec`] is not a link of the URDF.
    UnknownFrame {
        /// File path or source name.
        source_name: String,
        /// The frame (link) name that was asked for.
        frame: String,
    },
    /// The spec's joints are not the moving joints, in order, of the serial path from the
    /// root link to the end frame.
    NotSerialChain {
        /// File path or source name.
        source_name: String,
        /// Which joint breaks the chain and how.
        detail: String,
    },
    /// The number of spec joints differs from the model's compile-time joint count `N`.
    JointCountMismatch {
        /// File path or source name.
        source_name: String,
        /// `N` of `ArmModel<N>`.
        expected: usize,
        /// Number of joints in the spec.
        found: usize,
    },
    /// A joint of a type the model cannot move (or lock at a non-zero value).
    UnsupportedJointType {
        /// File path or source name.
        source_name: String,
        /// The joint.
        joint: String,
        /// Its URDF type, e.g. `floating`.
        joint_type: String,
    },
    /// A joint's axis or origin is not usable (zero or non-finite axis, non-finite pose).
    InvalidJoint {
        /// File path or source name.
        source_name: String,
        /// The joint.
        joint: String,
        /// What is wrong.
        detail: String,
    },
    /// A link's (or merged body's) inertia is not physical.
    InvalidInertia {
        /// File path or source name.
        source_name: String,
        /// The link (or body) whose inertia is wrong.
        link: String,
        /// What is wrong.
        detail: String,
    },
    /// A spec or mutation argument is out of its allowed range.
    InvalidParameter {
        /// The parameter, e.g. `add_payload.mass_kg`.
        name: String,
        /// The offending value, formatted.
        value: String,
        /// The allowed range.
        allowed: String,
    },
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::FileUnreadable { path, message } => {
                write!(f, "cannot read URDF file '{}': {message}", path.display())
            }
            Self::BadXml {
                source_name,
                message,
            } => write!(f, "{source_name}: not a valid URDF: {message}"),
            Self::MalformedTree {
                source_name,
                detail,
            } => write!(
                f,
                "{source_name}: links and joints do not form a tree: {detail}"
            ),
            Self::UnknownJoint { source_name, joint } => {
                write!(f, "{source_name}: no joint named '{joint}'")
            }
            Self::UnknownFrame { source_name, frame } => {
                write!(f, "{source_name}: no link (frame) named '{frame}'")
            }
            Self::NotSerialChain {
                source_name,
                detail,
            } => write!(
                f,
                "{source_name}: joints do not form a serial chain: {detail}"
            ),
            Self::JointCountMismatch {
                source_name,
                expected,
                found,
            } => write!(
                f,
                "{source_name}: the model has {expected} joints but the spec lists {found}"
            ),
            Self::UnsupportedJointType {
                source_name,
                joint,
                joint_type,
            } => write!(
                f,
                "{source_name}: joint '{joint}' has type '{joint_type}', allowed for moving \
                 joints: revolute, continuous, prismatic"
            ),
            Self::InvalidJoint {
                source_name,
                joint,
                detail,
            } => write!(f, "{source_name}: joint '{joint}': {detail}"),
            Self::InvalidInertia {
                source_name,
                link,
                detail,
            } => write!(
                f,
                "{source_name}: link '{link}' has an invalid inertia: {detail}"
            ),
            Self::InvalidParameter {
                name,
                value,
                allowed,
            } => write!(f, "{name} = {value} is invalid, allowed: {allowed}"),
        }
    }
}

impl std::error::Error for ModelError {}
