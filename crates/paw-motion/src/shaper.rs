//! Input shaping: each axis' commanded position is the weighted sum of its planned position at a
//! few delays (the shaper's impulses), so a frame resonance the motion would ring is cancelled
//! by the motion itself.
//!
//! The main loop works out a shaper's impulses in floating point ([`Impulses::new`]) and turns
//! them into [`Taps`]: weights in 16 fractional bits that sum to exactly one, delays in profile
//! ticks. The interrupt keeps each axis' planned position every [`SAMPLE`] profile ticks in a
//! ring of [`HISTORY`] samples ([`Shaping`]), reads the delayed positions back with a linear
//! interpolation (a multiply by 0‥7 and a shift) and sums them relative to the position now, so
//! once the planned position stands still every term is zero and the axis ends exactly on the
//! planned step. No float, no division in [`Shaping::shape`].
//!
//! docs/math.md ("Input shaping") derives the impulse tables and their residual vibration.

#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;

mod history;
pub use history::{Advance, NoShaping, Shape, Shaping};

/// The shapers paw knows (impulse tables in docs/math.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShaperKind {
    /// Zero vibration: two impulses half a damped period apart.
    Zv,
    /// Modified ZV: three impulses 3/8 of a period apart (less delay than ZVD).
    Mzv,
    /// Zero vibration and derivative: three impulses, robust to a mistuned frequency.
    Zvd,
    /// Extra-insensitive, 5 % vibration allowed at the tuned frequency: three impulses.
    Ei,
    /// Two-hump extra-insensitive: four impulses, the widest band.
    TwoHumpEi,
}

impl ShaperKind {
    /// Every shaper, in the order of their wire codes.
    pub const ALL: [ShaperKind; 5] = [
        ShaperKind::Zv,
        ShaperKind::Mzv,
        ShaperKind::Zvd,
        ShaperKind::Ei,
        ShaperKind::TwoHumpEi,
    ];

    /// The configuration's name of the shaper (`zv`, `mzv`, `zvd`, `ei`, `2hump_ei`).
    pub fn name(self) -> &'static str {
        match self {
            ShaperKind::Zv => "zv",
            ShaperKind::Mzv => "mzv",
            ShaperKind::Zvd => "zvd",
            ShaperKind::Ei => "ei",
            ShaperKind::TwoHumpEi => "2hump_ei",
        }
    }

    /// The shaper of a configuration name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Impulses a shaper has at most.
pub const MAX_IMPULSES: usize = 4;
/// Planned-position samples each axis keeps.
pub const HISTORY: usize = 256;
/// Profile ticks per sample, as a shift.
pub const SAMPLE_SHIFT: u32 = 3;
/// Profile ticks per sample (8: 320 µs at 25 kHz).
pub const SAMPLE: u32 = 1 << SAMPLE_SHIFT;
/// The longest delay an impulse may have, profile ticks: the ring holds it and the sample
/// after it (81.3 ms at 25 kHz).
pub const MAX_DELAY: u32 = ((HISTORY as u32) - 2) << SAMPLE_SHIFT;
/// Fractional bits of a tap's weight.
pub const WEIGHT_BITS: u32 = 16;
/// The vibration the EI shapers leave at their tuned frequency.
const EI_TOLERANCE: f64 = 0.05;
/// The 2-hump EI's first amplitude at that tolerance: `(3X² + 2X + 3v²) / 16X` with
/// `X = (v²(√(1 − v²) + 1))^⅓` (a constant, so no cube root runs on the board; a test checks
/// it against the formula).
const TWO_HUMP_A1: f64 = 0.159_797_202_155_408_05;

/// `e^x` for `x ≤ 0` from additions, multiplications, divisions and exact conversions only, so
/// that every host (whose libms' `exp` may differ in the last place) works out the same
/// weights, and so the same steps and trace.
pub fn exp(x: f64) -> f64 {
    if !(x > -700.0) {
        return 0.0;
    }
    // x = n ln 2 + r, |r| ≤ ln 2 / 2; ln 2 in two parts so that n ln 2 is exact enough.
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let t = x * core::f64::consts::LOG2_E;
    let n = if t < 0.0 {
        (t - 0.5) as i64
    } else {
        (t + 0.5) as i64
    };
    let r = (x - n as f64 * LN2_HI) - n as f64 * LN2_LO;
    // Taylor to r¹⁴ (|r| ≤ 0.35: the next term is below 10⁻¹⁷), by Horner.
    let mut p = 1.0;
    for k in (1..=14).rev() {
        p = 1.0 + p * r / f64::from(k);
    }
    // × 2ⁿ, n ≥ −1010 here: an exponent's bits.
    p * f64::from_bits(((n + 1023) as u64) << 52)
}

