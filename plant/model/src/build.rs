//! URDF → [`ArmModel`]: tree checks, the serial chain root → end frame, locked joints folded
//! into the joint origins, links merged into their moving bodies.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{JointType, Robot};

use crate::spatial::{FactoredInertia, RigidInertia, Xform};
use crate::{
    ArmModel, ArmSpec, AxisKind, JointFrame, JointInfo, JointKind, LinkFrame, ModelError,
    error::ModelError as E,
};

/// The link/joint tree of a URDF, indexed.
struct Tree<'a> {
    /// Link name → index into `robot.links`.
    links: HashMap<&'a str, usize>,
    /// Joint name → index into `robot.joints`.
    joints: HashMap<&'a str, usize>,
    /// For each link, the joint whose child it is (None for the root).
    parent_joint: Vec<Option<usize>>,
    /// For each joint, the index of its parent link.
    joint_parent_link: Vec<usize>,
    root: usize,
}

fn malformed(src: &str, detail: String) -> ModelError {
    E::MalformedTree {
        source_name: src.to_string(),
        detail,
    }
}

fn joint_type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

impl<'a> Tree<'a> {
    fn new(robot: &'a Robot, src: &str) -> Result<Self, ModelError> {
        let mut links = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if links.insert(l.name.as_str(), i).is_some() {
                return Err(malformed(
                    src,
                    format!("link '{}' is defined twice", l.name),
                ));
            }
        }
        let mut joints = HashMap::new();
        let mut parent_joint = vec![None; robot.links.len()];
        let mut joint_parent_link = Vec::with_capacity(robot.joints.len());
        for (i, j) in robot.joints.iter().enumerate() {
            if joints.insert(j.name.as_str(), i).is_some() {
                return Err(malformed(
                    src,
                    format!("joint '{}' is defined twice", j.name),
                ));
            }
            let lookup = |name: &str, role: &str| {
                links.get(name).copied().ok_or_else(|| {
                    malformed(
                        src,
                        format!("joint '{}' names a missing {role} link '{name}'", j.name),
                    )
                })
            };
            let parent = lookup(&j.parent.link, "parent")?;
            let child = lookup(&j.child.link, "child")?;
            if let Some(other) = parent_joint[child] {
                let other: &urdf_rs::Joint = &robot.joints[other];
                return Err(malformed(
                    src,
                    format!(
                        "link '{}' is the child of two joints, '{}' and '{}'",
                        j.child.link, other.name, j.name
                    ),
                ));
            }
            parent_joint[child] = Some(i);
            joint_parent_link.push(parent);
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(malformed(
                    src,
                    "no root link (the joints form a cycle)".into(),
                ));
            }
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(malformed(
                    src,
                    format!("several root links: {}", names.join(", ")),
                ));
            }
        };
        let tree = Self {
            links,
            joints,
            parent_joint,
            joint_parent_link,
            root,
        };
        // With one root and at most one parent per link, a link that cannot reach the root
        // within `links.len()` steps sits on a cycle.
        for l in 0..robot.links.len() {
            let mut cur = l;
            let mut steps = 0;
            while let Some(j) = tree.parent_joint[cur] {
                cur = tree.joint_parent_link[j];
                steps += 1;
                if steps > robot.links.len() {
                    return Err(malformed(
                        src,
                        format!("link '{}' is on a cycle of joints", robot.links[l].name),
                    ));
                }
            }
        }
        Ok(tree)
    }

    /// Index of the joint called `name`.
    fn joint_index(&self, name: &str, src: &str) -> Result<usize, ModelError> {
        self.joints
            .get(name)
            .copied()
            .ok_or_else(|| E::UnknownJoint {
                source_name: src.to_string(),
                joint: name.to_string(),
            })
    }

    /// Joints from the root to `link`, root first.
    fn path_to(&self, link: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut cur = link;
        while let Some(j) = self.parent_joint[cur] {
            path.push(j);
            cur = self.joint_parent_link[j];
        }
        path.reverse();
        path
    }
}

fn pose_to_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    // URDF rpy: fixed-axis X, then Y, then Z, i.e. R = Rz(yaw)·Ry(pitch)·Rx(roll).
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

fn pose_is_finite(pose: &urdf_rs::Pose) -> bool {
    pose.xyz
        .0
        .iter()
        .chain(pose.rpy.0.iter())
        .all(|v| v.is_finite())
}

