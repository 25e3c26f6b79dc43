//! Greedy set cover (paper §3.2) with a lazy priority queue, and redundancy elimination.
//!
//! [`greedy_cover`] repeatedly takes the candidate that sees the most still-unguarded vertices;
//! ties go to the lowest candidate id, so the result is deterministic. Gains only decrease, so
//! a candidate popped from the max-heap whose recomputed gain still equals its key is the true
//! maximum (lazy evaluation); otherwise it is pushed back with its new gain.
//! [`remove_redundant`] then drops, in reverse selection order, every chosen candidate whose
//! vertices are all seen by other chosen candidates.
//!
//! Guarantee: an H(max row)-approximation (≤ (1 + ln n) · optimum) that covers every row that
//! any column covers. Cost: O(nnz · log(cols)) time in the worst case (each re-evaluation scans
//! one column), typically close to O(nnz); O(rows + cols) extra memory. Redundancy elimination
//! is O(nnz of the chosen columns).

use super::block::Block;
use crate::math::Csr;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Greedy cover of rows `0..n_rows` by the columns `cols` (per column, the rows it sees), as
/// column ids in selection order. `None` when some row is seen by no column.
pub fn greedy_cover(cols: &Csr, n_rows: usize) -> Option<Vec<u32>> {
    let mut covered = vec![false; n_rows];
    let mut left = n_rows;
    let mut heap: BinaryHeap<(u32, Reverse<u32>)> = (0..cols.rows())
        .map(|c| (cols.row(c).len() as u32, Reverse(c as u32)))
        .filter(|&(g, _)| g > 0)
        .collect();
    let mut chosen = Vec::new();
    while left > 0 {
        let (key, Reverse(c)) = heap.pop()?;
        let rows = cols.row(c as usize);
        let gain = rows.iter().filter(|&&r| !covered[r as usize]).count() as u32;
        if gain == key {
            for &r in rows {
                covered[r as usize] = true;
            }
            left -= gain as usize;
            chosen.push(c);
        } else if gain > 0 {
            heap.push((gain, Reverse(c)));
        }
    }
    Some(chosen)
}

/// Drop chosen columns whose rows are all seen by another chosen column, visiting them from
/// the last chosen to the first. Returns how many were dropped; `chosen` keeps its order
/// otherwise. Rows no chosen column sees stay unseen.
pub fn remove_redundant(cols: &Csr, n_rows: usize, chosen: &mut Vec<u32>) -> usize {
    let mut count = vec![0u32; n_rows];
    for &c in chosen.iter() {
        for &r in cols.row(c as usize) {
            count[r as usize] += 1;
        }
    }
    let mut keep = vec![true; chosen.len()];
    for i in (0..chosen.len()).rev() {
        let rows = cols.row(chosen[i] as usize);
        if rows.iter().all(|&r| count[r as usize] >= 2) {
            keep[i] = false;
            for &r in rows {
                count[r as usize] -= 1;
            }
        }
    }
    let before = chosen.len();
    let mut i = 0;
    chosen.retain(|_| {
        i += 1;
        keep[i - 1]
    });
    before - chosen.len()
}

/// Greedy cover followed by redundancy elimination, as sorted local column ids.
pub fn greedy_irredundant(block: &Block) -> Option<Vec<u32>> {
    let mut chosen = greedy_cover(&block.cols, block.n_rows())?;
    remove_redundant(&block.cols, block.n_rows(), &mut chosen);
    chosen.sort_unstable();
    Some(chosen)
}

