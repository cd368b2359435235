//! Random streams: one master seed, one independent Xoshiro256++ stream per fixed unit of work.
//!
//! A stream is identified by a `(purpose, index)` pair, e.g. the automaton gives each 64-lane
//! column word its own stream and the initialiser uses a purpose of its own. Streams are never
//! tied to threads, so a seed gives the same result on any number of threads.
//!
//! The stream key is a SplitMix64 finalisation of the seed, purpose and index; Xoshiro256++ is
//! then seeded from that key through `seed_from_u64` (itself SplitMix64), the construction the
//! generator's authors recommend for seeding many generators.

use rand_xoshiro::rand_core::SeedableRng;
pub use rand_xoshiro::Xoshiro256PlusPlus as StreamRng;

use crate::simd::{DrawLanes, Lanes};

/// What a stream is used for; keeps the streams of different jobs apart under one seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Swap decisions of the automaton, one stream per column word.
    Swaps = 1,
    /// The balanced initialiser.
    Init = 2,
    /// The periodic rings that measure the stationary current ([`crate::ring`]), one stream
    /// per composition and column word.
    Ring = 3,
}

/// SplitMix64's output function: a bijective 64-bit mixer with full avalanche.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The golden-ratio increment of SplitMix64 (also keeps the purposes apart).
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// The generator of stream `index` for `purpose` under `seed`.
pub fn stream(seed: u64, purpose: Purpose, index: u64) -> StreamRng {
    StreamRng::seed_from_u64(stream_key(seed, purpose, index))
}

/// The SplitMix64 seed of stream `index`, before `seed_from_u64`.
fn stream_key(seed: u64, purpose: Purpose, index: u64) -> u64 {
    mix64(purpose_key(seed, purpose).wrapping_add(index))
}

/// The part of [`stream_key`] that all streams of one purpose share.
fn purpose_key(seed: u64, purpose: Purpose) -> u64 {
    mix64(seed ^ (purpose as u64).wrapping_mul(GOLDEN))
}

/// [`mix64`] in every lane.
#[inline(always)]
fn mix64_lanes<V: DrawLanes>(z: V) -> V {
    let z = mul_lanes(z.xor(z.shr(30)), 0xbf58_476d_1ce4_e5b9);
    let z = mul_lanes(z.xor(z.shr(27)), 0x94d0_49bb_1331_11eb);
    z.xor(z.shr(31))
}

/// Lane-wise `x.wrapping_mul(c)` from 32-bit products.
#[inline(always)]
fn mul_lanes<V: DrawLanes>(x: V, c: u64) -> V {
    let (low, high) = (V::splat(c & 0xffff_ffff), V::splat(c >> 32));
    let cross = x.shr(32).mul_low32(low).add(x.mul_low32(high));
    x.mul_low32(low).add(cross.shl(32))
}

/// The four state words of a stream (s0..s3 of Xoshiro256++).
pub fn state_words(rng: &StreamRng) -> [u64; 4] {
    let bytes = rng.state();
    std::array::from_fn(|i| u64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().unwrap()))
}

/// The stream whose state words are `words` (as returned by [`state_words`]; never all zero).
pub fn from_state_words(words: [u64; 4]) -> StreamRng {
    let mut bytes = [0u8; 32];
    for (chunk, word) in bytes.chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&word.to_le_bytes());
    }
    StreamRng::from_seed(bytes)
}

/// Xoshiro256++ run in every lane of a vector at once: lane j is an independent stream,
/// bit-identical to the [`StreamRng`] its state was loaded from.
#[derive(Clone, Copy)]
pub(crate) struct LaneStreams<V: Lanes> {
    s: [V; 4],
}

/// Most outputs [`LaneStreams::next_ahead`] computes ahead.
pub(crate) const MAX_AHEAD: usize = 8;

/// One xoshiro256++ step in every lane, step for step as its reference implementation: the
/// output and the next state.
#[inline(always)]
fn xoshiro_step<V: Lanes>([s0, s1, s2, s3]: [V; 4]) -> (V, [V; 4]) {
    let result = s0.add(s3).rotl(23).add(s0);
    let t = s1.shl(17);
    let s2 = s2.xor(s0);
    let s3 = s3.xor(s1);
    let s1 = s1.xor(s2);
    let s0 = s0.xor(s3);
    let s2 = s2.xor(t);
    let s3 = s3.rotl(45);
    (result, [s0, s1, s2, s3])
}

