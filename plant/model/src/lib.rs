//! Serial-arm robot model from a URDF: forward kinematics, Jacobians and rigid-body dynamics
//! (RNEA, CRBA, Coriolis matrix, forward dynamics), allocation-free after construction.
//!
//! [`ArmModel::from_urdf_file`] loads a URDF with urdf-rs and extracts the serial chain of
//! the joints named in an [`ArmSpec`] (a robot preset's, in `config/robots/`). Every other
//! joint is locked, and every link rigidly attached to a moving body is merged into that
//! body's inertia. The per-tick functions work on fixed-size nalgebra types only (`SVector`,
//! `SMatrix`) with 6D spatial algebra in body coordinates, so they never allocate.
//!
//! The dynamics is the rigid-body part of the paper's eq. 22,
//! `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ`, without joint damping or friction (the plant adds
//! those). [`ArmModel::coriolis_matrix`] is built so that `Ṁ − 2C` is skew-symmetric
//! (eq. 23), which the barrier-Lyapunov controller's stability proof relies on.

mod build;
pub mod config;
mod dynamics;
mod error;
mod kinematics;
mod mutate;
mod spatial;
mod spec;
mod trig;

pub use config::RobotSection;
pub use error::ModelError;
/// The nalgebra this crate's API is written in (so users need not pin the same version).
pub use nalgebra;
pub use spec::ArmSpec;

/// The most moving joints an arm lfd runs may have (lfd-vocab's, where the wire contract and
/// the configuration read it too).
pub use lfd_vocab::MAX_JOINTS;

use nalgebra::{Matrix3, Vector3};
use std::path::Path;

use spatial::{FactoredInertia, RigidInertia, Xform};

/// How a moving joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation with position limits.
    Revolute,
    /// Rotation without position limits (limits are ±∞).
    Continuous,
    /// Translation along the axis (the "_rad" quantities of [`JointInfo`] are then metres).
    Prismatic,
}

/// Static description of one moving joint, from the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Lower position limit (rad; m for prismatic); −∞ for continuous joints.
    pub lower_rad: f64,
    /// Upper position limit (rad; m for prismatic); +∞ for continuous joints.
    pub upper_rad: f64,
    /// Effort limit from the URDF (N·m; N for prismatic).
    pub effort_nm: f64,
    /// Velocity limit from the URDF (rad/s; m/s for prismatic).
    pub velocity_rad_s: f64,
    /// Viscous damping from `<dynamics damping>` (N·m·s/rad), 0 if absent.
    pub damping_nms_per_rad: f64,
    /// Coulomb friction from `<dynamics friction>` (N·m), 0 if absent.
    pub friction_nm: f64,
    /// Unit joint axis in the joint (child link) frame.
    pub axis: Vector3<f64>,
}

/// Axis of a joint specialised for cheap rotation products (Baxter's axes are all +z).
#[derive(Debug, Clone, Copy, PartialEq)]
enum AxisKind {
    PosX,
    PosY,
    PosZ,
    General,
}

/// Precomputed geometry of one moving joint: its origin in the parent body frame
/// (locked joints and fixed links in between already folded in) and its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct JointFrame {
    /// Orientation of the joint frame at q = 0 in the parent body frame.
    origin_e: Matrix3<f64>,
    /// Position of the joint frame origin in the parent body frame.
    origin_r: Vector3<f64>,
    /// Unit axis in the joint frame.
    axis: Vector3<f64>,
    axis_kind: AxisKind,
    prismatic: bool,
    /// `origin_e · [axis]×` and `origin_e · [axis]×²` (Rodrigues terms for general axes).
    e_k: Matrix3<f64>,
    e_k2: Matrix3<f64>,
    /// `origin_e · axis` (prismatic translation direction in the parent frame).
    e_axis: Vector3<f64>,
}

impl JointFrame {
    /// Parent→child transform at joint value `q`.
    #[inline(always)]
    fn xform(&self, q: f64) -> Xform {
        let (s, c) = trig::sin_cos(q);
        self.xform_sin_cos(q, s, c)
    }

    /// Parent→child transform at joint value `q` with `s`, `c` = sin q, cos q.
    #[inline(always)]
    fn xform_sin_cos(&self, q: f64, s: f64, c: f64) -> Xform {
        if self.prismatic {
            return Xform {
                e: self.origin_e,
                r: self.origin_r + self.e_axis * q,
            };
        }
        let r0 = &self.origin_e;
        let e = match self.axis_kind {
            AxisKind::PosZ => {
                let c0 = r0.column(0);
                let c1 = r0.column(1);
                Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, r0.column(2).into()])
            }
            AxisKind::PosX => {
                let c1 = r0.column(1);
                let c2 = r0.column(2);
                Matrix3::from_columns(&[r0.column(0).into(), c1 * c + c2 * s, c2 * c - c1 * s])
            }
            AxisKind::PosY => {
                let c0 = r0.column(0);
                let c2 = r0.column(2);
                Matrix3::from_columns(&[c0 * c - c2 * s, r0.column(1).into(), c0 * s + c2 * c])
            }
            AxisKind::General => r0 + self.e_k * s + self.e_k2 * (1.0 - c),
        };
        Xform {
            e,
            r: self.origin_r,
        }
    }
}

