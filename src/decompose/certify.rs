//! Star-shapedness certificates of the parts of a decomposition, re-derived from the mesh,
//! the part of each tet and the guard positions alone (no stored flag is trusted).
//!
//! A part `P` (a union of tets) is star-shaped w.r.t. `g` iff `g` lies on the inner side or on
//! the plane of every outward boundary face of `P`: the kernel of a polyhedron is the
//! intersection of its faces' inner half-spaces. (If a ray from `g` entered `P` it would cross
//! some boundary face from its outer side; generic rays cross faces in their interiors, and
//! the set of points of `P` seen from `g` is closed.) The same argument shows that a point
//! strictly on the inner side of every boundary face lies in the interior of `P` and of its
//! kernel: such a point is a valid centre for the ball map.
//!
//! For every part the certificate records: the number of tets; the face-connected components
//! (union-find over the interior faces of the part); every outward boundary face checked with
//! exact [`orient3d`](crate::geometry::predicates::orient3d) (how many have the guard on their plane, how many strictly outside —
//! a violation — and the first violating `(tet, face)`); whether the guard lies in a closed
//! tet of the part (exact location); optionally the same test for a centre point (strictly
//! inside every boundary face and inside the part).
//!
//! Cost: O(n log n) for the adjacency (the public entry points recompute it), then O(n)
//! exact tests over the n tets, parallel over tets and deterministic (counts are sums, the
//! first violation is the smallest).

use super::run::Run;
use super::CentreSource;
use crate::error::{Error, Result};
use crate::geometry::predicates::Sign;
use crate::kernel::{self, point_in_tets};
use crate::mesh::{validate, Point, TetMesh, NONE};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Instant;

/// The star-shapedness certificate of one part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// Part id.
    pub part: u32,
    /// Number of tets of the part.
    pub tets: usize,
    /// Face-connected components of the part (1 for a valid part).
    pub components: usize,
    /// `components == 1`.
    pub face_connected: bool,
    /// Outward boundary faces of the part checked against the guard.
    pub faces_checked: usize,
    /// Boundary faces whose plane contains the guard.
    pub faces_on_plane: usize,
    /// Boundary faces with the guard strictly on their outer side.
    pub faces_violated: usize,
    /// The first violating face as `(tet, local face)`.
    pub first_violation: Option<(u32, u8)>,
    /// The guard lies in a closed tet of the part.
    pub guard_inside: bool,
    /// Star-shaped w.r.t. the guard: non-empty, face-connected, guard inside, no violation.
    pub certified: bool,
    /// Certified with the guard strictly inside every boundary face (the guard is then in
    /// the interior of the kernel).
    pub strict: bool,
    /// When a centre was given: it lies strictly inside every boundary face and in the part.
    pub centre_strict: Option<bool>,
}

/// Certify every part of `part_of_tet` (one part id per tet, `0..guards.len()`) against its
/// guard position `guards[p]`. Recomputes the adjacency from `mesh`. Errors on a malformed
/// mesh or a part id out of range.
pub fn certify(mesh: &TetMesh, part_of_tet: &[u32], guards: &[Point]) -> Result<Vec<Certificate>> {
    certify_inner(mesh, part_of_tet, guards, None)
}

/// [`certify`], also testing one centre point per part (`centre_strict`).
pub fn certify_with_centres(
    mesh: &TetMesh,
    part_of_tet: &[u32],
    guards: &[Point],
    centres: &[Point],
) -> Result<Vec<Certificate>> {
    if centres.len() != guards.len() {
        return Err(Error::invalid(
            "decomposition",
            format!("{} centres given for {} parts", centres.len(), guards.len()),
        ));
    }
    certify_inner(mesh, part_of_tet, guards, Some(centres))
}

fn certify_inner(
    mesh: &TetMesh,
    part_of_tet: &[u32],
    guards: &[Point],
    centres: Option<&[Point]>,
) -> Result<Vec<Certificate>> {
    validate::check_tet_indices(mesh)?;
    if part_of_tet.len() != mesh.tets.len() {
        return Err(Error::invalid(
            "decomposition",
            format!(
                "{} part ids for {} tets",
                part_of_tet.len(),
                mesh.tets.len()
            ),
        ));
    }
    if let Some(t) = part_of_tet.iter().position(|&p| p as usize >= guards.len()) {
        return Err(Error::invalid(
            "decomposition",
            format!(
                "tet {t} has part {} but there are only {} guards",
                part_of_tet[t],
                guards.len()
            ),
        ));
    }
    let adj = mesh.adjacency()?;
    Ok(audit(mesh, &adj.neighbors, part_of_tet, guards, centres))
}