impl<V: DrawLanes> LaneStreams<V> {
    /// Streams `first, first + 1, …` for `purpose` under `seed`, one per lane, made in the
    /// lanes: the same generators as [`stream`] (`seed_from_u64` fills the four state words
    /// with the next four SplitMix64 outputs after the key; they are never all zero, as the
    /// outputs of four different states under a bijective mixer).
    #[inline(always)]
    pub(crate) fn seeded(seed: u64, purpose: Purpose, first: u64) -> Self {
        let mut indices = [0u64; crate::simd::MAX_WIDTH];
        for (k, index) in indices.iter_mut().enumerate() {
            *index = first.wrapping_add(k as u64);
        }
        let key = mix64_lanes(V::splat(purpose_key(seed, purpose)).add(V::load(&indices)));
        let mut step = key;
        let s = std::array::from_fn(|_| {
            step = step.add(V::splat(GOLDEN));
            mix64_lanes(step)
        });
        LaneStreams { s }
    }
}

impl<V: Lanes> LaneStreams<V> {
    /// Gather the states of `V::WIDTH` streams, one per lane.
    #[inline(always)]
    pub(crate) fn load<'a>(streams: impl Iterator<Item = &'a StreamRng>) -> Self {
        let mut words = [[0u64; crate::simd::MAX_WIDTH]; 4];
        for (lane, rng) in streams.enumerate() {
            for (k, w) in state_words(rng).into_iter().enumerate() {
                words[k][lane] = w;
            }
        }
        LaneStreams {
            s: words.map(|k| V::load(&k)),
        }
    }

    /// Scatter the lane states back into the streams they came from.
    #[inline(always)]
    pub(crate) fn store<'a>(&self, streams: impl Iterator<Item = &'a mut StreamRng>) {
        let words = self.s.map(V::to_array);
        for (lane, rng) in streams.enumerate() {
            *rng = from_state_words(std::array::from_fn(|k| words[k][lane]));
        }
    }

    /// The stream of one lane, for the rare scalar continuation of a mask.
    pub(crate) fn lane(&self, lane: usize) -> StreamRng {
        from_state_words(self.s.map(|k| V::to_array(k)[lane]))
    }

    /// Put the stream of one lane back.
    pub(crate) fn set_lane(&mut self, lane: usize, rng: &StreamRng) {
        for (k, w) in self.s.iter_mut().zip(state_words(rng)) {
            let mut words = k.to_array();
            words[lane] = w;
            *k = V::load(&words);
        }
    }

    /// The next output of every lane in `drawing`; the other lanes' streams do not move.
    #[inline(always)]
    pub(crate) fn next_where(&mut self, drawing: V::Mask) -> V {
        let (result, new) = xoshiro_step(self.s);
        self.s = std::array::from_fn(|k| V::select(drawing, new[k], self.s[k]));
        result
    }

    /// `N` outputs in a row (`N` at most [`MAX_AHEAD`]): the first from every lane in
    /// `drawing`, output `i + 1` from the lanes that `then(i, output i)` names (called for
    /// `i = 0, 1, …, N − 2` in turn, each mask among the one before). A lane's stream moves
    /// once per output it gives, exactly as `N` calls of [`LaneStreams::next_where`] would
    /// move it; but the generator's `N` steps are computed before any mask is known, so they
    /// overlap with the work that decides the masks.
    #[inline(always)]
    pub(crate) fn next_ahead<const N: usize>(
        &mut self,
        drawing: V::Mask,
        mut then: impl FnMut(usize, V) -> V::Mask,
    ) -> [V; N] {
        assert!(N >= 1 && N <= MAX_AHEAD);
        let mut states = [self.s; MAX_AHEAD + 1];
        let mut outputs = [V::zero(); N];
        for i in 0..N {
            (outputs[i], states[i + 1]) = xoshiro_step(states[i]);
        }
        let mut masks = [drawing; MAX_AHEAD];
        for i in 1..N {
            masks[i] = then(i - 1, outputs[i - 1]);
        }
        // a lane that drew k outputs ends at state k
        let mut end = states[N];
        for i in (0..N).rev() {
            end = std::array::from_fn(|k| V::select(masks[i], end[k], states[i][k]));
        }
        self.s = end;
        outputs
    }

    /// The next output of every lane (every stream moves).
    #[inline(always)]
    pub(crate) fn next(&mut self) -> V {
        let (result, new) = xoshiro_step(self.s);
        self.s = new;
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn state_words_round_trip() {
        for index in 0..100 {
            let mut rng = stream(3, Purpose::Swaps, index);
            rng.next_u64();
            let mut copy = from_state_words(state_words(&rng));
            for _ in 0..10 {
                assert_eq!(copy.next_u64(), rng.next_u64());
            }
        }
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a = stream(7, Purpose::Swaps, 3).next_u64();
        assert_eq!(a, stream(7, Purpose::Swaps, 3).next_u64());
        assert_ne!(a, stream(7, Purpose::Swaps, 4).next_u64());
        assert_ne!(a, stream(7, Purpose::Init, 3).next_u64());
        assert_ne!(a, stream(8, Purpose::Swaps, 3).next_u64());
    }
}
