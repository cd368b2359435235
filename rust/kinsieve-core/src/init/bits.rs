//! The trades' bit counting compiled for the CPU's bit instructions (POPCNT, BMI2's `pdep`),
//! the one place besides [`crate::simd`] that switches CPU features on.
//!
//! A trade counts the ones of every word it touches several times; without POPCNT the
//! compiler's baseline x86-64 target counts them with a dozen shifts and masks each. The
//! work is ordinary safe Rust run through [`BitInstructions::run`], which compiles it again
//! with the features enabled; the results are the same bit for bit, only faster.
//!
//! Soundness rests on one invariant: a [`BitInstructions`] token can only be made by
//! [`BitInstructions::detect`], which checks that the running CPU has the features, so the
//! function compiled with them only ever runs on a CPU that has them.

#![allow(unsafe_code)]

use crate::kernel::Kernel;

/// Work to be compiled with the bit instructions: its `run` is `#[inline(always)]`, and so
/// are the hot functions it calls, so that all of it is compiled again with the features.
pub(super) trait BitJob {
    /// What the job returns.
    type Output;
    /// Do the work.
    fn run(self) -> Self::Output;
}

/// Proof that the CPU has POPCNT and BMI2: only [`BitInstructions::detect`] makes one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct BitInstructions(());

impl BitInstructions {
    /// The token, if this CPU has POPCNT and BMI2.
    pub(super) fn detect() -> Option<BitInstructions> {
        #[cfg(target_arch = "x86_64")]
        {
            let present = is_x86_feature_detected!("popcnt") && is_x86_feature_detected!("bmi2");
            present.then_some(BitInstructions(()))
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            None
        }
    }

    /// The token for trades on `kernel`: the vector kernels use the bit instructions when the
    /// CPU has them, the scalar kernel never does (it stays the portable reference).
    pub(super) fn for_kernel(kernel: Kernel) -> Option<BitInstructions> {
        match kernel {
            Kernel::Scalar => None,
            Kernel::Avx2(_) | Kernel::Avx512(_) => Self::detect(),
        }
    }

    /// Run `work` compiled with POPCNT and BMI2 enabled.
    #[cfg(target_arch = "x86_64")]
    pub(super) fn run<J: BitJob>(self, work: J) -> J::Output {
        // SAFETY: `self` exists, so `detect` saw POPCNT and BMI2 on this CPU, which is all
        // that calling a function compiled with those features requires.
        unsafe { run_with_bit_instructions(work) }
    }

    /// Run `work` (unreachable here: no token exists).
    #[cfg(not(target_arch = "x86_64"))]
    pub(super) fn run<J: BitJob>(self, work: J) -> J::Output {
        work.run()
    }
}

/// `work` compiled with POPCNT and BMI2 enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt,bmi1,bmi2")]
fn run_with_bit_instructions<J: BitJob>(work: J) -> J::Output {
    work.run()
}

/// `work`, with the bit instructions when `bits` holds a token.
#[inline(always)]
pub(super) fn with_bits<J: BitJob>(bits: Option<BitInstructions>, work: J) -> J::Output {
    match bits {
        Some(token) => token.run(work),
        None => work.run(),
    }
}

/// Ask the CPU to bring the cache line holding the start of `words` closer, ahead of its use:
/// the gathers of a round read lines scattered over a lattice many times the cache's size.
/// A hint only: it reads nothing and changes nothing.
#[inline(always)]
pub(super) fn prefetch(words: &[u64]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: a prefetch never faults and has no effect on the program's state, whatever
        // the address; this one is in bounds besides (the start of a live slice). SSE, which
        // the instruction needs, is part of every x86-64 CPU.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(words.as_ptr().cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = words;
}
