//! Tension distribution: the cable tensions `f` (m) that hold a wrench.
//!
//! For the `n x m` wrench matrix `W` of a pose (column `i` is
//! `(u_i ; (R b_i) x u_i)`, `u_i` the unit vector from attachment to exit)
//! and the external wrench `w` on the platform (n), the tensions solve
//! `W f + w = 0` within per-cable bounds `f_min <= f <= f_max`. The
//! redundancy `r = m - n >= 0` leaves an `r`-dimensional family of
//! solutions; the [`Method`]s choose one (`docs/statics.md`):
//!
//! - [`Method::ClosedForm`] (Pott 2009): `f = f_m - W^+ (w + W f_m)`, with
//!   `f_m = (f_min + f_max) / 2` and `W^+ = W^T (W W^T)^-1`: the solution
//!   closest to the middle of the bounds, feasible only if it falls within
//!   them (it can miss a feasible pose);
//! - [`Method::ImprovedClosedForm`]: the closed form, then, while a cable
//!   violates a bound, the cable with the largest violation is fixed at that
//!   bound and the closed form is recomputed with the remaining cables,
//!   until all are within their bounds or only `n` are left;
//! - [`Method::MinNorm`]: the feasible `f` of least `|f|^2` (a QP);
//! - [`Method::MaxMin`]: a feasible `f` with the largest smallest tension
//!   above the floor, `min_i (f_i - f_min_i)` (an LP).
//!
//! The **max-min margin** of a pose is the optimum of that LP,
//!
//! ```text
//! margin = max { t : W f + w = 0, f_min + t <= f <= f_max }
//! ```
//!
//! in N: a feasible distribution exists iff `margin >= 0`. It is `+inf`
//! where no cable has a finite `f_max` and the cables can pretension the
//! platform without bound, and `-inf` where even `f <= f_max` cannot hold
//! the wrench. The **margin of a distribution** `f` is its smallest distance
//! inside the bounds, `min_i min(f_i - f_min_i, f_max_i - f_i)` (negative
//! outside them).
//!
//! An infeasible pose is the typed error [`Error::Infeasible`], never a
//! clamped answer. [`TensionSolver`] keeps its buffers and solvers from
//! call to call, so that a loop over poses does not allocate, and
//! warm-starts `min_norm` along a trajectory (see [`TensionSolver::solve_into`]).
//!
//! ```
//! use cspr_core::nalgebra::DMatrix;
//! use cspr_core::statics::distribution::{Method, Problem, TensionSolver};
//! // A point mass held by three cables in the plane: W is 2 x 3.
//! let w = DMatrix::from_row_slice(2, 3, &[-0.6, 0.6, 0.0, 0.8, 0.8, -1.0]);
//! let weight = [0.0, -9.81];
//! let p = Problem::new(w.as_view(), &weight, &[1.0; 3], &[100.0; 3]).unwrap();
//! let d = TensionSolver::new(Method::MinNorm).solve(&p).unwrap();
//! let residual = &w * &d.tensions + cspr_core::nalgebra::DVector::from_row_slice(&weight);
//! assert!(residual.norm() < 1e-9 && d.tensions.min() >= 1.0 - 1e-9);
//! ```

use std::fmt;
use std::str::FromStr;

use nalgebra::DVector;

use super::conic::{Conic, Outcome, Program, SOLVER_TOL};
use super::problem::check_len;
pub use super::problem::Problem;
use super::simplex::SmallLp;
use crate::error::{Error, Result};
use crate::math::dense::cholesky_solve;

/// A tension-distribution method. [`Method::ALL`] and [`Method::name`] are
/// the one list of their names, which the bindings and the CLI read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// Pott's closed form `f = f_m - W^+ (w + W f_m)`.
    #[default]
    ClosedForm,
    /// The closed form, fixing the worst violated cable at its bound and
    /// recomputing with the others.
    ImprovedClosedForm,
    /// The feasible tensions of least Euclidean norm (QP).
    MinNorm,
    /// Feasible tensions with the largest smallest tension above `f_min` (LP).
    MaxMin,
}

impl Method {
    /// Every method, in the order of their names in the docs.
    pub const ALL: [Method; 4] = [
        Method::ClosedForm,
        Method::ImprovedClosedForm,
        Method::MinNorm,
        Method::MaxMin,
    ];

