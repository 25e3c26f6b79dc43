//! Guard insertion: exact point location in a tet mesh and insertion of the point as a mesh
//! vertex by splitting every tet whose closure contains it.
//!
//! A point `p` in the closed tet `(v0, v1, v2, v3)` has barycentric coordinates `λ_i ≥ 0`;
//! `λ_i > 0` exactly when `p` is strictly on the inner side of face `i` (decided by
//! [`orient3d`]). The tet is replaced by the children `T_i` = the tet with `v_i` replaced by
//! `p`, one for each `i` with `λ_i > 0`; `T_i` has signed volume `λ_i · vol > 0`, so every
//! child is positively oriented by construction (and checked exactly after the split). This
//! one rule covers every case: `p` inside a tet (1 → 4), on an interior face (2 tets → 6), on
//! an interior edge (ring of k tets → 2k); `p` at an existing vertex reuses it. Points outside
//! the solid or on its boundary are refused.
//!
//! Children of a tet stay inside it, so location asks the crate's exact tet locator
//! ([`TetLocator`], a BVH over the *original* tets) for the original tets whose closure holds
//! `p`, then tests the current tets descended from each ([`point_in_tet`]). Face adjacency is
//! updated locally.
//!
//! Cost: location O(log n + k) (k = tets whose box contains `p`, a handful); a split
//! O(ring size). No global rebuild.

use crate::error::{Error, Result};
use crate::geometry::locate::{point_in_tet, InTet, TetLocator};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh, NONE, TET_FACES};
use std::collections::HashMap;

/// Where a point lies relative to a tet mesh (decided exactly).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Located {
    /// In no closed tet: outside the solid.
    Outside,
    /// On the boundary surface of the solid (a boundary face, edge or vertex).
    OnBoundary,
    /// Exactly at the interior mesh vertex `v`.
    Vertex(u32),
    /// Strictly inside the solid. `tets` = every tet whose closure contains the point
    /// (1: interior of a tet, 2: on a face, k: on an edge), ascending.
    Inside { tets: Vec<u32> },
}

/// Zero-mask of `p` in the closed tet `t` (bit `i` set when `p` lies on the plane of face
/// `i`), or `None` when `p` is strictly outside one face.
pub(crate) fn closed_tet_mask(mesh: &TetMesh, t: usize, p: &Point) -> Option<u8> {
    point_in_tet(mesh.corners(t), p).map(|pos| match pos {
        InTet::Interior => 0,
        InTet::Face(i) => 1 << i,
        InTet::Edge(a, b) => 0b1111 & !(1 << a) & !(1 << b),
        InTet::Vertex(i) => 0b1111 & !(1 << i),
    })
}

/// A tet mesh being refined by point insertion, with its face adjacency kept current.
#[derive(Clone, Debug)]
pub(crate) struct MeshEditor<'a> {
    pub mesh: TetMesh,
    /// `neighbors[t][i]`: tet across local face `i` of `t`, or [`NONE`] on the boundary.
    pub neighbors: Vec<[u32; 4]>,
    /// Exact location in the original mesh.
    locator: TetLocator<'a>,
    n_original: usize,
    n_original_vertices: usize,
    /// Original tet → the current tets created by splitting it (beyond its own index).
    extra: HashMap<u32, Vec<u32>>,
    /// For tets appended by splits: the original tet they descend from.
    origin_extra: Vec<u32>,
}

/// A saved [`MeshEditor`] state ([`MeshEditor::snapshot`]).
pub(crate) struct EditorState {
    mesh: TetMesh,
    neighbors: Vec<[u32; 4]>,
    extra: HashMap<u32, Vec<u32>>,
    origin_extra: Vec<u32>,
}

/// Result of inserting one point.
#[derive(Clone, Debug, Default)]
pub(crate) struct Insertion {
    /// The mesh vertex at the point (new, or the existing one it coincides with).
    pub vertex: u32,
    /// Whether a new vertex was created.
    pub created: bool,
    /// `(child, parent)` for every tet index written by the split (the first child of a
    /// parent reuses the parent's index; the others are appended).
    pub children: Vec<(u32, u32)>,
}

