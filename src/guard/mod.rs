//! Guarding (paper §3.2–3.3): choose few candidates that together see every boundary vertex —
//! minimum set cover over a [`VisibilityMatrix`] (rows = boundary vertices, columns =
//! candidates).
//!
//! Methods ([`Method`]):
//! - **Greedy** — lazy-queue greedy with lowest-id tie-break and redundancy elimination
//!   ([`greedy`]), on the reduced blocks.
//! - **ILP** — the paper's four reductions to a fixpoint ([`reduce`]), then each independent
//!   block solved exactly ([`ilp::solve_exact`]): greedy improved by pair swaps as start,
//!   the certified LP bound (row generation on large blocks), row-weighting local search
//!   ([`local`]), the ILP on the LP support, and only if none meets the bound, the HiGHS MIP
//!   (row generation on large blocks) warm-started from the best cover.
//! - **HILP** — the paper's hierarchy ([`hilp`]): solve a coarse level of the boundary, then
//!   per finer level move guards locally and cover what is left; each level by the exact
//!   steps short of the full MIP.
//!
//! Every result carries a proven lower bound on the optimum (a certified LP-relaxation bound,
//! and for ILP also HiGHS's dual bound), so any cover shows how far from optimal it can be;
//! its status is [`Status::Optimal`] exactly when the cover size equals that bound.
//! Bounds combine soundly: optimum = |forced| + Σ optimum(block), so the bound reported is
//! |forced| + Σ bound(block). Every cover is checked against the full matrix
//! ([`VisibilityMatrix::covers`]) before it is returned; a miss is an error, never a result.
//!
//! Deterministic: same matrix and options give the same cover whatever the thread count, as
//! long as no time limit is hit (a time limit makes the result depend on machine speed, and
//! the result says so; `bound_time_limit` can only weaken the reported bound, never change
//! the cover). Cost: reductions O(nnz) per round plus the plausible-pair subset
//! tests (see [`reduce`]); greedy O(nnz log n); ILP exponential in the worst case, small in
//! practice on reduced visibility blocks.

pub mod block;
pub mod central;
pub mod colgen;
pub mod greedy;
pub mod hilp;
pub mod ilp;
pub mod local;
pub mod reduce;

pub use block::Block;
pub use colgen::{ColgenOptions, ColgenReport, ColgenRound};
pub use hilp::{HilpOptions, LevelStats};
pub use reduce::{ReduceOptions, ReductionStats, Rule, Size};

use crate::error::{Error, Result};
use crate::math::{Csr, Point};
use crate::mesh::Surface;
use crate::progress::Progress;
use crate::visibility::VisibilityMatrix;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// How to choose the guards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Greedy set cover (fast, within a ln n factor).
    Greedy,
    /// Exact 0-1 ILP after reductions (optimal unless the time limit stops it).
    #[default]
    Ilp,
    /// Hierarchical ILP over simplified boundary levels (paper §3.3); needs geometry.
    Hilp,
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        match s.to_ascii_lowercase().as_str() {
            "greedy" => Ok(Method::Greedy),
            "ilp" => Ok(Method::Ilp),
            "hilp" => Ok(Method::Hilp),
            other => Err(Error::Option(format!(
                "unknown guarding method {other:?} (expected greedy, ilp or hilp)"
            ))),
        }
    }
}

/// What is known about the returned cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The cover size equals a proven lower bound: it is a minimum cover.
    Optimal,
    /// The ILP was stopped by the time limit: the cover is valid, not proven minimal.
    TimeLimit,
    /// The ILP stopped for another reason (e.g. HiGHS gave up): valid, not proven minimal.
    Feasible,
    /// Greedy or HILP cover, valid, not proven minimal (compare with `lower_bound`).
    Heuristic,
}

