//! Row-weighting local search for smaller covers (after Gao, Weise & Li, "An efficient local
//! search heuristic with row weighting for the unicost set covering problem", EJOR 2015).
//!
//! From a cover of size k, drop one column and search, by single swaps, for a cover of size
//! k − 1; on success record it and drop another column. A swap removes the chosen column whose
//! removal uncovers the least row weight (never the column added in the previous step), then
//! adds, for one uncovered row, the unchosen column seeing it that covers the most uncovered
//! weight. After every swap the weight of each uncovered row grows by one, so rows that stay
//! uncovered attract columns (this is what lets the search leave local minima).
//!
//! Guarantee: the result is a cover no larger than the start (the best cover seen). Ties go to
//! the least recently moved column, then the lowest id, and the uncovered row is drawn by a
//! fixed-seed generator, so the result is deterministic for a given step budget. Cost per
//! swap: O(|column out| + |column in|) plus O(seers) for every row whose coverage changes
//! between 0 and 1, and for every row still uncovered (weight update); O(rows + cols) memory.
//! Hand-written: no maintained Rust crate provides set-cover local search.

use super::block::Block;

/// Search at most `max_steps` swaps for a cover of `block` smaller than `start` (local column
/// ids, a cover); stop early once a cover of size `target` is found. Returns the best cover
/// (sorted).
pub fn local_search(block: &Block, start: &[u32], target: usize, max_steps: usize) -> Vec<u32> {
    let mut best: Vec<u32> = start.to_vec();
    best.sort_unstable();
    if best.len() <= target.max(1) || max_steps == 0 || block.n_rows() == 0 {
        return best;
    }
    let mut st = State::new(block, &best);
    let mut rng = 0x5eed_1234_abcd_ef01u64;
    let mut next = move || {
        rng = rng.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    // Start the search one below the start cover.
    st.remove_best(u32::MAX);
    let mut tabu = u32::MAX;
    for step in 1..=max_steps as u64 {
        st.clock = step;
        if st.uncovered.is_empty() {
            best = st.chosen();
            if best.len() <= target.max(1) {
                break;
            }
            st.remove_best(u32::MAX);
            tabu = u32::MAX;
            continue;
        }
        st.remove_best(tabu);
        let r = st.uncovered[(next() % st.uncovered.len() as u64) as usize];
        let c_in = block
            .rows
            .row(r as usize)
            .iter()
            .copied()
            .filter(|&c| !st.in_s[c as usize])
            .max_by_key(|&c| {
                (
                    st.score[c as usize],
                    std::cmp::Reverse((st.moved[c as usize], c)),
                )
            });
        let Some(c_in) = c_in else {
            break; // cannot happen: the row is seen by some column, none chosen
        };
        st.add(c_in);
        tabu = c_in;
        // Raise the weight of every row still uncovered.
        for i in 0..st.uncovered.len() {
            let r = st.uncovered[i];
            st.weight[r as usize] += 1;
            for &c in block.rows.row(r as usize) {
                st.score[c as usize] += 1;
            }
        }
    }
    if st.uncovered.is_empty() && st.size < best.len() {
        best = st.chosen();
    }
    best
}

struct State<'a> {
    b: &'a Block,
    in_s: Vec<bool>,
    size: usize,
    /// Chosen columns seeing each row.
    cov: Vec<u32>,
    /// Sum of the ids of the chosen columns seeing each row (the id itself when `cov == 1`).
    id_sum: Vec<u64>,
    weight: Vec<i64>,
    /// Chosen: −(weight only it covers); unchosen: +(uncovered weight it would cover).
    score: Vec<i64>,
    /// Step at which the column last entered or left the solution.
    moved: Vec<u64>,
    uncovered: Vec<u32>,
    /// Position of each row in `uncovered`, or `u32::MAX`.
    pos: Vec<u32>,
    clock: u64,
}

impl<'a> State<'a> {
    fn new(b: &'a Block, start: &[u32]) -> Self {
        let (nr, nc) = (b.n_rows(), b.n_cols());
        let mut st = State {
            b,
            in_s: vec![false; nc],
            size: 0,
            cov: vec![0; nr],
            id_sum: vec![0; nr],
            weight: vec![1; nr],
            score: vec![0; nc],
            moved: vec![0; nc],
            uncovered: Vec::new(),
            pos: vec![u32::MAX; nr],
            clock: 0,
        };
        for &c in start {
            st.in_s[c as usize] = true;
            st.size += 1;
            for &r in b.cols.row(c as usize) {
                st.cov[r as usize] += 1;
                st.id_sum[r as usize] += c as u64;
            }
        }
        for r in 0..nr {
            if st.cov[r] == 0 {
                st.push_uncovered(r as u32);
            }
        }
        for c in 0..nc {
            st.score[c] = st.fresh_score(c as u32);
        }
        st
    }

