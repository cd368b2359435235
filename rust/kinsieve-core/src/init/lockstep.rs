//! Lockstep draws: the partial Fisher–Yates draws of a group of trades made one trade per
//! vector lane, the same numbers as the scalar draws.

use rand::Rng;

use crate::rng::{LaneStreams, Purpose, StreamRng};
use crate::simd::{DrawLanes, DrawingJob, MAX_WIDTH};

/// The partial Fisher–Yates draws of up to one vector's width of trades, made in lockstep:
/// trade `k` (stream `streams[k]`, `disputed[k]` positions) gets its `counts[k]` draws
/// `below(stream, disputed - i)` for `i = 0, 1, …` in `out`, after the draws of trades
/// `0..k`. Every lane runs the scalar [`below`] step for step: the multiply on 32-bit halves
/// (the bounds are below `2^32`), and the rare low half below the bound, where [`below`] may
/// reject, is redone on the lane's stream by the scalar code.
///
/// [`below`]: super::random::below
pub(super) struct LockstepDraws<'a> {
    pub(super) source: LaneSource<'a>,
    pub(super) disputed: &'a [usize],
    pub(super) counts: &'a [usize],
    pub(super) out: &'a mut [u32],
}

/// Where the lanes of [`LockstepDraws`] take their streams from.
pub(super) enum LaneSource<'a> {
    /// These streams, one per trade (made only by the tests, which draw from crafted
    /// streams).
    #[cfg_attr(not(test), allow(dead_code))]
    Streams(&'a [StreamRng]),
    /// Streams `first, first + 1, …` of the init purpose under a round's key, one per trade,
    /// made in the lanes ([`LaneStreams::seeded`]).
    Round { key: u64, first: u64 },
}

/// Steps drawn into a tile before they are handed out to the trades.
const DRAW_TILE: usize = 16;

impl DrawingJob for LockstepDraws<'_> {
    /// Inlined into the entry point that switches the CPU features on, so the lane
    /// operations inline here.
    #[inline(always)]
    fn run<V: DrawLanes>(self) {
        let (width, group) = (V::WIDTH, self.counts.len());
        assert!(
            (1..=width).contains(&group),
            "a group fills at most one vector"
        );
        // Lanes past the group get streams too; their draws are never used.
        let mut lanes = match self.source {
            LaneSource::Streams(streams) => {
                assert_eq!(streams.len(), group, "one stream per trade");
                LaneStreams::<V>::load((0..width).map(|k| &streams[k.min(group - 1)]))
            }
            LaneSource::Round { key, first } => LaneStreams::seeded(key, Purpose::Init, first),
        };
        let mut bounds = [0u64; MAX_WIDTH];
        for (bound, &d) in bounds.iter_mut().zip(self.disputed) {
            *bound = d as u64;
        }
        let bound = V::load(&bounds);
        let low32 = V::splat(u64::from(u32::MAX));
        let mut starts = [0usize; MAX_WIDTH];
        let mut at = 0;
        for (start, &count) in starts.iter_mut().zip(self.counts) {
            *start = at;
            at += count;
        }
        let steps = self.counts.iter().copied().max().unwrap_or(0);
        let mut tile = [0u32; DRAW_TILE * MAX_WIDTH];
        let mut done = 0;
        while done < steps {
            let tile_steps = DRAW_TILE.min(steps - done);
            for t in 0..tile_steps {
                let i = done + t;
                let r = lanes.next();
                // Lane bound `disputed - i`; finished lanes wrap, kept below 2^32 so that they
                // only rarely look like a rejection (and are then skipped).
                let n = bound.add(V::splat((i as u64).wrapping_neg())).and(low32);
                let low_product = r.mul_low32(n);
                let high_product = r.shr(32).mul_low32(n);
                let low = high_product.shl(32).add(low_product);
                let high = high_product.add(low_product.shr(32)).shr(32);
                high.store_low32(&mut tile[t * width..]);
                let suspects = low.below_bits(n);
                if suspects != 0 {
                    // By value: the streams never leave registers in the common case.
                    lanes = redraw_rejected(lanes, suspects, low, i, &mut tile[t * width..], &self);
                }
            }
            for k in 0..group {
                let count = self.counts[k];
                if done < count {
                    let take = tile_steps.min(count - done);
                    let out = &mut self.out[starts[k] + done..starts[k] + done + take];
                    for (t, slot) in out.iter_mut().enumerate() {
                        *slot = tile[t * width + k];
                    }
                }
            }
            done += tile_steps;
        }
    }
}

/// The rare lanes of step `i` whose low half fell below the bound: where [`below`] would reject
/// (low half below `2^64 mod n`), redraw on that lane's stream as it does and put the result
/// in `row[lane]`.
///
/// [`below`]: super::random::below
#[cold]
#[inline(never)]
fn redraw_rejected<V: DrawLanes>(
    mut lanes: LaneStreams<V>,
    suspects: u32,
    low: V,
    i: usize,
    row: &mut [u32],
    job: &LockstepDraws<'_>,
) -> LaneStreams<V> {
    let lows = low.to_array();
    for lane in 0..job.counts.len() {
        if suspects >> lane & 1 == 0 || i >= job.counts[lane] {
            continue;
        }
        let n = (job.disputed[lane] - i) as u64;
        let threshold = n.wrapping_neg() % n;
        if lows[lane] >= threshold {
            continue;
        }
        let mut rng = lanes.lane(lane);
        let mut wide = u128::from(rng.next_u64()) * u128::from(n);
        while (wide as u64) < threshold {
            wide = u128::from(rng.next_u64()) * u128::from(n);
        }
        row[lane] = (wide >> 64) as u32;
        lanes.set_lane(lane, &rng);
    }
    lanes
}

