//! Kinematics and path planning for arms (f64, nalgebra, no allocation):
//! [`planar`] n-link arms with closed-form 3R inverse kinematics, [`serial`] DH chains with
//! damped-least-squares IK, [`field`] potential-field path planning, and angle unwrapping.

// Joint-indexed formulas (q[i], links[i], limits[i] together) read best as index loops.
#![allow(clippy::needless_range_loop)]

pub mod field;
pub mod planar;
pub mod serial;

use core::f64::consts::{PI, TAU};

/// Unwraps angles (radians) in place so consecutive values never jump by more than π: each is
/// moved by a multiple of 2π towards its predecessor.
pub fn unwrap_angles(angles: &mut [f64]) {
    for i in 1..angles.len() {
        let prev = angles[i - 1];
        let mut a = angles[i];
        while a - prev > PI {
            a -= TAU;
        }
        while a - prev < -PI {
            a += TAU;
        }
        angles[i] = a;
    }
}
