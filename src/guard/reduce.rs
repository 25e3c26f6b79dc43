//! The paper's four reductions of a set-cover matrix (§3.3 "Reduction"), iterated to a fixpoint.
//!
//! Rows are boundary vertices, columns are candidates; column `c` sees row `r` when the
//! candidate sees the vertex.
//! 1. **Forced candidate**: a row seen by exactly one column forces that column into every
//!    cover; the column and every row it sees are removed.
//! 2. **Dominated candidate**: a column whose rows are a subset of another column's rows is
//!    removed (some optimal cover avoids it). Among equal columns the lowest id is kept; a
//!    column that sees no row is removed.
//! 3. **Dominated vertex**: a row whose columns are a superset of another row's columns is
//!    removed (covering the other row covers it). Among equal rows the lowest id is kept.
//! 4. **Blocks**: the connected components of the bipartite row–column graph are returned as
//!    separate sub-problems.
//!
//! Guarantee: optimum(original) = |forced| + Σ optimum(block), and `forced` plus the union of
//! covers of the blocks is a cover of the original rows. Every step is deterministic (it does
//! not depend on the thread count): a rule removes, all at once, exactly the rows/columns that
//! have a strict dominator or an equal one with a lower id in the current matrix, which is safe
//! because domination is a strict partial order whose minimal (resp. maximal) elements stay.
//!
//! Cost per round: rule 1 is O(nnz); rules 2 and 3 find equal lists by hashing and sorting
//! (O(nnz + n log n)), then test strict inclusion only between plausible pairs: a superset of
//! row `r` must contain `r`'s rarest column, so only the rows of that column are tried (and
//! symmetrically for columns), each test scanning the smaller list against a bitset of the
//! larger one with early exit (binary search instead when the bitsets would exceed 128 MB).
//! Rule 4 is O(nnz). Rounds repeat until no rule changes anything (a handful in practice).
//! Hand-written because no crate offers set-cover presolve; HiGHS's own presolve still runs
//! inside the ILP on what is left.

use super::block::Block;
use crate::error::{Error, Result};
use crate::math::Csr;
use crate::mesh::NONE;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Which reductions to apply (all by default).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReduceOptions {
    /// Rule 1: take candidates that are the only seer of some vertex.
    pub forced: bool,
    /// Rule 2: drop candidates whose seen set is contained in another's.
    pub dominated_candidates: bool,
    /// Rule 3: drop vertices whose seer set contains another vertex's.
    pub dominated_vertices: bool,
    /// Rule 4: split into independent blocks.
    pub blocks: bool,
    /// Stop after this many rounds even if rules still apply.
    pub max_rounds: usize,
}

impl Default for ReduceOptions {
    fn default() -> Self {
        ReduceOptions {
            forced: true,
            dominated_candidates: true,
            dominated_vertices: true,
            blocks: true,
            max_rounds: 1000,
        }
    }
}

impl ReduceOptions {
    /// No reduction at all: one block, the input.
    pub fn none() -> Self {
        ReduceOptions {
            forced: false,
            dominated_candidates: false,
            dominated_vertices: false,
            blocks: false,
            max_rounds: 0,
        }
    }
}

/// The four reduction rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// Rule 1.
    ForcedCandidate,
    /// Rule 2.
    DominatedCandidate,
    /// Rule 3.
    DominatedVertex,
    /// Rule 4.
    Blocks,
}

/// Size of a matrix.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Size {
    pub rows: usize,
    pub cols: usize,
    pub nnz: usize,
}

impl Size {
    fn of(b: &Block) -> Size {
        Size {
            rows: b.n_rows(),
            cols: b.n_cols(),
            nnz: b.nnz(),
        }
    }
}

/// One application of one rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReductionStep {
    /// Round (1-based) of the fixpoint iteration.
    pub round: usize,
    pub rule: Rule,
    /// Matrix size after the step (for [`Rule::Blocks`]: summed over blocks).
    pub after: Size,
    /// Candidates forced by this step (rule 1 only).
    pub forced: usize,
    /// Wall time of the step.
    pub seconds: f64,
}

