//! Exact visibility from interior points (candidates) to boundary vertices (paper §3.1,
//! Definition 1): `p` sees boundary vertex `v` iff the open segment `(p, v)` touches the
//! boundary surface nowhere.
//!
//! (Computation is being built under issue 3; this file defines the matrix type every later
//! stage speaks.)

use crate::mesh::Csr;
use serde::{Deserialize, Serialize};

/// Sparse boolean matrix: which candidates see which boundary vertices.
///
/// Stored in both orientations (4 bytes per visible pair each, 8 in all): `by_candidate`
/// (row = candidate, sorted vertex ids) for covering, `by_vertex` (row = boundary vertex,
/// sorted candidate ids) for constraints.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct VisibilityMatrix {
    pub n_vertices: usize,
    pub n_candidates: usize,
    pub by_candidate: Csr,
    pub by_vertex: Csr,
}

impl VisibilityMatrix {
    /// Build from one sorted list of visible vertex ids per candidate.
    pub fn from_candidate_rows<R: AsRef<[u32]>>(n_vertices: usize, rows: &[R]) -> Self {
        let by_candidate = Csr::from_rows(rows.iter().map(|r| r.as_ref()));
        let by_vertex = by_candidate.transpose(n_vertices);
        VisibilityMatrix {
            n_vertices,
            n_candidates: rows.len(),
            by_candidate,
            by_vertex,
        }
    }

    /// Vertex ids seen by candidate `c` (sorted).
    #[inline]
    pub fn seen_by(&self, c: usize) -> &[u32] {
        self.by_candidate.row(c)
    }

    /// Candidate ids that see vertex `v` (sorted).
    #[inline]
    pub fn seers_of(&self, v: usize) -> &[u32] {
        self.by_vertex.row(v)
    }

    /// Number of visible pairs.
    pub fn nnz(&self) -> usize {
        self.by_candidate.nnz()
    }

    /// Boundary vertices seen by no candidate.
    pub fn unseen_vertices(&self) -> Vec<u32> {
        (0..self.n_vertices as u32)
            .filter(|&v| self.seers_of(v as usize).is_empty())
            .collect()
    }

    /// True when the candidates `chosen` together see every vertex.
    pub fn covers(&self, chosen: &[u32]) -> bool {
        let mut seen = vec![false; self.n_vertices];
        for &c in chosen {
            for &v in self.seen_by(c as usize) {
                seen[v as usize] = true;
            }
        }
        seen.iter().all(|&s| s)
    }
}
