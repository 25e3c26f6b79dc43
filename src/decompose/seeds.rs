//! Seeding by an exact cover of the tets (beyond the paper): which guards the first growth
//! starts from.
//!
//! The paper seeds the growth with the guards of the boundary (paper §3), which see every
//! boundary *vertex*. But a guard can only take the tets of its *reach*: the largest
//! face-connected union of tets around it that is star-shaped w.r.t. it (its alive set under
//! the face rule, `dependency`). A tet is in a guard's reach only if every tet on the way to
//! it is, and that closure fans out far wider than the segments from the guard: on
//! rocker-arm.obj 9,760 of the 9,778 tets that no input guard can reach have all four
//! vertices visible from one of them (their closures, a median of 23 tet steps deep, meet a
//! back-facing boundary face). So boundary guards leave 5–40 % of the tets to new guards.
//!
//! [`cover`] chooses the seeds for the tets instead: candidates are the input guards and
//! interior points of `pool` tets spread evenly over the mesh (index order; each point
//! strictly inside its tet, tested exactly); each candidate's row is its reach (computed
//! exactly by the growth's own rule); the fewest candidates whose reaches cover every
//! coverable tet are found by the guarding stage's exact set cover (reductions, then the 0/1
//! program in HiGHS, [`crate::guard`]), with tets that have the same candidates merged into
//! one row first. Since every strictly certified part lies in the reach of its guard (each of
//! its tets' entry faces leads to another of its tets), the cover size is a lower bound on
//! the number of parts of any decomposition of the coverable tets whose guards are among the
//! candidates ([`SeedCover::lower_bound`]). One caveat: the flood leaves tets in a
//! depth-order cycle seen from a candidate out of its reach (conservative for the growth;
//! Delaunay meshes have no such cycles, refined ones can), and a part may contain such a
//! cycle, so on those meshes the bound is only indicative.
//!
//! Measured with 2000 candidates on the 8 shared models and the 4 shared tet meshes (input
//! seeds → cover seeds): 319 → 228 parts, every input but cheburashka (20 → 21) better or
//! equal (rocker-arm 19 → 15, bunny 23 → 15, spot 20 → 10, armadillo 83 → 68, homer 40 → 27,
//! cheburashka.msh 31 → 17, fandisk 15 → 1); every cover proven minimum (armadillo 44 seeds
//! for 34 guards, bunny 9 for 6, horse 21 for 17, rocker-arm 7 for 6); the decomposition takes
//! 1.1–3.9× as long, choosing the seeds 2–21 s (recentring gets cheaper from better seeds).
//!
//! Measured with 400 candidates on the 8 shared models and the 4 shared tet meshes (input
//! seeds → cover seeds; `Options::seed_candidates`): the tets the first growth leaves go
//! down on all but spot.node (horse 33,479 → 1,365, cheburashka.msh 28,214 → 361, fandisk
//! 16,653 → 0; spot.node 3,618 → 3,656), fandisk and fandisk.vtk decompose into a single part (15 → 1,
//! 8 → 1), homer 40 → 30, cheburashka.msh 31 → 22, spot 20 → 16. But after recentring and
//! the global rounds the part count is as erratic as elsewhere: cheburashka 20 → 26, horse
//! 26 → 31, rocker-arm.mesh 20 → 27; 319 → 294 parts over the 12 inputs. The covers (all
//! proven minimum): armadillo 50 seeds for 34 input guards, bunny 10 for 6, horse 24 for 17,
//! rocker-arm 9 for 6, fandisk 1 for 2; the 400 reaches took 0.7–11.9 s (fandisk, where each
//! candidate reaches most of the mesh, is the slowest). It is off by default because of its
//! cost.
//!
//! Guarantees: the seeds are points strictly inside the solid (input guards, or strictly
//! inside a tet), and every coverable tet is in the reach of a seed. The cover is minimum
//! for the candidates when [`SeedCover::status`] is `Optimal`. Deterministic: candidates,
//! rows and columns are built in index order; HiGHS is deterministic unless its time limit
//! stops it (then the status says so).
//!
//! Cost: one reach per candidate (the growth's flood without building its graph,
//! `dependency::reach`: O(reach) exact tests each, in parallel; they dominate), a transpose
//! and a sort of the rows (O(nnz log)), and the cover solve, usually well under a second after
//! the row merging. Without the graph the reaches cost about a quarter less (fandisk.vtk
//! 1.49 → 1.20 s for the seeds, homer 4.36 → 3.62 s, on a noisy machine); on fandisk.obj,
//! where every candidate reaches most of its 113k tets, the 400 reaches still take 10.6 s.

