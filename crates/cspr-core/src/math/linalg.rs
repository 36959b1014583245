//! Small dense linear algebra of the hot paths, hand-written for the fixed
//! sizes of the paper robot's reduced model: products summed in a fixed
//! order, an `L D L^T` solve and a Gaussian elimination with partial
//! pivoting. Each is generic over [`Lane`] where the lanes use it, so the
//! scalar path and the SIMD lanes run the same operations bit for bit.
//!
//! The products and the `L D L^T` solve take any fixed size (the model
//! calls them at its sizes, `crate::model::sizes`); the elimination is
//! unrolled by hand for systems of [`ORDER`] unknowns.

use nalgebra::{SMatrix, SVector};

use crate::math::Lane;

/// Order of the square systems `solve4_columns` solves: its elimination
/// is unrolled by hand for four unknowns (the reduced model's pose
/// coordinates, one per cable pair).
pub const ORDER: usize = 4;

/// The rows of the [`ORDER`] x [`ORDER`] identity, the right-hand side
/// that makes [`solve4_columns`] give the inverse.
pub(crate) const IDENTITY_ROWS: [[f64; ORDER]; ORDER] = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// `a b^T`, summed in the order of nalgebra's product (bit-identical to
/// `a * b.transpose()`), written out so that it is inlined into each
/// instruction-set copy of `Robot::accel` (see `crate::math::simd`).
#[inline(always)]
pub(crate) fn mul_tr<T: Lane, const R: usize, const C: usize, const K: usize>(
    a: &SMatrix<T, R, K>,
    b: &SMatrix<T, C, K>,
) -> SMatrix<T, R, C> {
    let mut m = SMatrix::<T, R, C>::from([[T::zero(); R]; C]);
    for j in 0..C {
        for i in 0..R {
            let mut s = a[(i, 0)] * b[(j, 0)];
            for k in 1..K {
                s += a[(i, k)] * b[(j, k)];
            }
            m[(i, j)] = s;
        }
    }
    m
}

/// `m^T v`, each entry summed from the first term (written out: a hot path
/// at [`crate::math::F64x4`] must be one function).
#[inline(always)]
pub(crate) fn tr_mul<T: Lane, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
    v: &SVector<T, R>,
) -> SVector<T, C> {
    let mut out = SVector::<T, C>::from([T::zero(); C]);
    for j in 0..C {
        let mut s = m[(0, j)] * v[0];
        for i in 1..R {
            s += m[(i, j)] * v[i];
        }
        out[j] = s;
    }
    out
}

/// `m v`, each entry summed from the first term, as [`tr_mul`].
#[inline(always)]
pub(crate) fn mul<T: Lane, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
    v: &SVector<T, C>,
) -> SVector<T, R> {
    let mut out = SVector::<T, R>::from([T::zero(); R]);
    for i in 0..R {
        let mut s = m[(i, 0)] * v[0];
        for j in 1..C {
            s += m[(i, j)] * v[j];
        }
        out[i] = s;
    }
    out
}

/// Solves `s x = rhs` for a symmetric positive definite `s` by an
/// `L D L^T` factorisation, reading only the lower triangle of `s`; with
/// the lanes where `s` is not positive definite (a pivot not > 0, or NaN),
/// whose `x` is then meaningless.
///
/// Hand-written for the fixed size: no square roots, and each pivot is
/// inverted once so that the substitutions only multiply. This keeps the
/// dependency chain short, which sets the cost of the serial RK4 stages.
#[inline(always)]
pub(crate) fn ldlt_solve<T: Lane, const N: usize>(
    s: &SMatrix<T, N, N>,
    rhs: &SVector<T, N>,
) -> (SVector<T, N>, T::Mask) {
    // Unit lower triangle L (below the diagonal) and 1 / D.
    let mut l = SMatrix::<T, N, N>::from([[T::zero(); N]; N]);
    let mut d = [T::zero(); N];
    let mut inv_d = [T::zero(); N];
    let mut failed = T::none();
    for j in 0..N {
        let mut dj = s[(j, j)];
        for k in 0..j {
            dj -= l[(j, k)] * l[(j, k)] * d[k];
        }
        // `dj > 0` is false for NaN too.
        failed = failed | !dj.gt(T::zero());
        d[j] = dj;
        inv_d[j] = T::one() / dj;
        for i in j + 1..N {
            let mut v = s[(i, j)];
            for k in 0..j {
                v -= l[(i, k)] * l[(j, k)] * d[k];
            }
            l[(i, j)] = v * inv_d[j];
        }
    }
    // L z = rhs, D y = z, L^T x = y.
    let mut x = *rhs;
    for i in 0..N {
        for k in 0..i {
            let v = l[(i, k)] * x[k];
            x[i] -= v;
        }
    }
    for i in 0..N {
        x[i] *= inv_d[i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            let v = l[(k, i)] * x[k];
            x[i] -= v;
        }
    }
    (x, failed)
}

