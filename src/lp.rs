//! The one wrapper around HiGHS (the `highs` crate): every linear or integer program of the
//! crate — set cover ([`crate::guard`]), kernel centres ([`crate::kernel`]), relabelling
//! ([`crate::decompose`]), map repair ([`crate::param`]) — is solved through here.
//!
//! What: a process-wide thread count ([`set_solver_threads`], [`solver_threads`]), quiet
//! models, option setting with errors instead of panics, and a retry for the one failure
//! that is not the model's fault: HiGHS keeps one scheduler per OS thread and refuses a
//! different count later, so when other code on this thread started it with another count
//! the model is solved again without setting `threads`.
//!
//! Guarantee: every OS thread's HiGHS scheduler starts with the same count, so no answer
//! depends on which thread solved it or on the machine's core count. HiGHS failures come back
//! as `Err`/`None`, never as a panic.
//!
//! Cost: none beyond HiGHS's own; a failed solve is retried at most once per thread.

use crate::error::{Error, Result};
use highs::{HighsModelStatus, Model, RowProblem, Sense, SolvedModel};
use std::num::NonZeroU32;
use std::sync::OnceLock;

static THREADS: OnceLock<u32> = OnceLock::new();

/// Fix the number of threads HiGHS uses in this process (default 1 — the MIP search is
/// sequential and one thread keeps runs reproducible). Must be called before the first solve;
/// fails if a different count is already in force.
pub fn set_solver_threads(threads: NonZeroU32) -> Result<()> {
    let got = *THREADS.get_or_init(|| threads.get());
    if got == threads.get() {
        Ok(())
    } else {
        Err(Error::Option(format!(
            "HiGHS already runs with {got} thread(s) in this process; it cannot switch to {}",
            threads.get()
        )))
    }
}

/// The number of threads HiGHS uses in this process (fixed at the first call). Any other code
/// in the process that runs HiGHS must use this same count.
pub fn solver_threads() -> u32 {
    *THREADS.get_or_init(|| 1)
}

thread_local! {
    /// HiGHS refused our thread count on this OS thread: its per-thread scheduler was started
    /// by other code with another count. From then on this thread's models leave `threads`
    /// at HiGHS's default (0, "use the running scheduler").
    static SCHEDULER_TAKEN: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `solve` (which builds and solves a model); if HiGHS fails and this thread's scheduler
/// may have been started by other code with another thread count, retry once without
/// setting `threads`.
pub(crate) fn with_scheduler_retry<T>(mut solve: impl FnMut() -> Result<T>) -> Result<T> {
    match solve() {
        Err(e) if !SCHEDULER_TAKEN.with(|t| t.get()) => {
            SCHEDULER_TAKEN.with(|t| t.set(true));
            solve().map_err(|_| e)
        }
        other => other,
    }
}

/// A HiGHS failure as an error of the program's `stage`.
pub(crate) fn highs_error(stage: &str, what: &str, status: impl std::fmt::Debug) -> Error {
    Error::stage(stage, format!("HiGHS {what} failed: {status:?}"))
}

/// Set option `name` of `model`; an option HiGHS rejects is an error of `stage`.
pub(crate) fn set_option(
    model: &mut Model,
    stage: &str,
    name: &str,
    value: impl highs::HighsOptionValue,
) -> Result<()> {
    model
        .try_set_option(name, value)
        .map_err(|_| Error::stage(stage, format!("HiGHS rejected option {name}")))
}

/// Give `model` this process's thread count ([`solver_threads`]), unless this thread's
/// scheduler was started by other code (see [`with_scheduler_retry`]).
pub(crate) fn set_threads(model: &mut Model, stage: &str) -> Result<()> {
    if !SCHEDULER_TAKEN.with(|t| t.get()) {
        set_option(model, stage, "threads", solver_threads() as i32)?;
    }
    Ok(())
}

/// Solve the model `build` makes with this process's HiGHS thread count, through
/// [`with_scheduler_retry`]. `None` when `build` fails or HiGHS reports an error (twice).
pub(crate) fn solve_with_threads(mut build: impl FnMut() -> Option<Model>) -> Option<SolvedModel> {
    with_scheduler_retry(|| {
        let mut model = build().ok_or_else(|| highs_error("lp", "model setup", "rejected"))?;
        set_threads(&mut model, "lp")?;
        model.try_solve().map_err(|e| highs_error("lp", "solve", e))
    })
    .ok()
}

/// Solve `pb` quietly in direction `sense`, after `configure` sets the program's own options
/// (`None` from it abandons the solve), through [`solve_with_threads`].
pub(crate) fn solve_rows(
    pb: &RowProblem,
    sense: Sense,
    mut configure: impl FnMut(&mut Model) -> Option<()>,
) -> Option<SolvedModel> {
    solve_with_threads(|| {
        let mut model = pb.clone().try_optimise(sense).ok()?;
        model.make_quiet();
        configure(&mut model)?;
        Some(model)
    })
}

/// The column values of the optimum of `pb` ([`solve_rows`]), or `None` when the solve fails
/// or is not optimal.
pub(crate) fn optimal_columns(
    pb: &RowProblem,
    sense: Sense,
    configure: impl FnMut(&mut Model) -> Option<()>,
) -> Option<Vec<f64>> {
    let solved = solve_rows(pb, sense, configure)?;
    if solved.status() != HighsModelStatus::Optimal {
        return None;
    }
    Some(solved.get_solution().columns().to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_are_fixed_once() {
        let n = solver_threads();
        assert!(set_solver_threads(NonZeroU32::new(n).unwrap()).is_ok());
        assert!(set_solver_threads(NonZeroU32::new(n + 1).unwrap()).is_err());
    }

    #[test]
    fn optimal_columns_of_a_small_lp() {
        // max x + y s.t. x + 2y ≤ 4, 3x + y ≤ 6, x, y ∈ [0, 10]: optimum (1.6, 1.2).
        let mut pb = RowProblem::default();
        let x = pb.add_column(1.0, 0.0..=10.0);
        let y = pb.add_column(1.0, 0.0..=10.0);
        pb.add_row(..=4.0, [(x, 1.0), (y, 2.0)]);
        pb.add_row(..=6.0, [(x, 3.0), (y, 1.0)]);
        let c = optimal_columns(&pb, Sense::Maximise, |_| Some(())).unwrap();
        assert!(
            (c[0] - 1.6).abs() < 1e-9 && (c[1] - 1.2).abs() < 1e-9,
            "{c:?}"
        );
        // A configuration that fails abandons the solve.
        assert!(optimal_columns(&pb, Sense::Maximise, |_| None).is_none());
    }
}
