//! Column generation for the guard set cover: new candidates anywhere in the solid's
//! interior, priced by the LP's duals, instead of only a fixed sample.
//!
//! What it computes ([`generate`]): rounds of (1) the LP relaxation of the cover over the
//! current columns ([`super::ilp::lp_bound`]), whose rescaled duals `y ≥ 0` weight the
//! boundary vertices; (2) *pricing*: interior points proposed by three generators, each
//! one's exact visible set computed ([`crate::visibility`]), and kept when its reduced cost
//! `1 − Σ_{v seen} y_v` is negative (it would improve the LP). The generators search the
//! continuous interior, guided by the duals:
//! - *local moves* of the LP's support columns toward the dual-weighted vertices they miss
//!   (toward their weighted centroid, toward the heaviest ones), away from the heaviest
//!   vertices they see (along the ray from the vertex through the point, which keeps the
//!   vertex in view while the view widens), and small axis steps — as priced points enter
//!   the next LP's support, rounds compound into a hill climb;
//! - *merges* of two support columns (one point for two guards): the midpoint of the two and
//!   the other corners of the box they span (each coordinate from one of them), where two
//!   arms meeting at a junction are both seen;
//! - *patch kernels*: the Chebyshev centre of the inner half-spaces of the boundary faces
//!   around the most weighted vertices (rings of several sizes), by the decomposition's kernel
//!   LP ([`crate::kernel::chebyshev_centre`]); pulled toward a column that sees
//!   the vertex when it falls outside; and *grown patches*: from the few heaviest vertices,
//!   rings doubled from 8 while the kernel stays non-empty (a larger patch only shrinks it),
//!   up to the whole component — a point deep in a large patch's kernel sees all of it (one
//!   point for a star-shaped solid).
//!
//! Rounds stop when nothing prices out, at `rounds`, or when the evaluation budget (a count
//! of exact visibility evaluations, never a time, so results do not depend on machine speed
//! or thread count) is spent. The caller then solves the ILP over all columns as usual.
//!
//! Guarantees: every added point is strictly inside the solid by the exact point-in-solid
//! test, and its column is its exact visibility (the same engine as the initial matrix).
//! [`ColgenReport::lp_bound`] is the certified LP bound over the *generated* columns (the
//! initial ones and those priced in): a lower bound on any cover drawn from those columns,
//! not on covers by arbitrary interior points — the pricing is a heuristic search, so a point
//! with negative reduced cost may exist that it did not find. Deterministic: proposals are
//! made sequentially and evaluated in parallel in a fixed order.
//!
//! Cost per round: one LP (row generation) plus at most `per_round` proposals, each priced by
//! one exact segment query (BVH) per vertex with a positive price — the reduced cost depends
//! on no other vertex — plus one point location and, for patch kernels, one small LP; only
//! the columns that price out get their full visible set (O(n + v) with direction bins).
//! The budget caps the proposals at `budget_per_candidate` × the initial column count.

use crate::error::{Error, Result};
use crate::geometry::locate::Location;
use crate::guard::{ilp, Block};
use crate::kernel::chebyshev_centre;
use crate::math::{sub, Aabb, Point};
use crate::mesh::{Surface, TetMesh};
use crate::progress::Progress;
use crate::visibility::{self, Scene, VisibilityMatrix};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::time::Instant;

/// Options of [`generate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ColgenOptions {
    /// Pricing rounds at most.
    pub rounds: usize,
    /// Exact visibility evaluations allowed in all, per initial column (at least
    /// `min_budget`).
    pub budget_per_candidate: f64,
    /// Lower end of the evaluation budget.
    pub min_budget: usize,
    /// Proposals evaluated per round at most.
    pub per_round: usize,
    /// Priced columns added per round at most (the most negative reduced costs).
    pub add_per_round: usize,
    /// Support columns that local moves start from, per round.
    pub move_starts: usize,
    /// Support columns whose pairs are merged, per round.
    pub merge_columns: usize,
    /// Most weighted vertices whose patches' kernels are proposed, per round.
    pub patch_seeds: usize,
    /// Most weighted vertices whose patches are grown (rings doubled from 8) while their
    /// kernel stays non-empty, each level's centre proposed, per round.
    pub grown_patch_seeds: usize,
    /// Seconds each LP may take (it stays a valid bound when stopped; `None`: no limit).
    pub lp_time_limit: Option<f64>,
}

