//! Rigid-body dynamics of eq. 22 (`M q̈ + C q̇ + G = τ`, no damping or friction):
//! RNEA, CRBA, forward dynamics by CRBA + Cholesky, and a Coriolis matrix with `Ṁ − 2C`
//! skew-symmetric (eq. 23). All in body coordinates with [`crate::spatial`] types.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

use crate::ArmModel;
use crate::spatial::{Force, Motion, RigidInertia, Xform, mat_mul, mat_vec};

/// Joint motion subspace `S` of one joint in its child frame.
#[inline(always)]
fn subspace(axis: &Vector3<f64>, prismatic: bool) -> Motion {
    if prismatic {
        Motion {
            w: Vector3::zeros(),
            v: *axis,
        }
    } else {
        Motion {
            w: *axis,
            v: Vector3::zeros(),
        }
    }
}

/// Joint motion subspace of a joint whose frame has pose `pose` in some reference frame,
/// in that frame's Plücker coordinates.
#[inline(always)]
fn subspace_in(pose: &Xform, axis: &Vector3<f64>, prismatic: bool) -> Motion {
    let z = mat_vec(&pose.e, axis);
    if prismatic {
        Motion {
            w: Vector3::zeros(),
            v: z,
        }
    } else {
        // A rotation about an axis through r moves the reference origin with r × z.
        Motion {
            w: z,
            v: pose.r.cross(&z),
        }
    }
}

/// 6×6 matrix of `m ×m` in (angular, linear) order.
fn motion_cross_matrix(m: &Motion) -> Matrix6<f64> {
    let wx = m.w.cross_matrix();
    let vx = m.v.cross_matrix();
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&wx);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&vx);
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&wx);
    out
}

/// 6×6 matrix of the map `m ↦ m ×* h` for a fixed momentum `h` (skew-symmetric).
fn momentum_cross_matrix(h: &Force) -> Matrix6<f64> {
    let nx = h.n.cross_matrix();
    let fx = h.f.cross_matrix();
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-nx));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-fx));
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-fx));
    out
}

/// 6×6 spatial inertia in (angular, linear) order.
fn inertia_matrix(i: &RigidInertia) -> Matrix6<f64> {
    let hx = i.h.cross_matrix();
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&i.i_o);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-hx));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * i.m));
    out
}

fn to_vec6(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.w.x, m.w.y, m.w.z, m.v.x, m.v.y, m.v.z)
}

impl<const N: usize> ArmModel<N> {
    /// Recursive Newton–Euler with base acceleration `−g_scale·g` (Featherstone table 5.1).
    #[inline(always)]
    fn rnea_impl(
        &self,
        q: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: Option<&SVector<f64, N>>,
        gravity_scale: f64,
    ) -> SVector<f64, N> {
        self.rnea_with(&self.xforms(q), v, a, gravity_scale)
    }

    /// RNEA on precomputed joint transforms.
    #[inline(always)]
    fn rnea_with(
        &self,
        x: &[Xform; N],
        v: &SVector<f64, N>,
        a: Option<&SVector<f64, N>>,
        gravity_scale: f64,
    ) -> SVector<f64, N> {
        let mut forces = [Force::ZERO; N];
        let mut vel = Motion::ZERO;
        // A fictitious upward base acceleration stands in for gravity.
        let mut acc = Motion {
            w: Vector3::zeros(),
            v: -self.gravity_mps2 * gravity_scale,
        };
        for i in 0..N {
            let f = &self.frames[i];
            let s = subspace(&f.axis, f.prismatic);
            let vj = s.scale(v[i]);
            vel = x[i].motion_to_child(&vel) + vj;
            acc = x[i].motion_to_child(&acc) + vel.cross_motion(&vj);
            if let Some(a) = a {
                acc = acc + s.scale(a[i]);
            }
            let body = &self.bodies[i];
            forces[i] = body.apply(&acc) + vel.cross_force(&body.apply(&vel));
        }
        let mut tau = SVector::<f64, N>::zeros();
        for i in (0..N).rev() {
            let f = &self.frames[i];
            tau[i] = subspace(&f.axis, f.prismatic).dot(&forces[i]);
            if i > 0 {
                let fp = x[i].force_to_parent(&forces[i]);
                forces[i - 1] += fp;
            }
        }
        tau
    }

