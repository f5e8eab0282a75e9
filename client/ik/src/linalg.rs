//! Small fixed-size helpers: an in-place Cholesky solve of the task-space system and the
//! rotation-vector (log map) of a unit quaternion, accurate down to the 1e-10 rad range.

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

/// Solves `A x = b` for symmetric positive-definite `A` by Cholesky (A = L Lᵀ), returning
/// `x` and `∏ L_ii = √det A`, or `None` when `A` is not numerically positive definite.
/// Hand-rolled: for M = 6 it is about three times faster than the generic nalgebra one.
#[inline]
pub(crate) fn cholesky_solve<const M: usize>(
    a: &SMatrix<f64, M, M>,
    b: &SVector<f64, M>,
) -> Option<(SVector<f64, M>, f64)> {
    let mut l = [[0.0f64; M]; M];
    let mut sqrt_det = 1.0;
    for j in 0..M {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        // The relative floor rejects matrices that are singular to rounding.
        if !(d > 0.0 && d > 1e-14 * a[(j, j)]) {
            return None;
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        sqrt_det *= ljj;
        let inv = 1.0 / ljj;
        for i in (j + 1)..M {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    // Forward substitution L y = b, then back substitution Lᵀ x = y.
    let mut y = [0.0f64; M];
    for i in 0..M {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut x = SVector::<f64, M>::zeros();
    for i in (0..M).rev() {
        let mut s = y[i];
        for k in (i + 1)..M {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some((x, sqrt_det))
}

/// Rotation vector (axis · angle, angle in [0, π]) of a unit quaternion: `log(R)`.
///
/// Uses `2·atan2(‖v‖, |w|)/‖v‖` rather than `acos(w)`, which loses half the digits near the
/// identity, where the solver's 1e-5 rad convergence test lives.
#[inline]
pub(crate) fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.quaternion();
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Vector6};

    #[test]
    fn cholesky_solves_spd_and_rejects_singular() {
        let m = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let a = m * m.transpose() + Matrix6::identity() * 0.1;
        let b = Vector6::new(1.0, -2.0, 0.5, 3.0, 0.0, -1.0);
        let (x, sqrt_det) = cholesky_solve(&a, &b).unwrap();
        assert!((a * x - b).norm() < 1e-10);
        assert!((sqrt_det * sqrt_det - a.determinant()).abs() < 1e-8 * a.determinant());
        let mut s = a;
        s.set_row(5, &s.row(4).clone_owned());
        s.set_column(5, &s.column(4).clone_owned());
        assert!(cholesky_solve(&s, &b).is_none());
    }

    #[test]
    fn rotation_vector_round_trips_small_and_large_angles() {
        for &angle in &[0.0, 1e-12, 1e-7, 1e-3, 0.5, 2.0, 3.1] {
            let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
            let q = UnitQuaternion::from_scaled_axis(axis * angle);
            let r = rotation_vector(&q);
            assert!(
                (r - axis * angle).norm() <= 1e-15 + 1e-13 * angle,
                "{angle}"
            );
            // The double cover: −q is the same rotation.
            let neg = UnitQuaternion::new_unchecked(-q.into_inner());
            assert!((rotation_vector(&neg) - axis * angle).norm() <= 1e-15 + 1e-13 * angle);
        }
    }
}