/// Options of [`guard`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Options {
    pub method: Method,
    /// Wall-clock budget in seconds for the solver phases (`None`: no limit). When it runs
    /// out the best cover found so far is returned with status [`Status::TimeLimit`].
    pub time_limit: Option<f64>,
    /// Which of the paper's reductions to apply before solving.
    pub reduce: ReduceOptions,
    /// Compute the LP lower bound for Greedy and HILP (ILP always has HiGHS's dual bound).
    pub lower_bound: bool,
    /// Drop guards whose vertices are all seen by other guards (Greedy, HILP).
    pub remove_redundant: bool,
    /// Start HiGHS from the best cover found before it runs.
    pub warm_start: bool,
    /// Budget in seconds for the LP lower bound of Greedy and HILP (`None`: the overall
    /// `time_limit` only). Stopped early the bound is still valid, possibly weaker; the cover
    /// never depends on it.
    pub bound_time_limit: Option<f64>,
    /// Swaps of the row-weighting local search tried on a block before its ILP (ILP, HILP;
    /// 0 disables it). A step budget, not a time, so results stay reproducible.
    pub local_search_steps: usize,
    /// HILP hierarchy.
    pub hilp: HilpOptions,
    /// With geometry ([`guard_with_geometry`]): among covers of the size found, move each
    /// guard to the deepest candidate that keeps the cover ([`central::prefer_deep`]), so the
    /// choice does not follow candidate ids (nor where the solid sits).
    pub prefer_deep: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::Ilp,
            time_limit: Some(60.0),
            reduce: ReduceOptions::default(),
            lower_bound: true,
            remove_redundant: true,
            warm_start: true,
            bound_time_limit: Some(2.0),
            local_search_steps: 20_000,
            hilp: HilpOptions::default(),
            prefer_deep: true,
        }
    }
}

/// Wall time of one phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    pub name: String,
    pub seconds: f64,
}

/// One independent block after reduction, and how it was solved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockReport {
    pub size: Size,
    /// Guards chosen in this block.
    pub objective: usize,
    /// Proven lower bound for this block.
    pub lower_bound: usize,
    /// Size of the greedy cover of this block.
    pub greedy: usize,
    /// Size of the MIP start (greedy improved by pair swaps; ILP only, else = `greedy`).
    pub start: usize,
    /// What settled the block (see [`ilp::ExactResult::how`]; `"none"` for greedy).
    pub solver_status: String,
    /// Wall time of the exact steps: LP, local search, support ILP, full MIP (ILP only).
    pub step_seconds: [f64; 4],
    pub seconds: f64,
}

/// The chosen guards and everything known about them. Plain data (serde).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuardSet {
    /// Chosen candidate ids, ascending.
    pub guards: Vec<u32>,
    pub method: Method,
    pub status: Status,
    /// Number of guards (`guards.len()`).
    pub objective: usize,
    /// Proven lower bound on the minimum number of guards.
    pub lower_bound: usize,
    /// LP relaxation value (summed over blocks, plus forced guards), when computed.
    pub lp_bound: Option<f64>,
    /// `(objective - lower_bound) / objective` (0 when optimal).
    pub gap: f64,
    /// Size of the greedy cover computed on the way (the ILP's warm start).
    pub greedy_objective: Option<usize>,
    /// Every full-block MIP that ran accepted the start cover as MIP start (true when none
    /// had to run).
    pub warm_started: bool,
    /// The time limit cut some solver run short.
    pub time_limit_reached: bool,
    /// The LP lower bound (Greedy, HILP) stopped at `bound_time_limit`: still valid, maybe
    /// weaker than the full LP bound.
    pub bound_truncated: bool,
    /// Input size.
    pub n_vertices: usize,
    pub n_candidates: usize,
    pub nnz: usize,
    /// What the reductions did (on the whole matrix for Greedy/ILP; for HILP, on the full
    /// matrix for the lower bound).
    pub reduction: Option<ReductionStats>,
    /// Blocks of the reduced problem and how each was solved (Greedy/ILP).
    pub blocks: Vec<BlockReport>,
    /// HILP levels, coarsest first.
    pub levels: Vec<LevelStats>,
    /// Wall time per phase, in order.
    pub timings: Vec<Phase>,
    /// Total wall time.
    pub seconds: f64,
}

