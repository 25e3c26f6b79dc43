//! Shadow cuts: refine a tet mesh along the shadow surface of a guard, so that the guard's
//! visible region is (nearly) a union of tets closed under its entry faces.
//!
//! What it computes: a guard `g` strictly inside the solid sees a boundary edge `e = (a, b)`
//! as a *silhouette* when `g` is strictly on the inner side of one of its two boundary
//! triangles (the front one) and strictly on the outer side of the other. Behind such an
//! edge the visible region ends on the plane through `g` and `e`; the *shadow* side of that
//! plane is the side of the front triangle's third vertex (the solid's exterior near `e`
//! lies there). [`cut_shadows`] cuts, for every silhouette edge whose ends `g` sees
//! (exact segment tests, [`Scene::segment_is_clear`]), the tets met by the plane through
//! `a`, `b` and a point `q` moved from `g` towards the shadow side by `tilt` × the distance
//! from `g` to its farthest boundary vertex (one distance per guard, so that edges on one
//! line give one plane): `g` is
//! then strictly on the lit side of the cut plane (exact check; an edge whose rounded `q`
//! misses that is skipped), so the cut faces are exit faces for `g`, never entry faces. Only
//! the tets met by the plane *behind* `e` inside the wedge of rays from `q` through `e`
//! (found by a walk from the tets around `e`, exact side tests against the wedge's planes;
//! the wedge test over-approximates, which only adds cuts) are cut, with [`Cutter::cut`] —
//! every piece of each input tet met, so that a tet met by several shadow planes is cut into
//! the cells of their arrangement (a cell cut by one plane of a seam only would straddle
//! the other).
//!
//! Guarantees: those of [`Cutter::cut`] (conforming, positive, the same boundary
//! triangles, parents recorded). The visible region itself is not certified here: what a
//! guard may take is still decided by the growth's exact face rule on the cut mesh.
//!
//! Cost: one exact side test per boundary triangle and per silhouette edge, two segment
//! visibility queries per silhouette edge, and per cut plane a walk over the tets it meets
//! behind its edge plus the splits.

use super::cut::{CutReport, Cutter, Plane};
use super::options::Options;
use super::run::Run;
use crate::geometry::predicates::{orient3d, Sign};
use crate::math::{dot, sub, tri_normal};
use crate::mesh::{Point, TetAdjacency, TetMesh, NONE};
use crate::progress::Progress;
use crate::visibility::Scene;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::time::Instant;

/// Options of [`cut_shadows`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowOptions {
    /// Angle (radians, small) by which each cut plane is turned about its edge away from the
    /// guard, so the guard is strictly on the lit side (default 1e-7).
    pub tilt: f64,
    /// Cut behind silhouette edges with one end hidden from the guard too (default true; the
    /// shadow face then starts at the edge's visible part, and the cut over-approximates it).
    pub partly_visible: bool,
}

impl Default for ShadowOptions {
    fn default() -> Self {
        ShadowOptions {
            tilt: 1e-7,
            partly_visible: true,
        }
    }
}

/// What [`cut_shadows`] did for one guard.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShadowReport {
    /// The cut planes, in the order they were cut.
    pub cut_planes: Vec<Plane>,
    /// Silhouette edges of the boundary seen from the guard.
    pub silhouette_edges: usize,
    /// Of those, the ones whose two ends the guard sees: one cut plane each.
    pub planes: usize,
    /// Planes skipped because the rounded tilted plane did not put the guard strictly on
    /// the lit side.
    pub skipped_planes: usize,
    /// Tets the walks offered to the cuts (with repetition over planes).
    pub region_tets: usize,
    /// Sum of the cuts' reports.
    pub cut: CutReport,
    /// The tet budget stopped the cuts before every plane was cut.
    pub budget_reached: bool,
}

/// A boundary edge with its two boundary triangles (outward oriented) and a tet holding it.
struct Edge {
    a: u32,
    b: u32,
    tris: [[u32; 3]; 2],
    tet: u32,
}