impl<'a> MeshEditor<'a> {
    /// Start refining a copy of `original` (positively oriented tets) with its face adjacency
    /// `neighbors`.
    pub fn new(original: &'a TetMesh, neighbors: Vec<[u32; 4]>) -> MeshEditor<'a> {
        let n_original = original.tets.len();
        MeshEditor {
            mesh: original.clone(),
            neighbors,
            locator: TetLocator::new(original),
            n_original,
            n_original_vertices: original.positions.len(),
            extra: HashMap::new(),
            origin_extra: Vec::new(),
        }
    }

    /// Cut the tets `region` by `plane` ([`super::cut::Cutter::cut`]: conforming edge
    /// splits, every new tet positive with a representable interior point). Returns the
    /// report and, for every tet appended, the tet (before the cut) it was split from; the
    /// first half of a split tet keeps its index.
    pub fn cut(
        &mut self,
        plane: &super::cut::Plane,
        region: &[u32],
    ) -> (super::cut::CutReport, Vec<u32>) {
        let before = self.mesh.tets.len();
        let mesh = std::mem::take(&mut self.mesh);
        let neighbors = std::mem::take(&mut self.neighbors);
        let mut cutter = super::cut::Cutter::new(mesh, neighbors);
        let report = cutter.cut(plane, region);
        let from: Vec<u32> = cutter.parent[before..].to_vec();
        for (i, &p) in from.iter().enumerate() {
            let o = self.origin(p);
            self.origin_extra.push(o);
            self.extra.entry(o).or_default().push((before + i) as u32);
        }
        self.mesh = cutter.mesh;
        self.neighbors = cutter.neighbors;
        (report, from)
    }

    /// The editable state (mesh, adjacency, split records), to [`MeshEditor::restore`] later.
    pub fn snapshot(&self) -> EditorState {
        EditorState {
            mesh: self.mesh.clone(),
            neighbors: self.neighbors.clone(),
            extra: self.extra.clone(),
            origin_extra: self.origin_extra.clone(),
        }
    }

    /// Undo every edit since `state` was taken.
    pub fn restore(&mut self, state: EditorState) {
        self.mesh = state.mesh;
        self.neighbors = state.neighbors;
        self.extra = state.extra;
        self.origin_extra = state.origin_extra;
    }

    /// Number of vertices of the original mesh.
    pub fn input_vertices(&self) -> usize {
        self.n_original_vertices
    }

    /// The tet of the original mesh that tet `t` was split from (itself if never split).
    pub fn origin(&self, t: u32) -> u32 {
        if (t as usize) < self.n_original {
            t
        } else {
            self.origin_extra[t as usize - self.n_original]
        }
    }

    /// Every current tet whose closure contains `p`, with its zero mask, ascending by tet.
    fn containing(&self, p: &Point) -> Vec<(u32, u8)> {
        let mut found = Vec::new();
        for hit in self.locator.containing_tets(p) {
            let o = hit.tet;
            let mut visit = |t: u32| {
                if let Some(m) = closed_tet_mask(&self.mesh, t as usize, p) {
                    found.push((t, m));
                }
            };
            visit(o);
            if let Some(more) = self.extra.get(&o) {
                for &t in more {
                    visit(t);
                }
            }
        }
        found.sort_unstable();
        found
    }

    /// Exact location of `p`.
    pub fn locate(&self, p: &Point) -> Located {
        let found = self.containing(p);
        if found.is_empty() {
            return Located::Outside;
        }
        for &(t, m) in &found {
            for i in 0..4 {
                if m & (1 << i) != 0 && self.neighbors[t as usize][i] == NONE {
                    return Located::OnBoundary;
                }
            }
        }
        for &(t, m) in &found {
            if m.count_ones() == 3 {
                let i = (0..4).find(|&i| m & (1 << i) == 0).unwrap_or(0);
                return Located::Vertex(self.mesh.tets[t as usize][i]);
            }
        }
        Located::Inside {
            tets: found.iter().map(|&(t, _)| t).collect(),
        }
    }

    /// Insert `p` as a vertex. `what` names the point in error messages ("guard 3").
    pub fn insert(&mut self, p: &Point, what: &str) -> Result<Insertion> {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(Error::invalid(
                "guard",
                format!("{what} has a non-finite coordinate {p:?}"),
            ));
        }
        match self.locate(p) {
            Located::Outside => Err(Error::invalid(
                "guard",
                format!(
                    "{what} at ({}, {}, {}) lies outside the solid; guards must be strictly inside",
                    p[0], p[1], p[2]
                ),
            )),
            Located::OnBoundary => Err(Error::invalid(
                "guard",
                format!(
                    "{what} at ({}, {}, {}) lies on the boundary of the solid; guards must be strictly inside",
                    p[0], p[1], p[2]
                ),
            )),
            Located::Vertex(v) => Ok(Insertion {
                vertex: v,
                created: false,
                children: Vec::new(),
            }),
            Located::Inside { tets } => self.split(p, &tets),
        }
    }

