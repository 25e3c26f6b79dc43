//! Guard candidates: skeleton nodes plus points resampled along skeleton edges (and/or the
//! interior vertices of a tet mesh), every one verified **strictly inside** the solid with
//! the exact point-in-solid test; then coverage repair, which adds candidates until every
//! boundary vertex is seen by one (paper §3.2: "if a coarsely sampled skeleton can not cover
//! the entire V, we can include all those invisible vertices into the skeleton point set" —
//! here the new points are strictly inside, near the unseen vertex, not on it).
//!
//! Provenance of each candidate is recorded ([`Provenance`]), and a candidate graph along
//! the skeleton ([`Candidates::adjacency`]) lets the hierarchical guard solver move a guard to
//! its neighbours.
//!
//! Repair: for an unseen boundary vertex `v`, with a tet mesh, the centroid of the largest
//! tet incident to `v` is proposed when it is exactly inside that tet — a point of a tet's
//! interior sees each of the tet's vertices (the open segment lies in the open tet, which no
//! boundary face meets), so one round suffices; without a tet mesh (or as a fallback), points
//! `v + h·d` with `d` toward `v`'s inner pole, along the inward normal, or under an incident
//! face, with `h` halved every round. Proposals are checked with the caller's exact
//! visibility and kept greedily (most newly seen vertices first).
//!
//! Cost: sampling O(E + S log n) (S samples, one exact point-in-solid query each);
//! repair: one visibility call on the candidates, then one per round on the proposals.

use super::{strictly_inside, Skeleton};
use crate::error::{Error, Result};
use crate::geometry::locate::SolidLocator;
use crate::geometry::locate::{point_in_tet, InTet};
use crate::math::{dot, normalize, sub, tet_volume, tri_normal, Csr, Point};
use crate::mesh::{Surface, TetMesh, NONE};
use crate::progress::Progress;
use crate::visibility::VisibilityMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Where candidates come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CandidateSource {
    /// Skeleton nodes and samples along skeleton edges.
    #[default]
    Skeleton,
    /// Interior vertices of the tet mesh.
    TetVertices,
    /// Both of the above.
    Both,
}

/// How a candidate was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Provenance {
    SkeletonNode,
    EdgeSample,
    TetVertex,
    Repair,
    /// Priced in by column generation ([`crate::guard::colgen`]).
    Priced,
}

/// Options of [`candidates`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateOptions {
    pub source: CandidateSource,
    /// Wanted number of skeleton candidates (nodes + edge samples) when `spacing` is unset.
    pub target_count: usize,
    /// Distance between samples along skeleton edges (absolute). Unset: total skeleton
    /// length / (target_count − nodes).
    pub spacing: Option<f64>,
}

impl Default for CandidateOptions {
    fn default() -> Self {
        CandidateOptions {
            source: CandidateSource::Skeleton,
            target_count: 1000,
            spacing: None,
        }
    }
}

/// A tet mesh of the same solid, with the map from surface vertex ids to tet-mesh vertex ids
/// (for a mesh from `TetMesh::boundary`, its `to_mesh`; for a boundary-preserving
/// tetrahedralization of the surface, the identity).
#[derive(Clone, Copy, Debug)]
pub struct TetInput<'a> {
    pub mesh: &'a TetMesh,
    pub surface_to_mesh: &'a [u32],
}

/// Counters of candidate generation and repair.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CandidateStats {
    pub skeleton_nodes: usize,
    pub edge_samples: usize,
    /// Edge samples dropped because they were not strictly inside.
    pub dropped_samples: usize,
    pub tet_vertices: usize,
    /// Interior tet vertices dropped because they were not strictly inside the surface.
    pub dropped_tet_vertices: usize,
    pub repairs: usize,
    pub spacing: f64,
}

