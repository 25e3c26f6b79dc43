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
//!
//! For programs with a handful of equality rows that are solved thousands of times (the
//! kernel centre of one vertex star, [`crate::kernel::star_centre`]), HiGHS's set-up per
//! model costs far more than the solve: [`dense_simplex`] is a plain two-phase simplex on a
//! dense tableau (Bland's rule: finite and deterministic), O(k·(n + k)) per pivot for `k` rows
//! and `n` columns.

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

/// Pivot tolerance of [`dense_simplex`] (its data are expected normalized to unit size).
const DENSE_PIVOT: f64 = 1e-12;

/// Largest phase-1 residual that [`dense_simplex`] accepts as feasible.
const DENSE_FEASIBLE: f64 = 1e-9;

/// An optimal basic solution of a [`dense_simplex`] program.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DenseSolution {
    /// The columns' values.
    pub values: Vec<f64>,
    /// The row multipliers `y = c_B B⁻¹`: an optimal solution of the dual program,
    /// maximise `b · y` subject to `Aᵀ y ≤ c`.
    pub duals: Vec<f64>,
}

/// Minimise `c · x` subject to `A x = b`, `x ≥ 0`, for a dense `A` of `b.len()` rows and
/// `c.len()` columns (row-major) with `b ≥ 0` and full row rank: the two-phase simplex on the
/// tableau `[A | I | b]` with Bland's rule (lowest-index entering column, ties of the ratio
/// test to the lowest basic column), so it terminates and its answer depends on the data
/// only. `None` when the program is infeasible or unbounded, when `A` is rank-deficient (an
/// artificial column that cannot leave the basis), or on a non-finite pivot. Floating point
/// with fixed tolerances for data of unit size: callers treat the answer as a proposal.
pub(crate) fn dense_simplex(a: &[f64], b: &[f64], c: &[f64]) -> Option<DenseSolution> {
    let (k, n) = (b.len(), c.len());
    if a.len() != k * n || !b.iter().all(|&x| x >= 0.0) {
        return None;
    }
    // Tableau rows: n real columns, k artificial columns, the right-hand side.
    let w = n + k + 1;
    let mut t = vec![0.0; k * w];
    for i in 0..k {
        t[i * w..i * w + n].copy_from_slice(&a[i * n..(i + 1) * n]);
        t[i * w + n + i] = 1.0;
        t[i * w + w - 1] = b[i];
    }
    let mut basis: Vec<usize> = (n..n + k).collect();
    // Phase 1 minimises the sum of the artificial columns; phase 2 `c`, artificials barred.
    let phase1: Vec<f64> = (0..n + k).map(|j| if j < n { 0.0 } else { 1.0 }).collect();
    let phase2: Vec<f64> = (0..n + k).map(|j| if j < n { c[j] } else { 0.0 }).collect();
    let max_pivots = 50 * (n + k) + 100;
    for (cost, entering_below) in [(&phase1, n + k), (&phase2, n)] {
        let mut pivots = 0;
        loop {
            let reduced = |j: usize| -> f64 {
                cost[j] - (0..k).map(|i| cost[basis[i]] * t[i * w + j]).sum::<f64>()
            };
            let Some(e) = (0..entering_below).find(|&j| reduced(j) < -DENSE_PIVOT) else {
                break;
            };
            let mut leave: Option<(f64, usize, usize)> = None;
            for i in 0..k {
                let p = t[i * w + e];
                if p > DENSE_PIVOT {
                    let ratio = t[i * w + w - 1] / p;
                    let better = leave.map_or(true, |(r, _, bi)| {
                        ratio < r || (ratio == r && basis[i] < bi)
                    });
                    if better {
                        leave = Some((ratio, i, basis[i]));
                    }
                }
            }
            let (_, r, _) = leave?;
            pivot(&mut t, w, k, r, e)?;
            basis[r] = e;
            pivots += 1;
            if pivots > max_pivots {
                return None;
            }
        }
        if entering_below == n + k {
            let residual: f64 = (0..k)
                .filter(|&i| basis[i] >= n)
                .map(|i| t[i * w + w - 1])
                .sum();
            if residual.is_nan() || residual > DENSE_FEASIBLE {
                return None;
            }
            // Artificials left basic at zero leave on any real column of their row.
            for r in 0..k {
                if basis[r] >= n {
                    let e = (0..n).find(|&j| t[r * w + j].abs() > DENSE_PIVOT)?;
                    pivot(&mut t, w, k, r, e)?;
                    basis[r] = e;
                }
            }
        }
    }
    let mut values = vec![0.0; n];
    for i in 0..k {
        values[basis[i]] = t[i * w + w - 1].max(0.0);
    }
    // B⁻¹ sits in the artificial columns.
    let duals = (0..k)
        .map(|col| (0..k).map(|i| c[basis[i]] * t[i * w + n + col]).sum())
        .collect();
    Some(DenseSolution { values, duals })
}

/// Pivot the tableau `t` (`k` rows of width `w`) on row `r`, column `e`.
fn pivot(t: &mut [f64], w: usize, k: usize, r: usize, e: usize) -> Option<()> {
    let p = t[r * w + e];
    if !(p.is_finite() && p != 0.0) {
        return None;
    }
    for j in 0..w {
        t[r * w + j] /= p;
    }
    for i in 0..k {
        if i != r {
            let f = t[i * w + e];
            if f != 0.0 {
                for j in 0..w {
                    t[i * w + j] -= f * t[r * w + j];
                }
            }
        }
    }
    Some(())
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

    #[test]
    fn dense_simplex_agrees_with_highs() {
        // The LP above in standard form: min −x − y s.t. x + 2y + s = 4, 3x + y + t = 6.
        let a = [1.0, 2.0, 1.0, 0.0, 3.0, 1.0, 0.0, 1.0];
        let s = dense_simplex(&a, &[4.0, 6.0], &[-1.0, -1.0, 0.0, 0.0]).unwrap();
        assert!((s.values[0] - 1.6).abs() < 1e-12, "{s:?}");
        assert!((s.values[1] - 1.2).abs() < 1e-12, "{s:?}");
        assert_eq!(&s.values[2..], &[0.0, 0.0]);
        // Dual: max 4u + 6v s.t. u + 3v ≤ −1, 2u + v ≤ −1, u, v ≤ 0: (−0.4, −0.2), value −2.8.
        assert!((s.duals[0] + 0.4).abs() < 1e-12 && (s.duals[1] + 0.2).abs() < 1e-12);
        // Infeasible (x + y = −1 has no x, y ≥ 0: b < 0 is refused), infeasible (x + y = 1,
        // x + y = 2) and unbounded (min −x s.t. x − y = 1).
        assert!(dense_simplex(&[1.0, 1.0], &[-1.0], &[0.0, 0.0]).is_none());
        assert!(dense_simplex(&[1.0, 1.0, 1.0, 1.0], &[1.0, 2.0], &[0.0, 0.0]).is_none());
        assert!(dense_simplex(&[1.0, -1.0], &[1.0], &[-1.0, 0.0]).is_none());
        // Rank-deficient (the same row twice).
        assert!(dense_simplex(&[1.0, 1.0, 1.0, 1.0], &[1.0, 1.0], &[1.0, 2.0]).is_none());
    }
}