    /// Every current tet whose closure contains `p` (ascending): the star of a vertex, both
    /// tets of a face, the ring of an edge, or the one tet strictly containing `p`.
    pub fn tets_containing(&self, p: &Point) -> Vec<u32> {
        self.containing(p).into_iter().map(|(t, _)| t).collect()
    }

    /// Split every tet of `tets` (all contain `p` in their closure, `p` strictly inside the
    /// solid and at no vertex) at the new vertex `p`.
    fn split(&mut self, p: &Point, tets: &[u32]) -> Result<Insertion> {
        let g = self.mesh.positions.len() as u32;
        self.mesh.positions.push(*p);
        let old: Vec<([u32; 4], [u32; 4])> = tets
            .iter()
            .map(|&t| (self.mesh.tets[t as usize], self.neighbors[t as usize]))
            .collect();
        let mut children = Vec::new();
        // (sorted key, child, local face) of the faces through g, to be paired.
        let mut inner: Vec<([u32; 3], u32, u8)> = Vec::new();
        for (k, &t) in tets.iter().enumerate() {
            let (verts, nbrs) = old[k];
            let mask = match closed_tet_mask(&self.mesh, t as usize, p) {
                Some(m) => m,
                None => {
                    return Err(Error::stage(
                        "decompose",
                        format!("internal: tet {t} no longer contains the inserted point"),
                    ))
                }
            };
            let mut first = true;
            for i in 0..4 {
                if mask & (1 << i) != 0 {
                    continue;
                }
                let mut cv = verts;
                cv[i] = g;
                let c = if first {
                    first = false;
                    t
                } else {
                    let c = self.mesh.tets.len() as u32;
                    self.mesh.tets.push(cv);
                    self.neighbors.push([NONE; 4]);
                    if let Some(l) = self.mesh.labels.as_mut() {
                        let lab = l[t as usize];
                        l.push(lab);
                    }
                    let o = self.origin(t);
                    self.origin_extra.push(o);
                    self.extra.entry(o).or_default().push(c);
                    c
                };
                self.mesh.tets[c as usize] = cv;
                children.push((c, t));
                // Face i (opposite g) keeps the parent's outer neighbour.
                let n = nbrs[i];
                self.neighbors[c as usize] = [NONE; 4];
                self.neighbors[c as usize][i] = n;
                if n != NONE {
                    let back = self.neighbors[n as usize]
                        .iter()
                        .position(|&x| x == t)
                        .ok_or_else(|| {
                            Error::stage(
                                "decompose",
                                format!("internal: adjacency of tets {t} and {n} is not mutual"),
                            )
                        })?;
                    self.neighbors[n as usize][back] = c;
                }
                for j in 0..4 {
                    if j != i {
                        let f = TET_FACES[j];
                        let mut key = [cv[f[0]], cv[f[1]], cv[f[2]]];
                        key.sort_unstable();
                        inner.push((key, c, j as u8));
                    }
                }
            }
        }
        inner.sort_unstable();
        let mut i = 0;
        while i < inner.len() {
            if i + 1 < inner.len() && inner[i].0 == inner[i + 1].0 {
                let (a, fa) = (inner[i].1, inner[i].2);
                let (b, fb) = (inner[i + 1].1, inner[i + 1].2);
                self.neighbors[a as usize][fa as usize] = b;
                self.neighbors[b as usize][fb as usize] = a;
                i += 2;
            } else {
                return Err(Error::stage(
                    "decompose",
                    format!(
                        "internal: face {:?} through the inserted vertex {g} has no partner",
                        inner[i].0
                    ),
                ));
            }
        }
        for &(c, _) in &children {
            let q = self.mesh.corners(c as usize);
            if orient3d(q[0], q[1], q[2], q[3]) != Sign::Positive {
                return Err(Error::stage(
                    "decompose",
                    format!("internal: tet {c} created by inserting vertex {g} is not positively oriented"),
                ));
            }
        }
        Ok(Insertion {
            vertex: g,
            created: true,
            children,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_tets() -> TetMesh {
        // Two tets sharing face (1, 2, 3).
        let m = TetMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
            labels: Some(vec![7, 9]),
        };
        let c = m.corners(1);
        assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive);
        m
    }

    fn editor(m: &TetMesh) -> MeshEditor<'_> {
        let adj = m.adjacency().unwrap();
        MeshEditor::new(m, adj.neighbors)
    }

