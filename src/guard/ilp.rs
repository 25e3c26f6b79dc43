//! Exact minimum set cover by 0-1 integer programming with HiGHS (paper §3.2), and the LP
//! relaxation as a lower bound for any method.
//!
//! Model for a [`Block`]: minimise Σ x_c subject to Σ_{c sees r} x_c ≥ 1 for every row r,
//! x_c ∈ {0, 1}. HiGHS runs quietly (no console or file output) with the process-wide thread
//! count and scheduler retry of [`crate::lp`], a relative gap of 0, its presolve
//! off (the set-cover reductions of [`super::reduce`] already ran and HiGHS's presolve finds
//! nothing more on reduced blocks, at a cost of seconds on dense ones), an optional time
//! limit, and a MIP start passed through `Highs_setSolution`.
//!
//! [`solve_exact`] settles a block in up to three steps, cheapest first: the certified LP
//! bound (done if the start cover meets it), the ILP on the LP support (a RENS-style
//! heuristic; done if it meets the bound), then the full ILP warm-started from the best cover.
//! On the shared models the first two steps close every block.
//!
//! Guarantees: every returned cover is checked against the block. Lower bounds are
//! HiGHS's dual bound rounded up (never the status alone), or [`lp_bound`], which does not
//! trust the LP solver: it rescales HiGHS's row duals into an exactly feasible dual solution
//! `y ≥ 0, Σ_{r seen by c} y_r ≤ 1`, whose sum is a valid lower bound by weak duality (up to
//! floating-point summation, far below the 1e-6 slack used when taking the integer ceiling).
//!
//! Cost: NP-hard in general; the LP is one simplex solve, O(nnz) to set up; the support ILP
//! is over a few dozen columns; the full MIP is exponential in the worst case.

use super::block::Block;
use crate::error::{Error, Result};
use crate::lp;
use highs::{ColProblem, HighsModelStatus, HighsSolutionStatus, Model, Sense};
use serde::{Deserialize, Serialize};

/// Slack when rounding the certified LP bound up to an integer: `ceil(bound - SLACK)` (its
/// floating-point error is that of a sum of a few thousand doubles, ~1e-12).
const SLACK: f64 = 1e-6;

/// Slack for HiGHS's MIP dual bound, which is not certified (node LPs are solved to
/// tolerances of ~1e-7 per row): `ceil(bound - MIP_SLACK)`.
const MIP_SLACK: f64 = 1e-3;

/// Outcome of [`solve_ilp`] on one block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IlpResult {
    /// Chosen local columns (sorted), a verified cover of the block.
    pub chosen: Vec<u32>,
    /// Proven lower bound on the block's optimum (≤ `chosen.len()`).
    pub lower_bound: usize,
    /// HiGHS's dual bound as reported (may be −∞ if the search stopped before the root LP).
    pub dual_bound: f64,
    /// HiGHS proved `chosen` optimal.
    pub proven: bool,
    /// The time limit stopped the search.
    pub time_limit_reached: bool,
    /// The MIP start was accepted by HiGHS.
    pub warm_started: bool,
    /// The returned cover is the MIP start (HiGHS found nothing better or returned nothing).
    pub kept_incumbent: bool,
    /// HiGHS model status, for diagnostics.
    pub highs_status: String,
}

/// LP relaxation bound of a block (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LpBound {
    /// LP optimum as reported by HiGHS.
    pub lp_value: f64,
    /// Σ y of the rescaled, exactly feasible dual solution: a valid lower bound.
    pub certified: f64,
    /// `ceil(certified - 1e-6)`: a valid integer lower bound on the cover size.
    pub integer: usize,
    /// Columns with a positive LP value (ascending local ids).
    pub support: Vec<u32>,
    /// Rows of the last LP solved (all rows, or those row generation kept) that bind at its
    /// solution (positive dual or coverage exactly 1): the seed rows of the row-generation ILP.
    pub rows: Vec<u32>,
    /// The rescaled dual of every block row (0 for rows the LP did not keep): `y ≥ 0` with
    /// `Σ_{r seen by c} y_r ≤ 1` for every column `c`, summing to `certified` (the prices of
    /// column generation, [`super::colgen`]).
    pub duals: Vec<f64>,
}

