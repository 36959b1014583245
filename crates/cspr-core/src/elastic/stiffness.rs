//! The linearised cable wrench at a static configuration: the tangent
//! stiffness K of the end-effector (6) and drum (4) coordinates.
//!
//! Coordinates x = (dp, dtheta, dalpha) with R = `exp([dtheta]x) R0` (world
//! axes). The generalised forces are the net cable force and moment on the
//! EE and `r_i (T_iu + T_il)` on drum i (the cable part of the drum
//! equation); K = -d(forces)/dx, exact (not symmetrised; symmetrise for
//! modes). Gravity is constant and adds nothing.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::plant::{Body, ElasticModel};
use crate::error::Result;
use crate::model::sizes::{PairVector, CABLES, PAIRS};

/// 10 x 10 tangent stiffness.
pub type Stiffness = SMatrix<f64, 10, 10>;

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// The cable part of the generalised forces at a static configuration:
/// net force (3), net moment about the EE centre (3), drum forces r_i (T_iu
/// + T_il) (4); and the eight tensions.
pub fn generalised_forces(
    model: &ElasticModel,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    alpha: &PairVector,
) -> Result<(SVector<f64, 10>, [f64; CABLES])> {
    let b = Body {
        p: *p,
        r: *r,
        v: Vector3::zeros(),
        omega: Vector3::zeros(),
        alpha: *alpha,
        alpha_d: PairVector::zeros(),
    };
    let (f, m, t) = model.cable_wrench(&b)?;
    let mut w = SVector::<f64, 10>::zeros();
    w.fixed_rows_mut::<3>(0).copy_from(&f);
    w.fixed_rows_mut::<3>(3).copy_from(&m);
    for i in 0..PAIRS {
        w[6 + i] = model.cables.radius[i] * (t[2 * i] + t[2 * i + 1]);
    }
    Ok((w, t))
}

/// K at a static configuration. With `as_if_taut`, a slack cable counts
/// with its axial stiffness (a Newton direction from unstretched cables);
/// otherwise slack cables add nothing, as in the dynamics.
pub fn stiffness(
    model: &ElasticModel,
    p: &Vector3<f64>,
    r: &Matrix3<f64>,
    alpha: &PairVector,
    as_if_taut: bool,
) -> Result<Stiffness> {
    let z = Vector3::zeros();
    let mut k = Stiffness::zeros();
    for j in 0..CABLES {
        let i = j / 2;
        let c = model.cables.cable(j, p, r, &z, &z, alpha[i], 0.0)?;
        if c.stretch <= 0.0 && !as_if_taut {
            continue;
        }
        let (u, lev, t) = (c.unit, c.lever, c.tension);
        let g = u * u.transpose() * c.stiffness
            + (Matrix3::identity() - u * u.transpose()) * (t / c.length);
        let rx = skew(&lev);
        let fx = skew(&(u * t));
        let kpp = g;
        let kpt = -g * rx;
        let ktp = rx * g;
        let ktt = -rx * g * rx - fx * rx;
        // dT/dalpha = -r EA len / s^2 (k = EA / s depends on the rest length too).
        let rad = model.cables.radius[i];
        let k_alpha = c.stiffness * c.length / c.rest;
        let ru = lev.cross(&u);
        let mut add = |r0: usize, c0: usize, m: &Matrix3<f64>| {
            let mut v = k.fixed_view_mut::<3, 3>(r0, c0);
            v += m;
        };
        add(0, 0, &kpp);
        add(0, 3, &kpt);
        add(3, 0, &ktp);
        add(3, 3, &ktt);
        for a in 0..3 {
            k[(a, 6 + i)] += k_alpha * rad * u[a];
            k[(3 + a, 6 + i)] += k_alpha * rad * ru[a];
            k[(6 + i, a)] += c.stiffness * rad * u[a];
            k[(6 + i, 3 + a)] += c.stiffness * rad * ru[a];
        }
        k[(6 + i, 6 + i)] += rad * rad * k_alpha;
    }
    Ok(k)
}

#[cfg(test)]
mod tests {
    use super::super::body::exp_rotation;
    use super::*;
    use crate::Robot;
    use nalgebra::Vector4;

    #[test]
    fn stiffness_matches_finite_differences() {
        let robot = Robot::paper();
        let model = ElasticModel::new(&robot);
        // A stretched, rotated configuration: EE below and beside home, drums paid in.
        let q = Vector4::new(0.55, 0.65, 0.5, 0.1);
        let p0 = q.xyz() + Vector3::new(1e-4, -2e-4, -8e-4);
        let r0 = exp_rotation(&Vector3::new(2e-3, -3e-3, 0.1));
        let a0 = robot.motor_angles(&q);
        let k = stiffness(&model, &p0, &r0, &a0, false).unwrap();
        let (_, t) = generalised_forces(&model, &p0, &r0, &a0).unwrap();
        assert!(t.iter().all(|&x| x > 0.1), "all taut: {t:?}");
        let eps = 1e-7;
        let mut fd = Stiffness::zeros();
        for c in 0..10 {
            let at = |s: f64| {
                let mut d = SVector::<f64, 10>::zeros();
                d[c] = s;
                let p = p0 + d.fixed_rows::<3>(0);
                let r = exp_rotation(&d.fixed_rows::<3>(3).into_owned()) * r0;
                let a = a0 + d.fixed_rows::<4>(6);
                generalised_forces(&model, &p, &r, &a).unwrap().0
            };
            let col = -(at(eps) - at(-eps)) / (2.0 * eps);
            fd.set_column(c, &col);
        }
        let scale = k.amax();
        let gap = (k - fd).amax();
        assert!(gap < 1e-6 * scale, "gap {gap}, scale {scale}\n{k}\n{fd}");
    }
}
