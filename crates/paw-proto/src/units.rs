//! The wire's fixed-point units, from and to the host's floating-point ones: positions in
//! micrometres, joint angles in millidegrees, and feeds, speeds and steps per mm in
//! thousandths. Each conversion rounds to the nearest unit and saturates at the integer's
//! range (Rust's float-to-integer `as`), so a value the checks upstream let through is never
//! wrapped. Host side only (f64); the board computes in its own fixed point.

/// A length on the wire: micrometres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Micrometres(pub i32);

impl Micrometres {
    /// `mm` millimetres, to the nearest micrometre.
    pub fn from_mm(mm: f64) -> Self {
        Self((mm * 1000.0).round() as i32)
    }

    /// In millimetres.
    pub fn to_mm(self) -> f64 {
        f64::from(self.0) / 1000.0
    }

    /// Each of four axes' `mm`, as the wire's positions.
    pub fn axes(mm: [f64; 4]) -> [i32; 4] {
        mm.map(|v| Self::from_mm(v).0)
    }
}

/// A joint angle on the wire: millidegrees (and millidegrees per second for a speed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Millidegrees(pub i32);

impl Millidegrees {
    /// `deg` degrees, to the nearest millidegree.
    pub fn from_deg(deg: f64) -> Self {
        Self((deg * 1000.0).round() as i32)
    }

    /// In degrees.
    pub fn to_deg(self) -> f64 {
        f64::from(self.0) / 1000.0
    }
}

/// A non-negative quantity on the wire in thousandths: a feed (mm/min × 1000), a homing speed, a
/// resolution (steps per mm × 1000), a time (ms from s), a peak angle (millidegrees).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Milli(pub u32);

impl Milli {
    /// `x`, to the nearest thousandth (a negative value saturates to 0).
    pub fn from_f64(x: f64) -> Self {
        Self((x * 1000.0).round() as u32)
    }

    /// As a float.
    pub fn to_f64(self) -> f64 {
        f64::from(self.0) / 1000.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_to_the_nearest_unit_and_saturate_instead_of_wrapping() {
        assert_eq!(Micrometres::from_mm(1.0004).0, 1000);
        assert_eq!(Micrometres::from_mm(-0.0015).0, -2);
        assert_eq!(Micrometres::from_mm(1e12).0, i32::MAX);
        assert_eq!(Micrometres(12_345).to_mm(), 12.345);
        assert_eq!(
            Micrometres::axes([1.0, -2.0, 0.5, 0.0]),
            [1000, -2000, 500, 0]
        );
        assert_eq!(Millidegrees::from_deg(90.0005).0, 90_001);
        assert_eq!(Millidegrees(-45_000).to_deg(), -45.0);
        assert_eq!(Milli::from_f64(600.0).0, 600_000);
        assert_eq!(Milli::from_f64(-1.0).0, 0);
        assert_eq!(Milli(80_000).to_f64(), 80.0);
    }
}
