//! Hierarchical ILP guarding (paper §3.3).
//!
//! 1. **Levels.** The boundary surface is simplified repeatedly with meshoptimizer's
//!    edge-collapse `simplify` (which keeps original vertex ids): each level is the set of
//!    vertices the simplified index buffer still references. Targets follow the paper —
//!    coarsest ≈ `coarsest` vertices (5k), then +`step` (10k) per level — and each coarser
//!    level is simplified from the next finer one, so levels are nested. The finest level is
//!    every boundary vertex (every matrix row).
//! 2. **Coarsest level.** Reductions, then the exact steps of [`super::ilp::solve_exact`]
//!    short of the full-block MIP (greedy + pair swaps, certified LP bound, local search, ILP
//!    on the LP support) on the matrix restricted to that level's rows (no visibility is
//!    recomputed). Skipping the full MIP keeps HILP fast and deterministic; a level's ILP is
//!    then optimal whenever the LP bound is met, which the level stats show.
//! 3. **Each finer level.** Every guard, in ascending id order, moves to the candidate of its
//!    neighbourhood (itself first, then its neighbours in the candidate graph, or its
//!    `neighbours` nearest candidates when no graph is given) that sees the most level
//!    vertices that no other guard sees (so the covered set never shrinks); a guard that would
//!    add nothing is dropped. The still-unseen level vertices are reduced and covered as in
//!    step 2; the new guards join the set. A final pass drops redundant guards.
//!
//! Guarantee: the last level is every row, so the result covers the whole boundary (it is
//! verified by the caller). Not optimal in general — the caller reports a lower bound next to
//! it. Deterministic (meshoptimizer is deterministic; ties go to the current guard, then the
//! lowest id). Cost: simplification O(F log F) per level; the adjustment O(|G| · k · row) per
//! level; the ILPs are on small residual problems. Nearest-candidate fallback: O(|G| · m) per
//! level for m candidates. Distances only rank neighbours (a heuristic choice, never a
//! geometric decision).

use super::block::Block;
use super::{solve_cover, Mode, Options, Phase};
use crate::error::{Error, Result};
use crate::math::{Csr, Point};
use crate::mesh::Surface;
use crate::progress::Progress;
use crate::visibility::VisibilityMatrix;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Options of the HILP hierarchy.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct HilpOptions {
    /// Target vertex count of the coarsest level.
    pub coarsest: usize,
    /// Vertices added per finer level.
    pub step: usize,
    /// Neighbourhood size when no candidate graph is given (k nearest candidates).
    pub neighbours: usize,
}

impl Default for HilpOptions {
    fn default() -> Self {
        HilpOptions {
            coarsest: 5000,
            step: 10000,
            neighbours: 8,
        }
    }
}

/// What happened at one level of the hierarchy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelStats {
    /// Vertices of this level.
    pub vertices: usize,
    /// Guards carried in from the coarser level.
    pub guards_in: usize,
    /// Of those, how many moved to another candidate.
    pub moved: usize,
    /// Of those, how many were dropped (they would see nothing new).
    pub dropped: usize,
    /// Level vertices left unseen after the adjustment.
    pub uncovered: usize,
    /// Guards added by the ILP on the uncovered vertices.
    pub added: usize,
    /// Proven lower bound of that ILP (so `added - added_lower_bound` is its gap).
    pub added_lower_bound: usize,
    /// Guards after this level.
    pub guards_out: usize,
    pub seconds: f64,
}

/// Result of [`hilp`].
#[derive(Clone, Debug, Default)]
pub(crate) struct HilpOutcome {
    /// Guards in the order they were placed (not sorted; deduplicated).
    pub guards: Vec<u32>,
    pub levels: Vec<LevelStats>,
    pub time_limit_reached: bool,
    pub phases: Vec<Phase>,
}

