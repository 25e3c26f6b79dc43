//! The meso-skeleton (the surface being contracted) and its local remeshing: collapse of
//! edges shorter than the minimum edge length, and split of edges whose two opposite angles
//! exceed the maximum triangle angle (Tagliasacchi et al. 2012, §4; CGAL's defaults).
//!
//! Representation: plain triangle array with one incident-face list per vertex (no half-edge
//! structure), per-vertex data carried through every operation: fixed flag, Voronoi pole,
//! and the original surface vertices that contracted into the vertex (correspondence).
//!
//! Guarantees: the mesh stays a closed, consistently oriented, edge-manifold triangle mesh —
//! a collapse is performed only when the link condition holds (common neighbours of the
//! two end points are exactly the two opposite vertices, and the edge is not on a
//! tetrahedron), a split replaces two triangles by four with the same orientation. Every
//! original vertex belongs to exactly one live vertex's correspondence at all times.
//! Decisions here are mesh-quality heuristics (lengths, angles) and do not need exactness.
//!
//! Cost: a collapse or a split is O(d²) in the vertex degree d; one remeshing pass is
//! O(n log n) for n vertices (a heap of short edges); compaction is O(n).

use crate::math::{dot, sub, Point};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The surface under contraction.
#[derive(Clone, Debug, Default)]
pub struct MesoMesh {
    pub pos: Vec<Point>,
    pub tris: Vec<[u32; 3]>,
    pub tri_alive: Vec<bool>,
    /// Live faces incident to each vertex.
    pub vf: Vec<Vec<u32>>,
    pub v_alive: Vec<bool>,
    /// Degenerate vertices: no longer moved by the contraction.
    pub fixed: Vec<bool>,
    /// Medial attractor (Voronoi pole) of the vertex, if any.
    pub pole: Vec<Option<Point>>,
    /// Original surface vertices contracted into this vertex.
    pub corr: Vec<Vec<u32>>,
    /// Incremented by every change of connectivity or of the fixed set (for solver reuse).
    pub version: u64,
}

