//! Fixed-size 3×3 linear algebra for the hot loops (no allocation): the solve by the adjugate,
//! the determinant in nalgebra's operation order, and the damped least-squares solve.

/// A 3×3 matrix as rows.
pub(crate) type Rows3 = [[f64; 3]; 3];

/// The adjugate `adj(A)` of a 3×3 `A` (`A adj(A) = det A · 1`, `adj(A)_rc = C_cr` the
/// cofactors), as rows.
#[inline(always)]
pub(crate) fn adjugate3(a: &Rows3) -> Rows3 {
    let [[a00, a01, a02], [a10, a11, a12], [a20, a21, a22]] = *a;
    // Cofactors C_rc.
    let c00 = a11 * a22 - a12 * a21;
    let c01 = a12 * a20 - a10 * a22;
    let c02 = a10 * a21 - a11 * a20;
    let c10 = a02 * a21 - a01 * a22;
    let c11 = a00 * a22 - a02 * a20;
    let c12 = a01 * a20 - a00 * a21;
    let c20 = a01 * a12 - a02 * a11;
    let c21 = a02 * a10 - a00 * a12;
    let c22 = a00 * a11 - a01 * a10;
    [[c00, c10, c20], [c01, c11, c21], [c02, c12, c22]]
}

/// Solves `A x = b` for a 3×3 `A` by the adjugate (Cramer's rule); returns `(det A, x)`.
/// `x` is not finite when `det A = 0`; the caller checks.
#[inline(always)]
pub(crate) fn solve3(a: &Rows3, b: [f64; 3]) -> (f64, [f64; 3]) {
    let adj = adjugate3(a);
    // det A along the first row: a_0c C_0c = a_0c adj_c0.
    let det = a[0][0] * adj[0][0] + a[0][1] * adj[1][0] + a[0][2] * adj[2][0];
    // A⁻¹ = adj(A)/det.
    let row = |r: [f64; 3]| (r[0] * b[0] + r[1] * b[1] + r[2] * b[2]) / det;
    (det, [row(adj[0]), row(adj[1]), row(adj[2])])
}

/// `det A` of a 3×3 `A`, expanded along the first row in the operation order of nalgebra's
/// `Matrix3::determinant` (so the planner's `κ` equals [`crate::model::Robot::kappa`] exactly).
#[inline(always)]
pub(crate) fn det3(a: &Rows3) -> f64 {
    let [[m11, m12, m13], [m21, m22, m23], [m31, m32, m33]] = *a;
    let minor_m12_m23 = m22 * m33 - m32 * m23;
    let minor_m11_m23 = m21 * m33 - m31 * m23;
    let minor_m11_m22 = m21 * m32 - m31 * m22;
    m11 * minor_m12_m23 - m12 * minor_m11_m23 + m13 * minor_m11_m22
}

/// Damped least squares (Eq. 39): `θ̇ = J_gᵀ (J_g J_gᵀ + D)⁻¹ v`, `D = diag(λ²)`.
/// With `D = 0` this is `J_g⁻¹ v` (a square non-singular `J_g`), computed as such.
/// `A = J_g J_gᵀ + D` is symmetric, so six products and six cofactors suffice.
#[inline(always)]
pub(crate) fn damped_solve(j: &Rows3, v: [f64; 3], damping: [f64; 3]) -> [f64; 3] {
    if damping == [0.0; 3] {
        return solve3(j, v).1;
    }
    let dot = |p: &[f64; 3], q: &[f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let a00 = dot(&j[0], &j[0]) + damping[0];
    let a11 = dot(&j[1], &j[1]) + damping[1];
    let a22 = dot(&j[2], &j[2]) + damping[2];
    let a01 = dot(&j[0], &j[1]);
    let a02 = dot(&j[0], &j[2]);
    let a12 = dot(&j[1], &j[2]);
    // Symmetric cofactors (C_rc = C_cr).
    let c00 = a11 * a22 - a12 * a12;
    let c01 = a12 * a02 - a01 * a22;
    let c02 = a01 * a12 - a11 * a02;
    let c11 = a00 * a22 - a02 * a02;
    let c12 = a01 * a02 - a00 * a12;
    let c22 = a00 * a11 - a01 * a01;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    let w = [
        (c00 * v[0] + c01 * v[1] + c02 * v[2]) / det,
        (c01 * v[0] + c11 * v[1] + c12 * v[2]) / det,
        (c02 * v[0] + c12 * v[1] + c22 * v[2]) / det,
    ];
    // θ̇ = J_gᵀ w.
    [
        j[0][0] * w[0] + j[1][0] * w[1] + j[2][0] * w[2],
        j[0][1] * w[0] + j[1][1] * w[1] + j[2][1] * w[2],
        j[0][2] * w[0] + j[1][2] * w[1] + j[2][2] * w[2],
    ]
}
