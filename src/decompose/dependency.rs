//! Visibility dependency of tets on a guard (paper §4.1) and the per-guard dependency DAG
//! with its cost function.
//!
//! For a guard `g` and a tet `t`, the *predecessors* of `t` are the tets that must belong to
//! `g`'s part before `t` may join it. Two rules, each decided with exact [`orient3d`]:
//!
//! - **Face rule** (certificate by construction): for each face `f` of `t` with `g` strictly
//!   on its outer side (an *entry* face seen from `g`), the tet across `f`; if `f` is on the
//!   solid's boundary (or outside the region being grown) `t` can never join `g`. With
//!   `strict`, faces whose plane contains `g` count as entry faces too (the two tets across
//!   such a face then depend on each other). A part closed under this rule only has boundary
//!   faces with `g` on their inner side (strictly, with `strict`): it is star-shaped w.r.t. `g`
//!   (the kernel of a polyhedron is the intersection of its faces' inner half-spaces) at every
//!   step of the growth.
//! - **Vertex rule** (the paper's `T̃(g, t)`): for each vertex `v ≠ g` of `t`, the tets of
//!   `star(v)` that contain the points of the segment `g → v` just before `v` (the tets whose
//!   cone at `v` contains the direction `g − v`: `g` on the inner side or on the plane of their
//!   three faces through `v`); no predecessor when `t` is one of them, never joinable when there
//!   is none (`v` is then hidden from `g` right at `v`). This rule alone does not guarantee a
//!   star-shaped part (the segments to a tet's interior can leave the part between the
//!   segments to its vertices); it is kept to measure the paper's variant.
//!
//! A node is *alive* when none of its members is blocked and all its predecessors are alive:
//! the tets `g` could colour if it had no rival. The roots are `g`'s one-ring (its star, or
//! the tet strictly containing it). Two builders:
//!
//! - face rule: a *flood* from the roots (Kahn's algorithm): a tet is examined only when a
//!   neighbour across one of its entry faces becomes alive, and released once all its
//!   predecessors are alive — O(alive tets + their frontier), independent of the mesh size.
//!   With `strict`, the star's tets depend on each other (faces through `g`); they are seeded
//!   together as one node. Any other cycle is never released: conservative (those tets just
//!   stay out of this guard's reach), the certificate is unaffected.
//! - vertex rules: predecessors of every tet of the region, then strongly connected
//!   components (iterative Tarjan) contracted into single nodes that join a part together
//!   (the predecessor relation can have cycles: a non-Delaunay mesh can have depth-order
//!   cycles seen from a point, and `strict` pairs are 2-cycles). O(region).
//!
//! Cost function `f(g, n)` (paper §4.2): the number of tets depending on `n`, accumulated from
//! the leaves on a spanning forest of the DAG in which each node hangs below the predecessor
//! with the largest depth (the last one it waits for; ties by lowest node id). A shared
//! descendant is counted once, under that single parent — the counts of a node's subtrees sum
//! to the number of its forest descendants, so the total over the roots is the number of
//! alive tets.
//!
//! Cost: face rule O(a) orient3d tests and graph work for `a` alive tets and their frontier
//! (plus an O(r) table for a region of `r` tets); vertex rules O(r + Σ_v |star(v)|) tests.

use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Csr, Point, TetMesh, NONE};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which predecessors a tet has (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Rule {
    /// Entry faces only: every part is certified by construction.
    #[default]
    Face,
    /// The paper's vertex one-ring rule `T̃(g, t)` only (parts are certified afterwards and
    /// repaired where needed).
    Vertex,
    /// Union of both: certified by construction, and every vertex's ray is respected too.
    FaceAndVertex,
}

/// The tets a guard may grow into: `tets` (ascending global ids) and a shared map from
/// global tet id to position in `tets` (`NONE` or a position of another region when the tet
/// is not in this one). `allowed` masks positions out (claimed by a chosen leftover guard).
#[derive(Clone, Copy)]
pub(crate) struct Region<'a> {
    pub tets: &'a [u32],
    pub local: &'a [u32],
    pub allowed: Option<&'a [bool]>,
}