/// Geometry that HILP needs besides the matrix.
#[derive(Clone, Copy, Debug)]
pub struct GuardGeometry<'a> {
    /// The boundary surface; its vertex `v` is row `v` of the matrix.
    pub surface: &'a Surface,
    /// Candidate positions; candidate `c` is column `c` of the matrix.
    pub candidates: &'a [Point],
    /// Neighbours of each candidate (e.g. skeleton edges), one row per candidate. When absent
    /// HILP uses the `hilp.neighbours` nearest candidates.
    pub candidate_graph: Option<&'a Csr>,
}

/// Choose guards for `matrix` with `options.method` (Greedy or ILP; HILP needs geometry: see
/// [`guard_with_geometry`]).
///
/// ```
/// use stardec::{guard, progress::Progress, shapes, visibility};
/// let cube = shapes::cube(1);
/// let candidates = [[0.5, 0.5, 0.5], [0.1, 0.2, 0.3]];
/// let matrix = visibility::compute(&cube, &candidates, &Default::default(), &Progress::hidden());
/// let g = guard::guard(&matrix, &Default::default(), &Progress::hidden()).unwrap();
/// assert_eq!(g.guards.len(), 1); // a cube is convex: any inner point sees all of it
/// ```
pub fn guard(
    matrix: &VisibilityMatrix,
    options: &Options,
    progress: &Progress,
) -> Result<GuardSet> {
    guard_impl(matrix, None, options, progress)
}

/// Choose guards for `matrix` with any method; `geometry` is used by HILP only.
pub fn guard_with_geometry(
    matrix: &VisibilityMatrix,
    geometry: &GuardGeometry,
    options: &Options,
    progress: &Progress,
) -> Result<GuardSet> {
    guard_impl(matrix, Some(geometry), options, progress)
}

/// A valid lower bound on the minimum number of guards of `matrix` (reductions, then the
/// certified LP bound of each block), e.g. to rate a cover found elsewhere.
pub fn lower_bound(matrix: &VisibilityMatrix, options: &Options) -> Result<usize> {
    check_matrix(matrix)?;
    let deadline = options.time_limit.map(|t| Instant::now() + secs(t));
    let out = solve_cover(
        Block::from_matrix(matrix, None),
        Mode::BoundOnly,
        options,
        deadline,
        &Progress::hidden(),
    )?;
    Ok(out.lower_bound)
}

fn secs(t: f64) -> Duration {
    Duration::from_secs_f64(if t.is_finite() { t.max(0.0) } else { 1e9 })
}

/// Structural checks and the feasibility check (every vertex seen by some candidate).
fn check_matrix(m: &VisibilityMatrix) -> Result<()> {
    let bad = |msg: String| Err(Error::invalid("visibility matrix", msg));
    if m.by_candidate.rows() != m.n_candidates || m.by_vertex.rows() != m.n_vertices {
        return bad(format!(
            "{} candidate rows and {} vertex rows for {} candidates and {} vertices",
            m.by_candidate.rows(),
            m.by_vertex.rows(),
            m.n_candidates,
            m.n_vertices
        ));
    }
    if m.by_candidate.nnz() != m.by_vertex.nnz() {
        return bad(format!(
            "the two orientations disagree: {} and {} visible pairs",
            m.by_candidate.nnz(),
            m.by_vertex.nnz()
        ));
    }
    for (what, csr, bound) in [
        ("candidate", &m.by_candidate, m.n_vertices),
        ("vertex", &m.by_vertex, m.n_candidates),
    ] {
        for i in 0..csr.rows() {
            let row = csr.row(i);
            if let Some(w) = row.windows(2).find(|w| w[0] >= w[1]) {
                return bad(format!(
                    "{what} {i}: ids not strictly ascending ({} then {})",
                    w[0], w[1]
                ));
            }
            if let Some(&x) = row.last().filter(|&&x| x as usize >= bound) {
                return bad(format!("{what} {i}: id {x} out of range (< {bound})"));
            }
        }
    }
    let unseen = m.unseen_vertices();
    if let Some(&v) = unseen.first() {
        let err = reduce::unseen_vertex_error(v);
        if unseen.len() == 1 {
            return Err(err);
        }
        return Err(Error::invalid(
            "guarding problem",
            format!(
                "{err} — and {} more unseen vertices, e.g. {:?}",
                unseen.len() - 1,
                &unseen[1..unseen.len().min(6)]
            ),
        ));
    }
    Ok(())
}