    /// The method's name: `"closed_form"`, `"improved_closed_form"`,
    /// `"min_norm"` or `"max_min"`.
    pub const fn name(self) -> &'static str {
        match self {
            Method::ClosedForm => "closed_form",
            Method::ImprovedClosedForm => "improved_closed_form",
            Method::MinNorm => "min_norm",
            Method::MaxMin => "max_min",
        }
    }

    /// The names of [`Method::ALL`], comma-separated (for messages).
    pub fn names() -> String {
        Method::ALL.map(Method::name).join(", ")
    }

    /// Whether the method finds a feasible distribution wherever one
    /// exists (`min_norm`, `max_min`), rather than possibly missing one
    /// (the closed forms).
    pub const fn is_exact(self) -> bool {
        matches!(self, Method::MinNorm | Method::MaxMin)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = Error;

    /// The method of a name of [`Method::ALL`]; another name is
    /// [`Error::InvalidArgument`] for `method`.
    fn from_str(s: &str) -> Result<Self> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                Error::invalid("method", s, format!("must be one of {}", Method::names()))
            })
    }
}

/// Tensions found by a [`Method`].
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution {
    /// The cable tensions `f` (m), N.
    pub tensions: DVector<f64>,
    /// Their margin ([`Problem::margin_of`]), N, `>= 0`.
    pub margin: f64,
}

/// Steps of the active-set method of `min_norm`, per cable, before
/// clarabel takes over.
const ACTIVE_SET_STEPS: usize = 4;

/// Relative size of the round-off the active-set method of `min_norm`
/// ignores when it asks whether a cable crosses its bound or a multiplier
/// has the wrong sign.
const ROUND_OFF: f64 = 1e-12;

/// Where a cable stands in an active-set computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fix {
    Free,
    Lower,
    Upper,
}

/// The buffers of the closed-form computations.
#[derive(Debug, Default, Clone)]
struct Work {
    /// `W_F W_F^T`, column-major n x n, then its Cholesky factor.
    gram: Vec<f64>,
    /// The right-hand side, then `y = (W_F W_F^T)^-1 rhs` (n).
    y: Vec<f64>,
    /// The cables' state (m).
    state: Vec<Fix>,
}

impl Work {
    /// `f` with the fixed cables at their bounds and the free ones
    /// `f_i = r_i - W_i^T y`, `y = (W_F W_F^T)^-1 (w + sum_fixed W_i f_i + sum_free W_i r_i)`,
    /// where `r_i = ref_mid ? (f_min_i + f_max_i) / 2 : 0`: the solution of
    /// `W f + w = 0` closest to `r` on the free cables. `false` if
    /// `W_F W_F^T` is singular.
    fn project(&mut self, p: &Problem<'_>, mid: bool, f: &mut [f64]) -> bool {
        // The common sizes get a copy with the loop bounds known to the
        // compiler, which unrolls them; the arithmetic, and so every bit
        // of the answer, is the same in each.
        match p.dof() {
            6 => self.project_n(6, p, mid, f),
            3 => self.project_n(3, p, mid, f),
            2 => self.project_n(2, p, mid, f),
            n => self.project_n(n, p, mid, f),
        }
    }

    /// [`Work::project`] for `n = p.dof()`.
    #[inline(always)]
    fn project_n(&mut self, n: usize, p: &Problem<'_>, mid: bool, f: &mut [f64]) -> bool {
        self.gram.clear();
        self.gram.resize(n * n, 0.0);
        self.y.clear();
        self.y.extend_from_slice(p.wrench);
        let Work { gram, y, state } = self;
        let y = &mut y[..n];
        // Each column of W is contiguous (the view's row stride is 1): the
        // loops read it as a slice instead of indexing the view.
        let w = &p.wrench_matrix;
        for (j, fj) in f.iter_mut().enumerate() {
            let column = w.column(j);
            let col = &column.as_slice()[..n];
            let value = match state[j] {
                Fix::Free if mid => 0.5 * (p.f_min[j] + p.f_max[j]),
                Fix::Free => 0.0,
                Fix::Lower => p.f_min[j],
                Fix::Upper => p.f_max[j],
            };
            *fj = value;
            for (yi, &wi) in y.iter_mut().zip(col) {
                *yi += wi * value;
            }
            if state[j] == Fix::Free {
                for (c, (&wc, gc)) in col.iter().zip(gram.chunks_exact_mut(n)).enumerate() {
                    for (g, &wr) in gc[c..].iter_mut().zip(&col[c..]) {
                        *g += wr * wc;
                    }
                }
            }
        }
        if !cholesky_solve(gram, n, y) {
            return false;
        }
        for (j, fj) in f.iter_mut().enumerate() {
            let column = w.column(j);
            let col = &column.as_slice()[..n];
            if state[j] == Fix::Free {
                let mut s = 0.0;
                for (&wi, &yi) in col.iter().zip(y.iter()) {
                    s += wi * yi;
                }
                *fj -= s;
            }
        }
        true
    }

