//! The quadratic and linear programs of the tension distribution, solved by
//! clarabel (an interior-point solver in pure Rust).
//!
//! For `m` cables and `n` degrees of freedom, with the external wrench `w`:
//!
//! - [`Program::MinNorm`]: minimise `|f|^2 / 2` over `f` (m) subject to
//!   `W f = -w` and `f_min <= f <= f_max`;
//! - [`Program::MaxMin`]: maximise `t` over `(f, t)` (m + 1) subject to
//!   `W f = -w`, `f - f_min >= t` and `f <= f_max`.
//!
//! In clarabel's form `A x + s = b, s in K`, the rows are the `n`
//! equations (zero cone), then `m` lower bounds and one upper bound per
//! cable whose `f_max` is finite (nonnegative cone). A solver is set up
//! once per problem shape; the next problem of the same shape only
//! overwrites its numbers (`update_A`, `update_b`), which reuses the
//! symbolic factorisation and allocates nothing. Equilibration and presolve
//! are off, so that the answer depends on the problem's numbers alone, not
//! on the problems solved before it (a test checks this bit for bit).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::problem::Problem;

/// Relative and absolute tolerances of the interior-point solves (duality
/// gap, feasibility).
pub(crate) const SOLVER_TOL: f64 = 1e-10;

/// Which program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Program {
    /// Least squares tensions within the bounds (a QP).
    MinNorm,
    /// The largest smallest tension above `f_min` (an LP).
    MaxMin,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Outcome {
    /// Solved: [`Conic::x`], [`Conic::slack`] and [`Conic::dual`] hold the answer.
    Solved,
    /// No `f` meets the constraints.
    Infeasible,
    /// The objective is unbounded (max-min with no finite `f_max` on the
    /// cables that can pretension the platform).
    Unbounded,
    /// The solver stopped for another reason.
    Failed(SolverStatus),
}

/// The shape a solver was set up for.
#[derive(Debug, Clone, PartialEq)]
struct Shape {
    dof: usize,
    cables: usize,
    /// Whether cable `i` has a finite `f_max` (an upper-bound row).
    upper: Vec<bool>,
}

/// A reusable solver of one [`Program`].
pub(crate) struct Conic {
    program: Program,
    shape: Option<Shape>,
    solver: Option<DefaultSolver<f64>>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
}

impl std::fmt::Debug for Conic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Conic")
            .field("program", &self.program)
            .field("shape", &self.shape)
            .finish_non_exhaustive()
    }
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .equilibrate_enable(false)
        .input_sparse_dropzeros(false)
        .tol_gap_abs(SOLVER_TOL)
        .tol_gap_rel(SOLVER_TOL)
        .tol_feas(SOLVER_TOL)
        .build()
        .expect("the solver settings are valid")
}

impl Conic {
    /// A solver of `program`, set up on its first problem.
    pub(crate) fn new(program: Program) -> Self {
        Conic {
            program,
            shape: None,
            solver: None,
            a: CscMatrix::new(0, 0, vec![0], vec![], vec![]),
            b: Vec::new(),
        }
    }

    fn variables(&self, cables: usize) -> usize {
        match self.program {
            Program::MinNorm => cables,
            Program::MaxMin => cables + 1,
        }
    }

    /// Writes the problem's numbers into `self.a` (whose pattern matches
    /// `shape`) and `self.b`.
    fn fill(&mut self, p: &Problem<'_>) {
        let (dof, cables) = (p.dof(), p.cables());
        let w = &p.wrench_matrix;
        let mut k = 0;
        for j in 0..cables {
            for i in 0..dof {
                self.a.nzval[k] = w[(i, j)];
                k += 1;
            }
            self.a.nzval[k] = -1.0;
            k += 1;
            if p.f_max[j].is_finite() {
                self.a.nzval[k] = 1.0;
                k += 1;
            }
        }
        // The t column's entries are constant ones.
        self.b.clear();
        self.b.extend(p.wrench.iter().map(|v| -v));
        self.b.extend(p.f_min.iter().map(|v| -v));
        self.b
            .extend(p.f_max.iter().copied().filter(|v| v.is_finite()));
    }