    fn fresh_score(&self, c: u32) -> i64 {
        let rows = self.b.cols.row(c as usize);
        if self.in_s[c as usize] {
            -rows
                .iter()
                .filter(|&&r| self.cov[r as usize] == 1)
                .map(|&r| self.weight[r as usize])
                .sum::<i64>()
        } else {
            rows.iter()
                .filter(|&&r| self.cov[r as usize] == 0)
                .map(|&r| self.weight[r as usize])
                .sum()
        }
    }

    fn push_uncovered(&mut self, r: u32) {
        self.pos[r as usize] = self.uncovered.len() as u32;
        self.uncovered.push(r);
    }

    fn pop_uncovered(&mut self, r: u32) {
        let p = self.pos[r as usize] as usize;
        let last = self.uncovered.len() - 1;
        self.uncovered.swap(p, last);
        let moved = self.uncovered[p];
        self.pos[moved as usize] = p as u32;
        self.uncovered.pop();
        self.pos[r as usize] = u32::MAX;
    }

    fn chosen(&self) -> Vec<u32> {
        (0..self.in_s.len() as u32)
            .filter(|&c| self.in_s[c as usize])
            .collect()
    }

    /// Remove the chosen column (other than `tabu`) with the highest score.
    fn remove_best(&mut self, tabu: u32) {
        let c = (0..self.in_s.len() as u32)
            .filter(|&c| self.in_s[c as usize] && c != tabu)
            .max_by_key(|&c| {
                (
                    self.score[c as usize],
                    std::cmp::Reverse((self.moved[c as usize], c)),
                )
            });
        if let Some(c) = c {
            self.remove(c);
        }
    }

    fn add(&mut self, c: u32) {
        let b = self.b;
        self.in_s[c as usize] = true;
        self.size += 1;
        self.moved[c as usize] = self.clock;
        for &r in b.cols.row(c as usize) {
            let ru = r as usize;
            self.cov[ru] += 1;
            self.id_sum[ru] += c as u64;
            match self.cov[ru] {
                1 => {
                    self.pop_uncovered(r);
                    let w = self.weight[ru];
                    for &o in b.rows.row(ru) {
                        if o != c {
                            self.score[o as usize] -= w;
                        }
                    }
                }
                2 => {
                    let other = (self.id_sum[ru] - c as u64) as usize;
                    self.score[other] += self.weight[ru];
                }
                _ => {}
            }
        }
        self.score[c as usize] = self.fresh_score(c);
    }

    fn remove(&mut self, c: u32) {
        let b = self.b;
        self.in_s[c as usize] = false;
        self.size -= 1;
        self.moved[c as usize] = self.clock;
        for &r in b.cols.row(c as usize) {
            let ru = r as usize;
            self.cov[ru] -= 1;
            self.id_sum[ru] -= c as u64;
            match self.cov[ru] {
                0 => {
                    self.push_uncovered(r);
                    let w = self.weight[ru];
                    for &o in b.rows.row(ru) {
                        if o != c {
                            self.score[o as usize] += w;
                        }
                    }
                }
                1 => {
                    let other = self.id_sum[ru] as usize;
                    self.score[other] -= self.weight[ru];
                }
                _ => {}
            }
        }
        self.score[c as usize] = self.fresh_score(c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scores kept incrementally equal scores recomputed from scratch.
    #[test]
    fn incremental_scores_match_recomputation() {
        let b = Block::from_cols(
            8,
            &[
                vec![0u32, 1, 2],
                vec![2, 3, 4],
                vec![4, 5, 6, 7],
                vec![0, 7],
                vec![1, 3, 5],
                vec![6],
            ],
        );
        let mut st = State::new(&b, &[0, 1, 2]);
        let ops: [(bool, u32); 8] = [
            (false, 1),
            (true, 4),
            (false, 0),
            (true, 3),
            (true, 5),
            (false, 2),
            (true, 1),
            (false, 4),
        ];
        for (i, &(add, c)) in ops.iter().enumerate() {
            st.clock = i as u64 + 1;
            if add {
                st.add(c);
            } else {
                st.remove(c);
            }
            for u in &st.uncovered.clone() {
                st.weight[*u as usize] += 1;
                for &c in b.rows.row(*u as usize) {
                    st.score[c as usize] += 1;
                }
            }
            for c in 0..b.n_cols() as u32 {
                assert_eq!(st.score[c as usize], st.fresh_score(c), "op {i} col {c}");
            }
            let unc: Vec<u32> = (0..8).filter(|&r| st.cov[r as usize] == 0).collect();
            let mut got = st.uncovered.clone();
            got.sort_unstable();
            assert_eq!(got, unc);
        }
    }

    #[test]
    fn finds_the_two_cover_hidden_behind_a_bad_start() {
        // Rows 0..6; columns 3 and 4 cover everything; the start {0,1,2} is irredundant.
        let b = Block::from_cols(
            6,
            &[
                vec![0u32, 1],
                vec![2, 3],
                vec![4, 5],
                vec![0, 2, 4],
                vec![1, 3, 5],
            ],
        );
        let start = [0u32, 1, 2];
        assert!(b.covers(&start));
        let c = local_search(&b, &start, 1, 1000);
        assert_eq!(c, vec![3, 4]);
        assert!(b.covers(&c));
    }
}
