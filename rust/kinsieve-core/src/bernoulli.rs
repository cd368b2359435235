//! Exact Bernoulli(p) masks for 64 lanes at once.
//!
//! A lane succeeds when a uniform number U in [0, 1) is below p. U is drawn one binary digit at
//! a time, most significant first, for all 64 lanes in one `u64`: at digit j a lane whose digit
//! differs from p's digit is decided (U < p where p has a 1 and U a 0, U > p the other way round),
//! a lane whose digit agrees stays undecided. Only the lanes the caller asks about start out
//! undecided, and the loop stops as soon as none is left, so a word costs about
//! log2(lanes asked) + 1.3 random words, and exactly one for p = 1/2. Because every double is a
//! finite binary fraction, the comparison is exact: no bias at any p, however small or close to 1.

use rand::Rng;

use crate::rng::LaneStreams;
use crate::simd::Lanes;

/// Digits of p a pass of the lockstep masks' rounds compares (see [`Threshold::mask_lanes`]).
const DIGITS_AHEAD: usize = 4;

/// A swap probability prepared for digit-by-digit comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Threshold {
    /// The odd integer `m` with p = m / 2^`last` (unused for the always/never cases).
    mantissa: u64,
    /// Position of p's last 1 digit (p = 0.b1 b2 ... b_last); 0 for p = 0, and 0 marks p = 1
    /// together with `mantissa == 1`.
    last: u32,
    /// Digits 1..=64 of p, digit 1 in the most significant bit: the fast path.
    head: u64,
}

impl Threshold {
    /// Never succeeds.
    pub const NEVER: Threshold = Threshold {
        mantissa: 0,
        last: 0,
        head: 0,
    };
    /// Always succeeds.
    pub const ALWAYS: Threshold = Threshold {
        mantissa: 1,
        last: 0,
        head: u64::MAX,
    };

