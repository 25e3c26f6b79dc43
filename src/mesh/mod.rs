//! Plain-array meshes: [`Surface`] (triangles) and [`TetMesh`] (tetrahedra), with the
//! adjacency every later stage needs derived once, here.
//!
//! Conventions (relied upon everywhere):
//! - Vertex ids are `u32` indices into `positions`; a tet-mesh input is never renumbered.
//! - A [`Surface`] handed to the pipeline is closed, edge-manifold and outward-oriented
//!   (counter-clockwise seen from outside; see [`validate`]).
//! - A [`TetMesh`] has positively oriented tets (`orient3d(v0, v1, v2, v3) > 0`, see
//!   [`crate::geometry::predicates`]). Local face `i` of a tet is the one opposite its vertex
//!   `i`, with the vertex order [`TET_FACES`]`[i]`, which is outward-facing.
//!
//! Costs: adjacency and boundary extraction are O(n log n) in the number of tets (one parallel
//! sort of face keys).

pub mod validate;

use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A point in space. One type for the whole crate.
pub type Point = [f64; 3];

/// Marker for "no element" in `u32` index arrays.
pub const NONE: u32 = u32::MAX;

/// Local vertex indices of face `i` (opposite vertex `i`) of a tet, ordered so that the face
/// normal (right-hand rule) points *out of* a positively oriented tet.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// A triangle surface: positions and counter-clockwise (seen from outside) triangles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Surface {
    pub positions: Vec<Point>,
    pub triangles: Vec<[u32; 3]>,
}

/// A tetrahedral mesh: positions, tets, and an optional integer label per tet (Medit "ref",
/// Gmsh physical tag, VTK cell data). Labels are carried through I/O but have no meaning to
/// the pipeline.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TetMesh {
    pub positions: Vec<Point>,
    pub tets: Vec<[u32; 4]>,
    pub labels: Option<Vec<i32>>,
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    pub min: Point,
    pub max: Point,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf).
    pub const EMPTY: Aabb = Aabb {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    /// Smallest box containing `points`.
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point>) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.grow(p);
        }
        b
    }

    /// Enlarge to contain `p`.
    #[inline]
    pub fn grow(&mut self, p: &Point) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    /// Enlarge to contain `other`.
    #[inline]
    pub fn union(&mut self, other: &Aabb) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(other.min[k]);
            self.max[k] = self.max[k].max(other.max[k]);
        }
    }

    /// Length of the diagonal (0 for an empty or single-point box).
    pub fn diagonal(&self) -> f64 {
        if self.min[0] > self.max[0] {
            return 0.0;
        }
        let d = [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    }

    /// Closed-box overlap test (touching boxes overlap).
    #[inline]
    pub fn overlaps(&self, other: &Aabb) -> bool {
        (0..3).all(|k| self.min[k] <= other.max[k] && other.min[k] <= self.max[k])
    }

    /// Centre of the box.
    pub fn center(&self) -> Point {
        [
            0.5 * (self.min[0] + self.max[0]),
            0.5 * (self.min[1] + self.max[1]),
            0.5 * (self.min[2] + self.max[2]),
        ]
    }
}