    /// Sets up `self.a`'s pattern and a new solver for `p`'s shape.
    fn set_up(&mut self, p: &Problem<'_>, shape: Shape) {
        let (dof, cables) = (shape.dof, shape.cables);
        let uppers = shape.upper.iter().filter(|u| **u).count();
        let rows = dof + cables + uppers;
        let vars = self.variables(cables);
        let mut colptr = Vec::with_capacity(vars + 1);
        let mut rowval = Vec::new();
        colptr.push(0);
        let mut next_upper = dof + cables;
        for j in 0..cables {
            rowval.extend(0..dof);
            rowval.push(dof + j);
            if shape.upper[j] {
                rowval.push(next_upper);
                next_upper += 1;
            }
            colptr.push(rowval.len());
        }
        if self.program == Program::MaxMin {
            // -f_j + t + s = -f_min_j: s = f_j - f_min_j - t >= 0.
            rowval.extend(dof..dof + cables);
            colptr.push(rowval.len());
        }
        let mut nzval = vec![0.0; rowval.len()];
        if self.program == Program::MaxMin {
            let start = colptr[cables];
            nzval[start..].fill(1.0);
        }
        self.a = CscMatrix::new(rows, vars, colptr, rowval, nzval);
        self.fill(p);
        let (pmat, q) = match self.program {
            Program::MinNorm => (
                CscMatrix::new(
                    vars,
                    vars,
                    (0..=vars).collect(),
                    (0..vars).collect(),
                    vec![1.0; vars],
                ),
                vec![0.0; vars],
            ),
            Program::MaxMin => {
                let mut q = vec![0.0; vars];
                q[cables] = -1.0;
                (
                    CscMatrix::new(vars, vars, vec![0; vars + 1], vec![], vec![]),
                    q,
                )
            }
        };
        let cones = [
            SupportedConeT::ZeroConeT(dof),
            SupportedConeT::NonnegativeConeT(cables + uppers),
        ];
        self.solver = DefaultSolver::new(&pmat, &q, &self.a, &self.b, &cones, settings()).ok();
        self.shape = Some(shape);
    }

    /// Solves the program for `p` (validated).
    pub(crate) fn solve(&mut self, p: &Problem<'_>) -> Outcome {
        let same = self.shape.as_ref().is_some_and(|s| {
            s.dof == p.dof()
                && s.cables == p.cables()
                && s.upper
                    .iter()
                    .zip(p.f_max)
                    .all(|(u, f)| *u == f.is_finite())
        });
        if same && self.solver.is_some() {
            self.fill(p);
            let solver = self.solver.as_mut().expect("checked above");
            if solver.update_A(&self.a).is_err() || solver.update_b(&self.b).is_err() {
                return Outcome::Failed(SolverStatus::NumericalError);
            }
        } else {
            let shape = Shape {
                dof: p.dof(),
                cables: p.cables(),
                upper: p.f_max.iter().map(|f| f.is_finite()).collect(),
            };
            self.set_up(p, shape);
        }
        let Some(solver) = self.solver.as_mut() else {
            return Outcome::Failed(SolverStatus::NumericalError);
        };
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Outcome::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Outcome::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Outcome::Unbounded,
            other => Outcome::Failed(other),
        }
    }

    /// The primal solution of the last solve (`f`, then `t` for max-min).
    pub(crate) fn x(&self) -> &[f64] {
        self.solver.as_ref().map_or(&[], |s| &s.solution.x)
    }

    /// The slacks of the last solve (rows as in the module doc).
    pub(crate) fn slack(&self) -> &[f64] {
        self.solver.as_ref().map_or(&[], |s| &s.solution.s)
    }

    /// The dual variables of the last solve (rows as in the module doc).
    pub(crate) fn dual(&self) -> &[f64] {
        self.solver.as_ref().map_or(&[], |s| &s.solution.z)
    }
}