    /// Inverse dynamics `τ = M(q) a + C(q, v) v + G(q)` (RNEA).
    pub fn rnea(
        &self,
        q: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.rnea_impl(q, v, Some(a), 1.0)
    }

    /// Gravity torque `G(q)`.
    pub fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.rnea_impl(q, &SVector::zeros(), None, 1.0)
    }

    /// Coriolis and centrifugal torque `C(q, v) v`.
    pub fn coriolis_torque(&self, q: &SVector<f64, N>, v: &SVector<f64, N>) -> SVector<f64, N> {
        self.rnea_impl(q, v, None, 0.0)
    }

    /// Bias torque `C(q, v) v + G(q)` (what RNEA gives at zero acceleration).
    pub fn bias_torque(&self, q: &SVector<f64, N>, v: &SVector<f64, N>) -> SVector<f64, N> {
        self.rnea_impl(q, v, None, 1.0)
    }

    /// Joint-space mass matrix `M(q)` by the composite-rigid-body algorithm
    /// (Featherstone table 6.2).
    pub fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.mass_matrix_with(&self.xforms(q))
    }

    /// CRBA on precomputed joint transforms.
    #[inline(always)]
    fn mass_matrix_with(&self, x: &[Xform; N]) -> SMatrix<f64, N, N> {
        // M is frame-invariant, so everything is expressed in the tip body's frame and
        // computed in one sweep from the tip: body j's pose follows from body j+1's by one
        // inverse joint transform, the composite inertia I^c_j = I^c_{j+1} + I_j is a
        // running sum, and row j of M is M_jk = S_jᵀ F_k with F_k = I^c_k S_k, k ≥ j, all in
        // the same frame (table 6.2 without transporting F joint by joint). One sweep keeps
        // pose and composite in registers: ~10 % faster than a forward pose pass followed
        // by a backward sum.
        let mut m = SMatrix::<f64, N, N>::zeros();
        let mut forces = [Force::ZERO; N];
        let mut pose = Xform::IDENTITY;
        let mut composite = self.bodies[N - 1];
        for j in (0..N).rev() {
            if j < N - 1 {
                pose = pose.compose_inverse(&x[j + 1]);
                composite += self.factored[j].expressed_in(&pose.e, &pose.r);
            }
            let f = &self.frames[j];
            let s = subspace_in(&pose, &f.axis, f.prismatic);
            let force = composite.apply(&s);
            forces[j] = force;
            m[(j, j)] = s.dot(&force);
            for k in j + 1..N {
                let mjk = s.dot(&forces[k]);
                m[(j, k)] = mjk;
                m[(k, j)] = mjk;
            }
        }
        m
    }

    /// Forward dynamics `q̈ = M⁻¹ (τ − C v − G)` by CRBA + RNEA bias + Cholesky.
    pub fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        v: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let x = self.xforms(q);
        let rhs = tau - self.rnea_with(&x, v, None, 1.0);
        cholesky_solve(self.mass_matrix_with(&x), rhs)
    }

    /// Forward dynamics with an additional external joint-space torque `τ_ext` (e.g. the
    /// plant's friction or disturbance): `q̈ = M⁻¹ (τ + τ_ext − C v − G)`.
    pub fn forward_dynamics_ext(
        &self,
        q: &SVector<f64, N>,
        v: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        tau_ext: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let x = self.xforms(q);
        let rhs = tau + tau_ext - self.rnea_with(&x, v, None, 1.0);
        cholesky_solve(self.mass_matrix_with(&x), rhs)
    }

    /// Solves `M(q) x = rhs`.
    pub fn solve_mass_matrix(&self, q: &SVector<f64, N>, rhs: &SVector<f64, N>) -> SVector<f64, N> {
        let m = self.mass_matrix(q);
        cholesky_solve(m, *rhs)
    }

    /// Kinetic energy `½ vᵀ M(q) v`, J.
    pub fn kinetic_energy(&self, q: &SVector<f64, N>, v: &SVector<f64, N>) -> f64 {
        0.5 * v.dot(&(self.mass_matrix(q) * v))
    }

    /// Gravitational potential energy `−Σ m_i g·c_i` relative to the root origin, J.
    pub fn potential_energy(&self, q: &SVector<f64, N>) -> f64 {
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        let mut energy = 0.0;
        for i in 0..N {
            let x = self.frames[i].xform(q[i]);
            p += mat_vec(&r, &x.r);
            r = mat_mul(&r, &x.e);
            let b = &self.bodies[i];
            // m·c_world = m·p + R·h
            energy -= self.gravity_mps2.dot(&(p * b.m + r * b.h));
        }
        energy
    }

    /// A Coriolis matrix `C(q, v)` with `C v` = [`ArmModel::coriolis_torque`] and
    /// `Ṁ − 2C` skew-symmetric (eq. 23).
    ///
    /// Construction (as Pinocchio's `computeCoriolisMatrix`): with world-frame body
    /// inertias `I_b`, velocities `V_b` and joint subspaces `S_j`,
    /// `C = Σ_b J_bᵀ (I_b J̇_b + B_b J_b)` where `B_b = ½(V_b×* I_b − I_b V_b×m + (I_b V_b)×̄)`.
    /// Then `Ṁ − 2C = Σ_b (J̇_bᵀ I_b J_b − J_bᵀ I_b J̇_b) − J_bᵀ (I_b V_b)×̄ J_b`, skew.
    pub fn coriolis_matrix(&self, q: &SVector<f64, N>, v: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        // World poses, subspaces S_j and their derivatives Ṡ_j = V_j ×m S_j.
        let mut world = Xform::IDENTITY;
        let mut s_world = [Vector6::zeros(); N];
        let mut sdot_world = [Vector6::zeros(); N];
        let mut inertia = [Matrix6::zeros(); N];
        let mut bmat = [Matrix6::zeros(); N];
        let mut vel = Motion::ZERO;
        for i in 0..N {
            let f = &self.frames[i];
            let x = f.xform(q[i]);
            world = Xform {
                e: mat_mul(&world.e, &x.e),
                r: world.r + mat_vec(&world.e, &x.r),
            };
            let s = subspace_in(&world, &f.axis, f.prismatic);
            vel = vel + s.scale(v[i]);
            s_world[i] = to_vec6(&s);
            sdot_world[i] = to_vec6(&vel.cross_motion(&s));
            let body_world = self.bodies[i].expressed_in_parent(&world.e, &world.r);
            let im = inertia_matrix(&body_world);
            let vx = motion_cross_matrix(&vel);
            let h = body_world.apply(&vel);
            bmat[i] = (-vx.transpose() * im - im * vx + momentum_cross_matrix(&h)) * 0.5;
            inertia[i] = im;
        }
        // Composite sums from the tip: body b contributes to every (i, j) with i, j ≤ b.
        for b in (1..N).rev() {
            let (lo, hi) = inertia.split_at_mut(b);
            lo[b - 1] += hi[0];
            let (lo, hi) = bmat.split_at_mut(b);
            lo[b - 1] += hi[0];
        }
        let mut c = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in 0..N {
                let k = i.max(j);
                let col = inertia[k] * sdot_world[j] + bmat[k] * s_world[j];
                c[(i, j)] = s_world[i].dot(&col);
            }
        }
        c
    }
}

/// Cholesky factorisation and solve of a symmetric positive definite fixed-size matrix,
/// in place on the stack. Construction checked M(0) is positive definite and body
/// inertias are physical, so pivots stay positive; a non-positive pivot (only possible with
/// corrupted inertias) yields non-finite output rather than a panic.
#[inline(always)]
fn cholesky_solve<const N: usize>(
    mut m: SMatrix<f64, N, N>,
    mut b: SVector<f64, N>,
) -> SVector<f64, N> {
    // Lower factor L stored in the lower triangle of m, diagonal holds 1/L_jj.
    for j in 0..N {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= m[(j, k)] * m[(j, k)];
        }
        let inv = 1.0 / d.sqrt();
        m[(j, j)] = inv;
        for i in (j + 1)..N {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= m[(i, k)] * m[(j, k)];
            }
            m[(i, j)] = s * inv;
        }
    }
    // L y = b
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= m[(i, k)] * b[k];
        }
        b[i] = s * m[(i, i)];
    }
    // Lᵀ x = y
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in (i + 1)..N {
            s -= m[(k, i)] * b[k];
        }
        b[i] = s * m[(i, i)];
    }
    b
}