fn highs_error(what: &str, status: impl std::fmt::Debug) -> Error {
    lp::highs_error("guard", what, status)
}

fn set(model: &mut Model, name: &str, value: impl highs::HighsOptionValue) -> Result<()> {
    lp::set_option(model, "guard", name, value)
}

/// Model over the block with quiet, reproducible settings.
fn build_model(block: &Block, integer: bool, time_limit: Option<f64>) -> Result<Model> {
    let mut pb = ColProblem::default();
    let rows: Vec<_> = (0..block.n_rows()).map(|_| pb.add_row(1.0..)).collect();
    for c in 0..block.n_cols() {
        let factors = block.cols.row(c).iter().map(|&r| (rows[r as usize], 1.0));
        if integer {
            pb.add_integer_column(1.0, 0.0..=1.0, factors);
        } else {
            pb.add_column(1.0, 0.0..=1.0, factors);
        }
    }
    let mut model = Model::try_new(pb).map_err(|e| highs_error("model setup", e))?;
    model.set_sense(Sense::Minimise);
    set(&mut model, "output_flag", false)?;
    set(&mut model, "log_to_console", false)?;
    lp::set_threads(&mut model, "guard")?;
    set(&mut model, "random_seed", 0)?;
    if integer {
        set(&mut model, "mip_rel_gap", 0.0)?;
        // The set-cover reductions already ran (HiGHS's presolve finds nothing more on the
        // reduced blocks and costs seconds on dense ones); the MIP start makes the
        // feasibility-jump heuristic redundant.
        set(&mut model, "presolve", "off")?;
    }
    if let Some(t) = time_limit {
        set(&mut model, "time_limit", t.max(1e-3))?;
    }
    Ok(model)
}

/// One HiGHS MIP run: status, the cover it returned (if any, verified), its dual bound and
/// its reported objective value.
struct MipRun {
    status: HighsModelStatus,
    cover: Option<Vec<u32>>,
    dual_bound: f64,
    objective: f64,
    warm_started: bool,
}

fn run_mip(block: &Block, start: Option<&[u32]>, time_limit: Option<f64>) -> Result<MipRun> {
    lp::with_scheduler_retry(|| run_mip_once(block, start, time_limit))
}

fn run_mip_once(block: &Block, start: Option<&[u32]>, time_limit: Option<f64>) -> Result<MipRun> {
    let mut model = build_model(block, true, time_limit)?;
    let mut warm_started = false;
    if let Some(inc) = start {
        let mut x = vec![0.0; block.n_cols()];
        for &c in inc {
            x[c as usize] = 1.0;
        }
        warm_started = model.try_set_solution(Some(&x), None, None, None).is_ok();
        if warm_started {
            // The start is a good incumbent already; this heuristic costs seconds on dense
            // blocks.
            set(&mut model, "mip_heuristic_run_feasibility_jump", false)?;
        }
    }
    let solved = model.try_solve().map_err(|e| highs_error("solve", e))?;
    let status = solved.status();
    match status {
        HighsModelStatus::Infeasible
        | HighsModelStatus::UnboundedOrInfeasible
        | HighsModelStatus::Unbounded
        | HighsModelStatus::LoadError
        | HighsModelStatus::ModelError
        | HighsModelStatus::PresolveError
        | HighsModelStatus::SolveError
        | HighsModelStatus::PostsolveError => {
            return Err(highs_error("MIP solve", status));
        }
        _ => {}
    }
    let mut cover = None;
    if solved.primal_solution_status() == HighsSolutionStatus::Feasible {
        let sol = solved.get_solution();
        let x = sol.columns();
        let chosen: Vec<u32> = (0..block.n_cols() as u32)
            .filter(|&c| x[c as usize] > 0.5)
            .collect();
        if block.covers(&chosen) {
            cover = Some(chosen);
        }
    }
    Ok(MipRun {
        status,
        cover,
        dual_bound: solved
            .double_info_value(c"mip_dual_bound")
            .unwrap_or(f64::NEG_INFINITY),
        objective: solved.objective_value(),
        warm_started,
    })
}

