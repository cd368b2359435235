//! One Curveball trade between two lines: the positions where exactly one of them has a one
//! are dealt again uniformly, a group of pairs at a time with their draws made in lockstep.

use super::lines::LineIndex;
use super::lockstep::{LaneSource, LockstepDraws};
use super::random::below;
use crate::kernel::Kernel;
use crate::rng::{stream, Purpose, StreamRng};
use crate::simd::{deposit_bits, DrawingJob, MAX_WIDTH};

/// The working memory of the trades of one group of pairs (one per thread, reused).
pub(super) struct Scratch<I> {
    /// The disputed positions of a pair traded without the lockstep draws.
    pub(super) positions: Vec<I>,
    /// The ranks of the disputed positions of the pair being finished, shuffled.
    ranks: Vec<u32>,
    /// Its drawn ranks as bits.
    drawn: Vec<u64>,
    /// The group's draws, pair after pair.
    draws: Vec<u32>,
    /// Each pair's stream.
    pub(super) streams: Vec<StreamRng>,
    /// Each pair's ones that only its first row has, its disputed positions, and its draws.
    only_a: Vec<usize>,
    disputed: Vec<usize>,
    counts: Vec<usize>,
}

impl<I> Default for Scratch<I> {
    fn default() -> Self {
        Scratch {
            positions: Vec::new(),
            ranks: Vec::new(),
            drawn: Vec::new(),
            draws: Vec::new(),
            streams: Vec::with_capacity(MAX_WIDTH),
            only_a: Vec::with_capacity(MAX_WIDTH),
            disputed: Vec::with_capacity(MAX_WIDTH),
            counts: Vec::with_capacity(MAX_WIDTH),
        }
    }
}

impl<I: LineIndex> Scratch<I> {
    /// Count the disputes of a group of at most `kernel.width()` pairs (pair `k` trading with
    /// stream `first + k` of `round_key`) and, unless a line is too long for the lockstep
    /// draws (more than `u32::MAX` disputed positions: then `false`, with the streams made),
    /// make every pair's draws with `kernel`.
    pub(super) fn plan<'p>(
        &mut self,
        pairs: impl Iterator<Item = (&'p [u64], &'p [u64])>,
        first: usize,
        round_key: u64,
        kernel: Kernel,
    ) -> bool {
        self.only_a.clear();
        self.disputed.clear();
        self.counts.clear();
        for (a, b) in pairs {
            let (only_a, disputed) = dispute(a, b);
            self.only_a.push(only_a);
            self.disputed.push(disputed);
            self.counts.push(draws_of(only_a, disputed));
        }
        if self.disputed.iter().any(|&d| d > u32::MAX as usize) {
            self.streams.clear();
            self.streams.extend(
                (0..self.counts.len())
                    .map(|k| stream(round_key, Purpose::Init, (first + k) as u64)),
            );
            return false;
        }
        let total: usize = self.counts.iter().sum();
        self.draws.clear();
        // Exactly: the memory estimate counts one group's draws per thread.
        self.draws.reserve_exact(total);
        self.draws.resize(total, 0);
        if total > 0 {
            let job = LockstepDraws {
                source: LaneSource::Round {
                    key: round_key,
                    first: first as u64,
                },
                disputed: &self.disputed,
                counts: &self.counts,
                out: &mut self.draws,
            };
            match kernel {
                Kernel::Scalar => job.run::<u64>(),
                Kernel::Avx2(avx2) => avx2.run_drawing(job),
                Kernel::Avx512(avx512) => avx512.run_drawing(job),
            }
        }
        true
    }

    /// Finish the trade of pair `k` of the planned group, rows `a` and `b`, with its draws.
    ///
    /// The partial Fisher–Yates shuffle runs on the ranks `0..disputed` of the disputed
    /// positions rather than on the positions themselves (the same swaps, so the drawn ranks
    /// name the drawn positions), and the drawn ranks, as bits, are deposited at the disputed
    /// positions word by word ([`deposit_bits`]): no list of positions is decoded.
    pub(super) fn finish(&mut self, k: usize, a: &mut [u64], b: &mut [u64]) {
        let count = self.counts[k];
        if count == 0 {
            return;
        }
        let start: usize = self.counts[..k].iter().sum();
        let disputed = self.disputed[k];
        let draws = &self.draws[start..start + count];
        let drawn = &mut self.drawn;
        drawn.clear();
        drawn.resize(disputed.div_ceil(64), 0);
        // Step `i` of the shuffle swaps slots `i` and `i + j`; slot `i` is never touched again,
        // so its new value (the rank drawn at step `i`) is marked at once instead of stored,
        // and only slot `i + j` is written back.
        if disputed <= SMALL_DISPUTE {
            // A few words: ranks in bytes, and one flag byte per rank, packed afterwards,
            // rather than a chain of read-modify-writes of the same words.
            let mut ranks = BYTE_RANKS;
            let mut flags = [0u8; SMALL_DISPUTE];
            for (i, &j) in draws.iter().enumerate() {
                let slot = i + j as usize;
                let chosen = ranks[slot];
                ranks[slot] = ranks[i];
                flags[usize::from(chosen)] = 1;
            }
            for (word, bytes) in drawn.iter_mut().zip(flags.chunks_exact(64)) {
                *word = pack_flags(bytes);
            }
        } else {
            let ranks = &mut self.ranks;
            ranks.clear();
            // Exactly: the memory estimate counts one line's worth of ranks per thread.
            ranks.reserve_exact(disputed);
            ranks.extend(0..disputed as u32);
            for (i, &j) in draws.iter().enumerate() {
                let slot = i + j as usize;
                let chosen = ranks[slot];
                ranks[slot] = ranks[i];
                drawn[chosen as usize / 64] |= 1 << (chosen % 64);
            }
        }
        let a_receives = count == self.only_a[k];
        let mut offset = 0;
        for (x, y) in a.iter_mut().zip(b.iter_mut()) {
            let d = *x ^ *y;
            if d == 0 {
                continue;
            }
            let common = *x & *y;
            let s = deposit_bits(bits_at(drawn, offset), d);
            offset += d.count_ones() as usize;
            let (receiver, giver) = (common | s, common | (d & !s));
            (*x, *y) = if a_receives {
                (receiver, giver)
            } else {
                (giver, receiver)
            };
        }
    }
}