/// Per-part face counts for one test point.
#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    checked: usize,
    on_plane: usize,
    violated: usize,
    first: Option<(u32, u8)>,
    centre_bad: usize,
}

impl Counts {
    fn add(&mut self, o: &Counts) {
        self.checked += o.checked;
        self.on_plane += o.on_plane;
        self.violated += o.violated;
        self.centre_bad += o.centre_bad;
        if self.first.is_none() {
            self.first = o.first;
        }
    }
}

#[inline]
pub(crate) fn face_sign(mesh: &TetMesh, t: usize, i: usize, p: &Point) -> Sign {
    kernel::side(&mesh.positions, &mesh.face(t, i), p)
}

/// Certificates of all parts `0..guards.len()` given the face adjacency. Tets with part
/// `NONE` belong to no part.
pub(crate) fn audit(
    mesh: &TetMesh,
    neighbors: &[[u32; 4]],
    part_of_tet: &[u32],
    guards: &[Point],
    centres: Option<&[Point]>,
) -> Vec<Certificate> {
    let np = guards.len();
    let n = mesh.tets.len();
    const CHUNK: usize = 4096;
    let partials: Vec<(Vec<Counts>, Vec<bool>, Vec<bool>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut counts = vec![Counts::default(); np];
            let mut inside = vec![false; np];
            let mut centre_in = vec![false; np];
            for t in c * CHUNK..((c + 1) * CHUNK).min(n) {
                let p = part_of_tet[t];
                if p == NONE {
                    continue;
                }
                let pu = p as usize;
                let g = &guards[pu];
                for i in 0..4 {
                    let nb = neighbors[t][i];
                    if nb != NONE && part_of_tet[nb as usize] == p {
                        continue;
                    }
                    let cnt = &mut counts[pu];
                    cnt.checked += 1;
                    match face_sign(mesh, t, i, g) {
                        Sign::Negative => {}
                        Sign::Zero => cnt.on_plane += 1,
                        Sign::Positive => {
                            cnt.violated += 1;
                            if cnt.first.is_none() {
                                cnt.first = Some((t as u32, i as u8));
                            }
                        }
                    }
                    if let Some(cs) = centres {
                        if face_sign(mesh, t, i, &cs[pu]) != Sign::Negative {
                            cnt.centre_bad += 1;
                        }
                    }
                }
                if !inside[pu] && point_in_tets(mesh, [t as u32], g) {
                    inside[pu] = true;
                }
                if let Some(cs) = centres {
                    if !centre_in[pu] && point_in_tets(mesh, [t as u32], &cs[pu]) {
                        centre_in[pu] = true;
                    }
                }
            }
            (counts, inside, centre_in)
        })
        .collect();
    let mut counts = vec![Counts::default(); np];
    let mut inside = vec![false; np];
    let mut centre_in = vec![false; np];
    for (c, i, ci) in partials {
        for p in 0..np {
            counts[p].add(&c[p]);
            inside[p] |= i[p];
            centre_in[p] |= ci[p];
        }
    }
    let (sizes, components) = part_components(neighbors, part_of_tet, np);
    (0..np)
        .map(|p| {
            let c = &counts[p];
            let certified = sizes[p] > 0 && components[p] == 1 && c.violated == 0 && inside[p];
            Certificate {
                part: p as u32,
                tets: sizes[p],
                components: components[p],
                face_connected: components[p] == 1,
                faces_checked: c.checked,
                faces_on_plane: c.on_plane,
                faces_violated: c.violated,
                first_violation: c.first,
                guard_inside: inside[p],
                certified,
                strict: certified && c.on_plane == 0,
                centre_strict: centres.map(|_| sizes[p] > 0 && c.centre_bad == 0 && centre_in[p]),
            }
        })
        .collect()
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

/// Tets and face-connected components of every part.
fn part_components(
    neighbors: &[[u32; 4]],
    part_of_tet: &[u32],
    np: usize,
) -> (Vec<usize>, Vec<usize>) {
    let n = part_of_tet.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    for t in 0..n {
        let p = part_of_tet[t];
        if p == NONE {
            continue;
        }
        for &nb in &neighbors[t] {
            if nb != NONE && (nb as usize) > t && part_of_tet[nb as usize] == p {
                let (a, b) = (find(&mut parent, t as u32), find(&mut parent, nb));
                if a != b {
                    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                    parent[hi as usize] = lo;
                }
            }
        }
    }
    let mut sizes = vec![0usize; np];
    let mut comps = vec![0usize; np];
    for t in 0..n {
        let p = part_of_tet[t];
        if p == NONE {
            continue;
        }
        sizes[p as usize] += 1;
        if find(&mut parent, t as u32) == t as u32 {
            comps[p as usize] += 1;
        }
    }
    (sizes, comps)
}