/// Guard candidates: plain, serializable data.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Candidates {
    /// Positions, all strictly inside the solid.
    pub points: Vec<Point>,
    /// Provenance of each candidate.
    pub source: Vec<Provenance>,
    /// Skeleton node of a node candidate; for an edge sample, the nearer end node;
    /// [`NONE`] for tet vertices and repairs.
    pub skeleton_node: Vec<u32>,
    /// Candidate graph (sorted rows): consecutive candidates along skeleton edges, tet edges
    /// between interior tet vertices. Repair candidates have no neighbours.
    pub adjacency: Csr,
    pub stats: CandidateStats,
}

impl Candidates {
    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The candidate graph as undirected edges `[a, b]`, `a < b`, sorted (e.g. for
    /// [`crate::io::polyline::write`]).
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut e = Vec::new();
        for r in 0..self.adjacency.rows() {
            for &w in self.adjacency.row(r) {
                if (r as u32) < w {
                    e.push([r as u32, w]);
                }
            }
        }
        e
    }
}

/// Guard candidates for the solid bounded by `surface`, from `skeleton` and/or `tets`
/// according to `opts.source`.
pub fn candidates(
    surface: &Surface,
    skeleton: Option<&Skeleton>,
    tets: Option<&TetInput>,
    opts: &CandidateOptions,
    progress: &Progress,
) -> Result<Candidates> {
    let locator = SolidLocator::new(surface);
    let mut out = Candidates::default();
    let mut rows: Vec<Vec<u32>> = Vec::new();
    let want_skel = matches!(
        opts.source,
        CandidateSource::Skeleton | CandidateSource::Both
    );
    let want_tet = matches!(
        opts.source,
        CandidateSource::TetVertices | CandidateSource::Both
    );
    if want_skel {
        let sk = skeleton.ok_or_else(|| {
            Error::Option("candidates: source needs a skeleton, none given".into())
        })?;
        add_skeleton(&mut out, &mut rows, sk, &locator, opts, progress)?;
    }
    if want_tet {
        let t = tets.ok_or_else(|| {
            Error::Option("candidates: source needs a tet mesh, none given".into())
        })?;
        add_tet_vertices(&mut out, &mut rows, t, &locator)?;
    }
    for r in &mut rows {
        r.sort_unstable();
        r.dedup();
    }
    out.adjacency = Csr::from_rows(rows);
    Ok(out)
}

fn add_skeleton(
    out: &mut Candidates,
    rows: &mut Vec<Vec<u32>>,
    sk: &Skeleton,
    locator: &SolidLocator,
    opts: &CandidateOptions,
    progress: &Progress,
) -> Result<()> {
    let base = out.points.len() as u32;
    for (i, p) in sk.nodes.iter().enumerate() {
        // Nodes are placed strictly inside by `skeletonize`; re-check against this surface.
        if !strictly_inside(locator, p) {
            return Err(Error::invalid(
                "skeleton",
                format!("node {i} at {p:?} is not strictly inside the surface"),
            ));
        }
        out.points.push(*p);
        out.source.push(Provenance::SkeletonNode);
        out.skeleton_node.push(i as u32);
        rows.push(Vec::new());
    }
    out.stats.skeleton_nodes = sk.nodes.len();
    let total = sk.total_length();
    let spacing = match opts.spacing {
        Some(s) if s > 0.0 && s.is_finite() => s,
        Some(s) => {
            return Err(Error::Option(format!(
                "candidates: spacing must be positive, got {s}"
            )))
        }
        None => {
            let room = opts.target_count.saturating_sub(sk.nodes.len());
            if room == 0 || total <= 0.0 {
                f64::INFINITY
            } else {
                total / room as f64
            }
        }
    };
    out.stats.spacing = spacing;
    let bar = progress.stage("candidates", sk.edges.len() as u64);
    // Samples per edge, verified in parallel, combined in edge order.
    let per_edge: Vec<Vec<(Point, bool, f64)>> = sk
        .edges
        .par_iter()
        .map(|e| {
            let (a, b) = (&sk.nodes[e[0] as usize], &sk.nodes[e[1] as usize]);
            let d = sub(b, a);
            let len = dot(&d, &d).sqrt();
            let k = if spacing.is_finite() {
                (len / spacing).round() as usize
            } else {
                0
            };
            let r = (1..=k)
                .map(|j| {
                    let t = j as f64 / (k + 1) as f64;
                    let p = [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]];
                    (p, strictly_inside(locator, &p), t)
                })
                .collect();
            bar.inc(1);
            r
        })
        .collect();
    bar.finish();
    for (e, samples) in sk.edges.iter().zip(per_edge) {
        let mut prev = base + e[0];
        for (p, inside, t) in samples {
            if !inside {
                out.stats.dropped_samples += 1;
                continue;
            }
            let id = out.points.len() as u32;
            out.points.push(p);
            out.source.push(Provenance::EdgeSample);
            out.skeleton_node.push(if t < 0.5 { e[0] } else { e[1] });
            rows.push(vec![prev]);
            rows[prev as usize].push(id);
            prev = id;
            out.stats.edge_samples += 1;
        }
        let end = base + e[1];
        rows[prev as usize].push(end);
        rows[end as usize].push(prev);
    }
    Ok(())
}