impl Region<'_> {
    /// Position of global tet `t` in this region, if it belongs to it (and is allowed).
    #[inline]
    pub fn index(&self, t: u32) -> Option<u32> {
        if t == NONE {
            return None;
        }
        let l = *self.local.get(t as usize)?;
        if l == NONE || l as usize >= self.tets.len() || self.tets[l as usize] != t {
            return None;
        }
        if let Some(a) = self.allowed {
            if !a[l as usize] {
                return None;
            }
        }
        Some(l)
    }
}

/// A guard's dependency DAG over the alive tets of a region.
#[derive(Clone, Debug, Default)]
pub(crate) struct Graph {
    /// Region position → node, or `NONE` (not colourable by this guard).
    pub node_of: Vec<u32>,
    /// Node → its member tets (global ids, ascending).
    pub members: Csr,
    /// Node → the nodes that depend on it (ascending).
    pub succ: Csr,
    /// Node → number of distinct predecessor nodes.
    pub n_pred: Vec<u32>,
    /// Node → f(g, n): tets in its spanning-forest subtree (itself included).
    pub cost: Vec<u64>,
    /// Node → its spanning-forest parent (the deepest predecessor), or `NONE` for roots.
    /// Parents have smaller ids than their children.
    pub parent: Vec<u32>,
    /// Node → squared distance from the guard to the nearest member tet's centroid
    /// (floating point; only orders the growth, never decides validity).
    pub dist2: Vec<f64>,
    /// Number of alive tets.
    pub alive_tets: usize,
}

impl Graph {
    pub fn n_nodes(&self) -> usize {
        self.n_pred.len()
    }

    /// No alive tet in a region of `n` tets.
    pub(crate) fn empty(n: usize) -> Graph {
        Graph {
            node_of: vec![NONE; n],
            members: Csr {
                offsets: vec![0],
                indices: Vec::new(),
            },
            succ: Csr {
                offsets: vec![0],
                indices: Vec::new(),
            },
            ..Graph::default()
        }
    }
}

/// Everything a graph build reads.
#[derive(Clone, Copy)]
pub(crate) struct Context<'a> {
    pub mesh: &'a TetMesh,
    pub neighbors: &'a [[u32; 4]],
    /// Vertex → incident tets; needed by the vertex rule only.
    pub vertex_tets: Option<&'a Csr>,
}

#[inline]
fn face_side(mesh: &TetMesh, t: usize, i: usize, g: &Point) -> Sign {
    let f = mesh.face(t, i);
    orient3d(
        &mesh.positions[f[0] as usize],
        &mesh.positions[f[1] as usize],
        &mesh.positions[f[2] as usize],
        g,
    )
}

/// The tets of `star(v)` whose closed cone at `v` contains the direction `g − v`.
fn cone_tets(ctx: &Context, vt: &Csr, v: u32, g: &Point, out: &mut Vec<u32>) {
    out.clear();
    for &t in vt.row(v as usize) {
        let tet = &ctx.mesh.tets[t as usize];
        let a = match tet.iter().position(|&x| x == v) {
            Some(a) => a,
            None => continue,
        };
        let inside = (0..4)
            .filter(|&j| j != a)
            .all(|j| face_side(ctx.mesh, t as usize, j, g) != Sign::Positive);
        if inside {
            out.push(t);
        }
    }
}

/// Per vertex (through `row_of`, `NONE` when not computed): the tets of its cone towards
/// the guard ([`cone_tets`]), computed once per guard.
struct Cones {
    row_of: Vec<u32>,
    rows: Csr,
}

