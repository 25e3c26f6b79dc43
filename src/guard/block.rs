//! A set-cover sub-problem: some boundary vertices (rows) and some candidates (columns) of a
//! [`VisibilityMatrix`], renumbered compactly, stored in both orientations.
//!
//! Every solver of [`crate::guard`] works on a [`Block`]: local ids `0..n_rows()` and
//! `0..n_cols()`, with `vertices` / `candidates` mapping them back to the ids of the original
//! matrix. Guarantee: `rows` and `cols` are transposes of each other and every list is sorted
//! ascending. Cost: building or restricting a block is O(nnz + rows + cols) time and memory.

use crate::math::Csr;
use crate::visibility::VisibilityMatrix;

/// A compact sub-matrix of a visibility matrix.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Block {
    /// Local row → vertex id of the original matrix (ascending).
    pub vertices: Vec<u32>,
    /// Local column → candidate id of the original matrix (ascending).
    pub candidates: Vec<u32>,
    /// Per local row, the local columns that see it (sorted).
    pub rows: Csr,
    /// Per local column, the local rows it sees (sorted).
    pub cols: Csr,
}

impl Block {
    /// The sub-problem of `matrix` on the vertex rows `rows` (ascending, distinct; `None`: all
    /// rows), with every candidate that sees at least one of them.
    pub fn from_matrix(matrix: &VisibilityMatrix, rows: Option<&[u32]>) -> Block {
        let all: Vec<u32>;
        let vertices: &[u32] = match rows {
            Some(r) => r,
            None => {
                all = (0..matrix.n_vertices as u32).collect();
                &all
            }
        };
        let mut local = vec![u32::MAX; matrix.n_candidates];
        for &v in vertices {
            for &c in matrix.seers_of(v as usize) {
                local[c as usize] = 0;
            }
        }
        let mut candidates = Vec::new();
        for (c, l) in local.iter_mut().enumerate() {
            if *l == 0 {
                *l = candidates.len() as u32;
                candidates.push(c as u32);
            }
        }
        let mut offsets = Vec::with_capacity(vertices.len() + 1);
        offsets.push(0);
        let mut indices = Vec::new();
        for &v in vertices {
            indices.extend(
                matrix
                    .seers_of(v as usize)
                    .iter()
                    .map(|&c| local[c as usize]),
            );
            offsets.push(indices.len());
        }
        let rows = Csr { offsets, indices };
        let cols = rows.transpose(candidates.len());
        Block {
            vertices: vertices.to_vec(),
            candidates,
            rows,
            cols,
        }
    }

    /// Build from per-column lists of local rows (tests, small instances). Rows and columns
    /// map to themselves.
    pub fn from_cols<R: AsRef<[u32]>>(n_rows: usize, cols: &[R]) -> Block {
        let cols = Csr::from_rows(cols.iter().map(|c| c.as_ref()));
        let rows = cols.transpose(n_rows);
        Block {
            vertices: (0..n_rows as u32).collect(),
            candidates: (0..cols.rows() as u32).collect(),
            rows,
            cols,
        }
    }

    /// Number of rows (vertices).
    #[inline]
    pub fn n_rows(&self) -> usize {
        self.vertices.len()
    }

    /// Number of columns (candidates).
    #[inline]
    pub fn n_cols(&self) -> usize {
        self.candidates.len()
    }

    /// Number of nonzeros.
    #[inline]
    pub fn nnz(&self) -> usize {
        self.rows.nnz()
    }

    /// The block keeping only rows with `keep_row[r]` and columns with `keep_col[c]`.
    pub fn restrict(&self, keep_row: &[bool], keep_col: &[bool]) -> Block {
        let mut col_map = vec![u32::MAX; self.n_cols()];
        let mut candidates = Vec::new();
        for c in 0..self.n_cols() {
            if keep_col[c] {
                col_map[c] = candidates.len() as u32;
                candidates.push(self.candidates[c]);
            }
        }
        let mut vertices = Vec::new();
        let mut offsets = vec![0usize];
        let mut indices = Vec::new();
        for r in 0..self.n_rows() {
            if !keep_row[r] {
                continue;
            }
            vertices.push(self.vertices[r]);
            indices.extend(
                self.rows
                    .row(r)
                    .iter()
                    .map(|&c| col_map[c as usize])
                    .filter(|&c| c != u32::MAX),
            );
            offsets.push(indices.len());
        }
        let rows = Csr { offsets, indices };
        let cols = rows.transpose(candidates.len());
        Block {
            vertices,
            candidates,
            rows,
            cols,
        }
    }

    /// Map local column ids to original candidate ids.
    pub fn global_candidates(&self, local: &[u32]) -> Vec<u32> {
        local.iter().map(|&c| self.candidates[c as usize]).collect()
    }

    /// True when the local columns `chosen` see every row of the block.
    pub fn covers(&self, chosen: &[u32]) -> bool {
        let mut seen = vec![false; self.n_rows()];
        for &c in chosen {
            for &r in self.cols.row(c as usize) {
                seen[r as usize] = true;
            }
        }
        seen.iter().all(|&s| s)
    }

    /// First row seen by no column, if any.
    pub fn first_empty_row(&self) -> Option<usize> {
        (0..self.n_rows()).find(|&r| self.rows.row(r).is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix() -> VisibilityMatrix {
        // 3 candidates over 5 vertices.
        VisibilityMatrix::from_candidate_rows(5, &[vec![0u32, 1, 2], vec![2, 3], vec![4]])
    }

    #[test]
    fn from_matrix_restricts_rows_and_drops_unused_candidates() {
        let m = matrix();
        let b = Block::from_matrix(&m, Some(&[2, 3]));
        assert_eq!(b.vertices, vec![2, 3]);
        assert_eq!(b.candidates, vec![0, 1]);
        assert_eq!(b.rows.row(0), &[0, 1]);
        assert_eq!(b.rows.row(1), &[1]);
        assert_eq!(b.cols.row(0), &[0]);
        assert_eq!(b.cols.row(1), &[0, 1]);
        let full = Block::from_matrix(&m, None);
        assert_eq!(full.nnz(), m.nnz());
        assert_eq!(full.n_cols(), 3);
    }

    #[test]
    fn restrict_composes_id_maps() {
        let m = matrix();
        let b = Block::from_matrix(&m, None);
        let r = b.restrict(&[false, true, true, true, true], &[false, true, true]);
        assert_eq!(r.vertices, vec![1, 2, 3, 4]);
        assert_eq!(r.candidates, vec![1, 2]);
        assert_eq!(r.rows.row(0), &[] as &[u32]);
        assert_eq!(r.first_empty_row(), Some(0));
        assert_eq!(r.global_candidates(&[1]), vec![2]);
        assert!(!r.covers(&[0, 1]));
        assert!(b.covers(&[0, 1, 2]));
    }
}
