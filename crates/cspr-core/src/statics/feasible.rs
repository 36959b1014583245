//! Wrench feasibility: whether the cables can hold a wrench at a pose
//! within their bounds, and by how much, for one pose or many in parallel.
//!
//! With an exact method (`min_norm`, `max_min`) a pose is feasible iff its
//! max-min margin ([`super::distribution`]) is `>= 0`, and the margin is
//! that max-min margin, N. With a closed form a pose is feasible iff the
//! closed form's answer is within the bounds, and the margin is that
//! answer's margin (`-inf` where its `W W^T` is singular): the closed forms
//! can call a feasible pose infeasible, never the reverse.
//!
//! A batch gives each pose's answer at its index, bit for bit the same
//! whatever the thread count: every pose is solved alone, without a warm
//! start.

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::distribution::{Method, Problem, TensionSolver};
use crate::error::{Error, Result};

/// The feasibility of one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feasibility {
    /// Whether the cables hold the wrench within their bounds.
    pub feasible: bool,
    /// The margin (module doc), N: `>= 0` where feasible.
    pub margin: f64,
}

/// The feasibility of `p` by `solver`'s method; `scratch` (m entries)
/// takes the closed forms' tensions. No allocation once the solver has
/// seen a problem of this shape.
pub fn feasibility(
    solver: &mut TensionSolver,
    p: &Problem<'_>,
    scratch: &mut [f64],
) -> Result<Feasibility> {
    if solver.method().is_exact() {
        let margin = solver.max_min_margin(p)?;
        return Ok(Feasibility {
            feasible: margin >= 0.0,
            margin,
        });
    }
    match solver.solve_into(p, scratch) {
        Ok(margin) => Ok(Feasibility {
            feasible: true,
            margin,
        }),
        Err(Error::Infeasible { margin, .. }) => Ok(Feasibility {
            feasible: false,
            margin,
        }),
        Err(Error::RankDeficient { .. }) => Ok(Feasibility {
            feasible: false,
            margin: f64::NEG_INFINITY,
        }),
        Err(e) => Err(e),
    }
}

/// The buffers of one thread of [`feasible_batch`].
#[derive(Debug)]
pub struct PoseBuffers {
    /// The wrench matrix of the pose, n x m, to be filled.
    pub wrench_matrix: DMatrix<f64>,
    /// The external wrench of the pose (n), to be filled.
    pub wrench: Vec<f64>,
    solver: TensionSolver,
    scratch: Vec<f64>,
}