/// The nested vertex levels of `surface`, coarsest first; the last is `0..n_vertices`.
/// Levels that simplification could not make smaller than the next finer one are skipped.
pub fn levels(
    surface: &Surface,
    n_vertices: usize,
    options: &HilpOptions,
) -> Result<Vec<Vec<u32>>> {
    check_surface(surface, n_vertices)?;
    if options.coarsest == 0 || options.step == 0 {
        return Err(Error::Option(
            "HILP level sizes (coarsest, step) must be positive".into(),
        ));
    }
    let all: Vec<u32> = (0..n_vertices as u32).collect();
    let mut targets = Vec::new();
    let mut t = options.coarsest;
    while t < n_vertices {
        targets.push(t);
        t = t.saturating_add(options.step);
    }
    let positions: Vec<[f32; 3]> = surface
        .positions
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    let mut indices: Vec<u32> = surface.triangles.iter().flatten().copied().collect();
    let mut out = vec![all];
    for &t in targets.iter().rev() {
        // A closed surface has about two triangles per vertex: 6 indices per vertex.
        let target_indices = t.saturating_mul(6).min(indices.len());
        let simplified = meshopt::simplify_decoder(
            &indices,
            &positions,
            target_indices,
            1.0,
            meshopt::SimplifyOptions::None,
            None,
        );
        let mut used: Vec<u32> = simplified.clone();
        used.sort_unstable();
        used.dedup();
        let finer = out.last().map_or(usize::MAX, |l| l.len());
        if used.is_empty() || used.len() >= finer {
            continue;
        }
        out.push(used);
        indices = simplified;
    }
    out.reverse();
    Ok(out)
}

fn check_surface(surface: &Surface, n_vertices: usize) -> Result<()> {
    if surface.positions.len() != n_vertices {
        return Err(Error::invalid(
            "HILP input",
            format!(
                "the boundary surface has {} vertices but the visibility matrix has {} rows",
                surface.positions.len(),
                n_vertices
            ),
        ));
    }
    for (t, tri) in surface.triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= n_vertices) {
            return Err(Error::invalid(
                "HILP input",
                format!("boundary triangle {t} uses vertex {v}, out of range (< {n_vertices})"),
            ));
        }
    }
    Ok(())
}

/// Neighbourhoods of candidates: from the graph, or by distance.
struct Neighbourhood<'a> {
    graph: Option<&'a Csr>,
    positions: &'a [Point],
    k: usize,
}

impl Neighbourhood<'_> {
    /// `c` itself, then its neighbours (graph order, or nearest first with ties by id).
    fn of(&self, c: u32) -> Vec<u32> {
        let mut out = vec![c];
        match self.graph {
            Some(g) => out.extend(g.row(c as usize).iter().copied().filter(|&n| n != c)),
            None => {
                let p = self.positions[c as usize];
                let d2 = |q: &Point| {
                    (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)
                };
                let mut near: Vec<(f64, u32)> = self
                    .positions
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| i as u32 != c)
                    .map(|(i, q)| (d2(q), i as u32))
                    .collect();
                let k = self.k.min(near.len());
                let cmp = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
                if k > 0 && k < near.len() {
                    near.select_nth_unstable_by(k - 1, cmp);
                }
                near.truncate(k);
                near.sort_unstable_by(cmp);
                out.extend(near.iter().map(|x| x.1));
            }
        }
        out
    }
}

