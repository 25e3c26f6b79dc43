//! Curve skeletons by mean-curvature-flow contraction, and guard candidates taken from them
//! (paper §3: guards are chosen among skeleton points because skeletons see the boundary
//! well).
//!
//! [`skeletonize`] computes, for a closed outward surface:
//! 1. the inner Voronoi poles of its vertices ([`poles`]; Delaunay by TetGen through
//!    [`crate::tetrahedralize::delaunay`], exact point-in-solid filter by
//!    [`crate::geometry::locate`]),
//! 2. per solid component, a coarsening by shortest-edge collapses (down to
//!    [`Options::coarsen_to_vertices`], correspondence kept; not in CGAL: the contraction
//!    speed of the cotangent flow grows with the edge length, so this cuts both the
//!    iteration count and the cost per iteration), then the mean-curvature-flow contraction
//!    with local remeshing and degeneracy fixing ([`mcf`], [`remesh`]),
//! 3. the conversion of the contracted mesh into a graph ([`graph`]), each node carrying the
//!    original surface vertices that contracted into it (correspondence),
//! 4. the placement of every node at a medial position (average of the inner poles of its
//!    surface vertices), verified **strictly inside** the solid with the exact test; a node
//!    that is not is moved (contracted position, nearest inner pole of its vertices, points
//!    along its edges) or dropped, its correspondence and edges going to a neighbour — never
//!    silently kept.
//!
//! [`candidates::candidates`] turns the skeleton (and/or the interior vertices of a tet mesh)
//! into guard candidates, and [`candidates::repair_coverage`] adds candidates until every
//! boundary vertex is seen.
//!
//! Guarantees: every node is strictly inside the solid (exact); the graph of each solid
//! component is connected; correspondence rows are sorted and disjoint. Deterministic: the
//! same input and options give the same skeleton whatever the thread count (linear solves
//! are sequential; parallel loops are combined in a fixed order).
//!
//! Cost: dominated by the contraction, O(iterations × sparse Cholesky) on at most
//! `coarsen_to_vertices` unknowns; the number of unknowns falls quickly as edges collapse
//! and vertices become fixed. Poles: one Delaunay tetrahedralization, O(n log n). Measured
//! (benches/skeleton.rs, shared 2-core machine): armadillo (20k vertices) 0.8–1.9 s
//! depending on load, ≈ 5× one sparse solve of its full-size first contraction system.

pub mod candidates;
pub mod graph;
pub mod mcf;
pub mod poles;
pub mod remesh;

pub use candidates::{
    candidates, ensure_coverage, repair_coverage, CandidateOptions, CandidateSource, Candidates,
    Provenance, RepairOptions, RepairStats, TetInput,
};

use crate::error::{Error, Result};
use crate::geometry::locate::{Location, SolidLocator};
use crate::math::{dot, lerp, sub, Csr, Frame, Point};
use crate::mesh::Surface;
use crate::progress::Progress;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Options of [`skeletonize`]; the contraction defaults are CGAL's
/// `Mean_curvature_flow_skeletonization` defaults (max angle 110°, ω_H 0.1, ω_P 0.2, area
/// variation 1e-4, 500 iterations, min edge length 0.002 × bounding-box diagonal); the
/// coarsening before it is stardec's (4000 vertices, edges up to 10 min edge lengths).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Triangles with an angle above this (degrees) get split during remeshing.
    pub max_triangle_angle_deg: f64,
    /// ω_H: velocity / quality trade-off of the contraction.
    pub quality_speed_tradeoff: f64,
    /// ω_P: weight of the attraction toward the inner Voronoi poles.
    pub medially_centered_speed_tradeoff: f64,
    /// Use the pole attraction during contraction.
    pub medially_centered: bool,
    /// Stop when the area changes by less than this fraction of the original in one step.
    pub area_variation_factor: f64,
    /// Iteration cap per solid component.
    pub max_iterations: usize,
    /// Edges shorter than this fraction of the component's bounding-box diagonal collapse.
    pub min_edge_length_factor: f64,
    /// Place nodes at the average inner pole of their surface vertices (else keep the
    /// contracted position when it is inside).
    pub snap_to_poles: bool,
    /// Before contracting, coarsen each component (shortest edges first, correspondence
    /// kept) down to this many vertices ...
    pub coarsen_to_vertices: usize,
    /// ... collapsing no edge longer than this many minimum edge lengths (0: no coarsening).
    pub coarsen_max_edge_factor: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_triangle_angle_deg: 110.0,
            quality_speed_tradeoff: 0.1,
            medially_centered_speed_tradeoff: 0.2,
            medially_centered: true,
            area_variation_factor: 1e-4,
            max_iterations: 500,
            min_edge_length_factor: 0.002,
            snap_to_poles: true,
            coarsen_to_vertices: 4000,
            coarsen_max_edge_factor: 10.0,
        }
    }
}

