//! Progress reporting for long stages: an `indicatif` bar on a terminal, nothing otherwise.
//!
//! Stages take a `&Progress` and call [`Progress::stage`] to get a [`Bar`]; the CLI decides
//! whether bars are drawn (`--quiet`, or standard error not a terminal, silences them).
//! Cost: a bar update is an atomic increment; drawing is rate-limited by indicatif.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Whether and how to show progress.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    enabled: bool,
}

impl Progress {
    /// Never draw anything (library default, tests).
    pub fn hidden() -> Progress {
        Progress { enabled: false }
    }

    /// Draw bars on standard error when it is a terminal and `quiet` is false.
    pub fn for_terminal(quiet: bool) -> Progress {
        Progress {
            enabled: !quiet && std::io::stderr().is_terminal(),
        }
    }

    /// Whether bars are drawn.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// A bar for a stage with `len` steps.
    pub fn stage(&self, name: &str, len: u64) -> Bar {
        if !self.enabled {
            return Bar(ProgressBar::hidden());
        }
        let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{prefix:>14.bold} [{bar:40.cyan/blue}] {pos}/{len} {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        pb.set_style(style);
        pb.set_prefix(name.to_string());
        Bar(pb)
    }

    /// Run `f`, a stage done in one call whose progress cannot be observed (TetGen,
    /// validation), under a spinner showing the stage's name and elapsed time (ticking on its
    /// own thread); the spinner is cleared when `f` returns.
    pub fn spin<T>(&self, name: &str, f: impl FnOnce() -> T) -> T {
        if !self.enabled {
            return f();
        }
        let pb = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template("{prefix:>14.bold} {spinner} {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner());
        pb.set_style(style);
        pb.set_prefix(name.to_string());
        pb.enable_steady_tick(std::time::Duration::from_millis(120));
        let out = f();
        pb.finish_and_clear();
        out
    }
}

/// A progress bar (possibly hidden). Cheap to clone and to share between threads.
#[derive(Clone, Debug)]
pub struct Bar(ProgressBar);

impl Bar {
    /// Advance by `n` steps.
    #[inline]
    pub fn inc(&self, n: u64) {
        self.0.inc(n);
    }
    /// Set the position.
    pub fn set(&self, pos: u64) {
        self.0.set_position(pos);
    }
    /// Change the total.
    pub fn set_len(&self, len: u64) {
        self.0.set_length(len);
    }
    /// Finish and clear the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}