    /// `W_j^T y` of the last [`Work::project`].
    fn wty(&self, p: &Problem<'_>, j: usize) -> f64 {
        p.wrench_matrix
            .column(j)
            .as_slice()
            .iter()
            .zip(&self.y)
            .map(|(w, y)| w * y)
            .sum()
    }
}

/// A tension-distribution solver of one [`Method`] that keeps its buffers,
/// its interior-point solvers and, for `min_norm`, the active set of its
/// last answer from call to call.
#[derive(Debug)]
pub struct TensionSolver {
    method: Method,
    work: Work,
    /// The QP of `min_norm`, set up on first use.
    qp: Option<Conic>,
    /// The LP of `max_min` and of the max-min margin, set up on first use.
    lp: Option<Conic>,
    /// The simplex that solves the max-min LP first.
    small: SmallLp,
    /// The tensions of the last max-min LP (m).
    lp_f: Vec<f64>,
    /// The active set of the last `min_norm` answer (empty: none).
    previous: Vec<Fix>,
    /// Whether `solve_into` tries `previous` first.
    warm: bool,
}

impl TensionSolver {
    /// A solver of `method`, warm-starting along trajectories.
    pub fn new(method: Method) -> Self {
        TensionSolver {
            method,
            work: Work::default(),
            qp: None,
            lp: None,
            small: SmallLp::default(),
            lp_f: Vec::new(),
            previous: Vec::new(),
            warm: true,
        }
    }

    /// The solver's method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Turns the warm start of `min_norm` on or off (on by default). Off,
    /// each answer depends on its problem alone, bit for bit, whatever was
    /// solved before; the batch functions use it off.
    pub fn set_warm_start(&mut self, warm: bool) {
        self.warm = warm;
        self.previous.clear();
    }

    /// Forgets the last answer (the next `min_norm` solve starts cold).
    pub fn forget(&mut self) {
        self.previous.clear();
    }

    /// Solves `p` with the solver's method, allocating the answer.
    pub fn solve(&mut self, p: &Problem<'_>) -> Result<Distribution> {
        let mut f = DVector::zeros(p.cables());
        let margin = self.solve_into(p, f.as_mut_slice())?;
        Ok(Distribution {
            tensions: f,
            margin,
        })
    }

    /// Solves `p` into `out` (m entries) and returns the answer's margin
    /// ([`Problem::margin_of`], >= 0 up to the solver's tolerance); no
    /// allocation once the solver has seen a problem of this shape.
    ///
    /// Errors: [`Error::Infeasible`] (with the margin documented there),
    /// [`Error::RankDeficient`] when `W W^T` is singular (closed forms),
    /// [`Error::InvalidArgument`] for `out` of the wrong length or for
    /// `max_min` with an unbounded optimum (no finite `f_max`), and
    /// [`Error::SolverFailed`].
    ///
    /// `min_norm` warm-starts: it first tries the active set (the cables at
    /// a bound) of its previous answer, solving the equality-constrained
    /// problem on it exactly and accepting it if it meets the optimality
    /// (KKT) conditions. Otherwise, and on a cold start, it runs the
    /// primal active-set method from the max-min LP's tensions, and only
    /// if that does not end, solves the QP with clarabel and polishes
    /// clarabel's answer the same way on its active set. Either way the
    /// cables at a bound are exactly at it. The max-min LP is solved by the
    /// certified simplex of `docs/statics.md`, with clarabel behind it.
    pub fn solve_into(&mut self, p: &Problem<'_>, out: &mut [f64]) -> Result<f64> {
        check_len("out", out.len(), p.cables())?;
        let margin = self.solve_unchecked(p, out)?;
        if out.iter().all(|f| f.is_finite()) {
            Ok(margin)
        } else {
            Err(overflow(self.method))
        }
    }

