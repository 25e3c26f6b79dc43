//! Conversion of a contracted meso-skeleton into a curve-skeleton graph: edges that still
//! bound triangles are collapsed, shortest first, until no triangle remains (Tagliasacchi et
//! al. 2012, §5; the procedure of CGAL's `Curve_skeleton`). Collapsing an edge deletes its
//! triangles, merges its end points (the kept node accumulates the meso vertices and the
//! original surface vertices of the removed one) and merges parallel edges. What remains is
//! a graph; each node is placed at the centroid of the meso-skeleton vertices merged into it.
//!
//! Guarantees: the output graph has one connected component per connected input mesh (an
//! edge collapse never disconnects); every original surface vertex of the input
//! correspondence belongs to exactly one node; there are no self loops or repeated edges.
//!
//! Cost: O(m log m) for m edges (a heap with lazy deletion), times the small vertex degrees.

use super::remesh::MesoMesh;
use crate::math::{dot, sub, Point};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// A skeleton graph over the nodes of one contracted mesh.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    pub nodes: Vec<Point>,
    pub edges: Vec<[u32; 2]>,
    /// Original surface vertices of each node.
    pub corr: Vec<Vec<u32>>,
}

#[inline]
fn key(a: u32, b: u32) -> (u32, u32) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Collapse `mesh` (compacted: every vertex and face alive) into a graph.
pub fn to_graph(mesh: &MesoMesh) -> Graph {
    let nv = mesh.pos.len();
    let pos = &mesh.pos;
    let mut faces: Vec<[u32; 3]> = mesh.tris.clone();
    let mut face_alive: Vec<bool> = mesh.tri_alive.clone();
    let mut vfaces: Vec<Vec<u32>> = mesh.vf.clone();
    // Edge -> faces still bounded by it.
    let mut efaces: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (f, t) in faces.iter().enumerate() {
        if !face_alive[f] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = efaces.entry(key(a, b)).or_default();
            if e.is_empty() {
                nbrs[a as usize].push(b);
                nbrs[b as usize].push(a);
            }
            e.push(f as u32);
        }
    }
    let mut alive: Vec<bool> = mesh.v_alive.clone();
    let mut record: Vec<Vec<u32>> = (0..nv as u32).map(|v| vec![v]).collect();
    let mut corr: Vec<Vec<u32>> = mesh.corr.clone();
    let sq = |a: u32, b: u32| {
        let d = sub(&pos[a as usize], &pos[b as usize]);
        dot(&d, &d)
    };
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    let mut keys: Vec<(u32, u32)> = efaces.keys().copied().collect();
    keys.sort_unstable();
    for (a, b) in keys {
        heap.push(Reverse((sq(a, b).to_bits(), a, b)));
    }
    while let Some(Reverse((_, a, b))) = heap.pop() {
        if !alive[a as usize] || !alive[b as usize] {
            continue;
        }
        let Some(fs) = efaces.get(&key(a, b)) else {
            continue;
        };
        if fs.is_empty() {
            continue;
        }
        // Keep the node with more merged vertices (ties: the smaller id).
        let (gone, kept) = if (record[a as usize].len(), b) > (record[b as usize].len(), a) {
            (b, a)
        } else {
            (a, b)
        };
        // Delete the triangles of the edge from their other edges.
        let dead = efaces.remove(&key(a, b)).unwrap_or_default();
        for &f in &dead {
            if !face_alive[f as usize] {
                continue;
            }
            face_alive[f as usize] = false;
            let t = faces[f as usize];
            for k in 0..3 {
                let e = key(t[k], t[(k + 1) % 3]);
                if e == key(a, b) {
                    continue;
                }
                if let Some(l) = efaces.get_mut(&e) {
                    l.retain(|&g| g != f);
                }
            }
        }
        nbrs[kept as usize].retain(|&x| x != gone);
        // Move the edges of `gone` to `kept`.
        let moved = std::mem::take(&mut nbrs[gone as usize]);
        for x in moved {
            if x == kept {
                continue;
            }
            let old = efaces.remove(&key(gone, x)).unwrap_or_default();
            nbrs[x as usize].retain(|&y| y != gone);
            let k2 = key(kept, x);
            match efaces.get_mut(&k2) {
                Some(l) => {
                    for f in old {
                        if !l.contains(&f) {
                            l.push(f);
                        }
                    }
                }
                None => {
                    efaces.insert(k2, old);
                    nbrs[kept as usize].push(x);
                    nbrs[x as usize].push(kept);
                }
            }
            heap.push(Reverse((sq(k2.0, k2.1).to_bits(), k2.0, k2.1)));
        }
        // Rename `gone` in its faces.
        let fl = std::mem::take(&mut vfaces[gone as usize]);
        for f in fl {
            if !face_alive[f as usize] {
                continue;
            }
            for w in faces[f as usize].iter_mut() {
                if *w == gone {
                    *w = kept;
                }
            }
            vfaces[kept as usize].push(f);
        }
        alive[gone as usize] = false;
        let r = std::mem::take(&mut record[gone as usize]);
        record[kept as usize].extend(r);
        let c = std::mem::take(&mut corr[gone as usize]);
        corr[kept as usize].extend(c);
    }
    // Renumber surviving nodes densely (in vertex order).
    let mut id = vec![u32::MAX; nv];
    let mut g = Graph::default();
    for v in 0..nv {
        if !alive[v] {
            continue;
        }
        id[v] = g.nodes.len() as u32;
        let rec = &record[v];
        let mut c = [0.0; 3];
        for &m in rec {
            for k in 0..3 {
                c[k] += pos[m as usize][k];
            }
        }
        let n = rec.len() as f64;
        g.nodes.push([c[0] / n, c[1] / n, c[2] / n]);
        let mut cv = std::mem::take(&mut corr[v]);
        cv.sort_unstable();
        g.corr.push(cv);
    }
    for v in 0..nv {
        if !alive[v] {
            continue;
        }
        for &x in &nbrs[v] {
            if (v as u32) < x && alive[x as usize] {
                g.edges.push([id[v], id[x as usize]]);
            }
        }
    }
    g.edges.sort_unstable();
    g.edges.dedup();
    g
}

