//! A large mixture start asks its progress callback whether to stop while a stage runs, not
//! only between rounds. Alone in its own test binary: the stages run on the global pool,
//! which other tests would keep busy.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use kinsieve_core::init::{InitProgress, TRADES_PER_LINE};
use kinsieve_core::init_mixture::balanced_mixture_with_progress;
use kinsieve_core::Error;

#[test]
fn a_long_round_keeps_asking_whether_to_stop() {
    // Two trades of 2^24 sites a round: the band and each round run for longer than a stop
    // may wait, so the callback must be asked while they run (every 20 ms), and a stop must
    // end the start soon after; the bound leaves room for a busy machine.
    const GAP: Duration = Duration::from_millis(1000);
    let began = Instant::now();
    let mut calls = Vec::new();
    let result = balanced_mixture_with_progress(
        4,
        1 << 24,
        &[0.3, 0.3, 0.4],
        1,
        TRADES_PER_LINE,
        |p: InitProgress| {
            calls.push((Instant::now(), p.rounds_done));
            if began.elapsed() > Duration::from_millis(1500) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    );
    let ended = Instant::now();
    assert!(matches!(result, Err(Error::Interrupted)));
    let mut at = began;
    for &(call, _) in calls.iter().chain([(ended, 0)].iter()) {
        assert!(call - at < GAP, "{:?} without a report", call - at);
        at = call;
    }
    assert!(
        calls.windows(2).any(|w| w[0].1 == w[1].1),
        "reports while a stage runs: {:?}",
        calls.iter().map(|c| c.1).collect::<Vec<_>>()
    );
}