/// Solve the 0-1 set-cover ILP of `block` (≥ 1 row, every row seen), starting from the cover
/// `incumbent` (local columns) when given, within `time_limit` seconds when given.
///
/// Works around a HiGHS 1.16 defect: with a MIP start, when presolve alone solves the model,
/// HiGHS reports the optimal objective but hands back the start vector. When the returned
/// vector is larger than the reported objective, the model is solved again without a start.
pub fn solve_ilp(
    block: &Block,
    incumbent: Option<&[u32]>,
    time_limit: Option<f64>,
) -> Result<IlpResult> {
    if let Some(r) = block.first_empty_row() {
        return Err(super::reduce::unseen_vertex_error(block.vertices[r]));
    }
    if block.n_rows() == 0 {
        return Ok(IlpResult {
            chosen: Vec::new(),
            lower_bound: 0,
            dual_bound: 0.0,
            proven: true,
            time_limit_reached: false,
            warm_started: false,
            kept_incumbent: false,
            highs_status: "empty".into(),
        });
    }
    let t0 = std::time::Instant::now();
    let incumbent = incumbent.filter(|inc| block.covers(inc));
    let mut run = run_mip(block, incumbent, time_limit)?;
    let warm_started = run.warm_started;
    let stale = |r: &MipRun| {
        r.cover
            .as_ref()
            .is_some_and(|c| r.objective.is_finite() && c.len() as f64 > r.objective + 0.5)
    };
    if incumbent.is_some() && stale(&run) {
        let left = time_limit.map(|t| (t - t0.elapsed().as_secs_f64()).max(1e-3));
        let again = run_mip(block, None, left)?;
        let cover = match (run.cover.take(), again.cover) {
            (Some(a), Some(b)) => Some(if b.len() < a.len() { b } else { a }),
            (a, b) => a.or(b),
        };
        run = MipRun {
            cover,
            dual_bound: run.dual_bound.max(again.dual_bound),
            ..again
        };
    }
    let (chosen, kept_incumbent) = match (run.cover, incumbent) {
        (Some(f), Some(inc)) if inc.len() <= f.len() => (sorted(inc), true),
        (Some(f), _) => (f, false),
        (None, Some(inc)) => (sorted(inc), true),
        (None, None) => {
            return Err(Error::stage(
                "guard",
                format!(
                    "HiGHS returned no cover ({:?}) and no start cover was given",
                    run.status
                ),
            ))
        }
    };
    // The bound is HiGHS's dual bound (already rounded up for the integral objective), never
    // the status alone: a cover larger than the bound is reported as unproven.
    let from_dual = if run.dual_bound.is_finite() {
        (run.dual_bound - MIP_SLACK).ceil().max(0.0) as usize
    } else {
        0
    };
    let lower_bound = from_dual.max(1).min(chosen.len());
    Ok(IlpResult {
        proven: lower_bound == chosen.len(),
        lower_bound,
        chosen,
        dual_bound: run.dual_bound,
        time_limit_reached: run.status == HighsModelStatus::ReachedTimeLimit,
        warm_started,
        kept_incumbent,
        highs_status: format!("{:?}", run.status),
    })
}

fn sorted(x: &[u32]) -> Vec<u32> {
    let mut v = x.to_vec();
    v.sort_unstable();
    v
}

/// Blocks with more rows than this solve their LP by row generation.
const ROW_GENERATION_ABOVE: usize = 400;

/// Row generation also adds rows whose LP coverage is below this (nearly tight).
const NEAR_TIGHT: f64 = 1.25;

