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
        Self(round(mm * 1000.0) as i32)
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
        Self(round(deg * 1000.0) as i32)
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
        Self(round(x * 1000.0) as u32)
    }

    /// As a float.
    pub fn to_f64(self) -> f64 {
        f64::from(self.0) / 1000.0
    }
}

/// 2⁵²: every f64 at least this large in magnitude is a whole number.
const WHOLE: f64 = 4_503_599_627_370_496.0;

/// `f64::round`'s value (halves away from zero, the sign of zero kept) without the library
/// call it compiles to where the CPU has no rounding instruction (x86-64's baseline, the
/// Cortex-M4): the host rounds several numbers of every G-code line.
pub fn round(x: f64) -> f64 {
    if !(x.abs() < WHOLE) {
        return x; // whole already, infinite or NaN
    }
    // Truncation is exact below 2⁵², and so is the fraction x − t (same sign, |t| ≤ |x| < 2|t|
    // or t = 0).
    let t = (x as i64 as f64).copysign(x);
    let f = x - t;
    if f >= 0.5 {
        t + 1.0
    } else if f <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// `f64::floor`'s value without the library call (see [`round`]).
pub fn floor(x: f64) -> f64 {
    if !(x.abs() < WHOLE) {
        return x;
    }
    let t = (x as i64 as f64).copysign(x);
    if t > x {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_and_floor_give_the_standard_library_s_values_bit_for_bit() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let special = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            WHOLE - 0.5,
            -(WHOLE - 0.5),
            WHOLE,
            WHOLE * 3.0,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let random = (0..200_000).map(|i| {
            let bits = next();
            match i % 3 {
                // Any bit pattern; halves and thousandths, where rounding is decided.
                0 => f64::from_bits(bits),
                1 => (bits % 2_000_001) as f64 / 2.0 - 500_000.0,
                _ => (bits % 20_000_001) as f64 / 1000.0 - 10_000.0,
            }
        });
        for x in special.into_iter().chain(random).filter(|x| !x.is_nan()) {
            assert_eq!(round(x).to_bits(), x.round().to_bits(), "round({x:e})");
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor({x:e})");
        }
        assert!(round(f64::NAN).is_nan() && floor(f64::NAN).is_nan());
    }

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