/// Unit axis of a revolute/continuous/prismatic joint.
fn unit_axis(j: &urdf_rs::Joint, src: &str) -> Result<Vector3<f64>, ModelError> {
    let a = Vector3::from(j.axis.xyz.0);
    let n = a.norm();
    if !n.is_finite() || n < 1e-9 {
        return Err(E::InvalidJoint {
            source_name: src.to_string(),
            joint: j.name.clone(),
            detail: format!("axis {:?} is not a finite non-zero vector", j.axis.xyz.0),
        });
    }
    Ok(a / n)
}

/// Transform parent link → child link of a joint held at `value`.
fn locked_transform(
    j: &urdf_rs::Joint,
    value: f64,
    src: &str,
) -> Result<Isometry3<f64>, ModelError> {
    if !pose_is_finite(&j.origin) {
        return Err(E::InvalidJoint {
            source_name: src.to_string(),
            joint: j.name.clone(),
            detail: "origin xyz/rpy is not finite".into(),
        });
    }
    let origin = pose_to_isometry(&j.origin);
    let motion = match j.joint_type {
        JointType::Revolute | JointType::Continuous => {
            let axis = Unit::new_unchecked(unit_axis(j, src)?);
            Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&axis, value),
            )
        }
        JointType::Prismatic => {
            let axis = unit_axis(j, src)?;
            Isometry3::from_parts(Translation3::from(axis * value), UnitQuaternion::identity())
        }
        // Locked at zero these add nothing; other values have no single-number meaning.
        JointType::Fixed | JointType::Floating | JointType::Planar | JointType::Spherical => {
            if value != 0.0 {
                return Err(E::UnsupportedJointType {
                    source_name: src.to_string(),
                    joint: j.name.clone(),
                    joint_type: format!("{} (locked at {value})", joint_type_name(&j.joint_type)),
                });
            }
            Isometry3::identity()
        }
    };
    Ok(origin * motion)
}

/// Checks one link's URDF inertial and returns it in the link frame.
fn link_inertia(link: &urdf_rs::Link, src: &str) -> Result<RigidInertia, ModelError> {
    let inertial = &link.inertial;
    let bad = |detail: String| E::InvalidInertia {
        source_name: src.to_string(),
        link: link.name.clone(),
        detail,
    };
    let m = inertial.mass.value;
    if !m.is_finite() || m < 0.0 {
        return Err(bad(format!("mass {m} kg, allowed: finite and >= 0")));
    }
    let i = &inertial.inertia;
    let vals = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(bad(format!("inertia {vals:?} is not finite")));
    }
    if !pose_is_finite(&inertial.origin) {
        return Err(bad("inertial origin is not finite".into()));
    }
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let eig = tensor.symmetric_eigenvalues();
    let tol = 1e-12 + 1e-9 * tensor.trace().abs();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a < -tol || b < -tol || c < -tol {
        return Err(bad(format!(
            "principal moments {a:.3e}, {b:.3e}, {c:.3e} kg·m², allowed: >= 0"
        )));
    }
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(bad(format!(
            "principal moments {a:.3e}, {b:.3e}, {c:.3e} kg·m² violate the triangle inequality"
        )));
    }
    let origin = pose_to_isometry(&inertial.origin);
    let rot = origin.rotation.to_rotation_matrix().into_inner();
    Ok(RigidInertia::from_com(
        m,
        &origin.translation.vector,
        &(rot * tensor * rot.transpose()),
    ))
}

fn isometry_to_xform(iso: &Isometry3<f64>) -> Xform {
    Xform {
        e: iso.rotation.to_rotation_matrix().into_inner(),
        r: iso.translation.vector,
    }
}

fn joint_frame(origin: &Isometry3<f64>, axis: Vector3<f64>, prismatic: bool) -> JointFrame {
    let origin_e = origin.rotation.to_rotation_matrix().into_inner();
    let exact = |v: [f64; 3]| axis == Vector3::from(v);
    let axis_kind = if exact([1.0, 0.0, 0.0]) {
        AxisKind::PosX
    } else if exact([0.0, 1.0, 0.0]) {
        AxisKind::PosY
    } else if exact([0.0, 0.0, 1.0]) {
        AxisKind::PosZ
    } else {
        AxisKind::General
    };
    let k = axis.cross_matrix();
    JointFrame {
        origin_e,
        origin_r: origin.translation.vector,
        axis,
        axis_kind,
        prismatic,
        e_k: origin_e * k,
        e_k2: origin_e * k * k,
        e_axis: origin_e * axis,
    }
}