/// LP relaxation bound of `block` (every row seen). An empty block has bound 0.
///
/// Large blocks (visibility blocks are dense and their constraints very redundant) are solved
/// by row generation: the LP over a subset of rows — at first a greedy packing of pairwise
/// disjoint rows and the rows with fewest seers — then the rows its solution leaves short of
/// 1 are added, until none is. Every restricted LP is a relaxation, so its certified dual is a
/// valid bound at every stage; at the end it is the full LP optimum.
pub fn lp_bound(block: &Block, time_limit: Option<f64>) -> Result<LpBound> {
    if let Some(r) = block.first_empty_row() {
        return Err(super::reduce::unseen_vertex_error(block.vertices[r]));
    }
    if block.n_rows() == 0 {
        return Ok(LpBound {
            lp_value: 0.0,
            certified: 0.0,
            integer: 0,
            support: Vec::new(),
            rows: Vec::new(),
            duals: Vec::new(),
        });
    }
    if block.n_rows() <= ROW_GENERATION_ABOVE {
        let (x, y, lp_value) = solve_lp(block, time_limit)?;
        let all: Vec<u32> = (0..block.n_rows() as u32).collect();
        return Ok(certify(block, &x, &y, lp_value, None, all));
    }
    let t0 = std::time::Instant::now();
    let nr = block.n_rows();
    let mut keep = vec![false; nr];
    let mut by_seers: Vec<u32> = (0..nr as u32).collect();
    by_seers.sort_by_key(|&r| (block.rows.row(r as usize).len(), r));
    let mut used = vec![false; block.n_cols()];
    for &r in &by_seers {
        let seers = block.rows.row(r as usize);
        if seers.iter().all(|&c| !used[c as usize]) {
            keep[r as usize] = true;
            for &c in seers {
                used[c as usize] = true;
            }
        }
    }
    for &r in by_seers.iter().take(100) {
        keep[r as usize] = true;
    }
    let all_cols = vec![true; block.n_cols()];
    // Best certified bound so far (a time-limited LP may return weaker duals than an
    // earlier round).
    let mut best_bound = (0.0f64, 1usize);
    loop {
        let sub = block.restrict(&keep, &all_cols);
        let left = time_limit.map(|t| t - t0.elapsed().as_secs_f64());
        let (x, y_sub, lp_value) = solve_lp(&sub, left.map(|l| l.max(1e-3)))?;
        // Row duals back to block rows (0 for rows not in the restricted LP).
        let mut y = vec![0.0; nr];
        let mut k = 0;
        for r in 0..nr {
            if keep[r] {
                y[r] = y_sub[k];
                k += 1;
            }
        }
        // Rows outside the LP, by coverage; those below 1 are violated.
        let mut outside: Vec<(f64, u32)> = (0..nr as u32)
            .filter(|&r| !keep[r as usize])
            .filter_map(|r| {
                let s: f64 = block
                    .rows
                    .row(r as usize)
                    .iter()
                    .map(|&c| x[c as usize])
                    .sum();
                (s < NEAR_TIGHT).then_some((s, r))
            })
            .collect();
        let short = outside.iter().filter(|p| p.0 < 1.0 - 1e-7).count();
        let rows = (0..nr as u32).filter(|&r| keep[r as usize]).collect();
        let mut bound = certify(block, &x, &y, lp_value, Some(short > 0), rows);
        if short == 0 && !lp_value.is_nan() {
            return Ok(bound);
        }
        if bound.certified > best_bound.0 {
            best_bound = (bound.certified, bound.integer);
        }
        if time_limit.is_some_and(|t| t0.elapsed().as_secs_f64() >= t) {
            bound.certified = best_bound.0;
            bound.integer = best_bound.1;
            bound.lp_value = f64::NAN;
            return Ok(bound);
        }
        // Add the violated rows, most violated first, topped up with nearly tight ones
        // (they would likely be violated next round): fewer rounds.
        outside.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let added = (sub.n_rows() / 2).max(100).max(short);
        for &(_, r) in outside.iter().take(added) {
            keep[r as usize] = true;
        }
        if short == 0 {
            // The LP itself stopped early (time) with every row satisfied: nothing to add.
            bound.certified = best_bound.0;
            bound.integer = best_bound.1;
            bound.lp_value = f64::NAN;
            return Ok(bound);
        }
    }
}