/// The feasibility of `count` poses with `method` and the bounds `f_min`,
/// `f_max` (m each), in parallel on rayon's current pool: `fill(k, buffers)`
/// writes pose `k`'s `n x m` wrench matrix and wrench into the buffers.
/// Answers in pose order, the same bits whatever the thread count; the
/// first error (in pose order) is returned, with the pose index named
/// through `fill`'s own error.
pub fn feasible_batch(
    count: usize,
    dof: usize,
    method: Method,
    f_min: &[f64],
    f_max: &[f64],
    fill: impl Fn(usize, &mut PoseBuffers) -> Result<()> + Sync + Send,
) -> Result<Vec<Feasibility>> {
    let cables = f_min.len();
    let init = || PoseBuffers {
        wrench_matrix: DMatrix::zeros(dof, cables),
        wrench: vec![0.0; dof],
        solver: {
            let mut s = TensionSolver::new(method);
            s.set_warm_start(false);
            s
        },
        scratch: vec![0.0; cables],
    };
    (0..count)
        .into_par_iter()
        .map_init(init, |b, k| {
            fill(k, b)?;
            let p = Problem::new(b.wrench_matrix.as_view(), &b.wrench, f_min, f_max)?;
            feasibility(&mut b.solver, &p, &mut b.scratch)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statics::hull::{workspace_hull_with, HullOptions};
    use crate::statics::test_robots::ipanema_wrench_matrix;
    use nalgebra::Vector3;

    /// A feasibility test's state: its solver and scratch.
    type State = (TensionSolver, Vec<f64>);

    /// IPAnema's feasibility test (f in [1, 10] N, zero wrench) and its
    /// state's maker.
    fn ipanema_feasible(
        method: Method,
    ) -> (
        impl Fn() -> State + Sync + Send,
        impl Fn(&mut State, &[f64; 3]) -> bool + Sync + Send,
    ) {
        let init = move || {
            let mut s = TensionSolver::new(method);
            s.set_warm_start(false);
            (s, vec![0.0; 8])
        };
        let test = |st: &mut State, r: &[f64; 3]| {
            let w = ipanema_wrench_matrix(Vector3::from(*r));
            let p = Problem::new(w.as_view(), &[0.0; 6], &[1.0; 8], &[10.0; 8]).unwrap();
            feasibility(&mut st.0, &p, &mut st.1).unwrap().feasible
        };
        (init, test)
    }

    #[test]
    fn wirex_ipanema_hull() {
        // WireX's published hull of IPAnema 1: closed-form feasibility,
        // f in [1, 10] N, zero wrench, R = I, centre (0, 0, 1), 3
        // subdivisions, bisection on [0, 12] m to 1e-4 m.
        let (init, test) = ipanema_feasible(Method::ClosedForm);
        let h = workspace_hull_with([0.0, 0.0, 1.0], &HullOptions::default(), init, test).unwrap();
        assert_eq!(h.vertices.len(), 258);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(
            rel(h.volume, 5.731436529861277) < 1e-6,
            "volume {:.15}",
            h.volume
        );
        assert!(
            rel(h.surface, 17.789244457956457) < 1e-6,
            "surface {:.15}",
            h.surface
        );
    }

    #[test]
    fn exact_hull_contains_the_closed_form_hull() {
        // The closed form can only miss feasible poses: along every ray the
        // max-min boundary is at least as far out.
        let opts = HullOptions {
            subdivisions: 1,
            ..HullOptions::default()
        };
        let (i1, t1) = ipanema_feasible(Method::ClosedForm);
        let (i2, t2) = ipanema_feasible(Method::MaxMin);
        let closed = workspace_hull_with([0.0, 0.0, 1.0], &opts, i1, t1).unwrap();
        let exact = workspace_hull_with([0.0, 0.0, 1.0], &opts, i2, t2).unwrap();
        for (a, b) in closed.vertices.iter().zip(&exact.vertices) {
            let c = Vector3::new(0.0, 0.0, 1.0);
            assert!((Vector3::from(*a) - c).norm() <= (Vector3::from(*b) - c).norm() + 2e-4);
        }
        assert!(exact.volume >= closed.volume);
    }

    #[test]
    fn batch_is_bit_identical_whatever_the_threads() {
        let poses: Vec<Vector3<f64>> = (0..64)
            .map(|k| {
                let s = k as f64 / 63.0;
                Vector3::new(-1.8 + 3.6 * s, 1.2 * (7.0 * s).sin(), 0.2 + 1.6 * s)
            })
            .collect();
        let wrench = [0.0, 0.0, -30.0, 0.0, 0.0, 0.0];
        for method in Method::ALL {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    feasible_batch(poses.len(), 6, method, &[1.0; 8], &[40.0; 8], |k, b| {
                        b.wrench_matrix.copy_from(&ipanema_wrench_matrix(poses[k]));
                        b.wrench.copy_from_slice(&wrench);
                        Ok(())
                    })
                    .unwrap()
                })
            };
            let one = run(1);
            let two = run(2);
            let bits = |v: &[Feasibility]| {
                v.iter()
                    .map(|f| (f.feasible, f.margin.to_bits()))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&one), bits(&two), "{method}");
            assert!(one.iter().any(|f| f.feasible) && one.iter().any(|f| !f.feasible));
            for f in &one {
                assert_eq!(f.feasible, f.margin >= 0.0);
            }
        }
    }
}