/// A bound on the small fixed part of a thread's [`Scratch`] (its streams and counts).
pub(super) const SCRATCH_BYTES: u128 = (MAX_WIDTH * (32 + 3 * 8)) as u128;

/// Trades with at most this many disputed positions shuffle their ranks as bytes and mark the
/// drawn ones with flag bytes.
const SMALL_DISPUTE: usize = 256;

/// The ranks `0..SMALL_DISPUTE` as bytes, the start of a small trade's shuffle.
const BYTE_RANKS: [u8; SMALL_DISPUTE] = {
    let mut ranks = [0u8; SMALL_DISPUTE];
    let mut r = 0;
    while r < SMALL_DISPUTE {
        ranks[r] = r as u8;
        r += 1;
    }
    ranks
};

/// The 64 flags (bytes 0 or 1) of `bytes` as the bits of a word, flag `i` at bit `i`.
fn pack_flags(bytes: &[u8]) -> u64 {
    bytes
        .chunks_exact(8)
        .enumerate()
        .fold(0, |word, (k, chunk)| {
            let eight = u64::from_le_bytes(chunk.try_into().expect("8 bytes"));
            // Byte i (0 or 1) of `eight` lands on bit 56 + i of the product and nothing carries:
            // the product's terms are distinct powers of two.
            word | (eight.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * k)
        })
}

/// The 64 bits of `words` (a bit string, word 0 first) from bit `offset` on, zeros past the
/// end.
fn bits_at(words: &[u64], offset: usize) -> u64 {
    let (word, shift) = (offset / 64, offset % 64);
    let low = words.get(word).map_or(0, |w| w >> shift);
    if shift == 0 {
        low
    } else {
        low | words.get(word + 1).map_or(0, |w| w << (64 - shift))
    }
}

