//! The interrupt's side of shaping: every axis' planned position every [`SAMPLE`] profile
//! ticks, the delayed positions read back from it, and pressure advance on E.
//!
//! Pressure advance leads E by K times the extrusion speed, averaged over a window centred on
//! the moment commanded (Klipper's smoothing is centred too): so that the window can see
//! ahead, every axis is commanded `half` a window late, the same for all, which keeps the path
//! and adds that delay to the machine's response. Only extruding moves (E forward while X or
//! Y moves) count towards the speed, so a retract or a prime is not advanced.

#[allow(unused_imports)] // float methods come from here on targets whose core lacks them
use num_traits::Float;
use paw_hal::AXES;

use super::{Taps, HISTORY, MAX_DELAY, SAMPLE, SAMPLE_SHIFT, WEIGHT_BITS};

/// What the step engine asks of its shaping each profile tick ([`Shaping`], or [`NoShaping`]).
pub trait Shape {
    /// Takes this profile tick's planned positions (2⁻³² steps) and gives the positions the
    /// axes are commanded to.
    fn shape(&mut self, x: &[i64; AXES]) -> [i64; AXES];
    /// Whether every axis' commanded position has reached its planned one and stands.
    fn settled(&self) -> bool;
    /// Forgets the history: every axis stands at `x` (after an e-stop, or when set).
    fn reseat(&mut self, x: &[i64; AXES]);
}

/// No shaping: the planned positions as they are.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoShaping;

impl Shape for NoShaping {
    fn shape(&mut self, x: &[i64; AXES]) -> [i64; AXES] {
        *x
    }
    fn settled(&self) -> bool {
        true
    }
    fn reseat(&mut self, _: &[i64; AXES]) {}
}

/// Pressure advance in fixed point: half the smoothing window (profile ticks) and the gain
/// K / window (2⁻¹⁶ per profile tick).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Advance {
    half: u16,
    gain: u32,
}

impl Advance {
    /// No pressure advance.
    pub const OFF: Advance = Advance { half: 0, gain: 0 };

    /// K = `k_s` seconds of lead, averaged over `smooth_s` seconds, at `profile_hz` (`None`
    /// for K outside [0, 1] s or a window outside one sample … the history).
    pub fn new(k_s: f64, smooth_s: f64, profile_hz: u32) -> Option<Self> {
        let hz = f64::from(profile_hz);
        if !(0.0..=1.0).contains(&k_s) || !smooth_s.is_finite() {
            return None;
        }
        if k_s == 0.0 {
            return Some(Self::OFF);
        }
        let half = (smooth_s * hz / 2.0).round();
        if !(half <= f64::from(MAX_DELAY)) {
            return None;
        }
        let gain = (k_s * hz / (2.0 * half) * f64::from(1u32 << WEIGHT_BITS)).round();
        // The window's bounds are the wire's: one rule for both.
        Self::from_parts(half as u16, gain as u32)
    }

    /// As the wire gives it: half the window (profile ticks) and the gain (2⁻¹⁶ per profile
    /// tick), if the history holds the window (both 0: off).
    pub fn from_parts(half: u16, gain: u32) -> Option<Self> {
        if gain == 0 {
            return Some(Self::OFF);
        }
        let fits = u32::from(half) >= SAMPLE && 2 * u32::from(half) <= MAX_DELAY;
        fits.then_some(Self { half, gain })
    }

    /// Half the window, profile ticks, and the gain, 2⁻¹⁶ per profile tick (0, 0: off).
    pub fn parts(&self) -> (u16, u32) {
        (self.half, self.gain)
    }

    /// Whether it advances E.
    pub fn is_on(&self) -> bool {
        self.gain != 0
    }

    /// The delay it adds to every axis, profile ticks.
    pub fn delay(&self) -> u32 {
        if self.is_on() {
            u32::from(self.half)
        } else {
            0
        }
    }
}

/// E's extrusion in the history, after the axes.
const EXTRUDED: usize = AXES;

