//! A tet mesh under conforming edge bisection (shared by the repair and the verifier).
//!
//! What it does: bisects an edge at its midpoint (computed one way, `0.5·(p + q)` per
//! coordinate, so that the verifier and the writers of refined meshes reproduce it bit for
//! bit) and splits every tet around the edge in two, so the mesh stays conforming; boundary
//! face flags follow the halves. [`Refiner::split_is_valid`] checks a split exactly without
//! applying it: both children of every tet positively oriented in the original space and
//! every boundary half strictly facing away from the pole.
//!
//! Cost: O(d) per split for an edge of degree `d` (vertex → tet lists kept up to date), O(n)
//! to build those lists once.

use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh, TET_FACES};

/// A tet mesh under conforming edge bisection (shared by the fixer and the verifier).
#[derive(Clone)]
pub(crate) struct Refiner {
    pub orig: Vec<Point>,
    pub tets: Vec<[u32; 4]>,
    pub parent: Vec<u32>,
    /// Bit `i` set when local face `i` of the tet is a boundary face.
    pub bflags: Vec<u8>,
    pub is_boundary: Vec<bool>,
    /// Vertex → incident tets (built on first use).
    pub vertex_tets: Vec<Vec<u32>>,
}

/// What a split changed.
pub(crate) struct Split {
    #[cfg_attr(not(test), allow(dead_code))]
    pub new_vertex: u32,
    /// Tets modified or created.
    pub tets: Vec<u32>,
}

impl Refiner {
    #[cfg(test)]
    pub fn new(part: &TetMesh, boundary_faces: &[(u32, u8)], is_boundary: Vec<bool>) -> Refiner {
        Refiner::with_parent(
            part,
            boundary_faces,
            is_boundary,
            (0..part.tets.len() as u32).collect(),
        )
    }

    /// As [`Refiner::new`], with the part tet containing each tet of `part` given.
    pub fn with_parent(
        part: &TetMesh,
        boundary_faces: &[(u32, u8)],
        is_boundary: Vec<bool>,
        parent: Vec<u32>,
    ) -> Refiner {
        let mut bflags = vec![0u8; part.tets.len()];
        for &(t, i) in boundary_faces {
            bflags[t as usize] |= 1 << i;
        }
        Refiner {
            orig: part.positions.clone(),
            tets: part.tets.clone(),
            parent,
            bflags,
            is_boundary,
            vertex_tets: Vec::new(),
        }
    }

    pub fn build_vertex_tets(&mut self) {
        if !self.vertex_tets.is_empty() {
            return;
        }
        let mut vt = vec![Vec::new(); self.orig.len()];
        for (t, tet) in self.tets.iter().enumerate() {
            for &v in tet {
                vt[v as usize].push(t as u32);
            }
        }
        self.vertex_tets = vt;
    }