/// Why a shaper cannot be set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ShaperError {
    /// The frequency is not a finite number above zero.
    Frequency,
    /// The damping ratio is not in [0, 1).
    Damping,
    /// The shaper's last impulse comes later than [`MAX_DELAY`] allows (the frequency is too
    /// low for the board's history); the lowest frequency it takes, in mHz.
    TooLow {
        /// The lowest frequency this shaper takes at this damping, mHz.
        min_mhz: u32,
    },
}

impl core::fmt::Display for ShaperError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ShaperError::Frequency => write!(f, "the shaper's frequency must be above 0 Hz"),
            ShaperError::Damping => write!(f, "the shaper's damping ratio must be in [0, 1)"),
            ShaperError::TooLow { min_mhz } => write!(
                f,
                "the shaper's frequency is below the {:.1} Hz the board's history allows",
                f64::from(*min_mhz) / 1000.0
            ),
        }
    }
}

/// A shaper's impulses: amplitudes summing to one, times in seconds from the first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impulses {
    /// Amplitudes (the first `n`).
    pub a: [f64; MAX_IMPULSES],
    /// Times, s (the first `n`; the first is 0).
    pub t: [f64; MAX_IMPULSES],
    /// How many.
    pub n: usize,
}

impl Impulses {
    /// The impulses of `kind` tuned to a resonance of natural frequency `freq_hz` and damping
    /// ratio `damping`.
    pub fn new(kind: ShaperKind, freq_hz: f64, damping: f64) -> Result<Self, ShaperError> {
        if !(freq_hz.is_finite() && freq_hz > 0.0) {
            return Err(ShaperError::Frequency);
        }
        if !(0.0..1.0).contains(&damping) {
            return Err(ShaperError::Damping);
        }
        let root = (1.0 - damping * damping).sqrt();
        // The damped period, and the decay over half of it.
        let td = 1.0 / (freq_hz * root);
        let k = exp(-damping * core::f64::consts::PI / root);
        let (a, t, n): ([f64; MAX_IMPULSES], [f64; MAX_IMPULSES], usize) = match kind {
            ShaperKind::Zv => ([1.0, k, 0.0, 0.0], [0.0, 0.5 * td, 0.0, 0.0], 2),
            ShaperKind::Zvd => ([1.0, 2.0 * k, k * k, 0.0], [0.0, 0.5 * td, td, 0.0], 3),
            ShaperKind::Mzv => {
                // Impulses 3/8 of a period apart: the decay over that spacing.
                let k = exp(-0.75 * damping * core::f64::consts::PI / root);
                let a1 = 1.0 - core::f64::consts::FRAC_1_SQRT_2;
                (
                    [a1, (core::f64::consts::SQRT_2 - 1.0) * k, a1 * k * k, 0.0],
                    [0.0, 0.375 * td, 0.75 * td, 0.0],
                    3,
                )
            }
            ShaperKind::Ei => {
                let v = EI_TOLERANCE;
                let a1 = 0.25 * (1.0 + v);
                (
                    [a1, 0.5 * (1.0 - v) * k, a1 * k * k, 0.0],
                    [0.0, 0.5 * td, td, 0.0],
                    3,
                )
            }
            ShaperKind::TwoHumpEi => {
                let a1 = TWO_HUMP_A1;
                let a2 = (0.5 - a1) * k;
                (
                    [a1, a2, a2 * k, a1 * k * k * k],
                    [0.0, 0.5 * td, td, 1.5 * td],
                    4,
                )
            }
        };
        let sum: f64 = a[..n].iter().sum();
        Ok(Self {
            a: a.map(|ai| ai / sum),
            t,
            n,
        })
    }

    /// The residual vibration these impulses leave on a resonance of natural frequency
    /// `freq_hz` and damping `damping`, relative to a single impulse (1: no reduction).
    pub fn residual(&self, freq_hz: f64, damping: f64) -> f64 {
        let w = 2.0 * core::f64::consts::PI * freq_hz;
        let wd = w * (1.0 - damping * damping).sqrt();
        let last = self.t[self.n - 1];
        let (mut c, mut s) = (0.0, 0.0);
        for i in 0..self.n {
            let decay = (-damping * w * (last - self.t[i])).exp();
            c += self.a[i] * decay * (wd * self.t[i]).cos();
            s += self.a[i] * decay * (wd * self.t[i]).sin();
        }
        (c * c + s * s).sqrt()
    }

    /// The delay the shaper adds to the motion: its impulses' centre of mass, s.
    pub fn delay(&self) -> f64 {
        (0..self.n).map(|i| self.a[i] * self.t[i]).sum()
    }
}

/// One axis' shaper in fixed point: weights in [`WEIGHT_BITS`] fractional bits summing to
/// exactly one, delays in profile ticks (the first 0, the others at least [`SAMPLE`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Taps {
    weight: [u32; MAX_IMPULSES],
    delay: [u16; MAX_IMPULSES],
    n: u8,
}

impl Taps {
    /// No shaping: the planned position as it is.
    pub const OFF: Taps = Taps {
        weight: [1 << WEIGHT_BITS, 0, 0, 0],
        delay: [0; MAX_IMPULSES],
        n: 1,
    };

