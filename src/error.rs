//! Why a call of the library's flows (check, run, trace, shards, fits) stopped, told as the
//! command line tells it: what was wrong and what to change.

/// A flow's failure; the message names the file, key or setting and what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: the scene, a file it names, a setting, or an output path that must not be
    /// replaced. Change what the message names; nothing was written.
    #[error("{0}")]
    Input(String),
    /// The outputs could not be written: check that the output's parent is writable and the
    /// disk not full. A previous output at the path is kept.
    #[error("{0}")]
    Output(String),
    /// The caller's watch stopped the flow (a notebook's Ctrl-C): nothing was reported or
    /// written. Run it again to finish it.
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

/// A flow its watch stopped before every droplet had flown (`spray::Watch`): it has no
/// report, and its partial books are dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("stopped before every droplet had flown; nothing was reported or written")]
pub struct Stopped;