/// How a node's final position was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Placement {
    /// Average inner pole of its surface vertices.
    Medial,
    /// The contraction's position (centroid of the meso vertices merged into it).
    Contracted,
    /// The inner pole of one of its surface vertices nearest to the contracted position.
    NearestPole,
    /// A point on one of its edges toward an already placed neighbour.
    AlongEdge,
}

/// Counters and per-component contraction reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SkeletonStats {
    /// Solid components skeletonized.
    pub components: usize,
    /// Shells with non-positive enclosed volume (cavity boundaries), not skeletonized.
    pub skipped_shells: usize,
    /// Surface vertices with an inner Voronoi pole.
    pub vertices_with_pole: usize,
    /// Why no poles could be computed, if so.
    pub pole_error: Option<String>,
    pub contraction: Vec<mcf::ContractionStats>,
    pub placed_medial: usize,
    pub placed_contracted: usize,
    pub placed_nearest_pole: usize,
    pub placed_along_edge: usize,
    /// Nodes that could not be placed strictly inside and were merged into a neighbour.
    pub dropped_nodes: usize,
    /// Surface vertices left without a node (their whole component's nodes were dropped).
    pub orphan_vertices: usize,
}

/// A curve skeleton: plain, serializable data.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// Node positions, all strictly inside the solid.
    pub nodes: Vec<Point>,
    /// Undirected edges `[a, b]`, `a < b`, sorted, no repeats.
    pub edges: Vec<[u32; 2]>,
    /// Node → original surface vertex ids (sorted rows, disjoint).
    pub correspondence: Csr,
    /// Solid component of each node (components numbered by smallest surface vertex id).
    pub component: Vec<u32>,
    /// How each node was placed.
    pub placement: Vec<Placement>,
    pub stats: SkeletonStats,
}

impl Skeleton {
    /// Number of independent cycles, E − V + C.
    pub fn cycle_count(&self) -> i64 {
        let c = graph::components(self.nodes.len(), &self.edges) as i64;
        self.edges.len() as i64 - self.nodes.len() as i64 + c
    }

    /// Neighbours of every node (CSR, sorted rows).
    pub fn adjacency(&self) -> Csr {
        let mut rows = vec![Vec::new(); self.nodes.len()];
        for e in &self.edges {
            rows[e[0] as usize].push(e[1]);
            rows[e[1] as usize].push(e[0]);
        }
        for r in &mut rows {
            r.sort_unstable();
        }
        Csr::from_rows(rows)
    }

    /// Total length of the edges.
    pub fn total_length(&self) -> f64 {
        self.edges
            .iter()
            .map(|e| {
                let d = sub(&self.nodes[e[0] as usize], &self.nodes[e[1] as usize]);
                dot(&d, &d).sqrt()
            })
            .sum()
    }
}