fn add_tet_vertices(
    out: &mut Candidates,
    rows: &mut Vec<Vec<u32>>,
    t: &TetInput,
    locator: &SolidLocator,
) -> Result<()> {
    crate::mesh::validate::check_tet_indices(t.mesh)?;
    let adj = t.mesh.adjacency()?;
    let b = t.mesh.boundary(&adj);
    let interior: Vec<u32> = (0..t.mesh.positions.len() as u32)
        .filter(|&v| b.of_mesh[v as usize] == NONE)
        .collect();
    // Only vertices used by some tet.
    let mut used = vec![false; t.mesh.positions.len()];
    for tet in &t.mesh.tets {
        for &v in tet {
            used[v as usize] = true;
        }
    }
    let inside: Vec<bool> = interior
        .par_iter()
        .map(|&v| used[v as usize] && strictly_inside(locator, &t.mesh.positions[v as usize]))
        .collect();
    let mut cand_of = vec![NONE; t.mesh.positions.len()];
    for (&v, &ok) in interior.iter().zip(&inside) {
        if !ok {
            if used[v as usize] {
                out.stats.dropped_tet_vertices += 1;
            }
            continue;
        }
        cand_of[v as usize] = out.points.len() as u32;
        out.points.push(t.mesh.positions[v as usize]);
        out.source.push(Provenance::TetVertex);
        out.skeleton_node.push(NONE);
        rows.push(Vec::new());
        out.stats.tet_vertices += 1;
    }
    for tet in &t.mesh.tets {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (cand_of[tet[i] as usize], cand_of[tet[j] as usize]);
                if a != NONE && b != NONE {
                    rows[a as usize].push(b);
                    rows[b as usize].push(a);
                }
            }
        }
    }
    Ok(())
}

/// Options of [`repair_coverage`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepairOptions {
    /// Rounds of proposals before giving up (the offset halves every round).
    pub max_rounds: usize,
    /// First offset along the inward normal / under a face, as a fraction of the shortest
    /// edge at the vertex.
    pub offset_fraction: f64,
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions {
            max_rounds: 40,
            offset_fraction: 0.5,
        }
    }
}

/// What [`repair_coverage`] did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RepairStats {
    /// Boundary vertices no initial candidate saw.
    pub unseen_initially: usize,
    /// Candidates added.
    pub added: usize,
    /// Proposal rounds run.
    pub rounds: usize,
}

/// Exactly strictly inside tet `t` of a positively oriented mesh.
fn strictly_in_tet(mesh: &TetMesh, t: usize, p: &Point) -> bool {
    point_in_tet(mesh.corners(t), p) == Some(InTet::Interior)
}