#[inline]
pub(crate) fn sub(a: &Point, b: &Point) -> Point {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn cross(a: &Point, b: &Point) -> Point {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub(crate) fn dot(a: &Point, b: &Point) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Floating-point signed volume of the tet `(a, b, c, d)` (for measurement, never decisions).
#[inline]
pub fn tet_volume(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    dot(&sub(b, a), &cross(&sub(c, a), &sub(d, a))) / 6.0
}

impl Surface {
    /// Enclosed signed volume (positive for an outward-oriented closed surface), by the
    /// divergence theorem with pairwise-summed terms. Measurement only.
    pub fn signed_volume(&self) -> f64 {
        let o = Aabb::of_points(&self.positions).center();
        let terms: Vec<f64> = self
            .triangles
            .iter()
            .map(|t| {
                let p = |i: u32| &self.positions[i as usize];
                tet_volume(&o, p(t[0]), p(t[1]), p(t[2]))
            })
            .collect();
        pairwise_sum(&terms)
    }

    /// Total area. Measurement only.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| triangle_area(self.tri(t)))
            .sum()
    }

    /// The three corner positions of a triangle.
    #[inline]
    pub fn tri(&self, t: &[u32; 3]) -> [&Point; 3] {
        [
            &self.positions[t[0] as usize],
            &self.positions[t[1] as usize],
            &self.positions[t[2] as usize],
        ]
    }

    /// Bounding box of the vertices.
    pub fn bbox(&self) -> Aabb {
        Aabb::of_points(&self.positions)
    }

    /// Number of vertices referenced by at least one triangle.
    pub fn used_vertex_count(&self) -> usize {
        let mut used = vec![false; self.positions.len()];
        for t in &self.triangles {
            for &v in t {
                if let Some(u) = used.get_mut(v as usize) {
                    *u = true;
                }
            }
        }
        used.iter().filter(|&&u| u).count()
    }

    /// Euler characteristic V − E + F over the vertices used by triangles (assumes edges are
    /// shared by two triangles, i.e. E = 3F/2 on a closed manifold surface).
    pub fn euler_characteristic(&self) -> i64 {
        let v = self.used_vertex_count() as i64;
        let f = self.triangles.len() as i64;
        let e = unique_edge_count(&self.triangles) as i64;
        v - e + f
    }

    /// Flip every triangle (reverse orientation).
    pub fn flip(&mut self) {
        for t in &mut self.triangles {
            t.swap(1, 2);
        }
    }
}

/// Area of a triangle given by its corners. Measurement only.
pub fn triangle_area(p: [&Point; 3]) -> f64 {
    let n = cross(&sub(p[1], p[0]), &sub(p[2], p[0]));
    0.5 * dot(&n, &n).sqrt()
}

fn unique_edge_count(triangles: &[[u32; 3]]) -> usize {
    let mut edges: Vec<u64> = triangles
        .iter()
        .flat_map(|t| {
            (0..3).map(move |i| {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                let (a, b) = if a < b { (a, b) } else { (b, a) };
                ((a as u64) << 32) | b as u64
            })
        })
        .collect();
    edges.par_sort_unstable();
    edges.dedup();
    edges.len()
}

/// Sum with pairwise (cascade) summation: error O(log n · ε) instead of O(n · ε).
pub fn pairwise_sum(x: &[f64]) -> f64 {
    if x.len() <= 16 {
        x.iter().sum()
    } else {
        let (a, b) = x.split_at(x.len() / 2);
        pairwise_sum(a) + pairwise_sum(b)
    }
}

/// Face-to-face adjacency of a tet mesh, and its boundary.
#[derive(Clone, Debug, Default)]
pub struct TetAdjacency {
    /// `neighbors[t][i]` = the tet across local face `i` of tet `t`, or [`NONE`] on the boundary.
    pub neighbors: Vec<[u32; 4]>,
    /// Boundary faces as `(tet, local face)`, in increasing order.
    pub boundary_faces: Vec<(u32, u8)>,
}

/// Sorted vertex triple used as a face key.
#[inline]
fn face_key(t: &[u32; 4], i: usize) -> [u32; 3] {
    let f = TET_FACES[i];
    let mut k = [t[f[0]], t[f[1]], t[f[2]]];
    k.sort_unstable();
    k
}

impl TetMesh {
    /// Corner positions of tet `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [&Point; 4] {
        let v = &self.tets[t];
        [
            &self.positions[v[0] as usize],
            &self.positions[v[1] as usize],
            &self.positions[v[2] as usize],
            &self.positions[v[3] as usize],
        ]
    }

    /// Outward-oriented vertex ids of local face `i` of tet `t`.
    #[inline]
    pub fn face(&self, t: usize, i: usize) -> [u32; 3] {
        let v = &self.tets[t];
        let f = TET_FACES[i];
        [v[f[0]], v[f[1]], v[f[2]]]
    }

    /// Sum of signed tet volumes. Measurement only.
    pub fn volume(&self) -> f64 {
        let vols: Vec<f64> = (0..self.tets.len())
            .map(|t| {
                let c = self.corners(t);
                tet_volume(c[0], c[1], c[2], c[3])
            })
            .collect();
        pairwise_sum(&vols)
    }

    /// Bounding box of all vertices.
    pub fn bbox(&self) -> Aabb {
        Aabb::of_points(&self.positions)
    }

    /// Face adjacency. Fails if a face is shared by more than two tets (non-conforming or
    /// overlapping mesh), naming the face and tets. Indices must be in range (see
    /// [`validate::check_tet_indices`]).
    pub fn adjacency(&self) -> Result<TetAdjacency> {
        let n = self.tets.len();
        let mut keys: Vec<([u32; 3], u32)> = (0..n)
            .into_par_iter()
            .flat_map_iter(|t| (0..4).map(move |i| (t, i)))
            .map(|(t, i)| (face_key(&self.tets[t], i), (t * 4 + i) as u32))
            .collect();
        keys.par_sort_unstable();
        let mut neighbors = vec![[NONE; 4]; n];
        let mut boundary_faces = Vec::new();
        let mut i = 0;
        while i < keys.len() {
            let mut j = i + 1;
            while j < keys.len() && keys[j].0 == keys[i].0 {
                j += 1;
            }
            match j - i {
                1 => {
                    let h = keys[i].1;
                    boundary_faces.push((h / 4, (h % 4) as u8));
                }
                2 => {
                    let (h1, h2) = (keys[i].1, keys[i + 1].1);
                    neighbors[(h1 / 4) as usize][(h1 % 4) as usize] = h2 / 4;
                    neighbors[(h2 / 4) as usize][(h2 % 4) as usize] = h1 / 4;
                }
                m => {
                    let tets: Vec<String> =
                        keys[i..j].iter().map(|k| (k.1 / 4).to_string()).collect();
                    return Err(Error::invalid(
                        "tet mesh",
                        format!(
                            "face ({}, {}, {}) is shared by {} tets ({}); a conforming mesh shares each interior face by exactly two",
                            keys[i].0[0], keys[i].0[1], keys[i].0[2], m, tets.join(", ")
                        ),
                    ));
                }
            }
            i = j;
        }
        boundary_faces.sort_unstable();
        Ok(TetAdjacency {
            neighbors,
            boundary_faces,
        })
    }

    /// The boundary surface, with maps between its (compact) vertex ids and the mesh's.
    pub fn boundary(&self, adjacency: &TetAdjacency) -> BoundarySurface {
        let mut of_mesh = vec![NONE; self.positions.len()];
        let mut to_mesh = Vec::new();
        let mut triangles = Vec::with_capacity(adjacency.boundary_faces.len());
        for &(t, i) in &adjacency.boundary_faces {
            let f = self.face(t as usize, i as usize);
            let mut tri = [0u32; 3];
            for k in 0..3 {
                let v = f[k] as usize;
                if of_mesh[v] == NONE {
                    of_mesh[v] = to_mesh.len() as u32;
                    to_mesh.push(f[k]);
                }
                tri[k] = of_mesh[v];
            }
            triangles.push(tri);
        }
        let positions = to_mesh
            .iter()
            .map(|&v| self.positions[v as usize])
            .collect();
        BoundarySurface {
            surface: Surface {
                positions,
                triangles,
            },
            to_mesh,
            of_mesh,
            faces: adjacency.boundary_faces.clone(),
        }
    }

    /// For every vertex, the tets incident to it, as CSR (`offsets`, `tets`).
    pub fn vertex_tets(&self) -> Csr {
        let mut counts = vec![0u32; self.positions.len() + 1];
        for t in &self.tets {
            for &v in t {
                counts[v as usize + 1] += 1;
            }
        }
        let mut offsets: Vec<usize> = Vec::with_capacity(counts.len());
        let mut acc = 0usize;
        for c in counts {
            acc += c as usize;
            offsets.push(acc);
        }
        let mut fill = offsets.clone();
        let mut idx = vec![0u32; acc];
        for (t, tet) in self.tets.iter().enumerate() {
            for &v in tet {
                idx[fill[v as usize]] = t as u32;
                fill[v as usize] += 1;
            }
        }
        Csr {
            offsets,
            indices: idx,
        }
    }
}

