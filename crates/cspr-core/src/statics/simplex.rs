//! The max-min LP of a small redundancy by a dense simplex in the null
//! space of `W`: the fast path of [`super::distribution`], which falls
//! back on clarabel ([`super::conic`]) wherever this one cannot certify
//! its answer.
//!
//! The tensions that balance the wrench are `f = f0 + N lambda`: `f0` the
//! least-norm solution of `W f = -w` and `N` (m x r) an orthonormal basis of
//! the null space of `W`, both from a modified Gram-Schmidt on the rows of
//! `W` (twice, which keeps the basis orthonormal to round-off). In
//! `x = (lambda, t)` (d = r + 1 entries) the LP
//!
//! ```text
//! max t  s.t.  t - N_j lambda <= f0_j - f_min_j,   N_j lambda <= f_max_j - f0_j
//! ```
//!
//! has `p <= 2 m` rows `a_k^T x <= b_k`. Its dual, `min b^T z` subject to
//! `sum_k z_k a_k = e_t`, `z >= 0`, has only `d` equality rows: a tableau of
//! `d x (p + d)` solved by the two-phase simplex, by Dantzig's rule and then
//! Bland's, which cannot cycle. At the dual optimum the `d` rows of its basis are the
//! active rows of the primal vertex `x`.
//!
//! The answer is **certified**: `x` must meet every primal row within a
//! tolerance relative to the data, and the dual basis is feasible by
//! construction, so that `t = b^T z` closes the duality gap. Anything else
//! (a rank-deficient `W`, an unbounded or infeasible LP, a stall) returns
//! `None`, and clarabel decides.

use super::problem::Problem;

/// Largest redundancy the simplex takes; beyond it clarabel solves.
pub(crate) const MAX_REDUNDANCY: usize = 8;

/// Pivots allowed per phase before giving up (Bland's rule terminates in
/// far fewer on the problems of this size).
const MAX_PIVOTS: usize = 500;

/// Pivots by Dantzig's rule before Bland's takes over.
const DANTZIG_PIVOTS: usize = 50;

/// Smallest tableau entry the ratio test pivots on (the rows `a_k` have
/// entries of size at most 1).
const PIVOT_EPS: f64 = 1e-11;

/// Relative tolerance of the reduced costs and of the certificate.
const REL_TOL: f64 = 1e-12;

/// The buffers of the simplex, kept from solve to solve.
#[derive(Debug, Default, Clone)]
pub(crate) struct SmallLp {
    /// Column-major m x m: columns `0..n` an orthonormal basis of the row
    /// space of `W`, columns `n..m` of its null space.
    q: Vec<f64>,
    /// Row-major n x n lower-triangular `L` with `W = L Q_row^T`.
    l: Vec<f64>,
    /// The least-norm solution `f0` (m); while the bases are built, the
    /// squared remainders of the unit vectors.
    f0: Vec<f64>,
    /// Scratch vector (m).
    v: Vec<f64>,
    /// Primal rows, row-major p x d.
    a: Vec<f64>,
    /// Primal right-hand sides (p).
    b: Vec<f64>,
    /// The tableau, row-major (d + 1) x (p + d + 1): d constraint rows,
    /// then the reduced costs; the last column is the right-hand side.
    tab: Vec<f64>,
    /// Column of each tableau row's basic variable (d).
    basis: Vec<usize>,
    /// The d x d system of the active rows, then its solution.
    sys: Vec<f64>,
    x: Vec<f64>,
}

