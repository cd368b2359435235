//! Which automaton kernel runs: the portable scalar one or a lockstep SIMD one.
//!
//! Every kernel gives bit-identical results (same lattice, records, gate fluxes and stream
//! states); they differ only in speed. The fastest one the CPU supports runs by default, and
//! the environment variable `KINSIEVE_KERNEL` (`scalar`, `avx2`, `avx512` or `auto`) forces one.

use crate::error::{Error, Result};
use crate::simd::{Avx2, Avx512};

/// The environment variable that forces a kernel.
pub const KERNEL_VARIABLE: &str = "KINSIEVE_KERNEL";

/// The names `KINSIEVE_KERNEL` accepts.
pub const KERNEL_NAMES: [&str; 4] = ["scalar", "avx2", "avx512", "auto"];

/// An automaton kernel this CPU can run (a SIMD variant carries the proof that it can).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// One column word at a time, portable.
    Scalar,
    /// Four column words in lockstep (AVX2).
    Avx2(Avx2),
    /// Eight column words in lockstep (AVX-512F).
    Avx512(Avx512),
}

impl Kernel {
    /// The fastest kernel this CPU supports.
    pub fn best() -> Kernel {
        Kernel::available()[0]
    }

    /// Every kernel this CPU supports, fastest first; the scalar kernel is always last.
    pub fn available() -> Vec<Kernel> {
        let avx512 = Avx512::detect().map(Kernel::Avx512);
        let avx2 = Avx2::detect().map(Kernel::Avx2);
        avx512
            .into_iter()
            .chain(avx2)
            .chain([Kernel::Scalar])
            .collect()
    }

    /// The kernel called `name` (one of [`KERNEL_NAMES`]; `auto` is [`Kernel::best`]).
    pub fn from_name(name: &str) -> Result<Kernel> {
        if name == "auto" {
            return Ok(Kernel::best());
        }
        if !KERNEL_NAMES.contains(&name) {
            return Err(Error::invalid(
                KERNEL_VARIABLE,
                format!(
                    "unknown kernel {name:?}; use one of {}",
                    KERNEL_NAMES.join(", ")
                ),
            ));
        }
        let available = Kernel::available();
        available
            .iter()
            .copied()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = available.iter().map(|k| k.name()).collect();
                Error::invalid(
                    KERNEL_VARIABLE,
                    format!(
                        "this CPU cannot run the {name} kernel; it supports {} (or auto)",
                        names.join(", ")
                    ),
                )
            })
    }

    /// The kernel `KINSIEVE_KERNEL` asks for, or the best one when it is unset or empty.
    pub fn from_env() -> Result<Kernel> {
        match std::env::var(KERNEL_VARIABLE) {
            Ok(name) if !name.is_empty() => Kernel::from_name(&name),
            Ok(_) | Err(std::env::VarError::NotPresent) => Ok(Kernel::best()),
            Err(std::env::VarError::NotUnicode(_)) => Err(Error::invalid(
                KERNEL_VARIABLE,
                format!("is not valid text; use one of {}", KERNEL_NAMES.join(", ")),
            )),
        }
    }

    /// The kernel's name, as `KINSIEVE_KERNEL` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx2(_) => "avx2",
            Kernel::Avx512(_) => "avx512",
        }
    }

    /// Column words advanced together.
    pub fn width(self) -> usize {
        match self {
            Kernel::Scalar => 1,
            Kernel::Avx2(_) => 4,
            Kernel::Avx512(_) => 8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_scalar_is_always_there() {
        for kernel in Kernel::available() {
            assert_eq!(Kernel::from_name(kernel.name()).unwrap(), kernel);
        }
        assert_eq!(Kernel::available().last(), Some(&Kernel::Scalar));
        assert_eq!(Kernel::from_name("auto").unwrap(), Kernel::best());
    }

    #[test]
    fn unknown_or_unsupported_names_are_errors() {
        let err = Kernel::from_name("neon").unwrap_err().to_string();
        assert!(
            err.contains("KINSIEVE_KERNEL") && err.contains("avx512"),
            "{err}"
        );
        for name in KERNEL_NAMES
            .into_iter()
            .filter(|&n| n != "scalar" && n != "auto")
        {
            let supported = Kernel::available().iter().any(|k| k.name() == name);
            assert_eq!(Kernel::from_name(name).is_ok(), supported, "{name}");
        }
    }
}
