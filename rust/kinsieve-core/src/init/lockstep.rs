//! Lockstep draws: the fair random words of a group of trades between short lines, made one
//! trade per vector lane, the same words as each trade's stream gives in scalar code.

use crate::rng::{LaneStreams, Purpose, StreamRng};
use crate::simd::{DrawLanes, DrawingJob, MAX_WIDTH};

/// The first deal's fair words of up to one vector's width of trades: trade `k` draws from
/// stream `first + k` of the init purpose under `key`, and when `fair[k]` its next `words`
/// outputs go to `out[w * MAX_WIDTH + k]` for `w = 0, 1, …`; a trade whose first deal is not
/// fair draws nothing (its lane's stream stays). Afterwards `streams[k]` is trade `k`'s stream
/// past its fair words, for the scalar draws of its correction.
pub(super) struct FairWords<'a> {
    pub(super) key: u64,
    pub(super) first: u64,
    pub(super) words: usize,
    pub(super) fair: &'a [bool],
    pub(super) out: &'a mut [u64],
    pub(super) streams: &'a mut [StreamRng],
}

impl DrawingJob for FairWords<'_> {
    /// Inlined into the entry point that switches the CPU features on, so the lane
    /// operations inline here.
    #[inline(always)]
    fn run<V: DrawLanes>(self) {
        let group = self.fair.len();
        assert!(
            (1..=V::WIDTH).contains(&group) && self.streams.len() == group,
            "a group fills at most one vector, with one stream per trade"
        );
        assert!(
            self.out.len() >= self.words * MAX_WIDTH,
            "room for the words"
        );
        // Lanes past the group get streams too; they never draw.
        let mut lanes = LaneStreams::<V>::seeded(self.key, Purpose::Init, self.first);
        let mut flags = [0u64; MAX_WIDTH];
        for (flag, &fair) in flags.iter_mut().zip(self.fair) {
            *flag = u64::from(fair);
        }
        if self.fair.len() == V::WIDTH && self.fair.iter().all(|&f| f) {
            // The common case (lines of a balanced start split their disputes evenly): every
            // lane draws, no selection.
            for w in 0..self.words {
                lanes.next().store(&mut self.out[w * MAX_WIDTH..]);
            }
        } else if self.fair.iter().any(|&f| f) {
            let drawing = V::load(&flags).nonzero();
            for w in 0..self.words {
                lanes
                    .next_where(drawing)
                    .store(&mut self.out[w * MAX_WIDTH..]);
            }
        }
        lanes.store(self.streams.iter_mut());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::rng::stream;
    use rand::Rng;

    #[test]
    fn lockstep_fair_words_are_the_scalar_streams_on_every_kernel() {
        for kernel in Kernel::available() {
            let width = kernel.width();
            for group in 1..=width {
                for (key, first) in [(0u64, 0u64), (17, 5), (u64::MAX, u64::MAX - 3)] {
                    let fair: Vec<bool> = (0..group).map(|k| k % 3 != 1).collect();
                    let words = 5;
                    let mut out = vec![0u64; words * MAX_WIDTH];
                    let mut streams = vec![stream(0, Purpose::Init, 0); group];
                    let job = FairWords {
                        key,
                        first,
                        words,
                        fair: &fair,
                        out: &mut out,
                        streams: &mut streams,
                    };
                    match kernel {
                        Kernel::Scalar => job.run::<u64>(),
                        Kernel::Avx2(avx2) => avx2.run_drawing(job),
                        Kernel::Avx512(avx512) => avx512.run_drawing(job),
                    }
                    for k in 0..group {
                        let mut rng = stream(key, Purpose::Init, first.wrapping_add(k as u64));
                        if fair[k] {
                            for w in 0..words {
                                assert_eq!(out[w * MAX_WIDTH + k], rng.next_u64(), "word {w}");
                            }
                        }
                        assert_eq!(
                            streams[k].next_u64(),
                            rng.next_u64(),
                            "{} kernel, lane {k} of {group}: the stream continues",
                            kernel.name()
                        );
                    }
                }
            }
        }
    }
}
