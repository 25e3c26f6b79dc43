//! Exact visibility from points (candidates, guards) to boundary vertices and arbitrary target
//! points (paper §3.1, Definition 1): `p` sees `v` iff the open segment `(p, v)` touches the
//! closed boundary surface nowhere. Touching anywhere except at the endpoints — through a
//! vertex, along an edge, grazing a concave edge, lying in a face — blocks.
//!
//! What it computes: [`compute`] builds the whole [`VisibilityMatrix`] (every candidate against
//! every surface vertex, parallel over candidates); [`Scene`] answers single queries and
//! batches for one viewpoint (`sees_vertex`, `visible_vertices`, `visible_points`,
//! `segment_is_clear`) for later stages (the decomposition asks whether a guard sees a
//! tet-mesh vertex, interior or boundary).
//!
//! Guarantee: exact. Every reported contact is decided by signs of exact predicates on the
//! input coordinates (the open-segment/closed-triangle logic of
//! [`crate::geometry::segment`], with the float-filtered forms of `orient3d` from
//! [`crate::geometry::predicates`] that fall back to exact arithmetic). Everything in front of
//! those tests only *discards* triangles that provably cannot touch the segment: the BVH's
//! conservative slab test, the direction bins' conservative cells, box distances, and two
//! exact lemmas for viewpoints inside a closed outward surface (see [`Scene`]). Results do not
//! depend on the engine, the thread count or the query order (each query is independent;
//! rows are combined in candidate order).
//!
//! Engines ([`Engine`]):
//! - *Direction bins* (default for [`compute`] and large batches): per viewpoint, a cube map
//!   of triangle lists is built in O(n) (n triangles) with margins far larger than rounding
//!   errors; a query tests the few triangles listed in its direction's cell that are nearer
//!   than the target. For an interior viewpoint of a valid solid, back faces are skipped and
//!   vertices that face away are rejected at once. This is the fast path: written by hand
//!   because ray-tracing crates are floating-point and per-ray, while all queries here share
//!   one origin.
//! - *BVH*: one any-hit traversal per query (SAH BVH over triangle boxes, near-first, last
//!   blocker tried first); used for single queries and small batches.
//!
//! Semantics at the edges of the definition: an empty open segment (`p == v`) is clear; a
//! viewpoint or target with a non-finite coordinate sees nothing; the triangles incident to
//! the target vertex are still tested (the open segment can lie in them). Definition 1 alone
//! does not say on which side of the surface a clear segment runs: from a point strictly
//! inside the solid it runs inside; from a point *on* the surface a clear segment may run
//! outside (callers that query from surface points and need interior segments must check
//! that themselves).
//!
//! Cost: building the scene is O(n log n); a BVH query is O(log n + k) for the k triangles
//! whose boxes the segment crosses; a viewpoint's bins cost O(n + v) for v vertices, then
//! O(c) per query for the c triangles listed in its cell. The matrix costs O(#candidates ×
//! (n + #vertices)) and 8 bytes per visible pair (two u32 CSR orientations) plus the row
//! offsets (8 bytes per row).

use crate::geometry::bvh::SegmentRay;
use crate::geometry::locate::{Location, SolidLocator};
use crate::geometry::predicates::{orient3d, orient3d_from_differences, PlaneFilter, Sign};
use crate::geometry::segment;
use crate::math::{dot, sub, tri_normal, Aabb, Csr, Point};
use crate::mesh::Surface;
use crate::progress::Progress;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// Sparse boolean matrix: which candidates see which boundary vertices.
///
/// Stored in both orientations (4 bytes per visible pair each, 8 in all): `by_candidate`
/// (row = candidate, sorted vertex ids) for covering, `by_vertex` (row = boundary vertex,
/// sorted candidate ids) for constraints.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct VisibilityMatrix {
    pub n_vertices: usize,
    pub n_candidates: usize,
    pub by_candidate: Csr,
    pub by_vertex: Csr,
}

impl VisibilityMatrix {
    /// Build from one sorted list of visible vertex ids per candidate.
    pub fn from_candidate_rows<R: AsRef<[u32]>>(n_vertices: usize, rows: &[R]) -> Self {
        let by_candidate = Csr::from_rows(rows.iter().map(|r| r.as_ref()));
        let by_vertex = by_candidate.transpose(n_vertices);
        VisibilityMatrix {
            n_vertices,
            n_candidates: rows.len(),
            by_candidate,
            by_vertex,
        }
    }

    /// Vertex ids seen by candidate `c` (sorted).
    #[inline]
    pub fn seen_by(&self, c: usize) -> &[u32] {
        self.by_candidate.row(c)
    }

    /// Candidate ids that see vertex `v` (sorted).
    #[inline]
    pub fn seers_of(&self, v: usize) -> &[u32] {
        self.by_vertex.row(v)
    }

    /// Number of visible pairs.
    pub fn nnz(&self) -> usize {
        self.by_candidate.nnz()
    }

    /// Boundary vertices seen by no candidate.
    pub fn unseen_vertices(&self) -> Vec<u32> {
        (0..self.n_vertices as u32)
            .filter(|&v| self.seers_of(v as usize).is_empty())
            .collect()
    }

    /// True when the candidates `chosen` together see every vertex.
    pub fn covers(&self, chosen: &[u32]) -> bool {
        let mut seen = vec![false; self.n_vertices];
        for &c in chosen {
            for &v in self.seen_by(c as usize) {
                seen[v as usize] = true;
            }
        }
        seen.iter().all(|&s| s)
    }
}

/// How [`compute`] answers the queries of one viewpoint (both are exact and give identical
/// results; they differ in speed only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Engine {
    /// Angular bins around the viewpoint (a cube map of triangle lists, built per viewpoint
    /// in O(n) and conservative), then exact tests of the few triangles in the query's bin.
    /// The fast path for many targets per viewpoint.
    DirectionBins,
    /// One any-hit BVH traversal per query (targets sorted by direction, last blocker tried
    /// first).
    Bvh,
}

