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

// The vocabulary types and vector math live in `crate::math` (below `mesh` and `geometry`);
// re-exported so that `crate::mesh::{Point, Aabb, Csr, ...}` keeps working.
pub(crate) use crate::math::{cross, dot, sub};
pub use crate::math::{pairwise_sum, tet_volume, triangle_area, Aabb, Csr, Point, TET_FACES};

/// Marker for "no element" in `u32` index arrays.
pub const NONE: u32 = u32::MAX;

impl<'a> From<&'a Surface> for crate::geometry::locate::Triangles<'a> {
    fn from(s: &'a Surface) -> Self {
        Self {
            positions: &s.positions,
            triangles: &s.triangles,
        }
    }
}

impl<'a> From<&'a TetMesh> for crate::geometry::locate::Tets<'a> {
    fn from(m: &'a TetMesh) -> Self {
        Self {
            positions: &m.positions,
            tets: &m.tets,
        }
    }
}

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

impl Surface {
    /// The same triangles over the positions mapped by `f` (e.g. into a local frame).
    pub fn mapped(&self, f: impl Fn(&Point) -> Point) -> Surface {
        Surface {
            positions: self.positions.iter().map(f).collect(),
            triangles: self.triangles.clone(),
        }
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::predicates::{orient3d, Sign};

    fn unit_tet() -> TetMesh {
        crate::test_fixtures::unit_tet()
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