    /// `imp` in fixed point at `profile_hz` profile ticks a second (`None` when its last
    /// impulse comes later than [`MAX_DELAY`]).
    pub fn new(imp: &Impulses, profile_hz: u32) -> Option<Self> {
        let hz = f64::from(profile_hz);
        let n = imp.n.clamp(1, MAX_IMPULSES);
        if !(imp.t[n - 1] * hz <= f64::from(MAX_DELAY)) {
            return None;
        }
        let mut t = Taps {
            n: n as u8,
            ..Taps::default()
        };
        let one = 1u32 << WEIGHT_BITS;
        for i in 0..n {
            t.weight[i] = (imp.a[i] * f64::from(one)).round() as u32;
            let d = (imp.t[i] * hz).round() as u16;
            t.delay[i] = if i == 0 { 0 } else { d.max(SAMPLE as u16) };
        }
        // Exactly one in sum: the largest weight takes the rounding.
        let sum: u32 = t.weight.iter().sum();
        let big = (0..n).max_by_key(|&i| t.weight[i]).unwrap_or(0);
        t.weight[big] = (t.weight[big] + one).wrapping_sub(sum);
        Some(t)
    }

    /// The taps of `kind` at `freq_hz` and `damping` for a board of `profile_hz`, with the
    /// lowest frequency the board takes named when `freq_hz` is below it.
    pub fn for_axis(
        kind: ShaperKind,
        freq_hz: f64,
        damping: f64,
        profile_hz: u32,
    ) -> Result<Self, ShaperError> {
        let imp = Impulses::new(kind, freq_hz, damping)?;
        Self::new(&imp, profile_hz).ok_or_else(|| {
            // Every delay scales as 1/f: the frequency whose last delay just fits.
            let span = imp.t[imp.n - 1] * freq_hz * f64::from(profile_hz);
            ShaperError::TooLow {
                min_mhz: (span / f64::from(MAX_DELAY) * 1000.0).ceil() as u32,
            }
        })
    }

    /// Taps as the wire gives them, `(weight in 2⁻¹⁶, delay in profile ticks)` (none: no
    /// shaping), if they are taps the history can run and that end every move on its step:
    /// at most [`MAX_IMPULSES`], weights summing to exactly one, the first at delay 0, the
    /// others in order from one sample to [`MAX_DELAY`].
    pub fn from_parts(parts: &[(u32, u16)]) -> Option<Self> {
        if parts.is_empty() {
            return Some(Self::OFF);
        }
        if parts.len() > MAX_IMPULSES || parts[0].1 != 0 {
            return None;
        }
        let mut t = Taps {
            n: parts.len() as u8,
            ..Taps::default()
        };
        let mut sum: u64 = 0;
        for (i, &(w, d)) in parts.iter().enumerate() {
            let after = i == 0 || (u32::from(d) >= SAMPLE && d >= parts[i - 1].1);
            if !after || u32::from(d) > MAX_DELAY {
                return None;
            }
            sum += u64::from(w);
            (t.weight[i], t.delay[i]) = (w, d);
        }
        (sum == 1 << WEIGHT_BITS).then_some(t)
    }

    /// The weights (the first [`Taps::len`]), 2⁻¹⁶.
    pub fn weights(&self) -> &[u32] {
        &self.weight[..usize::from(self.n)]
    }

    /// The delays (the first [`Taps::len`]), profile ticks.
    pub fn delays(&self) -> &[u16] {
        &self.delay[..usize::from(self.n)]
    }

    /// How many impulses.
    pub fn len(&self) -> usize {
        usize::from(self.n)
    }

    /// Whether it has no impulse (never: [`Taps::OFF`] has one).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Whether it shapes (more than one impulse).
    pub fn shapes(&self) -> bool {
        self.n > 1
    }

    /// The last impulse's delay, profile ticks.
    pub fn span(&self) -> u32 {
        u32::from(self.delay[usize::from(self.n.max(1)) - 1])
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    #[test]
    fn the_boards_exp_is_the_libms_to_a_few_parts_in_ten_to_the_sixteen() {
        let mut x = 0.0;
        while x > -40.0 {
            let (ours, std) = (exp(x), std::primitive::f64::exp(x));
            assert!(
                (ours - std).abs() <= 4e-16 * std,
                "{x}: {ours} against {std}"
            );
            x -= 0.013_7;
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NAN), 0.0);
        assert_eq!(exp(-1e9), 0.0);
    }

    #[test]
    fn the_two_hump_constant_is_its_formula() {
        let v2 = EI_TOLERANCE * EI_TOLERANCE;
        let x = std::primitive::f64::cbrt(v2 * ((1.0 - v2).sqrt() + 1.0));
        let a1 = (3.0 * x * x + 2.0 * x + 3.0 * v2) / (16.0 * x);
        assert!((a1 - TWO_HUMP_A1).abs() < 1e-16, "{a1}");
    }
}