impl Default for ColgenOptions {
    fn default() -> Self {
        ColgenOptions {
            rounds: 6,
            budget_per_candidate: 1.0,
            min_budget: 400,
            per_round: 450,
            add_per_round: 64,
            move_starts: 16,
            merge_columns: 8,
            patch_seeds: 16,
            grown_patch_seeds: 4,
            lp_time_limit: Some(10.0),
        }
    }
}

/// One pricing round.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ColgenRound {
    /// Columns of the LP of this round.
    pub columns: usize,
    /// Certified LP bound over those columns.
    pub lp_bound: f64,
    /// Points proposed (strictly inside), per generator: local moves, merges, patch kernels.
    pub proposed: [usize; 3],
    /// Columns added (negative reduced cost, new visible set), per generator.
    pub added: [usize; 3],
    /// Most negative reduced cost found (0 when none).
    pub best_reduced_cost: f64,
    /// Wall time of the LP, the proposals and their exact visibility.
    pub step_seconds: [f64; 3],
}

/// What [`generate`] did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColgenReport {
    pub initial_columns: usize,
    /// Columns added by pricing (appended after the initial ones, in order).
    pub generated_columns: usize,
    pub rounds: Vec<ColgenRound>,
    /// Certified LP bound over all columns (initial and priced) after the last round: a lower
    /// bound on covers drawn from these columns only.
    pub lp_bound: f64,
    /// `ceil(lp_bound)`: integer form of the same bound.
    pub lp_integer_bound: usize,
    /// Exact visibility evaluations spent, and the budget.
    pub evaluations: usize,
    pub budget: usize,
    /// Why the rounds stopped: "no column prices out", "round limit" or "evaluation budget".
    pub stopped: String,
    /// Filled by the caller after the ILP: its status and the chosen guards that came from
    /// pricing (candidate ids).
    pub ilp_status: Option<super::Status>,
    pub priced_guards: Vec<u32>,
    pub seconds: f64,
}

/// Columns priced in: their points (strictly inside) and the full matrix (initial columns
/// first, then these, in order).
pub struct Generated {
    pub points: Vec<Point>,
    pub matrix: VisibilityMatrix,
    pub report: ColgenReport,
}

/// Generator of a proposal (index into the per-generator counts).
#[derive(Clone, Copy)]
enum Gen {
    Move = 0,
    Merge = 1,
    Patch = 2,
}