    /// Tets containing edge `(a, b)`, ascending.
    pub fn edge_tets(&self, a: u32, b: u32) -> Vec<u32> {
        let mut v: Vec<u32> = self.vertex_tets[a as usize]
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].contains(&b))
            .collect();
        v.sort_unstable();
        v
    }

    /// Midpoint of `a` and `b`, computed the one way the verifier also uses.
    pub fn midpoint(&self, a: u32, b: u32) -> Point {
        let p = &self.orig[a as usize];
        let q = &self.orig[b as usize];
        [
            0.5 * (p[0] + q[0]),
            0.5 * (p[1] + q[1]),
            0.5 * (p[2] + q[2]),
        ]
    }

    /// Whether the edge is on the boundary (some boundary face contains it).
    pub fn edge_on_boundary(&self, a: u32, b: u32, around: &[u32]) -> bool {
        around.iter().any(|&t| {
            let tet = &self.tets[t as usize];
            let flags = self.bflags[t as usize];
            (0..4).any(|i| flags & (1 << i) != 0 && tet[i] != a && tet[i] != b)
        })
    }

    /// The two children of tet `t` when edge `(a, b)` is split at vertex `m`.
    fn children(&self, t: u32, a: u32, b: u32, m: u32) -> ([u32; 4], u8, [u32; 4], u8) {
        let old = self.tets[t as usize];
        let ka = old.iter().position(|&x| x == a).unwrap_or(0);
        let kb = old.iter().position(|&x| x == b).unwrap_or(0);
        let flags = self.bflags[t as usize];
        let mut t1 = old;
        t1[kb] = m;
        let mut t2 = old;
        t2[ka] = m;
        (t1, flags & !(1 << ka), t2, flags & !(1 << kb))
    }

    /// Check a split without applying it: children positive in the original space and, when
    /// `pole` is given, every boundary face of the children strictly facing away from it.
    pub fn split_is_valid(&self, a: u32, b: u32, pole: Option<&Point>) -> bool {
        let around = self.edge_tets(a, b);
        if around.is_empty() {
            return false;
        }
        let m = self.midpoint(a, b);
        let mid = self.orig.len() as u32;
        let pos = |v: u32| if v == mid { &m } else { &self.orig[v as usize] };
        for &t in &around {
            let (t1, f1, t2, f2) = self.children(t, a, b, mid);
            for (c, flags) in [(t1, f1), (t2, f2)] {
                if orient3d(pos(c[0]), pos(c[1]), pos(c[2]), pos(c[3])) != Sign::Positive {
                    return false;
                }
                if let Some(g) = pole {
                    for i in 0..4 {
                        if flags & (1 << i) != 0 {
                            let f = TET_FACES[i];
                            if orient3d(pos(c[f[0]]), pos(c[f[1]]), pos(c[f[2]]), g)
                                != Sign::Negative
                            {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }

    /// Split edge `(a, b)` at its midpoint (no validity check; see [`Self::split_is_valid`]).
    /// Returns `None` when no tet contains the edge.
    pub fn split(&mut self, a: u32, b: u32) -> Option<Split> {
        let around = self.edge_tets(a, b);
        if around.is_empty() {
            return None;
        }
        let m = self.midpoint(a, b);
        let mid = self.orig.len() as u32;
        let on_boundary = self.edge_on_boundary(a, b, &around);
        self.orig.push(m);
        self.is_boundary.push(on_boundary);
        self.vertex_tets.push(Vec::new());
        let mut changed = Vec::with_capacity(2 * around.len());
        for &t in &around {
            let (t1, f1, t2, f2) = self.children(t, a, b, mid);
            let t2_id = self.tets.len() as u32;
            self.tets[t as usize] = t1;
            self.bflags[t as usize] = f1;
            self.tets.push(t2);
            self.bflags.push(f2);
            self.parent.push(self.parent[t as usize]);
            self.vertex_tets[b as usize].retain(|&x| x != t);
            self.vertex_tets[mid as usize].push(t);
            for &v in &t2 {
                self.vertex_tets[v as usize].push(t2_id);
            }
            changed.push(t);
            changed.push(t2_id);
        }
        Some(Split {
            new_vertex: mid,
            tets: changed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_keeps_conformity_and_volume() {
        // Two tets sharing face (1,2,3); split the shared edge (1,2).
        let m = TetMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
            labels: None,
        };
        let adj = m.adjacency().unwrap();
        let mut is_b = vec![true; 5];
        is_b[0] = true;
        let mut r = Refiner::new(&m, &adj.boundary_faces, is_b);
        r.build_vertex_tets();
        assert!(r.split_is_valid(1, 2, None));
        let s = r.split(1, 2).unwrap();
        assert_eq!(s.new_vertex, 5);
        assert_eq!(r.tets.len(), 4);
        let refined = TetMesh {
            positions: r.orig.clone(),
            tets: r.tets.clone(),
            labels: None,
        };
        assert!((refined.volume() - m.volume()).abs() < 1e-15);
        let adj2 = refined.adjacency().unwrap();
        // The boundary of the refined mesh = 6 original faces, 4 of which contain edge (1,2)?
        // Faces containing edge 1-2: (0,1,2) [tet 0] and (1,2,4) [tet 1]: each split in two.
        assert_eq!(adj2.boundary_faces.len(), 8);
        assert!(r.is_boundary[5]);
        // Boundary flags agree with the recomputed adjacency.
        let mut flags = vec![0u8; r.tets.len()];
        for &(t, i) in &adj2.boundary_faces {
            flags[t as usize] |= 1 << i;
        }
        assert_eq!(flags, r.bflags);
        assert_eq!(r.parent, vec![0, 1, 0, 1]);
    }
}