/// What [`solve_cover`] computes per block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mode {
    /// Greedy cover, LP bound if `options.lower_bound`.
    Greedy,
    /// ILP warm-started from greedy.
    Exact,
    /// The exact steps without the full-block MIP (HILP levels): greedy + swaps, LP bound,
    /// local search, ILP on the LP support. Deterministic and fast; not always optimal.
    Quick,
    /// LP bound only (the cover is the greedy one).
    BoundOnly,
}

/// Outcome of [`solve_cover`].
#[derive(Clone, Debug, Default)]
pub(crate) struct CoverOutcome {
    /// Candidate ids of the original matrix, ascending.
    pub guards: Vec<u32>,
    pub lower_bound: usize,
    pub lp_bound: Option<f64>,
    pub greedy_objective: usize,
    pub time_limit_reached: bool,
    pub warm_started: bool,
    pub highs_unproven: bool,
    /// The LP bound ran out of its budget somewhere (it is valid, maybe weaker).
    pub bound_truncated: bool,
    pub reduction: ReductionStats,
    pub blocks: Vec<BlockReport>,
    pub phases: Vec<Phase>,
}

fn remaining(deadline: Option<Instant>) -> Option<f64> {
    deadline.map(|d| d.saturating_duration_since(Instant::now()).as_secs_f64())
}