/// Ones only `a` has, and the positions where exactly one of `a`, `b` has a one.
fn dispute(a: &[u64], b: &[u64]) -> (usize, usize) {
    a.iter().zip(b).fold((0, 0), |(only_a, disputed), (x, y)| {
        (
            only_a + (x & !y).count_ones() as usize,
            disputed + (x ^ y).count_ones() as usize,
        )
    })
}

/// Draws of a trade: the smaller share, or none when one row owns every disputed column (each
/// deal then reproduces the current rows).
fn draws_of(only_a: usize, disputed: usize) -> usize {
    if only_a == 0 || only_a == disputed {
        0
    } else {
        only_a.min(disputed - only_a)
    }
}

/// One Curveball trade between rows `a` and `b`: the common ones stay, and the columns where
/// exactly one row has a one are dealt back uniformly at random in the old counts.
///
/// Only the smaller share is drawn (a uniform subset of the disputed columns by a partial
/// Fisher–Yates shuffle); the other row receives the complement.
pub(super) fn trade<I: LineIndex>(
    a: &mut [u64],
    b: &mut [u64],
    positions: &mut Vec<I>,
    rng: &mut StreamRng,
) {
    let (only_a, disputed) = dispute(a, b);
    let drawn = draws_of(only_a, disputed);
    if drawn == 0 {
        return;
    }
    disputed_positions(a, b, disputed, positions);
    // The generator and the slice in locals: the hot loop keeps them in registers.
    let mut local = rng.clone();
    let shuffled = &mut positions[..disputed];
    for i in 0..drawn {
        let j = i + below(&mut local, disputed - i);
        shuffled.swap(i, j);
    }
    *rng = local;
    deal(a, b, &positions[..drawn], drawn == only_a);
}

/// The end of a trade: the disputed positions `drawn` go to `a` when `a_receives`, else to
/// `b`, and the other disputed positions to the other row; the common ones stay.
fn deal<I: LineIndex>(a: &mut [u64], b: &mut [u64], drawn: &[I], a_receives: bool) {
    // The receiver of the drawn columns ends with the common ones C plus the drawn S, the
    // giver with C plus the other disputed D \ S. With a := D and b := C, setting the drawn
    // bits in b makes b = C | S, and then a ^ b = C | (D \ S).
    for (x, y) in a.iter_mut().zip(b.iter_mut()) {
        let common = *x & *y;
        *x ^= *y;
        *y = common;
    }
    if b.len() <= SHORT_WORDS {
        // A few words: collect the drawn bits in registers, not through a chain of
        // read-modify-writes of the same words in memory.
        let mut s = [0u64; SHORT_WORDS];
        for p in drawn {
            let p = p.get();
            let (word, bit) = (p / 64, 1u64 << (p % 64));
            for (k, s) in s.iter_mut().enumerate() {
                *s |= if k == word { bit } else { 0 };
            }
        }
        for (y, s) in b.iter_mut().zip(s) {
            *y |= s;
        }
    } else {
        for p in drawn {
            let p = p.get();
            b[p / 64] |= 1 << (p % 64);
        }
    }
    if a_receives {
        for (x, y) in a.iter_mut().zip(b.iter_mut()) {
            let giver = *x ^ *y;
            *x = *y;
            *y = giver;
        }
    } else {
        for (x, y) in a.iter_mut().zip(b.iter()) {
            *x ^= *y;
        }
    }
}

/// Lines of at most this many words collect a trade's drawn bits in registers.
const SHORT_WORDS: usize = 4;

/// Fill `positions` with the `disputed` columns where exactly one of `a`, `b` has a one, in
/// increasing order.
///
/// A byte at a time: a table gives the offsets of the byte's ones, all eight slots are
/// written (the unused ones are overwritten next), and the count advances. That is a few
/// instructions per byte instead of a dependent chain per one.
fn disputed_positions<I: LineIndex>(a: &[u64], b: &[u64], disputed: usize, positions: &mut Vec<I>) {
    positions.clear();
    // Exactly: the memory estimate counts one line's worth of positions per thread.
    positions.reserve_exact(disputed + 8);
    positions.resize(disputed + 8, I::new(0));
    let mut n = 0;
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let d = x ^ y;
        if d == 0 {
            continue;
        }
        for (byte, value) in d.to_le_bytes().into_iter().enumerate() {
            let base = k * 64 + byte * 8;
            let slots = &mut positions[n..n + 8];
            for (slot, &offset) in slots.iter_mut().zip(&ONES_OF_BYTE[value as usize]) {
                *slot = I::new(base + offset as usize);
            }
            n += value.count_ones() as usize;
        }
    }
    positions.truncate(disputed);
}