/// Solves `a X = B` for the `C` columns of `B` (given by rows) at once, by
/// Gaussian elimination with partial pivoting; `None` when a pivot is zero
/// (singular `a`) or not a number.
///
/// Hand-written for the fixed size, like [`ldlt_solve`]: the loops unroll,
/// each pivot is inverted once, and no permutation is stored. Each column
/// of `B` goes through the same operations as if it were solved alone, so
/// the solution of `[w | I]` is [`solve4`]'s `x` for `w`, bit for bit, and
/// the inverse of `a` beside it (as [`rcond`](crate::kinematics::rcond) and
/// the inverse dynamics use it).
#[inline(always)]
pub(crate) fn solve4_columns<const C: usize>(
    a: &SMatrix<f64, ORDER, ORDER>,
    b: &[[f64; C]; ORDER],
) -> Option<SMatrix<f64, ORDER, C>> {
    let mut m: [[f64; ORDER]; ORDER] =
        std::array::from_fn(|i| [a[(i, 0)], a[(i, 1)], a[(i, 2)], a[(i, 3)]]);
    let mut r = *b;
    let mut inv_pivot = [0.0; ORDER];
    // One elimination step per column, each with constant row indices so
    // that the whole elimination unrolls into straight-line code.
    let ok = eliminate::<0, C>(&mut m, &mut r, &mut inv_pivot)
        & eliminate::<1, C>(&mut m, &mut r, &mut inv_pivot)
        & eliminate::<2, C>(&mut m, &mut r, &mut inv_pivot)
        & eliminate::<3, C>(&mut m, &mut r, &mut inv_pivot);
    if !ok {
        return None;
    }
    // Back substitution, row by row on all columns at once.
    let mut x = [[0.0; C]; ORDER];
    for i in (0..ORDER).rev() {
        let mut v = r[i];
        for k in i + 1..ORDER {
            let (f, xk) = (m[i][k], x[k]);
            for (v, xk) in v.iter_mut().zip(&xk) {
                *v -= f * xk;
            }
        }
        for v in &mut v {
            *v *= inv_pivot[i];
        }
        x[i] = v;
    }
    Some(SMatrix::from_fn(|i, c| x[i][c]))
}