impl MesoMesh {
    /// Build from a closed oriented triangle mesh over `pos`; vertex `i` corresponds to the
    /// original vertex `orig[i]`.
    pub fn new(
        pos: Vec<Point>,
        tris: Vec<[u32; 3]>,
        orig: &[u32],
        pole: Vec<Option<Point>>,
    ) -> MesoMesh {
        let n = pos.len();
        let mut vf = vec![Vec::new(); n];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                vf[v as usize].push(f as u32);
            }
        }
        MesoMesh {
            tri_alive: vec![true; tris.len()],
            v_alive: vec![true; n],
            fixed: vec![false; n],
            corr: orig.iter().map(|&o| vec![o]).collect(),
            pos,
            tris,
            vf,
            pole,
            version: 0,
        }
    }

    /// Number of live vertices.
    pub fn live_vertices(&self) -> usize {
        self.v_alive.iter().filter(|&&a| a).count()
    }

    /// Number of live triangles.
    pub fn live_triangles(&self) -> usize {
        self.tri_alive.iter().filter(|&&a| a).count()
    }

    /// Sorted distinct neighbours of `v`.
    pub fn neighbors(&self, v: u32) -> Vec<u32> {
        let mut n: Vec<u32> = Vec::with_capacity(2 * self.vf[v as usize].len());
        for &f in &self.vf[v as usize] {
            for &w in &self.tris[f as usize] {
                if w != v {
                    n.push(w);
                }
            }
        }
        n.sort_unstable();
        n.dedup();
        n
    }

    /// Live faces containing both `a` and `b`.
    pub fn edge_faces(&self, a: u32, b: u32) -> Vec<u32> {
        self.vf[a as usize]
            .iter()
            .copied()
            .filter(|&f| self.tris[f as usize].contains(&b))
            .collect()
    }

    /// Total area of the live triangles.
    pub fn area(&self) -> f64 {
        let terms: Vec<f64> = self
            .tris
            .iter()
            .zip(&self.tri_alive)
            .filter(|(_, &a)| a)
            .map(|(t, _)| {
                crate::math::triangle_area([
                    &self.pos[t[0] as usize],
                    &self.pos[t[1] as usize],
                    &self.pos[t[2] as usize],
                ])
            })
            .collect();
        crate::math::pairwise_sum(&terms)
    }

    /// Undirected edges `(a, b)`, `a < b`, each once (from the directed half-edges a→b of an
    /// oriented closed mesh), in a deterministic order.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut e = Vec::new();
        for (t, &alive) in self.tris.iter().zip(&self.tri_alive) {
            if !alive {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a < b {
                    e.push((a, b));
                }
            }
        }
        e
    }

    fn sq_len(&self, a: u32, b: u32) -> f64 {
        let d = sub(&self.pos[a as usize], &self.pos[b as usize]);
        dot(&d, &d)
    }

    /// Link condition for collapsing edge `(a, b)` of a closed manifold mesh.
    pub fn can_collapse(&self, a: u32, b: u32) -> bool {
        let faces = self.edge_faces(a, b);
        if faces.len() != 2 {
            return false;
        }
        let opp: Vec<u32> = faces
            .iter()
            .map(|&f| {
                let t = self.tris[f as usize];
                t.iter().copied().find(|&w| w != a && w != b).unwrap_or(a)
            })
            .collect();
        if opp[0] == opp[1] {
            return false;
        }
        let na = self.neighbors(a);
        let nb = self.neighbors(b);
        let common: Vec<u32> = na
            .iter()
            .copied()
            .filter(|w| nb.binary_search(w).is_ok())
            .collect();
        if common.len() != 2 || !common.contains(&opp[0]) || !common.contains(&opp[1]) {
            return false;
        }
        // Not the edge of a tetrahedron: faces (a, c, d) and (b, c, d) must not both exist.
        let (c, d) = (opp[0], opp[1]);
        let has_face = |x: u32| {
            self.vf[x as usize].iter().any(|&f| {
                let t = self.tris[f as usize];
                t.contains(&c) && t.contains(&d)
            })
        };
        !(has_face(a) && has_face(b))
    }

    /// Collapse edge `(a, b)` into `b` placed at `p`. The caller checked [`can_collapse`].
    ///
    /// [`can_collapse`]: MesoMesh::can_collapse
    pub fn collapse(&mut self, a: u32, b: u32, p: Point) {
        let (ai, bi) = (a as usize, b as usize);
        let dead = self.edge_faces(a, b);
        for &f in &dead {
            self.tri_alive[f as usize] = false;
            for &w in &self.tris[f as usize] {
                self.vf[w as usize].retain(|&g| g != f);
            }
        }
        let moved = std::mem::take(&mut self.vf[ai]);
        for &f in &moved {
            for w in self.tris[f as usize].iter_mut() {
                if *w == a {
                    *w = b;
                }
            }
        }
        self.vf[bi].extend(moved);
        // Pole: keep the one closer to the new position (CGAL's rule).
        let pa = self.pole[ai];
        let pb = self.pole[bi];
        self.pole[bi] = match (pa, pb) {
            (Some(x), Some(y)) => {
                let dx = sub(&x, &p);
                let dy = sub(&y, &p);
                Some(if dot(&dx, &dx) < dot(&dy, &dy) { x } else { y })
            }
            (x, None) => x,
            (None, y) => y,
        };
        let ca = std::mem::take(&mut self.corr[ai]);
        self.corr[bi].extend(ca);
        self.fixed[bi] = self.fixed[bi] || self.fixed[ai];
        self.fixed[ai] = false;
        self.pole[ai] = None;
        self.v_alive[ai] = false;
        self.pos[bi] = p;
        self.version += 1;
    }

    /// Split edge `(s, t)` at `p`: the two incident triangles become four. Returns the new
    /// vertex.
    pub fn split(&mut self, s: u32, t: u32, p: Point) -> u32 {
        let m = self.pos.len() as u32;
        self.pos.push(p);
        self.v_alive.push(true);
        self.fixed.push(false);
        self.pole.push(None);
        self.corr.push(Vec::new());
        self.vf.push(Vec::new());
        for f in self.edge_faces(s, t) {
            let tri = self.tris[f as usize];
            // Rotate so that the edge is (tri[0], tri[1]) in the face's orientation.
            let r = (0..3)
                .find(|&k| {
                    let (x, y) = (tri[k], tri[(k + 1) % 3]);
                    (x == s && y == t) || (x == t && y == s)
                })
                .unwrap_or(0);
            let (x, y, k) = (tri[r], tri[(r + 1) % 3], tri[(r + 2) % 3]);
            // (x, y, k) -> (x, m, k) in place, plus new (m, y, k).
            self.tris[f as usize] = [x, m, k];
            self.vf[y as usize].retain(|&g| g != f);
            self.vf[m as usize].push(f);
            let g = self.tris.len() as u32;
            self.tris.push([m, y, k]);
            self.tri_alive.push(true);
            for w in [m, y, k] {
                self.vf[w as usize].push(g);
            }
        }
        self.version += 1;
        m
    }

    /// Drop dead vertices and faces, renumbering densely (order preserved).
    pub fn compact(&mut self) {
        let mut map = vec![u32::MAX; self.pos.len()];
        let mut n = 0u32;
        for (v, &a) in self.v_alive.iter().enumerate() {
            if a {
                map[v] = n;
                n += 1;
            }
        }
        fn retain_by<T>(data: &mut Vec<T>, alive: &[bool]) {
            let mut i = 0;
            data.retain(|_| {
                let k = alive[i];
                i += 1;
                k
            });
        }
        let alive = self.v_alive.clone();
        retain_by(&mut self.pos, &alive);
        retain_by(&mut self.fixed, &alive);
        retain_by(&mut self.pole, &alive);
        retain_by(&mut self.corr, &alive);
        let tri_alive = self.tri_alive.clone();
        retain_by(&mut self.tris, &tri_alive);
        for t in &mut self.tris {
            for v in t.iter_mut() {
                *v = map[*v as usize];
            }
        }
        self.tri_alive = vec![true; self.tris.len()];
        self.v_alive = vec![true; n as usize];
        let mut vf = vec![Vec::new(); n as usize];
        for (f, t) in self.tris.iter().enumerate() {
            for &v in t {
                vf[v as usize].push(f as u32);
            }
        }
        self.vf = vf;
    }

    /// Collapse every edge shorter than `min_len` (shortest first) whose collapse keeps the
    /// mesh manifold and that does not join two fixed vertices. Returns the number collapsed.
    pub fn collapse_short_edges(&mut self, min_len: f64) -> usize {
        let min2 = min_len * min_len;
        let mut count = 0;
        loop {
            let before = count;
            let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
            for (a, b) in self.edges() {
                let l = self.sq_len(a, b);
                if l < min2 && !(self.fixed[a as usize] && self.fixed[b as usize]) {
                    heap.push(Reverse((l.to_bits(), a, b)));
                }
            }
            while let Some(Reverse((lb, a, b))) = heap.pop() {
                if !self.v_alive[a as usize] || !self.v_alive[b as usize] {
                    continue;
                }
                let l = self.sq_len(a, b);
                if l.to_bits() != lb {
                    // Stale entry (an end point moved): re-queue with the current length.
                    if l < min2 && self.edge_faces(a, b).len() == 2 {
                        heap.push(Reverse((l.to_bits(), a, b)));
                    }
                    continue;
                }
                if self.fixed[a as usize] && self.fixed[b as usize] {
                    continue;
                }
                if !self.can_collapse(a, b) {
                    continue;
                }
                let (fa, fb) = (self.fixed[a as usize], self.fixed[b as usize]);
                let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
                // A fixed end point does not move; otherwise the midpoint.
                let (from, into, p) = if fa {
                    (b, a, pa)
                } else if fb {
                    (a, b, pb)
                } else {
                    (
                        a,
                        b,
                        [
                            0.5 * (pa[0] + pb[0]),
                            0.5 * (pa[1] + pb[1]),
                            0.5 * (pa[2] + pb[2]),
                        ],
                    )
                };
                self.collapse(from, into, p);
                count += 1;
                for w in self.neighbors(into) {
                    let l = self.sq_len(into, w);
                    if l < min2 && !(self.fixed[into as usize] && self.fixed[w as usize]) {
                        let (x, y) = if into < w { (into, w) } else { (w, into) };
                        heap.push(Reverse((l.to_bits(), x, y)));
                    }
                }
            }
            // Collapses refused by the link condition may become valid after others.
            if count == before {
                break;
            }
        }
        count
    }

    /// Coarsen before contraction: collapse edges shortest first (to their midpoints; edges
    /// refused by the link condition are skipped) until at most `target` vertices are live or
    /// the next edge is longer than `max_len`. Correspondence is carried along, so every
    /// original vertex keeps exactly one live vertex. Returns the number of collapses.
    pub fn coarsen(&mut self, target: usize, max_len: f64) -> usize {
        let max2 = max_len * max_len;
        let mut live = self.live_vertices();
        let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = self
            .edges()
            .into_iter()
            .map(|(a, b)| Reverse((self.sq_len(a, b).to_bits(), a, b)))
            .collect();
        let mut count = 0;
        while live > target {
            let Some(Reverse((lb, a, b))) = heap.pop() else {
                break;
            };
            if !self.v_alive[a as usize] || !self.v_alive[b as usize] {
                continue;
            }
            let l = self.sq_len(a, b);
            if l.to_bits() != lb {
                if self.edge_faces(a, b).len() == 2 {
                    heap.push(Reverse((l.to_bits(), a, b)));
                }
                continue;
            }
            if l > max2 {
                break;
            }
            if !self.can_collapse(a, b) {
                continue;
            }
            let (pa, pb) = (self.pos[a as usize], self.pos[b as usize]);
            let mid = [
                0.5 * (pa[0] + pb[0]),
                0.5 * (pa[1] + pb[1]),
                0.5 * (pa[2] + pb[2]),
            ];
            self.collapse(a, b, mid);
            live -= 1;
            count += 1;
            for w in self.neighbors(b) {
                let (x, y) = if b < w { (b, w) } else { (w, b) };
                heap.push(Reverse((self.sq_len(x, y).to_bits(), x, y)));
            }
        }
        count
    }

    /// Cosine of the angle at the corner opposite edge `k` (`tris[f][k] → tris[f][k + 1]`)
    /// of face `f`; +∞ (never split) when the face has an edge shorter than `zero`.
    fn opposite_cos(&self, f: usize, k: usize, zero: f64) -> f64 {
        let t = self.tris[f];
        let c = &self.pos[t[(k + 2) % 3] as usize];
        let u = sub(&self.pos[t[k] as usize], c);
        let v = sub(&self.pos[t[(k + 1) % 3] as usize], c);
        let (lu, lv) = (dot(&u, &u).sqrt(), dot(&v, &v).sqrt());
        let lw = self.sq_len(t[k], t[(k + 1) % 3]).sqrt();
        if lu < zero || lv < zero || lw < zero {
            return f64::INFINITY;
        }
        dot(&u, &v) / (lu * lv)
    }

    /// The other face on edge `(a, b)` of face `f`, and the slot of `b → a` in it.
    fn twin(&self, f: u32, a: u32, b: u32) -> Option<(u32, usize)> {
        for &g in &self.vf[a as usize] {
            if g == f {
                continue;
            }
            let t = self.tris[g as usize];
            for k in 0..3 {
                if t[k] == b && t[(k + 1) % 3] == a {
                    return Some((g, k));
                }
            }
        }
        None
    }

    /// One pass of splits over the edges of `faces`: every edge whose two opposite angles are
    /// at least `max_angle` (radians) is split at the projection onto it of the vertex
    /// opposite the larger angle. Returns the faces created or changed.
    fn split_pass(&mut self, faces: &[u32], max_angle: f64, zero: f64) -> Vec<u32> {
        let cmax = max_angle.cos();
        let mut to_split: Vec<(u32, u32, u32)> = Vec::new();
        for &f in faces {
            if !self.tri_alive[f as usize] {
                continue;
            }
            let t = self.tris[f as usize];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let cf = self.opposite_cos(f as usize, k, zero);
                if cf > cmax {
                    continue;
                }
                let Some((g, kg)) = self.twin(f, a, b) else {
                    continue;
                };
                let cg = self.opposite_cos(g as usize, kg, zero);
                if cg > cmax {
                    continue;
                }
                let opp = if cf < cg {
                    t[(k + 2) % 3]
                } else {
                    self.tris[g as usize][(kg + 2) % 3]
                };
                to_split.push((a.min(b), a.max(b), opp));
            }
        }
        to_split.sort_unstable();
        to_split.dedup_by_key(|x| (x.0, x.1));
        let mut dirty = Vec::new();
        for (s, t, k) in to_split {
            // Earlier splits in this pass may have removed the edge or the opposite vertex.
            let ef = self.edge_faces(s, t);
            if ef.len() != 2 || !ef.iter().any(|&f| self.tris[f as usize].contains(&k)) {
                continue;
            }
            let ps = self.pos[s as usize];
            let pt = self.pos[t as usize];
            let pk = self.pos[k as usize];
            let st = sub(&pt, &ps);
            let l2 = dot(&st, &st);
            if l2 == 0.0 {
                continue;
            }
            let u = (dot(&sub(&pk, &ps), &st) / l2).clamp(0.0, 1.0);
            let p = [ps[0] + u * st[0], ps[1] + u * st[1], ps[2] + u * st[2]];
            let m = self.split(s, t, p);
            dirty.extend_from_slice(&self.vf[m as usize]);
        }
        dirty.sort_unstable();
        dirty.dedup();
        dirty
    }

    /// Split until no edge qualifies (at most `max_passes` passes; later passes only revisit
    /// faces changed by the previous one). Returns the number of splits.
    pub fn split_faces(&mut self, max_angle: f64, zero: f64, max_passes: usize) -> usize {
        let before = self.pos.len();
        let mut faces: Vec<u32> = (0..self.tris.len() as u32)
            .filter(|&f| self.tri_alive[f as usize])
            .collect();
        for _ in 0..max_passes {
            if self.live_vertices() <= 3 || faces.is_empty() {
                break;
            }
            faces = self.split_pass(&faces, max_angle, zero);
        }
        self.pos.len() - before
    }

    /// Vertex adjacency as CSR (`offsets`, sorted neighbour lists) over all vertices.
    pub fn adjacency(&self) -> (Vec<usize>, Vec<u32>) {
        let n = self.pos.len();
        let mut off = Vec::with_capacity(n + 1);
        off.push(0);
        let mut adj = Vec::with_capacity(6 * n);
        let mut buf: Vec<u32> = Vec::with_capacity(32);
        for v in 0..n as u32 {
            buf.clear();
            for &f in &self.vf[v as usize] {
                for &w in &self.tris[f as usize] {
                    if w != v {
                        buf.push(w);
                    }
                }
            }
            buf.sort_unstable();
            buf.dedup();
            adj.extend_from_slice(&buf);
            off.push(adj.len());
        }
        (off, adj)
    }

    /// Check the structural invariants (closed, oriented, manifold edges; incidence lists
    /// consistent; correspondence a partition of `0..n_orig`). For tests and debugging.
    pub fn check(&self, n_orig: usize) -> std::result::Result<(), String> {
        let mut directed = std::collections::HashSet::new();
        for (f, t) in self.tris.iter().enumerate() {
            if !self.tri_alive[f] {
                continue;
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(format!("face {f} {t:?} repeats a vertex"));
            }
            for k in 0..3 {
                if !self.v_alive[t[k] as usize] {
                    return Err(format!("face {f} uses dead vertex {}", t[k]));
                }
                if !self.vf[t[k] as usize].contains(&(f as u32)) {
                    return Err(format!("face {f} missing from vf[{}]", t[k]));
                }
                if !directed.insert((t[k], t[(k + 1) % 3])) {
                    return Err(format!("half-edge {:?} used twice", (t[k], t[(k + 1) % 3])));
                }
            }
        }
        for &(a, b) in &directed {
            if !directed.contains(&(b, a)) {
                return Err(format!("edge ({a}, {b}) has no twin (open or misoriented)"));
            }
        }
        for (v, fs) in self.vf.iter().enumerate() {
            for &f in fs {
                if !self.tri_alive[f as usize] || !self.tris[f as usize].contains(&(v as u32)) {
                    return Err(format!("vf[{v}] lists face {f} wrongly"));
                }
            }
        }
        let mut seen = vec![false; n_orig];
        for (v, c) in self.corr.iter().enumerate() {
            if !c.is_empty() && !self.v_alive[v] {
                return Err(format!("dead vertex {v} keeps correspondence"));
            }
            for &o in c {
                if o as usize >= n_orig || seen[o as usize] {
                    return Err(format!("original vertex {o} listed twice or out of range"));
                }
                seen[o as usize] = true;
            }
        }
        if let Some(o) = seen.iter().position(|&s| !s) {
            return Err(format!("original vertex {o} lost"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Octahedron (6 vertices, 8 outward faces), scaled.
    fn octahedron(s: f64) -> MesoMesh {
        let pos = vec![
            [s, 0.0, 0.0],
            [-s, 0.0, 0.0],
            [0.0, s, 0.0],
            [0.0, -s, 0.0],
            [0.0, 0.0, s],
            [0.0, 0.0, -s],
        ];
        let tris = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let orig: Vec<u32> = (0..6).collect();
        MesoMesh::new(pos, tris, &orig, vec![None; 6])
    }

    #[test]
    fn collapse_keeps_manifold_until_tetrahedron() {
        let mut m = octahedron(1.0);
        m.check(6).unwrap();
        assert!(m.can_collapse(0, 2));
        m.collapse(0, 2, [0.5, 0.5, 0.0]);
        m.check(6).unwrap();
        assert_eq!(m.live_triangles(), 6);
        // Now 5 vertices; collapse down to a tetrahedron, then nothing more is allowed.
        let mut collapsed = 1;
        loop {
            let e = m.edges();
            let Some(&(a, b)) = e.iter().find(|&&(a, b)| m.can_collapse(a, b)) else {
                break;
            };
            m.collapse(a, b, m.pos[b as usize]);
            m.check(6).unwrap();
            collapsed += 1;
        }
        assert_eq!(collapsed, 2);
        assert_eq!(m.live_vertices(), 4);
        assert_eq!(m.live_triangles(), 4);
        m.compact();
        m.check(6).unwrap();
        assert_eq!(m.pos.len(), 4);
        // Correspondence: 6 original vertices over 4 live ones.
        assert_eq!(m.corr.iter().map(|c| c.len()).sum::<usize>(), 6);
    }

    #[test]
    fn split_preserves_orientation_and_area() {
        let mut m = octahedron(1.0);
        let a0 = m.area();
        let v = m.split(0, 2, [0.5, 0.5, 0.0]);
        m.check(6).unwrap();
        assert_eq!(m.live_triangles(), 10);
        assert_eq!(m.neighbors(v).len(), 4);
        assert!((m.area() - a0).abs() < 1e-12);
    }

    #[test]
    fn flat_pair_is_split() {
        // Move both apexes next to the midpoint of edge (0, 2): the two faces on that edge
        // get angles near 166° opposite it.
        let mut m = octahedron(1.0);
        m.pos[4] = [0.45, 0.45, 0.05];
        m.pos[5] = [0.45, 0.45, -0.05];
        let n = m.split_faces(110f64.to_radians(), 1e-7, 10);
        assert!(n > 0);
        m.check(6).unwrap();
        // No edge left with both opposite angles above the threshold.
        let cmax = 110f64.to_radians().cos();
        for (f, t) in m.tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (g, kg) = m.twin(f as u32, a, b).unwrap();
                let both = m.opposite_cos(f, k, 1e-7) <= cmax
                    && m.opposite_cos(g as usize, kg, 1e-7) <= cmax;
                assert!(!both, "edge ({a}, {b}) still flat on both sides");
            }
        }
    }

    /// Octahedron subdivided `n` times (each triangle into 4), projected on the unit sphere.
    fn sphere(n: usize) -> MesoMesh {
        let o = octahedron(1.0);
        let (mut pos, mut tris) = (o.pos, o.tris);
        for _ in 0..n {
            let mut mid = std::collections::HashMap::new();
            let mut next = Vec::new();
            for t in &tris {
                let mut m = [0u32; 3];
                for k in 0..3 {
                    let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                    m[k] = *mid.entry((a, b)).or_insert_with(|| {
                        let (p, q) = (pos[a as usize], pos[b as usize]);
                        let c: Point = [p[0] + q[0], p[1] + q[1], p[2] + q[2]];
                        let l = dot(&c, &c).sqrt();
                        pos.push([c[0] / l, c[1] / l, c[2] / l]);
                        pos.len() as u32 - 1
                    });
                }
                next.push([t[0], m[0], m[2]]);
                next.push([m[0], t[1], m[1]]);
                next.push([m[2], m[1], t[2]]);
                next.push([m[0], m[1], m[2]]);
            }
            tris = next;
        }
        let n = pos.len();
        let orig: Vec<u32> = (0..n as u32).collect();
        MesoMesh::new(pos, tris, &orig, vec![None; n])
    }

    #[test]
    fn coarsening_keeps_manifold_and_correspondence() {
        let mut m = sphere(4);
        let n = m.pos.len();
        m.check(n).unwrap();
        let c = m.coarsen(200, 10.0);
        assert!(c > 0);
        assert_eq!(m.live_vertices(), 200);
        m.check(n).unwrap();
        m.compact();
        m.check(n).unwrap();
        // Closed genus-0 surface: V - E + F = 2.
        let e = m.edges().len() as i64;
        assert_eq!(m.pos.len() as i64 - e + m.tris.len() as i64, 2);
        // With a length bound: every edge left shorter than it is refused by the link
        // condition.
        let mut m = sphere(4);
        let bound = 0.15;
        m.coarsen(0, bound);
        m.check(n).unwrap();
        for (a, b) in m.edges() {
            if m.sq_len(a, b) < bound * bound {
                assert!(
                    !m.can_collapse(a, b),
                    "edge ({a}, {b}) could still collapse"
                );
            }
        }
    }

    #[test]
    fn short_edges_collapse() {
        let mut m = octahedron(1.0);
        // Move vertex 4 close to 0: edge (0,4) becomes short.
        m.pos[4] = [0.99, 0.0, 0.01];
        let n = m.collapse_short_edges(0.1);
        assert_eq!(n, 1);
        m.check(6).unwrap();
        let e = m.edges();
        assert!(e.iter().all(|&(a, b)| m.sq_len(a, b) >= 0.01));
    }
}