/// Per-vertex data for proposals without a tet mesh.
struct Local {
    /// Shortest incident edge length.
    h: f64,
    normal: Option<Point>,
    /// Unit directions under each incident face (toward the face centroid, tilted inward).
    dirs: Vec<Point>,
}

fn local_frames(surface: &Surface) -> Vec<Local> {
    let n = surface.positions.len();
    let mut loc: Vec<Local> = (0..n)
        .map(|_| Local {
            h: f64::INFINITY,
            normal: None,
            dirs: Vec::new(),
        })
        .collect();
    let mut nsum = vec![[0.0; 3]; n];
    for t in &surface.triangles {
        let p = surface.tri(t);
        let fnrm = tri_normal(p[0], p[1], p[2]);
        let c = [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
            (p[0][2] + p[1][2] + p[2][2]) / 3.0,
        ];
        let un = normalize(&fnrm);
        for k in 0..3 {
            let v = t[k] as usize;
            for kk in 0..3 {
                nsum[v][kk] += fnrm[kk];
            }
            let e = sub(p[(k + 1) % 3], p[k]);
            loc[v].h = loc[v].h.min(dot(&e, &e).sqrt());
            let e2 = sub(p[(k + 2) % 3], p[k]);
            loc[v].h = loc[v].h.min(dot(&e2, &e2).sqrt());
            if let (Some(un), Some(tc)) = (un, normalize(&sub(&c, p[k]))) {
                if let Some(d) = normalize(&[tc[0] - un[0], tc[1] - un[1], tc[2] - un[2]]) {
                    loc[v].dirs.push(d);
                }
            }
        }
    }
    for v in 0..n {
        loc[v].normal = normalize(&nsum[v]);
    }
    loc
}