    fn solve_unchecked(&mut self, p: &Problem<'_>, out: &mut [f64]) -> Result<f64> {
        match self.method {
            Method::ClosedForm => self.closed_form(p, out, false),
            Method::ImprovedClosedForm => self.closed_form(p, out, true),
            Method::MinNorm => self.min_norm(p, out),
            Method::MaxMin => {
                let t = self.max_min_into(p, out)?;
                if t == f64::INFINITY {
                    return Err(Error::invalid(
                        "f_max",
                        "inf",
                        "max_min needs finite f_max: the cables can pretension the platform \
                         without bound at this pose",
                    ));
                }
                if t < 0.0 {
                    return Err(Error::Infeasible {
                        method: Method::MaxMin.name(),
                        margin: t,
                    });
                }
                Ok(p.margin_of(out))
            }
        }
    }

    /// The max-min margin of `p` (module doc), N: `>= 0` iff a feasible
    /// distribution exists; `+inf` or `-inf` as documented there.
    pub fn max_min_margin(&mut self, p: &Problem<'_>) -> Result<f64> {
        let margin = self.max_min_lp(p)?;
        if margin.is_nan() {
            return Err(overflow(Method::MaxMin));
        }
        Ok(margin)
    }

    /// The max-min LP's optimum `t` (`+inf` unbounded, `-inf` infeasible),
    /// with its tensions in `self.lp_f` where `t` is finite: the simplex of
    /// [`super::simplex`] where it certifies its answer, else clarabel.
    fn max_min_lp(&mut self, p: &Problem<'_>) -> Result<f64> {
        let m = p.cables();
        self.lp_f.clear();
        self.lp_f.resize(m, 0.0);
        if let Some(t) = self.small.max_min(p, &mut self.lp_f) {
            return Ok(t);
        }
        let lp = self.lp.get_or_insert_with(|| Conic::new(Program::MaxMin));
        let t = lp_margin(lp, p)?;
        if t.is_finite() {
            self.lp_f.copy_from_slice(&lp.x()[..m]);
        }
        Ok(t)
    }

    fn closed_form(&mut self, p: &Problem<'_>, f: &mut [f64], improved: bool) -> Result<f64> {
        let method = if improved {
            Method::ImprovedClosedForm
        } else {
            Method::ClosedForm
        };
        let (n, m) = (p.dof(), p.cables());
        if let Some(j) = p.f_max.iter().position(|u| !u.is_finite()) {
            return Err(Error::invalid(
                format!("f_max[{j}]"),
                p.f_max[j],
                format!("{method} needs finite bounds (it starts from their middle)"),
            ));
        }
        self.work.state.clear();
        self.work.state.resize(m, Fix::Free);
        let mut free = m;
        let mut last_margin = f64::NEG_INFINITY;
        loop {
            if !self.work.project(p, true, f) {
                if free < m {
                    // The cables left free cannot hold the wrench alone:
                    // the margin is that of the last tensions found.
                    return Err(Error::Infeasible {
                        method: method.name(),
                        margin: last_margin,
                    });
                }
                return Err(Error::RankDeficient {
                    what: method.name(),
                    rows: n,
                    cols: m,
                });
            }
            // The largest violation among the free cables (the first of equals).
            let mut worst = None;
            let mut violation = 0.0;
            for (j, &fj) in f.iter().enumerate() {
                if self.work.state[j] != Fix::Free {
                    continue;
                }
                if p.f_min[j] - fj > violation {
                    violation = p.f_min[j] - fj;
                    worst = Some((j, Fix::Lower));
                } else if fj - p.f_max[j] > violation {
                    violation = fj - p.f_max[j];
                    worst = Some((j, Fix::Upper));
                }
            }
            last_margin = p.margin_of(f);
            let Some((j, fix)) = worst else {
                return Ok(last_margin);
            };
            if !improved || free == n {
                return Err(Error::Infeasible {
                    method: method.name(),
                    margin: last_margin,
                });
            }
            self.work.state[j] = fix;
            free -= 1;
        }
    }