/// Price new interior points for the cover of `matrix` (rows: vertices of `surface`,
/// columns: `points`, which must be the points the matrix was computed from); see the module
/// doc.
pub fn generate(
    surface: &Surface,
    scene: &Scene,
    points: &[Point],
    matrix: &VisibilityMatrix,
    opts: &ColgenOptions,
    progress: &Progress,
) -> Result<Generated> {
    let t0 = Instant::now();
    let nv = matrix.n_vertices;
    let n0 = matrix.n_candidates;
    if surface.positions.len() != nv || scene.n_vertices() != nv || points.len() != n0 {
        return Err(Error::invalid(
            "column generation",
            format!(
                "a {nv} x {n0} visibility matrix for {} surface vertices, a scene of {} and {} points",
                surface.positions.len(),
                scene.n_vertices(),
                points.len()
            ),
        ));
    }
    let budget = ((opts.budget_per_candidate.max(0.0) * n0 as f64) as usize).max(opts.min_budget);
    let mut pts: Vec<Point> = points.to_vec();
    let mut rows: Vec<Vec<u32>> = (0..n0).map(|c| matrix.seen_by(c).to_vec()).collect();
    let mut known: HashSet<Vec<u32>> = rows.iter().cloned().collect();
    let mut report = ColgenReport {
        initial_columns: n0,
        budget,
        ..Default::default()
    };
    let kernel_mesh = TetMesh {
        positions: surface.positions.clone(),
        tets: Vec::new(),
        labels: None,
    };
    let vertex_faces = vertex_faces(surface);
    let diag = Aabb::of_points(surface.positions.iter()).diagonal();
    let vis_opts = visibility::Options::default();
    let bar = progress.stage("column generation", opts.rounds as u64);
    let mut current = VisibilityMatrix::from_candidate_rows(nv, &rows);
    let mut stopped = "round limit";
    for round in 0..=opts.rounds {
        let tl = Instant::now();
        let lp = dual_prices(&current, opts.lp_time_limit)?;
        report.lp_bound = lp.bound;
        report.lp_integer_bound = lp.integer;
        if round == opts.rounds {
            break;
        }
        if report.evaluations >= budget {
            stopped = "evaluation budget";
            break;
        }
        let y = &lp.y;
        let x = &lp.support;
        let cap = opts.per_round.min(budget - report.evaluations);
        let t_lp = tl.elapsed().as_secs_f64();
        let tp = Instant::now();
        let props = propose(
            &ProposalInput {
                surface,
                scene,
                kernel_mesh: &kernel_mesh,
                vertex_faces: &vertex_faces,
                diag,
                pts: &pts,
                rows: &rows,
                y,
                support: x,
            },
            opts,
            cap,
        );
        let mut round_report = ColgenRound {
            columns: pts.len(),
            lp_bound: lp.bound,
            proposed: [0; 3],
            added: [0; 3],
            best_reduced_cost: 0.0,
            step_seconds: [t_lp, tp.elapsed().as_secs_f64(), 0.0],
        };
        let te = Instant::now();
        for (_, g) in &props {
            round_report.proposed[*g as usize] += 1;
        }
        report.evaluations += props.len();
        let ppts: Vec<Point> = props.iter().map(|p| p.0).collect();
        // The reduced cost depends only on the priced vertices (y > 0): exact single queries
        // to those price every proposal; only the columns that price out get their full
        // visible set. (Summing y over the seen priced vertices in ascending order gives the
        // same float as summing over every seen vertex: the others add +0.)
        let priced_vertices: Vec<u32> = (0..nv as u32).filter(|&v| y[v as usize] > 0.0).collect();
        let weights: Vec<f64> = ppts
            .par_iter()
            .with_max_len(1)
            .map(|p| {
                priced_vertices
                    .iter()
                    .filter(|&&v| scene.sees_vertex(p, v))
                    .map(|&v| y[v as usize])
                    .sum()
            })
            .collect();
        let mut priced: Vec<(f64, usize)> = weights
            .iter()
            .enumerate()
            .filter_map(|(i, &w)| {
                let rc = 1.0 - w;
                (rc < -REDUCED_COST_TOLERANCE).then_some((rc, i))
            })
            .collect();
        priced.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let priced_pts: Vec<Point> = priced.iter().map(|&(_, i)| ppts[i]).collect();
        let m = visibility::compute_with_scene(scene, &priced_pts, &vis_opts, &Progress::hidden());
        round_report.step_seconds[2] = te.elapsed().as_secs_f64();
        let mut added = 0;
        for (k, &(rc, i)) in priced.iter().enumerate() {
            if added >= opts.add_per_round {
                break;
            }
            let row = m.seen_by(k);
            if !known.insert(row.to_vec()) {
                continue;
            }
            if added == 0 {
                round_report.best_reduced_cost = rc;
            }
            pts.push(ppts[i]);
            rows.push(row.to_vec());
            round_report.added[props[i].1 as usize] += 1;
            added += 1;
        }
        report.rounds.push(round_report);
        bar.inc(1);
        if added == 0 {
            stopped = "no column prices out";
            break;
        }
        current = VisibilityMatrix::from_candidate_rows(nv, &rows);
    }
    bar.finish();
    report.stopped = stopped.to_string();
    report.generated_columns = pts.len() - n0;
    report.seconds = t0.elapsed().as_secs_f64();
    Ok(Generated {
        points: pts.split_off(n0),
        matrix: current,
        report,
    })
}

/// Reduced costs above `-REDUCED_COST_TOLERANCE` do not price out (LP duals are floating
/// point; a column must improve the LP clearly to be worth its evaluation in the ILP).
const REDUCED_COST_TOLERANCE: f64 = 1e-6;

/// The LP over the current columns, read as prices.
struct Prices {
    /// Certified bound (Σ y) and its integer ceiling.
    bound: f64,
    integer: usize,
    /// Dual price of every vertex: `y ≥ 0`, `Σ_{v seen by c} y_v ≤ 1` for every column.
    y: Vec<f64>,
    /// The LP's support columns as (weighted coverage Σ y, candidate id), largest first
    /// (ties: id).
    support: Vec<(f64, u32)>,
}