/// Column `J` of [`solve4_columns`]'s elimination: picks the first row of
/// largest magnitude in column `J` (at or below row `J`) as the pivot,
/// swaps it into row `J`, and eliminates column `J` below it. False when
/// the pivot is zero or not a number.
#[inline(always)]
fn eliminate<const J: usize, const C: usize>(
    m: &mut [[f64; ORDER]; ORDER],
    r: &mut [[f64; C]; ORDER],
    inv_pivot: &mut [f64; ORDER],
) -> bool {
    let mut p = J;
    for i in J + 1..ORDER {
        if m[i][J].abs() > m[p][J].abs() {
            p = i;
        }
    }
    // Rows J and p swapped, by selects on constant indices (no indexing by
    // the pivot's row).
    let (mj, rj) = (m[J], r[J]);
    for i in J + 1..ORDER {
        if p == i {
            m[J] = m[i];
            r[J] = r[i];
            m[i] = mj;
            r[i] = rj;
        }
    }
    let pivot = m[J][J];
    // `pivot != 0` is true for NaN: reject it explicitly.
    let ok = pivot != 0.0 && !pivot.is_nan();
    inv_pivot[J] = 1.0 / pivot;
    let (row, rhs) = (m[J], r[J]);
    for i in J + 1..ORDER {
        let f = m[i][J] * inv_pivot[J];
        for k in J + 1..ORDER {
            m[i][k] -= f * row[k];
        }
        for (v, p) in r[i].iter_mut().zip(&rhs) {
            *v -= f * p;
        }
    }
    ok
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix4, Vector4};

    proptest::proptest! {
        #[test]
        fn ldlt_solves_spd_systems(g in proptest::array::uniform16(-1.0..1.0f64),
                                   x in proptest::array::uniform4(-10.0..10.0f64),
                                   shift in 1e-3..10.0f64) {
            // S = G G^T + shift I is symmetric positive definite.
            let g = Matrix4::from_column_slice(&g);
            let s = g * g.transpose() + Matrix4::identity() * shift;
            let x = Vector4::from(x);
            let (solved, failed) = ldlt_solve(&s, &(s * x));
            proptest::prop_assert!(!failed);
            let cond = s.norm() * s.try_inverse().unwrap().norm();
            proptest::prop_assert!((solved - x).amax() < 1e-13 * cond * (1.0 + x.amax()), "{solved:?} {x:?}");
        }
    }

    /// Solves `a x = rhs` for a general 4x4 `a` by Gaussian elimination with
    /// partial pivoting; `None` when a pivot is zero (singular `a`) or not a
    /// number. [`solve4_columns`] with one column.
    fn solve4(a: &Matrix4<f64>, rhs: &Vector4<f64>) -> Option<Vector4<f64>> {
        solve4_columns(a, &[[rhs[0]], [rhs[1]], [rhs[2]], [rhs[3]]]).map(|x| x.column(0).into())
    }

    proptest::proptest! {
        #[test]
        fn solve4_matches_lu(g in proptest::array::uniform16(-1.0..1.0f64),
                             x in proptest::array::uniform4(-10.0..10.0f64)) {
            let a = Matrix4::from_column_slice(&g);
            let x = Vector4::from(x);
            let rhs = a * x;
            let lu = a.lu().solve(&rhs);
            let ours = solve4(&a, &rhs);
            proptest::prop_assert_eq!(lu.is_some(), ours.is_some());
            if let (Some(lu), Some(ours)) = (lu, ours) {
                let cond = a.norm() * a.try_inverse().unwrap().norm();
                let tol = 1e-14 * cond * (1.0 + x.amax());
                proptest::prop_assert!((ours - x).amax() < tol, "{ours:?} {x:?}");
                proptest::prop_assert!((ours - lu).amax() < tol, "{ours:?} {lu:?}");
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn solve4_columns_gives_the_solution_and_the_inverse(
            g in proptest::array::uniform16(-1.0..1.0f64),
            w in proptest::array::uniform4(-10.0..10.0f64),
        ) {
            // The rows of [w | I], as the inverse dynamics solve them.
            let a = Matrix4::from_column_slice(&g);
            let rhs: [[f64; 5]; 4] = std::array::from_fn(|i| {
                let e = IDENTITY_ROWS[i];
                [w[i], e[0], e[1], e[2], e[3]]
            });
            let both = solve4_columns(&a, &rhs);
            let alone = solve4(&a, &Vector4::from(w));
            proptest::prop_assert_eq!(both.is_some(), alone.is_some());
            if let (Some(both), Some(alone)) = (both, alone) {
                // Column 0 is the one-column solve, bit for bit.
                proptest::prop_assert_eq!(Vector4::from(both.column(0)), alone);
                let inv: Matrix4<f64> = both.fixed_columns::<4>(1).into_owned();
                let reference = a.try_inverse().unwrap();
                let cond = a.norm() * reference.norm();
                let tol = 1e-14 * cond * reference.amax();
                proptest::prop_assert!((inv - reference).amax() <= tol, "{inv} {reference}");
                proptest::prop_assert!((a * inv - Matrix4::identity()).amax() <= 1e-14 * cond);
            }
        }
    }

    #[test]
    fn solve4_pivots_and_rejects_singular_and_nan() {
        // A zero leading entry needs the row swap.
        let p = Matrix4::new(
            0.0, 1.0, 0.0, 0.0, //
            1.0, 0.0, 0.0, 0.0, //
            0.0, 0.0, 0.0, 2.0, //
            0.0, 0.0, 4.0, 0.0,
        );
        let x = Vector4::new(1.0, -2.0, 3.0, -4.0);
        assert_eq!(solve4(&p, &(p * x)), Some(x));
        let mut s = Matrix4::<f64>::identity();
        s.set_column(3, &Vector4::new(1.0, 1.0, 1.0, 0.0));
        s.set_column(2, &Vector4::new(0.0, 0.0, 1.0, 0.0));
        s[(3, 3)] = 0.0;
        assert!(solve4(&s, &Vector4::repeat(1.0)).is_none());
        let mut n = Matrix4::<f64>::identity();
        n[(1, 1)] = f64::NAN;
        assert!(solve4(&n, &Vector4::repeat(1.0)).is_none());
    }

    #[test]
    fn ldlt_rejects_indefinite_and_nan() {
        let mut s = Matrix4::<f64>::identity();
        s[(2, 2)] = -1.0;
        assert!(ldlt_solve(&s, &Vector4::repeat(1.0)).1);
        // Upper triangle is not read: a NaN there changes nothing.
        let mut u = Matrix4::<f64>::identity() * 2.0;
        u[(0, 3)] = f64::NAN;
        assert_eq!(
            ldlt_solve(&u, &Vector4::repeat(1.0)),
            (Vector4::repeat(0.5), false)
        );
        u[(3, 0)] = f64::NAN;
        assert!(ldlt_solve(&u, &Vector4::repeat(1.0)).1);
    }
}