/// The boundary of a tet mesh as a [`Surface`] with compact vertex ids.
#[derive(Clone, Debug, Default)]
pub struct BoundarySurface {
    /// Outward-oriented boundary triangles over compact vertex ids `0..to_mesh.len()`.
    pub surface: Surface,
    /// Boundary vertex id → tet-mesh vertex id.
    pub to_mesh: Vec<u32>,
    /// Tet-mesh vertex id → boundary vertex id, or [`NONE`] for interior vertices.
    pub of_mesh: Vec<u32>,
    /// For each boundary triangle, its `(tet, local face)`.
    pub faces: Vec<(u32, u8)>,
}

/// Compressed sparse rows: row `r` holds `indices[offsets[r]..offsets[r + 1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Csr {
    pub offsets: Vec<usize>,
    pub indices: Vec<u32>,
}

impl Csr {
    /// Number of rows.
    #[inline]
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Entries of row `r`.
    #[inline]
    pub fn row(&self, r: usize) -> &[u32] {
        &self.indices[self.offsets[r]..self.offsets[r + 1]]
    }

    /// Build from per-row lists.
    pub fn from_rows<I, R>(rows: I) -> Csr
    where
        I: IntoIterator<Item = R>,
        R: AsRef<[u32]>,
    {
        let mut offsets = vec![0usize];
        let mut indices = Vec::new();
        for r in rows {
            indices.extend_from_slice(r.as_ref());
            offsets.push(indices.len());
        }
        Csr { offsets, indices }
    }

