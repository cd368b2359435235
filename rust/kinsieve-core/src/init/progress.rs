//! Progress of the initialisers: the rounds of trades done, reported to the caller's callback,
//! which may stop the work.

use std::ops::ControlFlow;

use crate::error::{Error, Result};

/// Where the balanced initialiser is, handed to its progress callback between Curveball
/// rounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InitProgress {
    /// Rounds of trades done.
    pub rounds_done: u64,
    /// Rounds of trades in all (row rounds and column rounds).
    pub rounds: u64,
}

/// Counts rounds of trades and hands them to the progress callback (both initialisers).
pub(crate) struct Rounds<'a> {
    pub(crate) done: u64,
    total: u64,
    progress: &'a mut dyn FnMut(InitProgress) -> ControlFlow<()>,
}

impl<'a> Rounds<'a> {
    /// `total` rounds to come, none done.
    pub(crate) fn new(
        total: u64,
        progress: &'a mut dyn FnMut(InitProgress) -> ControlFlow<()>,
    ) -> Rounds<'a> {
        Rounds {
            done: 0,
            total,
            progress,
        }
    }

    /// Tell the callback where the trades are; its `Break` is [`Error::Interrupted`].
    pub(crate) fn report(&mut self) -> Result<()> {
        let at = InitProgress {
            rounds_done: self.done,
            rounds: self.total,
        };
        match (self.progress)(at) {
            ControlFlow::Continue(()) => Ok(()),
            ControlFlow::Break(()) => Err(Error::Interrupted),
        }
    }

    pub(super) fn finish_one(&mut self) -> Result<()> {
        self.done += 1;
        self.report()
    }
}
