//! Helpers shared by the automaton tests.

use kinsieve_core::{Automaton, RunSpec};

/// The automaton of `spec`, tallying the swaps across `watched`.
pub fn watching(
    spec: kinsieve_core::Result<RunSpec>,
    watched: &[usize],
) -> kinsieve_core::Result<Automaton> {
    let mut automaton = Automaton::from_spec(&spec?)?;
    automaton.watch(watched)?;
    Ok(automaton)
}