/// Options of [`compute`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Options {
    /// Query engine (speed only; the result is the same).
    pub engine: Engine,
    /// Skip back faces for viewpoints strictly inside the solid (direction-bin engine): see
    /// [`Scene`] for when this applies. Speed only, under the precondition that the surface
    /// does not intersect itself (a validated solid); disable it for self-intersecting input.
    pub cull_back_faces: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            engine: Engine::DirectionBins,
            cull_back_faces: true,
        }
    }
}

/// Batches at least this large use direction bins in [`Scene::visible_vertices`] and
/// [`Scene::visible_points`].
const BINS_MIN_TARGETS: usize = 512;

/// The boundary surface prepared for exact segment queries: triangle corners, a BVH (shared
/// with an exact [`SolidLocator`]) and the surface's topology verdict.
///
/// Back-face culling. For a viewpoint `p` strictly inside a closed, embedded surface whose
/// triangles are all oriented outward, the open segment `(p, q)` touches the surface iff it
/// touches a triangle that has `p` strictly on its inner side (`orient3d(T, p) < 0`).
/// Proof: let `x` be the first contact along the segment from `p` and look at the small
/// sphere around `x`: the surface cuts it along arcs (one per triangle through `x`) and the
/// direction `u = (p - x)/|p - x|` lies in the interior region. The arc point `c` nearest to
/// `u` (at distance < 180°) belongs to some triangle `T`; the geodesic from `c` to `u`
/// leaves `c` into the interior, i.e. strictly into the inner side of `T`'s great circle, and
/// stays on that side for less than 180°, so `u`, hence `p`, is strictly on `T`'s inner side.
/// The engine applies this only when it is certain of the premises: the surface is closed
/// and consistently oriented (every directed edge is matched by exactly one reverse edge),
/// edge-connected, free of zero-area triangles, `p` is `Inside` by the exact locator, and the locator's ray has
/// orientation balance +1 (so the orientation is outward). Otherwise every triangle is
/// tested. Embeddedness is the caller's precondition (validated solids).
///
/// The same argument, read at a surface vertex `v` with `x = v`, gives an early exit under
/// the same premises: if `p` is strictly on the inner side of *no* triangle around `v`, then
/// the direction from `v` to `p` is not in the interior cone at `v`, the open segment has
/// points near `v` that are on the surface or outside, and since `p` is inside it touches
/// the surface: `v` is not visible.
#[derive(Clone, Debug)]
pub struct Scene {
    positions: Vec<Point>,
    triangles: Vec<[u32; 3]>,
    /// Exact box of each triangle.
    boxes: Vec<Aabb>,
    /// Squared diagonal of each triangle box (float, used for conditioning only).
    diag2: Vec<f64>,
    locator: SolidLocator,
    /// Closed, consistently oriented, edge-connected, no zero-area triangle (see above).
    closed_connected: bool,
    /// Float-filtered plane of each triangle.
    planes: Vec<PlaneFilter>,
    /// Triangles around each vertex.
    vertex_tris: Csr,
}

/// A query target: a surface vertex (its id), or an arbitrary point.
#[derive(Clone, Copy, Debug)]
enum Target {
    Vertex(u32),
    Point(Point),
}