/// Check what the skeleton needs of a surface: finite coordinates, indices in range, no
/// repeated index in a triangle, every directed edge used once and matched by its reverse
/// (closed, consistently oriented, edge-manifold).
pub fn check_surface(surface: &Surface) -> Result<()> {
    let n = surface.positions.len();
    if surface.triangles.is_empty() {
        return Err(Error::invalid("surface", "no triangles"));
    }
    for (i, p) in surface.positions.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(Error::invalid(
                "surface",
                format!("vertex {i} has a non-finite coordinate {p:?}"),
            ));
        }
    }
    let mut half: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * surface.triangles.len());
    for (f, t) in surface.triangles.iter().enumerate() {
        for &v in t {
            if v as usize >= n {
                return Err(Error::invalid(
                    "surface",
                    format!("triangle {f} references vertex {v}, but there are only {n}"),
                ));
            }
        }
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(Error::invalid(
                "surface",
                format!("triangle {f} {t:?} repeats a vertex"),
            ));
        }
        for k in 0..3 {
            half.push((t[k], t[(k + 1) % 3], f as u32));
        }
    }
    half.par_sort_unstable();
    for w in half.windows(2) {
        if w[0].0 == w[1].0 && w[0].1 == w[1].1 {
            return Err(Error::invalid(
                "surface",
                format!(
                    "edge ({}, {}) is used in the same direction by triangles {} and {} (non-manifold or inconsistently oriented)",
                    w[0].0, w[0].1, w[0].2, w[1].2
                ),
            ));
        }
    }
    for &(a, b, f) in &half {
        if half.binary_search_by(|x| (x.0, x.1).cmp(&(b, a))).is_err() {
            return Err(Error::invalid(
                "surface",
                format!("edge ({a}, {b}) of triangle {f} has no opposite triangle (open or misoriented)"),
            ));
        }
    }
    Ok(())
}

/// Connected components of the triangles (by shared vertices): for each component, its
/// triangle ids, in order of smallest vertex id.
fn surface_components(surface: &Surface) -> Vec<Vec<u32>> {
    let n = surface.positions.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for t in &surface.triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                parent[hi as usize] = lo;
            }
        }
    }
    let mut comp_of_root = vec![u32::MAX; n];
    let mut comps: Vec<Vec<u32>> = Vec::new();
    // Roots are the smallest vertex id of their set (union by smaller id), so numbering
    // roots in vertex order numbers components by smallest vertex id.
    let mut roots: Vec<u32> = surface
        .triangles
        .iter()
        .map(|t| find(&mut parent, t[0]))
        .collect();
    let mut order: Vec<u32> = roots.clone();
    order.sort_unstable();
    order.dedup();
    for (c, &r) in order.iter().enumerate() {
        comp_of_root[r as usize] = c as u32;
        comps.push(Vec::new());
    }
    for (f, r) in roots.iter_mut().enumerate() {
        comps[comp_of_root[*r as usize] as usize].push(f as u32);
    }
    comps
}

/// Curve skeleton of the solid bounded by `surface` (closed, outward, edge-manifold).
///
/// Frame: the poles and the contraction are computed on the surface moved to its local unit
/// frame ([`Frame`]), so a translated or rescaled copy gets the same skeleton up to rounding;
/// the poles and nodes are mapped back and every placement is decided on the surface as given
/// (poles that are not strictly inside it after rounding are dropped).
pub fn skeletonize(surface: &Surface, opts: &Options, progress: &Progress) -> Result<Skeleton> {
    check_options(opts)?;
    check_surface(surface)?;
    let frame = Frame::of_points(&surface.positions);
    let local = surface.mapped(|p| frame.to_local(p));
    let (poles, mut graphs, mut stats) = contract(&local, opts, progress)?;
    let locator = SolidLocator::new(surface);
    let poles: Vec<Option<Point>> = poles
        .par_iter()
        .map(|p| {
            p.map(|p| frame.to_world(&p))
                .filter(|q| strictly_inside(&locator, q))
        })
        .collect();
    stats.vertices_with_pole = poles.iter().filter(|p| p.is_some()).count();
    for g in &mut graphs {
        for p in &mut g.nodes {
            *p = frame.to_world(p);
        }
    }
    // Areas back in the input's units (the scale is a power of two: exact).
    let s2 = frame.scale * frame.scale;
    for c in &mut stats.contraction {
        c.original_area /= s2;
        c.final_area /= s2;
        for h in &mut c.history {
            h.area /= s2;
        }
    }
    Ok(place_nodes(&locator, &poles, graphs, opts, stats))
}

