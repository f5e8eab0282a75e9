//! Model changes for the plant's "unknown dynamics": a payload at the end frame, mass and
//! centre-of-mass errors of individual bodies.

use nalgebra::{Matrix3, Vector3};

use crate::spatial::RigidInertia;
use crate::{ArmModel, ModelError};

fn invalid(name: &str, value: String, allowed: &str) -> ModelError {
    ModelError::InvalidParameter {
        name: name.to_string(),
        value,
        allowed: allowed.to_string(),
    }
}

/// Checks that `i` is a symmetric positive semi-definite inertia tensor obeying the triangle
/// inequality (tolerance relative to its trace).
fn check_inertia(name: &str, i: &Matrix3<f64>) -> Result<(), ModelError> {
    if i.iter().any(|v| !v.is_finite()) {
        return Err(invalid(
            name,
            format!("{:?}", i.as_slice()),
            "finite entries",
        ));
    }
    let tol = 1e-12 + 1e-9 * i.trace().abs();
    if (i - i.transpose()).abs().max() > tol {
        return Err(invalid(
            name,
            format!("{:?}", i.as_slice()),
            "a symmetric matrix",
        ));
    }
    let e = i.symmetric_eigenvalues();
    let (a, b, c) = (e[0], e[1], e[2]);
    if a < -tol || b < -tol || c < -tol || a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(invalid(
            name,
            format!("principal moments {a:.3e}, {b:.3e}, {c:.3e}"),
            "non-negative principal moments obeying the triangle inequality",
        ));
    }
    Ok(())
}

impl<const N: usize> ArmModel<N> {
    fn check_body_index(&self, name: &str, i: usize) -> Result<(), ModelError> {
        if i >= N {
            return Err(invalid(name, i.to_string(), &format!("0..={}", N - 1)));
        }
        Ok(())
    }

    /// Rigidly attaches a payload to the end frame (merged into the last body):
    /// mass (kg), centre of mass in the end frame (m), inertia about its centre of mass in
    /// end-frame axes (kg·m²).
    pub fn add_payload(
        &mut self,
        mass_kg: f64,
        com_in_end_frame_m: Vector3<f64>,
        inertia_about_com: Matrix3<f64>,
    ) -> Result<(), ModelError> {
        if !mass_kg.is_finite() || mass_kg < 0.0 {
            return Err(invalid(
                "add_payload.mass_kg",
                mass_kg.to_string(),
                "finite and >= 0",
            ));
        }
        if com_in_end_frame_m.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                "add_payload.com_in_end_frame_m",
                format!("{:?}", com_in_end_frame_m.as_slice()),
                "finite components",
            ));
        }
        check_inertia("add_payload.inertia_about_com", &inertia_about_com)?;
        let payload = RigidInertia::from_com(mass_kg, &com_in_end_frame_m, &inertia_about_com);
        let mut last = self.bodies[N - 1];
        last += payload.expressed_in_parent(&self.end.e, &self.end.r);
        self.set_body(N - 1, last);
        Ok(())
    }

    /// Multiplies body `i`'s mass and rotational inertia by `factor` (> 0), keeping its
    /// centre of mass.
    pub fn scale_body_mass(&mut self, i: usize, factor: f64) -> Result<(), ModelError> {
        self.check_body_index("scale_body_mass.i", i)?;
        if !factor.is_finite() || factor <= 0.0 {
            return Err(invalid(
                "scale_body_mass.factor",
                factor.to_string(),
                "finite and > 0",
            ));
        }
        let b = self.bodies[i];
        let scaled = RigidInertia {
            m: b.m * factor,
            h: b.h * factor,
            i_o: b.i_o * factor,
        };
        self.set_body(i, scaled);
        Ok(())
    }

    /// Moves body `i`'s centre of mass by `offset_m` (body frame, m), keeping its mass and
    /// its inertia about the centre of mass.
    pub fn offset_body_com(&mut self, i: usize, offset_m: Vector3<f64>) -> Result<(), ModelError> {
        self.check_body_index("offset_body_com.i", i)?;
        if offset_m.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                "offset_body_com.offset_m",
                format!("{:?}", offset_m.as_slice()),
                "finite components",
            ));
        }
        let b = self.bodies[i];
        let com = b.com() + offset_m;
        self.set_body(i, RigidInertia::from_com(b.m, &com, &b.inertia_about_com()));
        Ok(())
    }
}

impl<const N: usize> ArmModel<N> {
    /// Replaces the effort limit of the moving joint `joint` (N·m), e.g. Baxter's s1, whose
    /// URDF limit (50 N·m) is below what gravity alone needs there (~57 N·m).
    pub fn set_effort_limit(&mut self, joint: &str, effort_nm: f64) -> Result<(), ModelError> {
        if !(effort_nm.is_finite() && effort_nm > 0.0) {
            return Err(invalid(
                &format!("effort limit of {joint}"),
                effort_nm.to_string(),
                "a finite torque > 0 N·m",
            ));
        }
        let source_name = self.source_name().to_owned();
        let info =
            self.joints
                .iter_mut()
                .find(|j| j.name == joint)
                .ok_or(ModelError::UnknownJoint {
                    source_name,
                    joint: joint.to_owned(),
                })?;
        info.effort_nm = effort_nm;
        Ok(())
    }
}