/// Add candidates until every boundary vertex of `surface` is seen by one.
///
/// `visibility(points)` must return the exact visibility matrix of `points` against the
/// vertices of `surface` (e.g. `visibility::compute`). Returns the visibility matrix of all
/// candidates (initial and added), so the caller need not recompute it. Fails, naming the
/// vertex, if some vertex is still unseen after `opts.max_rounds` rounds.
pub fn repair_coverage<F>(
    surface: &Surface,
    cands: &mut Candidates,
    tets: Option<&TetInput>,
    opts: &RepairOptions,
    progress: &Progress,
    mut visibility: F,
) -> Result<(VisibilityMatrix, RepairStats)>
where
    F: FnMut(&[Point]) -> Result<VisibilityMatrix>,
{
    let nv = surface.positions.len();
    let m0 = visibility(&cands.points)?;
    check_matrix(&m0, nv, cands.points.len())?;
    let mut rows: Vec<Vec<u32>> = (0..m0.n_candidates)
        .map(|c| m0.seen_by(c).to_vec())
        .collect();
    let mut seen = vec![false; nv];
    for r in &rows {
        for &v in r {
            seen[v as usize] = true;
        }
    }
    // Vertices not used by any triangle need no guard.
    let mut used = vec![false; nv];
    for t in &surface.triangles {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut unseen: Vec<u32> = (0..nv as u32)
        .filter(|&v| used[v as usize] && !seen[v as usize])
        .collect();
    let mut st = RepairStats {
        unseen_initially: unseen.len(),
        ..Default::default()
    };
    if unseen.is_empty() {
        return Ok((m0, st));
    }
    let locator = SolidLocator::new(surface);
    let frames = local_frames(surface);
    // Inner poles give the first offset direction; without them (TetGen failure) the
    // normal and face directions remain.
    let poles = super::poles::inner_poles(surface, &locator).ok();
    let vt = tets.map(|t| (t, t.mesh.vertex_tets()));
    if let Some((t, _)) = &vt {
        if t.surface_to_mesh.len() != nv {
            return Err(Error::Option(format!(
                "repair: surface has {nv} vertices but the tet map has {}",
                t.surface_to_mesh.len()
            )));
        }
    }
    let bar = progress.stage("coverage repair", unseen.len() as u64);
    let mut tries = vec![0usize; nv];
    while !unseen.is_empty() {
        if st.rounds >= opts.max_rounds {
            let v = unseen[0];
            return Err(Error::stage(
                "candidates",
                format!(
                    "boundary vertex {v} at {:?} is seen by no candidate after {} repair rounds ({} vertices unseen)",
                    surface.positions[v as usize],
                    st.rounds,
                    unseen.len()
                ),
            ));
        }
        st.rounds += 1;
        // Proposals for every unseen vertex.
        let props: Vec<(u32, Vec<Point>)> = unseen
            .par_iter()
            .map(|&v| {
                let k = tries[v as usize];
                (
                    v,
                    propose(
                        v,
                        k,
                        surface,
                        &locator,
                        &frames,
                        poles.as_deref(),
                        vt.as_ref(),
                        opts,
                    ),
                )
            })
            .collect();
        for &(v, _) in &props {
            tries[v as usize] += 1;
        }
        let pts: Vec<Point> = props.iter().flat_map(|p| p.1.iter().copied()).collect();
        let owners: Vec<u32> = props
            .iter()
            .flat_map(|p| std::iter::repeat(p.0).take(p.1.len()))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let m = visibility(&pts)?;
        check_matrix(&m, nv, pts.len())?;
        // Greedy: most newly seen vertices first (ties: owner id).
        let mut order: Vec<(usize, u32, usize)> = (0..pts.len())
            .map(|i| {
                let c = m.seen_by(i).iter().filter(|&&v| !seen[v as usize]).count();
                (c, owners[i], i)
            })
            .collect();
        order.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        for (_, _, i) in order {
            let row = m.seen_by(i);
            if !row.iter().any(|&v| !seen[v as usize]) {
                continue;
            }
            for &v in row {
                if !seen[v as usize] {
                    seen[v as usize] = true;
                    bar.inc(1);
                }
            }
            cands.points.push(pts[i]);
            cands.source.push(Provenance::Repair);
            cands.skeleton_node.push(NONE);
            rows.push(row.to_vec());
            st.added += 1;
        }
        unseen.retain(|&v| !seen[v as usize]);
    }
    bar.finish();
    // Repair candidates have no neighbours: extend the adjacency with empty rows.
    let mut adj: Vec<Vec<u32>> = (0..cands.adjacency.rows())
        .map(|r| cands.adjacency.row(r).to_vec())
        .collect();
    adj.resize(cands.points.len(), Vec::new());
    cands.adjacency = Csr::from_rows(adj);
    cands.stats.repairs += st.added;
    Ok((VisibilityMatrix::from_candidate_rows(nv, &rows), st))
}

/// [`repair_coverage`] with the exact visibility engine ([`crate::visibility`]): one
/// [`crate::visibility::Scene`] of `surface` answers every call.
pub fn ensure_coverage(
    surface: &Surface,
    cands: &mut Candidates,
    tets: Option<&TetInput>,
    opts: &RepairOptions,
    progress: &Progress,
) -> Result<(VisibilityMatrix, RepairStats)> {
    let scene = crate::visibility::Scene::new(surface);
    let vis = crate::visibility::Options::default();
    repair_coverage(surface, cands, tets, opts, progress, |pts| {
        Ok(crate::visibility::compute_with_scene(
            &scene,
            pts,
            &vis,
            &Progress::hidden(),
        ))
    })
}

fn check_matrix(m: &VisibilityMatrix, nv: usize, nc: usize) -> Result<()> {
    if m.n_vertices != nv || m.n_candidates != nc {
        return Err(Error::stage(
            "candidates",
            format!(
                "visibility returned a {} x {} matrix for {} vertices and {} points",
                m.n_vertices, m.n_candidates, nv, nc
            ),
        ));
    }
    Ok(())
}

/// The proposals of round `k` for unseen vertex `v`, all strictly inside (maybe none).
#[allow(clippy::too_many_arguments)]
fn propose(
    v: u32,
    k: usize,
    surface: &Surface,
    locator: &SolidLocator,
    frames: &[Local],
    poles: Option<&[Option<Point>]>,
    tets: Option<&(&TetInput, Csr)>,
    opts: &RepairOptions,
) -> Vec<Point> {
    let pv = surface.positions[v as usize];
    let mut k = k;
    // 1. Centroids of incident tets, largest first, exactly inside their tet.
    if let Some((t, vt)) = tets {
        let mv = t.surface_to_mesh[v as usize] as usize;
        if mv < vt.rows() {
            let mut inc: Vec<(f64, u32)> = vt
                .row(mv)
                .iter()
                .map(|&ti| {
                    let c = t.mesh.corners(ti as usize);
                    (tet_volume(c[0], c[1], c[2], c[3]), ti)
                })
                .collect();
            inc.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            let good: Vec<Point> = inc
                .iter()
                .filter_map(|&(_, ti)| {
                    let c = t.mesh.corners(ti as usize);
                    let g = [
                        (c[0][0] + c[1][0] + c[2][0] + c[3][0]) / 4.0,
                        (c[0][1] + c[1][1] + c[2][1] + c[3][1]) / 4.0,
                        (c[0][2] + c[1][2] + c[2][2] + c[3][2]) / 4.0,
                    ];
                    (strictly_in_tet(t.mesh, ti as usize, &g) && strictly_inside(locator, &g))
                        .then_some(g)
                })
                .collect();
            if k < good.len() {
                // Certified to see v: one is enough.
                return vec![good[k]];
            }
            k -= good.len();
        }
    }
    // 2. Offsets toward the pole, along the inward normal, under incident faces and along a
    //    few fixed directions (turning every round); the offset halves every round.
    let f = &frames[v as usize];
    let scale = 0.5f64.powi(k as i32);
    let mut tries: Vec<Point> = Vec::new();
    if let Some(Some(pole)) = poles.map(|p| p[v as usize]) {
        let t = 0.5 * scale;
        tries.push([
            pv[0] + t * (pole[0] - pv[0]),
            pv[1] + t * (pole[1] - pv[1]),
            pv[2] + t * (pole[2] - pv[2]),
        ]);
    }
    let h = opts.offset_fraction * f.h * scale;
    if h.is_finite() && h > 0.0 {
        if let Some(n) = f.normal {
            tries.push([pv[0] - h * n[0], pv[1] - h * n[1], pv[2] - h * n[2]]);
        }
        for d in &f.dirs {
            tries.push([pv[0] + h * d[0], pv[1] + h * d[1], pv[2] + h * d[2]]);
        }
        for j in 0..SPIRAL {
            let d = spiral(k * SPIRAL + j, 4 * SPIRAL);
            tries.push([pv[0] + h * d[0], pv[1] + h * d[1], pv[2] + h * d[2]]);
        }
    }
    tries.retain(|p| strictly_inside(locator, p));
    tries
}

/// Extra fixed directions tried per vertex and round.
const SPIRAL: usize = 8;

/// Direction `i` of `n` points spread on the unit sphere (golden-angle spiral; wraps).
fn spiral(i: usize, n: usize) -> Point {
    let i = i % n;
    let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
    let r = (1.0 - z * z).sqrt();
    let a = 2.399_963_229_728_653 * i as f64;
    [r * a.cos(), r * a.sin(), z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strictly_in_tet_known_answers() {
        let m = crate::test_fixtures::unit_tet();
        assert!(strictly_in_tet(&m, 0, &[0.25, 0.25, 0.25]));
        assert!(!strictly_in_tet(&m, 0, &[0.0, 0.25, 0.25]));
        assert!(!strictly_in_tet(&m, 0, &[0.5, 0.5, 0.5]));
    }
}
