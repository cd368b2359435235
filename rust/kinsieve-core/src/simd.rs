//! Vector lanes for the lockstep kernels: with [`crate::init`]'s bit-instruction entry point
//! (`init/bits.rs`), the only code of the crate that may use `unsafe`.
//!
//! A [`Lanes`] value holds one `u64` per lane, and each lane belongs to a different column word:
//! the lockstep kernel runs [`Lanes::WIDTH`] column words through the same bonds at once, every
//! word keeping its own random stream. The kernel itself ([`crate::automaton`]) is safe generic
//! code; this module supplies the vector types and the entry points that switch the CPU
//! features on.
//!
//! A plain `u64` is the one-lane [`Lanes`] (no intrinsics, nothing unsafe), so the scalar kernel
//! shares the lockstep kernels' half-step.
//!
//! Soundness rests on one invariant: the vector types (`V512`, `V256`) are private to this
//! module, so generic code can only ever be instantiated with them through [`Avx512::run`] and
//! [`Avx2::run`], and the tokens [`Avx512`] and [`Avx2`] can only be made by `detect`, which
//! checks that the running CPU has the features. Every intrinsic below is therefore executed on
//! a CPU that supports it.

#![allow(unsafe_code)]

/// Widest vector, in `u64` lanes.
pub const MAX_WIDTH: usize = 8;

/// One `u64` per lane, with the handful of operations the kernel and the generator need.
pub trait Lanes: Copy {
    /// Lanes per vector.
    const WIDTH: usize;
    /// One flag per lane.
    type Mask: Copy;
    /// All lanes 0.
    fn zero() -> Self;
    /// Every lane `x`.
    fn splat(x: u64) -> Self;
    /// Lanes from the first `WIDTH` words of `words` (panics if there are fewer).
    fn load(words: &[u64]) -> Self;
    /// Write the lanes to the first `WIDTH` words of `words` (panics if there are fewer).
    fn store(self, words: &mut [u64]);
    /// The lanes, then zeros up to [`MAX_WIDTH`].
    fn to_array(self) -> [u64; MAX_WIDTH];
    /// `self & other`.
    fn and(self, other: Self) -> Self;
    /// `self | other`.
    fn or(self, other: Self) -> Self;
    /// `self ^ other`.
    fn xor(self, other: Self) -> Self;
    /// `self & !other`.
    fn and_not(self, other: Self) -> Self;
    /// Lane-wise wrapping addition.
    fn add(self, other: Self) -> Self;
    /// Lane-wise shift left by `n` (< 64).
    fn shl(self, n: u32) -> Self;
    /// Lane-wise rotation left by `n` (0 < n < 64).
    fn rotl(self, n: u32) -> Self;
    /// The lanes that are not 0.
    fn nonzero(self) -> Self::Mask;
    /// Whether any lane of the mask is set.
    fn any(mask: Self::Mask) -> bool;
    /// Lane-wise `if mask { if_set } else { otherwise }`.
    fn select(mask: Self::Mask, if_set: Self, otherwise: Self) -> Self;
    /// Whether every lane is 0.
    fn is_zero(self) -> bool;
    /// The ones in all lanes (POPCNT in the lockstep kernels, which are compiled with it).
    #[inline(always)]
    fn count_ones(self) -> u64 {
        self.to_array()
            .iter()
            .map(|w| u64::from(w.count_ones()))
            .sum()
    }
}

/// Work that runs generically over the lanes of whichever vector the CPU has.
pub trait LockstepJob {
    /// Do the work with vector type `V`.
    fn run<V: Lanes>(self);
}

/// A single word is the one-lane vector: the scalar kernel runs the same generic half-step as
/// the lockstep kernels with it. Plain integer operations, so no CPU feature is involved.
impl Lanes for u64 {
    const WIDTH: usize = 1;
    type Mask = bool;