/// A fixed-base serial arm with `N` moving joints.
///
/// Construct with [`ArmModel::from_urdf_file`]; afterwards every kinematics and dynamics
/// function is allocation-free.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel<const N: usize> {
    joints: [JointInfo; N],
    frames: [JointFrame; N],
    /// Merged rigid-body inertia of each moving body in its own (joint child) frame.
    bodies: [RigidInertia; N],
    /// `bodies` factored for the CRBA, which re-expresses them in the tip frame (kept in
    /// step by [`ArmModel::set_body`]).
    factored: [FactoredInertia; N],
    /// The end frame in the last body's frame.
    end: Xform,
    gravity_mps2: Vector3<f64>,
    source_name: String,
    root_frame: String,
    end_frame: String,
    /// URDF links merged into each moving body.
    body_links: [Vec<String>; N],
    /// Every URDF link's frame, in URDF order.
    links: Vec<LinkFrame>,
}

/// Where one URDF link sits: in the frame of the moving body it was merged into, or fixed to
/// the root (links attached to no moving joint, e.g. the other arm of a locked pair).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkFrame {
    /// URDF link name.
    pub name: String,
    /// The parent link of the URDF joint whose child this link is (`None` for the root).
    pub parent: Option<String>,
    /// The moving body (chain index) it moves with, `None` when fixed to the root.
    pub body: Option<usize>,
    /// The link frame in that body's frame (the root frame when `body` is `None`).
    pub in_body: nalgebra::Isometry3<f64>,
}

impl<const N: usize> ArmModel<N> {
    /// Loads the arm selected by `spec` from a URDF file.
    pub fn from_urdf_file(path: &Path, spec: &ArmSpec) -> Result<Self, ModelError> {
        let xml = std::fs::read_to_string(path).map_err(|e| ModelError::FileUnreadable {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&xml, spec, &path.display().to_string())
    }

    /// Loads the arm selected by `spec` from URDF text; `source_name` names it in errors.
    pub fn from_urdf_str(xml: &str, spec: &ArmSpec, source_name: &str) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| ModelError::BadXml {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        build::build(&robot, spec, source_name)
    }

    /// The moving joints in chain order.
    pub fn joints(&self) -> &[JointInfo; N] {
        &self.joints
    }

    /// Mass of moving body `i` (the child of joint `i` with every link merged into it), kg.
    /// Returns 0 for an index out of range.
    pub fn body_mass_kg(&self, i: usize) -> f64 {
        self.bodies.get(i).map_or(0.0, |b| b.m)
    }

    /// Centre of mass of moving body `i` in its own frame (m); zero for an index out of range.
    pub fn body_com_m(&self, i: usize) -> Vector3<f64> {
        self.bodies
            .get(i)
            .map_or_else(Vector3::zeros, RigidInertia::com)
    }

    /// Rotational inertia of moving body `i` about its centre of mass, in its frame (kg·m²).
    pub fn body_inertia_about_com(&self, i: usize) -> Matrix3<f64> {
        self.bodies
            .get(i)
            .map_or_else(Matrix3::zeros, RigidInertia::inertia_about_com)
    }

    /// URDF links merged into moving body `i` (empty for an index out of range).
    pub fn body_links(&self, i: usize) -> &[String] {
        self.body_links.get(i).map_or(&[], Vec::as_slice)
    }

    /// Every URDF link with its place on the arm, in URDF order ([`ArmModel::link_poses`]).
    pub fn links(&self) -> &[LinkFrame] {
        &self.links
    }

    /// Sum of the moving bodies' masses, kg.
    pub fn total_moving_mass_kg(&self) -> f64 {
        self.bodies.iter().map(|b| b.m).sum()
    }

    /// Gravity in the root frame, m/s².
    pub fn gravity_mps2(&self) -> Vector3<f64> {
        self.gravity_mps2
    }

    /// Name of the URDF root link (the frame of [`ArmModel::fk`] and the Jacobians).
    pub fn root_frame(&self) -> &str {
        &self.root_frame
    }

    /// Name of the end frame.
    pub fn end_frame(&self) -> &str {
        &self.end_frame
    }

    /// File path or source name the model was built from.
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// Replaces moving body `i`'s inertia (body frame), keeping its factored form in step.
    fn set_body(&mut self, i: usize, inertia: RigidInertia) {
        self.bodies[i] = inertia;
        self.factored[i] = FactoredInertia::new(&inertia);
    }

    /// Joint transforms at configuration `q`.
    #[inline(always)]
    fn xforms(&self, q: &nalgebra::SVector<f64, N>) -> [Xform; N] {
        let (s, c) = trig::sin_cos_array(&(*q).into());
        let mut x = [Xform::IDENTITY; N];
        for i in 0..N {
            x[i] = self.frames[i].xform_sin_cos(q[i], s[i], c[i]);
        }
        x
    }
}