/// The LP relaxation of the cover of `m`, solved after the two dominance reductions (both
/// keep the LP's value: a dominated row is implied, a dominated column is never needed;
/// forcing is not applied, so every row keeps its price). Removed rows get price 0, which
/// keeps the dual feasible for every column (a dominated column sees a subset of its
/// dominator's rows).
fn dual_prices(m: &VisibilityMatrix, time_limit: Option<f64>) -> Result<Prices> {
    let reduce_opts = super::ReduceOptions {
        forced: false,
        blocks: false,
        ..Default::default()
    };
    let reduced = super::reduce::reduce(Block::from_matrix(m, None), &reduce_opts)?;
    let mut y = vec![0.0; m.n_vertices];
    let (mut bound, mut integer) = (0.0, 0);
    let mut support = Vec::new();
    for b in &reduced.blocks {
        let lp = ilp::lp_bound(b, time_limit)?;
        bound += lp.certified;
        integer += lp.integer;
        for (r, &v) in b.vertices.iter().enumerate() {
            y[v as usize] = lp.duals.get(r).copied().unwrap_or(0.0);
        }
        support.extend(lp.support.iter().map(|&c| b.candidates[c as usize]));
    }
    let mut support: Vec<(f64, u32)> = support
        .into_iter()
        .map(|id| {
            let w: f64 = m.seen_by(id as usize).iter().map(|&v| y[v as usize]).sum();
            (w, id)
        })
        .collect();
    support.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    Ok(Prices {
        bound,
        integer: integer.max(usize::from(m.n_vertices > 0)),
        y,
        support,
    })
}

/// Triangles around each vertex.
fn vertex_faces(surface: &Surface) -> Vec<Vec<u32>> {
    let mut r = vec![Vec::new(); surface.positions.len()];
    for (t, tri) in surface.triangles.iter().enumerate() {
        for &v in tri {
            if let Some(row) = r.get_mut(v as usize) {
                row.push(t as u32);
            }
        }
    }
    r
}

struct ProposalInput<'a> {
    surface: &'a Surface,
    scene: &'a Scene,
    kernel_mesh: &'a TetMesh,
    vertex_faces: &'a [Vec<u32>],
    diag: f64,
    pts: &'a [Point],
    rows: &'a [Vec<u32>],
    y: &'a [f64],
    /// Support columns, best first.
    support: &'a [(f64, u32)],
}