    /// Prepare `p`, which must lie in [0, 1] (values outside are clamped; NaN never succeeds).
    pub fn new(p: f64) -> Threshold {
        if p.is_nan() || p <= 0.0 {
            return Threshold::NEVER;
        }
        if p >= 1.0 {
            return Threshold::ALWAYS;
        }
        // p = significand * 2^exponent with an integer significand; strip trailing zeros so
        // `mantissa` is odd and `last` is the position of the final 1 digit.
        let bits = p.to_bits();
        let raw_exp = ((bits >> 52) & 0x7ff) as i32;
        let frac = bits & ((1u64 << 52) - 1);
        let (significand, exponent) = if raw_exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1u64 << 52), raw_exp - 1075)
        };
        let shift = significand.trailing_zeros();
        let mut threshold = Threshold {
            mantissa: significand >> shift,
            last: (-(exponent + shift as i32)) as u32,
            head: 0,
        };
        threshold.head = (1..=64).fold(0u64, |head, j| {
            head | (u64::from(threshold.last >= j && threshold.digit(j)) << (64 - j))
        });
        threshold
    }

    /// The probability this threshold stands for.
    pub fn probability(self) -> f64 {
        match (self.mantissa, self.last) {
            (0, _) => 0.0,
            (_, 0) => 1.0,
            (m, last) => m as f64 * 2f64.powi(-(last as i32)),
        }
    }

    /// True when no lane can ever succeed.
    pub fn is_never(self) -> bool {
        self.mantissa == 0
    }

    /// Digit j (1-based) of p's binary expansion.
    #[inline]
    fn digit(self, j: u32) -> bool {
        let from_end = self.last - j;
        from_end < 64 && (self.mantissa >> from_end) & 1 == 1
    }

    /// A mask whose set bits are the lanes of `lanes` that succeeded, each independently with
    /// probability p. Draws nothing when `lanes` is empty or p is 0 or 1.
    #[inline]
    pub fn mask<R: Rng + ?Sized>(self, lanes: u64, rng: &mut R) -> u64 {
        if lanes == 0 || self.mantissa == 0 {
            return 0;
        }
        if self.last == 0 {
            return lanes;
        }
        let mut undecided = lanes;
        let mut success = 0u64;
        let mut digits = self.head;
        for _ in 0..self.last.min(64) {
            let u = rng.next_u64();
            // all ones where p's digit is 1: a lane with u's digit 0 there is below p; a lane
            // stays undecided where u's digit equals p's.
            let one = ((digits as i64) >> 63) as u64;
            digits <<= 1;
            success |= undecided & !u & one;
            undecided &= !(u ^ one);
            if undecided == 0 {
                return success;
            }
        }
        self.past_64th_digit(undecided, success, rng)
    }

    /// Digits past the 64th (reached with probability below 2^-58 per word): same rule.
    #[cold]
    fn past_64th_digit<R: Rng + ?Sized>(
        self,
        mut undecided: u64,
        mut success: u64,
        rng: &mut R,
    ) -> u64 {
        for j in 65..=self.last {
            let u = rng.next_u64();
            if self.digit(j) {
                success |= undecided & !u;
                undecided &= u;
            } else {
                undecided &= !u;
            }
            if undecided == 0 {
                break;
            }
        }
        // Lanes still undecided agree with p on every digit it has, so U ≥ p: they fail.
        success
    }

    /// [`Threshold::mask`] for several column words at once, lane j of `lanes` belonging to
    /// the word whose stream is lane j of `streams`. Bit-identical to calling `mask` on each
    /// word with its own stream: a lane draws a word exactly when `mask` would, that is while
    /// it has undecided bits; the others' streams stand still.
    #[inline(always)]
    pub(crate) fn mask_lanes<V: Lanes>(self, lanes: V, streams: &mut LaneStreams<V>) -> V {
        if self.mantissa == 0 {
            return V::zero();
        }
        if self.last == 0 {
            return lanes;
        }
        let mut undecided = lanes;
        let mut success = V::zero();
        let mut digits = self.head;
        let rounds = self.last.min(64) as usize;
        let mut round = 0;
        // DIGITS_AHEAD digits per pass where that many are left: the generator's steps do not
        // wait for the digits' masks, and the loop branches once per pass.
        while round < rounds {
            let drawing = undecided.nonzero();
            if !V::any(drawing) {
                return success;
            }
            if round + DIGITS_AHEAD > rounds {
                let one = V::splat(((digits as i64) >> 63) as u64);
                digits <<= 1;
                let u = streams.next_where(drawing);
                success = success.or(undecided.and_not(u).and(one));
                undecided = undecided.and_not(u.xor(one));
                round += 1;
                continue;
            }
            let ones: [V; DIGITS_AHEAD] =
                std::array::from_fn(|i| V::splat(((digits << i) as i64 >> 63) as u64));
            digits <<= DIGITS_AHEAD;
            let (mut left, mut won) = (undecided, success);
            let u = streams.next_ahead::<DIGITS_AHEAD>(drawing, |i, u| {
                won = won.or(left.and_not(u).and(ones[i]));
                left = left.and_not(u.xor(ones[i]));
                left.nonzero()
            });
            let last = DIGITS_AHEAD - 1;
            success = won.or(left.and_not(u[last]).and(ones[last]));
            undecided = left.and_not(u[last].xor(ones[last]));
            round += DIGITS_AHEAD;
        }
        if self.last > 64 && !undecided.is_zero() {
            success = self.past_64th_digit_lanes(undecided, success, streams);
        }
        success
    }

    /// The lanes still undecided after 64 digits, one at a time with their own streams.
    #[cold]
    fn past_64th_digit_lanes<V: Lanes>(
        self,
        undecided: V,
        success: V,
        streams: &mut LaneStreams<V>,
    ) -> V {
        let (undecided, mut success) = (undecided.to_array(), success.to_array());
        for lane in (0..V::WIDTH).filter(|&lane| undecided[lane] != 0) {
            let mut rng = streams.lane(lane);
            success[lane] = self.past_64th_digit(undecided[lane], success[lane], &mut rng);
            streams.set_lane(lane, &rng);
        }
        V::load(&success)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::rng::{stream, Purpose};
    use crate::simd::{LockstepJob, MAX_WIDTH};

    #[test]
    fn probability_round_trips_exactly() {
        for p in [
            0.0,
            1.0,
            0.5,
            0.1,
            0.3,
            1e-300,
            5e-324,
            1.0 - f64::EPSILON / 2.0,
            0.75,
        ] {
            assert_eq!(Threshold::new(p).probability(), p, "p = {p}");
        }
    }

    #[test]
    fn half_needs_one_word() {
        let t = Threshold::new(0.5);
        assert_eq!(t.last, 1);
        let mut rng = stream(1, Purpose::Swaps, 0);
        let mut copy = rng.clone();
        let m = t.mask(u64::MAX, &mut rng);
        assert_eq!(m, !copy.next_u64());
        // the stream moved by exactly one word
        assert_eq!(rng.next_u64(), copy.next_u64());
    }

    #[test]
    fn only_requested_lanes_succeed() {
        let mut rng = stream(2, Purpose::Swaps, 0);
        for _ in 0..1000 {
            let lanes = rng.next_u64() & rng.next_u64();
            assert_eq!(Threshold::new(0.9).mask(lanes, &mut rng) & !lanes, 0);
        }
        assert_eq!(Threshold::ALWAYS.mask(0b1011, &mut rng), 0b1011);
        assert_eq!(Threshold::NEVER.mask(u64::MAX, &mut rng), 0);
    }

    /// Compares the lockstep mask with the scalar one lane by lane, streams included.
    struct LanesMatchScalar;

    impl LockstepJob for LanesMatchScalar {
        fn run<V: Lanes>(self) {
            let mut source = stream(9, Purpose::Swaps, 0);
            // some lanes empty, so their streams must stand still
            let mut lanes = [0u64; MAX_WIDTH];
            for (j, lane) in lanes.iter_mut().enumerate().take(V::WIDTH) {
                *lane = if j % 3 == 1 { 0 } else { source.next_u64() };
            }
            let rngs: Vec<_> = (0..V::WIDTH as u64)
                .map(|j| stream(4, Purpose::Swaps, j))
                .collect();
            for p in [0.0, 1.0, 0.5, 0.3, 0.9, 1e-300, 1.0 - f64::EPSILON / 2.0] {
                let t = Threshold::new(p);
                let mut scalar = rngs.clone();
                let expected: Vec<u64> = (0..V::WIDTH)
                    .map(|j| t.mask(lanes[j], &mut scalar[j]))
                    .collect();
                let mut streams = LaneStreams::<V>::load(rngs.iter());
                let got = t.mask_lanes(V::load(&lanes), &mut streams).to_array();
                assert_eq!(&got[..V::WIDTH], &expected[..], "p = {p}");
                let mut after = rngs.clone();
                streams.store(after.iter_mut());
                assert_eq!(after, scalar, "streams, p = {p}");
                // the digits past the 64th, reached with probability 2^-58 in the automaton
                let success = [0b1010u64; MAX_WIDTH];
                let mut scalar = rngs.clone();
                // `mask` continues only the lanes still undecided, as the lockstep version must
                let expected: Vec<u64> = (0..V::WIDTH)
                    .map(|j| match lanes[j] {
                        0 => success[j],
                        undecided => t.past_64th_digit(undecided, success[j], &mut scalar[j]),
                    })
                    .collect();
                let mut streams = LaneStreams::<V>::load(rngs.iter());
                let undecided = V::load(&lanes);
                let got = t
                    .past_64th_digit_lanes(undecided, V::load(&success), &mut streams)
                    .to_array();
                assert_eq!(&got[..V::WIDTH], &expected[..], "past 64, p = {p}");
                let mut after = rngs.clone();
                streams.store(after.iter_mut());
                assert_eq!(after, scalar, "streams past 64, p = {p}");
            }
        }
    }

    #[test]
    fn lockstep_masks_match_the_scalar_mask_lane_by_lane() {
        let mut checked = 0;
        for kernel in Kernel::available() {
            match kernel {
                Kernel::Avx512(cpu) => cpu.run(LanesMatchScalar),
                Kernel::Avx2(cpu) => cpu.run(LanesMatchScalar),
                Kernel::Scalar => continue,
            }
            checked += 1;
        }
        assert_eq!(checked, Kernel::available().len() - 1);
    }
}
