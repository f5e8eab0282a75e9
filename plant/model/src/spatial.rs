//! Minimal 6D spatial algebra (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2) on
//! fixed-size 3-vectors: motion vectors (ω, v), force vectors (n, f), rigid-body inertias
//! and the parent→child coordinate transform of one joint. Everything is `Copy` and lives
//! on the stack, so the algorithms built on it never allocate.

use nalgebra::{Matrix3, Vector3};

/// `a · b` for 3×3 matrices as column combinations: measurably faster than nalgebra's
/// generic product for fixed 3×3 on baseline x86-64 (46 vs 74 ns for a chain of seven).
#[inline(always)]
pub(crate) fn mat_mul(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        mat_vec(a, &b.column(0).into()),
        mat_vec(a, &b.column(1).into()),
        mat_vec(a, &b.column(2).into()),
    ])
}

/// `a · v` as a column combination.
#[inline(always)]
pub(crate) fn mat_vec(a: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    a.column(0) * v.x + a.column(1) * v.y + a.column(2) * v.z
}

/// `a · bᵀ` as column combinations.
#[inline(always)]
pub(crate) fn mat_mul_tr(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        mat_vec(a, &b.row(0).transpose()),
        mat_vec(a, &b.row(1).transpose()),
        mat_vec(a, &b.row(2).transpose()),
    ])
}

/// `aᵀ · v` as three dot products.
#[inline(always)]
pub(crate) fn mat_tr_vec(a: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(a.column(0).dot(v), a.column(1).dot(v), a.column(2).dot(v))
}

/// Spatial motion vector: angular part `w`, linear part `v` (velocity of the frame origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Motion {
    pub w: Vector3<f64>,
    pub v: Vector3<f64>,
}

/// Spatial force vector: moment `n` about the frame origin, force `f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Force {
    pub n: Vector3<f64>,
    pub f: Vector3<f64>,
}