    /// Transpose to `n_cols` rows; each output row is sorted ascending when input rows are
    /// visited in order.
    pub fn transpose(&self, n_cols: usize) -> Csr {
        let mut counts = vec![0usize; n_cols + 1];
        for &c in &self.indices {
            counts[c as usize + 1] += 1;
        }
        for i in 0..n_cols {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut indices = vec![0u32; self.indices.len()];
        for r in 0..self.rows() {
            for &c in self.row(r) {
                indices[fill[c as usize]] = r as u32;
                fill[c as usize] += 1;
            }
        }
        Csr {
            offsets: counts,
            indices,
        }
    }

    /// Total number of entries.
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::predicates::{orient3d, Sign};

    fn unit_tet() -> TetMesh {
        TetMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3]],
            labels: None,
        }
    }

    #[test]
    fn tet_faces_point_outward() {
        let m = unit_tet();
        let c = m.corners(0);
        assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive);
        for i in 0..4 {
            let f = m.face(0, i);
            let p = |k: usize| &m.positions[f[k] as usize];
            // The opposite vertex is on the negative (inner) side of an outward face.
            assert_eq!(orient3d(p(0), p(1), p(2), c[i]), Sign::Negative);
        }
    }

    #[test]
    fn boundary_of_two_tets() {
        let mut m = unit_tet();
        m.positions.push([1.0, 1.0, 1.0]);
        // Second tet shares face (1,2,3) and lies on its outer side.
        m.tets.push([1, 2, 3, 4]);
        let c = m.corners(1);
        assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive);
        let adj = m.adjacency().unwrap();
        assert_eq!(adj.neighbors[0][0], 1);
        assert_eq!(adj.boundary_faces.len(), 6);
        let b = m.boundary(&adj);
        assert_eq!(b.surface.positions.len(), 5);
        assert!(b.surface.signed_volume() > 0.0);
        assert!((b.surface.signed_volume() - m.volume()).abs() < 1e-12);
        assert_eq!(b.surface.euler_characteristic(), 2);
    }

    #[test]
    fn csr_transpose() {
        let c = Csr::from_rows([vec![0u32, 2], vec![1], vec![0, 1, 2]]);
        let t = c.transpose(3);
        assert_eq!(t.row(0), &[0, 2]);
        assert_eq!(t.row(1), &[1, 2]);
        assert_eq!(t.row(2), &[0, 2]);
    }
}