/// Reduce `block`, then cover each independent block as `mode` says.
pub(crate) fn solve_cover(
    block: Block,
    mode: Mode,
    options: &Options,
    deadline: Option<Instant>,
    progress: &Progress,
) -> Result<CoverOutcome> {
    let t = Instant::now();
    let reduced = reduce::reduce(block, &options.reduce)?;
    let mut out = CoverOutcome {
        guards: reduced.forced.clone(),
        lower_bound: reduced.forced.len(),
        greedy_objective: reduced.forced.len(),
        warm_started: true,
        reduction: reduced.stats,
        ..Default::default()
    };
    out.phases.push(Phase {
        name: "reduce".into(),
        seconds: t.elapsed().as_secs_f64(),
    });
    let want_lp = mode == Mode::BoundOnly || (mode == Mode::Greedy && options.lower_bound);
    let mut lp_sum = want_lp.then_some(reduced.forced.len() as f64);
    // The bound's own budget (the cover never depends on it).
    let bound_deadline = options
        .bound_time_limit
        .map(|t| Instant::now() + secs(t))
        .into_iter()
        .chain(deadline)
        .min();
    let (mut t_greedy, mut t_lp, mut t_ilp) = (0.0, 0.0, 0.0);
    let bar = progress.stage("guard blocks", reduced.blocks.len() as u64);
    for b in &reduced.blocks {
        let tb = Instant::now();
        let exactish = matches!(mode, Mode::Exact | Mode::Quick);
        let mut greedy = if options.remove_redundant || exactish {
            greedy::greedy_irredundant(b)
        } else {
            greedy::greedy_cover(&b.cols, b.n_rows())
        }
        .ok_or_else(|| Error::stage("guard", "greedy failed on a feasible block"))?;
        let greedy_len = greedy.len();
        if exactish {
            // A better MIP start: often the optimum itself, which the root LP then proves.
            greedy::improve_by_swaps(b, &mut greedy);
        }
        t_greedy += tb.elapsed().as_secs_f64();
        let mut report = BlockReport {
            size: Size {
                rows: b.n_rows(),
                cols: b.n_cols(),
                nnz: b.nnz(),
            },
            objective: greedy.len(),
            lower_bound: 1,
            greedy: greedy_len,
            start: greedy.len(),
            solver_status: "none".into(),
            step_seconds: [0.0; 4],
            seconds: 0.0,
        };
        let mut chosen = greedy.clone();
        if want_lp {
            let tl = Instant::now();
            if remaining(bound_deadline).is_some_and(|r| r <= 0.0) {
                out.bound_truncated = true;
            } else {
                let lp = ilp::lp_bound(b, remaining(bound_deadline))?;
                out.bound_truncated |= lp.lp_value.is_nan();
                report.lower_bound = lp.integer.min(greedy.len());
                if let Some(s) = lp_sum.as_mut() {
                    *s += lp.certified;
                }
            }
            t_lp += tl.elapsed().as_secs_f64();
        }
        if exactish {
            let ti = Instant::now();
            if greedy.len() <= 1 {
                // A non-empty block needs a guard: one is optimal.
                report.lower_bound = greedy.len();
            } else if remaining(deadline).is_some_and(|r| r <= 0.0) {
                out.time_limit_reached = true;
                out.warm_started = false;
            } else {
                let r = ilp::solve_exact(
                    b,
                    &greedy,
                    remaining(deadline),
                    options.warm_start,
                    options.local_search_steps,
                    mode == Mode::Exact,
                )?;
                out.time_limit_reached |= r.time_limit_reached;
                out.warm_started &= !r.mip_ran || r.warm_started;
                out.highs_unproven |= !r.proven && !r.time_limit_reached;
                report.lower_bound = r.lower_bound;
                report.solver_status = r.how;
                report.step_seconds = r.seconds;
                chosen = r.chosen;
            }
            t_ilp += ti.elapsed().as_secs_f64();
        }
        report.objective = chosen.len();
        report.seconds = tb.elapsed().as_secs_f64();
        out.greedy_objective += greedy_len;
        out.lower_bound += report.lower_bound;
        out.guards.extend(b.global_candidates(&chosen));
        out.blocks.push(report);
        bar.inc(1);
    }
    bar.finish();
    if !matches!(mode, Mode::Exact | Mode::Quick) {
        out.warm_started = false;
    }
    out.lp_bound = lp_sum;
    out.guards.sort_unstable();
    for (name, s) in [("greedy", t_greedy), ("lp", t_lp), ("ilp", t_ilp)] {
        if s > 0.0 || (name == "ilp" && mode == Mode::Exact) || (name == "lp" && want_lp) {
            out.phases.push(Phase {
                name: name.into(),
                seconds: s,
            });
        }
    }
    Ok(out)
}