fn boundary_edges(c: &Cutter) -> Vec<Edge> {
    // Edge → its boundary triangles, each with the tet that holds it.
    type Holders = Vec<([u32; 3], u32)>;
    let mut by_edge: BTreeMap<(u32, u32), Holders> = BTreeMap::new();
    for (t, nb) in c.neighbors.iter().enumerate() {
        for i in 0..4 {
            if nb[i] == NONE {
                let f = c.mesh.face(t, i);
                for k in 0..3 {
                    let (x, y) = (f[k], f[(k + 1) % 3]);
                    by_edge
                        .entry((x.min(y), x.max(y)))
                        .or_default()
                        .push((f, t as u32));
                }
            }
        }
    }
    by_edge
        .into_iter()
        .filter(|(_, v)| v.len() == 2)
        .map(|((a, b), v)| Edge {
            a,
            b,
            tris: [v[0].0, v[1].0],
            tet: v[0].1,
        })
        .collect()
}

fn third(tri: &[u32; 3], a: u32, b: u32) -> u32 {
    tri.iter().copied().find(|&x| x != a && x != b).unwrap_or(a)
}

/// Cut the tets of `cutter` along the shadow planes of guard `g` (see the module doc).
/// `scene` is the solid's boundary surface (for the exact visibility of edge ends).
pub fn cut_shadows(
    cutter: &mut Cutter,
    scene: &Scene,
    face_tets: &[u32],
    g: &Point,
    options: &ShadowOptions,
) -> ShadowReport {
    let everywhere = Budget {
        allowed: &|_| true,
        max_tets: usize::MAX,
    };
    cut_shadows_within(cutter, scene, face_tets, g, options, &everywhere)
}

/// Where [`cut_shadows_within`] may cut, and until when.
pub(crate) struct Budget<'a> {
    /// Accepts the input tets whose pieces may be cut.
    pub allowed: &'a dyn Fn(u32) -> bool,
    /// No cut once the mesh has this many tets or more ([`ShadowReport::budget_reached`]).
    pub max_tets: usize,
}

/// [`cut_shadows`] within `budget`: only the tets cut from the input tets it allows, and no
/// cut once the mesh has its `max_tets`.
pub(crate) fn cut_shadows_within(
    cutter: &mut Cutter,
    scene: &Scene,
    face_tets: &[u32],
    g: &Point,
    options: &ShadowOptions,
    budget: &Budget,
) -> ShadowReport {
    let (allowed, max_tets) = (budget.allowed, budget.max_tets);
    let mut report = ShadowReport::default();
    let edges = boundary_edges(cutter);
    let pos = |c: &Cutter, v: u32| c.mesh.positions[v as usize];
    // The tilt's length scale: the farthest boundary vertex from the guard.
    let reach = edges
        .iter()
        .flat_map(|e| [e.a, e.b])
        .map(|v| {
            let d = sub(&pos(cutter, v), g);
            dot(&d, &d)
        })
        .fold(0.0, f64::max)
        .sqrt();
    for e in &edges {
        let s: Vec<Sign> = e
            .tris
            .iter()
            .map(|t| {
                let p = &cutter.mesh.positions;
                orient3d(&p[t[0] as usize], &p[t[1] as usize], &p[t[2] as usize], g)
            })
            .collect();
        // Outward triangles: the inner side is negative.
        let front = match (s[0], s[1]) {
            (Sign::Negative, Sign::Positive) => 0,
            (Sign::Positive, Sign::Negative) => 1,
            _ => continue,
        };
        report.silhouette_edges += 1;
        let (pa, pb) = (pos(cutter, e.a), pos(cutter, e.b));
        let (va, vb) = (
            scene.segment_is_clear(g, &pa),
            scene.segment_is_clear(g, &pb),
        );
        if !(va && vb || options.partly_visible && (va || vb)) {
            continue;
        }
        let cf = pos(cutter, third(&e.tris[front], e.a, e.b));
        let shadow = orient3d(&pa, &pb, g, &cf);
        if shadow == Sign::Zero {
            report.skipped_planes += 1;
            continue;
        }
        // q = g moved towards the shadow side, normal to the plane (a, b, g), by the same
        // distance for every edge of this guard: edges on one line then give one plane.
        let n = tri_normal(&pa, &pb, g);
        let nl = dot(&n, &n).sqrt();
        if nl == 0.0 || !nl.is_finite() {
            report.skipped_planes += 1;
            continue;
        }
        let k = shadow.as_i32() as f64 * options.tilt * reach / nl;
        let q = [g[0] + k * n[0], g[1] + k * n[1], g[2] + k * n[2]];
        let plane = Plane { a: pa, b: pb, c: q };
        let shadow_side = plane.side(&cf);
        if shadow_side == Sign::Zero || plane.side(g) != shadow_side.flip() {
            report.skipped_planes += 1;
            continue;
        }
        if cutter.mesh.tets.len() >= max_tets {
            report.budget_reached = true;
            break;
        }
        let landings = landing_tets(cutter, scene, face_tets, g, &pa, &pb, reach);
        let region = wedge_region(cutter, e, &plane, allowed, &landings);
        if region.is_empty() {
            continue;
        }
        report.planes += 1;
        report.cut_planes.push(plane);
        report.region_tets += region.len();
        let r = cutter.cut(&plane, &region);
        report.cut.splits += r.splits;
        report.cut.boundary_edges += r.boundary_edges;
        report.cut.degenerate_edges += r.degenerate_edges;
        report.cut.straddling += r.straddling;
    }
    report
}