/// The inner poles and the contracted graph of every outer shell of `surface`, in its own
/// coordinates.
#[allow(clippy::type_complexity)]
fn contract(
    surface: &Surface,
    opts: &Options,
    progress: &Progress,
) -> Result<(Vec<Option<Point>>, Vec<graph::Graph>, SkeletonStats)> {
    let locator = SolidLocator::new(surface);
    let mut stats = SkeletonStats::default();
    let poles = if opts.medially_centered || opts.snap_to_poles {
        match poles::inner_poles(surface, &locator) {
            Ok(p) => p,
            Err(e) => {
                // Without a Delaunay tetrahedralization (e.g. built without TetGen) the
                // skeleton is still computed, without medial attraction or snapping.
                stats.pole_error = Some(e.to_string());
                vec![None; surface.positions.len()]
            }
        }
    } else {
        vec![None; surface.positions.len()]
    };
    stats.vertices_with_pole = poles.iter().filter(|p| p.is_some()).count();
    let comps = surface_components(surface);
    // Build one meso mesh per outer shell.
    let mut work: Vec<(u32, remesh::MesoMesh, mcf::McfParams)> = Vec::new();
    for tris in &comps {
        let sub_surface_tris: Vec<[u32; 3]> = tris
            .iter()
            .map(|&f| surface.triangles[f as usize])
            .collect();
        let mut verts: Vec<u32> = sub_surface_tris.iter().flatten().copied().collect();
        verts.sort_unstable();
        verts.dedup();
        let local = |v: u32| verts.binary_search(&v).map(|i| i as u32).unwrap_or(0);
        let local_tris: Vec<[u32; 3]> = sub_surface_tris
            .iter()
            .map(|t| [local(t[0]), local(t[1]), local(t[2])])
            .collect();
        let pos: Vec<Point> = verts
            .iter()
            .map(|&v| surface.positions[v as usize])
            .collect();
        let shell = Surface {
            positions: pos.clone(),
            triangles: local_tris.clone(),
        };
        if shell.signed_volume() <= 0.0 {
            stats.skipped_shells += 1;
            continue;
        }
        let diag = shell.bbox().diagonal();
        let pl: Vec<Option<Point>> = verts.iter().map(|&v| poles[v as usize]).collect();
        let mut mesh = remesh::MesoMesh::new(pos, local_tris, &verts, pl);
        if opts.coarsen_max_edge_factor > 0.0 {
            mesh.coarsen(
                opts.coarsen_to_vertices,
                opts.coarsen_max_edge_factor * opts.min_edge_length_factor * diag,
            );
            mesh.compact();
        }
        let params = mcf::McfParams {
            max_angle: opts.max_triangle_angle_deg.to_radians(),
            omega_h: opts.quality_speed_tradeoff,
            omega_p: opts.medially_centered_speed_tradeoff,
            medially_centered: opts.medially_centered,
            area_variation_factor: opts.area_variation_factor,
            max_iterations: opts.max_iterations,
            min_edge_length: opts.min_edge_length_factor * diag,
            zero: 1e-7 * diag,
        };
        work.push((verts[0], mesh, params));
    }
    stats.components = work.len();
    let bar = progress.stage("skeleton", (work.len() * opts.max_iterations) as u64);
    let results: Vec<Result<(graph::Graph, mcf::ContractionStats)>> = work
        .into_par_iter()
        .map(|(_, mut mesh, params)| {
            let st = mcf::contract(&mut mesh, &params, &bar)?;
            Ok((graph::to_graph(&mesh), st))
        })
        .collect();
    bar.finish();
    let mut graphs = Vec::with_capacity(results.len());
    for r in results {
        let (g, st) = r?;
        stats.contraction.push(st);
        graphs.push(g);
    }
    Ok((poles, graphs, stats))
}