    /// The exact `min_norm` answer on the active set in `self.work.state`
    /// if it meets the KKT conditions (within a tolerance relative to the
    /// tensions), into `f`.
    fn min_norm_on_active_set(&mut self, p: &Problem<'_>, f: &mut [f64]) -> bool {
        let free = self.work.state.iter().filter(|s| **s == Fix::Free).count();
        if free < p.dof() || !self.work.project(p, false, f) {
            return false;
        }
        let scale = 1.0 + f.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let tol = 1e3 * SOLVER_TOL * scale;
        (0..p.cables()).all(|j| match self.work.state[j] {
            Fix::Free => f[j] >= p.f_min[j] - tol && f[j] <= p.f_max[j] + tol,
            // Stationarity f + W^T y - mu_lo + mu_hi = 0 with the bound's
            // multiplier >= 0.
            Fix::Lower => f[j] + self.work.wty(p, j) >= -tol,
            Fix::Upper => -(f[j] + self.work.wty(p, j)) >= -tol,
        })
    }

    /// The `min_norm` answer by the primal active-set method (Nocedal and
    /// Wright, Algorithm 16.3) from the feasible tensions of the max-min
    /// LP in `self.lp_f`. Each step solves the problem exactly with the
    /// cables of the working set fixed at their bounds ([`Work::project`]);
    /// a cable that would cross a bound on the way there stops the step and
    /// joins the set, and at the step's end a fixed cable whose multiplier
    /// has the wrong sign leaves it. It ends when every multiplier has its
    /// sign: the KKT conditions, checked again by
    /// [`TensionSolver::min_norm_on_active_set`]. `false`, with `f`
    /// unspecified, if it does not end within [`ACTIVE_SET_STEPS`] or a
    /// system is singular; clarabel then solves.
    fn min_norm_by_active_sets(&mut self, p: &Problem<'_>, f: &mut [f64]) -> bool {
        let m = p.cables();
        self.work.state.clear();
        self.work.state.resize(m, Fix::Free);
        for _ in 0..ACTIVE_SET_STEPS * m {
            if !self.work.project(p, false, f) {
                return false;
            }
            // The step from the current point `lp_f` towards `f`, cut at
            // the first bound it crosses by more than round-off (a cable
            // that only touches its bound, as symmetric poses have
            // several, stays free).
            let eps = ROUND_OFF * (1.0 + f.iter().fold(0.0_f64, |a, v| a.max(v.abs())));
            let current = &mut self.lp_f;
            let mut cut: Option<(usize, Fix, f64)> = None;
            for j in 0..m {
                if self.work.state[j] != Fix::Free {
                    continue;
                }
                let d = f[j] - current[j];
                let (bound, fix) = if f[j] < p.f_min[j] - eps {
                    (p.f_min[j], Fix::Lower)
                } else if f[j] > p.f_max[j] + eps {
                    (p.f_max[j], Fix::Upper)
                } else {
                    continue;
                };
                let alpha = ((bound - current[j]) / d).clamp(0.0, 1.0);
                if cut.map_or(true, |(_, _, a)| alpha < a) {
                    cut = Some((j, fix, alpha));
                }
            }
            if let Some((j, fix, alpha)) = cut {
                for (c, fj) in current.iter_mut().zip(f.iter()) {
                    *c += alpha * (fj - *c);
                }
                current[j] = if fix == Fix::Lower {
                    p.f_min[j]
                } else {
                    p.f_max[j]
                };
                self.work.state[j] = fix;
                continue;
            }
            current.copy_from_slice(f);
            // The fixed cable whose multiplier is most negative leaves.
            let mut worst: Option<(usize, f64)> = None;
            for (j, fj) in f.iter().enumerate() {
                let mu = match self.work.state[j] {
                    Fix::Free => continue,
                    Fix::Lower => fj + self.work.wty(p, j),
                    Fix::Upper => -(fj + self.work.wty(p, j)),
                };
                if mu < -eps && worst.map_or(true, |(_, w)| mu < w) {
                    worst = Some((j, mu));
                }
            }
            match worst {
                Some((j, _)) => self.work.state[j] = Fix::Free,
                None => return self.min_norm_on_active_set(p, f),
            }
        }
        false
    }