/// Builds the model (the body of [`ArmModel::from_urdf_str`]).
pub(crate) fn build<const N: usize>(
    robot: &Robot,
    spec: &ArmSpec,
    src: &str,
) -> Result<ArmModel<N>, ModelError> {
    if N == 0 {
        return Err(E::InvalidParameter {
            name: "ArmModel joint count N".into(),
            value: "0".into(),
            allowed: ">= 1".into(),
        });
    }
    if spec.joints.len() != N {
        return Err(E::JointCountMismatch {
            source_name: src.to_string(),
            expected: N,
            found: spec.joints.len(),
        });
    }
    if spec.gravity_mps2.iter().any(|g| !g.is_finite()) {
        return Err(E::InvalidParameter {
            name: "gravity_mps2".into(),
            value: format!("{:?}", spec.gravity_mps2.as_slice()),
            allowed: "finite components".into(),
        });
    }
    let tree = Tree::new(robot, src)?;

    // Moving joints: known, distinct, of a movable type.
    let mut moving: HashMap<usize, usize> = HashMap::new(); // URDF joint index → chain index
    for (i, name) in spec.joints.iter().enumerate() {
        let j = tree.joint_index(name, src)?;
        if moving.insert(j, i).is_some() {
            return Err(E::NotSerialChain {
                source_name: src.to_string(),
                detail: format!("joint '{name}' is listed twice"),
            });
        }
        let jt = &robot.joints[j].joint_type;
        if !matches!(
            jt,
            JointType::Revolute | JointType::Continuous | JointType::Prismatic
        ) {
            return Err(E::UnsupportedJointType {
                source_name: src.to_string(),
                joint: name.clone(),
                joint_type: joint_type_name(jt).to_string(),
            });
        }
    }
    // Locked values.
    let mut locked: HashMap<usize, f64> = HashMap::new();
    for (name, value) in &spec.locked_joints {
        let j = tree.joint_index(name, src)?;
        if moving.contains_key(&j) || !value.is_finite() {
            return Err(E::InvalidParameter {
                name: format!("locked_joints.{name}"),
                value: value.to_string(),
                allowed: "a finite value for a joint that is not one of the moving joints".into(),
            });
        }
        locked.insert(j, *value);
    }
    let locked_tf = |j: usize| {
        locked_transform(
            &robot.joints[j],
            locked.get(&j).copied().unwrap_or(0.0),
            src,
        )
    };

    let &end_link = tree
        .links
        .get(spec.end_frame.as_str())
        .ok_or_else(|| E::UnknownFrame {
            source_name: src.to_string(),
            frame: spec.end_frame.clone(),
        })?;
    let root_name = &robot.links[tree.root].name;

    // The path root → end frame must contain exactly the moving joints, in spec order.
    let path = tree.path_to(end_link);
    let on_path: Vec<usize> = path.iter().filter_map(|j| moving.get(j).copied()).collect();
    if on_path.len() != N {
        let missing = spec
            .joints
            .iter()
            .find(|name| !path.iter().any(|&j| robot.joints[j].name == **name))
            .map_or("?", String::as_str);
        return Err(E::NotSerialChain {
            source_name: src.to_string(),
            detail: format!(
                "joint '{missing}' is not on the path from root '{root_name}' to end frame '{}'",
                spec.end_frame
            ),
        });
    }
    if let Some(pos) = on_path.iter().enumerate().position(|(k, &i)| k != i) {
        let found: Vec<&str> = on_path.iter().map(|&i| spec.joints[i].as_str()).collect();
        return Err(E::NotSerialChain {
            source_name: src.to_string(),
            detail: format!(
                "joint {} along the path from '{root_name}' to '{}' is '{}', not '{}' (path order: {})",
                pos + 1,
                spec.end_frame,
                found[pos],
                spec.joints[pos],
                found.join(", ")
            ),
        });
    }

    // Walk the path, folding locked joints into the next moving joint's origin.
    let mut frames = Vec::with_capacity(N);
    let mut infos = Vec::with_capacity(N);
    let mut acc = Isometry3::identity();
    for &j in &path {
        let joint = &robot.joints[j];
        if moving.contains_key(&j) {
            if !pose_is_finite(&joint.origin) {
                return Err(E::InvalidJoint {
                    source_name: src.to_string(),
                    joint: joint.name.clone(),
                    detail: "origin xyz/rpy is not finite".into(),
                });
            }
            let axis = unit_axis(joint, src)?;
            let origin = acc * pose_to_isometry(&joint.origin);
            let kind = match joint.joint_type {
                JointType::Continuous => JointKind::Continuous,
                JointType::Prismatic => JointKind::Prismatic,
                _ => JointKind::Revolute,
            };
            frames.push(joint_frame(&origin, axis, kind == JointKind::Prismatic));
            let (lower, upper) = if kind == JointKind::Continuous {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (joint.limit.lower, joint.limit.upper)
            };
            let dynamics = joint.dynamics.clone().unwrap_or_default();
            infos.push(JointInfo {
                name: joint.name.clone(),
                kind,
                lower_rad: lower,
                upper_rad: upper,
                effort_nm: joint.limit.effort,
                velocity_rad_s: joint.limit.velocity,
                damping_nms_per_rad: dynamics.damping,
                friction_nm: dynamics.friction,
                axis,
            });
            acc = Isometry3::identity();
        } else {
            acc *= locked_tf(j)?;
        }
    }
    let end = isometry_to_xform(&acc);

    // Merge every link whose nearest moving ancestor joint is chain joint i into body i; every
    // link's frame is kept in its body's frame (or the root's) for the link poses.
    let mut bodies = [RigidInertia::ZERO; N];
    let mut body_links: [Vec<String>; N] = std::array::from_fn(|_| Vec::new());
    let mut links = Vec::with_capacity(robot.links.len());
    for (l, link) in robot.links.iter().enumerate() {
        let mut tf = Isometry3::identity(); // link frame in the current ancestor's frame
        let mut cur = l;
        let mut body = None;
        while let Some(j) = tree.parent_joint[cur] {
            if let Some(&i) = moving.get(&j) {
                body = Some(i);
                break;
            }
            tf = locked_tf(j)? * tf;
            cur = tree.joint_parent_link[j];
        }
        links.push(LinkFrame {
            name: link.name.clone(),
            parent: tree.parent_joint[l]
                .map(|j| robot.links[tree.joint_parent_link[j]].name.clone()),
            body,
            in_body: tf,
        });
        let Some(i) = body else { continue };
        let inertia = link_inertia(link, src)?;
        bodies[i] += inertia.expressed_in_parent(
            &tf.rotation.to_rotation_matrix().into_inner(),
            &tf.translation.vector,
        );
        body_links[i].push(link.name.clone());
    }

    let model = ArmModel {
        joints: infos.try_into().map_err(|_| unreachable_count(src))?,
        frames: frames.try_into().map_err(|_| unreachable_count(src))?,
        bodies,
        factored: bodies.map(|b| FactoredInertia::new(&b)),
        end,
        gravity_mps2: spec.gravity_mps2,
        source_name: src.to_string(),
        root_frame: root_name.clone(),
        end_frame: spec.end_frame.clone(),
        body_links,
        links,
    };
    model.check_mass_matrix()?;
    Ok(model)
}

/// The chain length was checked against `N` above; this keeps the conversion panic-free.
fn unreachable_count(src: &str) -> ModelError {
    E::NotSerialChain {
        source_name: src.to_string(),
        detail: "internal: chain length differs from N".into(),
    }
}

impl<const N: usize> ArmModel<N> {
    /// Rejects inertias that make M(0) singular (e.g. a massless tip body), which would
    /// break forward dynamics.
    pub(crate) fn check_mass_matrix(&self) -> Result<(), ModelError> {
        let m = self.mass_matrix(&nalgebra::SVector::zeros());
        if m.iter().any(|v| !v.is_finite()) || m.cholesky().is_none() {
            return Err(E::InvalidInertia {
                source_name: self.source_name.clone(),
                link: self.joints[N - 1].name.clone() + " chain",
                detail:
                    "the merged bodies give a mass matrix that is not positive definite at q = 0"
                        .into(),
            });
        }
        Ok(())
    }
}