/// Solve the LP relaxation of `block`: column values, row duals, objective (NaN unless
/// optimal).
fn solve_lp(block: &Block, time_limit: Option<f64>) -> Result<(Vec<f64>, Vec<f64>, f64)> {
    lp::with_scheduler_retry(|| solve_lp_once(block, time_limit))
}

fn solve_lp_once(block: &Block, time_limit: Option<f64>) -> Result<(Vec<f64>, Vec<f64>, f64)> {
    let model = build_model(block, false, time_limit)?;
    let solved = model.try_solve().map_err(|e| highs_error("LP solve", e))?;
    let lp_value = if solved.status() == HighsModelStatus::Optimal {
        solved.objective_value()
    } else {
        f64::NAN
    };
    let sol = solved.get_solution();
    Ok((sol.columns().to_vec(), sol.dual_rows().to_vec(), lp_value))
}

/// Rescale row duals `y` into a feasible dual of the whole block (y ≥ 0, every column sums
/// to ≤ 1) and take its value as the certified bound. `partial = Some(true)` marks an LP
/// stopped before every row was satisfied (its value is then not the full LP optimum).
fn certify(
    block: &Block,
    x: &[f64],
    y: &[f64],
    lp_value: f64,
    partial: Option<bool>,
    rows: Vec<u32>,
) -> LpBound {
    let y: Vec<f64> = y
        .iter()
        .map(|&v| if v.is_finite() { v.max(0.0) } else { 0.0 })
        .collect();
    let worst = (0..block.n_cols())
        .map(|c| {
            block
                .cols
                .row(c)
                .iter()
                .map(|&r| y[r as usize])
                .sum::<f64>()
        })
        .fold(1.0f64, f64::max);
    let certified = y.iter().sum::<f64>() / worst;
    let duals: Vec<f64> = y.iter().map(|&v| v / worst).collect();
    // Every non-empty block needs at least one guard.
    let integer = ((certified - SLACK).ceil().max(0.0) as usize).max(1);
    let support = (0..block.n_cols() as u32)
        .filter(|&c| x.get(c as usize).is_some_and(|&v| v > 1e-9))
        .collect();
    // Of the LP's rows, those that bind: positive dual or coverage exactly 1.
    let rows = rows
        .into_iter()
        .filter(|&r| {
            let cover: f64 = block
                .rows
                .row(r as usize)
                .iter()
                .map(|&c| x.get(c as usize).copied().unwrap_or(0.0))
                .sum();
            y[r as usize] > 1e-9 || cover <= 1.0 + 1e-7
        })
        .collect();
    LpBound {
        lp_value: if partial == Some(true) {
            f64::NAN
        } else {
            lp_value
        },
        certified,
        integer,
        support,
        rows,
        duals,
    }
}

/// How [`solve_exact`] settled a block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactResult {
    /// Chosen local columns (sorted), a verified cover of the block.
    pub chosen: Vec<u32>,
    /// Proven lower bound (≤ `chosen.len()`).
    pub lower_bound: usize,
    /// The LP bound computed first.
    pub lp_value: f64,
    /// Columns in the LP support.
    pub support: usize,
    /// `chosen.len() == lower_bound`.
    pub proven: bool,
    pub time_limit_reached: bool,
    /// The full MIP ran.
    pub mip_ran: bool,
    /// The full MIP ran and accepted the start cover.
    pub warm_started: bool,
    /// What closed the block: `"start = LP bound"`, `"local search = LP bound"`,
    /// `"support ILP = LP bound"`, or the HiGHS status of the full MIP.
    pub how: String,
    /// Wall time of the steps: LP, local search, support ILP, full MIP.
    pub seconds: [f64; 4],
}

