use super::*;
use nalgebra::{DMatrix, Vector3};
use proptest::prelude::*;

use crate::statics::test_robots::{
    ipanema_grid, ipanema_wrench_matrix, random_problem, RandomProblem, BENCH_WRENCH,
};

/// Tolerance of the checks on an answer, relative to the tensions.
fn tol(f: &[f64]) -> f64 {
    1e-7 * (1.0 + f.iter().fold(0.0_f64, |a, v| a.max(v.abs())))
}

/// `W f + w`, the equilibrium residual.
fn residual(p: &Problem<'_>, f: &[f64]) -> f64 {
    let f = DVector::from_column_slice(f);
    let r = p.wrench_matrix * f + DVector::from_column_slice(p.wrench);
    r.amax()
}

/// Every returned answer balances the wrench and is within its bounds.
fn check_answer(p: &Problem<'_>, d: &Distribution) {
    let f = d.tensions.as_slice();
    assert!(
        residual(p, f) <= tol(f),
        "residual {} of {f:?}",
        residual(p, f)
    );
    for j in 0..p.cables() {
        assert!(
            f[j] >= p.f_min[j] - tol(f),
            "f[{j}] = {} < {}",
            f[j],
            p.f_min[j]
        );
        assert!(
            f[j] <= p.f_max[j] + tol(f),
            "f[{j}] = {} > {}",
            f[j],
            p.f_max[j]
        );
    }
    assert_eq!(d.margin, p.margin_of(f));
}

/// The least-norm feasible tensions by enumerating every active set
/// (3^m), independently of the solver: the optimum is the feasible
/// equality-constrained solution of least norm among them.
fn brute_force_min_norm(p: &Problem<'_>) -> Option<f64> {
    let m = p.cables();
    let mut best: Option<f64> = None;
    let mut work = Work::default();
    let mut f = vec![0.0; m];
    for code in 0..3usize.pow(m as u32) {
        let mut c = code;
        work.state.clear();
        for _ in 0..m {
            work.state.push(match c % 3 {
                0 => Fix::Free,
                1 => Fix::Lower,
                _ => Fix::Upper,
            });
            c /= 3;
        }
        if work
            .state
            .iter()
            .zip(p.f_max)
            .any(|(s, u)| *s == Fix::Upper && !u.is_finite())
        {
            continue;
        }
        if work.state.iter().filter(|s| **s == Fix::Free).count() < p.dof() {
            continue;
        }
        if !work.project(p, false, &mut f) {
            continue;
        }
        if residual(p, &f) > tol(&f) || p.margin_of(&f) < -tol(&f) {
            continue;
        }
        let norm = f.iter().map(|v| v * v).sum::<f64>().sqrt();
        best = Some(best.map_or(norm, |b| b.min(norm)));
    }
    best
}

#[test]
fn wirex_closed_form_ipanema_centre() {
    // WireX's published check: 5.5 N in every cable at (0, 0, 1), R = I,
    // zero wrench, f in [1, 10] N.
    let w = ipanema_wrench_matrix(Vector3::new(0.0, 0.0, 1.0));
    let p = Problem::new(w.as_view(), &[0.0; 6], &[1.0; 8], &[10.0; 8]).unwrap();
    for method in [Method::ClosedForm, Method::ImprovedClosedForm] {
        let d = distribute(method, &p).unwrap();
        for f in d.tensions.iter() {
            assert!((f - 5.5).abs() < 1e-12, "{method}: {f}");
        }
    }
}

#[test]
fn method_names_round_trip() {
    for m in Method::ALL {
        assert_eq!(m.name().parse::<Method>().unwrap(), m);
    }
    let e = "simplex".parse::<Method>().unwrap_err();
    assert!(e.to_string().contains("min_norm"), "{e}");
}