impl Scene {
    /// Prepare `surface` (any triangle soup works; the definition of visibility is about the
    /// closed point set of the triangles). O(n log n).
    pub fn new(surface: &Surface) -> Scene {
        let boxes: Vec<Aabb> = surface
            .triangles
            .iter()
            .map(|t| Aabb::of_points(surface.tri(t)))
            .collect();
        let diag2 = boxes
            .iter()
            .map(|b| {
                let d = b.diagonal();
                d * d
            })
            .collect();
        let locator = SolidLocator::new(surface);
        let closed_connected =
            !locator.has_flat_triangles() && closed_oriented_connected(&surface.triangles);
        Scene {
            positions: surface.positions.clone(),
            triangles: surface.triangles.clone(),
            locator,
            closed_connected,
            planes: surface
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = surface.tri(t);
                    PlaneFilter::new(a, b, c)
                })
                .collect(),
            vertex_tris: {
                let rows: Vec<Vec<u32>> = {
                    let mut r = vec![Vec::new(); surface.positions.len()];
                    for (t, tri) in surface.triangles.iter().enumerate() {
                        for &v in tri {
                            if let Some(row) = r.get_mut(v as usize) {
                                row.push(t as u32);
                            }
                        }
                    }
                    r
                };
                Csr::from_rows(rows.iter())
            },
            boxes,
            diag2,
        }
    }

    /// The exact point locator of this surface.
    pub fn locator(&self) -> &SolidLocator {
        &self.locator
    }

    /// May back faces be skipped for viewpoint `p`? (See the type's doc.)
    fn can_cull(&self, p: &Point, opts: &Options) -> bool {
        opts.cull_back_faces
            && self.closed_connected
            && self.locator.locate_with_balance(p) == (Location::Inside, 1)
    }

    /// Number of surface vertices (valid ids for [`Scene::sees_vertex`]).
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    #[inline]
    fn target_point(&self, t: Target) -> Point {
        match t {
            Target::Vertex(v) => self.positions[v as usize],
            Target::Point(q) => q,
        }
    }

    /// Does the open segment `(p, q)` touch no triangle?
    pub fn segment_is_clear(&self, p: &Point, q: &Point) -> bool {
        let mut hint = u32::MAX;
        self.clear_bvh(p, q, None, &mut hint)
    }

    /// The triangles the open segment `(p, q)` touches (exact tests), ordered by the floating
    /// point parameter in `[0, 1]` at which the segment's line meets each one's plane (the
    /// order only: ties and near-ties may come either way), with that parameter.
    pub fn hits_along(&self, p: &Point, q: &Point) -> Vec<(u32, f64)> {
        if !finite(p) || !finite(q) || p == q {
            return Vec::new();
        }
        let ray = SegmentRay::new(p, q);
        let bvh = self.locator.parts().2;
        let mut hits = Vec::new();
        let _ = bvh.for_each_segment_candidate(&ray, |t| {
            if self.blocks(t, p, q, None, None) {
                let tri = &self.triangles[t as usize];
                let [a, b, c] = tri.map(|v| self.positions[v as usize]);
                let n = tri_normal(&a, &b, &c);
                let (sp, sq) = (dot(&n, &sub(p, &a)), dot(&n, &sub(q, &a)));
                let s = if sp != sq { sp / (sp - sq) } else { 0.0 };
                hits.push((
                    t,
                    if s.is_finite() {
                        s.clamp(0.0, 1.0)
                    } else {
                        0.0
                    },
                ));
            }
            ControlFlow::Continue(())
        });
        hits.sort_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
        hits
    }

    /// Does `p` see surface vertex `v` (the open segment `(p, positions[v])` touches no
    /// triangle)? Panics if `v` is out of range (a programming error, not a data error).
    pub fn sees_vertex(&self, p: &Point, v: u32) -> bool {
        let mut hint = u32::MAX;
        self.clear_bvh(p, &self.positions[v as usize], Some(v), &mut hint)
    }

    /// For each id in `vertices`, whether `p` sees that surface vertex. Panics on an id out
    /// of range.
    pub fn visible_vertices(&self, p: &Point, vertices: &[u32]) -> Vec<bool> {
        self.visible_vertices_with(p, vertices, &Options::default())
    }

    /// For each target point (anywhere: interior, on the surface, a surface vertex), whether
    /// the open segment from `p` to it touches no triangle.
    pub fn visible_points(&self, p: &Point, targets: &[Point]) -> Vec<bool> {
        self.visible_points_with(p, targets, &Options::default())
    }

    /// [`Scene::visible_points`] with explicit options (`cull_back_faces`; large batches use
    /// direction bins whatever `engine` says).
    pub fn visible_points_with(&self, p: &Point, targets: &[Point], opts: &Options) -> Vec<bool> {
        let targets: Vec<Target> = targets.iter().map(|&q| Target::Point(q)).collect();
        self.visible_targets(p, &targets, opts)
    }

    /// [`Scene::visible_vertices`] with explicit options.
    pub fn visible_vertices_with(&self, p: &Point, vertices: &[u32], opts: &Options) -> Vec<bool> {
        let targets: Vec<Target> = vertices.iter().map(|&v| Target::Vertex(v)).collect();
        self.visible_targets(p, &targets, opts)
    }

    fn visible_targets(&self, p: &Point, targets: &[Target], opts: &Options) -> Vec<bool> {
        let mut out = vec![false; targets.len()];
        if !finite(p) {
            return out;
        }
        if targets.len() >= BINS_MIN_TARGETS {
            let mut bins = DirectionBins::default();
            bins.build(self, p, self.can_cull(p, opts));
            bins.answer(self, p, targets, &mut out);
        } else {
            let order = direction_order(p, targets.iter().map(|&t| self.target_point(t)));
            let mut hint = u32::MAX;
            for i in order {
                let t = targets[i as usize];
                let v = match t {
                    Target::Vertex(v) => Some(v),
                    Target::Point(_) => None,
                };
                out[i as usize] = self.clear_bvh(p, &self.target_point(t), v, &mut hint);
            }
        }
        out
    }

    /// Sorted ids of all surface vertices that `p` sees.
    pub fn visible_from(&self, p: &Point, opts: &Options) -> Vec<u32> {
        let mut bins = DirectionBins::default();
        self.visible_from_with(p, opts, &mut bins)
    }

    fn visible_from_with(&self, p: &Point, opts: &Options, bins: &mut DirectionBins) -> Vec<u32> {
        let n = self.positions.len() as u32;
        if !finite(p) {
            return Vec::new();
        }
        let targets: Vec<Target> = (0..n).map(Target::Vertex).collect();
        let mut vis = vec![false; targets.len()];
        match opts.engine {
            Engine::DirectionBins => {
                bins.build(self, p, self.can_cull(p, opts));
                bins.answer(self, p, &targets, &mut vis);
            }
            Engine::Bvh => {
                let order = direction_order(p, self.positions.iter().copied());
                let mut hint = u32::MAX;
                for v in order {
                    vis[v as usize] =
                        self.clear_bvh(p, &self.positions[v as usize], Some(v), &mut hint);
                }
            }
        }
        (0..n).filter(|&v| vis[v as usize]).collect()
    }

    /// Exact test of the open segment `(p, q)` against triangle `t`; `target` is the vertex id
    /// of `q` when `q` is a surface vertex (then `orient3d(t, q)` is known to be zero for the
    /// triangles around it). `sp`, when known, is `orient3d(t, p)`.
    #[inline]
    fn blocks(&self, t: u32, p: &Point, q: &Point, target: Option<u32>, sp: Option<Sign>) -> bool {
        let tri = &self.triangles[t as usize];
        let incident = matches!(target, Some(v) if tri.contains(&v));
        if incident && sp.is_some_and(|s| s != Sign::Zero) {
            // q is a corner, so in the plane; p is not: no contact.
            return false;
        }
        let a = &self.positions[tri[0] as usize];
        let b = &self.positions[tri[1] as usize];
        let c = &self.positions[tri[2] as usize];
        let sp = sp.unwrap_or_else(|| orient3d(a, b, c, p));
        match target {
            Some(v) if tri.contains(&v) => {
                // q is a corner: it lies in the plane exactly.
                sp == Sign::Zero && segment::coplanar_touches(p, q, a, b, c)
            }
            _ => {
                if sp == Sign::Zero {
                    // Only a coplanar segment can touch; q must be in the plane too.
                    return orient3d(a, b, c, q) == Sign::Zero
                        && segment::coplanar_touches(p, q, a, b, c);
                }
                let sq = orient3d(a, b, c, q);
                segment::touches_given_sides(p, q, a, b, c, sp, sq)
            }
        }
    }

    fn clear_bvh(&self, p: &Point, q: &Point, target: Option<u32>, hint: &mut u32) -> bool {
        if !finite(p) || !finite(q) {
            return false;
        }
        if p == q {
            return true;
        }
        if (*hint as usize) < self.triangles.len() && self.blocks(*hint, p, q, target, None) {
            return false;
        }
        let ray = SegmentRay::new(p, q);
        let mut blocker = u32::MAX;
        let bvh = self.locator.parts().2;
        let r = bvh.for_each_segment_candidate(&ray, |t| {
            if self.blocks(t, p, q, target, None) {
                blocker = t;
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        if r.is_break() {
            *hint = blocker;
            false
        } else {
            true
        }
    }
}

/// Every directed edge matched by exactly one reverse edge (closed, consistently oriented)
/// and all triangles connected through edges. O(n log n).
fn closed_oriented_connected(triangles: &[[u32; 3]]) -> bool {
    if triangles.is_empty() {
        return false;
    }
    let mut directed: Vec<(u64, u32)> = Vec::with_capacity(3 * triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if a == b {
                return false;
            }
            directed.push((((a as u64) << 32) | b as u64, t as u32));
        }
    }
    directed.sort_unstable();
    if directed.windows(2).any(|w| w[0].0 == w[1].0) {
        return false;
    }
    // Union-find over triangles through matched edges.
    let mut parent: Vec<u32> = (0..triangles.len() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for &(key, t) in &directed {
        let rev = ((key & 0xffff_ffff) << 32) | (key >> 32);
        match directed.binary_search_by_key(&rev, |e| e.0) {
            Ok(i) => {
                let (a, b) = (find(&mut parent, t), find(&mut parent, directed[i].1));
                if a != b {
                    parent[a as usize] = b;
                }
            }
            Err(_) => return false,
        }
    }
    let root = find(&mut parent, 0);
    (0..triangles.len() as u32).all(|t| find(&mut parent, t) == root)
}

#[inline]
fn min3(a: f64, b: f64, c: f64) -> f64 {
    let m = if a < b { a } else { b };
    if m < c {
        m
    } else {
        c
    }
}

#[inline]
fn max3(a: f64, b: f64, c: f64) -> f64 {
    let m = if a > b { a } else { b };
    if m > c {
        m
    } else {
        c
    }
}

/// `a > b`, false when either is NaN (named so that NaN handling reads clearly).
#[inline]
fn gt(a: f64, b: f64) -> bool {
    a > b
}

#[inline]
fn finite(p: &Point) -> bool {
    p.iter().all(|x| x.is_finite())
}

/// Indices of `targets` sorted by the direction from `p` (octahedral map, quantised, Morton
/// order; ties by index), so that consecutive queries are coherent. Order only affects speed.
fn direction_order(p: &Point, targets: impl Iterator<Item = Point>) -> Vec<u32> {
    let mut keyed: Vec<(u64, u32)> = targets
        .enumerate()
        .map(|(i, t)| (direction_key(p, &t), i as u32))
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

fn direction_key(p: &Point, t: &Point) -> u64 {
    let d = [t[0] - p[0], t[1] - p[1], t[2] - p[2]];
    let l1 = d[0].abs() + d[1].abs() + d[2].abs();
    if l1 <= 0.0 || !l1.is_finite() {
        return 0;
    }
    let (mut u, mut v) = (d[0] / l1, d[1] / l1);
    if d[2] < 0.0 {
        let (pu, pv) = (u, v);
        u = (1.0 - pv.abs()) * pu.signum();
        v = (1.0 - pu.abs()) * pv.signum();
    }
    let q = |x: f64| (((x + 1.0) * 0.5).clamp(0.0, 1.0) * 65535.0) as u64;
    let (qu, qv) = (q(u), q(v));
    let mut key = 0u64;
    for bit in 0..16 {
        key |= ((qu >> bit) & 1) << (2 * bit);
        key |= ((qv >> bit) & 1) << (2 * bit + 1);
    }
    key
}

// ---------------------------------------------------------------------------------------
// Direction bins: a cube map around the viewpoint.
//
// A triangle T can block the segment (p, q) only if the direction q - p lies in the cone
// {x - p : x in T}. Each cube face F (dominant axis k, sign s) is an n x n grid over the face
// coordinates (u, w) = (d_i, d_j) / (s d_k) in [-1, 1]^2. Every triangle is listed in every
// cell that its cone may reach, computed in floating point and made conservative by margins
// far larger than the rounding errors:
// - a triangle whose corners all lie well inside one face's pyramid (|u|, |w| <= 1 - MU) is
//   listed under the box of its three projected corners (the central projection of a
//   triangle inside the pyramid is the triangle of the projected corners);
// - any other triangle is clipped, per face, against that face's pyramid enlarged by MU, and
//   listed under the box of the clipped polygon's projected vertices;
// - boxes are widened by DELTA before they are turned into cell ranges.
// Rounding errors are bounded by c * eps * (1 + |T| / dist(p, T)); triangles that are close
// to p relative to their size (dist(p, box(T)) <= KAPPA * diag(box(T)), including those whose
// box contains p) are not binned but tested by every query ("near" list), as are triangles
// whose projection produced a non-finite value. A query picks its face and cell from the
// float direction q - p (error a few eps, far below MU and DELTA), tests the near list and
// its cell's triangles exactly, and skips triangles whose box is provably farther from p
// than q. Cell assignment is only a filter: every reported blocker is an exact test.

/// Pyramid enlargement (relative, face coordinates).
const MU: f64 = 1.0 / (1u64 << 20) as f64;
/// Box widening in face coordinates.
const DELTA: f64 = 1.0 / (1u64 << 30) as f64;
/// Conditioning threshold for binning (see above).
const KAPPA2: f64 = 1.0 / (1u64 << 20) as f64; // KAPPA = 2^-10

/// Sub-cell resolution (per cell side) of the triangle boxes stored with each cell entry.
const SUB: u32 = 256;

#[derive(Clone, Debug, Default)]
struct DirectionBins {
    /// Cells per face side of the fine grid (a multiple of COARSE).
    n: usize,
    /// Fine grid (n cells per face side) for small records, coarse grid (n / COARSE) for
    /// records spanning many fine cells.
    fine: Grid,
    coarse: Grid,
    /// Scratch: records of the coarse grid (coordinates divided by COARSE).
    recs_big: Vec<Rec>,
    /// Triangles tested by every query.
    near: Vec<u32>,
    /// Lower bound on the squared distance from p to each triangle's box (slightly
    /// under-estimated to absorb rounding).
    dmin2: Vec<f64>,
    /// Cached orient3d(T, p) per triangle: -1, 0, 1, or 2 for unknown.
    side: Vec<i8>,
    /// Scratch: cell-range records before the fill.
    recs: Vec<Rec>,
    /// Back faces culled in this view (the premises of [`Scene`]'s lemmas hold).
    culled: bool,
    /// Per surface vertex: `fl(v - p)`.
    rel: Vec<Point>,
    /// Per surface vertex: face index when well inside one face's pyramid (else 255), and
    /// its face coordinates.
    vface: Vec<u8>,
    vuw: Vec<[f64; 2]>,
}

/// A triangle's conservative box on one face, in fine coordinates (cell * SUB + sub-cell).
#[derive(Clone, Copy, Debug)]
struct Rec {
    tri: u32,
    face: u8,
    u0: u32,
    u1: u32,
    w0: u32,
    w1: u32,
}

/// Coarsening factor of the second grid level.
const COARSE: u32 = 4;
/// Records spanning more fine cells than this go to the coarse grid.
const BIG_SPAN: u32 = 8;

/// One grid level: CSR of cell entries over the 6 n² cells.
#[derive(Clone, Debug, Default)]
struct Grid {
    n: usize,
    start: Vec<u32>,
    entries: Vec<Entry>,
    cursor: Vec<u32>,
}

impl Grid {
    /// Counting sort of `recs` (fine coordinates of this grid) into cells.
    fn fill(&mut self, n: usize, recs: &[Rec]) {
        self.n = n;
        let nn = n * n;
        let ncell = 6 * nn;
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        {
            let start = &mut self.start[..];
            for r in recs {
                let base = r.face as usize * nn;
                let (cu0, cu1) = ((r.u0 / SUB) as usize, (r.u1 / SUB) as usize);
                let (cw0, cw1) = ((r.w0 / SUB) as usize, (r.w1 / SUB) as usize);
                for cu in cu0..cu1 + 1 {
                    let row = base + cu * n + 1;
                    for c in &mut start[row + cw0..row + cw1 + 1] {
                        *c += 1;
                    }
                }
            }
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        let total = self.start[ncell] as usize;
        // Every slot below `total` is written by the fill; only grow (no clearing).
        if self.entries.len() < total {
            self.entries.resize(total, Entry::default());
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..ncell]);
        let last = (SUB - 1) as u8;
        for r in recs {
            let base = r.face as usize * nn;
            let (cu0, cu1) = ((r.u0 / SUB) as usize, (r.u1 / SUB) as usize);
            let (cw0, cw1) = ((r.w0 / SUB) as usize, (r.w1 / SUB) as usize);
            let (su0, su1) = ((r.u0 % SUB) as u8, (r.u1 % SUB) as u8);
            let (sw0, sw1) = ((r.w0 % SUB) as u8, (r.w1 % SUB) as u8);
            for cu in cu0..cu1 + 1 {
                let row = base + cu * n;
                let u0 = if cu == cu0 { su0 } else { 0 };
                let u1 = if cu == cu1 { su1 } else { last };
                for cw in cw0..cw1 + 1 {
                    let cell = row + cw;
                    let slot = self.cursor[cell] as usize;
                    self.cursor[cell] += 1;
                    self.entries[slot] = Entry {
                        tri: r.tri,
                        u0,
                        u1,
                        w0: if cw == cw0 { sw0 } else { 0 },
                        w1: if cw == cw1 { sw1 } else { last },
                    };
                }
            }
        }
    }
}

/// A cell entry: the triangle and its box within the cell, in sub-cells (inclusive).
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    tri: u32,
    u0: u8,
    u1: u8,
    w0: u8,
    w1: u8,
}

/// Face of a direction: (axis k, sign s as ±1) → index 2k + (s < 0).
#[inline]
fn face_of(d: &Point) -> (usize, f64) {
    let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
    let k = if ax >= ay && ax >= az {
        0
    } else if ay >= az {
        1
    } else {
        2
    };
    (k, if d[k] >= 0.0 { 1.0 } else { -1.0 })
}

#[inline]
fn face_index(k: usize, s: f64) -> usize {
    2 * k + (s < 0.0) as usize
}

/// Fine coordinate of face coordinate `x` (about [-1, 1]) on a grid of `nf` steps: a
/// monotone function of `x`, clamped to `0..nf` (NaN maps to 0; callers reject NaN first).
#[inline]
fn fine_coord(x: f64, nf: f64) -> u32 {
    let c = (x + 1.0) * 0.5 * nf;
    if c >= 0.0 {
        // Truncation is floor for non-negative values (and avoids a libm call).
        (if c < nf - 1.0 { c } else { nf - 1.0 }) as u32
    } else {
        0
    }
}

impl DirectionBins {
    fn build(&mut self, scene: &Scene, p: &Point, cull: bool) {
        self.culled = cull;
        let nt = scene.triangles.len();
        // About 7 entries per cell on average, each with a sub-cell box.
        let n0 = (((nt as f64) / 6.0).sqrt().ceil() as usize).clamp(1, 1024);
        let c = COARSE as usize;
        let n = n0.div_ceil(c) * c;
        self.n = n;
        let nf = (n as u32 * SUB) as f64;
        self.near.clear();
        self.recs.clear();
        self.dmin2.clear();
        self.dmin2.resize(nt, 0.0);
        self.side.clear();
        self.side.resize(nt, 2);
        let nv = scene.positions.len();
        self.rel.resize(nv, [0.0; 3]);
        self.vface.resize(nv, 255);
        self.vuw.resize(nv, [0.0; 2]);
        for (((q, rel), vf), vuw) in scene
            .positions
            .iter()
            .zip(self.rel.iter_mut())
            .zip(self.vface.iter_mut())
            .zip(self.vuw.iter_mut())
        {
            let x = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let (k, s) = face_of(&x);
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let den = s * x[k];
            let (u, w) = (x[i] / den, x[j] / den);
            let ok = gt(den, 0.0) && u.abs() <= 1.0 - MU && w.abs() <= 1.0 - MU;
            *rel = x;
            *vf = if ok { face_index(k, s) as u8 } else { 255 };
            *vuw = [u, w];
        }
        debug_assert_eq!(self.rel.len(), nv);
        let range = |lo: f64, hi: f64| -> (u32, u32) {
            (fine_coord(lo - DELTA, nf), fine_coord(hi + DELTA, nf))
        };
        for t in 0..nt {
            let tri = &scene.triangles[t];
            if cull {
                let s = scene.planes[t].orient(
                    &scene.positions[tri[0] as usize],
                    &scene.positions[tri[1] as usize],
                    &scene.positions[tri[2] as usize],
                    p,
                );
                self.side[t] = s.as_i32() as i8;
                if s != Sign::Negative {
                    // Never tested: its dmin2 is never read.
                    continue;
                }
            }
            let b = &scene.boxes[t];
            let mut d2 = 0.0;
            for k in 0..3 {
                // Plain comparisons (all finite): the gap to the box along axis k.
                let lo = b.min[k] - p[k];
                let hi = p[k] - b.max[k];
                let g = if lo > 0.0 {
                    lo
                } else if hi > 0.0 {
                    hi
                } else {
                    0.0
                };
                d2 += g * g;
            }
            // Under-estimate by a relative margin (rounding of the sum and squares), and
            // absorb gradual underflow of the squares.
            self.dmin2[t] = (d2 * (1.0 - 1e-12) - f64::MIN_POSITIVE).max(0.0);
            if !gt(d2, KAPPA2 * scene.diag2[t]) || !d2.is_finite() {
                self.near.push(t as u32);
                continue;
            }
            let (v0, v1, v2) = (tri[0] as usize, tri[1] as usize, tri[2] as usize);
            let f = self.vface[v0];
            if f != 255 && self.vface[v1] == f && self.vface[v2] == f {
                // Fast path: all corners well inside one face's pyramid (convex), so the
                // triangle's cone projects to the triangle of the projected corners.
                let (a, b, c) = (self.vuw[v0], self.vuw[v1], self.vuw[v2]);
                // (All finite here: plain comparisons, no NaN handling needed.)
                let (u0, u1) = range(min3(a[0], b[0], c[0]), max3(a[0], b[0], c[0]));
                let (w0, w1) = range(min3(a[1], b[1], c[1]), max3(a[1], b[1], c[1]));
                self.recs.push(Rec {
                    tri: t as u32,
                    face: f,
                    u0,
                    u1,
                    w0,
                    w1,
                });
                continue;
            }
            let c = [self.rel[v0], self.rel[v1], self.rel[v2]];
            // Slow path: clip against each face's enlarged pyramid.
            let mut ok = true;
            let before = self.recs.len();
            for k in 0..3 {
                for s in [1.0f64, -1.0] {
                    match clip_to_pyramid(&c, k, s) {
                        Clip::Empty => {}
                        Clip::Bad => ok = false,
                        Clip::Box(umin, umax, wmin, wmax) => {
                            let (u0, u1) = range(umin, umax);
                            let (w0, w1) = range(wmin, wmax);
                            self.recs.push(Rec {
                                tri: t as u32,
                                face: face_index(k, s) as u8,
                                u0,
                                u1,
                                w0,
                                w1,
                            });
                        }
                    }
                }
            }
            if !ok {
                self.recs.truncate(before);
                self.near.push(t as u32);
            }
        }
        // Records spanning many fine cells go to the coarse grid.
        self.recs_big.clear();
        let mut k = 0;
        for r in 0..self.recs.len() {
            let rec = self.recs[r];
            let span = (rec.u1 / SUB - rec.u0 / SUB + 1) * (rec.w1 / SUB - rec.w0 / SUB + 1);
            if span > BIG_SPAN {
                // Integer division of fine coordinates is monotone: a query inside the fine
                // box is inside the coarse one.
                self.recs_big.push(Rec {
                    u0: rec.u0 / COARSE,
                    u1: rec.u1 / COARSE,
                    w0: rec.w0 / COARSE,
                    w1: rec.w1 / COARSE,
                    ..rec
                });
            } else {
                self.recs[k] = rec;
                k += 1;
            }
        }
        self.recs.truncate(k);
        self.fine.fill(n, &self.recs);
        self.coarse.fill(n / COARSE as usize, &self.recs_big);
    }

    /// The cell and sub-cell position of direction `d` (finite, non-zero), or `None` if it
    /// cannot be computed.
    #[inline]
    fn locate_dir(&self, d: &Point) -> Option<(usize, u32, u32, [f64; 2])> {
        let (k, s) = face_of(d);
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let den = s * d[k];
        let u = d[i] / den;
        let w = d[j] / den;
        if !gt(den, 0.0) || !u.is_finite() || !w.is_finite() {
            return None;
        }
        let n = self.n;
        let nf = (n as u32 * SUB) as f64;
        let (gu, gw) = (fine_coord(u, nf), fine_coord(w, nf));
        Some((face_index(k, s), gu, gw, [u, w]))
    }

    /// Float filter (conservative): may the cone of triangle `tri` contain the query direction
    /// with face `face` and face coordinates `uw`? Decides only for triangles whose corners
    /// are all well inside one face's pyramid: their cone projects onto the triangle of the
    /// projected corners, and those corners and `uw` are within a few ulps (|u|, |w| <= 1) of
    /// their exact values, far below the margin used here. Otherwise answers `true`.
    #[inline]
    fn may_cover(&self, tri: &[u32; 3], face: usize, uw: [f64; 2]) -> bool {
        let f = self.vface[tri[0] as usize];
        if f == 255 || self.vface[tri[1] as usize] != f || self.vface[tri[2] as usize] != f {
            return true;
        }
        if f as usize != face {
            // The cone is inside another face's pyramid, MU away from its boundary.
            return false;
        }
        let a = self.vuw[tri[0] as usize];
        let b = self.vuw[tri[1] as usize];
        let c = self.vuw[tri[2] as usize];
        let cross = |o: &[f64; 2], e: &[f64; 2], x: &[f64; 2]| {
            (e[0] - o[0]) * (x[1] - o[1]) - (e[1] - o[1]) * (x[0] - o[0])
        };
        let area = cross(&a, &b, &c);
        if area.abs() <= 1e-9 {
            return true;
        }
        let sigma = area.signum();
        for (o, e) in [(&a, &b), (&b, &c), (&c, &a)] {
            let len = (e[0] - o[0]).abs() + (e[1] - o[1]).abs();
            // Distance margin 1e-9 (face units) plus 1e-12 for rounding (errors are ~1e-15).
            if sigma * cross(o, e, &uw) < -(1e-9 * len + 1e-12) {
                return false;
            }
        }
        true
    }

    /// Exact test of the open segment `(p, q)` against triangle `t` (`d = fl(q - p)`), with
    /// the view's cached side of `p` and float-filtered predicates on the view's differences.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn test(
        &mut self,
        scene: &Scene,
        t: u32,
        p: &Point,
        q: &Point,
        d: &Point,
        target: Option<u32>,
        face: usize,
        uw: [f64; 2],
    ) -> bool {
        let tri = &scene.triangles[t as usize];
        let incident = matches!(target, Some(v) if tri.contains(&v));
        let cached = self.side[t as usize];
        if incident && (cached == -1 || cached == 1) {
            // q is a corner, so in the plane; p is not: no contact.
            return false;
        }
        if (cached == -1 || cached == 1) && !self.may_cover(tri, face, uw) {
            return false;
        }
        let (a, b, c) = (
            &scene.positions[tri[0] as usize],
            &scene.positions[tri[1] as usize],
            &scene.positions[tri[2] as usize],
        );
        let plane = &scene.planes[t as usize];
        let sp = match cached {
            -1 => Sign::Negative,
            0 => Sign::Zero,
            1 => Sign::Positive,
            _ => {
                let s = plane.orient(a, b, c, p);
                self.side[t as usize] = s.as_i32() as i8;
                s
            }
        };
        if sp == Sign::Zero {
            return scene.blocks(t, p, q, target, Some(sp));
        }
        if incident || !self.may_cover(tri, face, uw) {
            return false;
        }
        let sq = plane.orient(a, b, c, q);
        if sq == Sign::Zero || sq == sp {
            return false;
        }
        // Transversal: the line pq meets the closed triangle iff the three edge signs never
        // take both strict signs.
        let (ra, rb, rc) = (
            &self.rel[tri[0] as usize],
            &self.rel[tri[1] as usize],
            &self.rel[tri[2] as usize],
        );
        let o1 = orient3d_from_differences(d, ra, rb, p, q, a, b);
        let o2 = orient3d_from_differences(d, rb, rc, p, q, b, c);
        if o1.as_i32() * o2.as_i32() < 0 {
            return false;
        }
        let o3 = orient3d_from_differences(d, rc, ra, p, q, c, a);
        o1.as_i32() * o3.as_i32() >= 0 && o2.as_i32() * o3.as_i32() >= 0
    }

    fn answer(&mut self, scene: &Scene, p: &Point, targets: &[Target], out: &mut [bool]) {
        let mut hint = u32::MAX;
        let near = std::mem::take(&mut self.near);
        for (i, &t) in targets.iter().enumerate() {
            let q = scene.target_point(t);
            let vid = match t {
                Target::Vertex(v) => Some(v),
                Target::Point(_) => None,
            };
            if !finite(&q) {
                out[i] = false;
                continue;
            }
            let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            if d == [0.0, 0.0, 0.0] {
                // Empty open segment (q == p exactly: a difference rounds to 0 only then).
                out[i] = true;
                continue;
            }
            if self.culled {
                if let Some(v) = vid {
                    let around = scene.vertex_tris.row(v as usize);
                    // Sides are all known in a culled view.
                    if !around.is_empty() && around.iter().all(|&t| self.side[t as usize] >= 0) {
                        out[i] = false;
                        continue;
                    }
                }
            }
            let Some((face, gu, gw, uw)) = self.locate_dir(&d) else {
                out[i] = scene.clear_bvh(p, &q, vid, &mut hint);
                continue;
            };
            // Upper bound on |q - p|²: triangles whose box is farther cannot block.
            let len2 =
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * (1.0 + 1e-12) + f64::MIN_POSITIVE;
            if (hint as usize) < scene.triangles.len()
                && self.dmin2[hint as usize] <= len2
                && self.test(scene, hint, p, &q, &d, vid, face, uw)
            {
                out[i] = false;
                continue;
            }
            let mut clear = true;
            for &nt in &near {
                if self.dmin2[nt as usize] <= len2 && self.test(scene, nt, p, &q, &d, vid, face, uw)
                {
                    clear = false;
                    hint = nt;
                    break;
                }
            }
            if clear {
                'levels: for level in 0..2 {
                    let (gu, gw) = if level == 0 {
                        (gu / COARSE, gw / COARSE)
                    } else {
                        (gu, gw)
                    };
                    let (su, sw) = ((gu % SUB) as u8, (gw % SUB) as u8);
                    let grid = if level == 0 { &self.coarse } else { &self.fine };
                    let c =
                        face * grid.n * grid.n + (gu / SUB) as usize * grid.n + (gw / SUB) as usize;
                    let (s, e) = (grid.start[c] as usize, grid.start[c + 1] as usize);
                    for k in s..e {
                        let grid = if level == 0 { &self.coarse } else { &self.fine };
                        let en = grid.entries[k];
                        if su < en.u0 || su > en.u1 || sw < en.w0 || sw > en.w1 {
                            continue;
                        }
                        if self.dmin2[en.tri as usize] <= len2
                            && self.test(scene, en.tri, p, &q, &d, vid, face, uw)
                        {
                            clear = false;
                            hint = en.tri;
                            break 'levels;
                        }
                    }
                }
            }
            out[i] = clear;
        }
        self.near = near;
    }
}