fn check_geometry(
    matrix: &VisibilityMatrix,
    candidates: &[Point],
    graph: Option<&Csr>,
) -> Result<()> {
    let m = matrix.n_candidates;
    if candidates.len() != m {
        return Err(Error::invalid(
            "HILP input",
            format!(
                "{} candidate positions for {m} candidates in the visibility matrix",
                candidates.len()
            ),
        ));
    }
    if let Some(g) = graph {
        if g.rows() != m {
            return Err(Error::invalid(
                "HILP input",
                format!(
                    "the candidate graph has {} rows for {m} candidates",
                    g.rows()
                ),
            ));
        }
        for c in 0..m {
            if let Some(&n) = g.row(c).iter().find(|&&n| n as usize >= m) {
                return Err(Error::invalid(
                    "HILP input",
                    format!(
                        "candidate graph: candidate {c} has neighbour {n}, out of range (< {m})"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Run the hierarchy. The matrix must be feasible (checked by the caller).
pub(crate) fn hilp(
    matrix: &VisibilityMatrix,
    geometry: &super::GuardGeometry,
    options: &Options,
    deadline: Option<Instant>,
    progress: &Progress,
) -> Result<HilpOutcome> {
    check_geometry(matrix, geometry.candidates, geometry.candidate_graph)?;
    let t = Instant::now();
    let levels = levels(geometry.surface, matrix.n_vertices, &options.hilp)?;
    let mut out = HilpOutcome {
        phases: vec![Phase {
            name: "hilp levels".into(),
            seconds: t.elapsed().as_secs_f64(),
        }],
        ..Default::default()
    };
    let nb = Neighbourhood {
        graph: geometry.candidate_graph,
        positions: geometry.candidates,
        k: options.hilp.neighbours,
    };
    let n = matrix.n_vertices;
    let mut in_level = vec![false; n];
    let mut count = vec![0u32; n];
    let mut guards: Vec<u32> = Vec::new();
    let (mut t_adjust, mut t_solve) = (0.0, 0.0);
    let bar = progress.stage("hilp levels", levels.len() as u64);
    for level in &levels {
        let tl = Instant::now();
        for &v in level {
            in_level[v as usize] = true;
        }
        // count[v]: guards (placed or still to visit) that see level vertex v.
        count.iter_mut().for_each(|c| *c = 0);
        for &g in &guards {
            for &v in matrix.seen_by(g as usize) {
                count[v as usize] += 1;
            }
        }
        let guards_in = guards.len();
        let (mut moved, mut dropped) = (0, 0);
        let mut placed: Vec<u32> = Vec::with_capacity(guards.len());
        let mut order = guards.clone();
        order.sort_unstable();
        for g in order {
            for &v in matrix.seen_by(g as usize) {
                count[v as usize] -= 1;
            }
            // Level vertices that c would see and no other guard sees.
            let gain = |c: u32| {
                matrix
                    .seen_by(c as usize)
                    .iter()
                    .filter(|&&v| in_level[v as usize] && count[v as usize] == 0)
                    .count()
            };
            let mut best = (0usize, g);
            for c in nb.of(g) {
                let gc = gain(c);
                if gc > best.0 || (gc == best.0 && gc > 0 && c < best.1 && best.1 != g) {
                    best = (gc, c);
                }
            }
            if best.0 == 0 {
                dropped += 1;
                continue;
            }
            if best.1 != g {
                moved += 1;
            }
            for &v in matrix.seen_by(best.1 as usize) {
                count[v as usize] += 1;
            }
            placed.push(best.1);
        }
        t_adjust += tl.elapsed().as_secs_f64();
        let uncovered: Vec<u32> = level
            .iter()
            .copied()
            .filter(|&v| count[v as usize] == 0)
            .collect();
        let (mut added, mut added_lb) = (0, 0);
        if !uncovered.is_empty() {
            let ts = Instant::now();
            let block = Block::from_matrix(matrix, Some(&uncovered));
            let c = solve_cover(block, Mode::Quick, options, deadline, &Progress::hidden())?;
            out.time_limit_reached |= c.time_limit_reached;
            added = c.guards.len();
            added_lb = c.lower_bound;
            placed.extend(c.guards);
            t_solve += ts.elapsed().as_secs_f64();
        }
        guards = placed;
        out.levels.push(LevelStats {
            vertices: level.len(),
            guards_in,
            moved,
            dropped,
            uncovered: uncovered.len(),
            added,
            added_lower_bound: added_lb,
            guards_out: guards.len(),
            seconds: tl.elapsed().as_secs_f64(),
        });
        bar.inc(1);
    }
    bar.finish();
    out.phases.push(Phase {
        name: "hilp adjust".into(),
        seconds: t_adjust,
    });
    out.phases.push(Phase {
        name: "hilp ilp".into(),
        seconds: t_solve,
    });
    out.guards = guards;
    Ok(out)
}