/// Up to `cap` proposals, each strictly inside the solid, with its generator; deterministic.
fn propose(inp: &ProposalInput, opts: &ColgenOptions, cap: usize) -> Vec<(Point, Gen)> {
    let locator = inp.scene.locator();
    let mut out: Vec<(Point, Gen)> = Vec::new();
    let mut seen_pts: HashSet<[u64; 3]> = HashSet::new();
    let mut push = |p: Point, g: Gen, out: &mut Vec<(Point, Gen)>| -> bool {
        if out.len() >= cap || !p.iter().all(|c| c.is_finite()) {
            return false;
        }
        if !seen_pts.insert(p.map(f64::to_bits)) {
            return false;
        }
        if locator.locate(&p) != Location::Inside {
            return false;
        }
        out.push((p, g));
        true
    };
    let pos = &inp.surface.positions;
    let heavy: Vec<u32> = {
        let mut v: Vec<u32> = (0..inp.y.len() as u32)
            .filter(|&v| inp.y[v as usize] > 1e-9)
            .collect();
        v.sort_by(|&a, &b| {
            inp.y[b as usize]
                .total_cmp(&inp.y[a as usize])
                .then(a.cmp(&b))
        });
        v
    };
    // Local moves.
    let step = inp.diag / 32.0;
    for &(_, c) in inp.support.iter().take(opts.move_starts) {
        let p = inp.pts[c as usize];
        let row = &inp.rows[c as usize];
        let missed: Vec<u32> = heavy
            .iter()
            .copied()
            .filter(|v| row.binary_search(v).is_err())
            .collect();
        if !missed.is_empty() {
            let mut g = [0.0; 3];
            let mut w = 0.0;
            for &v in &missed {
                let q = &pos[v as usize];
                let yv = inp.y[v as usize];
                for k in 0..3 {
                    g[k] += yv * q[k];
                }
                w += yv;
            }
            if w > 0.0 {
                let g = g.map(|x| x / w);
                for t in [0.125, 0.25, 0.5] {
                    push(towards(&p, &g, t), Gen::Move, &mut out);
                }
            }
            for &v in missed.iter().take(2) {
                for t in [0.25, 0.5] {
                    push(towards(&p, &pos[v as usize], t), Gen::Move, &mut out);
                }
            }
        }
        // Away from the heaviest vertices it sees, along the ray from the vertex through the
        // point: the segment back to the vertex passes through the point, so it tends to
        // keep seeing it while widening the view elsewhere.
        for &v in heavy
            .iter()
            .filter(|v| row.binary_search(v).is_ok())
            .take(2)
        {
            for t in [1.5, 2.0, 3.0] {
                push(towards(&pos[v as usize], &p, t), Gen::Move, &mut out);
            }
        }
        for k in 0..3 {
            for s in [-1.0, 1.0] {
                let mut q = p;
                q[k] += s * step;
                push(q, Gen::Move, &mut out);
            }
        }
    }
    // Merges of support pairs.
    let m = inp.support.len().min(opts.merge_columns);
    for i in 0..m {
        for j in i + 1..m {
            let (a, b) = (
                inp.pts[inp.support[i].1 as usize],
                inp.pts[inp.support[j].1 as usize],
            );
            push(towards(&a, &b, 0.5), Gen::Merge, &mut out);
            // The other corners of the box spanned by the two points (each coordinate from
            // one of them): where two arms meet, one corner lies in the junction that sees
            // both.
            for mask in 1..7u32 {
                let q = [0, 1, 2].map(|k| if mask >> k & 1 == 1 { b[k] } else { a[k] });
                push(q, Gen::Merge, &mut out);
            }
        }
    }
    // Grown patches around the few heaviest vertices: rings doubled while the kernel stays
    // non-empty (a larger patch only shrinks it), up to the vertex's whole component — a
    // point deep in the kernel of a large patch sees all of it, e.g. one guard for a
    // star-shaped solid.
    for &v in heavy.iter().take(opts.grown_patch_seeds) {
        let mut depth = 8usize;
        let mut last = 0usize;
        loop {
            let faces = patch(inp.surface, inp.vertex_faces, v, depth);
            if faces.len() == last {
                break;
            }
            last = faces.len();
            let Some((c, _)) = chebyshev_centre(inp.kernel_mesh, &faces) else {
                break;
            };
            push(c, Gen::Patch, &mut out);
            depth *= 2;
        }
    }
    // Patch kernels around the heaviest vertices.
    for &v in heavy.iter().take(opts.patch_seeds) {
        let anchor = inp
            .support
            .iter()
            .find(|(_, c)| inp.rows[*c as usize].binary_search(&v).is_ok())
            .map(|&(_, c)| inp.pts[c as usize]);
        for depth in [1usize, 2, 4] {
            let faces = patch(inp.surface, inp.vertex_faces, v, depth);
            let Some((c, _)) = chebyshev_centre(inp.kernel_mesh, &faces) else {
                continue;
            };
            if push(c, Gen::Patch, &mut out) {
                continue;
            }
            if let Some(a) = anchor {
                for t in [0.5, 0.25] {
                    if push(towards(&a, &c, t), Gen::Patch, &mut out) {
                        break;
                    }
                }
            }
        }
    }
    out
}

/// `a + t (b − a)`.
fn towards(a: &Point, b: &Point, t: f64) -> Point {
    let d = sub(b, a);
    [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]]
}

/// The triangles within `depth` rings of vertex `v` (vertex-adjacency rings), as vertex
/// triples, in ascending triangle order.
fn patch(surface: &Surface, vertex_faces: &[Vec<u32>], v: u32, depth: usize) -> Vec<[u32; 3]> {
    let mut verts: HashSet<u32> = HashSet::from([v]);
    let mut frontier = vec![v];
    let mut tris: HashSet<u32> = HashSet::new();
    for _ in 0..depth {
        let mut next = Vec::new();
        for &u in &frontier {
            for &t in &vertex_faces[u as usize] {
                tris.insert(t);
                for &w in &surface.triangles[t as usize] {
                    if verts.insert(w) {
                        next.push(w);
                    }
                }
            }
        }
        next.sort_unstable();
        frontier = next;
    }
    let mut tris: Vec<u32> = tris.into_iter().collect();
    tris.sort_unstable();
    tris.iter()
        .map(|&t| surface.triangles[t as usize])
        .collect()
}