/// What the reductions did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReductionStats {
    /// Matrix size before any reduction.
    pub initial: Size,
    /// Every rule application, in order.
    pub steps: Vec<ReductionStep>,
    /// Candidates forced in all (rule 1).
    pub forced: usize,
    /// Rounds of the fixpoint iteration.
    pub rounds: usize,
    /// Independent blocks left (rule 4).
    pub blocks: usize,
    /// The largest block (by nonzeros).
    pub largest_block: Size,
    /// Size left, summed over blocks.
    pub after: Size,
    /// Total wall time.
    pub seconds: f64,
}

impl ReductionStats {
    /// Rows, columns and nonzeros removed by `rule` over all rounds.
    pub fn removed_by(&self, rule: Rule) -> Size {
        let mut prev = self.initial;
        let mut total = Size::default();
        for s in &self.steps {
            if s.rule == rule {
                total.rows += prev.rows - s.after.rows;
                total.cols += prev.cols - s.after.cols;
                total.nnz += prev.nnz - s.after.nnz;
            }
            prev = s.after;
        }
        total
    }
}

/// Result of [`reduce`].
#[derive(Clone, Debug, Default)]
pub struct Reduced {
    /// Candidates (ids of the original matrix, ascending) that every cover contains.
    pub forced: Vec<u32>,
    /// Independent sub-problems left to solve (each with ≥ 1 row).
    pub blocks: Vec<Block>,
    pub stats: ReductionStats,
}

/// Apply the enabled rules to `block` until none changes anything, then split into blocks.
/// Fails, naming the vertex, if a row is seen by no column.
pub fn reduce(block: Block, options: &ReduceOptions) -> Result<Reduced> {
    let t0 = Instant::now();
    if let Some(r) = block.first_empty_row() {
        return Err(unseen_vertex_error(block.vertices[r]));
    }
    let mut b = block;
    let mut stats = ReductionStats {
        initial: Size::of(&b),
        ..Default::default()
    };
    let mut forced = Vec::new();
    let mut round = 0;
    while round < options.max_rounds && b.n_rows() > 0 {
        round += 1;
        let mut changed = false;
        if options.forced {
            let t = Instant::now();
            let mut n_forced = 0;
            if let Some((cols, keep_row, keep_col)) = forced_candidates(&b) {
                n_forced = cols.len();
                forced.extend(cols.iter().map(|&c| b.candidates[c as usize]));
                b = b.restrict(&keep_row, &keep_col);
                changed = true;
            }
            stats
                .steps
                .push(step(round, Rule::ForcedCandidate, &b, n_forced, t));
        }
        if options.dominated_vertices && b.n_rows() > 0 {
            let t = Instant::now();
            let keep_row = undominated_rows(&b);
            if keep_row.iter().any(|&k| !k) {
                b = b.restrict(&keep_row, &vec![true; b.n_cols()]);
                changed = true;
            }
            stats
                .steps
                .push(step(round, Rule::DominatedVertex, &b, 0, t));
        }
        if options.dominated_candidates && b.n_rows() > 0 {
            let t = Instant::now();
            let keep_col = undominated_cols(&b);
            if keep_col.iter().any(|&k| !k) {
                b = b.restrict(&vec![true; b.n_rows()], &keep_col);
                changed = true;
            }
            stats
                .steps
                .push(step(round, Rule::DominatedCandidate, &b, 0, t));
        }
        if !changed {
            break;
        }
    }
    stats.rounds = round;
    let blocks = if b.n_rows() == 0 {
        Vec::new()
    } else if options.blocks {
        let t = Instant::now();
        let blocks = split_components(&b);
        let after = Size::of(&b);
        stats.steps.push(ReductionStep {
            round,
            rule: Rule::Blocks,
            after,
            forced: 0,
            seconds: t.elapsed().as_secs_f64(),
        });
        blocks
    } else {
        vec![b]
    };
    forced.sort_unstable();
    stats.forced = forced.len();
    stats.blocks = blocks.len();
    stats.largest_block = blocks
        .iter()
        .map(Size::of)
        .max_by_key(|s| (s.nnz, s.rows, s.cols))
        .unwrap_or_default();
    stats.after = blocks
        .iter()
        .map(Size::of)
        .fold(Size::default(), |a, s| Size {
            rows: a.rows + s.rows,
            cols: a.cols + s.cols,
            nnz: a.nnz + s.nnz,
        });
    stats.seconds = t0.elapsed().as_secs_f64();
    Ok(Reduced {
        forced,
        blocks,
        stats,
    })
}