/// Every axis' taps, pressure advance, and the history of planned positions (10 KiB: the
/// interrupt's side keeps it beside the engine, which the main loop copies for holds and so
/// must stay small).
#[derive(Debug, Clone)]
pub struct Shaping {
    taps: [Taps; AXES],
    advance: Advance,
    /// Each axis' planned position, then E's extrusion, every [`SAMPLE`] profile ticks.
    ring: [[i64; HISTORY]; AXES + 1],
    /// Profile ticks since the history was reseated (wrapping).
    now: u32,
    /// Profile ticks each channel has stood still (saturating).
    calm: [u32; AXES + 1],
    /// Whether, as of the last profile tick, every channel has stood for its last delay
    /// ([`Shape::settled`], worked out once a tick).
    still: bool,
    /// The planned positions of the last profile tick, and E's extrusion so far (2⁻³² steps).
    last: [i64; AXES],
    extruded: i64,
}

impl Default for Shaping {
    fn default() -> Self {
        Self::new()
    }
}

/// `x(now − d)` from a ring sampled every [`SAMPLE`] profile ticks (`d` at least one
/// sample): the two samples around it, interpolated (a multiply by 0‥7 and a shift).
fn delayed(ring: &[i64; HISTORY], now: u32, d: u32) -> i64 {
    let q = now.wrapping_sub(d);
    let n = (q >> SAMPLE_SHIFT) as usize;
    let f = i64::from(q & (SAMPLE - 1));
    let s0 = ring[n % HISTORY];
    let s1 = ring[(n + 1) % HISTORY];
    s0.wrapping_add(s1.wrapping_sub(s0).wrapping_mul(f) >> SAMPLE_SHIFT)
}

/// Every sample of `ring` at `x` (one copy of the unrolled loop for every ring: code size on
/// the boards).
#[inline(never)]
fn fill(ring: &mut [i64; HISTORY], x: i64) {
    ring.fill(x);
}

/// `a − b` in 2⁻²⁴ steps, within ±2²² steps (a bound only a corrupt history reaches): times a
/// weight below 2¹⁷ it stays within 63 bits.
fn apart(a: i64, b: i64) -> i64 {
    (a.wrapping_sub(b) >> 8).clamp(-(1 << 46), 1 << 46)
}

impl Shaping {
    /// No axis shaped, no pressure advance, every axis at 0.
    pub fn new() -> Self {
        Self {
            taps: [Taps::OFF; AXES],
            advance: Advance::OFF,
            ring: [[0; HISTORY]; AXES + 1],
            now: 0,
            calm: [u32::MAX; AXES + 1],
            still: true,
            last: [0; AXES],
            extruded: 0,
        }
    }

    /// Axis `k`'s taps.
    pub fn taps(&self, k: usize) -> Taps {
        self.taps[k % AXES]
    }

    /// The pressure advance.
    pub fn advance(&self) -> Advance {
        self.advance
    }

    /// Whether axis `k`'s taps after the pressure advance's delay fit the history.
    fn fits(taps: &Taps, advance: &Advance) -> bool {
        taps.span() + advance.delay() <= MAX_DELAY
    }

    /// Sets axis `k`'s taps, the axes standing at `x` (the main loop does so only with the
    /// engine idle and [`Shape::settled`]); `false`, nothing changed, where they do not fit the
    /// history with the pressure advance's delay.
    pub fn set_taps(&mut self, k: usize, taps: Taps, x: &[i64; AXES]) -> bool {
        if k >= AXES || !Self::fits(&taps, &self.advance) {
            return false;
        }
        self.taps[k] = taps;
        self.reseat(x);
        true
    }

    /// Sets the pressure advance on E, as [`Shaping::set_taps`].
    pub fn set_advance(&mut self, advance: Advance, x: &[i64; AXES]) -> bool {
        if !self.taps.iter().all(|t| Self::fits(t, &advance)) {
            return false;
        }
        self.advance = advance;
        self.reseat(x);
        true
    }
}