impl Cones {
    fn new(ctx: &Context, vt: &Csr, region: &Region, g: &Point) -> Cones {
        let mut verts: Vec<u32> = region
            .tets
            .iter()
            .flat_map(|&t| ctx.mesh.tets[t as usize])
            .collect();
        verts.sort_unstable();
        verts.dedup();
        let rows: Vec<Vec<u32>> = verts
            .par_iter()
            .map(|&v| {
                let mut out = Vec::new();
                cone_tets(ctx, vt, v, g, &mut out);
                out
            })
            .collect();
        let mut row_of = vec![NONE; ctx.mesh.positions.len()];
        for (i, &v) in verts.iter().enumerate() {
            row_of[v as usize] = i as u32;
        }
        Cones {
            row_of,
            rows: Csr::from_rows(&rows),
        }
    }

    fn of(&self, v: u32) -> &[u32] {
        match self.row_of[v as usize] {
            NONE => &[],
            r => self.rows.row(r as usize),
        }
    }
}

/// What decides the predecessors of a tet: the guard, the rule, strictness, and the guard's
/// vertex cones (needed by the vertex rules; without them those rules block every tet).
struct Query<'a> {
    g: &'a Point,
    rule: Rule,
    strict: bool,
    cones: Option<&'a Cones>,
}

/// Predecessors (region positions) of region position `l` into `deps`; `false` when `l` is
/// blocked.
fn predecessors(
    ctx: &Context,
    region: &Region,
    query: &Query,
    l: usize,
    deps: &mut Vec<u32>,
) -> bool {
    let Query {
        g,
        rule,
        strict,
        cones,
    } = *query;
    deps.clear();
    let t = region.tets[l] as usize;
    if rule != Rule::Vertex {
        for i in 0..4 {
            let s = face_side(ctx.mesh, t, i, g);
            if s == Sign::Positive || (strict && s == Sign::Zero) {
                match region.index(ctx.neighbors[t][i]) {
                    Some(n) => deps.push(n),
                    None => return false,
                }
            }
        }
    }
    if rule != Rule::Face {
        let Some(cones) = cones else {
            return false;
        };
        for &v in &ctx.mesh.tets[t] {
            if ctx.mesh.positions[v as usize] == *g {
                continue;
            }
            let cone = cones.of(v);
            if cone.is_empty() {
                return false;
            }
            if cone.contains(&(t as u32)) {
                continue;
            }
            for &c in cone {
                match region.index(c) {
                    Some(n) => deps.push(n),
                    None => return false,
                }
            }
        }
    }
    deps.sort_unstable();
    deps.dedup();
    deps.retain(|&d| d as usize != l);
    true
}

/// Build the dependency DAG of guard `g` over `region`. `roots` are the tets whose closure
/// contains `g` (its star, or the one tet strictly containing it).
pub(crate) fn build(
    ctx: &Context,
    region: &Region,
    g: &Point,
    roots: &[u32],
    rule: Rule,
    strict: bool,
) -> Graph {
    if rule == Rule::Face {
        if let Some(graph) = flood(ctx, region, g, roots, strict) {
            return graph;
        }
    }
    general(ctx, region, g, rule, strict)
}

/// Pending / dead / alive state of a region position during the flood.
const UNSEEN: u32 = u32::MAX;
const DEAD: u32 = u32::MAX - 1;
const ALIVE: u32 = u32::MAX - 2;

/// Face-rule DAG by flooding from the roots (see the module doc). `None` when, with
/// `strict`, a tet outside the star has a face whose plane contains `g` (a mutual
/// dependency the flood would not release: the caller then uses the exact SCC builder).
fn flood(ctx: &Context, region: &Region, g: &Point, roots: &[u32], strict: bool) -> Option<Graph> {
    flood_impl::<true>(ctx, region, g, roots, strict)
}

/// The tets a lone guard at `g` could take (the alive tets of its DAG), ascending global ids:
/// the same flood as [`build`] with the face rule, without building the graph (about half
/// its cost), or [`build`] itself for the other rules and when the flood defers to it.
pub(crate) fn reach(
    ctx: &Context,
    region: &Region,
    g: &Point,
    roots: &[u32],
    rule: Rule,
    strict: bool,
) -> Vec<u32> {
    let graph = match rule {
        Rule::Face => flood_impl::<false>(ctx, region, g, roots, strict),
        _ => None,
    }
    .unwrap_or_else(|| build(ctx, region, g, roots, rule, strict));
    let mut r = graph.members.indices;
    r.sort_unstable();
    r
}