/// Exact cover of `block` from a start cover (local columns, e.g. greedy + swaps):
/// 1. the certified LP bound — if the start already meets it, done;
/// 2. row-weighting local search ([`super::local`], `local_steps` swaps) for a cover meeting
///    the bound — if found, done;
/// 3. the ILP restricted to the LP support (columns with positive LP value, usually a few
///    dozen: a RENS-style heuristic that often finds the optimum) — if it meets the bound,
///    done;
/// 4. the full ILP, warm-started from the best cover so far (when `warm_start`), by row
///    generation on large blocks — only when `full_mip`.
///
/// The bound reported is the best of the LP bound and HiGHS's dual bound.
pub fn solve_exact(
    block: &Block,
    start: &[u32],
    time_limit: Option<f64>,
    warm_start: bool,
    local_steps: usize,
    full_mip: bool,
) -> Result<ExactResult> {
    let t0 = std::time::Instant::now();
    let left = |t0: std::time::Instant| time_limit.map(|t| t - t0.elapsed().as_secs_f64());
    if !block.covers(start) {
        return Err(Error::stage(
            "guard",
            "the start cover does not cover its block",
        ));
    }
    let mut best = sorted(start);
    let mut out = ExactResult {
        chosen: Vec::new(),
        lower_bound: 1.min(block.n_rows()),
        lp_value: f64::NAN,
        support: 0,
        proven: false,
        time_limit_reached: false,
        mip_ran: false,
        warm_started: false,
        how: String::new(),
        seconds: [0.0; 4],
    };
    let finish = |mut out: ExactResult, best: Vec<u32>, how: &str| {
        out.lower_bound = out.lower_bound.min(best.len());
        out.proven = out.lower_bound == best.len();
        out.chosen = best;
        if out.how.is_empty() {
            out.how = how.to_string();
        }
        Ok(out)
    };
    if best.len() <= out.lower_bound {
        return finish(out, best, "start = trivial bound");
    }
    if left(t0).is_some_and(|l| l <= 0.0) {
        out.time_limit_reached = true;
        return finish(out, best, "time limit before LP");
    }
    let ts = std::time::Instant::now();
    let lp = lp_bound(block, left(t0))?;
    out.seconds[0] = ts.elapsed().as_secs_f64();
    out.lp_value = lp.lp_value;
    out.support = lp.support.len();
    out.lower_bound = out.lower_bound.max(lp.integer);
    if best.len() <= out.lower_bound {
        return finish(out, best, "start = LP bound");
    }
    let ts = std::time::Instant::now();
    let found = super::local::local_search(block, &best, out.lower_bound, local_steps);
    if found.len() < best.len() && block.covers(&found) {
        best = found;
    }
    out.seconds[1] = ts.elapsed().as_secs_f64();
    if best.len() <= out.lower_bound {
        return finish(out, best, "local search = LP bound");
    }
    if lp.support.len() < block.n_cols() && !lp.support.is_empty() {
        let mut keep = vec![false; block.n_cols()];
        for &c in &lp.support {
            keep[c as usize] = true;
        }
        let sub = block.restrict(&vec![true; block.n_rows()], &keep);
        // The LP solution is feasible on its support, so every row keeps a column.
        if sub.first_empty_row().is_none() {
            if left(t0).is_some_and(|l| l <= 0.0) {
                out.time_limit_reached = true;
                return finish(out, best, "time limit before support ILP");
            }
            let ts = std::time::Instant::now();
            let sub_start = super::greedy::greedy_irredundant(&sub);
            let r = solve_ilp(&sub, sub_start.as_deref(), left(t0))?;
            out.seconds[2] = ts.elapsed().as_secs_f64();
            out.time_limit_reached |= r.time_limit_reached;
            if r.chosen.len() < best.len() {
                let mut c: Vec<u32> = r.chosen.iter().map(|&c| lp.support[c as usize]).collect();
                c.sort_unstable();
                if block.covers(&c) {
                    best = c;
                }
            }
            if best.len() <= out.lower_bound {
                return finish(out, best, "support ILP = LP bound");
            }
        }
    }
    if !full_mip {
        return finish(out, best, "no full ILP (quick mode)");
    }
    if left(t0).is_some_and(|l| l <= 0.0) {
        out.time_limit_reached = true;
        return finish(out, best, "time limit before full ILP");
    }
    let ts = std::time::Instant::now();
    let r = if block.n_rows() > ROW_GENERATION_ABOVE {
        row_generation_ilp(block, &best, &lp.rows, warm_start, left(t0))?
    } else {
        solve_ilp(block, warm_start.then_some(&best[..]), left(t0))?
    };
    out.seconds[3] = ts.elapsed().as_secs_f64();
    out.time_limit_reached |= r.time_limit_reached;
    out.mip_ran = true;
    out.warm_started = r.warm_started;
    out.lower_bound = out.lower_bound.max(r.lower_bound);
    if r.chosen.len() < best.len() {
        best = r.chosen;
    }
    out.how = r.highs_status;
    finish(out, best, "")
}

