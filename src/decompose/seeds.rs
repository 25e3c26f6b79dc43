//! Seeding by an exact cover of the tets (beyond the paper): which guards the first growth
//! starts from.
//!
//! The paper seeds the growth with the guards of the boundary (paper §3), which see every
//! boundary *vertex*. But a guard can only take the tets of its *reach*: the largest
//! face-connected union of tets around it that is star-shaped w.r.t. it (its alive set under
//! the face rule, `dependency`). A tet is in a guard's reach only if every tet on the way to
//! it is, and that closure fans out far wider than the segments from the guard: nearly every
//! tet that no input guard can reach has all four vertices visible from one of them (its
//! closure, many tet steps deep, meets a back-facing boundary face). So boundary guards leave
//! a sizeable share of the tets to new guards (per input: `benches/RESULTS.md`).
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
//! The candidates' reaches are computed in an order whose every prefix is spread over the
//! mesh, until their tets add up to a work budget (`Options::seed_work` × the mesh's tets): where
//! every candidate reaches most of the solid, fewer candidates are evaluated, so the cost stays
//! a bounded multiple of one growth. Whether the cover's seeds give fewer parts than the input
//! guards depends on the input (the decompose bench measures both, `benches/RESULTS.md`), hence
//! off by default.
//!
//! Guarantees: the seeds are points strictly inside the solid (input guards, or strictly
//! inside a tet), and every coverable tet is in the reach of a seed. The cover is minimum
//! for the candidates when [`SeedCover::status`] is `Optimal`. Deterministic: candidates,
//! rows and columns are built in index order; HiGHS is deterministic unless its time limit
//! stops it (then the status says so).
//!
//! Cost: one reach per evaluated candidate (the growth's flood without building its graph,
//! `dependency::reach`: O(reach) exact tests each, in parallel; they dominate, bounded by the
//! work budget), a partition refinement of the tets by the candidates reaching them (memory
//! O(tets + distinct rows' entries)), and the cover solve, usually well under a second after
//! the row merging.

use super::dependency::{self, Context, Region, Rule};
use super::rounds::Whole;
use super::run::{GuardMeta, Run};
use super::GuardOrigin;
use crate::error::Result;
use crate::guard::{self, Status};
use crate::mesh::{Point, NONE};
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
    work: f64,
    rule: Rule,
    strict: bool,
) -> Result<Option<SeedCover>> {
    let spread = super::leftovers::spread(region.tets, pool);
    let mut pool_points: Vec<Candidate> = prefix_spread_order(spread.len())
        .into_iter()
        .filter_map(|i| {
            let t = spread[i];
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
    // The reaches stop once their tets add up to `work` × the region's tets (checked after
    // each chunk, so the candidates evaluated do not depend on the thread count).
    let budget = work * region.tets.len() as f64;
    let mut spent = 0.0f64;
    let mut evaluated = 0usize;
    for (i, chunk) in pool_points.chunks(CHUNK).enumerate() {
        if spent >= budget {
            break;
        }
        let rs: Vec<Vec<u32>> = chunk
            .par_iter()
            .map(|c| dependency::reach(ctx, region, &c.point, &c.roots, rule, strict))
            .collect();
        for (j, r) in rs.iter().enumerate() {
            classes.refine((first_pool + i * CHUNK + j) as u32, r);
            spent += r.len() as f64;
        }
        evaluated += chunk.len();
    }
    pool_points.truncate(evaluated);
    let n_candidates = first_pool + pool_points.len();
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

/// An order of `0..n` whose every prefix is spread over the range: bit-reversed positions
/// (0, n/2, n/4, 3n/4, …), each index once (`r ↦ ⌊r n / 2^bits⌋` over `r < 2^bits ≥ n`
/// steps by at most 1 from 0 to `n − 1`, so it meets every index).
fn prefix_spread_order(n: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let bits = usize::BITS - (n - 1).leading_zeros();
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for k in 0..(1usize << bits) {
        let r = if bits == 0 {
            0
        } else {
            k.reverse_bits() >> (usize::BITS - bits)
        };
        let i = (r * n) >> bits;
        if !seen[i] {
            seen[i] = true;
            order.push(i);
        }
    }
    order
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

/// Seeding by cover in step 2 of [`decompose`](super::decompose()).
impl Run<'_> {
    /// Replace the seeds of the first growth by the cover of [`cover`]: the input guards it
    /// does not choose keep their metadata but get an empty DAG (they take no part), the pool
    /// candidates it chooses are appended (not inserted yet, like global guards). Nothing
    /// changes when no tet is coverable.
    pub(super) fn seed_by_cover(&mut self, whole: &Whole) -> Result<()> {
        let opts = self.opts;
        let (ctx, region) = (whole.context(&self.ed), whole.region());
        let input_reaches: Vec<Vec<u32>> = self
            .graphs
            .iter()
            .map(|g| {
                let mut reach = g.members.indices.clone();
                reach.sort_unstable();
                reach
            })
            .collect();
        let n_inputs = input_reaches.len();
        let Some(cover) = cover(
            &ctx,
            &region,
            &input_reaches,
            opts.seed_candidates,
            opts.seed_work,
            opts.rule,
            opts.strict,
        )?
        else {
            return Ok(());
        };
        let stats = &mut self.stats;
        stats.seed_candidates = cover.candidates;
        stats.seeds = cover.chosen.len();
        stats.input_seeds = cover.chosen.iter().filter(|&&c| c < n_inputs).count();
        stats.seed_lower_bound = cover.lower_bound;
        stats.seed_cover_optimal = cover.status == Status::Optimal;
        stats.seed_uncoverable_tets = cover.uncoverable;
        let n = region.tets.len();
        for (k, g) in self.graphs.iter_mut().enumerate() {
            if cover.chosen.binary_search(&k).is_err() {
                *g = dependency::Graph::empty(n);
            }
        }
        let fresh: Vec<&Candidate> = cover
            .chosen
            .iter()
            .filter(|&&c| c >= n_inputs)
            .map(|&c| &cover.pool[c - n_inputs])
            .collect();
        let built: Vec<dependency::Graph> = fresh
            .par_iter()
            .map(|c| dependency::build(&ctx, &region, &c.point, &c.roots, opts.rule, opts.strict))
            .collect();
        for (c, g) in fresh.into_iter().zip(built) {
            self.metas
                .push(GuardMeta::new(NONE, c.point, GuardOrigin::Cover));
            self.graphs.push(g);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The refinement's classes are exactly the distinct non-empty candidate lists of the
    /// tets (what a per-tet list would give), each tet in the class of its own list, on
    /// pseudo-random reaches (some covering everything, some nothing, some one tet).
    /// Every index once, and every prefix of 2^k spread: the prefix is `⌊m n / 2^k⌋` for
    /// `m < 2^k`, so `⌈i 2^k / n⌉` takes each value below 2^k once.
    #[test]
    fn prefix_spread_order_is_a_spread_permutation() {
        for n in [0usize, 1, 2, 3, 7, 64, 100, 2000] {
            let o = prefix_spread_order(n);
            let mut sorted = o.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "n = {n}");
            let mut k = 1;
            while 2 * k <= n {
                let mut bins = vec![0usize; k];
                for &i in &o[..k] {
                    bins[(i * k).div_ceil(n)] += 1;
                }
                assert!(
                    bins.iter().all(|&b| b == 1),
                    "n = {n}, prefix {k}: {bins:?}"
                );
                k *= 2;
            }
        }
    }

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