impl SmallLp {
    /// Solves the max-min LP of `p` into `f` and returns its optimum `t`,
    /// or `None` where the answer cannot be certified here.
    pub(crate) fn max_min(&mut self, p: &Problem<'_>, f: &mut [f64]) -> Option<f64> {
        let (n, m) = (p.dof(), p.cables());
        let r = m - n;
        if r > MAX_REDUNDANCY || !self.bases(p) {
            return None;
        }
        self.rows(p);
        let d = r + 1;
        let rows = self.b.len();
        let scale = 1.0 + self.b.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        if !self.solve_dual(d, rows, scale) {
            return None;
        }
        if !self.vertex(d) {
            return None;
        }
        // The certificate: the dual basis solves sum_k z_k a_k = e_t with
        // z >= 0, and x meets every primal row; then t = b^T z.
        let width = rows + d + 1;
        for i in 0..d {
            let z = self.tab[i * width + width - 1];
            if z.is_nan() || z < -1e-12 {
                return None;
            }
        }
        for c in 0..d {
            let sum: f64 = (0..d)
                .map(|i| self.tab[i * width + width - 1] * self.a[self.basis[i] * d + c])
                .sum();
            let target = if c == r { 1.0 } else { 0.0 };
            if (sum - target).is_nan() || (sum - target).abs() > 1e-9 {
                return None;
            }
        }
        let tol = 1e3 * REL_TOL * scale;
        for k in 0..rows {
            let ax: f64 = (0..d).map(|i| self.a[k * d + i] * self.x[i]).sum();
            if ax.is_nan() || ax > self.b[k] + tol {
                return None;
            }
        }
        for (j, fj) in f.iter_mut().enumerate() {
            let mut s = self.f0[j];
            for i in 0..r {
                s += self.q[j + m * (n + i)] * self.x[i];
            }
            *fj = s;
        }
        Some(self.x[r])
    }