#[cfg(test)]
mod tests {
    use super::super::random::below;
    use super::*;
    use crate::kernel::Kernel;
    use crate::rng::{from_state_words, stream};

    /// Each trade's draws as the scalar [`below`] makes them from its stream.
    fn scalar_draws(streams: &[StreamRng], disputed: &[usize], counts: &[usize]) -> Vec<u32> {
        let mut out = Vec::new();
        for ((rng, &d), &count) in streams.iter().zip(disputed).zip(counts) {
            let mut rng = rng.clone();
            out.extend((0..count).map(|i| below(&mut rng, d - i) as u32));
        }
        out
    }

    /// The lockstep draws of a group on `kernel`.
    fn lockstep_draws(
        kernel: Kernel,
        streams: &[StreamRng],
        disputed: &[usize],
        counts: &[usize],
    ) -> Vec<u32> {
        let mut out = vec![u32::MAX; counts.iter().sum()];
        let job = LockstepDraws {
            source: LaneSource::Streams(streams),
            disputed,
            counts,
            out: &mut out,
        };
        match kernel {
            Kernel::Scalar => job.run::<u64>(),
            Kernel::Avx2(avx2) => avx2.run_drawing(job),
            Kernel::Avx512(avx512) => avx512.run_drawing(job),
        }
        out
    }

    #[test]
    fn lockstep_draws_are_the_scalar_draws_on_every_kernel() {
        for kernel in Kernel::available() {
            let width = kernel.width();
            for group in 1..=width {
                let streams: Vec<StreamRng> = (0..group as u64)
                    .map(|k| stream(4, Purpose::Init, k))
                    .collect();
                // Bounds from 1 to near 2^32, and groups whose trades end at different steps
                // (some draw nothing, some run past the others' bounds).
                let disputed: Vec<usize> = (0..group)
                    .map(|k| [7, 1, 300, 5000, u32::MAX as usize, 64, 3, 1 << 31][k % 8])
                    .collect();
                let counts: Vec<usize> = disputed
                    .iter()
                    .enumerate()
                    .map(|(k, &d)| [d / 2, 0, d / 3, 40, 100, 32, 1, 17][k % 8].min(d))
                    .collect();
                assert_eq!(
                    lockstep_draws(kernel, &streams, &disputed, &counts),
                    scalar_draws(&streams, &disputed, &counts),
                    "{} kernel, {group} lanes",
                    kernel.name()
                );
            }
        }
    }

    #[test]
    fn streams_seeded_in_the_lanes_are_the_scalar_streams() {
        for kernel in Kernel::available() {
            let width = kernel.width();
            for (key, first) in [
                (0u64, 0u64),
                (17, 5),
                (u64::MAX, u64::MAX - 3),
                (1 << 40, 999),
            ] {
                let disputed = vec![5000; width];
                let counts = vec![64; width];
                let mut got = vec![0; width * 64];
                let job = LockstepDraws {
                    source: LaneSource::Round { key, first },
                    disputed: &disputed,
                    counts: &counts,
                    out: &mut got,
                };
                match kernel {
                    Kernel::Scalar => job.run::<u64>(),
                    Kernel::Avx2(avx2) => avx2.run_drawing(job),
                    Kernel::Avx512(avx512) => avx512.run_drawing(job),
                }
                let streams: Vec<StreamRng> = (0..width as u64)
                    .map(|k| stream(key, Purpose::Init, first.wrapping_add(k)))
                    .collect();
                assert_eq!(
                    got,
                    scalar_draws(&streams, &disputed, &counts),
                    "{}",
                    kernel.name()
                );
            }
        }
    }

    #[test]
    fn lockstep_draws_redraw_where_below_rejects() {
        // State words whose first output is 0: the low half 0 is below `2^64 mod n` for every
        // n that is not a power of two, so `below` rejects it and draws again.
        let zero_first = from_state_words([0, 1, 0, 0]);
        assert_eq!(zero_first.clone().next_u64(), 0);
        for kernel in Kernel::available() {
            let width = kernel.width();
            for lane in 0..width {
                let streams: Vec<StreamRng> = (0..width as u64)
                    .map(|k| {
                        if k as usize == lane {
                            zero_first.clone()
                        } else {
                            stream(6, Purpose::Init, k)
                        }
                    })
                    .collect();
                let disputed = vec![1000; width];
                let counts = vec![20; width];
                let got = lockstep_draws(kernel, &streams, &disputed, &counts);
                assert_eq!(got, scalar_draws(&streams, &disputed, &counts));
            }
        }
    }
}