    #[inline(always)]
    fn zero() -> Self {
        0
    }
    #[inline(always)]
    fn splat(x: u64) -> Self {
        x
    }
    #[inline(always)]
    fn load(words: &[u64]) -> Self {
        words[0]
    }
    #[inline(always)]
    fn store(self, words: &mut [u64]) {
        words[0] = self;
    }
    #[inline(always)]
    fn to_array(self) -> [u64; MAX_WIDTH] {
        let mut out = [0u64; MAX_WIDTH];
        out[0] = self;
        out
    }
    #[inline(always)]
    fn and(self, other: Self) -> Self {
        self & other
    }
    #[inline(always)]
    fn or(self, other: Self) -> Self {
        self | other
    }
    #[inline(always)]
    fn xor(self, other: Self) -> Self {
        self ^ other
    }
    #[inline(always)]
    fn and_not(self, other: Self) -> Self {
        self & !other
    }
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        self.wrapping_add(other)
    }
    #[inline(always)]
    fn shl(self, n: u32) -> Self {
        self << n
    }
    #[inline(always)]
    fn rotl(self, n: u32) -> Self {
        self.rotate_left(n)
    }
    #[inline(always)]
    fn nonzero(self) -> Self::Mask {
        self != 0
    }
    #[inline(always)]
    fn any(mask: Self::Mask) -> bool {
        mask
    }
    #[inline(always)]
    fn select(mask: Self::Mask, if_set: Self, otherwise: Self) -> Self {
        if mask {
            if_set
        } else {
            otherwise
        }
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{DrawLanes, DrawingJob, Lanes, LockstepJob, MAX_WIDTH};

    /// Proof that the CPU has AVX-512F and POPCNT: only [`Avx512::detect`] makes one.
    ///
    /// POPCNT counts the particles each swap moves between rows, which keeps the profiles a
    /// run records (at every step by default) up to date; the baseline x86-64 target counts
    /// with a dozen shifts and masks per word. Every CPU with AVX-512F or AVX2 has it, and a
    /// CPU without it would run the scalar kernel.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct Avx512(());

    /// Proof that the CPU has AVX2 and POPCNT (see [`Avx512`]): only [`Avx2::detect`] makes
    /// one.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct Avx2(());

    impl Avx512 {
        /// The token, if this CPU has AVX-512F and POPCNT.
        pub fn detect() -> Option<Avx512> {
            let present = is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("popcnt");
            present.then_some(Avx512(()))
        }

        /// Run `job` with 8-lane AVX-512 vectors.
        pub fn run<J: LockstepJob>(self, job: J) {
            // SAFETY: `self` exists, so `detect` saw AVX-512F and POPCNT on this CPU.
            unsafe { run_avx512(job) }
        }
    }

    impl Avx2 {
        /// The token, if this CPU has AVX2 and POPCNT.
        pub fn detect() -> Option<Avx2> {
            let present = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("popcnt");
            present.then_some(Avx2(()))
        }

        /// Run `job` with 4-lane AVX2 vectors.
        pub fn run<J: LockstepJob>(self, job: J) {
            // SAFETY: `self` exists, so `detect` saw AVX2 and POPCNT on this CPU.
            unsafe { run_avx2(job) }
        }
    }

    /// Compiles the job with AVX-512F and POPCNT enabled, so the lane operations inline into
    /// it and the particles that swaps move are counted with POPCNT.
    #[target_feature(enable = "avx512f,popcnt")]
    fn run_avx512<J: LockstepJob>(job: J) {
        job.run::<V512>();
    }

    /// Compiles the job with AVX2 and POPCNT enabled (see [`run_avx512`]).
    #[target_feature(enable = "avx2,popcnt")]
    fn run_avx2<J: LockstepJob>(job: J) {
        job.run::<V256>();
    }

    /// Eight `u64` lanes in one AVX-512 register.
    #[derive(Clone, Copy)]
    struct V512(__m512i);

    // SAFETY (every `unsafe` block in this impl): the intrinsics need only that the CPU has
    // AVX-512F. `V512` is private, so its methods run only in code instantiated by
    // `run_avx512`, which only an `Avx512` token reaches, and the token exists only if
    // `detect` saw the feature. (Generic helpers outside `run_avx512`'s features, such as the
    // cold paths of the mask, still run on that CPU; they are merely not inlined.) Loads and
    // stores go through a slice of exactly 8 words (taken with a bounds-checked index first),
    // and `loadu`/`storeu` need no alignment.
    impl Lanes for V512 {
        const WIDTH: usize = 8;
        type Mask = __mmask8;

        #[inline(always)]
        fn zero() -> Self {
            V512(unsafe { _mm512_setzero_si512() })
        }
        #[inline(always)]
        fn splat(x: u64) -> Self {
            V512(unsafe { _mm512_set1_epi64(x as i64) })
        }
        #[inline(always)]
        fn load(words: &[u64]) -> Self {
            let words = &words[..8];
            V512(unsafe { _mm512_loadu_si512(words.as_ptr().cast()) })
        }
        #[inline(always)]
        fn store(self, words: &mut [u64]) {
            let words = &mut words[..8];
            unsafe { _mm512_storeu_si512(words.as_mut_ptr().cast(), self.0) }
        }
        #[inline(always)]
        fn to_array(self) -> [u64; MAX_WIDTH] {
            let mut out = [0u64; MAX_WIDTH];
            self.store(&mut out);
            out
        }
        #[inline(always)]
        fn and(self, other: Self) -> Self {
            V512(unsafe { _mm512_and_si512(self.0, other.0) })
        }
        #[inline(always)]
        fn or(self, other: Self) -> Self {
            V512(unsafe { _mm512_or_si512(self.0, other.0) })
        }
        #[inline(always)]
        fn xor(self, other: Self) -> Self {
            V512(unsafe { _mm512_xor_si512(self.0, other.0) })
        }
        #[inline(always)]
        fn and_not(self, other: Self) -> Self {
            // andnot(a, b) computes !a & b
            V512(unsafe { _mm512_andnot_si512(other.0, self.0) })
        }
        #[inline(always)]
        fn add(self, other: Self) -> Self {
            V512(unsafe { _mm512_add_epi64(self.0, other.0) })
        }
        #[inline(always)]
        fn shl(self, n: u32) -> Self {
            V512(unsafe { _mm512_sllv_epi64(self.0, _mm512_set1_epi64(i64::from(n))) })
        }
        #[inline(always)]
        fn rotl(self, n: u32) -> Self {
            V512(unsafe { _mm512_rolv_epi64(self.0, _mm512_set1_epi64(i64::from(n))) })
        }
        #[inline(always)]
        fn nonzero(self) -> Self::Mask {
            unsafe { _mm512_test_epi64_mask(self.0, self.0) }
        }
        #[inline(always)]
        fn any(mask: Self::Mask) -> bool {
            mask != 0
        }
        #[inline(always)]
        fn select(mask: Self::Mask, if_set: Self, otherwise: Self) -> Self {
            V512(unsafe { _mm512_mask_blend_epi64(mask, otherwise.0, if_set.0) })
        }
        #[inline(always)]
        fn is_zero(self) -> bool {
            self.nonzero() == 0
        }
    }

    /// Four `u64` lanes in one AVX2 register.
    #[derive(Clone, Copy)]
    struct V256(__m256i);

    // SAFETY (every `unsafe` block in this impl): the intrinsics need only that the CPU has
    // AVX2 (and the AVX it implies). `V256` is private, so its methods run only in code
    // instantiated by `run_avx2`, which only an `Avx2` token reaches, and the token exists
    // only if `detect` saw the feature.
    // Loads and stores go through a slice of exactly 4 words (taken with a bounds-checked
    // index first), and `loadu`/`storeu` need no alignment.
    impl Lanes for V256 {
        const WIDTH: usize = 4;
        /// All ones in the lanes that are set.
        type Mask = __m256i;

        #[inline(always)]
        fn zero() -> Self {
            V256(unsafe { _mm256_setzero_si256() })
        }
        #[inline(always)]
        fn splat(x: u64) -> Self {
            V256(unsafe { _mm256_set1_epi64x(x as i64) })
        }
        #[inline(always)]
        fn load(words: &[u64]) -> Self {
            let words = &words[..4];
            V256(unsafe { _mm256_loadu_si256(words.as_ptr().cast()) })
        }
        #[inline(always)]
        fn store(self, words: &mut [u64]) {
            let words = &mut words[..4];
            unsafe { _mm256_storeu_si256(words.as_mut_ptr().cast(), self.0) }
        }
        #[inline(always)]
        fn to_array(self) -> [u64; MAX_WIDTH] {
            let mut out = [0u64; MAX_WIDTH];
            self.store(&mut out);
            out
        }
        #[inline(always)]
        fn and(self, other: Self) -> Self {
            V256(unsafe { _mm256_and_si256(self.0, other.0) })
        }
        #[inline(always)]
        fn or(self, other: Self) -> Self {
            V256(unsafe { _mm256_or_si256(self.0, other.0) })
        }
        #[inline(always)]
        fn xor(self, other: Self) -> Self {
            V256(unsafe { _mm256_xor_si256(self.0, other.0) })
        }
        #[inline(always)]
        fn and_not(self, other: Self) -> Self {
            // andnot(a, b) computes !a & b
            V256(unsafe { _mm256_andnot_si256(other.0, self.0) })
        }
        #[inline(always)]
        fn add(self, other: Self) -> Self {
            V256(unsafe { _mm256_add_epi64(self.0, other.0) })
        }
        #[inline(always)]
        fn shl(self, n: u32) -> Self {
            V256(unsafe { _mm256_sllv_epi64(self.0, _mm256_set1_epi64x(i64::from(n))) })
        }
        #[inline(always)]
        fn rotl(self, n: u32) -> Self {
            let right = self.0;
            V256(unsafe {
                let count = _mm256_set1_epi64x(i64::from(64 - n));
                _mm256_or_si256(self.shl(n).0, _mm256_srlv_epi64(right, count))
            })
        }
        #[inline(always)]
        fn nonzero(self) -> Self::Mask {
            unsafe {
                let zero = _mm256_cmpeq_epi64(self.0, _mm256_setzero_si256());
                _mm256_xor_si256(zero, _mm256_set1_epi64x(-1))
            }
        }
        #[inline(always)]
        fn any(mask: Self::Mask) -> bool {
            unsafe { _mm256_testz_si256(mask, mask) == 0 }
        }
        #[inline(always)]
        fn select(mask: Self::Mask, if_set: Self, otherwise: Self) -> Self {
            V256(unsafe { _mm256_blendv_epi8(otherwise.0, if_set.0, mask) })
        }
        #[inline(always)]
        fn is_zero(self) -> bool {
            unsafe { _mm256_testz_si256(self.0, self.0) == 1 }
        }
    }

    impl Avx512 {
        /// Run `job` with 8-lane AVX-512 vectors and their drawing operations.
        pub fn run_drawing<J: DrawingJob>(self, job: J) {
            // SAFETY: `self` exists, so `detect` saw AVX-512F on this CPU.
            unsafe { run_drawing_avx512(job) }
        }
    }

    impl Avx2 {
        /// Run `job` with 4-lane AVX2 vectors and their drawing operations.
        pub fn run_drawing<J: DrawingJob>(self, job: J) {
            // SAFETY: `self` exists, so `detect` saw AVX2 on this CPU.
            unsafe { run_drawing_avx2(job) }
        }
    }

    /// Compiles the drawing job with AVX-512F enabled, so the lane operations inline into it.
    #[target_feature(enable = "avx512f")]
    fn run_drawing_avx512<J: DrawingJob>(job: J) {
        job.run::<V512>();
    }

    /// Compiles the drawing job with AVX2 enabled, so the lane operations inline into it.
    #[target_feature(enable = "avx2")]
    fn run_drawing_avx2<J: DrawingJob>(job: J) {
        job.run::<V256>();
    }

    // SAFETY (every `unsafe` block in this impl): as for `impl Lanes for V512`: AVX-512F
    // intrinsics (AVX-512F implies the AVX of the 256-bit store), reached only through
    // `run_drawing_avx512`, i.e. with an `Avx512` token. The store goes through a slice of
    // exactly 8 `u32` (a bounds-checked index first) and `storeu` needs no alignment.
    impl DrawLanes for V512 {
        #[inline(always)]
        fn mul_low32(self, other: Self) -> Self {
            V512(unsafe { _mm512_mul_epu32(self.0, other.0) })
        }
        #[inline(always)]
        fn shr(self, n: u32) -> Self {
            V512(unsafe { _mm512_srlv_epi64(self.0, _mm512_set1_epi64(i64::from(n))) })
        }
        #[inline(always)]
        fn below_bits(self, other: Self) -> u32 {
            u32::from(unsafe { _mm512_cmplt_epu64_mask(self.0, other.0) })
        }
        #[inline(always)]
        fn store_low32(self, out: &mut [u32]) {
            let out = &mut out[..8];
            unsafe {
                let narrow = _mm512_cvtepi64_epi32(self.0);
                _mm256_storeu_si256(out.as_mut_ptr().cast(), narrow);
            }
        }
    }

    // SAFETY (every `unsafe` block in this impl): as for `impl Lanes for V256`: AVX2
    // intrinsics reached only through `run_drawing_avx2`, i.e. with an `Avx2` token. The store
    // goes through a slice of exactly 4 `u32` (a bounds-checked index first) and `storeu`
    // needs no alignment.
    impl DrawLanes for V256 {
        #[inline(always)]
        fn mul_low32(self, other: Self) -> Self {
            V256(unsafe { _mm256_mul_epu32(self.0, other.0) })
        }
        #[inline(always)]
        fn shr(self, n: u32) -> Self {
            V256(unsafe { _mm256_srlv_epi64(self.0, _mm256_set1_epi64x(i64::from(n))) })
        }
        #[inline(always)]
        fn below_bits(self, other: Self) -> u32 {
            unsafe {
                // Unsigned order is signed order after flipping the sign bits.
                let flip = _mm256_set1_epi64x(i64::MIN);
                let less = _mm256_cmpgt_epi64(
                    _mm256_xor_si256(other.0, flip),
                    _mm256_xor_si256(self.0, flip),
                );
                _mm256_movemask_pd(_mm256_castsi256_pd(less)) as u32
            }
        }
        #[inline(always)]
        fn store_low32(self, out: &mut [u32]) {
            let out = &mut out[..4];
            unsafe {
                // The low halves are the even 32-bit elements: gather them into the low 128 bits.
                let even =
                    _mm256_permutevar8x32_epi32(self.0, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6));
                _mm_storeu_si128(out.as_mut_ptr().cast(), _mm256_castsi256_si128(even));
            }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod x86 {
    //! Elsewhere the tokens cannot be made: their payload has no values.

    use super::{DrawingJob, LockstepJob};

    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Absent {}

    /// AVX-512 does not exist on this architecture.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct Avx512(Absent);

    /// AVX2 does not exist on this architecture.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct Avx2(Absent);

    impl Avx512 {
        /// Never available here.
        pub fn detect() -> Option<Avx512> {
            None
        }
        /// Unreachable: no token exists.
        pub fn run<J: LockstepJob>(self, _job: J) {
            match self.0 {}
        }
    }

    impl Avx2 {
        /// Never available here.
        pub fn detect() -> Option<Avx2> {
            None
        }
        /// Unreachable: no token exists.
        pub fn run<J: LockstepJob>(self, _job: J) {
            match self.0 {}
        }
    }
    impl Avx512 {
        /// Unreachable: no token exists.
        pub fn run_drawing<J: DrawingJob>(self, _job: J) {
            match self.0 {}
        }
    }

    impl Avx2 {
        /// Unreachable: no token exists.
        pub fn run_drawing<J: DrawingJob>(self, _job: J) {
            match self.0 {}
        }
    }
}

pub use x86::{Avx2, Avx512};

/// Safe code to be compiled with the CPU's vector extensions switched on, so that the compiler
/// vectorises its loops at the wider width (the continuum solvers' floating-point loops): no
/// intrinsics, only ordinary Rust inlined into a function with the features enabled.
///
/// Only `avx2` or `avx512f` is named, never `fma`: Rust does not contract a multiply and an add
/// into one fused operation on its own, and every vector instruction the compiler picks for
/// `+ - * / sqrt min max` rounds exactly as the scalar one does, so the results are the same bit
/// for bit at every width. What the features reach is what is inlined into
/// [`Avx512::widen`]'s and [`Avx2::widen`]'s bodies: the hot functions of the job are
/// `#[inline(always)]`; anything that is not inlined simply runs at the baseline width.
pub trait WidenedJob {
    /// What the job returns.
    type Output;
    /// Do the work (compiled once per width).
    fn run(self) -> Self::Output;
}

#[cfg(target_arch = "x86_64")]
mod widen {
    use super::{Avx2, Avx512, WidenedJob};

    impl Avx512 {
        /// Run `job` compiled with AVX-512F enabled.
        pub fn widen<J: WidenedJob>(self, job: J) -> J::Output {
            // SAFETY: `self` exists, so `Avx512::detect` saw AVX-512F on this CPU, which is
            // all that calling a function compiled with that feature requires.
            unsafe { widen_avx512(job) }
        }
    }

    impl Avx2 {
        /// Run `job` compiled with AVX2 enabled.
        pub fn widen<J: WidenedJob>(self, job: J) -> J::Output {
            // SAFETY: `self` exists, so `Avx2::detect` saw AVX2 on this CPU, which is all that
            // calling a function compiled with that feature requires.
            unsafe { widen_avx2(job) }
        }
    }

    /// The job compiled with AVX-512F enabled (the safe code inlined into it vectorises at
    /// eight `f64` lanes).
    #[target_feature(enable = "avx512f")]
    fn widen_avx512<J: WidenedJob>(job: J) -> J::Output {
        job.run()
    }

    /// The job compiled with AVX2 enabled (four `f64` lanes).
    #[target_feature(enable = "avx2")]
    fn widen_avx2<J: WidenedJob>(job: J) -> J::Output {
        job.run()
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod widen {
    //! No token exists here, so these are never called; they run the job as it is.

    use super::{Avx2, Avx512, WidenedJob};

    impl Avx512 {
        /// Run `job` (unreachable here: no token exists).
        pub fn widen<J: WidenedJob>(self, job: J) -> J::Output {
            job.run()
        }
    }

    impl Avx2 {
        /// Run `job` (unreachable here: no token exists).
        pub fn widen<J: WidenedJob>(self, job: J) -> J::Output {
            job.run()
        }
    }
}

/// The extra lane operations of the lockstep random draws (the balanced initialiser's trades):
/// Lemire's multiply for bounds below `2^32` and narrowing the results.
pub trait DrawLanes: Lanes {
    /// Lane-wise product of the low 32 bits of `self` and of `other`, as a full `u64`.
    fn mul_low32(self, other: Self) -> Self;
    /// Lane-wise logical shift right by `n` (< 64).
    fn shr(self, n: u32) -> Self;
    /// Bit `k` set when lane `k` of `self` is below lane `k` of `other` (unsigned).
    fn below_bits(self, other: Self) -> u32;
    /// Write the low 32 bits of each lane to the first `WIDTH` entries of `out` (panics if
    /// there are fewer).
    fn store_low32(self, out: &mut [u32]);
}

/// Work that runs generically over the lanes, with the drawing operations, of whichever
/// vector the CPU has.
pub trait DrawingJob {
    /// Do the work with vector type `V`.
    fn run<V: DrawLanes>(self);
}

/// The one-lane drawing operations: plain integer arithmetic.
impl DrawLanes for u64 {
    #[inline(always)]
    fn mul_low32(self, other: Self) -> Self {
        (self & 0xffff_ffff) * (other & 0xffff_ffff)
    }
    #[inline(always)]
    fn shr(self, n: u32) -> Self {
        self >> n
    }
    #[inline(always)]
    fn below_bits(self, other: Self) -> u32 {
        u32::from(self < other)
    }
    #[inline(always)]
    fn store_low32(self, out: &mut [u32]) {
        out[0] = self as u32;
    }
}

/// `value`'s low bits deposited, lowest first, at the set bits of `mask` (what BMI2's `pdep`
/// computes): the instruction where the CPU has it, else [`deposit_bits_portable`]; the same
/// result either way.
#[inline]
pub fn deposit_bits(value: u64, mask: u64) -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("bmi2") {
            // SAFETY: `deposit_bmi2` needs only BMI2, and the CPU was just seen to have it.
            return unsafe { deposit_bmi2(value, mask) };
        }
    }
    deposit_bits_portable(value, mask)
}

/// [`deposit_bits`] by one instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "bmi2")]
fn deposit_bmi2(value: u64, mask: u64) -> u64 {
    std::arch::x86_64::_pdep_u64(value, mask)
}

/// [`deposit_bits`] in portable code: one step per set bit of `mask`.
#[inline]
pub fn deposit_bits_portable(mut value: u64, mut mask: u64) -> u64 {
    let mut out = 0;
    while mask != 0 {
        let lowest = mask & mask.wrapping_neg();
        if value & 1 == 1 {
            out |= lowest;
        }
        value >>= 1;
        mask ^= lowest;
    }
    out
}