    /// The orthonormal bases and `f0`; `false` if `W` is (numerically) rank
    /// deficient.
    fn bases(&mut self, p: &Problem<'_>) -> bool {
        let (n, m) = (p.dof(), p.cables());
        let w = &p.wrench_matrix;
        self.q.clear();
        self.q.resize(m * m, 0.0);
        self.l.clear();
        self.l.resize(n * n, 0.0);
        self.v.clear();
        self.v.resize(m, 0.0);
        for k in 0..n {
            let row_norm = (0..m).map(|j| w[(k, j)] * w[(k, j)]).sum::<f64>().sqrt();
            for j in 0..m {
                self.q[j + m * k] = w[(k, j)];
            }
            for _pass in 0..2 {
                for i in 0..k {
                    let c = dot(&self.q, m, i, k);
                    axpy(&mut self.q, m, -c, i, k);
                    self.l[k * n + i] += c;
                }
            }
            let norm = dot(&self.q, m, k, k).sqrt();
            if !(norm > 1e-10 * row_norm && norm.is_finite()) {
                return false;
            }
            for j in 0..m {
                self.q[j + m * k] /= norm;
            }
            self.l[k * n + k] = norm;
        }
        // The null space: each column is the unit vector whose remainder
        // after the columns so far is largest. The squared remainders are
        // the diagonal of the projector on their complement, kept in `v`;
        // they sum to the columns still missing, so the largest is at least
        // 1/m of one.
        self.f0.clear();
        self.f0.resize(m, 1.0);
        for col in 0..n {
            for j in 0..m {
                self.f0[j] -= self.q[j + m * col] * self.q[j + m * col];
            }
        }
        for col in n..m {
            let (e, best) =
                self.f0
                    .iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |a, (j, &v)| if v > a.1 { (j, v) } else { a },
                    );
            if best.is_nan() || best < 0.25 / m as f64 {
                return false;
            }
            self.remainder(m, col, e);
            let norm = self.v.iter().map(|x| x * x).sum::<f64>().sqrt();
            for j in 0..m {
                let x = self.v[j] / norm;
                self.q[j + m * col] = x;
                self.f0[j] -= x * x;
            }
        }
        // f0 = Q_row c with L c = -w.
        self.f0.clear();
        self.f0.resize(m, 0.0);
        self.x.clear();
        self.x.resize(n, 0.0);
        for k in 0..n {
            let mut s = -p.wrench[k];
            for i in 0..k {
                s -= self.l[k * n + i] * self.x[i];
            }
            self.x[k] = s / self.l[k * n + k];
        }
        for k in 0..n {
            for j in 0..m {
                self.f0[j] += self.q[j + m * k] * self.x[k];
            }
        }
        self.f0.iter().all(|v| v.is_finite())
    }

    /// `self.v` = unit vector `e` less its projection, twice, on the first
    /// `cols` columns of `q`.
    fn remainder(&mut self, m: usize, cols: usize, e: usize) {
        self.v.fill(0.0);
        self.v[e] = 1.0;
        for _pass in 0..2 {
            for i in 0..cols {
                let c: f64 = (0..m).map(|j| self.q[j + m * i] * self.v[j]).sum();
                for j in 0..m {
                    self.v[j] -= c * self.q[j + m * i];
                }
            }
        }
    }

    /// The primal rows `a_k^T x <= b_k` (module doc).
    fn rows(&mut self, p: &Problem<'_>) {
        let (n, m) = (p.dof(), p.cables());
        let r = m - n;
        let d = r + 1;
        self.a.clear();
        self.b.clear();
        for j in 0..m {
            for i in 0..r {
                self.a.push(-self.q[j + m * (n + i)]);
            }
            self.a.push(1.0);
            self.b.push(self.f0[j] - p.f_min[j]);
        }
        for j in 0..m {
            if p.f_max[j].is_finite() {
                for i in 0..r {
                    self.a.push(self.q[j + m * (n + i)]);
                }
                self.a.push(0.0);
                self.b.push(p.f_max[j] - self.f0[j]);
            }
        }
        debug_assert_eq!(self.a.len(), d * self.b.len());
    }

    /// The two-phase simplex on the dual; `true` at a dual optimum with no
    /// artificial variable left in the basis.
    fn solve_dual(&mut self, d: usize, rows: usize, scale: f64) -> bool {
        let width = rows + d + 1;
        // d constraint rows, then the reduced costs (their last entry minus
        // the objective).
        self.tab.clear();
        self.tab.resize((d + 1) * width, 0.0);
        self.basis.clear();
        for i in 0..d {
            for k in 0..rows {
                self.tab[i * width + k] = self.a[k * d + i];
            }
            self.tab[i * width + rows + i] = 1.0;
            self.basis.push(rows + i);
        }
        // The right-hand side e_t (>= 0, as phase 1 needs).
        self.tab[(d - 1) * width + width - 1] = 1.0;
        // Phase 1: minimise the sum of the artificial variables, whose
        // reduced costs are those of the z columns less every row.
        for k in 0..rows {
            self.tab[d * width + k] = -(0..d).map(|i| self.tab[i * width + k]).sum::<f64>();
        }
        self.tab[d * width + width - 1] = -1.0;
        if !self.simplex(d, rows, rows + d, 1.0) {
            return false;
        }
        if -self.tab[d * width + width - 1] > 1e-9 {
            // The dual is infeasible: the primal is unbounded or infeasible.
            return false;
        }
        // Drive the artificial variables left at zero out of the basis.
        for i in 0..d {
            if self.basis[i] < rows {
                continue;
            }
            let Some(k) = (0..rows)
                .filter(|k| !self.basis.contains(k))
                .find(|&k| self.tab[i * width + k].abs() > 1e-9)
            else {
                return false;
            };
            self.pivot(d, width, i, k);
        }
        // Phase 2: minimise b^T z; the reduced costs b_k - sum_i b_B(i) T_ik.
        for k in 0..width {
            let mut rc = if k < rows { self.b[k] } else { 0.0 };
            for i in 0..d {
                rc -= self.b[self.basis[i]] * self.tab[i * width + k];
            }
            self.tab[d * width + k] = rc;
        }
        self.simplex(d, rows, rows, scale)
    }

    /// The simplex over the columns `0..enter` of the tableau: Dantzig's
    /// rule (the most negative reduced cost enters) for the first
    /// [`DANTZIG_PIVOTS`] pivots, then Bland's (the first negative one),
    /// which cannot cycle. `true` at an optimum, `false` if unbounded or
    /// stalled.
    fn simplex(&mut self, d: usize, rows: usize, enter: usize, scale: f64) -> bool {
        let width = rows + d + 1;
        let tol = REL_TOL * scale;
        for pivots in 0..MAX_PIVOTS {
            let costs = &self.tab[d * width..d * width + enter];
            let entering = if pivots < DANTZIG_PIVOTS {
                costs
                    .iter()
                    .enumerate()
                    .filter(|(_, &rc)| rc < -tol)
                    .fold(None, |a: Option<(usize, f64)>, (k, &rc)| match a {
                        Some((_, best)) if best <= rc => a,
                        _ => Some((k, rc)),
                    })
                    .map(|(k, _)| k)
            } else {
                costs.iter().position(|&rc| rc < -tol)
            };
            let Some(k) = entering else {
                return true;
            };
            // The ratio test; ties go to the smallest basic column.
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..d {
                let t = self.tab[i * width + k];
                if t > PIVOT_EPS {
                    let ratio = self.tab[i * width + width - 1] / t;
                    let better = match leave {
                        None => true,
                        Some((l, best)) => {
                            ratio < best || (ratio == best && self.basis[i] < self.basis[l])
                        }
                    };
                    if better {
                        leave = Some((i, ratio));
                    }
                }
            }
            let Some((i, _)) = leave else {
                return false;
            };
            self.pivot(d, width, i, k);
        }
        false
    }

    /// Pivots the tableau (its d rows and the reduced costs) on row `i`,
    /// column `k`.
    fn pivot(&mut self, d: usize, width: usize, i: usize, k: usize) {
        let piv = self.tab[i * width + k];
        for c in 0..width {
            self.tab[i * width + c] /= piv;
        }
        for r in 0..=d {
            if r == i {
                continue;
            }
            let factor = self.tab[r * width + k];
            if factor != 0.0 {
                for c in 0..width {
                    self.tab[r * width + c] -= factor * self.tab[i * width + c];
                }
            }
        }
        self.basis[i] = k;
    }

    /// The primal vertex `x` (d) where the dual basis's rows are active;
    /// `false` if their system is singular.
    fn vertex(&mut self, d: usize) -> bool {
        self.sys.clear();
        self.x.clear();
        for i in 0..d {
            let k = self.basis[i];
            self.sys.extend_from_slice(&self.a[k * d..(k + 1) * d]);
            self.x.push(self.b[k]);
        }
        // Gaussian elimination with partial pivoting, row-major d x d.
        for c in 0..d {
            let (piv, big) = (c..d)
                .map(|r| (r, self.sys[r * d + c].abs()))
                .fold((c, -1.0), |a, b| if b.1 > a.1 { b } else { a });
            if big.is_nan() || big <= 1e-12 {
                return false;
            }
            if piv != c {
                for j in 0..d {
                    self.sys.swap(c * d + j, piv * d + j);
                }
                self.x.swap(c, piv);
            }
            for r in c + 1..d {
                let factor = self.sys[r * d + c] / self.sys[c * d + c];
                for j in c..d {
                    self.sys[r * d + j] -= factor * self.sys[c * d + j];
                }
                self.x[r] -= factor * self.x[c];
            }
        }
        for c in (0..d).rev() {
            let mut s = self.x[c];
            for j in c + 1..d {
                s -= self.sys[c * d + j] * self.x[j];
            }
            self.x[c] = s / self.sys[c * d + c];
        }
        self.x.iter().all(|v| v.is_finite())
    }
}

