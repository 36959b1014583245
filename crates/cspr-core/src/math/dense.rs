//! Small dense linear algebra of any size, in place on caller-owned
//! buffers, so that a loop over many poses does not allocate.

/// Relative size of the smallest pivot of [`cholesky_solve`]: a pivot below
/// `PIVOT_TOL` times the largest diagonal entry means the matrix is not
/// (numerically) positive definite.
pub const PIVOT_TOL: f64 = 1e-13;

/// Solves `A x = b` for a symmetric positive definite `n x n` matrix `A`
/// stored column-major in `a` (`a[i + n j] = A_ij`; only the lower
/// triangle is read), in place: on return `a` holds the Cholesky factor in
/// its lower triangle and `b` holds `x`.
///
/// Returns `false`, leaving `b` unspecified, when a pivot is below
/// [`PIVOT_TOL`] times the largest diagonal entry (or not finite): `A` is
/// singular or not positive definite.
///
/// ```
/// use cspr_core::math::dense::cholesky_solve;
/// let mut a = [4.0, 2.0, 2.0, 3.0]; // [[4, 2], [2, 3]]
/// let mut b = [2.0, 1.0];
/// assert!(cholesky_solve(&mut a, 2, &mut b));
/// assert!((b[0] - 0.5).abs() < 1e-15 && b[1].abs() < 1e-15);
/// ```
#[inline(always)]
pub fn cholesky_solve(a: &mut [f64], n: usize, b: &mut [f64]) -> bool {
    debug_assert!(a.len() >= n * n && b.len() >= n);
    let scale = (0..n).map(|i| a[i + n * i]).fold(0.0_f64, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for j in 0..n {
        let mut d = a[j + n * j];
        for k in 0..j {
            d -= a[j + n * k] * a[j + n * k];
        }
        if d.is_nan() || d <= PIVOT_TOL * scale {
            return false;
        }
        let d = d.sqrt();
        a[j + n * j] = d;
        for i in j + 1..n {
            let mut s = a[i + n * j];
            for k in 0..j {
                s -= a[i + n * k] * a[j + n * k];
            }
            a[i + n * j] = s / d;
        }
    }
    // L y = b, then L^T x = y.
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i + n * k] * b[k];
        }
        b[i] = s / a[i + n * i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k + n * i] * b[k];
        }
        b[i] = s / a[i + n * i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use proptest::prelude::*;

    proptest! {
        /// The solution of a random SPD system agrees with nalgebra's.
        #[test]
        fn agrees_with_nalgebra(n in 1usize..8, seed in proptest::collection::vec(-1.0f64..1.0, 64 + 8)) {
            let m = DMatrix::from_fn(n, n, |i, j| seed[i + 8 * j]);
            let spd = &m * m.transpose() + DMatrix::identity(n, n) * 0.1;
            let rhs: Vec<f64> = (0..n).map(|i| seed[64 + i]).collect();
            let expected = spd.clone().cholesky().unwrap().solve(&nalgebra::DVector::from_vec(rhs.clone()));
            let mut a = spd.as_slice().to_vec();
            let mut b = rhs;
            prop_assert!(cholesky_solve(&mut a, n, &mut b));
            for i in 0..n {
                prop_assert!((b[i] - expected[i]).abs() <= 1e-10 * (1.0 + expected[i].abs()));
            }
        }
    }

    #[test]
    fn singular_is_refused() {
        // [[1, 1], [1, 1]] is singular; a zero matrix has no scale.
        assert!(!cholesky_solve(
            &mut [1.0, 1.0, 1.0, 1.0],
            2,
            &mut [1.0, 0.0]
        ));
        assert!(!cholesky_solve(&mut [0.0; 4], 2, &mut [1.0, 0.0]));
        assert!(!cholesky_solve(
            &mut [f64::NAN, 0.0, 0.0, 1.0],
            2,
            &mut [1.0, 0.0]
        ));
    }
}