/// The input tets holding the boundary triangles where rays from `g` through sample points
/// of the edge `(pa, pb)` first meet the boundary beyond the edge (a floating point choice
/// of where to start a walk: a poor one only changes which tets are cut).
fn landing_tets(
    c: &Cutter,
    scene: &Scene,
    face_tets: &[u32],
    g: &Point,
    pa: &Point,
    pb: &Point,
    reach: f64,
) -> Vec<u32> {
    let mut out = Vec::new();
    for f in [0.25, 0.5, 0.75] {
        let s: Point = std::array::from_fn(|k| pa[k] + f * (pb[k] - pa[k]));
        let d = sub(&s, g);
        let l = dot(&d, &d).sqrt();
        if l == 0.0 || !l.is_finite() {
            continue;
        }
        // From just beyond the edge to past the solid's far side.
        let k0 = 1.0 + 1e-9 * reach / l;
        let k1 = 1.0 + 2.0 * reach / l;
        let from: Point = std::array::from_fn(|k| g[k] + k0 * d[k]);
        let to: Point = std::array::from_fn(|k| g[k] + k1 * d[k]);
        if let Some(&(t, _)) = scene.hits_along(&from, &to).first() {
            if let Some(&input) = face_tets.get(t as usize) {
                if (input as usize) < c.parent.len() {
                    out.push(input);
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The tets met by `plane` behind edge `e` within the wedge of rays from the plane's third
/// point through `e` (over-approximated), found by a walk from the tets around `e`.
fn wedge_region(
    c: &Cutter,
    e: &Edge,
    plane: &Plane,
    allowed: &dyn Fn(u32) -> bool,
    landings: &[u32],
) -> Vec<u32> {
    let (pa, pb, q) = (plane.a, plane.b, plane.c);
    let n = tri_normal(&pa, &pb, &q);
    let scale =
        dot(&sub(&pb, &pa), &sub(&pb, &pa)).sqrt() / dot(&n, &n).sqrt().max(f64::MIN_POSITIVE);
    let off = |p: &Point| {
        [
            p[0] + scale * n[0],
            p[1] + scale * n[1],
            p[2] + scale * n[2],
        ]
    };
    let (an, bn) = (off(&pa), off(&pb));
    // Behind e: the side of (a, b, a + n) away from q; between the rays: towards b of
    // (q, a, a + n) and towards a of (q, b, b + n).
    let walls = [
        (
            Plane {
                a: pa,
                b: pb,
                c: an,
            },
            orient3d(&pa, &pb, &an, &q).flip(),
        ),
        (Plane { a: q, b: pa, c: an }, orient3d(&q, &pa, &an, &pb)),
        (Plane { a: q, b: pb, c: bn }, orient3d(&q, &pb, &bn, &pa)),
    ];
    if walls.iter().any(|w| w.1 == Sign::Zero) {
        return Vec::new();
    }
    let mut side: HashMap<u32, [Sign; 4]> = HashMap::new();
    let mut sides = |v: u32| -> [Sign; 4] {
        *side.entry(v).or_insert_with(|| {
            let p = &c.mesh.positions[v as usize];
            [
                plane.side(p),
                walls[0].0.side(p),
                walls[1].0.side(p),
                walls[2].0.side(p),
            ]
        })
    };
    let mut accept = |t: u32| -> bool {
        if !allowed(c.parent[t as usize]) {
            return false;
        }
        let v = c.mesh.tets[t as usize];
        if v.contains(&e.a) && v.contains(&e.b) {
            return true;
        }
        let s: [[Sign; 4]; 4] = std::array::from_fn(|i| sides(v[i]));
        let straddles =
            s.iter().any(|x| x[0] == Sign::Positive) && s.iter().any(|x| x[0] == Sign::Negative);
        straddles && (0..3).all(|w| s.iter().any(|x| x[w + 1] != walls[w].1.flip()))
    };
    let start: Vec<u32> = c
        .pieces(c.parent[e.tet as usize])
        .filter(|&t| allowed(c.parent[t as usize]))
        .filter(|&t| {
            let v = c.mesh.tets[t as usize];
            v.contains(&e.a) && v.contains(&e.b)
        })
        .collect();
    let mut seen: HashMap<u32, bool> = HashMap::new();
    let mut queue: VecDeque<u32> = VecDeque::new();
    for t in start {
        seen.insert(t, true);
        queue.push_back(t);
    }
    // Where the rays grazing `e` come back into the solid (a convex edge's shadow starts
    // there, away from `e`): the pieces there and around them that the plane meets.
    for &input in landings {
        let near: Vec<u32> = c
            .pieces(input)
            .flat_map(|t| std::iter::once(t).chain(c.neighbors[t as usize]))
            .filter(|&t| t != NONE)
            .collect();
        for t in near {
            if let std::collections::hash_map::Entry::Vacant(v) = seen.entry(t) {
                let ok = accept(t);
                v.insert(ok);
                if ok {
                    queue.push_back(t);
                }
            }
        }
    }
    let mut out = Vec::new();
    while let Some(t) = queue.pop_front() {
        out.push(t);
        for &n in &c.neighbors[t as usize] {
            if n == NONE || seen.contains_key(&n) {
                continue;
            }
            let ok = accept(n);
            seen.insert(n, ok);
            if ok {
                queue.push_back(n);
            }
        }
    }
    // Every piece of the input tets met: a tet crossed by several shadow planes is cut by
    // each of them whole, so its cells are those of the planes' arrangement, each on one
    // side of every plane (pieces cut by one plane only would straddle a seam of two).
    let mut inputs: Vec<u32> = out.iter().map(|&t| c.parent[t as usize]).collect();
    inputs.sort_unstable();
    inputs.dedup();
    let mut all: Vec<u32> = inputs.iter().flat_map(|&i| c.pieces(i)).collect();
    all.sort_unstable();
    all
}

/// Step 0 of [`decompose`](super::decompose()) ([`Options::shadow_cut`]): the input mesh cut
/// along the shadow planes of every input guard.
pub(super) struct GuardCuts {
    /// The cut mesh (the input vertices first) and the input tet of each of its tets.
    pub mesh: TetMesh,
    pub parent: Vec<u32>,
    /// Planes cut and edges split in all, and whether the tet budget stopped the cuts.
    planes: usize,
    splits: usize,
    budget_reached: bool,
    seconds: f64,
}

impl GuardCuts {
    /// Cut `mesh` (face adjacency `adj`) along the shadow planes of every guard of `guards`,
    /// each guard within the input tets nearest to it among the guards, and stop once the
    /// mesh has [`Options::max_tet_growth`] times the input's tets. Returns the cuts and the
    /// cut mesh's face adjacency (the cutter keeps it current: no rebuild).
    pub fn new(
        mesh: &TetMesh,
        adj: TetAdjacency,
        guards: &[Point],
        opts: &Options,
        progress: &Progress,
    ) -> (GuardCuts, Vec<[u32; 4]>) {
        let t0 = Instant::now();
        let bar = progress.stage("shadow cuts", guards.len() as u64);
        let boundary = mesh.boundary(&adj);
        let scene = Scene::new(&boundary.surface);
        let face_tets: Vec<u32> = boundary.faces.iter().map(|f| f.0).collect();
        // Nearest by centroid distance: it only selects where to cut.
        let nearest: Vec<u32> = (0..mesh.tets.len())
            .into_par_iter()
            .map(|t| {
                let q = mesh.corners(t);
                let c: Point =
                    std::array::from_fn(|k| 0.25 * (q[0][k] + q[1][k] + q[2][k] + q[3][k]));
                let d2 = |g: &Point| (0..3).map(|k| (g[k] - c[k]) * (g[k] - c[k])).sum::<f64>();
                (0..guards.len())
                    .min_by(|&a, &b| d2(&guards[a]).total_cmp(&d2(&guards[b])).then(a.cmp(&b)))
                    .unwrap_or(0) as u32
            })
            .collect();
        let max_tets = (opts.max_tet_growth * mesh.tets.len() as f64) as usize;
        let mut cutter = Cutter::new(mesh.clone(), adj.neighbors);
        let (mut planes, mut splits, mut budget_reached) = (0, 0, false);
        for (i, g) in guards.iter().enumerate() {
            let mine = |t: u32| nearest[t as usize] == i as u32;
            let budget = Budget {
                allowed: &mine,
                max_tets,
            };
            let options = ShadowOptions::default();
            let r = cut_shadows_within(&mut cutter, &scene, &face_tets, g, &options, &budget);
            planes += r.planes;
            splits += r.cut.splits;
            budget_reached |= r.budget_reached;
            bar.inc(1);
        }
        bar.finish();
        let cuts = GuardCuts {
            mesh: cutter.mesh,
            parent: cutter.parent,
            planes,
            splits,
            budget_reached,
            seconds: t0.elapsed().as_secs_f64(),
        };
        (cuts, cutter.neighbors)
    }
}

impl Run<'_> {
    /// Count the cuts of step 0 in `stats` and `timings`.
    pub(super) fn record_shadow_cuts(&mut self, cuts: &GuardCuts) {
        self.stats.shadow_planes += cuts.planes;
        self.stats.shadow_splits += cuts.splits;
        self.stats.shadow_budget_reached |= cuts.budget_reached;
        self.stats.cut_tets = cuts.mesh.tets.len();
        self.timings.shadow_cut = cuts.seconds;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tet_volume;
    use crate::shapes::kuhn_grid;

    fn volume(m: &crate::mesh::TetMesh, tets: &[u32]) -> f64 {
        tets.iter()
            .map(|&t| {
                let q = m.corners(t as usize);
                tet_volume(q[0], q[1], q[2], q[3])
            })
            .sum()
    }

    /// An L-shaped prism guarded from one arm: the shadow of the reflex edge ends the visible
    /// region on one plane. On the input grid the guard takes less than it sees; on the cut
    /// mesh it takes what it sees (up to the tilt), and only tets it sees.
    #[test]
    fn an_l_block_guard_takes_its_visible_region_after_the_cut() {
        let n = 4;
        let m = kuhn_grid([2 * n, 2 * n, n], [0.0; 3], [2.0, 2.0, 1.0], |c| {
            !(c[0] > 1.0 && c[1] > 1.0)
        });
        let adj = m.adjacency().expect("adjacency");
        let boundary = m.boundary(&adj);
        let scene = Scene::new(&boundary.surface);
        let face_tets: Vec<u32> = boundary.faces.iter().map(|f| f.0).collect();
        let g = [1.73, 0.31, 0.47];
        // Visible: the lower arm (volume 2) and, of the upper arm, the triangle behind the
        // corner (1, 1) seen from g: from (0, 1) and (1, 1) up to where the ray through the
        // corner leaves the arm at x = 0.
        let slope = (1.0 - g[1]) / (g[0] - 1.0);
        let visible = 2.0 + 0.5 * slope;
        let before = volume(&m, &crate::decompose::lone_reach(&m, &adj.neighbors, &g));
        let mut c = Cutter::new(m.clone(), adj.neighbors.clone());
        let r = cut_shadows(&mut c, &scene, &face_tets, &g, &ShadowOptions::default());
        assert!(r.planes >= 1, "{r:?}");
        crate::decompose::cut::tests::check_valid(&c, m.volume());
        let reach = crate::decompose::lone_reach(&c.mesh, &c.neighbors, &g);
        let after = volume(&c.mesh, &reach);
        for &t in &reach {
            for &v in &c.mesh.tets[t as usize] {
                assert!(
                    scene.segment_is_clear(&g, &c.mesh.positions[v as usize]),
                    "tet {t} of the reach has a vertex the guard does not see"
                );
            }
        }
        assert!(
            before < visible - 0.05,
            "before {before}, visible {visible}"
        );
        assert!(
            after > visible - 1e-6 && after < visible + 1e-6,
            "after {after}, visible {visible}"
        );
    }
}
