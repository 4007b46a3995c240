//! General serial chains by Denavit–Hartenberg parameters (up to 6 joints): forward kinematics,
//! the geometric Jacobian, damped-least-squares IK with joint limits.

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector, Vector3, Vector6};
use num_traits::Float;

use crate::PlanError;

/// One joint's standard DH parameters: `A = Rz(θ + offset) Tz(d) Tx(a) Rx(α)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    /// Link length a.
    pub a: f64,
    /// Link twist α (rad).
    pub alpha: f64,
    /// Link offset d.
    pub d: f64,
    /// Joint angle offset (rad).
    pub offset: f64,
}

/// A revolute serial chain of `N` joints with limits (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SerialChain<const N: usize> {
    /// DH parameters per joint.
    pub dh: [Dh; N],
    /// (min, max) per joint.
    pub limits: [(f64, f64); N],
}

fn dh_matrix(p: &Dh, q: f64) -> Matrix4<f64> {
    let (st, ct) = Float::sin_cos(q + p.offset);
    let (sa, ca) = Float::sin_cos(p.alpha);
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        p.a * ct,
        st,
        ct * ca,
        -ct * sa,
        p.a * st,
        0.0,
        sa,
        ca,
        p.d,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

impl<const N: usize> SerialChain<N> {
    /// The tool's homogeneous transform for joint angles `q`.
    pub fn forward(&self, q: &[f64; N]) -> Matrix4<f64> {
        (0..N).fold(Matrix4::identity(), |t, i| t * dh_matrix(&self.dh[i], q[i]))
    }

    /// The 6×N geometric Jacobian (linear velocity rows first, then angular).
    pub fn jacobian(&self, q: &[f64; N]) -> SMatrix<f64, 6, N> {
        let mut frames = [Matrix4::identity(); N];
        let mut t = Matrix4::identity();
        for i in 0..N {
            frames[i] = t; // frame i−1: joint i turns about its z axis
            t *= dh_matrix(&self.dh[i], q[i]);
        }
        let pe = t.fixed_view::<3, 1>(0, 3).into_owned();
        let mut j = SMatrix::<f64, 6, N>::zeros();
        for i in 0..N {
            let z: Vector3<f64> = frames[i].fixed_view::<3, 1>(0, 2).into_owned();
            let p: Vector3<f64> = frames[i].fixed_view::<3, 1>(0, 3).into_owned();
            let lin = z.cross(&(pe - p));
            for r in 0..3 {
                j[(r, i)] = lin[r];
                j[(r + 3, i)] = z[r];
            }
        }
        j
    }

    /// Damped-least-squares IK towards `target` from `q0`: `Δq = Jᵀ(JJᵀ + λ²I)⁻¹ e`, each
    /// iterate clamped to the joint limits. Converges when the position error is below `tol`
    /// (mm) and the orientation error below `tol`/1000 rad.
    pub fn inverse(
        &self,
        target: &Matrix4<f64>,
        q0: [f64; N],
        tol: f64,
        max_iter: usize,
    ) -> Result<[f64; N], PlanError> {
        let mut q = q0;
        let lambda2 = 1e-2;
        let mut err = f64::INFINITY;
        for _ in 0..max_iter {
            let t = self.forward(&q);
            let e = pose_error(&t, target);
            let (ep, eo) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
            err = ep + eo;
            if ep < tol && eo < tol * 1e-3 {
                return Ok(q);
            }
            let j = self.jacobian(&q);
            let jjt = j * j.transpose() + Matrix6::identity() * lambda2;
            let Some(inv) = jjt.try_inverse() else { break };
            let dq: SVector<f64, N> = j.transpose() * (inv * e);
            for i in 0..N {
                q[i] = (q[i] + dq[i]).clamp(self.limits[i].0, self.limits[i].1);
            }
        }
        Err(PlanError::NotConverged { error: err })
    }
}

type Matrix6 = SMatrix<f64, 6, 6>;

/// Position and orientation (axis·angle, small-angle form) error from `t` to `target`.
fn pose_error(t: &Matrix4<f64>, target: &Matrix4<f64>) -> Vector6<f64> {
    let r: Matrix3<f64> = t.fixed_view::<3, 3>(0, 0).into_owned();
    let rd: Matrix3<f64> = target.fixed_view::<3, 3>(0, 0).into_owned();
    let dp = target.fixed_view::<3, 1>(0, 3) - t.fixed_view::<3, 1>(0, 3);
    let re = rd * r.transpose();
    let w = Vector3::new(
        re[(2, 1)] - re[(1, 2)],
        re[(0, 2)] - re[(2, 0)],
        re[(1, 0)] - re[(0, 1)],
    ) * 0.5;
    Vector6::new(dp[0], dp[1], dp[2], w[0], w[1], w[2])
}