fn guard_impl(
    matrix: &VisibilityMatrix,
    geometry: Option<&GuardGeometry>,
    options: &Options,
    progress: &Progress,
) -> Result<GuardSet> {
    let t0 = Instant::now();
    if let Some(t) = options.time_limit {
        if t.is_nan() || t < 0.0 {
            return Err(Error::Option(format!(
                "time limit must be a non-negative number of seconds, got {t}"
            )));
        }
    }
    let tc = Instant::now();
    check_matrix(matrix)?;
    let mut timings = vec![Phase {
        name: "check".into(),
        seconds: tc.elapsed().as_secs_f64(),
    }];
    let deadline = options.time_limit.map(|t| t0 + secs(t));
    let mut levels = Vec::new();
    let out = match options.method {
        Method::Greedy | Method::Ilp => {
            let mode = if options.method == Method::Greedy {
                Mode::Greedy
            } else {
                Mode::Exact
            };
            solve_cover(
                Block::from_matrix(matrix, None),
                mode,
                options,
                deadline,
                progress,
            )?
        }
        Method::Hilp => {
            let geometry = geometry.ok_or_else(|| {
                Error::Option(
                    "method hilp needs the boundary surface and candidate positions \
                     (call guard_with_geometry)"
                        .into(),
                )
            })?;
            let h = hilp::hilp(matrix, geometry, options, deadline, progress)?;
            levels = h.levels;
            timings.extend(h.phases);
            let mut out = CoverOutcome {
                guards: h.guards,
                time_limit_reached: h.time_limit_reached,
                ..Default::default()
            };
            out.lower_bound = 1;
            if options.lower_bound {
                let b = solve_cover(
                    Block::from_matrix(matrix, None),
                    Mode::BoundOnly,
                    options,
                    deadline,
                    progress,
                )?;
                out.lower_bound = b.lower_bound;
                out.lp_bound = b.lp_bound;
                out.greedy_objective = b.greedy_objective;
                out.reduction = b.reduction;
                out.time_limit_reached |= b.time_limit_reached;
                out.bound_truncated = b.bound_truncated;
                timings.extend(b.phases.into_iter().map(|p| Phase {
                    name: format!("bound {}", p.name),
                    seconds: p.seconds,
                }));
            }
            out
        }
    };
    let CoverOutcome {
        mut guards,
        lower_bound,
        lp_bound,
        greedy_objective,
        time_limit_reached,
        warm_started,
        highs_unproven,
        bound_truncated,
        reduction,
        blocks,
        phases,
    } = out;
    timings.extend(phases);
    if options.remove_redundant && options.method == Method::Hilp {
        let t = Instant::now();
        greedy::remove_redundant(&matrix.by_candidate, matrix.n_vertices, &mut guards);
        guards.sort_unstable();
        timings.push(Phase {
            name: "redundancy".into(),
            seconds: t.elapsed().as_secs_f64(),
        });
    }
    if let (true, Some(geo)) = (options.prefer_deep, geometry) {
        let t = Instant::now();
        if geo.candidates.len() == matrix.n_candidates {
            let depth = central::depths(geo.surface, geo.candidates);
            central::prefer_deep(&matrix.by_candidate, &matrix.by_vertex, &depth, &mut guards);
        }
        timings.push(Phase {
            name: "deep guards".into(),
            seconds: t.elapsed().as_secs_f64(),
        });
    }
    let t = Instant::now();
    if !matrix.covers(&guards) {
        let mut seen = vec![false; matrix.n_vertices];
        for &g in &guards {
            for &v in matrix.seen_by(g as usize) {
                seen[v as usize] = true;
            }
        }
        let v = seen.iter().position(|&s| !s).unwrap_or(0);
        return Err(Error::stage(
            "guard",
            format!(
                "internal error: the {:?} cover of {} guards misses boundary vertex {v}",
                options.method,
                guards.len()
            ),
        ));
    }
    timings.push(Phase {
        name: "verify".into(),
        seconds: t.elapsed().as_secs_f64(),
    });
    let objective = guards.len();
    let lower_bound = lower_bound.min(objective);
    let status = if objective == lower_bound {
        Status::Optimal
    } else if options.method == Method::Ilp && time_limit_reached {
        Status::TimeLimit
    } else if options.method == Method::Ilp {
        debug_assert!(highs_unproven);
        Status::Feasible
    } else {
        Status::Heuristic
    };
    let gap = if objective == 0 {
        0.0
    } else {
        (objective - lower_bound) as f64 / objective as f64
    };
    Ok(GuardSet {
        guards,
        method: options.method,
        status,
        objective,
        lower_bound,
        lp_bound,
        gap,
        greedy_objective: (options.method != Method::Hilp || options.lower_bound)
            .then_some(greedy_objective),
        warm_started,
        time_limit_reached,
        bound_truncated,
        n_vertices: matrix.n_vertices,
        n_candidates: matrix.n_candidates,
        nnz: matrix.nnz(),
        reduction: Some(reduction)
            .filter(|_| options.method != Method::Hilp || options.lower_bound),
        blocks,
        levels,
        timings,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