    fn check_consistent(ed: &MeshEditor) {
        let fresh = ed.mesh.adjacency().unwrap();
        assert_eq!(fresh.neighbors, ed.neighbors);
        for t in 0..ed.mesh.tets.len() {
            let c = ed.mesh.corners(t);
            assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive);
        }
    }

    #[test]
    fn locate_cases() {
        let m = two_tets();
        let ed = editor(&m);
        assert_eq!(ed.locate(&[5.0, 5.0, 5.0]), Located::Outside);
        assert_eq!(ed.locate(&[0.0, 0.0, 0.0]), Located::OnBoundary);
        assert_eq!(ed.locate(&[0.1, 0.1, 0.0]), Located::OnBoundary);
        assert_eq!(
            ed.locate(&[0.1, 0.1, 0.1]),
            Located::Inside { tets: vec![0] }
        );
        // On the shared face x + y + z = 1 (exactly representable point).
        assert_eq!(
            ed.locate(&[0.25, 0.25, 0.5]),
            Located::Inside { tets: vec![0, 1] }
        );
    }

    #[test]
    fn split_interior_and_face() {
        let m = two_tets();
        let vol = m.volume();
        let mut ed = editor(&m);
        let ins = ed.insert(&[0.1, 0.1, 0.1], "guard 0").unwrap();
        assert!(ins.created);
        assert_eq!(ins.children.len(), 4);
        assert_eq!(ed.mesh.tets.len(), 5);
        check_consistent(&ed);
        // Face point: both tets containing it (one is a child now) split into 3.
        let ins = ed.insert(&[0.25, 0.25, 0.5], "guard 1").unwrap();
        assert_eq!(ins.children.len(), 6);
        assert_eq!(ed.mesh.tets.len(), 9);
        check_consistent(&ed);
        assert!((ed.mesh.volume() - vol).abs() < 1e-15);
        assert_eq!(ed.mesh.labels.as_ref().unwrap().len(), 9);
        // Reinserting an existing vertex reuses it.
        let again = ed.insert(&[0.1, 0.1, 0.1], "guard 2").unwrap();
        assert!(!again.created);
        assert_eq!(again.vertex, ins.vertex - 1);
        // Refusals.
        assert!(ed.insert(&[0.0, 0.5, 0.5], "guard 3").is_err());
        assert!(ed.insert(&[3.0, 0.5, 0.5], "guard 4").is_err());
        assert!(ed.insert(&[f64::NAN, 0.5, 0.5], "guard 5").is_err());
    }

    #[test]
    fn split_edge_ring() {
        // An octahedron split into 4 tets around the z axis edge (0,0,-1)-(0,0,1).
        let mut m = TetMesh {
            positions: vec![
                [0.0, 0.0, -1.0],
                [0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, -1.0, 0.0],
            ],
            tets: vec![],
            labels: None,
        };
        for k in 0..4u32 {
            let (a, b) = (2 + k, 2 + (k + 1) % 4);
            let mut t = [0, 1, a, b];
            let c = [
                &m.positions[t[0] as usize],
                &m.positions[t[1] as usize],
                &m.positions[t[2] as usize],
                &m.positions[t[3] as usize],
            ];
            if orient3d(c[0], c[1], c[2], c[3]) == Sign::Negative {
                t.swap(2, 3);
            }
            m.tets.push(t);
        }
        let vol = m.volume();
        let mut ed = editor(&m);
        let ins = ed.insert(&[0.0, 0.0, 0.25], "guard").unwrap();
        assert_eq!(ins.children.len(), 8);
        check_consistent(&ed);
        assert!((ed.mesh.volume() - vol).abs() < 1e-15);
    }
}