fn check_options(o: &Options) -> Result<()> {
    let bad = |m: String| Err(Error::Option(format!("skeleton: {m}")));
    if !(o.max_triangle_angle_deg > 60.0 && o.max_triangle_angle_deg < 180.0) {
        return bad(format!(
            "max triangle angle must be in (60, 180) degrees, got {}",
            o.max_triangle_angle_deg
        ));
    }
    if !(o.quality_speed_tradeoff > 0.0 && o.quality_speed_tradeoff.is_finite()) {
        return bad("quality/speed trade-off (ω_H) must be positive".into());
    }
    if !(o.medially_centered_speed_tradeoff >= 0.0
        && o.medially_centered_speed_tradeoff.is_finite())
    {
        return bad("medial trade-off (ω_P) must be non-negative".into());
    }
    if !(o.area_variation_factor >= 0.0 && o.area_variation_factor < 1.0) {
        return bad("area variation factor must be in [0, 1)".into());
    }
    if !(o.min_edge_length_factor > 0.0 && o.min_edge_length_factor < 1.0) {
        return bad("min edge length factor must be in (0, 1)".into());
    }
    if !(o.coarsen_max_edge_factor >= 0.0 && o.coarsen_max_edge_factor.is_finite()) {
        return bad("coarsening edge factor must be non-negative".into());
    }
    if o.max_iterations == 0 {
        return bad("max iterations must be at least 1".into());
    }
    Ok(())
}

/// Exactly in the open interior of the solid.
#[inline]
pub(crate) fn strictly_inside(locator: &SolidLocator, p: &Point) -> bool {
    locator.locate(p) == Location::Inside
}

fn sq_dist(a: &Point, b: &Point) -> f64 {
    let d = sub(a, b);
    dot(&d, &d)
}

