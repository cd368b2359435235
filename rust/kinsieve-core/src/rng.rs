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

/// What a stream is used for; keeps the streams of different jobs apart under one seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum Purpose {
    /// Swap decisions of the automaton, one stream per column word.
    Swaps = 1,
    /// The balanced initialiser.
    Init = 2,
}

/// SplitMix64's output function: a bijective 64-bit mixer with full avalanche.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The generator of stream `index` for `purpose` under `seed`.
pub fn stream(seed: u64, purpose: Purpose, index: u64) -> StreamRng {
    const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;
    let key = mix64(mix64(seed ^ (purpose as u64).wrapping_mul(GOLDEN)).wrapping_add(index));
    StreamRng::seed_from_u64(key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a = stream(7, Purpose::Swaps, 3).next_u64();
        assert_eq!(a, stream(7, Purpose::Swaps, 3).next_u64());
        assert_ne!(a, stream(7, Purpose::Swaps, 4).next_u64());
        assert_ne!(a, stream(7, Purpose::Init, 3).next_u64());
        assert_ne!(a, stream(8, Purpose::Swaps, 3).next_u64());
    }
}