impl Motion {
    pub const ZERO: Self = Self {
        w: Vector3::new(0.0, 0.0, 0.0),
        v: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Motion cross product `self ×m other` (derivative of `other` moving with `self`).
    #[inline(always)]
    pub fn cross_motion(&self, other: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&other.w),
            v: self.w.cross(&other.v) + self.v.cross(&other.w),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// `self * s`.
    #[inline(always)]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }

    /// Power pairing `self · f`.
    #[inline(always)]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl core::ops::Add for Motion {
    type Output = Motion;
    #[inline(always)]
    fn add(self, o: Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }
}

impl Force {
    pub const ZERO: Self = Self {
        n: Vector3::new(0.0, 0.0, 0.0),
        f: Vector3::new(0.0, 0.0, 0.0),
    };
}

impl core::ops::Add for Force {
    type Output = Force;
    #[inline(always)]
    fn add(self, o: Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

impl core::ops::AddAssign for Force {
    #[inline(always)]
    fn add_assign(&mut self, o: Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

/// Rigid-body inertia about a frame's origin, in that frame's axes: mass `m`, first moment
/// `h = m·c` (c = centre of mass) and rotational inertia `i_o` about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RigidInertia {
    pub m: f64,
    pub h: Vector3<f64>,
    pub i_o: Matrix3<f64>,
}

impl RigidInertia {
    pub const ZERO: Self = Self {
        m: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i_o: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, centre of mass and inertia about the centre of mass (parallel-axis theorem).
    pub fn from_com(m: f64, com: &Vector3<f64>, i_com: &Matrix3<f64>) -> Self {
        let cx = com.cross_matrix();
        Self {
            m,
            h: com * m,
            i_o: i_com - cx * cx * m,
        }
    }

    /// Centre of mass (origin when massless).
    pub fn com(&self) -> Vector3<f64> {
        if self.m > 0.0 {
            self.h / self.m
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass.
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let c = self.com();
        let cx = c.cross_matrix();
        self.i_o + cx * cx * self.m
    }

    /// `I · m` for a motion vector: the momentum (or the force for an acceleration).
    #[inline(always)]
    pub fn apply(&self, mv: &Motion) -> Force {
        Force {
            n: mat_vec(&self.i_o, &mv.w) + self.h.cross(&mv.v),
            f: mv.v * self.m + mv.w.cross(&self.h),
        }
    }

    /// Re-expresses an inertia given in a child frame in its parent frame, where the child
    /// frame has orientation `e` and origin `r` (parent coordinates).
    #[inline(always)]
    pub fn expressed_in_parent(&self, e: &Matrix3<f64>, r: &Vector3<f64>) -> RigidInertia {
        let h_rot = mat_vec(e, &self.h);
        // I_new = e I eᵀ − ([r]×[h']× + [h']×[r]× + m[r]×[r]×), h_new = h' + m r, with
        // [a]×[b]× = b aᵀ − (a·b) 1; only the upper triangle is computed (symmetric).
        let a = mat_mul(e, &self.i_o);
        let mr = r * self.m;
        let diag = 2.0 * r.dot(&h_rot) + mr.dot(r);
        let mut i_o = Matrix3::zeros();
        for row in 0..3 {
            for col in row..3 {
                let rotated = a[(row, 0)] * e[(col, 0)]
                    + a[(row, 1)] * e[(col, 1)]
                    + a[(row, 2)] * e[(col, 2)];
                let shift = r[row] * h_rot[col] + h_rot[row] * r[col] + mr[row] * r[col];
                let v = rotated - shift;
                i_o[(row, col)] = v;
                i_o[(col, row)] = v;
            }
        }
        i_o[(0, 0)] += diag;
        i_o[(1, 1)] += diag;
        i_o[(2, 2)] += diag;
        RigidInertia {
            m: self.m,
            h: h_rot + r * self.m,
            i_o,
        }
    }
}

/// A rigid-body inertia factored so that re-expressing it in a rotated frame is cheap.
///
/// About the centre of mass `I_c = λ·1 + a aᵀ + b bᵀ`, with `λ` the smallest principal
/// moment and `a`, `b` the other two principal axes scaled by `√(λ_k − λ)`. The isotropic
/// part is rotation invariant, so `E I_c Eᵀ = λ·1 + (E a)(E a)ᵀ + (E b)(E b)ᵀ`: two rotated
/// vectors and two outer products instead of the 3×3 congruence (the idea of Pinocchio's
/// `Symmetric3::rotate`, which subtracts one diagonal entry, taken to the principal axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FactoredInertia {
    m: f64,
    lambda: f64,
    /// Columns `a`, `b` and the centre of mass `c`, in the body frame.
    k: Matrix3<f64>,
}

impl FactoredInertia {
    /// Factors `inertia` by its principal axes (once per model change, not per tick).
    pub fn new(inertia: &RigidInertia) -> Self {
        let eig = inertia.inertia_about_com().symmetric_eigen();
        let v = eig.eigenvalues;
        let min = if v[0] <= v[1] && v[0] <= v[2] {
            0
        } else if v[1] <= v[2] {
            1
        } else {
            2
        };
        let (j, k) = ((min + 1) % 3, (min + 2) % 3);
        // max(0) only guards the square root against rounding: v[min] is the minimum.
        let axis = |j: usize| eig.eigenvectors.column(j) * (v[j] - v[min]).max(0.0).sqrt();
        Self {
            m: inertia.m,
            lambda: v[min],
            k: Matrix3::from_columns(&[axis(j), axis(k), inertia.com()]),
        }
    }

    /// The inertia about the origin of a frame in which the body frame has orientation `e`
    /// and origin `r`: `I_o = E I_c Eᵀ + m (|c|²·1 − c cᵀ)` (parallel-axis theorem) with
    /// `c = r + E c_body` and `h = m c`; the same as [`RigidInertia::expressed_in_parent`]
    /// in about 60 % of the products.
    #[inline(always)]
    pub fn expressed_in(&self, e: &Matrix3<f64>, r: &Vector3<f64>) -> RigidInertia {
        let k = mat_mul(e, &self.k);
        let (a, b) = (k.column(0), k.column(1));
        let c = r + k.column(2);
        let h = c * self.m;
        let diag = self.lambda + h.dot(&c);
        let mut i_o = Matrix3::zeros();
        for row in 0..3 {
            for col in row..3 {
                let v = a[row] * a[col] + b[row] * b[col] - h[row] * c[col];
                i_o[(row, col)] = v;
                i_o[(col, row)] = v;
            }
        }
        i_o[(0, 0)] += diag;
        i_o[(1, 1)] += diag;
        i_o[(2, 2)] += diag;
        RigidInertia { m: self.m, h, i_o }
    }
}

impl core::ops::AddAssign for RigidInertia {
    #[inline(always)]
    fn add_assign(&mut self, o: RigidInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i_o += o.i_o;
    }
}

/// Coordinate transform of one joint at its current value: the child frame has orientation
/// `e` and origin `r` expressed in the parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Xform {
    pub e: Matrix3<f64>,
    pub r: Vector3<f64>,
}

impl Xform {
    pub const IDENTITY: Self = Self {
        e: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        r: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `self ∘ x⁻¹`: with `self` a child frame's pose in some reference frame and `x` the
    /// child's transform from its parent, the parent's pose in that reference frame.
    #[inline(always)]
    pub fn compose_inverse(&self, x: &Xform) -> Xform {
        let e = mat_mul_tr(&self.e, &x.e);
        Xform {
            r: self.r - mat_vec(&e, &x.r),
            e,
        }
    }

    /// Motion vector in parent coordinates → child coordinates.
    #[inline(always)]
    pub fn motion_to_child(&self, m: &Motion) -> Motion {
        Motion {
            w: mat_tr_vec(&self.e, &m.w),
            v: mat_tr_vec(&self.e, &(m.v + m.w.cross(&self.r))),
        }
    }

    /// Force vector in child coordinates → parent coordinates.
    #[inline(always)]
    pub fn force_to_parent(&self, f: &Force) -> Force {
        let fp = mat_vec(&self.e, &f.f);
        Force {
            n: mat_vec(&self.e, &f.n) + self.r.cross(&fp),
            f: fp,
        }
    }
}