/// Local search on a cover of `block` (local column ids): while some pair of chosen columns
/// can be replaced by one column that sees every row only that pair covers, do it (first
/// pair in ascending order, lowest replacing column). Returns the number of replacements;
/// `chosen` stays a cover and comes back sorted.
///
/// Cost per pass: O(k² · (r + |U| · s · log s)) for k chosen columns of r rows each, U the
/// rows private to the pair and s the seers of U's rarest row; at most k passes.
pub fn improve_by_swaps(block: &Block, chosen: &mut Vec<u32>) -> usize {
    chosen.sort_unstable();
    let mut count = vec![0u32; block.n_rows()];
    for &c in chosen.iter() {
        for &r in block.cols.row(c as usize) {
            count[r as usize] += 1;
        }
    }
    let in_col = |c: u32, r: u32| block.cols.row(c as usize).binary_search(&r).is_ok();
    let mut swaps = 0;
    let mut private: Vec<u32> = Vec::new();
    'pass: loop {
        let k = chosen.len();
        for i in 0..k {
            for j in i + 1..k {
                let (a, b) = (chosen[i], chosen[j]);
                // Rows that only a and/or b cover.
                private.clear();
                for &r in block.cols.row(a as usize) {
                    let own = 1 + in_col(b, r) as u32;
                    if count[r as usize] == own {
                        private.push(r);
                    }
                }
                for &r in block.cols.row(b as usize) {
                    if count[r as usize] == 1 {
                        private.push(r);
                    }
                }
                let Some(&rare) = private
                    .iter()
                    .min_by_key(|&&r| (block.rows.row(r as usize).len(), r))
                else {
                    continue;
                };
                let replacement = block.rows.row(rare as usize).iter().copied().find(|&c| {
                    c != a
                        && c != b
                        && private
                            .iter()
                            .all(|&r| block.rows.row(r as usize).binary_search(&c).is_ok())
                });
                if let Some(c) = replacement {
                    for &r in block.cols.row(a as usize) {
                        count[r as usize] -= 1;
                    }
                    for &r in block.cols.row(b as usize) {
                        count[r as usize] -= 1;
                    }
                    let dup = chosen.contains(&c);
                    if !dup {
                        for &r in block.cols.row(c as usize) {
                            count[r as usize] += 1;
                        }
                    }
                    chosen.retain(|&x| x != a && x != b);
                    if !dup {
                        chosen.push(c);
                    }
                    chosen.sort_unstable();
                    swaps += 1;
                    continue 'pass;
                }
            }
        }
        break;
    }
    swaps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_largest_first_and_breaks_ties_by_lowest_id() {
        // Columns 1 and 2 both see 3 rows; 1 wins the tie. Then column 3 finishes.
        let b = Block::from_cols(5, &[vec![0u32], vec![0, 1, 2], vec![2, 3, 4], vec![3, 4]]);
        assert_eq!(greedy_cover(&b.cols, b.n_rows()), Some(vec![1, 2]));
        let b = Block::from_cols(4, &[vec![2u32, 3], vec![0, 1]]);
        assert_eq!(greedy_cover(&b.cols, b.n_rows()), Some(vec![0, 1]));
    }

    #[test]
    fn lazy_queue_recomputes_stale_gains() {
        // Column 0 (4 rows) first; column 1's key 3 is stale (2 of its rows now covered),
        // so column 2 (3 fresh rows) must be taken next.
        let b = Block::from_cols(
            9,
            &[
                vec![0u32, 1, 2, 3],
                vec![0, 1, 4],
                vec![5, 6, 7],
                vec![4, 8],
            ],
        );
        assert_eq!(greedy_cover(&b.cols, b.n_rows()), Some(vec![0, 2, 3]));
    }

    #[test]
    fn classic_bad_case_is_repaired_by_redundancy_elimination() {
        // Greedy takes the big middle column, then needs both halves, after which the middle
        // column is redundant.
        let b = Block::from_cols(6, &[vec![0u32, 1, 2], vec![3, 4, 5], vec![0, 1, 3, 4]]);
        let mut c = greedy_cover(&b.cols, b.n_rows()).unwrap();
        assert_eq!(c, vec![2, 0, 1]);
        assert_eq!(remove_redundant(&b.cols, b.n_rows(), &mut c), 1);
        assert_eq!(c, vec![0, 1]);
        assert!(b.covers(&c));
    }

    #[test]
    fn pair_replaced_by_one_column() {
        // {0,1} and {2,3} (irredundant) are replaced by column 2, which sees rows 0..4; the
        // rows only column 3 covers keep it.
        let b = Block::from_cols(
            6,
            &[vec![0u32, 1, 4], vec![2, 3], vec![0, 1, 2, 3], vec![4, 5]],
        );
        let mut c = vec![0, 1, 3];
        assert!(b.covers(&c));
        assert_eq!(improve_by_swaps(&b, &mut c), 1);
        assert_eq!(c, vec![2, 3]);
        assert!(b.covers(&c));
        assert_eq!(improve_by_swaps(&b, &mut c), 0);
    }

    #[test]
    fn swaps_keep_a_cover_on_random_blocks() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as u32
        };
        for _ in 0..200 {
            let (nr, nc) = (5 + next() % 40, 3 + next() % 20);
            let mut cols: Vec<Vec<u32>> = (0..nc)
                .map(|_| (0..nr).filter(|_| next() % 4 == 0).collect())
                .collect();
            for r in 0..nr {
                let c = (next() % nc) as usize;
                if !cols[c].contains(&r) {
                    cols[c].push(r);
                    cols[c].sort_unstable();
                }
            }
            let b = Block::from_cols(nr as usize, &cols);
            let mut c = greedy_irredundant(&b).unwrap();
            let before = c.len();
            let swaps = improve_by_swaps(&b, &mut c);
            assert!(b.covers(&c));
            assert_eq!(c.len(), before - swaps);
            assert!(c.windows(2).all(|w| w[0] < w[1]));
        }
    }

    #[test]
    fn uncoverable_row_gives_none() {
        let b = Block::from_cols(3, &[vec![0u32, 1]]);
        assert_eq!(greedy_cover(&b.cols, b.n_rows()), None);
    }
}