    fn min_norm(&mut self, p: &Problem<'_>, f: &mut [f64]) -> Result<f64> {
        let m = p.cables();
        if self.warm && self.previous.len() == m {
            self.work.state.clear();
            self.work.state.extend_from_slice(&self.previous);
            if self.min_norm_on_active_set(p, f) {
                return Ok(p.margin_of(f));
            }
        }
        self.previous.clear();
        let infeasible = |margin| Error::Infeasible {
            method: Method::MinNorm.name(),
            margin,
        };
        let margin = self.max_min_lp(p)?;
        if margin < 0.0 {
            return Err(infeasible(margin));
        }
        if margin.is_finite() && self.min_norm_by_active_sets(p, f) {
            if self.warm {
                self.previous.extend_from_slice(&self.work.state);
            }
            return Ok(p.margin_of(f));
        }
        let qp = self.qp.get_or_insert_with(|| Conic::new(Program::MinNorm));
        match qp.solve(p) {
            Outcome::Solved => {}
            Outcome::Infeasible => return Err(infeasible(margin)),
            // Unbounded cannot happen with the objective |f|^2.
            Outcome::Unbounded => {
                return Err(solver_failed(Method::MinNorm, "DualInfeasible".into()));
            }
            Outcome::Failed(status) => {
                return Err(solver_failed(Method::MinNorm, format!("{status:?}")));
            }
        }
        // The active set: a bound is active where its slack is below its
        // multiplier (complementarity makes one of them about zero).
        let n = p.dof();
        let (s, z) = (qp.slack(), qp.dual());
        let mut upper_row = n + m;
        self.work.state.clear();
        for j in 0..m {
            let mut fix = Fix::Free;
            if s[n + j] < z[n + j] {
                fix = Fix::Lower;
            }
            if p.f_max[j].is_finite() {
                if s[upper_row] < z[upper_row] {
                    fix = Fix::Upper;
                }
                upper_row += 1;
            }
            self.work.state.push(fix);
        }
        let x_ok = qp.x().len() == m;
        if !x_ok {
            return Err(solver_failed(Method::MinNorm, "no solution".into()));
        }
        if self.min_norm_on_active_set(p, f) {
            if self.warm {
                self.previous.extend_from_slice(&self.work.state);
            }
        } else {
            let qp = self.qp.as_ref().expect("set up above");
            f.copy_from_slice(qp.x());
        }
        let margin = p.margin_of(f);
        Ok(margin)
    }

    /// The max-min LP into `f`; returns its optimum `t` (`+inf` unbounded,
    /// `-inf` infeasible; `f` then unspecified).
    fn max_min_into(&mut self, p: &Problem<'_>, f: &mut [f64]) -> Result<f64> {
        let t = self.max_min_lp(p)?;
        if t.is_finite() {
            f.copy_from_slice(&self.lp_f);
        }
        Ok(t)
    }
}

/// Solves the max-min LP; its optimum `t`.
fn lp_margin(lp: &mut Conic, p: &Problem<'_>) -> Result<f64> {
    match lp.solve(p) {
        Outcome::Solved => Ok(lp.x()[p.cables()]),
        Outcome::Infeasible => Ok(f64::NEG_INFINITY),
        // `t <= f_max_j - f_min_j` bounds the LP when every f_max is finite:
        // an unbounded answer then is the solver losing the problem's scale.
        Outcome::Unbounded if p.f_max.iter().all(|f| f.is_finite()) => Err(solver_failed(
            Method::MaxMin,
            "reported unbounded although every f_max is finite".into(),
        )),
        Outcome::Unbounded => Ok(f64::INFINITY),
        Outcome::Failed(status) => Err(solver_failed(Method::MaxMin, format!("{status:?}"))),
    }
}

/// The error of an answer that is not finite although every input is.
fn overflow(method: Method) -> Error {
    solver_failed(
        method,
        "the answer is not finite: the inputs are so large that they overflow it".into(),
    )
}

fn solver_failed(method: Method, status: String) -> Error {
    Error::SolverFailed {
        method: method.name(),
        status,
    }
}

/// The tensions of `method` for `p` (a one-off [`TensionSolver`]).
pub fn distribute(method: Method, p: &Problem<'_>) -> Result<Distribution> {
    TensionSolver::new(method).solve(p)
}

/// The max-min margin of `p` (module doc), N.
pub fn max_min_margin(p: &Problem<'_>) -> Result<f64> {
    TensionSolver::new(Method::MaxMin).max_min_margin(p)
}

#[cfg(test)]
#[path = "distribution_tests.rs"]
mod tests;
