//! Robots and random problems of the statics tests.

use std::sync::OnceLock;

use nalgebra::{DMatrix, UnitQuaternion, Vector3};
use proptest::prelude::*;

use super::distribution::Problem;
use crate::model::{CableRobot, Pose};

/// IPAnema 1's wrench matrix at `r`, R = I (the built-in robot).
pub(crate) fn ipanema_wrench_matrix(r: Vector3<f64>) -> DMatrix<f64> {
    static IPANEMA: OnceLock<CableRobot> = OnceLock::new();
    let robot = IPANEMA.get_or_init(|| CableRobot::builtin("ipanema1").unwrap());
    robot
        .wrench_matrix(&Pose::spatial(r, UnitQuaternion::identity()))
        .unwrap()
}

/// IPAnema 1's wrench matrices (R = I) at a 7 x 5 x 5 grid of the statics
/// bench's box, x in [-1.5, 1.5], y in [-1, 1], z in [0.3, 1.7] m: poses
/// both feasible and not under the bench's load.
pub(crate) fn ipanema_grid() -> Vec<DMatrix<f64>> {
    let mut grid = Vec::new();
    for ix in 0..7 {
        for iy in 0..5 {
            for iz in 0..5 {
                grid.push(ipanema_wrench_matrix(Vector3::new(
                    -1.5 + 0.5 * ix as f64,
                    -1.0 + 0.5 * iy as f64,
                    0.3 + 0.35 * iz as f64,
                )));
            }
        }
    }
    grid
}

/// The load of the statics bench: the weight of 5 kg, N.
pub(crate) const BENCH_WRENCH: [f64; 6] = [0.0, 0.0, -9.81 * 5.0, 0.0, 0.0, 0.0];

/// A random problem that owns its numbers.
#[derive(Debug, Clone)]
pub(crate) struct RandomProblem {
    pub w: DMatrix<f64>,
    pub wrench: Vec<f64>,
    pub f_min: Vec<f64>,
    pub f_max: Vec<f64>,
}

impl RandomProblem {
    pub(crate) fn problem(&self) -> Problem<'_> {
        Problem::new(self.w.as_view(), &self.wrench, &self.f_min, &self.f_max).unwrap()
    }
}

/// Random robots (planar point, point, spatial; redundancy 0 to 3), poses,
/// gravity-like wrenches and bounds (sometimes without an upper limit).
pub(crate) fn random_problem() -> impl Strategy<Value = RandomProblem> {
    (
        prop_oneof![Just(2usize), Just(3usize), Just(6usize)],
        0usize..=3,
        proptest::collection::vec(-1.0f64..1.0, 3 + 9 * 6 + 12),
        0.0f64..5.0,
        0.0f64..3.0,
        5.0f64..200.0,
        proptest::bool::weighted(0.2),
    )
        .prop_map(|(dof, r, x, mass, floor, span, unbounded)| {
            let m = dof + r;
            let pos = Vector3::new(0.3 * x[0], 0.3 * x[1], 0.3 * x[2]);
            let mut w = DMatrix::zeros(dof, m);
            for j in 0..m {
                let e = &x[3 + 6 * j..];
                let exit = Vector3::new(2.0 * e[0], 2.0 * e[1], 1.0 + e[2]);
                let b = Vector3::new(0.2 * e[3], 0.2 * e[4], 0.1 * e[5]);
                match dof {
                    2 => {
                        let u = nalgebra::Vector2::new(exit.x - pos.x, exit.z - pos.z).normalize();
                        w[(0, j)] = u.x;
                        w[(1, j)] = u.y;
                    }
                    3 => {
                        let u = (exit - pos).normalize();
                        for i in 0..3 {
                            w[(i, j)] = u[i];
                        }
                    }
                    _ => {
                        let u = (exit - pos - b).normalize();
                        let mo = b.cross(&u);
                        for i in 0..3 {
                            w[(i, j)] = u[i];
                            w[(i + 3, j)] = mo[i];
                        }
                    }
                }
            }
            let tail = &x[3 + 6 * 9..];
            let mut wrench = vec![0.0; dof];
            wrench[dof.min(3) - 1] = -9.81 * mass;
            for (i, v) in wrench.iter_mut().enumerate() {
                *v += tail[i];
            }
            let f_min: Vec<f64> = (0..m)
                .map(|j| floor * (1.0 + 0.1 * tail[6 + j % 6]))
                .collect();
            let f_max = f_min
                .iter()
                .map(|lo| if unbounded { f64::INFINITY } else { lo + span })
                .collect();
            RandomProblem {
                w,
                wrench,
                f_min,
                f_max,
            }
        })
}