use super::dependency::{self, Context, Region, Rule};
use crate::error::Result;
use crate::guard::{self, Status};
use crate::mesh::Point;
use crate::progress::Progress;
use crate::visibility::VisibilityMatrix;
use rayon::prelude::*;

/// A seed candidate: a point and the tets its growth starts from (its one-ring, or the tet
/// strictly containing it).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Candidate {
    pub point: Point,
    pub roots: Vec<u32>,
}

/// The chosen seeds and what is known about them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SeedCover {
    /// Chosen candidate indices (ascending): `0..inputs` are the input guards.
    pub chosen: Vec<usize>,
    /// Every candidate, inputs first.
    pub candidates: Vec<Candidate>,
    /// Proven lower bound on the cover size (= `chosen.len()` when optimal).
    pub lower_bound: usize,
    pub status: Status,
    /// Tets in no candidate's reach (they are left to later rounds).
    pub uncoverable: usize,
}

/// Choose seeds covering the reaches (see the module doc). `inputs`: the input guards with
/// their reaches (ascending tet ids, already known from their DAGs); `pool`: how many tets
/// of `region` (the whole mesh) give a candidate. `None` when nothing is coverable.
pub(crate) fn cover(
    ctx: &Context,
    region: &Region,
    inputs: Vec<(Candidate, Vec<u32>)>,
    pool: usize,
    rule: Rule,
    strict: bool,
) -> Result<Option<SeedCover>> {
    let n = region.tets.len();
    let n_inputs = inputs.len();
    let mut candidates: Vec<Candidate> = Vec::with_capacity(n_inputs + pool);
    let mut reaches: Vec<Vec<u32>> = Vec::with_capacity(n_inputs + pool);
    for (c, r) in inputs {
        candidates.push(c);
        reaches.push(r);
    }
    let pool_points: Vec<Candidate> = (0..pool.min(n))
        .map(|i| region.tets[i * n / pool.min(n).max(1)])
        .collect::<Vec<u32>>()
        .into_iter()
        .filter_map(|t| {
            super::leftovers::interior_point(ctx.mesh, t as usize).map(|p| Candidate {
                point: p,
                roots: vec![t],
            })
        })
        .collect();
    let pool_reaches: Vec<Vec<u32>> = pool_points
        .par_iter()
        .map(|c| dependency::reach(ctx, region, &c.point, &c.roots, rule, strict))
        .collect();
    candidates.extend(pool_points);
    reaches.extend(pool_reaches);
    // Rows: the tets, merged when they have the same candidates.
    let mut by_tet: Vec<Vec<u32>> = vec![Vec::new(); ctx.mesh.tets.len()];
    for (c, r) in reaches.iter().enumerate() {
        for &t in r {
            by_tet[t as usize].push(c as u32);
        }
    }
    let uncoverable = region
        .tets
        .iter()
        .filter(|&&t| by_tet[t as usize].is_empty())
        .count();
    let mut rows: Vec<&Vec<u32>> = by_tet.iter().filter(|r| !r.is_empty()).collect();
    if rows.is_empty() {
        return Ok(None);
    }
    rows.sort_unstable();
    rows.dedup();
    let mut cols: Vec<Vec<u32>> = vec![Vec::new(); candidates.len()];
    for (i, r) in rows.iter().enumerate() {
        for &c in r.iter() {
            cols[c as usize].push(i as u32);
        }
    }
    let matrix = VisibilityMatrix::from_candidate_rows(rows.len(), &cols);
    let opts = guard::Options {
        time_limit: Some(TIME_LIMIT),
        ..guard::Options::default()
    };
    let gs = guard::guard(&matrix, &opts, &Progress::hidden())?;
    let mut chosen: Vec<usize> = gs.guards.iter().map(|&c| c as usize).collect();
    chosen.sort_unstable();
    Ok(Some(SeedCover {
        chosen,
        candidates,
        lower_bound: gs.lower_bound,
        status: gs.status,
        uncoverable,
    }))
}

/// Seconds the cover's 0/1 program may take (then the best cover so far is used).
const TIME_LIMIT: f64 = 20.0;