/// The ILP of a large block by row generation: the ILP over a subset of rows is a
/// relaxation, so its proven bound is a bound for the block; if its optimal cover covers
/// every row it is optimal for the block. Rows its cover misses are added until one of the
/// two happens (or time runs out). Each restricted ILP starts from the best full cover
/// (also a cover of the subset); a restricted cover that misses rows is completed greedily
/// and improved by swaps, and replaces the best cover when smaller.
fn row_generation_ilp(
    block: &Block,
    start: &[u32],
    rows: &[u32],
    warm_start: bool,
    time_limit: Option<f64>,
) -> Result<IlpResult> {
    let t0 = std::time::Instant::now();
    let nr = block.n_rows();
    let mut keep = vec![false; nr];
    for &r in rows {
        keep[r as usize] = true;
    }
    let all_cols = vec![true; block.n_cols()];
    let mut best = sorted(start);
    let mut lower = 1usize;
    let mut status = String::new();
    let mut time_limit_reached = false;
    let mut warm_started = true;
    loop {
        let left = time_limit.map(|t| t - t0.elapsed().as_secs_f64());
        if left.is_some_and(|l| l <= 0.0) {
            time_limit_reached = true;
            break;
        }
        let sub = block.restrict(&keep, &all_cols);
        let r = solve_ilp(&sub, warm_start.then_some(&best[..]), left)?;
        warm_started &= r.warm_started;
        time_limit_reached |= r.time_limit_reached;
        status = format!("row generation ({} rows): {}", sub.n_rows(), r.highs_status);
        lower = lower.max(r.lower_bound);
        if lower >= best.len() || r.time_limit_reached {
            break;
        }
        // Columns are kept in order, so sub's local ids are the block's.
        let mut seen = vec![false; nr];
        for &c in &r.chosen {
            for &row in block.cols.row(c as usize) {
                seen[row as usize] = true;
            }
        }
        let mut missed: Vec<u32> = (0..nr as u32).filter(|&row| !seen[row as usize]).collect();
        if missed.is_empty() {
            // An optimal cover of a relaxation that covers everything: optimal.
            if r.chosen.len() < best.len() {
                best = r.chosen.clone();
            }
            lower = lower.max(best.len().min(r.lower_bound));
            break;
        }
        // Complete the restricted cover into a full one; keep it if it is better.
        let mut full = r.chosen.clone();
        let rest_keep: Vec<bool> = seen.iter().map(|&s| !s).collect();
        let rest = block.restrict(&rest_keep, &all_cols);
        if let Some(extra) = super::greedy::greedy_irredundant(&rest) {
            full.extend(extra.iter().copied());
            full.sort_unstable();
            full.dedup();
            super::greedy::remove_redundant(&block.cols, nr, &mut full);
            super::greedy::improve_by_swaps(block, &mut full);
            if full.len() < best.len() && block.covers(&full) {
                best = full;
            }
        }
        if lower >= best.len() {
            break;
        }
        missed.sort_by_key(|&row| (block.rows.row(row as usize).len(), row));
        let add = (sub.n_rows() / 2).max(50);
        for &row in missed.iter().take(add) {
            keep[row as usize] = true;
        }
    }
    let lower_bound = lower.min(best.len());
    Ok(IlpResult {
        proven: lower_bound == best.len(),
        lower_bound,
        chosen: best,
        dual_bound: f64::NAN,
        time_limit_reached,
        warm_started,
        kept_incumbent: false,
        highs_status: status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Odd cycle: rows are the edges of a 5-cycle, columns its vertices. LP = 2.5, ILP = 3.
    fn five_cycle() -> Block {
        // Column c sees edges c-1 and c (mod 5).
        let cols: Vec<Vec<u32>> = (0..5u32)
            .map(|c| {
                let mut v = vec![(c + 4) % 5, c];
                v.sort_unstable();
                v
            })
            .collect();
        Block::from_cols(5, &cols)
    }

    #[test]
    fn odd_cycle_ilp_and_lp() {
        let b = five_cycle();
        let r = solve_ilp(&b, None, None).unwrap();
        assert_eq!(r.chosen.len(), 3);
        assert!(r.proven);
        assert_eq!(r.lower_bound, 3);
        assert!(b.covers(&r.chosen));
        let lp = lp_bound(&b, None).unwrap();
        assert!((lp.lp_value - 2.5).abs() < 1e-6, "{lp:?}");
        assert!(
            lp.certified <= 2.5 + 1e-9 && lp.certified > 2.5 - 1e-6,
            "{lp:?}"
        );
        assert_eq!(lp.integer, 3);
    }

    #[test]
    fn warm_start_is_accepted_and_improved() {
        let b = five_cycle();
        let all: Vec<u32> = (0..5).collect();
        let r = solve_ilp(&b, Some(&all), None).unwrap();
        assert!(r.warm_started);
        assert!(!r.kept_incumbent);
        assert_eq!(r.chosen.len(), 3);
    }

    /// HiGHS 1.16 with a MIP start that presolve alone improves returns the start vector
    /// with the optimal objective; the result must still be the optimum, proven.
    #[test]
    fn start_vector_handed_back_by_highs_is_detected() {
        let cols: Vec<Vec<u32>> = vec![
            vec![0, 7, 9, 17, 18, 21, 23, 28],
            vec![0, 2, 11, 23, 25, 28],
            vec![1, 8, 10, 15, 27],
            vec![0, 3, 4, 6, 11, 16, 17, 18, 21, 26],
            vec![0, 5, 13, 16, 22, 23, 25, 29],
            vec![0, 1, 4, 11, 16, 20, 22, 26],
            vec![9, 10, 13, 14, 15, 16, 19, 20, 26, 28],
            vec![0, 2, 3, 4, 6, 8, 11, 19, 21, 28, 29],
            vec![2, 3, 5, 6, 7, 8, 16, 21, 26, 29],
            vec![0, 9, 13, 19, 20, 22, 28],
            vec![2, 6, 8, 12, 16, 19, 29],
            vec![7, 19, 23, 24, 28],
            vec![2, 3, 5, 7, 16, 19, 25, 26],
            vec![0, 3, 9, 10, 14, 17, 18, 19, 25, 27, 29],
        ];
        let b = Block::from_cols(30, &cols);
        let start = [0u32, 2, 4, 6, 7, 10, 11];
        assert!(b.covers(&start));
        assert!(b.covers(&[2, 3, 4, 6, 10, 11]));
        for inc in [None, Some(&start[..])] {
            let r = solve_ilp(&b, inc, None).unwrap();
            assert_eq!(r.chosen.len(), 6, "{r:?}");
            assert!(r.proven && r.lower_bound == 6, "{r:?}");
            assert!(b.covers(&r.chosen));
        }
    }

    /// Other code in the process starts this thread's HiGHS scheduler with 2 threads first;
    /// our solves (1 thread) must still work.
    #[test]
    fn foreign_scheduler_on_this_thread_is_tolerated() {
        std::thread::spawn(|| {
            let mut pb = highs::RowProblem::default();
            let x = pb.add_column(1.0, 0.0..=1.0);
            pb.add_row(1.0.., [(x, 1.0)]);
            let mut m = pb.optimise(Sense::Minimise);
            m.make_quiet();
            m.set_option("threads", 2);
            let s = m.try_solve().expect("foreign solve");
            assert_eq!(s.status(), HighsModelStatus::Optimal);
            let b = five_cycle();
            let r = solve_ilp(&b, None, None).expect("our solve after a foreign scheduler");
            assert_eq!(r.chosen.len(), 3);
            assert!(lp_bound(&b, None).unwrap().integer == 3);
        })
        .join()
        .unwrap();
    }
}