/// Place every node strictly inside (or drop it), and assemble the skeleton.
fn place_nodes(
    locator: &SolidLocator,
    poles: &[Option<Point>],
    graphs: Vec<graph::Graph>,
    opts: &Options,
    mut stats: SkeletonStats,
) -> Skeleton {
    // Concatenate the component graphs.
    let mut raw: Vec<Point> = Vec::new();
    let mut corr: Vec<Vec<u32>> = Vec::new();
    let mut comp: Vec<u32> = Vec::new();
    let mut nbrs: Vec<Vec<u32>> = Vec::new();
    for (c, g) in graphs.into_iter().enumerate() {
        let base = raw.len() as u32;
        nbrs.extend((0..g.nodes.len()).map(|_| Vec::new()));
        for e in &g.edges {
            nbrs[(base + e[0]) as usize].push(base + e[1]);
            nbrs[(base + e[1]) as usize].push(base + e[0]);
        }
        comp.extend(std::iter::repeat(c as u32).take(g.nodes.len()));
        raw.extend(g.nodes);
        corr.extend(g.corr);
    }
    let n = raw.len();
    // First pass: positions that need no neighbour.
    let placed: Vec<Option<(Point, Placement)>> = (0..n)
        .into_par_iter()
        .map(|u| {
            let cp: Vec<Point> = corr[u].iter().filter_map(|&v| poles[v as usize]).collect();
            if opts.snap_to_poles && !cp.is_empty() {
                let mut m = [0.0; 3];
                for p in &cp {
                    for k in 0..3 {
                        m[k] += p[k];
                    }
                }
                let k = cp.len() as f64;
                let m = [m[0] / k, m[1] / k, m[2] / k];
                if strictly_inside(locator, &m) {
                    return Some((m, Placement::Medial));
                }
            }
            if strictly_inside(locator, &raw[u]) {
                return Some((raw[u], Placement::Contracted));
            }
            // Inner poles are strictly inside by construction (checked when computed).
            cp.iter()
                .min_by(|a, b| sq_dist(a, &raw[u]).total_cmp(&sq_dist(b, &raw[u])))
                .map(|&p| (p, Placement::NearestPole))
        })
        .collect();
    let mut pos: Vec<Option<Point>> = placed.iter().map(|p| p.map(|x| x.0)).collect();
    let mut how: Vec<Option<Placement>> = placed.iter().map(|p| p.map(|x| x.1)).collect();
    // Second pass: along edges toward placed neighbours (in node order).
    for u in 0..n {
        if pos[u].is_some() {
            continue;
        }
        let mut ns = nbrs[u].clone();
        ns.sort_unstable();
        'outer: for w in ns {
            if let Some(pw) = pos[w as usize] {
                for t in [0.25, 0.5, 0.75, 0.9] {
                    let q = lerp(&raw[u], &pw, t);
                    if strictly_inside(locator, &q) {
                        pos[u] = Some(q);
                        how[u] = Some(Placement::AlongEdge);
                        break 'outer;
                    }
                }
            }
        }
    }
    // Drop what is left: merge into the nearest live neighbour (edges and correspondence).
    let mut alive = vec![true; n];
    for u in 0..n {
        if pos[u].is_some() {
            continue;
        }
        alive[u] = false;
        stats.dropped_nodes += 1;
        let mut ns: Vec<u32> = nbrs[u]
            .iter()
            .copied()
            .filter(|&w| alive[w as usize] && w as usize != u)
            .collect();
        ns.sort_unstable();
        ns.dedup();
        let heir = ns.iter().copied().min_by(|&a, &b| {
            sq_dist(&raw[a as usize], &raw[u])
                .total_cmp(&sq_dist(&raw[b as usize], &raw[u]))
                .then(a.cmp(&b))
        });
        let my_corr = std::mem::take(&mut corr[u]);
        let my_nbrs = std::mem::take(&mut nbrs[u]);
        for &w in &my_nbrs {
            nbrs[w as usize].retain(|&x| x as usize != u);
        }
        match heir {
            Some(h) => {
                corr[h as usize].extend(my_corr);
                for &w in &ns {
                    if w != h {
                        nbrs[h as usize].push(w);
                        nbrs[w as usize].push(h);
                    }
                }
            }
            None => stats.orphan_vertices += my_corr.len(),
        }
    }
    let mut id = vec![u32::MAX; n];
    let mut sk = Skeleton::default();
    let mut rows: Vec<Vec<u32>> = Vec::new();
    for u in 0..n {
        if !alive[u] {
            continue;
        }
        id[u] = sk.nodes.len() as u32;
        let (Some(p), Some(h)) = (pos[u], how[u]) else {
            continue;
        };
        sk.nodes.push(p);
        sk.placement.push(h);
        sk.component.push(comp[u]);
        let mut c = std::mem::take(&mut corr[u]);
        c.sort_unstable();
        rows.push(c);
        match h {
            Placement::Medial => stats.placed_medial += 1,
            Placement::Contracted => stats.placed_contracted += 1,
            Placement::NearestPole => stats.placed_nearest_pole += 1,
            Placement::AlongEdge => stats.placed_along_edge += 1,
        }
    }
    for u in 0..n {
        if !alive[u] {
            continue;
        }
        for &w in &nbrs[u] {
            if alive[w as usize] && id[u] < id[w as usize] {
                sk.edges.push([id[u], id[w as usize]]);
            }
        }
    }
    sk.edges.sort_unstable();
    sk.edges.dedup();
    sk.correspondence = Csr::from_rows(rows);
    sk.stats = stats;
    sk
}