/// For every byte value, the positions of its ones, lowest first (the rest of the entry is
/// unused padding).
const ONES_OF_BYTE: [[u8; 8]; 256] = {
    let mut table = [[0u8; 8]; 256];
    let mut value = 0;
    while value < 256 {
        let (mut bit, mut n) = (0, 0);
        while bit < 8 {
            if value >> bit & 1 == 1 {
                table[value][n] = bit as u8;
                n += 1;
            }
            bit += 1;
        }
        value += 1;
    }
    table
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::mix64;

    #[test]
    fn trade_keeps_counts_and_common_ones() {
        let mut rng = stream(3, Purpose::Init, 0);
        let mut scratch: Vec<u32> = Vec::new();
        let (a0, b0) = ([0b1011_0110u64, 0xF0F0], [0b0110_1101u64, 0x0FF0]);
        let (mut a, mut b) = (a0, b0);
        let mut outcomes = std::collections::HashSet::new();
        for _ in 0..200 {
            trade(&mut a, &mut b, &mut scratch, &mut rng);
            for k in 0..2 {
                assert_eq!(a[k] & b[k], a0[k] & b0[k], "common ones stay");
                assert_eq!(a[k] | b[k], a0[k] | b0[k], "no column gains or loses");
            }
            let ones = |w: &[u64; 2]| w[0].count_ones() + w[1].count_ones();
            assert_eq!((ones(&a), ones(&b)), (ones(&a0), ones(&b0)));
            outcomes.insert(a);
        }
        assert!(outcomes.len() > 50, "trades explore the deals");
    }

    #[test]
    fn disputed_positions_decode_every_byte_pattern() {
        let a: Vec<u64> = (0..40u64).map(|k| mix64(k).wrapping_mul(k)).collect();
        let b: Vec<u64> = (0..40u64).map(|k| mix64(k + 99) & mix64(k + 7)).collect();
        let expected: Vec<u32> = (0..40 * 64)
            .filter(|&p| (a[p / 64] ^ b[p / 64]) >> (p % 64) & 1 == 1)
            .map(|p| p as u32)
            .collect();
        let mut got: Vec<u32> = Vec::new();
        disputed_positions(&a, &b, expected.len(), &mut got);
        assert_eq!(got, expected);
    }

    #[test]
    fn drawn_ranks_are_packed_and_read_back_bit_for_bit() {
        let flags: Vec<u8> = (0..64u64).map(|i| (mix64(i) & 1) as u8).collect();
        let expected = flags
            .iter()
            .enumerate()
            .fold(0u64, |w, (i, &f)| w | u64::from(f) << i);
        assert_eq!(pack_flags(&flags), expected);
        let words = [mix64(1), mix64(2), mix64(3)];
        for offset in [0, 1, 63, 64, 65, 100, 128, 150, 191] {
            let want = (0..64).fold(0u64, |w, k| {
                let p = offset + k;
                let bit = p < 192 && words[p / 64] >> (p % 64) & 1 == 1;
                w | u64::from(bit) << k
            });
            assert_eq!(bits_at(&words, offset), want, "offset {offset}");
        }
        for k in 0..1000u64 {
            let (value, mask) = (mix64(k), mix64(k + 5000) & mix64(k + 9000));
            // The t-th set bit of the mask (lowest first) takes bit t of the value.
            let reference = (0..64)
                .filter(|&p| mask >> p & 1 == 1)
                .enumerate()
                .fold(0u64, |w, (t, p)| w | (value >> t & 1) << p);
            assert_eq!(crate::simd::deposit_bits_portable(value, mask), reference);
            assert_eq!(deposit_bits(value, mask), reference);
        }
    }
}