impl Shape for Shaping {
    fn shape(&mut self, x: &[i64; AXES]) -> [i64; AXES] {
        if *x == self.last && self.still {
            // Everything stands and the history reads `x` as far back as it looks: time stands
            // still for it too, so where the samples fall in the next move does not depend on
            // how long the machine stood (a simulation skips those ticks, a board runs them).
            return *x;
        }
        let now = self.now;
        self.now = now.wrapping_add(1);
        let sample = now & (SAMPLE - 1) == 0;
        let slot = (now >> SAMPLE_SHIFT) as usize % HISTORY;
        let base = self.advance.delay();
        // E forward while X or Y moves: extrusion, which the pressure advance leads.
        let de = x[3].wrapping_sub(self.last[3]);
        if self.advance.is_on() && de > 0 && (x[0] != self.last[0] || x[1] != self.last[1]) {
            self.extruded = self.extruded.wrapping_add(de);
            self.calm[EXTRUDED] = 0;
        } else {
            self.calm[EXTRUDED] = self.calm[EXTRUDED].saturating_add(1);
        }
        if sample {
            self.ring[EXTRUDED][slot] = self.extruded;
        }
        let mut out = *x;
        for k in 0..AXES {
            if x[k] == self.last[k] {
                self.calm[k] = self.calm[k].saturating_add(1);
            } else {
                (self.calm[k], self.last[k]) = (0, x[k]);
            }
            let taps = &self.taps[k];
            if !taps.shapes() && base == 0 {
                continue;
            }
            let ring = &mut self.ring[k];
            if sample {
                ring[slot] = x[k];
            }
            // Σ wᵢ (x(t − dᵢ) − x(t)), in 2⁻²⁴ steps times the weights' 2⁻¹⁶; a tap at delay
            // 0 adds nothing. The weights sum to one, so the axis stands where it is planned.
            let mut acc: i64 = 0;
            // The fixed arrays indexed below their length: no bounds check, no panic path.
            let n = usize::from(taps.n).min(super::MAX_IMPULSES);
            for (&w, &d) in taps.weight[..n].iter().zip(&taps.delay[..n]) {
                let d = u32::from(d) + base;
                if d != 0 {
                    let d = apart(delayed(ring, now, d), x[k]);
                    acc = acc.wrapping_add(d.wrapping_mul(i64::from(w)));
                }
            }
            out[k] = x[k].wrapping_add(acc >> (WEIGHT_BITS - 8));
        }
        if self.advance.is_on() {
            // K × the extrusion over the window centred on t − half, over the window.
            let window = 2 * u32::from(self.advance.half);
            let d = apart(self.extruded, delayed(&self.ring[EXTRUDED], now, window));
            // In 128 bits: a high gain over a short window times a long extrusion.
            let lead = (i128::from(d) * i128::from(self.advance.gain)) >> (WEIGHT_BITS - 8);
            let lead = lead.clamp(-(1 << 62), 1 << 62) as i64;
            out[3] = out[3].wrapping_add(lead);
        }
        self.still = self.stands();
        out
    }

    fn settled(&self) -> bool {
        self.still
    }

    #[inline(never)]
    fn reseat(&mut self, x: &[i64; AXES]) {
        for (ring, &x) in self.ring.iter_mut().zip(x) {
            fill(ring, x);
        }
        fill(&mut self.ring[EXTRUDED], self.extruded);
        self.last = *x;
        self.calm = [u32::MAX; AXES + 1];
        self.still = true;
    }
}

impl Shaping {
    /// Whether every channel has stood for its last delay (and so each axis stands where it
    /// is planned).
    fn stands(&self) -> bool {
        let base = self.advance.delay();
        let axes = (0..AXES).all(|k| {
            let span = self.taps[k].span() + base;
            span == 0 || self.calm[k] > span + SAMPLE
        });
        axes && (!self.advance.is_on() || self.calm[EXTRUDED] > 2 * base + SAMPLE)
    }
}