/// `q_a^T q_b` of two columns of the column-major `q` with `m` rows.
fn dot(q: &[f64], m: usize, a: usize, b: usize) -> f64 {
    (0..m).map(|j| q[j + m * a] * q[j + m * b]).sum()
}

/// `q_b += c q_a`.
fn axpy(q: &mut [f64], m: usize, c: f64, a: usize, b: usize) {
    for j in 0..m {
        q[j + m * b] += c * q[j + m * a];
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;
    use proptest::prelude::*;

    use super::*;
    use crate::statics::conic::{Conic, Outcome, Program};
    use crate::statics::test_robots::{
        ipanema_grid, ipanema_wrench_matrix, random_problem, RandomProblem, BENCH_WRENCH,
    };

    /// clarabel's optimum of the max-min LP.
    fn clarabel(p: &Problem<'_>) -> Option<f64> {
        let mut lp = Conic::new(Program::MaxMin);
        match lp.solve(p) {
            Outcome::Solved => Some(lp.x()[p.cables()]),
            _ => None,
        }
    }

    /// Where the simplex answers, its optimum is clarabel's and its
    /// tensions balance the wrench with every cable at least `t` above its
    /// floor and within its ceiling.
    fn agrees(p: &Problem<'_>) -> bool {
        let mut f = vec![0.0; p.cables()];
        let Some(t) = SmallLp::default().max_min(p, &mut f) else {
            return false;
        };
        let scale = 1.0 + f.iter().fold(t.abs(), |a, v| a.max(v.abs()));
        let reference = clarabel(p).expect("clarabel solves what the simplex certifies");
        assert!(
            (t - reference).abs() <= 1e-7 * scale,
            "simplex {t} vs clarabel {reference}"
        );
        for i in 0..p.dof() {
            let r: f64 = (0..p.cables())
                .map(|j| p.wrench_matrix[(i, j)] * f[j])
                .sum::<f64>()
                + p.wrench[i];
            assert!(r.abs() <= 1e-9 * scale, "residual {r} in row {i}");
        }
        for (j, fj) in f.iter().enumerate() {
            assert!(fj - p.f_min[j] >= t - 1e-9 * scale, "cable {j}");
            assert!(*fj <= p.f_max[j] + 1e-9 * scale, "cable {j}");
        }
        true
    }

    #[test]
    fn ipanema_poses_are_certified_and_agree_with_clarabel() {
        // Poses of the statics bench's box, both feasible and not: the
        // simplex answers every one of them, so the bench times it.
        let (mut certified, mut total) = (0, 0);
        for w in ipanema_grid() {
            let p = Problem::new(w.as_view(), &BENCH_WRENCH, &[1.0; 8], &[100.0; 8]).unwrap();
            total += 1;
            certified += agrees(&p) as usize;
        }
        assert_eq!(certified, total);
    }

    #[test]
    fn a_rank_deficient_wrench_matrix_is_left_to_clarabel() {
        let mut w = ipanema_wrench_matrix(Vector3::new(0.1, 0.2, 1.0));
        let row = w.row(0).clone_owned();
        w.set_row(1, &row);
        let p = Problem::new(w.as_view(), &[0.0; 6], &[1.0; 8], &[10.0; 8]).unwrap();
        assert_eq!(SmallLp::default().max_min(&p, &mut [0.0; 8]), None);
    }

    #[test]
    fn an_unbounded_lp_is_left_to_clarabel() {
        // No f_max: the cables pretension the platform without bound.
        let w = ipanema_wrench_matrix(Vector3::new(0.0, 0.0, 1.0));
        let inf = [f64::INFINITY; 8];
        let p = Problem::new(w.as_view(), &[0.0; 6], &[1.0; 8], &inf).unwrap();
        assert_eq!(SmallLp::default().max_min(&p, &mut [0.0; 8]), None);
    }

    fn check(rp: &RandomProblem) {
        agrees(&rp.problem());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        /// On random robots and wrenches, every certified answer is clarabel's.
        #[test]
        fn random_problems_agree_with_clarabel(rp in random_problem()) {
            check(&rp);
        }
    }
}