/// Outward boundary faces (vertex triples) of the set of tets `tets`, membership given by
/// `member`.
pub(crate) fn boundary_faces(
    mesh: &TetMesh,
    neighbors: &[[u32; 4]],
    tets: &[u32],
    member: impl Fn(u32) -> bool,
) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for &t in tets {
        for i in 0..4 {
            let nb = neighbors[t as usize][i];
            if nb == NONE || !member(nb) {
                out.push(mesh.face(t as usize, i));
            }
        }
    }
    out
}

/// Repair part `part` (tets `tets`, ascending) for guard `g`: remove tets until the rest is
/// closed under the strict face rule (every face with `g` on its outer side or its plane has
/// the part on its other side). The rest has `g` strictly inside every boundary face (and is
/// empty unless it holds `g`'s whole star). Removed tets get part `NONE` and are returned.
pub(crate) fn strict_closure(
    mesh: &TetMesh,
    neighbors: &[[u32; 4]],
    colour: &mut [u32],
    part: u32,
    tets: &[u32],
    g: &Point,
) -> Vec<u32> {
    let bad = |colour: &[u32], t: u32| -> bool {
        (0..4).any(|i| {
            let nb = neighbors[t as usize][i];
            let outside = nb == NONE || colour[nb as usize] != part;
            outside && face_sign(mesh, t as usize, i, g) != Sign::Negative
        })
    };
    let mut removed = Vec::new();
    let mut stack: Vec<u32> = tets.iter().copied().filter(|&t| bad(colour, t)).collect();
    while let Some(t) = stack.pop() {
        if colour[t as usize] != part {
            continue;
        }
        if !bad(colour, t) {
            continue;
        }
        colour[t as usize] = NONE;
        removed.push(t);
        for &nb in &neighbors[t as usize] {
            if nb != NONE && colour[nb as usize] == part {
                stack.push(nb);
            }
        }
    }
    removed.sort_unstable();
    removed
}

/// Step 5 of [`decompose`](super::decompose()).
impl Run<'_> {
    /// Certify the parts of the guards `parts` (ascending) exactly; a part that fails, or is
    /// not strict and has no verified point strictly inside its kernel, is reduced to its
    /// largest subset closed under the strict face rule ([`strict_closure`]) and the removed
    /// tets return to the leftovers. A strict kernel point found on the way becomes the
    /// guard's centre. Counts the repairs in `stats`.
    pub(super) fn certify_and_repair(&mut self, parts: &[u32]) {
        let t = Instant::now();
        let (ed, colour, metas) = (&self.ed, &mut self.colour, &mut self.metas);
        let positions: Vec<Point> = metas.iter().map(|m| m.position).collect();
        let certs = audit(&ed.mesh, &ed.neighbors, colour, &positions, None);
        let mut tets_of: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        for (t, &p) in colour.iter().enumerate() {
            if p != NONE && parts.binary_search(&p).is_ok() {
                tets_of.entry(p).or_default().push(t as u32);
            }
        }
        for (p, tets) in tets_of {
            let c = &certs[p as usize];
            let mut ok = c.certified;
            if ok && !c.strict {
                // The guard is on some boundary planes: the part needs a verified interior
                // point.
                let col: &[u32] = colour;
                let faces =
                    boundary_faces(&ed.mesh, &ed.neighbors, &tets, |t| col[t as usize] == p);
                let found = if self.opts.chebyshev {
                    kernel::verified_centre(&ed.mesh, &faces, &tets)
                } else {
                    None
                };
                match found {
                    Some((x, r)) => {
                        metas[p as usize].centre = Some((x, CentreSource::Chebyshev, r))
                    }
                    None => ok = false,
                }
            }
            if !ok {
                let g = metas[p as usize].position;
                let gone = strict_closure(&ed.mesh, &ed.neighbors, colour, p, &tets, &g);
                self.stats.repaired_parts += 1;
                self.stats.repaired_tets += gone.len();
                metas[p as usize].centre = None;
            }
        }
        self.timings.certify += t.elapsed().as_secs_f64();
    }
}
