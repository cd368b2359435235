//! kinsieve-core: the kinetic-sieving segregation automaton of the thesis, bit-packed and
//! parallel, with an exact balanced initialiser, and continuum solvers that survive shocks.
//!
//! Data flow: a [`profile`] gives every bond its swap probability, a [`spec`] checks a run's
//! inputs against each other once, an [`init`] routine builds the starting [`lattice`],
//! [`automaton`] advances it in half-steps while [`observe`] records only what was asked for.

pub mod automaton;
pub mod bernoulli;
pub mod bitmatrix;
pub mod budget;
pub mod checkpoint;
pub mod continuum;
pub mod draw_count;
pub mod error;
pub mod init;
// The mixture starts live with the other starts; their 1.0 path stays.
pub use init::mixture as init_mixture;
pub mod kernel;
pub mod lattice;
pub mod memory;
pub mod observe;
pub mod pool;
pub mod profile;
pub mod resume;
pub mod ring;
pub mod rng;
// The swap rules live with the automaton; their crate-level path stays.
pub use automaton::rule;
pub mod run;
pub mod sieve;
pub mod simd;
pub mod simulate;
pub mod spec;

pub use automaton::Automaton;
pub use error::{Error, Result};
pub use kernel::Kernel;
pub use lattice::Lattice;
pub use observe::{Gates, Species};
pub use profile::{BondRule, Shape};
pub use run::{simulate, Progress, RunPlan, RunRecord, Simulation, Stop};
pub use sieve::Sieve;
pub use simulate::{initial_lattice, initial_lattice_with_progress, Start};
pub use spec::{RuleSpec, RunSpec};