/// [`flood`]; with `GRAPH` false only `node_of` and `members` are filled (a reach).
fn flood_impl<const GRAPH: bool>(
    ctx: &Context,
    region: &Region,
    g: &Point,
    roots: &[u32],
    strict: bool,
) -> Option<Graph> {
    let n = region.tets.len();
    // Per position: UNSEEN, DEAD, ALIVE or the number of unsatisfied predecessors.
    let mut state = vec![UNSEEN; n];
    let mut node_of = vec![NONE; n];
    let mut member_off = vec![0usize];
    let mut members: Vec<u32> = Vec::new();
    let mut pred_off = vec![0usize];
    let mut preds: Vec<u32> = Vec::new();
    let mut queue: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
    let entry = |s: Sign| s == Sign::Positive || (strict && s == Sign::Zero);
    // Entry-face bits of each examined position (bit i: face i is an entry face).
    let mut entry_bits = vec![0u8; n];
    // Seeds.
    let mut seeds: Vec<u32> = Vec::new();
    for &t in roots {
        match region.index(t) {
            Some(l) => seeds.push(l),
            None if strict => return Some(Graph::empty(n)),
            None => {}
        }
    }
    seeds.sort_unstable();
    seeds.dedup();
    if seeds.is_empty() {
        return Some(Graph::empty(n));
    }
    let groups: Vec<Vec<u32>> = if strict {
        vec![seeds.clone()]
    } else {
        seeds.iter().map(|&l| vec![l]).collect()
    };
    for grp in groups {
        // A seed group is blocked if one of its entry faces leads outside the group and the
        // region (e.g. the solid's boundary through g's plane).
        let ok = grp.iter().all(|&l| {
            let t = region.tets[l as usize] as usize;
            (0..4).all(|i| {
                !entry(face_side(ctx.mesh, t, i, g))
                    || region
                        .index(ctx.neighbors[t][i])
                        .is_some_and(|m| grp.binary_search(&m).is_ok())
            })
        });
        if !ok {
            if strict {
                return Some(Graph::empty(n));
            }
            state[grp[0] as usize] = DEAD;
            continue;
        }
        let v = (member_off.len() - 1) as u32;
        let mut ms: Vec<u32> = grp.iter().map(|&l| region.tets[l as usize]).collect();
        ms.sort_unstable();
        members.extend_from_slice(&ms);
        member_off.push(members.len());
        pred_off.push(preds.len());
        for &l in &grp {
            state[l as usize] = ALIVE;
            node_of[l as usize] = v;
            queue.push_back(l);
        }
    }
    // Release in order.
    let mut deps: Vec<u32> = Vec::with_capacity(4);
    while let Some(l) = queue.pop_front() {
        let t = region.tets[l as usize] as usize;
        for i in 0..4 {
            let Some(m) = region.index(ctx.neighbors[t][i]) else {
                continue;
            };
            let mu = m as usize;
            if state[mu] == DEAD || state[mu] == ALIVE {
                continue;
            }
            if state[mu] == UNSEEN {
                // First touch: count the predecessors of m (its entry faces), or kill it.
                let tm = region.tets[mu] as usize;
                let mut count = 0u32;
                let mut dead = false;
                for j in 0..4 {
                    // The face shared with t is seen from the other side: opposite sign.
                    let sj = if ctx.neighbors[tm][j] as usize == t {
                        face_side(ctx.mesh, t, i, g).flip()
                    } else {
                        face_side(ctx.mesh, tm, j, g)
                    };
                    if strict && sj == Sign::Zero {
                        return None;
                    }
                    if entry(sj) {
                        entry_bits[mu] |= 1 << j;
                        match region.index(ctx.neighbors[tm][j]) {
                            Some(_) => count += 1,
                            None => {
                                dead = true;
                                break;
                            }
                        }
                    }
                }
                if dead || count == 0 {
                    // count == 0 would be a second tet containing g: not a root, so never
                    // joined (cannot happen in a conforming mesh with g inserted).
                    state[mu] = DEAD;
                    continue;
                }
                state[mu] = count;
            }
            // Is the shared face an entry face of m (i.e. does m depend on t)?
            let tm = region.tets[mu] as usize;
            let Some(j) = ctx.neighbors[tm].iter().position(|&x| x as usize == t) else {
                continue;
            };
            if entry_bits[mu] & (1 << j) == 0 {
                continue;
            }
            state[mu] -= 1;
            if state[mu] == 0 {
                // Released: a node of its own, predecessors = its entry neighbours' nodes.
                let v = (member_off.len() - 1) as u32;
                members.push(tm as u32);
                member_off.push(members.len());
                if GRAPH {
                    deps.clear();
                    for jj in 0..4 {
                        if entry_bits[mu] & (1 << jj) != 0 {
                            if let Some(p) = region.index(ctx.neighbors[tm][jj]) {
                                deps.push(node_of[p as usize]);
                            }
                        }
                    }
                    deps.sort_unstable();
                    deps.dedup();
                    preds.extend_from_slice(&deps);
                    pred_off.push(preds.len());
                }
                state[mu] = ALIVE;
                node_of[mu] = v;
                queue.push_back(m);
            }
        }
    }
    let members = Csr {
        offsets: member_off,
        indices: members,
    };
    if !GRAPH {
        return Some(Graph {
            node_of,
            members,
            ..Graph::default()
        });
    }
    let preds = Csr {
        offsets: pred_off,
        indices: preds,
    };
    Some(finish(ctx, node_of, members, preds, g))
}