enum Clip {
    Empty,
    /// Non-finite or degenerate projection: the caller lists the triangle as near.
    Bad,
    Box(f64, f64, f64, f64),
}

/// Clip the triangle `c` (corners relative to p) against the pyramid of face (k, s) enlarged
/// by MU and return the box of the clipped polygon's projection, clamped to [-1, 1]².
fn clip_to_pyramid(c: &[Point; 3], k: usize, s: f64) -> Clip {
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let mut poly: [Point; 12] = [[0.0; 3]; 12];
    let mut len = 3;
    poly[..3].copy_from_slice(c);
    let mut tmp: [Point; 12] = [[0.0; 3]; 12];
    let planes: [(usize, f64); 4] = [(i, 1.0), (i, -1.0), (j, 1.0), (j, -1.0)];
    // Quick reject: all corners strictly outside one plane (the same float test the clip
    // below would make, so the answer is unchanged).
    for &(axis, sign) in &planes {
        if c.iter()
            .all(|x| s * x[k] * (1.0 + MU) - sign * x[axis] < 0.0)
        {
            return Clip::Empty;
        }
    }
    for &(axis, sign) in &planes {
        // f(x) = s x_k (1 + MU) - sign * x_axis >= 0
        let f = |x: &Point| s * x[k] * (1.0 + MU) - sign * x[axis];
        let mut m = 0;
        for e in 0..len {
            let a = poly[e];
            let b = poly[(e + 1) % len];
            let (fa, fb) = (f(&a), f(&b));
            if !fa.is_finite() || !fb.is_finite() {
                return Clip::Bad;
            }
            if fa >= 0.0 {
                tmp[m] = a;
                m += 1;
            }
            if (fa >= 0.0) != (fb >= 0.0) {
                let t = fa / (fa - fb);
                tmp[m] = [
                    a[0] + t * (b[0] - a[0]),
                    a[1] + t * (b[1] - a[1]),
                    a[2] + t * (b[2] - a[2]),
                ];
                m += 1;
            }
        }
        len = m;
        if len == 0 {
            return Clip::Empty;
        }
        poly[..len].copy_from_slice(&tmp[..len]);
    }
    let (mut umin, mut umax, mut wmin, mut wmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for x in &poly[..len] {
        let den = s * x[k];
        if !gt(den, 0.0) {
            return Clip::Bad;
        }
        let u = x[i] / den;
        let w = x[j] / den;
        if !u.is_finite() || !w.is_finite() {
            return Clip::Bad;
        }
        umin = umin.min(u);
        umax = umax.max(u);
        wmin = wmin.min(w);
        wmax = wmax.max(w);
    }
    Clip::Box(umin.max(-1.0), umax.min(1.0), wmin.max(-1.0), wmax.min(1.0))
}

/// The whole visibility matrix: for each candidate (row), the sorted ids of the surface
/// vertices it sees. Parallel over candidates (rayon), deterministic.
pub fn compute(
    surface: &Surface,
    candidates: &[Point],
    opts: &Options,
    progress: &Progress,
) -> VisibilityMatrix {
    let scene = Scene::new(surface);
    compute_with_scene(&scene, candidates, opts, progress)
}

/// [`compute`] on a prepared [`Scene`].
pub fn compute_with_scene(
    scene: &Scene,
    candidates: &[Point],
    opts: &Options,
    progress: &Progress,
) -> VisibilityMatrix {
    let bar = progress.stage("visibility", candidates.len() as u64);
    let rows: Vec<Vec<u32>> = candidates
        .par_iter()
        .with_max_len(1)
        .map_init(DirectionBins::default, |bins, c| {
            let row = scene.visible_from_with(c, opts, bins);
            bar.inc(1);
            row
        })
        .collect();
    bar.finish();
    VisibilityMatrix::from_candidate_rows(scene.n_vertices(), &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Axis-aligned box [0, 2]^3 split into 12 outward triangles.
    fn cube() -> Surface {
        crate::test_fixtures::cube_surface()
    }

    #[test]
    fn interior_point_of_cube_sees_all_corners() {
        let s = cube();
        let m = compute(
            &s,
            &[[1.0, 1.0, 1.0], [0.5, 1.5, 0.25]],
            &Options::default(),
            &Progress::hidden(),
        );
        assert_eq!(m.seen_by(0), &[0, 1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(m.seen_by(1), &[0, 1, 2, 3, 4, 5, 6, 7]);
        assert!(m.covers(&[0]));
    }

    #[test]
    fn culling_only_under_its_premises() {
        let s = cube();
        let scene = Scene::new(&s);
        let opts = Options::default();
        let inside = [1.0, 1.0, 1.0];
        assert!(scene.closed_connected);
        assert!(scene.can_cull(&inside, &opts));
        assert!(!scene.can_cull(&[1.0, 1.0, 0.0], &opts)); // on the boundary
        assert!(!scene.can_cull(&[3.0, 1.0, 1.0], &opts)); // outside
        assert!(!scene.can_cull(
            &inside,
            &Options {
                cull_back_faces: false,
                ..opts.clone()
            }
        ));
        // Inward orientation: balance -1, no culling, same (exact) answers.
        let mut inward = s.clone();
        inward.flip();
        let si = Scene::new(&inward);
        assert_eq!(
            si.locator().locate_with_balance(&inside),
            (Location::Inside, -1)
        );
        assert!(!si.can_cull(&inside, &opts));
        assert_eq!(si.visible_from(&inside, &opts).len(), 8);
        // One flipped triangle: not consistently oriented.
        let mut bad = s.clone();
        bad.triangles[3].swap(1, 2);
        assert!(!Scene::new(&bad).closed_connected);
        // Two disjoint cubes: not edge-connected.
        let mut two = s.clone();
        let off = two.positions.len() as u32;
        two.positions
            .extend(s.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
        two.triangles.extend(
            s.triangles
                .iter()
                .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
        );
        assert!(!Scene::new(&two).closed_connected);
        assert!(scene.locator().locate_with_balance(&inside) == (Location::Inside, 1));
    }

    #[test]
    fn points_on_the_surface() {
        let s = cube();
        let scene = Scene::new(&s);
        // From the centre of the bottom face to a bottom corner: along the face, blocked.
        assert!(!scene.sees_vertex(&[1.0, 1.0, 0.0], 0));
        // From the bottom-face centre to a top corner: through the interior, clear.
        assert!(scene.sees_vertex(&[1.0, 1.0, 0.0], 7));
        // Corner to corner along an edge: blocked; across the interior diagonal: clear.
        assert!(!scene.sees_vertex(&s.positions[0], 1));
        assert!(scene.sees_vertex(&s.positions[0], 7));
        // Along a face diagonal (the shared edge of the face's two triangles): blocked.
        assert!(!scene.sees_vertex(&s.positions[0], 3));
        // Interior targets.
        let v = scene.visible_points(&[1.0, 1.0, 1.0], &[[0.5, 0.5, 0.5], [1.0, 1.0, 3.0]]);
        assert_eq!(v, vec![true, false]);
    }
}
