//! Progress reporting for long stages: an `indicatif` bar on a terminal, nothing otherwise.
//!
//! Stages take a `&Progress` and call [`Progress::stage`] to get a [`Bar`]; the CLI decides
//! whether bars are drawn (`--quiet`, or standard error not a terminal, silences them).
//! Cost: a bar update is an atomic increment; drawing is rate-limited by indicatif.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// A progress callback: `(stage, done, total)` (see [`Progress::with_callback`]).
pub type Callback = Arc<dyn Fn(&str, u64, u64) + Send + Sync>;

/// Whether and how to show progress.
#[derive(Clone, Default)]
pub struct Progress {
    enabled: bool,
    callback: Option<Callback>,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress")
            .field("enabled", &self.enabled)
            .field("callback", &self.callback.is_some())
            .finish()
    }
}

impl Progress {
    /// Never draw anything (library default, tests).
    pub fn hidden() -> Progress {
        Progress {
            enabled: false,
            callback: None,
        }
    }

    /// Draw nothing, but call `f(stage, done, total)` as stages with steps advance: at the
    /// start, at every whole percent and at the end (so at most about 100 calls a stage).
    /// Used by the Python binding (a callable or tqdm).
    pub fn with_callback(f: impl Fn(&str, u64, u64) + Send + Sync + 'static) -> Progress {
        Progress {
            enabled: false,
            callback: Some(Arc::new(f)),
        }
    }

    /// Draw bars on standard error when it is a terminal and `quiet` is false.
    pub fn for_terminal(quiet: bool) -> Progress {
        Progress {
            enabled: !quiet && std::io::stderr().is_terminal(),
            callback: None,
        }
    }

    /// Whether bars are drawn.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// A bar for a stage with `len` steps.
    pub fn stage(&self, name: &str, len: u64) -> Bar {
        if let Some(cb) = &self.callback {
            let c = Arc::new(Counter {
                name: name.to_string(),
                f: cb.clone(),
                pos: AtomicU64::new(0),
                len: AtomicU64::new(len),
                reported: AtomicU64::new(u64::MAX),
            });
            c.report(0);
            return Bar(ProgressBar::hidden(), Some(c));
        }
        if !self.enabled {
            return Bar(ProgressBar::hidden(), None);
        }
        let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{prefix:>14.bold} [{bar:40.cyan/blue}] {pos}/{len} {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        pb.set_style(style);
        pb.set_prefix(name.to_string());
        Bar(pb, None)
    }

    /// Run `f`, a stage done in one call whose progress cannot be observed (TetGen,
    /// validation), under a spinner showing the stage's name and elapsed time (ticking on its
    /// own thread); the spinner is cleared when `f` returns.
    pub fn spin<T>(&self, name: &str, f: impl FnOnce() -> T) -> T {
        if let Some(cb) = &self.callback {
            cb(name, 0, 1);
            let out = f();
            cb(name, 1, 1);
            return out;
        }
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

/// A stage's steps as seen by a callback.
struct Counter {
    name: String,
    f: Callback,
    pos: AtomicU64,
    len: AtomicU64,
    /// Last percent reported (`u64::MAX`: none yet).
    reported: AtomicU64,
}

impl Counter {
    /// Call back when `pos` reaches a new whole percent (each percent reported once).
    fn report(&self, pos: u64) {
        let len = self.len.load(Ordering::Relaxed);
        let pct = (pos.min(len) * 100).checked_div(len).unwrap_or(100);
        let last = self.reported.load(Ordering::Relaxed);
        if (last == u64::MAX || pct > last)
            && self
                .reported
                .compare_exchange(last, pct, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
        {
            (self.f)(&self.name, pos.min(len), len);
        }
    }
}

/// A progress bar (possibly hidden). Cheap to clone and to share between threads.
#[derive(Clone)]
pub struct Bar(ProgressBar, Option<Arc<Counter>>);

impl std::fmt::Debug for Bar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Bar").field(&self.0).finish()
    }
}

impl Bar {
    /// Advance by `n` steps.
    #[inline]
    pub fn inc(&self, n: u64) {
        self.0.inc(n);
        if let Some(c) = &self.1 {
            let pos = c.pos.fetch_add(n, Ordering::Relaxed) + n;
            c.report(pos);
        }
    }
    /// Set the position.
    pub fn set(&self, pos: u64) {
        self.0.set_position(pos);
        if let Some(c) = &self.1 {
            c.pos.store(pos, Ordering::Relaxed);
            c.report(pos);
        }
    }
    /// Change the total.
    pub fn set_len(&self, len: u64) {
        self.0.set_length(len);
        if let Some(c) = &self.1 {
            c.len.store(len, Ordering::Relaxed);
        }
    }
    /// Finish and clear the bar.
    pub fn finish(&self) {
        self.0.finish_and_clear();
        if let Some(c) = &self.1 {
            let len = c.len.load(Ordering::Relaxed);
            c.pos.store(len, Ordering::Relaxed);
            c.report(len);
        }
    }
}
