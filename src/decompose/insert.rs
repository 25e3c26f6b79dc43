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

use super::run::{GuardMeta, Run};
use super::GuardOrigin;
use crate::error::{Error, Result};
use crate::geometry::locate::{point_in_tet, InTet, TetLocator};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh, NONE, TET_FACES};
use std::collections::HashMap;
use std::time::Instant;

/// Where a point lies relative to a tet mesh (decided exactly).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Located {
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
    /// Tets whose origin is not given by the records above: tets of a cone re-mesh
    /// ([`MeshEditor::cone`]) map to [`NONE`].
    origin_override: HashMap<u32, u32>,
    /// Unused tet slots (freed by a cone re-mesh with fewer tets than it replaced), descending;
    /// [`MeshEditor::compact`] drops them.
    free: Vec<u32>,
    /// Whether a cone re-mesh happened (point location is then off).
    remeshed: bool,
}

/// A saved [`MeshEditor`] state ([`MeshEditor::snapshot`]).
#[derive(Clone)]
pub(crate) struct EditorState {
    mesh: TetMesh,
    neighbors: Vec<[u32; 4]>,
    extra: HashMap<u32, Vec<u32>>,
    origin_extra: Vec<u32>,
    origin_override: HashMap<u32, u32>,
    free: Vec<u32>,
    remeshed: bool,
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
            origin_override: HashMap::new(),
            free: Vec::new(),
            remeshed: false,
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
            origin_override: self.origin_override.clone(),
            free: self.free.clone(),
            remeshed: self.remeshed,
        }
    }

    /// Undo every edit since `state` was taken.
    pub fn restore(&mut self, state: EditorState) {
        self.mesh = state.mesh;
        self.neighbors = state.neighbors;
        self.extra = state.extra;
        self.origin_extra = state.origin_extra;
        self.origin_override = state.origin_override;
        self.free = state.free;
        self.remeshed = state.remeshed;
    }

    /// Number of vertices of the original mesh.
    pub fn input_vertices(&self) -> usize {
        self.n_original_vertices
    }

    /// The tet of the original mesh that tet `t` was split from (itself if never split).
    pub fn origin(&self, t: u32) -> u32 {
        if let Some(&o) = self.origin_override.get(&t) {
            o
        } else if (t as usize) < self.n_original {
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
        if self.remeshed {
            return Err(Error::stage(
                "decompose",
                format!("internal: {what} inserted after a cone re-mesh (location no longer sees every tet)"),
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

    /// Re-mesh the tets `region` (a part: its boundary a closed surface) as the cone from
    /// `apex` over the region's boundary faces: one tet per boundary face, the face's tet with
    /// the vertex opposite the face replaced by the apex. The apex becomes a new vertex, or
    /// reuses a vertex of the region at exactly that point; vertices strictly inside the region
    /// are no longer used. Refused (`None`, nothing changed) unless every cone tet is
    /// positively oriented by exact [`orient3d`] on the apex as given (the apex strictly on
    /// the inner side of every boundary face) and the faces through the apex pair up (a
    /// closed, edge-manifold boundary). On success returns the cone tets: the region's slots
    /// are reused first (ascending), then freed slots, then new ones; slots left over are
    /// freed. Cone tets keep the label of their face's tet and have origin [`NONE`]. After a
    /// cone re-mesh the editor no longer locates points ([`MeshEditor::insert`] refuses).
    /// Cost: O(r log r) for a region with `r` boundary faces.
    pub fn cone(&mut self, region: &[u32], apex: &Point) -> Option<Vec<u32>> {
        let inside: std::collections::HashSet<u32> = region.iter().copied().collect();
        let mut region: Vec<u32> = region.to_vec();
        region.sort_unstable();
        region.dedup();
        // Boundary faces (tet, face, tet across or NONE), and the apex vertex.
        let mut base: Vec<(u32, usize, u32)> = Vec::new();
        let mut apex_v = None;
        for &t in &region {
            for i in 0..4 {
                let n = self.neighbors[t as usize][i];
                if n == NONE || !inside.contains(&n) {
                    base.push((t, i, n));
                }
                let v = self.mesh.tets[t as usize][i];
                if self.mesh.positions[v as usize] == *apex {
                    apex_v = Some(v);
                }
            }
        }
        if base.is_empty() {
            return None;
        }
        let apex_id = apex_v.unwrap_or(self.mesh.positions.len() as u32);
        let cone: Vec<[u32; 4]> = base
            .iter()
            .map(|&(t, i, _)| {
                let mut v = self.mesh.tets[t as usize];
                v[i] = apex_id;
                v
            })
            .collect();
        for &(t, i, _) in &base {
            let q = self.mesh.corners(t as usize);
            let mut c = [q[0], q[1], q[2], q[3]];
            c[i] = apex;
            if orient3d(c[0], c[1], c[2], c[3]) != Sign::Positive {
                return None;
            }
        }
        // Faces through the apex, paired by their vertex sets.
        let mut inner: Vec<([u32; 3], usize, usize)> = Vec::with_capacity(3 * cone.len());
        for (k, (&(_, i, _), cv)) in base.iter().zip(&cone).enumerate() {
            for j in (0..4).filter(|&j| j != i) {
                let f = TET_FACES[j];
                let mut key = [cv[f[0]], cv[f[1]], cv[f[2]]];
                key.sort_unstable();
                inner.push((key, k, j));
            }
        }
        inner.sort_unstable();
        let mut pairs = Vec::with_capacity(inner.len() / 2);
        let mut a = 0;
        while a < inner.len() {
            let b = a + 1;
            let paired = b < inner.len() && inner[a].0 == inner[b].0;
            let third = b + 1 < inner.len() && inner[b + 1].0 == inner[a].0;
            if !paired || third {
                return None;
            }
            pairs.push(((inner[a].1, inner[a].2), (inner[b].1, inner[b].2)));
            a += 2;
        }
        // The slot of each outer neighbour's face towards the region, read before any write.
        let mut back: Vec<Option<usize>> = Vec::with_capacity(base.len());
        for &(t, _, n) in &base {
            back.push(if n == NONE {
                None
            } else {
                Some(self.neighbors[n as usize].iter().position(|&x| x == t)?)
            });
        }
        // Commit.
        if apex_v.is_none() {
            self.mesh.positions.push(*apex);
        }
        self.remeshed = true;
        let labels: Vec<i32> = match &self.mesh.labels {
            Some(l) => base.iter().map(|&(t, _, _)| l[t as usize]).collect(),
            None => Vec::new(),
        };
        let mut slots: Vec<u32> = Vec::with_capacity(cone.len());
        let mut reuse = region.iter().copied();
        for _ in 0..cone.len() {
            let s = match reuse.next().or_else(|| self.free.pop()) {
                Some(s) => s,
                None => {
                    let s = self.mesh.tets.len() as u32;
                    self.mesh.tets.push([apex_id; 4]);
                    self.neighbors.push([NONE; 4]);
                    if let Some(l) = self.mesh.labels.as_mut() {
                        l.push(0);
                    }
                    if s as usize >= self.n_original {
                        self.origin_extra.push(NONE);
                    }
                    s
                }
            };
            slots.push(s);
        }
        for s in reuse {
            self.mesh.tets[s as usize] = [apex_id; 4];
            self.neighbors[s as usize] = [NONE; 4];
            self.origin_override.insert(s, NONE);
            self.free.push(s);
        }
        self.free.sort_unstable_by(|a, b| b.cmp(a));
        for (k, &s) in slots.iter().enumerate() {
            let (_, i, n) = base[k];
            self.mesh.tets[s as usize] = cone[k];
            if let Some(l) = self.mesh.labels.as_mut() {
                l[s as usize] = labels[k];
            }
            self.origin_override.insert(s, NONE);
            let mut nb = [NONE; 4];
            nb[i] = n;
            self.neighbors[s as usize] = nb;
            if let Some(j) = back[k] {
                self.neighbors[n as usize][j] = s;
            }
        }
        for &((ka, ja), (kb, jb)) in &pairs {
            self.neighbors[slots[ka] as usize][ja] = slots[kb];
            self.neighbors[slots[kb] as usize][jb] = slots[ka];
        }
        Some(slots)
    }

    /// Drop the slots freed by [`MeshEditor::cone`]: tets, adjacency, labels and `colour`
    /// (one entry per tet) are renumbered in order; origins are kept. Location stays off.
    pub fn compact(&mut self, colour: &mut Vec<u32>) {
        if self.free.is_empty() {
            return;
        }
        let n = self.mesh.tets.len();
        let mut dead = vec![false; n];
        for &s in &self.free {
            dead[s as usize] = true;
        }
        let mut new_id = vec![NONE; n];
        let mut kept = 0u32;
        for t in 0..n {
            if !dead[t] {
                new_id[t] = kept;
                kept += 1;
            }
        }
        let origins: Vec<u32> = (0..n as u32)
            .filter(|&t| !dead[t as usize])
            .map(|t| self.origin(t))
            .collect();
        let keep = |t: &usize| !dead[*t];
        self.mesh.tets = (0..n).filter(keep).map(|t| self.mesh.tets[t]).collect();
        self.neighbors = (0..n)
            .filter(keep)
            .map(|t| self.neighbors[t].map(|u| if u == NONE { NONE } else { new_id[u as usize] }))
            .collect();
        if let Some(l) = self.mesh.labels.as_mut() {
            *l = (0..n).filter(keep).map(|t| l[t]).collect();
        }
        *colour = (0..n).filter(keep).map(|t| colour[t]).collect();
        // Every tet's origin now comes from the records of appended tets.
        self.n_original = 0;
        self.origin_extra = origins;
        self.origin_override.clear();
        self.extra.clear();
        self.free.clear();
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

/// Step 1 of [`decompose`](super::decompose()), and the later insertions of guards found by
/// the steps.
impl Run<'_> {
    /// Insert every input guard as a mesh vertex; a guard at the vertex of an earlier one is
    /// a duplicate and shares its entry of `metas`.
    pub(super) fn insert_input_guards(&mut self, guards: &[Point]) -> Result<()> {
        let t0 = Instant::now();
        let bar = self.progress.stage("insert guards", guards.len() as u64);
        for (i, g) in guards.iter().enumerate() {
            let ins = self.ed.insert(g, &format!("guard {i}"))?;
            if ins.created {
                self.stats.inserted_vertices += 1;
            }
            if let Some(k) = self.metas.iter().position(|m| m.vertex == ins.vertex) {
                self.stats.duplicate_guards += 1;
                self.input_meta.push(Some(k as u32));
            } else {
                self.input_meta.push(Some(self.metas.len() as u32));
                let origin = GuardOrigin::Input { index: i as u32 };
                self.metas.push(GuardMeta::new(ins.vertex, *g, origin));
            }
            bar.inc(1);
        }
        bar.finish();
        self.timings.insert = t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Insert guard `k` if it is not a mesh vertex yet, keeping `colour` per tet.
    pub(super) fn insert_guard(&mut self, k: usize) -> Result<()> {
        if self.metas[k].vertex != NONE {
            return Ok(());
        }
        let ins = self.ed.insert(&self.metas[k].position, "leftover guard")?;
        if ins.created {
            self.stats.inserted_vertices += 1;
        }
        self.colour.resize(self.ed.mesh.tets.len(), NONE);
        for &(child, parent) in &ins.children {
            self.colour[child as usize] = self.colour[parent as usize];
        }
        self.metas[k].vertex = ins.vertex;
        Ok(())
    }

    /// After the global rounds: insert the guards that won a part (their home tet, strictly
    /// containing them, is in their part: one-rings are merged first). Returns those guards,
    /// ascending.
    pub(super) fn insert_winners(&mut self) -> Result<Vec<u32>> {
        let t = Instant::now();
        let mut has_part = vec![false; self.metas.len()];
        for &c in &self.colour {
            if c != NONE {
                has_part[c as usize] = true;
            }
        }
        for k in 0..self.metas.len() {
            if has_part[k] {
                self.insert_guard(k)?;
            }
        }
        self.timings.insert += t.elapsed().as_secs_f64();
        Ok((0..self.metas.len() as u32)
            .filter(|&k| has_part[k as usize])
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_tets() -> TetMesh {
        // Two tets sharing face (1, 2, 3).
        let mut m = crate::test_fixtures::two_tets();
        m.labels = Some(vec![7, 9]);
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

    #[test]
    fn cone_remesh_reuses_and_frees_slots_and_compacts_to_a_conforming_mesh() {
        let m = crate::shapes::kuhn_grid([5, 5, 5], [0.0; 3], [5.0; 3], |_| true);
        let n0 = m.tets.len();
        let mut ed = editor(&m);
        let centroid = |ed: &MeshEditor, t: usize| {
            let c = ed.mesh.corners(t);
            [0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4.0)
        };
        let within = |p: &[f64; 3], lo: f64, hi: f64| p.iter().all(|&x| lo < x && x < hi);
        let block: Vec<u32> = (0..n0)
            .filter(|&t| within(&centroid(&ed, t), 1.0, 4.0))
            .map(|t| t as u32)
            .collect();
        assert_eq!(block.len(), 27 * 6);
        // Refused: an apex outside the block's kernel changes nothing.
        let before = ed.mesh.tets.clone();
        assert!(ed.cone(&block, &[0.5, 0.5, 0.5]).is_none());
        assert_eq!(ed.mesh.tets, before);
        // 162 tets -> 108 cone tets (6 faces x 9 squares x 2 triangles): 54 slots freed.
        let cone = ed.cone(&block, &[2.5, 2.5, 2.5]).expect("convex block");
        assert_eq!(cone.len(), 108);
        assert_eq!(ed.mesh.tets.len(), n0);
        // One corner cell: 6 tets -> 12 cone tets, 6 of them in freed slots.
        let cell: Vec<u32> = (0..n0)
            .filter(|&t| within(&centroid(&ed, t), 0.0, 1.0))
            .map(|t| t as u32)
            .collect();
        assert_eq!(cell.len(), 6);
        let cone2 = ed.cone(&cell, &[0.5, 0.25, 0.5]).expect("convex cell");
        assert_eq!(cone2.len(), 12);
        assert_eq!(ed.mesh.tets.len(), n0, "freed slots are reused first");
        assert!(cone.iter().chain(&cone2).all(|&t| ed.origin(t) == NONE));
        assert!(
            ed.insert(&[4.5, 4.5, 4.5], "guard").is_err(),
            "no location after a cone"
        );
        let mut colour: Vec<u32> = (0..ed.mesh.tets.len() as u32).collect();
        ed.compact(&mut colour);
        assert_eq!(ed.mesh.tets.len(), n0 - 54 + 6);
        assert_eq!(colour.len(), ed.mesh.tets.len());
        check_consistent(&ed);
        let volume: f64 = (0..ed.mesh.tets.len())
            .map(|t| {
                let c = ed.mesh.corners(t);
                crate::math::tet_volume(c[0], c[1], c[2], c[3])
            })
            .sum();
        assert!((volume - 125.0).abs() < 1e-9, "{volume}");
        // Tets outside both regions keep their input tet; the cone tets have none.
        let kept = (0..ed.mesh.tets.len() as u32)
            .filter(|&t| ed.origin(t) != NONE)
            .count();
        assert_eq!(kept, n0 - 162 - 6);
        for t in 0..ed.mesh.tets.len() as u32 {
            let o = ed.origin(t);
            if o != NONE {
                assert_eq!(ed.mesh.tets[t as usize], m.tets[o as usize]);
                assert_eq!(colour[t as usize], o, "colour follows its tet");
            }
        }
    }
}
