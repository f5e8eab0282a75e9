//! Forward kinematics, the geometric Jacobian and its time derivative term J̇q̇.

use nalgebra::{
    Isometry3, Matrix3, Rotation3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3, Vector6,
};

use crate::ArmModel;
use crate::spatial::{mat_mul, mat_vec};

/// Converts an orthonormal rotation matrix built by the recursions into an isometry.
#[inline(always)]
fn to_isometry(r: &Matrix3<f64>, p: &Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)),
    )
}

impl<const N: usize> ArmModel<N> {
    /// Pose of the end frame in the root frame at configuration `q`.
    pub fn fk(&self, q: &SVector<f64, N>) -> Isometry3<f64> {
        // All joint transforms first: independent work the CPU overlaps, before the
        // serial product chain.
        let xs = self.xforms(q);
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for x in &xs {
            p += mat_vec(&r, &x.r);
            r = mat_mul(&r, &x.e);
        }
        p += mat_vec(&r, &self.end.r);
        r = mat_mul(&r, &self.end.e);
        to_isometry(&r, &p)
    }

    /// Pose of each moving body's frame (the child link of chain joint `i`) in the root frame:
    /// the products [`ArmModel::fk`] walks, each kept.
    pub fn body_poses(&self, q: &SVector<f64, N>) -> [Isometry3<f64>; N] {
        let xs = self.xforms(q);
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        std::array::from_fn(|i| {
            p += mat_vec(&r, &xs[i].r);
            r = mat_mul(&r, &xs[i].e);
            to_isometry(&r, &p)
        })
    }

    /// Pose of every URDF link ([`ArmModel::links`], same order) in the root frame at `q`,
    /// written into `out` (cleared first); for recordings and views, not for the loop.
    pub fn link_poses(&self, q: &SVector<f64, N>, out: &mut Vec<Isometry3<f64>>) {
        let bodies = self.body_poses(q);
        out.clear();
        out.extend(self.links.iter().map(|l| match l.body {
            Some(i) => bodies[i] * l.in_body,
            None => l.in_body,
        }));
    }

    /// Geometric Jacobian of the end frame: rows 0..3 linear velocity of the end-frame
    /// origin, rows 3..6 angular velocity, both in root-frame axes.
    pub fn jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, 6, N> {
        self.fk_jacobian(q).1
    }

    /// [`ArmModel::fk`] and [`ArmModel::jacobian`] from one pass.
    pub fn fk_jacobian(&self, q: &SVector<f64, N>) -> (Isometry3<f64>, SMatrix<f64, 6, N>) {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        let mut axes = [Vector3::zeros(); N];
        let mut origins = [Vector3::zeros(); N];
        let xs = self.xforms(q);
        for i in 0..N {
            let f = &self.frames[i];
            let x = &xs[i];
            p += mat_vec(&r, &x.r);
            r = mat_mul(&r, &x.e);
            axes[i] = mat_vec(&r, &f.axis);
            origins[i] = p;
        }
        let p_end = p + mat_vec(&r, &self.end.r);
        let r_end = mat_mul(&r, &self.end.e);
        let mut jac = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            let z = axes[i];
            if self.frames[i].prismatic {
                jac.fixed_view_mut::<3, 1>(0, i).copy_from(&z);
            } else {
                jac.fixed_view_mut::<3, 1>(0, i)
                    .copy_from(&z.cross(&(p_end - origins[i])));
                jac.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
            }
        }
        (to_isometry(&r_end, &p_end), jac)
    }

    /// `J̇(q, q̇) q̇`: the end frame's acceleration at zero joint acceleration, linear rows
    /// first — the classical acceleration of the end-frame origin (not the spatial one) —
    /// then the angular acceleration, root-frame axes. So `ẍ = J q̈ + J̇ q̇`.
    pub fn jdot_qdot(&self, q: &SVector<f64, N>, v: &SVector<f64, N>) -> Vector6<f64> {
        let mut r = Matrix3::identity();
        let mut w = Vector3::zeros(); // angular velocity of the current body
        let mut alpha = Vector3::zeros(); // its angular acceleration
        let mut acc = Vector3::zeros(); // classical acceleration of its frame origin
        let xs = self.xforms(q);
        for i in 0..N {
            let f = &self.frames[i];
            let x = &xs[i];
            let d = mat_vec(&r, &x.r); // this joint's origin relative to the previous body origin
            // The joint origin is a point of the previous body (prismatic terms added below).
            acc += alpha.cross(&d) + w.cross(&w.cross(&d));
            r = mat_mul(&r, &x.e);
            let z = mat_vec(&r, &f.axis);
            if f.prismatic {
                // Relative velocity z·q̇ along a direction fixed in the previous body: Coriolis 2ω×v_rel.
                acc += w.cross(&z) * (2.0 * v[i]);
            } else {
                alpha += w.cross(&z) * v[i];
                w += z * v[i];
            }
        }
        let d = mat_vec(&r, &self.end.r);
        acc += alpha.cross(&d) + w.cross(&w.cross(&d));
        Vector6::new(acc.x, acc.y, acc.z, alpha.x, alpha.y, alpha.z)
    }
}
