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
//! candidate reaches most of the mesh, is the slowest). It is off by default for its cost in
//! time and memory (the cover's matrix): on the demo's torus-cone (188k tets) 2000
//! candidates took the decomposition from 6.9 s and 257 MiB to 23.5 s and 1.3 GiB.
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
    /// Chosen candidate indices (ascending): `0..inputs` are the input guards, `inputs + i`
    /// is `pool[i]`.
    pub chosen: Vec<usize>,
    /// The pool candidates (the input guards are the caller's).
    pub pool: Vec<Candidate>,
    /// Number of candidates, input guards included.
    pub candidates: usize,
    /// Proven lower bound on the cover size (= `chosen.len()` when optimal).
    pub lower_bound: usize,
    pub status: Status,
    /// Tets in no candidate's reach (they are left to later rounds).
    pub uncoverable: usize,
}

/// Choose seeds covering the reaches (see the module doc). `input_reaches`: the input
/// guards' reaches (ascending tet ids, already known from their DAGs); `pool`: how many tets
/// of `region` (the whole mesh) give a candidate. `None` when nothing is coverable.
pub(crate) fn cover(
    ctx: &Context,
    region: &Region,
    input_reaches: &[Vec<u32>],
    pool: usize,
    rule: Rule,
    strict: bool,
) -> Result<Option<SeedCover>> {
    let pool_points: Vec<Candidate> = super::leftovers::spread(region.tets, pool)
        .into_iter()
        .filter_map(|t| {
            super::leftovers::interior_point(ctx.mesh, t as usize).map(|p| Candidate {
                point: p,
                roots: vec![t],
            })
        })
        .collect();
    // Rows: the tets, merged when they have the same candidates — by partition refinement in
    // candidate order (a tet's class is the set of candidates reaching it so far), so memory
    // stays O(tets + distinct rows' entries) and only `CHUNK` reaches are held at a time.
    let mut classes = Classes::new(ctx.mesh.tets.len());
    for (c, r) in input_reaches.iter().enumerate() {
        classes.refine(c as u32, r);
    }
    let first_pool = input_reaches.len();
    let n_candidates = first_pool + pool_points.len();
    for (i, chunk) in pool_points.chunks(CHUNK).enumerate() {
        let rs: Vec<Vec<u32>> = chunk
            .par_iter()
            .map(|c| dependency::reach(ctx, region, &c.point, &c.roots, rule, strict))
            .collect();
        for (j, r) in rs.iter().enumerate() {
            classes.refine((first_pool + i * CHUNK + j) as u32, r);
        }
    }
    let uncoverable = region
        .tets
        .iter()
        .filter(|&&t| classes.lists[classes.class_of[t as usize] as usize].is_empty())
        .count();
    let mut used = vec![false; classes.lists.len()];
    for &t in region.tets {
        used[classes.class_of[t as usize] as usize] = true;
    }
    let mut rows: Vec<&Vec<u32>> = classes
        .lists
        .iter()
        .zip(&used)
        .filter(|(l, &u)| u && !l.is_empty())
        .map(|(l, _)| l)
        .collect();
    if rows.is_empty() {
        return Ok(None);
    }
    rows.sort_unstable();
    rows.dedup();
    let mut cols: Vec<Vec<u32>> = vec![Vec::new(); n_candidates];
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
        pool: pool_points,
        candidates: n_candidates,
        lower_bound: gs.lower_bound,
        status: gs.status,
        uncoverable,
    }))
}

/// Seconds the cover's 0/1 program may take (then the best cover so far is used).
const TIME_LIMIT: f64 = 20.0;

/// Pool reaches computed (in parallel) and held at a time.
const CHUNK: usize = 64;

/// Tets grouped by the candidates that reach them (partition refinement).
struct Classes {
    /// Tet → its class.
    class_of: Vec<u32>,
    /// Class → its candidates, ascending (class 0: none). A class can end with no tets.
    lists: Vec<Vec<u32>>,
    /// Class → its number of tets.
    size: Vec<usize>,
    /// Class → tets of the current reach in it, for candidate `stamp[class]`.
    hits: Vec<usize>,
    stamp: Vec<u32>,
    /// Class → the class its reached tets move to (itself when all of them are reached).
    split_to: Vec<u32>,
}

impl Classes {
    fn new(n: usize) -> Classes {
        Classes {
            class_of: vec![0; n],
            lists: vec![Vec::new()],
            size: vec![n],
            hits: vec![0],
            stamp: vec![u32::MAX],
            split_to: vec![0],
        }
    }

    /// Candidate `c` (larger than every earlier one) reaches the tets `reach` (distinct).
    fn refine(&mut self, c: u32, reach: &[u32]) {
        for &t in reach {
            let k = self.class_of[t as usize] as usize;
            if self.stamp[k] != c {
                self.stamp[k] = c;
                self.hits[k] = 0;
            }
            self.hits[k] += 1;
        }
        for &t in reach {
            let k = self.class_of[t as usize] as usize;
            if self.hits[k] == self.size[k] {
                // The whole class is reached: it keeps its tets and gains `c`, once.
                if self.lists[k].last() != Some(&c) {
                    self.lists[k].push(c);
                }
                continue;
            }
            if self.hits[k] != usize::MAX - 1 {
                // First reached tet of a class that splits: open the new class.
                let mut l = self.lists[k].clone();
                l.push(c);
                self.split_to[k] = self.lists.len() as u32;
                self.lists.push(l);
                self.size.push(0);
                self.hits.push(0);
                self.stamp.push(u32::MAX);
                self.split_to.push(0);
                self.size[k] -= self.hits[k];
                self.hits[k] = usize::MAX - 1;
            }
            let k2 = self.split_to[k];
            self.size[k2 as usize] += 1;
            self.class_of[t as usize] = k2;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The refinement's classes are exactly the distinct non-empty candidate lists of the
    /// tets (what a per-tet list would give), each tet in the class of its own list, on
    /// pseudo-random reaches (some covering everything, some nothing, some one tet).
    #[test]
    fn refinement_classes_are_the_distinct_candidate_lists() {
        let n = 60usize;
        let mut x = 12345u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut reaches: Vec<Vec<u32>> = (0..40)
            .map(|c| match c % 10 {
                0 => (0..n as u32).collect(),
                1 => Vec::new(),
                2 => vec![(c * 7 % n) as u32],
                _ => (0..n as u32).filter(|_| next() % 3 == 0).collect(),
            })
            .collect();
        reaches.push((0..n as u32).filter(|t| t % 2 == 0).collect());
        let mut classes = Classes::new(n);
        let mut by_tet: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (c, r) in reaches.iter().enumerate() {
            classes.refine(c as u32, r);
            for &t in r {
                by_tet[t as usize].push(c as u32);
            }
        }
        for t in 0..n {
            assert_eq!(
                classes.lists[classes.class_of[t] as usize], by_tet[t],
                "tet {t}"
            );
        }
        let mut want: Vec<&Vec<u32>> = by_tet.iter().collect();
        want.sort_unstable();
        want.dedup();
        let mut got: Vec<&Vec<u32>> = (0..n)
            .map(|t| &classes.lists[classes.class_of[t] as usize])
            .collect();
        got.sort_unstable();
        got.dedup();
        assert_eq!(got, want);
        // Distinct lists are distinct classes, and class sizes count their tets.
        let mut ids: Vec<u32> = classes.class_of.clone();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), want.len());
        for &k in &ids {
            let tets = classes.class_of.iter().filter(|&&c| c == k).count();
            assert_eq!(classes.size[k as usize], tets);
        }
    }
}
