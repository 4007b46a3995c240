//! Planar serial arms: forward kinematics, Jacobian, closed-form IK for three links.

use nalgebra::{Matrix3, SMatrix, Vector3};
use num_traits::Float;

use crate::PlanError;

/// Which of the two 3R solutions: `Down` has q2 ≥ 0, `Up` has q2 ≤ 0 (angles counter-clockwise
/// positive, link 1 measured from +x).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elbow {
    /// q2 ≥ 0.
    Down,
    /// q2 ≤ 0.
    Up,
}

/// A planar arm of `N` revolute joints with link lengths `links` (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarArm<const N: usize> {
    links: [f64; N],
}

/// A tool pose in the plane: position (mm) and orientation φ (rad).
pub type Pose = Vector3<f64>;

impl<const N: usize> PlanarArm<N> {
    /// An arm; every link must be finite and positive.
    pub fn new(links: [f64; N]) -> Result<Self, PlanError> {
        for l in links {
            if !(l.is_finite() && l > 0.0) {
                return Err(PlanError::NotPositive {
                    what: "link length",
                    value: l,
                });
            }
        }
        Ok(Self { links })
    }

    /// Link lengths.
    pub fn links(&self) -> [f64; N] {
        self.links
    }

    /// Tool pose (x, y, φ) for joint angles `q` (rad).
    pub fn forward(&self, q: &[f64; N]) -> Pose {
        let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
        for i in 0..N {
            th += q[i];
            x += self.links[i] * Float::cos(th);
            y += self.links[i] * Float::sin(th);
        }
        Vector3::new(x, y, th)
    }

    /// Joint positions of every link's end (the control points for potential fields).
    pub fn link_ends(&self, q: &[f64; N]) -> [[f64; 2]; N] {
        let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
        core::array::from_fn(|i| {
            th += q[i];
            x += self.links[i] * Float::cos(th);
            y += self.links[i] * Float::sin(th);
            [x, y]
        })
    }

    /// The 3×N Jacobian ∂(x, y, φ)/∂q.
    pub fn jacobian(&self, q: &[f64; N]) -> SMatrix<f64, 3, N> {
        let mut th = [0.0; N];
        let mut acc = 0.0;
        for i in 0..N {
            acc += q[i];
            th[i] = acc;
        }
        SMatrix::<f64, 3, N>::from_fn(|r, j| match r {
            0 => -(j..N)
                .map(|i| self.links[i] * Float::sin(th[i]))
                .sum::<f64>(),
            1 => (j..N)
                .map(|i| self.links[i] * Float::cos(th[i]))
                .sum::<f64>(),
            _ => 1.0,
        })
    }

    /// Joint torques τ = Jᵀ F for a task-space force/moment `F = (Fx, Fy, Mz)` at the tool.
    pub fn torques(&self, q: &[f64; N], force: &Vector3<f64>) -> SMatrix<f64, N, 1> {
        self.jacobian(q).transpose() * force
    }
}

impl PlanarArm<3> {
    /// Closed-form inverse kinematics for the 3R arm: joint angles (rad) reaching `pose`.
    pub fn inverse(&self, pose: &Pose, elbow: Elbow) -> Result<[f64; 3], PlanError> {
        let [l1, l2, l3] = self.links;
        let (x, y, phi) = (pose.x, pose.y, pose.z);
        if !(x.is_finite() && y.is_finite() && phi.is_finite()) {
            return Err(PlanError::NonFinite { what: "pose" });
        }
        // The wrist: where link 3 starts.
        let (wx, wy) = (x - l3 * Float::cos(phi), y - l3 * Float::sin(phi));
        let r2 = wx * wx + wy * wy;
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&c2) {
            return Err(PlanError::Unreachable {
                distance: Float::sqrt(r2),
                min: (l1 - l2).abs(),
                max: l1 + l2,
            });
        }
        let c2 = c2.clamp(-1.0, 1.0);
        let s2 = Float::sqrt(1.0 - c2 * c2) * if elbow == Elbow::Down { 1.0 } else { -1.0 };
        let q2 = Float::atan2(s2, c2);
        let q1 = Float::atan2(wy, wx) - Float::atan2(l2 * s2, l1 + l2 * c2);
        let q3 = phi - q1 - q2;
        Ok([q1, q2, q3])
    }

    /// Joint velocities q̇ = J⁻¹ v for a tool velocity `v = (ẋ, ẏ, φ̇)`; a singular pose
    /// (|det J| below `1e-9 · l1 l2`) is an error.
    pub fn joint_velocity(&self, q: &[f64; 3], v: &Vector3<f64>) -> Result<[f64; 3], PlanError> {
        let j: Matrix3<f64> = self.jacobian(q);
        let det = j.determinant();
        if !(det.abs() > 1e-9 * self.links[0] * self.links[1]) {
            return Err(PlanError::Singular { det });
        }
        let inv = j.try_inverse().ok_or(PlanError::Singular { det })?;
        let qd = inv * v;
        Ok([qd.x, qd.y, qd.z])
    }
}