/// Vertex-rule (or union) DAG over the whole region with SCC contraction.
fn general(ctx: &Context, region: &Region, g: &Point, rule: Rule, strict: bool) -> Graph {
    let n = region.tets.len();
    // 1. Predecessor lists, in parallel chunks (deterministic concatenation).
    const CHUNK: usize = 2048;
    let cones = match (rule, ctx.vertex_tets) {
        (Rule::Face, _) | (_, None) => None,
        (_, Some(vt)) => Some(Cones::new(ctx, vt, region, g)),
    };
    let query = Query {
        g,
        rule,
        strict,
        cones: cones.as_ref(),
    };
    let chunks: Vec<(Vec<u32>, Vec<u32>, Vec<bool>)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let lo = c * CHUNK;
            let hi = (lo + CHUNK).min(n);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut flat = Vec::with_capacity(4 * (hi - lo));
            let mut blocked = Vec::with_capacity(hi - lo);
            let mut deps = Vec::new();
            for l in lo..hi {
                let allowed = region.allowed.map_or(true, |a| a[l]);
                let ok = allowed && predecessors(ctx, region, &query, l, &mut deps);
                if ok {
                    counts.push(deps.len() as u32);
                    flat.extend_from_slice(&deps);
                } else {
                    counts.push(0);
                }
                blocked.push(!ok);
            }
            (counts, flat, blocked)
        })
        .collect();
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0usize);
    let mut flat = Vec::new();
    let mut blocked = Vec::with_capacity(n);
    for (counts, f, b) in chunks {
        let mut base = *offsets.last().unwrap_or(&0);
        for c in counts {
            base += c as usize;
            offsets.push(base);
        }
        flat.extend_from_slice(&f);
        blocked.extend_from_slice(&b);
    }
    let deps = Csr {
        offsets,
        indices: flat,
    };

    // 2. Strongly connected components (iterative Tarjan over "depends on" edges); they come
    // out dependencies first.
    let (comp_of, comps) = tarjan(&deps, n);
    let n_comps = comps.rows();

    // 3. Dead components: a blocked member, or a dependency on a dead component.
    let mut dead = vec![false; n_comps];
    for c in 0..n_comps {
        let mut d = false;
        for &l in comps.row(c) {
            if blocked[l as usize] {
                d = true;
                break;
            }
            for &p in deps.row(l as usize) {
                let pc = comp_of[p as usize] as usize;
                if pc != c && dead[pc] {
                    d = true;
                    break;
                }
            }
            if d {
                break;
            }
        }
        dead[c] = d;
    }

    // 4. Alive components become nodes, numbered in dependency-first order.
    let mut node_of_comp = vec![NONE; n_comps];
    let mut n_nodes = 0u32;
    for c in 0..n_comps {
        if !dead[c] {
            node_of_comp[c] = n_nodes;
            n_nodes += 1;
        }
    }
    let n_nodes = n_nodes as usize;
    let mut node_of = vec![NONE; n];
    for l in 0..n {
        node_of[l] = node_of_comp[comp_of[l] as usize];
    }
    let mut member_off = vec![0usize];
    let mut members: Vec<u32> = Vec::new();
    let mut pred_off = vec![0usize];
    let mut pred_idx: Vec<u32> = Vec::new();
    let mut p: Vec<u32> = Vec::new();
    for c in 0..n_comps {
        if dead[c] {
            continue;
        }
        let me = node_of_comp[c];
        let start = members.len();
        members.extend(comps.row(c).iter().map(|&l| region.tets[l as usize]));
        members[start..].sort_unstable();
        member_off.push(members.len());
        p.clear();
        p.extend(
            comps
                .row(c)
                .iter()
                .flat_map(|&l| deps.row(l as usize).iter().map(|&d| node_of[d as usize]))
                .filter(|&x| x != me),
        );
        p.sort_unstable();
        p.dedup();
        pred_idx.extend_from_slice(&p);
        pred_off.push(pred_idx.len());
    }
    let _ = n_nodes;
    let members = Csr {
        offsets: member_off,
        indices: members,
    };
    let preds = Csr {
        offsets: pred_off,
        indices: pred_idx,
    };
    finish(ctx, node_of, members, preds, g)
}

