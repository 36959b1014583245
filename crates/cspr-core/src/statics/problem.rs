//! One tension-distribution problem, checked: the wrench matrix, the
//! external wrench and the cable bounds that [`super::distribution`] and its
//! LP/QP solver read.

use nalgebra::DMatrixView;

use crate::error::{Error, Result};

/// One tension-distribution problem: `W f + w = 0`, `f_min <= f <= f_max`.
/// Build it with [`Problem::new`], which checks it.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// The `n x m` wrench matrix `W` (n degrees of freedom, m cables), in
    /// its rows N per N (forces) and m (moments).
    pub wrench_matrix: DMatrixView<'a, f64>,
    /// The external wrench `w` on the platform (n): N and N m.
    pub wrench: &'a [f64],
    /// Lowest tension of each cable (m), N; finite.
    pub f_min: &'a [f64],
    /// Highest tension of each cable (m), N; `>= f_min`, may be `+inf`.
    pub f_max: &'a [f64],
}

impl<'a> Problem<'a> {
    /// Checks and bundles a problem: `W` has `n >= 1` rows and `m >= n`
    /// columns, all finite; `wrench` has `n` finite entries; `f_min` and
    /// `f_max` have `m` entries, `f_min` finite, `f_max` not NaN, and
    /// `f_min <= f_max`. Each error names the argument and the value.
    pub fn new(
        wrench_matrix: DMatrixView<'a, f64>,
        wrench: &'a [f64],
        f_min: &'a [f64],
        f_max: &'a [f64],
    ) -> Result<Self> {
        let (dof, cables) = wrench_matrix.shape();
        if dof == 0 {
            return Err(Error::invalid(
                "wrench_matrix",
                "0 rows",
                "needs at least one row",
            ));
        }
        if cables < dof {
            return Err(Error::invalid(
                "wrench_matrix",
                format!("{dof}x{cables}"),
                format!(
                    "needs at least as many cables (columns) as degrees of freedom (rows): \
                     redundancy {cables} - {dof} < 0"
                ),
            ));
        }
        for j in 0..cables {
            let column = wrench_matrix.column(j);
            if let Some(i) = column.as_slice().iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    field: format!("wrench_matrix[{i}, {j}]"),
                    value: column[i],
                });
            }
        }
        check_len("wrench", wrench.len(), dof)?;
        check_len("f_min", f_min.len(), cables)?;
        check_len("f_max", f_max.len(), cables)?;
        crate::error::check_all_finite("wrench", wrench)?;
        crate::error::check_all_finite("f_min", f_min)?;
        for (i, (&lo, &hi)) in f_min.iter().zip(f_max).enumerate() {
            if hi.is_nan() {
                return Err(Error::NonFinite {
                    field: format!("f_max[{i}]"),
                    value: hi,
                });
            }
            if lo > hi {
                return Err(Error::invalid(
                    format!("f_min[{i}]"),
                    lo,
                    format!("must be <= f_max[{i}] = {hi}"),
                ));
            }
        }
        Ok(Problem {
            wrench_matrix,
            wrench,
            f_min,
            f_max,
        })
    }

    /// Degrees of freedom `n` (rows of `W`).
    pub fn dof(&self) -> usize {
        self.wrench_matrix.nrows()
    }

    /// Cables `m` (columns of `W`).
    pub fn cables(&self) -> usize {
        self.wrench_matrix.ncols()
    }

    /// Redundancy `r = m - n`.
    pub fn redundancy(&self) -> usize {
        self.cables() - self.dof()
    }

    /// The margin of tensions `f`: `min_i min(f_i - f_min_i, f_max_i - f_i)`,
    /// N; `>= 0` iff `f` is within the bounds.
    pub fn margin_of(&self, f: &[f64]) -> f64 {
        f.iter()
            .zip(self.f_min.iter().zip(self.f_max))
            .map(|(&fi, (&lo, &hi))| (fi - lo).min(hi - fi))
            .fold(f64::INFINITY, f64::min)
    }
}

/// `Ok` when `field` has `expected` entries, else an error naming it.
pub(crate) fn check_len(field: &str, len: usize, expected: usize) -> Result<()> {
    if len == expected {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("{len} entries"),
            format!("must have {expected} entries"),
        ))
    }
}