/// Number of connected components of a graph with `n` nodes.
pub fn components(n: usize, edges: &[[u32; 2]]) -> usize {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    let mut c = n;
    for e in edges {
        let (a, b) = (find(&mut parent, e[0]), find(&mut parent, e[1]));
        if a != b {
            parent[a as usize] = b;
            c -= 1;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A thin torus (tube radius r around a circle of radius big): collapsing it must leave
    /// exactly one cycle.
    fn torus(big: f64, r: f64, nu: usize, nv: usize) -> MesoMesh {
        let mut pos = Vec::new();
        for i in 0..nu {
            let u = 2.0 * std::f64::consts::PI * i as f64 / nu as f64;
            for j in 0..nv {
                let v = 2.0 * std::f64::consts::PI * j as f64 / nv as f64;
                let rr = big + r * v.cos();
                pos.push([rr * u.cos(), rr * u.sin(), r * v.sin()]);
            }
        }
        let id = |i: usize, j: usize| ((i % nu) * nv + j % nv) as u32;
        let mut tris = Vec::new();
        for i in 0..nu {
            for j in 0..nv {
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let n = pos.len();
        let orig: Vec<u32> = (0..n as u32).collect();
        MesoMesh::new(pos, tris, &orig, vec![None; n])
    }

    #[test]
    fn thin_torus_becomes_one_cycle() {
        let m = torus(1.0, 0.01, 40, 6);
        m.check(m.pos.len()).unwrap();
        let g = to_graph(&m);
        let v = g.nodes.len();
        let e = g.edges.len();
        let c = components(v, &g.edges);
        assert_eq!(c, 1);
        assert_eq!(e as i64 - v as i64 + c as i64, 1, "{v} nodes {e} edges");
        // Nodes near the core circle.
        for p in &g.nodes {
            let rr = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!((rr - 1.0).abs() < 0.05 && p[2].abs() < 0.02, "{p:?}");
        }
        // Correspondence is a partition of the torus vertices.
        let mut all: Vec<u32> = g.corr.concat();
        all.sort_unstable();
        assert_eq!(all, (0..m.pos.len() as u32).collect::<Vec<_>>());
        assert!(g.edges.iter().all(|e| e[0] < e[1]));
    }

    #[test]
    fn components_counts() {
        assert_eq!(components(4, &[[0, 1], [2, 3]]), 2);
        assert_eq!(components(3, &[]), 3);
        assert_eq!(components(3, &[[0, 1], [1, 2], [2, 0]]), 1);
    }
}