/// Successors, depth, spanning forest (deepest predecessor), subtree sizes and distances of
/// a DAG whose nodes are numbered predecessors first.
fn finish(ctx: &Context, node_of: Vec<u32>, members: Csr, preds: Csr, g: &Point) -> Graph {
    let n_nodes = members.rows();
    let succ = preds.transpose(n_nodes);
    let n_pred: Vec<u32> = (0..n_nodes).map(|v| preds.row(v).len() as u32).collect();
    let mut depth = vec![0u32; n_nodes];
    let mut parent = vec![NONE; n_nodes];
    for v in 0..n_nodes {
        let mut best: Option<(u32, u32)> = None;
        for &p in preds.row(v) {
            let d = depth[p as usize];
            best = match best {
                Some((bd, bp)) if bd > d || (bd == d && bp < p) => Some((bd, bp)),
                _ => Some((d, p)),
            };
        }
        if let Some((d, p)) = best {
            depth[v] = d + 1;
            parent[v] = p;
        }
    }
    let mut cost: Vec<u64> = (0..n_nodes).map(|v| members.row(v).len() as u64).collect();
    for v in (0..n_nodes).rev() {
        if parent[v] != NONE {
            cost[parent[v] as usize] += cost[v];
        }
    }
    let dist2: Vec<f64> = (0..n_nodes)
        .map(|v| {
            members
                .row(v)
                .iter()
                .map(|&t| {
                    let c = ctx.mesh.corners(t as usize);
                    let mut d = 0.0;
                    for k in 0..3 {
                        let x = 0.25 * (c[0][k] + c[1][k] + c[2][k] + c[3][k]) - g[k];
                        d += x * x;
                    }
                    d
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let alive_tets = members.nnz();
    Graph {
        node_of,
        members,
        succ,
        n_pred,
        cost,
        parent,
        dist2,
        alive_tets,
    }
}

/// Iterative Tarjan SCC over the graph `deps` (row `v` = the nodes `v` points to). Returns the
/// component of each node and the components' members, in order of completion (a component
/// comes after every component it points to).
fn tarjan(deps: &Csr, n: usize) -> (Vec<u32>, Csr) {
    let mut index = vec![NONE; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut call: Vec<(u32, usize)> = Vec::new();
    let mut comp_of = vec![NONE; n];
    let mut offsets = vec![0usize];
    let mut indices: Vec<u32> = Vec::with_capacity(n);
    let mut counter = 0u32;
    for s in 0..n {
        if index[s] != NONE {
            continue;
        }
        index[s] = counter;
        low[s] = counter;
        counter += 1;
        stack.push(s as u32);
        on_stack[s] = true;
        call.push((s as u32, 0));
        while let Some(top) = call.last_mut() {
            let v = top.0 as usize;
            let row = deps.row(v);
            if top.1 < row.len() {
                let w = row[top.1] as usize;
                top.1 += 1;
                if index[w] == NONE {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w as u32);
                    on_stack[w] = true;
                    call.push((w as u32, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(u, _)) = call.last() {
                    low[u as usize] = low[u as usize].min(low[v]);
                }
                if low[v] == index[v] {
                    let c = (offsets.len() - 1) as u32;
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        comp_of[w as usize] = c;
                        indices.push(w);
                        if w as usize == v {
                            break;
                        }
                    }
                    offsets.push(indices.len());
                }
            }
        }
    }
    (comp_of, Csr { offsets, indices })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tarjan_finds_cycles_in_dependency_order() {
        // 0 -> 1 -> 2 -> 1, 3 -> 0 (edges = "depends on").
        let deps = Csr::from_rows([vec![1u32], vec![2], vec![1], vec![0]]);
        let (comp_of, comps) = tarjan(&deps, 4);
        assert_eq!(comps.rows(), 3);
        assert_eq!(comp_of[1], comp_of[2]);
        // {1,2} completes first, then 0, then 3.
        assert!(comp_of[1] < comp_of[0]);
        assert!(comp_of[0] < comp_of[3]);
    }

    /// `reach` (the flood without the graph) is exactly the alive set of `build`, for every
    /// rule and strictness, from guards inside tets and on a grid edge of an
    /// L-shaped block (where part of the block is out of reach).
    #[test]
    fn reach_is_the_alive_set_of_the_dag() {
        use crate::decompose::insert::MeshEditor;
        let m = crate::shapes::kuhn_grid([6, 6, 1], [0.0; 3], [6.0, 6.0, 1.0], |c| {
            c[0] < 2.0 || c[1] < 2.0
        });
        let ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let vt = ed.mesh.vertex_tets();
        let ctx = Context {
            mesh: &ed.mesh,
            neighbors: &ed.neighbors,
            vertex_tets: Some(&vt),
        };
        let all: Vec<u32> = (0..m.tets.len() as u32).collect();
        let region = Region {
            tets: &all,
            local: &all,
            allowed: None,
        };
        let mut partial = false;
        for g in [
            [5.7, 0.43, 0.31],
            [0.41, 5.3, 0.57],
            [3.0, 1.0, 0.5],
            [0.5, 0.5, 0.5],
        ] {
            let roots = ed.tets_containing(&g);
            for rule in [Rule::Face, Rule::Vertex, Rule::FaceAndVertex] {
                for strict in [true, false] {
                    let mut alive = build(&ctx, &region, &g, &roots, rule, strict)
                        .members
                        .indices;
                    alive.sort_unstable();
                    let r = reach(&ctx, &region, &g, &roots, rule, strict);
                    assert_eq!(r, alive, "guard {g:?}, {rule:?}, strict {strict}");
                    partial |= !r.is_empty() && r.len() < all.len();
                }
            }
        }
        assert!(partial, "some guard reaches only part of the L");
    }
}