#[test]
fn bad_problems_are_typed_errors() {
    let w = DMatrix::from_row_slice(2, 3, &[-0.6, 0.6, 0.0, 0.8, 0.8, -1.0]);
    let ok = Problem::new(w.as_view(), &[0.0, -1.0], &[0.0; 3], &[1.0; 3]);
    assert!(ok.is_ok());
    let field = |e: Error| match e {
        Error::InvalidArgument { field, .. } | Error::NonFinite { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    let e = Problem::new(w.as_view(), &[0.0, -1.0], &[0.0, 2.0, 0.0], &[1.0; 3]).unwrap_err();
    assert_eq!(field(e), "f_min[1]");
    let e = Problem::new(w.as_view(), &[0.0, f64::NAN], &[0.0; 3], &[1.0; 3]).unwrap_err();
    assert_eq!(field(e), "wrench[1]");
    let e = Problem::new(w.as_view(), &[0.0], &[0.0; 3], &[1.0; 3]).unwrap_err();
    assert_eq!(field(e), "wrench");
    let e = Problem::new(w.as_view(), &[0.0, 0.0], &[0.0; 3], &[1.0, f64::NAN, 1.0]).unwrap_err();
    assert_eq!(field(e), "f_max[1]");
    let mut bad = w.clone();
    bad[(1, 2)] = f64::INFINITY;
    let e = Problem::new(bad.as_view(), &[0.0, 0.0], &[0.0; 3], &[1.0; 3]).unwrap_err();
    assert_eq!(field(e), "wrench_matrix[1, 2]");
    let tall = w.transpose();
    let e = Problem::new(tall.as_view(), &[0.0; 3], &[0.0; 2], &[1.0; 2]).unwrap_err();
    assert_eq!(field(e), "wrench_matrix");
    let p = ok.unwrap();
    let e = TensionSolver::new(Method::ClosedForm)
        .solve_into(&p, &mut [0.0; 2])
        .unwrap_err();
    assert_eq!(field(e), "out");
}

#[test]
fn rank_deficient_wrench_matrix() {
    // Every cable along x: the z row is zero.
    let w = DMatrix::from_row_slice(2, 3, &[1.0, -1.0, 1.0, 0.0, 0.0, 0.0]);
    let p = Problem::new(w.as_view(), &[0.0, 0.0], &[0.0; 3], &[1.0; 3]).unwrap();
    let e = distribute(Method::ClosedForm, &p).unwrap_err();
    assert!(
        matches!(
            e,
            Error::RankDeficient {
                rows: 2,
                cols: 3,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn infeasible_is_reported_with_a_negative_margin() {
    // IPAnema at its centre with 100 kg hanging: 981 N is far above 8 x 10 N.
    let w = ipanema_wrench_matrix(Vector3::new(0.0, 0.0, 1.0));
    let wrench = [0.0, 0.0, -981.0, 0.0, 0.0, 0.0];
    let p = Problem::new(w.as_view(), &wrench, &[1.0; 8], &[10.0; 8]).unwrap();
    for method in Method::ALL {
        match distribute(method, &p) {
            Err(Error::Infeasible {
                method: name,
                margin,
            }) => {
                assert_eq!(name, method.name());
                assert!(margin < 0.0, "{method}: margin {margin}");
            }
            other => panic!("{method}: {other:?}"),
        }
    }
    // The max-min margin says how far below the floor the tensions would
    // have to go; min_norm's error carries it.
    let margin = max_min_margin(&p).unwrap();
    assert!(margin < -100.0 && margin.is_finite(), "{margin}");
    match distribute(Method::MinNorm, &p) {
        Err(Error::Infeasible { margin: m, .. }) => assert_eq!(m, margin),
        other => panic!("{other:?}"),
    }
    // With room above (f_max = 1000 N) it holds, and a 2 N floor is met
    // with margin to spare.
    let p = Problem::new(w.as_view(), &wrench, &[2.0; 8], &[1000.0; 8]).unwrap();
    assert!(max_min_margin(&p).unwrap() > 0.0);
}

#[test]
fn max_min_is_unbounded_without_an_upper_limit() {
    // At IPAnema's centre the eight cables can pretension each other.
    let w = ipanema_wrench_matrix(Vector3::new(0.0, 0.0, 1.0));
    let p = Problem::new(w.as_view(), &[0.0; 6], &[1.0; 8], &[f64::INFINITY; 8]).unwrap();
    assert_eq!(max_min_margin(&p).unwrap(), f64::INFINITY);
    let e = distribute(Method::MaxMin, &p).unwrap_err();
    assert!(
        matches!(e, Error::InvalidArgument { ref field, .. } if field == "f_max"),
        "{e:?}"
    );
    // min_norm is still defined.
    let d = distribute(Method::MinNorm, &p).unwrap();
    check_answer(&p, &d);
}

#[test]
fn a_solver_reused_gives_the_bits_of_a_fresh_one() {
    // The interior-point solvers carry nothing from one problem to the next.
    let a = ipanema_wrench_matrix(Vector3::new(0.3, -0.2, 0.8));
    let b = ipanema_wrench_matrix(Vector3::new(-0.5, 0.4, 1.3));
    let wrench = [0.0, 0.0, -20.0, 0.0, 0.0, 0.0];
    let pa = Problem::new(a.as_view(), &wrench, &[1.0; 8], &[50.0; 8]).unwrap();
    let pb = Problem::new(b.as_view(), &wrench, &[1.0; 8], &[50.0; 8]).unwrap();
    for method in [Method::MinNorm, Method::MaxMin] {
        let mut reused = TensionSolver::new(method);
        reused.set_warm_start(false);
        reused.solve(&pa).unwrap();
        let again = reused.solve(&pb).unwrap();
        let fresh = distribute(method, &pb).unwrap();
        let bits = |d: &Distribution| d.tensions.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&again), bits(&fresh), "{method}");
        let mut m1 = TensionSolver::new(method);
        m1.max_min_margin(&pa).unwrap();
        assert_eq!(
            m1.max_min_margin(&pb).unwrap().to_bits(),
            max_min_margin(&pb).unwrap().to_bits()
        );
    }
}

#[test]
fn warm_start_along_a_trajectory_gives_the_cold_answer() {
    let mut warm = TensionSolver::new(Method::MinNorm);
    let mut cold = TensionSolver::new(Method::MinNorm);
    cold.set_warm_start(false);
    let wrench = [0.0, 0.0, -20.0, 0.0, 0.0, 0.0];
    for k in 0..50 {
        let s = k as f64 / 49.0;
        let w = ipanema_wrench_matrix(Vector3::new(-0.8 + 1.6 * s, 0.5 * s, 0.6 + 0.4 * s));
        let p = Problem::new(w.as_view(), &wrench, &[1.0; 8], &[100.0; 8]).unwrap();
        let a = warm.solve(&p).unwrap();
        let b = cold.solve(&p).unwrap();
        check_answer(&p, &a);
        for (x, y) in a.tensions.iter().zip(b.tensions.iter()) {
            assert!(
                (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                "step {k}: {x} vs {y}"
            );
        }
    }
}

fn check_random(rp: &RandomProblem) {
    let p = rp.problem();
    let lp_margin = max_min_margin(&p).unwrap();
    let mut answers = Vec::new();
    for method in Method::ALL {
        match distribute(method, &p) {
            Ok(d) => {
                check_answer(&p, &d);
                answers.push((method, d));
            }
            Err(Error::Infeasible { margin, .. }) => {
                assert!(margin < 0.0, "{method}: margin {margin}");
                if method.is_exact() {
                    // The exact methods fail only where no distribution exists.
                    assert!(
                        lp_margin < 1e-7,
                        "{method} infeasible at LP margin {lp_margin}"
                    );
                }
            }
            // A (nearly) singular random W: the closed forms refuse it.
            Err(Error::RankDeficient { .. }) if !method.is_exact() => return,
            Err(Error::InvalidArgument { ref field, .. })
                if !method.is_exact() && field.starts_with("f_max") => {}
            Err(Error::InvalidArgument { ref field, .. })
                if method == Method::MaxMin && field == "f_max" && lp_margin == f64::INFINITY => {}
            Err(e) => panic!("{method}: {e}"),
        }
    }
    let exact_ok = answers.iter().filter(|(m, _)| m.is_exact()).count();
    if lp_margin > 1e-7 && lp_margin.is_finite() {
        assert_eq!(
            exact_ok, 2,
            "LP margin {lp_margin} but an exact method failed"
        );
    }
    // max_min has the largest smallest tension above the floor.
    for (method, d) in &answers {
        let smallest = d
            .tensions
            .iter()
            .zip(p.f_min)
            .map(|(f, lo)| f - lo)
            .fold(f64::INFINITY, f64::min);
        assert!(
            smallest <= lp_margin + tol(d.tensions.as_slice()),
            "{method}: {smallest} > {lp_margin}"
        );
    }
    // min_norm has the least norm of all feasible answers, and equals the
    // brute-force optimum over every active set.
    if let Some((_, best)) = answers.iter().find(|(m, _)| *m == Method::MinNorm) {
        for (method, d) in &answers {
            assert!(
                best.tensions.norm() <= d.tensions.norm() + tol(d.tensions.as_slice()),
                "{method}"
            );
        }
        if p.cables() <= 8 {
            let brute = brute_force_min_norm(&p).expect("a feasible active set");
            assert!(
                (best.tensions.norm() - brute).abs() <= tol(best.tensions.as_slice()),
                "{} vs {brute}",
                best.tensions.norm()
            );
        }
    }
    // The max-min margin is the largest floor shift that min_norm still meets.
    if lp_margin.is_finite() {
        let shift = |t: f64| -> Vec<f64> { p.f_min.iter().map(|lo| lo + t).collect() };
        let scale = 1e-6 * (1.0 + lp_margin.abs());
        for (t, feasible) in [(lp_margin - scale, true), (lp_margin + scale, false)] {
            let lo = shift(t);
            if lo.iter().zip(p.f_max).any(|(l, u)| l > u) {
                continue;
            }
            let q = Problem::new(p.wrench_matrix, p.wrench, &lo, p.f_max).unwrap();
            assert_eq!(
                distribute(Method::MinNorm, &q).is_ok(),
                feasible,
                "floor + {t}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// On random robots, poses and wrenches: every answer balances the
    /// wrench within its bounds, max_min's smallest tension and min_norm's
    /// norm beat every other answer, min_norm is the brute-force optimum,
    /// and the exact methods fail only where the max-min margin is < 0.
    #[test]
    fn random_problems(rp in random_problem()) {
        check_random(&rp);
    }
}

/// clarabel's `min_norm` answer, polished on its active set as the solver
/// does when the active-set iteration does not settle.
fn min_norm_by_clarabel(p: &Problem<'_>) -> Option<Vec<f64>> {
    let mut qp = Conic::new(Program::MinNorm);
    if qp.solve(p) != Outcome::Solved {
        return None;
    }
    Some(qp.x().to_vec())
}

/// Where the active-set method ends, from the max-min LP's tensions, its
/// answer is clarabel's.
fn active_sets_agree(p: &Problem<'_>) -> bool {
    let mut solver = TensionSolver::new(Method::MinNorm);
    let mut f = vec![0.0; p.cables()];
    let margin = solver.max_min_lp(p).unwrap();
    let usable = margin >= 0.0 && margin.is_finite();
    if !usable || !solver.min_norm_by_active_sets(p, &mut f) {
        return false;
    }
    let reference = min_norm_by_clarabel(p).expect("clarabel solves what the iteration settles");
    // clarabel's interior point stops 1e-10 short of the bounds.
    let tol = 1e-6 * (1.0 + f.iter().fold(0.0_f64, |a, v| a.max(v.abs())));
    for (a, b) in f.iter().zip(&reference) {
        assert!((a - b).abs() <= tol, "{f:?} vs clarabel {reference:?}");
    }
    true
}

#[test]
fn the_active_set_iteration_settles_on_ipanema_and_agrees_with_clarabel() {
    let (mut settled, mut feasible) = (0, 0);
    for w in ipanema_grid() {
        let p = Problem::new(w.as_view(), &BENCH_WRENCH, &[1.0; 8], &[100.0; 8]).unwrap();
        if max_min_margin(&p).unwrap() > 1e-6 {
            feasible += 1;
            settled += active_sets_agree(&p) as usize;
        }
    }
    assert!(feasible > 50, "{feasible} feasible poses");
    assert_eq!(settled, feasible);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// On random problems the active-set iteration, where it settles,
    /// gives clarabel's answer.
    #[test]
    fn the_active_set_iteration_agrees_with_clarabel(rp in random_problem()) {
        active_sets_agree(&rp.problem());
    }
}