/// The error for a vertex that no candidate sees.
pub(crate) fn unseen_vertex_error(vertex: u32) -> Error {
    Error::invalid(
        "guarding problem",
        format!(
            "boundary vertex {vertex} is seen by no candidate, so no set of guards can see the \
             whole boundary (add candidates near it or check the visibility input)"
        ),
    )
}

fn step(round: usize, rule: Rule, b: &Block, forced: usize, t: Instant) -> ReductionStep {
    ReductionStep {
        round,
        rule,
        after: Size::of(b),
        forced,
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// Rule 1: the forced columns (local, ascending) and the rows/columns to keep, or `None` when
/// no row has a single seer. Columns left without rows are dropped too.
fn forced_candidates(b: &Block) -> Option<(Vec<u32>, Vec<bool>, Vec<bool>)> {
    let mut is_forced = vec![false; b.n_cols()];
    let mut any = false;
    for r in 0..b.n_rows() {
        if let [c] = b.rows.row(r) {
            is_forced[*c as usize] = true;
            any = true;
        }
    }
    if !any {
        return None;
    }
    let mut keep_row = vec![true; b.n_rows()];
    let mut cols = Vec::new();
    for c in 0..b.n_cols() {
        if is_forced[c] {
            cols.push(c as u32);
            for &r in b.cols.row(c) {
                keep_row[r as usize] = false;
            }
        }
    }
    let keep_col = (0..b.n_cols())
        .map(|c| !is_forced[c] && b.cols.row(c).iter().any(|&r| keep_row[r as usize]))
        .collect();
    Some((cols, keep_row, keep_col))
}

/// Deterministic 64-bit hash of a list (FNV-1a over the words, then a final mix).
fn hash_list(xs: &[u32]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ xs.len() as u64;
    for &x in xs {
        h ^= x as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        h ^= h >> 29;
    }
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^ (h >> 33)
}

/// `dup[i]` is true when list `i` equals a list with a lower index.
fn duplicates(lists: &Csr) -> Vec<bool> {
    let n = lists.rows();
    let keys: Vec<(usize, u64)> = (0..n)
        .into_par_iter()
        .map(|i| (lists.row(i).len(), hash_list(lists.row(i))))
        .collect();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.par_sort_unstable_by_key(|&i| (keys[i as usize], i));
    let mut dup = vec![false; n];
    let mut g = 0;
    while g < n {
        let key = keys[order[g] as usize];
        let mut e = g + 1;
        while e < n && keys[order[e] as usize] == key {
            e += 1;
        }
        if e - g > 1 {
            let mut reps: Vec<u32> = Vec::new();
            for &i in &order[g..e] {
                if reps
                    .iter()
                    .any(|&r| lists.row(r as usize) == lists.row(i as usize))
                {
                    dup[i as usize] = true;
                } else {
                    reps.push(i);
                }
            }
        }
        g = e;
    }
    dup
}

/// Membership test `x ∈ list i` by bitsets when they fit in the memory budget, by binary search
/// otherwise.
struct Membership<'a> {
    lists: &'a Csr,
    words: usize,
    bits: Vec<u64>,
}

/// Bitsets larger than this many 64-bit words (128 MB) are not built.
const BITSET_BUDGET_WORDS: usize = 1 << 24;

impl<'a> Membership<'a> {
    fn new(lists: &'a Csr, universe: usize) -> Self {
        let words = universe.div_ceil(64);
        let n = lists.rows();
        if words.saturating_mul(n) > BITSET_BUDGET_WORDS {
            return Membership {
                lists,
                words: 0,
                bits: Vec::new(),
            };
        }
        let mut bits = vec![0u64; words * n];
        bits.par_chunks_mut(words.max(1))
            .enumerate()
            .for_each(|(i, w)| {
                if i < n {
                    for &x in lists.row(i) {
                        w[(x / 64) as usize] |= 1u64 << (x % 64);
                    }
                }
            });
        Membership { lists, words, bits }
    }

    /// Is every element of `small` in list `i`?
    #[inline]
    fn contains_all(&self, i: usize, small: &[u32]) -> bool {
        if self.words > 0 {
            let w = &self.bits[i * self.words..(i + 1) * self.words];
            small
                .iter()
                .all(|&x| w[(x / 64) as usize] & (1u64 << (x % 64)) != 0)
        } else {
            let big = self.lists.row(i);
            small.iter().all(|x| big.binary_search(x).is_ok())
        }
    }
}

/// Rule 3: rows to keep (false for a row whose column set strictly contains another row's, or
/// equals a row with a lower id).
fn undominated_rows(b: &Block) -> Vec<bool> {
    let dup = duplicates(&b.rows);
    let marked: Vec<AtomicBool> = dup.iter().map(|&d| AtomicBool::new(d)).collect();
    let member = Membership::new(&b.rows, b.n_cols());
    (0..b.n_rows()).into_par_iter().for_each(|r1| {
        if dup[r1] {
            return;
        }
        let seers = b.rows.row(r1);
        // A superset of r1 contains r1's rarest column: only its rows can be supersets.
        let Some(&rare) = seers
            .iter()
            .min_by_key(|&&c| (b.cols.row(c as usize).len(), c))
        else {
            return;
        };
        for &r2 in b.cols.row(rare as usize) {
            let r2 = r2 as usize;
            if r2 == r1 || b.rows.row(r2).len() <= seers.len() || marked[r2].load(Ordering::Relaxed)
            {
                continue;
            }
            if member.contains_all(r2, seers) {
                marked[r2].store(true, Ordering::Relaxed);
            }
        }
    });
    marked.iter().map(|m| !m.load(Ordering::Relaxed)).collect()
}

/// Rule 2: columns to keep (false for a column whose row set is empty, strictly contained in
/// another column's, or equal to a column with a lower id).
fn undominated_cols(b: &Block) -> Vec<bool> {
    let dup = duplicates(&b.cols);
    let member = Membership::new(&b.cols, b.n_rows());
    (0..b.n_cols())
        .into_par_iter()
        .map(|c1| {
            if dup[c1] {
                return false;
            }
            let rows = b.cols.row(c1);
            // A superset of c1 sees c1's row with the fewest seers: only its columns qualify.
            let Some(&rare) = rows
                .iter()
                .min_by_key(|&&r| (b.rows.row(r as usize).len(), r))
            else {
                return false;
            };
            !b.rows.row(rare as usize).iter().any(|&c2| {
                let c2 = c2 as usize;
                c2 != c1 && b.cols.row(c2).len() > rows.len() && member.contains_all(c2, rows)
            })
        })
        .collect()
}

/// Rule 4: connected components of the bipartite graph, numbered by their lowest row, each
/// as its own block (local order preserved).
fn split_components(b: &Block) -> Vec<Block> {
    let (nr, nc) = (b.n_rows(), b.n_cols());
    let mut comp_row = vec![NONE; nr];
    let mut comp_col = vec![NONE; nc];
    let mut n_comp = 0u32;
    let mut stack = Vec::new();
    for r0 in 0..nr {
        if comp_row[r0] != NONE {
            continue;
        }
        comp_row[r0] = n_comp;
        stack.push(r0 as u32);
        while let Some(r) = stack.pop() {
            for &c in b.rows.row(r as usize) {
                if comp_col[c as usize] == NONE {
                    comp_col[c as usize] = n_comp;
                    for &r2 in b.cols.row(c as usize) {
                        if comp_row[r2 as usize] == NONE {
                            comp_row[r2 as usize] = n_comp;
                            stack.push(r2);
                        }
                    }
                }
            }
        }
        n_comp += 1;
    }
    if n_comp == 1 {
        return vec![b.clone()];
    }
    let k = n_comp as usize;
    let mut vertices = vec![Vec::new(); k];
    let mut candidates = vec![Vec::new(); k];
    let mut local_col = vec![0u32; nc];
    for c in 0..nc {
        let p = comp_col[c] as usize;
        if p < k {
            local_col[c] = candidates[p].len() as u32;
            candidates[p].push(b.candidates[c]);
        }
    }
    let mut offsets: Vec<Vec<usize>> = vec![vec![0]; k];
    let mut indices: Vec<Vec<u32>> = vec![Vec::new(); k];
    for r in 0..nr {
        let p = comp_row[r] as usize;
        vertices[p].push(b.vertices[r]);
        indices[p].extend(b.rows.row(r).iter().map(|&c| local_col[c as usize]));
        offsets[p].push(indices[p].len());
    }
    (0..k)
        .map(|p| {
            let rows = Csr {
                offsets: std::mem::take(&mut offsets[p]),
                indices: std::mem::take(&mut indices[p]),
            };
            let cols = rows.transpose(candidates[p].len());
            Block {
                vertices: std::mem::take(&mut vertices[p]),
                candidates: std::mem::take(&mut candidates[p]),
                rows,
                cols,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forced_candidate_removes_what_it_sees() {
        // Row 0 only seen by col 0; col 0 also sees rows 1, 2. Row 3 seen by cols 1, 2.
        let b = Block::from_cols(4, &[vec![0u32, 1, 2], vec![1, 3], vec![2, 3]]);
        let only_forced = ReduceOptions {
            dominated_candidates: false,
            dominated_vertices: false,
            blocks: false,
            ..Default::default()
        };
        let red = reduce(b, &only_forced).unwrap();
        assert_eq!(red.forced, vec![0]);
        assert_eq!(red.blocks.len(), 1);
        assert_eq!(red.blocks[0].vertices, vec![3]);
        assert_eq!(red.blocks[0].candidates, vec![1, 2]);
    }

    #[test]
    fn dominated_candidate_and_equal_candidates() {
        // col 0 ⊂ col 1; cols 2 and 3 equal (keep 2).
        let b = Block::from_cols(
            5,
            &[
                vec![0u32],
                vec![0, 1, 2],
                vec![2, 3, 4],
                vec![2, 3, 4],
                vec![],
            ],
        );
        let keep = undominated_cols(&b);
        assert_eq!(keep, vec![false, true, true, false, false]);
    }

    #[test]
    fn dominated_vertex_and_equal_vertices() {
        // rows: 0 → {0,1}, 1 → {0}, 2 → {0,1,2}, 3 → {2}, 4 → {2}
        let b = Block::from_cols(5, &[vec![0u32, 1, 2], vec![0, 2], vec![2, 3, 4]]);
        let keep = undominated_rows(&b);
        // Row 0 ⊇ row 1, row 2 ⊇ row 1 and row 3; rows 3 and 4 are equal (keep 3).
        assert_eq!(keep, vec![false, true, false, true, false]);
    }

    #[test]
    fn blocks_are_components() {
        let b = Block::from_cols(
            6,
            &[
                vec![0u32, 1],
                vec![1, 2],
                vec![3, 4],
                vec![4, 5],
                vec![0, 2],
            ],
        );
        let parts = split_components(&b);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].vertices, vec![0, 1, 2]);
        assert_eq!(parts[0].candidates, vec![0, 1, 4]);
        assert_eq!(parts[1].vertices, vec![3, 4, 5]);
        assert_eq!(parts[1].candidates, vec![2, 3]);
        assert_eq!(parts[1].cols.row(0), &[0, 1]);
        assert_eq!(parts[1].rows.row(1), &[0, 1]);
    }

    #[test]
    fn membership_by_binary_search_agrees_with_bits() {
        let lists = Csr::from_rows([vec![1u32, 5, 70], vec![2, 3]]);
        let bits = Membership::new(&lists, 100);
        let search = Membership {
            lists: &lists,
            words: 0,
            bits: Vec::new(),
        };
        for small in [&[1u32, 70][..], &[5, 6], &[2], &[]] {
            for i in 0..2 {
                assert_eq!(bits.contains_all(i, small), search.contains_all(i, small));
            }
        }
        assert!(bits.contains_all(0, &[1, 70]));
        assert!(!bits.contains_all(0, &[5, 6]));
    }

    #[test]
    fn unseen_vertex_is_named() {
        let b = Block::from_cols(3, &[vec![0u32, 2]]);
        let e = reduce(b, &ReduceOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("boundary vertex 1 is seen by no candidate"),
            "{e}"
        );
    }
}
