//! Star decomposition of a tet mesh with a certificate for every part (paper §4).
//!
//! Guarding is not decomposing: `n` guards that see the whole boundary need not give `n`
//! star-shaped parts (paper Fig. 2). [`decompose`] splits the tets into face-connected parts,
//! each star-shaped w.r.t. its own guard, and proves it:
//!
//! 0. **Shadow cuts** (opt-in, [`Options::shadow_cut`]; modules `shadow`, `cut`): cut the
//!    tets along the shadow planes of each guard first, within [`Options::max_tet_growth`].
//! 1. **Insert** every guard as a mesh vertex (exact location; split 1→4, 2→6 or k→2k, or
//!    reuse a coincident vertex; [`insert`]). Guards must be strictly inside the solid.
//! 2. **Dependency** (paper §4.1): per guard, in parallel, the DAG of "tet `t` may join only
//!    after its predecessors" ([`Rule`]: the face-based rule that makes every part star-shaped
//!    *by construction*, the paper's vertex one-ring rule `T̃`, or both), cycles contracted,
//!    and the cost `f(g, n)` on a spanning forest. **Seeding by cover** (opt-in,
//!    [`Options::seed_candidates`]; module `seeds`): start instead from the fewest candidates
//!    whose *reaches* (what each could take alone) cover the tets, an exact set cover whose
//!    size bounds the parts from below.
//! 3. **Grow** (paper §4.2): pre-merge one-rings, then exclusive nodes, then by [`Priority`].
//!    **Recentre**: a part is star-shaped w.r.t. every point of its kernel and a guard near
//!    the kernel's boundary casts long shadows, so each guard moves to its kernel's Chebyshev
//!    centre (exactly verified) and all parts regrow, kept while fewer tets are left over
//!    ([`Options::recentre_rounds`], [`Options::recentre_later_rounds`]). **Unblock**
//!    ([`Options::unblock`]): or to the kernel point an L1 program finds on the inner side of
//!    the most *blockers* (back-facing boundary faces at the head of chains of waiting tets),
//!    when that clears more of them, exactly counted.
//! 4. **Global rounds**: the tets no guard could take form leftover components; new guards
//!    are chosen inside them (a greedy cover by what each candidate could take in the whole
//!    mesh) and everything regrows from the enlarged guard set. With two or more threads the
//!    next round is computed alongside each recentring step (same results for any thread
//!    count).
//! 5. **Certify** every part exactly ([`certify()`]); a part that fails, or has no point
//!    strictly inside its kernel, is reduced to its largest subset closed under the strict
//!    face rule and the removed tets return to the leftovers.
//! 6. **Absorb** (module `absorb`): every leftover tet is offered to the parts around it,
//!    whole or split 1 → 4 at an LP-chosen point, accepted only when every new outward face
//!    keeps the part's witnesses strictly inside (exact).
//! 7. **Local leftover rounds** (the paper's iteration): each remaining leftover component
//!    gets its own guard(s), grown inside it only, until every tet has a part.
//! 8. **Dissolve parts**: small parts of non-input guards are offered to their
//!    neighbours by absorption, then by *relabelling* a window of their neighbours' tets
//!    (module `relabel`: a labelling search, every interface face separating the two
//!    witnesses, exactly verified); failing that, after *interface cuts* along planes that
//!    separate the neighbours' witnesses (kept only when the part then dissolves; off with
//!    [`Options::interface_cuts`] = false, CLI `--keep-mesh`). Then every other part, of
//!    any guard and size, smallest first, is offered to relabelling alone.
//! 9. **Merge** (optional): adjacent parts whose union is still star-shaped with a kernel
//!    that has interior are merged (exact test; the new guard is an old guard or the union's
//!    Chebyshev centre, inserted).
//! 10. **Cone cells** (module `cone`): each part still left (of any guard, smallest first) is
//!     re-meshed as the cone from a point of its kernel over its boundary faces and relabelled
//!     again (a window of its neighbours' tets may change hands), in passes while parts
//!     dissolve;
//!     kept only when the part dissolves (off with [`Options::cone_cells`] = false, CLI
//!     `--keep-mesh`). Its tets have no single input tet ([`Decomposition::parent`] [`NONE`]).
//! 11. **Centres**: the Chebyshev centre of each part's kernel (LP, HiGHS), accepted only when
//!     strictly inside every boundary face and inside the part (exact); otherwise the guard when
//!     it is strict. The ball map needs such a point.
//!
//! Guarantees: every tet has exactly one part; every part is face-connected, certified
//! star-shaped w.r.t. its guard, and has a centre strictly inside its kernel — all checked by
//! a final exact audit (a failure is an error, never a silently wrong result). Each output
//! tet records its input tet ([`Decomposition::parent`]; [`NONE`] for cone cells). Deterministic: parallel stages
//! combine results in a fixed order; ties break by index.
//!
//! What limits the part count: a guard can only take a tet if every tet on the way from the
//! guard (across its entry faces) is in its part too, and that closure fans out wider than
//! the guard's rays; a tet that straddles a shadow surface costs the guard what lies behind
//! it. Part counts per input and option are measured by `benches/decompose.rs` and
//! `benches/cut.rs` (`benches/RESULTS.md`).
//!
//! Cost: per guard O(a) exact tests and graph work for its `a` reachable tets (face rule),
//! O(N log N) for the priority queue over all N (guard, tet) options, one small LP per
//! part and per merge attempt; see each submodule.

mod absorb;
pub mod certify;
mod cone;
pub mod cut;
mod dependency;
mod grow;
pub mod insert;
mod leftovers;
mod merge;
mod relabel;
mod seeds;
pub mod shadow;

pub use certify::{certify, certify_with_centres, Certificate};
pub use dependency::Rule;
pub use grow::Priority;

use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::kernel;
use crate::mesh::{pairwise_sum, tet_volume, triangle_area, validate, Csr, Point, TetMesh, NONE};
use crate::progress::Progress;
use dependency::{Context, Region};
use insert::MeshEditor;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Options of [`decompose`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Predecessor rule of the growth (default: face rule, certified by construction).
    pub rule: Rule,
    /// Merge order of contested tets (default: exclusive-descendant cost, then distance).
    pub priority: Priority,
    /// Count faces whose plane contains the guard as entry faces, so every part has its guard
    /// strictly inside every boundary face (default true). With `false`, parts may have the
    /// guard on boundary planes and rely on the Chebyshev centre for an interior kernel point.
    pub strict: bool,
    /// Merge adjacent parts whose union is still star-shaped (default true).
    pub merge: bool,
    /// Compute the Chebyshev centre of each part's kernel by LP (default true). Without it the
    /// centre is the guard (strict parts only).
    pub chebyshev: bool,
    /// Global rounds: while leftover components of at least `global_min_tets` tets remain,
    /// add guards that cover them (greedy over candidates inside them, each judged by what it
    /// could take in the whole mesh) and regrow *all* parts from scratch with the larger guard
    /// set (default 3 rounds).
    pub global_rounds: usize,
    /// Smallest leftover component that gets a guard in a global round (default 16 tets).
    pub global_min_tets: usize,
    /// Candidates evaluated per leftover guard pick (default 16).
    pub leftover_candidates: usize,
    /// Give up (error) after this many local leftover rounds (default 64).
    pub max_rounds: usize,
    /// Recentring steps after the first growth: each moves every part's guard to the
    /// Chebyshev centre of its kernel and regrows, kept while fewer tets are left over
    /// (default 2; needs `chebyshev`).
    pub recentre_rounds: usize,
    /// Recentring steps after the growth of every global round (default 2). 0 cuts the
    /// decomposition time by about a fifth to a third for more parts on most inputs.
    #[serde(default = "two_steps")]
    pub recentre_later_rounds: usize,
    /// Recentring moves a guard to a point of its part's kernel that clears the most of the
    /// part's *blockers* (back-facing boundary faces where the chains of tets the guard cannot
    /// take start), by an L1 program, when that beats the Chebyshev centre (default true;
    /// `false`: always the Chebyshev centre). See `unblocked_centre`.
    #[serde(default = "yes")]
    pub unblock: bool,
    /// Before each local leftover round, offer the leftover tets to the parts around them,
    /// whole or split 1 → 4 among them (default true; the module doc, step 6).
    #[serde(default = "yes")]
    pub absorb: bool,
    /// Before merging, try to dissolve each part (small parts of non-input guards first) by
    /// relabelling a window of its neighbours' tets around it (a labelling search, exactly
    /// verified; module doc, step 8; default true).
    #[serde(default = "yes")]
    pub relabel: bool,
    /// Seed the first growth with the fewest candidates whose reaches cover the tets
    /// (module `seeds`): the input guards and interior points of this many tets spread over
    /// the mesh are the candidates (default 0: the input guards seed it, as in the paper).
    /// Fewer parts on some inputs, more on others, at several times the decomposition's time
    /// (measured per input by `benches/decompose.rs`); the cover's size is recorded as a lower
    /// bound (`Stats::seed_lower_bound`).
    #[serde(default = "seed_pool")]
    pub seed_candidates: usize,
    /// Work budget of seeding by cover: the candidates' reaches are computed (in an order
    /// whose every prefix is spread over the mesh) until their tets add up to this many
    /// times the mesh's tets (default 300), so the cost stays a bounded multiple of one
    /// growth where every candidate reaches most of the solid.
    #[serde(default = "seed_work")]
    pub seed_work: f64,
    /// Before anything else, cut the tets along the shadow planes of every input guard, each
    /// guard within the input tets nearest to it among the guards (module `shadow`;
    /// experimental, default false: so far it gives more parts, not fewer, and a leftover
    /// round can fail on its slivers): the decomposition then works on the cut mesh, whose
    /// tets each record their input tet ([`Decomposition::parent`]).
    #[serde(default)]
    pub shadow_cut: bool,
    /// With `shadow_cut`: stop cutting once the mesh has this many times the input's tets
    /// (default 2).
    #[serde(default = "two")]
    pub max_tet_growth: f64,
    /// When a small part does not dissolve by relabelling, cut it and the tets around it
    /// along planes that strictly separate its neighbours' witnesses and try again (module
    /// `relabel`); the cut is kept only when the part dissolves. Default true; false (CLI
    /// `--keep-mesh`) keeps the decomposition of the input tets.
    #[serde(default = "yes")]
    pub interface_cuts: bool,
    /// Last, re-mesh each part, smallest first, as the cone from its kernel centre over its
    /// boundary faces and try again to share it among its neighbours (module `cone`); the
    /// re-mesh is kept only when the part dissolves. Needs [`Options::relabel`]. Default
    /// true; false (CLI `--keep-mesh`) keeps the decomposition of the input tets.
    #[serde(default = "yes")]
    pub cone_cells: bool,
}

fn two() -> f64 {
    2.0
}

fn is_zero(x: &usize) -> bool {
    *x == 0
}

fn is_false(x: &bool) -> bool {
    !*x
}

fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}

fn seed_pool() -> usize {
    0
}

fn seed_work() -> f64 {
    300.0
}

fn yes() -> bool {
    true
}

fn two_steps() -> usize {
    2
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rule: Rule::Face,
            priority: Priority::Exclusive,
            strict: true,
            merge: true,
            chebyshev: true,
            global_rounds: 3,
            global_min_tets: 16,
            leftover_candidates: 16,
            max_rounds: 64,
            recentre_rounds: 2,
            recentre_later_rounds: 2,
            unblock: true,
            absorb: true,
            relabel: true,
            seed_candidates: seed_pool(),
            seed_work: seed_work(),
            shadow_cut: false,
            max_tet_growth: two(),
            interface_cuts: true,
            cone_cells: true,
        }
    }
}

/// Where a part's guard came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum GuardOrigin {
    /// Input guard number `index`.
    Input { index: u32 },
    /// Chosen for a leftover component in global round `round` (1-based): all parts were
    /// then regrown from scratch.
    Global { round: u32 },
    /// Chosen for a leftover component in local round `round` (1-based), grown only there.
    Leftover { round: u32 },
    /// The Chebyshev centre of two merged parts.
    Merge,
    /// Chosen by the cover of the tets that seeds the first growth (module `seeds`).
    Cover,
}

/// How a part's centre was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CentreSource {
    /// Chebyshev centre of the kernel (LP), verified exactly.
    Chebyshev,
    /// The guard itself (strictly inside the kernel).
    Guard,
}

/// One star-shaped part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Part {
    pub id: u32,
    /// Mesh vertex of the guard (in [`Decomposition::mesh`]).
    pub guard_vertex: u32,
    pub guard_position: Point,
    pub origin: GuardOrigin,
    /// A point strictly inside the kernel (and the part): the ball map's centre.
    pub centre: Point,
    pub centre_source: CentreSource,
    /// Radius of the largest ball around `centre` inside the kernel's half-spaces as found by
    /// the LP (floating point, informative); 0 when the centre is the guard.
    pub kernel_radius: f64,
    /// Number of tets.
    pub tets: usize,
    /// Volume (floating point, measurement).
    pub volume: f64,
    pub certificate: Certificate,
}

/// Two parts sharing faces (an edge of the guarding skeleton graph).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartEdge {
    pub a: u32,
    pub b: u32,
    /// Number of shared faces.
    pub faces: usize,
    /// Their total area.
    pub area: f64,
}

/// Counters of the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    pub input_guards: usize,
    /// Input guards at the same vertex as an earlier one (ignored).
    pub duplicate_guards: usize,
    /// Vertices inserted into the mesh (guards and merge centres).
    pub inserted_vertices: usize,
    /// Non-empty parts after the first growth (before repairs).
    pub grown_parts: usize,
    /// Tets left uncoloured by the first growth.
    pub first_leftover_tets: usize,
    /// Global rounds run (each regrew every part with more guards).
    pub global_rounds: usize,
    /// Guards added by global rounds.
    pub global_guards: usize,
    /// Tets left uncoloured after the last global round.
    pub global_leftover_tets: usize,
    /// Local leftover rounds run (new guards grown inside the leftovers only).
    pub local_rounds: usize,
    /// Guards added by local rounds.
    pub leftover_guards: usize,
    /// Parts that failed certification (or had no strict kernel point) and were repaired.
    pub repaired_parts: usize,
    /// Tets those repairs returned to the leftovers.
    pub repaired_tets: usize,
    /// Parts before merging.
    pub parts_before_merge: usize,
    /// Merges performed.
    pub merges: usize,
    /// Recentring steps kept (over all growths), and guards they moved in total.
    pub recentre_rounds: usize,
    pub recentred_guards: usize,
    /// Tets left uncoloured after the first growth and its recentring steps.
    pub recentred_leftover_tets: usize,
    /// Leftover tets absorbed whole by a neighbouring part, and split 1 → 4 among parts.
    #[serde(default)]
    pub absorbed_whole: usize,
    #[serde(default)]
    pub absorbed_split: usize,
    /// Small parts of leftover guards whose tets all went to their neighbours.
    #[serde(default)]
    pub dissolved_parts: usize,
    /// Small parts dissolved by relabelling a window around them, and the tets relabelled.
    #[serde(default)]
    pub relabelled_parts: usize,
    #[serde(default)]
    pub relabelled_tets: usize,
    /// Seeding by cover (`Options::seed_candidates`): candidates evaluated, seeds chosen
    /// (input guards among them), the cover's proven lower bound and whether the cover is
    /// minimum, and the tets no candidate can reach. The bound holds for the number of parts
    /// of any decomposition of the coverable tets whose guards are among the candidates (up
    /// to depth-order cycles, see module `seeds`).
    #[serde(default)]
    pub seed_candidates: usize,
    #[serde(default)]
    pub seeds: usize,
    #[serde(default)]
    pub input_seeds: usize,
    #[serde(default)]
    pub seed_lower_bound: usize,
    #[serde(default)]
    pub seed_cover_optimal: bool,
    #[serde(default)]
    pub seed_uncoverable_tets: usize,
    /// Shadow cuts (`Options::shadow_cut`; absent from the file without): planes cut, edges
    /// split, the tets of the cut mesh the decomposition started from, and whether the
    /// `max_tet_growth` budget stopped the cuts.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub shadow_planes: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub shadow_splits: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cut_tets: usize,
    #[serde(default, skip_serializing_if = "is_false")]
    pub shadow_budget_reached: bool,
    /// Interface cuts (`Options::interface_cuts`): small parts dissolved only after a cut,
    /// the separating planes cut for them and the edge splits made.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub interface_cut_parts: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub interface_planes: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub interface_splits: usize,
    /// Cone cells (`Options::cone_cells`): small parts dissolved after a cone re-mesh, the
    /// tets they had and the cone tets that replaced them.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cone_parts: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cone_input_tets: usize,
    #[serde(default, skip_serializing_if = "is_zero")]
    pub cone_tets: usize,
}

/// Wall-clock seconds per stage.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    pub insert: f64,
    pub dependency: f64,
    pub grow: f64,
    pub certify: f64,
    pub leftovers: f64,
    pub merge: f64,
    /// Recentring steps, with the global rounds computed alongside them (see step 4 of the
    /// module doc; such a round's own stages are then not in `leftovers`, `dependency` and
    /// `grow`).
    pub recentre: f64,
    pub centres: f64,
    #[serde(default)]
    pub relabel: f64,
    /// Choosing the seeds (module `seeds`).
    #[serde(default)]
    pub seeds: f64,
    /// Shadow cuts (module `shadow`; absent from the file without).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub shadow_cut: f64,
    pub total: f64,
}

/// The result of [`decompose`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    /// The refined mesh: the input vertices in input order, inserted vertices appended; tets
    /// split where guards were inserted (children keep the parent's label).
    pub mesh: TetMesh,
    /// Number of input vertices (vertices `input_vertices..` were inserted).
    pub input_vertices: usize,
    /// Input tet of every tet of `mesh` (the tet it was cut or split from; [`NONE`] for a tet
    /// of a cone cell, which no single input tet holds).
    #[serde(default)]
    pub parent: Vec<u32>,
    /// Part of each tet of `mesh`.
    pub part_of_tet: Vec<u32>,
    pub parts: Vec<Part>,
    /// Adjacent parts, `a < b`, ascending.
    pub part_graph: Vec<PartEdge>,
    /// For each input guard: the part it ended in (its own, the one it was merged into, or
    /// that of the earlier guard at the same vertex), or `None` when it got no tets.
    pub guard_part: Vec<Option<u32>>,
    /// Leftover rounds run after the first growth (global + local).
    pub leftover_rounds: usize,
    pub stats: Stats,
    pub timings: Timings,
}

impl Decomposition {
    /// Guard position of every part, by part id.
    pub fn guard_positions(&self) -> Vec<Point> {
        self.parts.iter().map(|p| p.guard_position).collect()
    }

    /// Centre of every part, by part id.
    pub fn centres(&self) -> Vec<Point> {
        self.parts.iter().map(|p| p.centre).collect()
    }
}

/// The tets a lone guard at `g` could take by the growth's exact face rule (strict): the
/// alive tets of its dependency DAG over the whole mesh, ascending. `neighbors` is the face
/// adjacency of `mesh`; `g` must lie in some closed tet (else the result is empty). A
/// diagnostic of what the mesh lets a guard take (see module `shadow`); O(alive tets).
pub fn lone_reach(mesh: &TetMesh, neighbors: &[[u32; 4]], g: &Point) -> Vec<u32> {
    let roots: Vec<u32> = (0..mesh.tets.len())
        .filter(|&t| crate::geometry::locate::point_in_tet(mesh.corners(t), g).is_some())
        .map(|t| t as u32)
        .collect();
    if roots.is_empty() {
        return Vec::new();
    }
    let ctx = Context {
        mesh,
        neighbors,
        vertex_tets: None,
    };
    let tets: Vec<u32> = (0..mesh.tets.len() as u32).collect();
    let region = Region {
        tets: &tets,
        local: &tets,
        allowed: None,
    };
    dependency::reach(&ctx, &region, g, &roots, Rule::Face, true)
}

/// A guard of the run (one per provisional part).
#[derive(Clone, Debug)]
struct GuardMeta {
    vertex: u32,
    position: Point,
    origin: GuardOrigin,
    /// Part it was merged into.
    merged_into: Option<u32>,
    /// A verified centre (point, source, radius) when known.
    centre: Option<(Point, CentreSource, f64)>,
}

fn check_input(mesh: &TetMesh) -> Result<()> {
    validate::check_tet_indices(mesh)?;
    if mesh.tets.is_empty() {
        return Err(Error::invalid("tet mesh", "it has no tets"));
    }
    if let Some(i) = mesh
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(Error::invalid(
            "tet mesh",
            format!("vertex {i} has a non-finite coordinate"),
        ));
    }
    let bad = (0..mesh.tets.len()).into_par_iter().find_first(|&t| {
        let c = mesh.corners(t);
        orient3d(c[0], c[1], c[2], c[3]) != Sign::Positive
    });
    if let Some(t) = bad {
        let c = mesh.corners(t);
        let s = orient3d(c[0], c[1], c[2], c[3]);
        return Err(Error::invalid(
            "tet mesh",
            format!(
                "tet {t} {:?} is {} (exact orient3d); decompose needs positively oriented tets",
                mesh.tets[t],
                if s == Sign::Zero {
                    "degenerate (zero volume)"
                } else {
                    "negatively oriented"
                }
            ),
        ));
    }
    Ok(())
}

fn boundary_vertex_flags(ed: &MeshEditor) -> Vec<bool> {
    let mut on = vec![false; ed.mesh.positions.len()];
    for (t, nb) in ed.neighbors.iter().enumerate() {
        for i in 0..4 {
            if nb[i] == NONE {
                for v in ed.mesh.face(t, i) {
                    on[v as usize] = true;
                }
            }
        }
    }
    on
}

/// Per-round context: the dependency rule's inputs.
fn context<'m>(ed: &'m MeshEditor, vertex_tets: Option<&'m Csr>) -> Context<'m> {
    Context {
        mesh: &ed.mesh,
        neighbors: &ed.neighbors,
        vertex_tets,
    }
}

/// Grow `guards[r]` (guard indices into `metas`) over region tets `regions[r]`, for every
/// region in parallel, starting from the guards' one-rings; write the winners into `colour`.
/// Returns (dependency, grow) seconds.
fn grow_regions(
    ed: &MeshEditor,
    vertex_tets: Option<&Csr>,
    colour: &mut [u32],
    regions: &[Vec<u32>],
    guards: &[Vec<u32>],
    metas: &[GuardMeta],
    opts: &Options,
) -> (f64, f64) {
    let n = ed.mesh.tets.len();
    let mut local = vec![NONE; n];
    for r in regions {
        for (i, &t) in r.iter().enumerate() {
            local[t as usize] = i as u32;
        }
    }
    let ctx = context(ed, vertex_tets);
    let t0 = Instant::now();
    let graphs: Vec<Vec<dependency::Graph>> = regions
        .par_iter()
        .zip(guards.par_iter())
        .map(|(r, gs)| {
            let region = Region {
                tets: r,
                local: &local,
                allowed: None,
            };
            gs.par_iter()
                .map(|&k| {
                    let g = &metas[k as usize].position;
                    let roots = ed.tets_containing(g);
                    dependency::build(&ctx, &region, g, &roots, opts.rule, opts.strict)
                })
                .collect()
        })
        .collect();
    let t_dep = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let results: Vec<Vec<u32>> = regions
        .par_iter()
        .zip(graphs.par_iter())
        .map(|(r, gr)| {
            let region = Region {
                tets: r,
                local: &local,
                allowed: None,
            };
            grow::grow(&region, gr, opts.priority)
        })
        .collect();
    for ((r, gs), res) in regions.iter().zip(guards).zip(&results) {
        for (i, &c) in res.iter().enumerate() {
            if c != NONE {
                colour[r[i] as usize] = gs[c as usize];
            }
        }
    }
    (t_dep, t1.elapsed().as_secs_f64())
}

/// Moved guards (index, new position), their DAGs after the move (in the same order), the
/// colours of the regrowth.
type Recentred = (Vec<(usize, Point)>, Vec<dependency::Graph>, Vec<u32>);

/// One recentring step (beyond the paper): every grown part's guard is moved to the
/// Chebyshev centre of the part's kernel (accepted only when the exact test puts it strictly
/// inside every boundary face of the part and inside one of its tets), the dependency DAGs of
/// the moved guards are rebuilt and everything regrows. A part is star-shaped with respect to
/// any point of its kernel, so the part can be regrown from its centre, which lies far from
/// the kernel's boundary planes and therefore reaches tets the original guard (often near a
/// kernel boundary) could not. Returns the moved guards, the new DAGs and colours, or `None`
/// when no guard moved or the regrowth would leave `left` or more tets over (it is given up
/// as soon as that many are certain to stay uncoloured). The caller keeps the result only if
/// fewer tets are left over.
#[allow(clippy::too_many_arguments)]
fn recentre(
    ed: &MeshEditor,
    ctx: &Context,
    region: &Region,
    colour: &[u32],
    metas: &[GuardMeta],
    graphs: &[dependency::Graph],
    left: usize,
    opts: &Options,
) -> Option<Recentred> {
    let tets_of = merge::part_tets(colour, metas.len());
    let moved: Vec<(usize, Point)> = tets_of
        .par_iter()
        .enumerate()
        .filter_map(|(k, tets)| {
            if tets.is_empty() {
                return None;
            }
            let g = &metas[k].position;
            let faces = certify::boundary_faces(&ed.mesh, &ed.neighbors, tets, |t| {
                colour[t as usize] == k as u32
            });
            let x = if opts.unblock {
                let bl = blockers(
                    ed,
                    region,
                    &graphs[k],
                    colour,
                    k as u32,
                    tets,
                    g,
                    opts.strict,
                );
                unblocked_centre(&ed.mesh, &faces, tets, &bl)?
            } else {
                kernel::verified_centre(&ed.mesh, &faces, tets)?.0
            };
            (x != metas[k].position).then_some((k, x))
        })
        .collect();
    if moved.is_empty() {
        return None;
    }
    let rebuilt: Vec<dependency::Graph> = moved
        .par_iter()
        .map(|(_, x)| {
            let roots = ed.tets_containing(x);
            dependency::build(ctx, region, x, &roots, opts.rule, opts.strict)
        })
        .collect();
    let mut g2: Vec<&dependency::Graph> = graphs.iter().collect();
    for ((k, _), g) in moved.iter().zip(&rebuilt) {
        g2[*k] = g;
    }
    let c2 = grow::grow_below(region, &g2, opts.priority, left)?;
    Some((moved, rebuilt, c2))
}

/// The *blockers* of part `k` (guard `g`, DAG `graph`, member tets `tets`): the boundary
/// faces that are entry faces seen from `g` (back-facing, or through `g`'s plane with
/// `strict`) of the tets `g` can never take that lie behind the part's frontier — found by
/// walking from the part's dead neighbours (no node in `graph`) across their entry faces
/// through dead tets, at most `tets.len()` tets. Such a face is where a chain of tets the
/// part cannot take starts: a tet can join only after the tets across its entry faces, and
/// one with a back-facing boundary face never can, so it costs the guard every tet whose
/// entry faces lead to it. Sorted, deduplicated. Exact orient3d; O(visited tets).
#[allow(clippy::too_many_arguments)]
fn blockers(
    ed: &MeshEditor,
    region: &Region,
    graph: &dependency::Graph,
    colour: &[u32],
    k: u32,
    tets: &[u32],
    g: &Point,
    strict: bool,
) -> Vec<[u32; 3]> {
    let dead = |t: u32| {
        region
            .index(t)
            .is_some_and(|l| colour[t as usize] != k && graph.node_of[l as usize] == NONE)
    };
    let mut seen = std::collections::HashSet::new();
    let mut stack = Vec::new();
    for &t in tets {
        for &nb in &ed.neighbors[t as usize] {
            if nb != NONE && dead(nb) && seen.insert(nb) {
                stack.push(nb);
            }
        }
    }
    stack.sort_unstable();
    let mut out = Vec::new();
    let mut visits = 0usize;
    while let Some(t) = stack.pop() {
        visits += 1;
        if visits > tets.len() {
            break;
        }
        for j in 0..4 {
            let f = ed.mesh.face(t as usize, j);
            let p = |i: usize| &ed.mesh.positions[f[i] as usize];
            let side = orient3d(p(0), p(1), p(2), g);
            if !(side == Sign::Positive || (strict && side == Sign::Zero)) {
                continue;
            }
            let nb = ed.neighbors[t as usize][j];
            if nb == NONE {
                out.push(f);
            } else if dead(nb) && seen.insert(nb) {
                stack.push(nb);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The point a recentring step moves a part's guard to: a point strictly inside the part's
/// kernel (outward faces `faces`) and inside one of its `tets`, verified exactly — the kernel
/// point of `kernel::unblocking_point` when it clears (exactly) more of the part's
/// `blockers` (see [`blockers`]) than the Chebyshev centre does, otherwise the Chebyshev
/// centre. `None` when neither passes the exact test.
fn unblocked_centre(
    mesh: &TetMesh,
    faces: &[[u32; 3]],
    tets: &[u32],
    blockers: &[[u32; 3]],
) -> Option<Point> {
    let (x0, r0) = kernel::chebyshev_centre(mesh, faces)?;
    let ok = |x: &Point| kernel::verified(mesh, faces, tets, x);
    let x0 = ok(&x0).then_some(x0);
    let cleared = |x: &Point| {
        blockers
            .iter()
            .filter(|f| {
                let p = |i: usize| &mesh.positions[f[i] as usize];
                orient3d(p(0), p(1), p(2), x) == Sign::Negative
            })
            .count()
    };
    if x0.is_some_and(|x| cleared(&x) == blockers.len()) {
        return x0;
    }
    let x1 = kernel::unblocking_point(mesh, faces, blockers, r0).filter(ok);
    match (x0, x1) {
        (Some(a), Some(b)) => Some(if cleared(&b) > cleared(&a) { b } else { a }),
        (a, b) => a.or(b),
    }
}

/// The next global round from `colour`: one new guard per large leftover component
/// (`leftovers::choose_global`), the new guards' DAGs, and the regrowth of everything with
/// `graphs` and the new DAGs. `None` when no guard is chosen, or when `stop` is set (it is
/// checked between the stages and during the growth). `guarded`: whether any guard exists
/// yet (without one, every leftover component counts as large).
#[allow(clippy::too_many_arguments)]
fn next_round(
    ed: &MeshEditor,
    ctx: &Context,
    region: &Region,
    colour: &[u32],
    graphs: &[dependency::Graph],
    guarded: bool,
    opts: &Options,
    stop: &AtomicBool,
) -> Option<NextRound> {
    let t = Instant::now();
    let min_tets = if guarded {
        opts.global_min_tets.max(1)
    } else {
        1
    };
    let choices = with_leftovers(ed, colour, opts, min_tets, |picker, comps, local| {
        leftovers::choose_global(picker, comps, local, colour, min_tets)
    });
    if choices.is_empty() || stop.load(Ordering::Relaxed) {
        return None;
    }
    let t_choose = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let fresh: Vec<dependency::Graph> = choices
        .par_iter()
        .map(|ch| {
            let roots = ed.tets_containing(&ch.point);
            dependency::build(ctx, region, &ch.point, &roots, opts.rule, opts.strict)
        })
        .collect();
    let t_dep = t.elapsed().as_secs_f64();
    let t = Instant::now();
    if stop.load(Ordering::Relaxed) {
        return None;
    }
    let all: Vec<&dependency::Graph> = graphs.iter().chain(&fresh).collect();
    let colour = grow::grow_unless(region, &all, opts.priority, usize::MAX, stop)?;
    Some(NextRound {
        choices,
        graphs: fresh,
        colour,
        seconds: [t_choose, t_dep, t.elapsed().as_secs_f64()],
    })
}

/// A global round (see [`next_round`]).
struct NextRound {
    choices: Vec<leftovers::Choice>,
    graphs: Vec<dependency::Graph>,
    colour: Vec<u32>,
    /// Seconds spent choosing the guards, building their DAGs, regrowing.
    seconds: [f64; 3],
}

fn certify_and_repair(
    ed: &MeshEditor,
    colour: &mut [u32],
    metas: &mut [GuardMeta],
    parts: &[u32],
    opts: &Options,
) -> (usize, usize) {
    let positions: Vec<Point> = metas.iter().map(|m| m.position).collect();
    let certs = certify::audit(&ed.mesh, &ed.neighbors, colour, &positions, None);
    let mut tets_of: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for (t, &p) in colour.iter().enumerate() {
        if p != NONE && parts.binary_search(&p).is_ok() {
            tets_of.entry(p).or_default().push(t as u32);
        }
    }
    let mut repaired = 0;
    let mut removed = 0;
    for (p, tets) in tets_of {
        let c = &certs[p as usize];
        let mut ok = c.certified;
        if ok && !c.strict {
            // The guard is on some boundary planes: the part needs a verified interior point.
            let col: &[u32] = colour;
            let faces =
                certify::boundary_faces(&ed.mesh, &ed.neighbors, &tets, |t| col[t as usize] == p);
            let found = if opts.chebyshev {
                kernel::verified_centre(&ed.mesh, &faces, &tets)
            } else {
                None
            };
            match found {
                Some((x, r)) => metas[p as usize].centre = Some((x, CentreSource::Chebyshev, r)),
                None => ok = false,
            }
        }
        if !ok {
            let g = metas[p as usize].position;
            let gone = certify::strict_closure(&ed.mesh, &ed.neighbors, colour, p, &tets, &g);
            repaired += 1;
            removed += gone.len();
            metas[p as usize].centre = None;
        }
    }
    (repaired, removed)
}

/// `f` applied to a guard picker over `ed`, the leftover components of `colour` with at least
/// `min_tets` tets (ascending tets, in [`leftovers::components`] order), and each tet's
/// position in its component (`NONE` outside them).
fn with_leftovers<R>(
    ed: &MeshEditor,
    colour: &[u32],
    opts: &Options,
    min_tets: usize,
    f: impl FnOnce(&leftovers::Picker, &[Vec<u32>], &[u32]) -> R,
) -> R {
    let vt = ed.mesh.vertex_tets();
    let on_boundary = boundary_vertex_flags(ed);
    let comps: Vec<Vec<u32>> = leftovers::components(&ed.neighbors, colour)
        .into_iter()
        .filter(|c| c.len() >= min_tets)
        .collect();
    let mut local = vec![NONE; ed.mesh.tets.len()];
    for c in &comps {
        for (i, &t) in c.iter().enumerate() {
            local[t as usize] = i as u32;
        }
    }
    let picker = leftovers::Picker {
        ctx: context(ed, Some(&vt)),
        vertex_tets: &vt,
        on_boundary: &on_boundary,
        rule: opts.rule,
        strict: opts.strict,
        max_candidates: opts.leftover_candidates,
    };
    f(&picker, &comps, &local)
}

/// Leftover components (at least `min_tets` tets) and, for each, a greedy cover of its tets
/// by guards inside it (at most `max_picks`). Choices are in component order.
fn choose_leftover_guards(
    ed: &MeshEditor,
    colour: &[u32],
    opts: &Options,
    min_tets: usize,
    max_picks: usize,
) -> Vec<leftovers::Choice> {
    with_leftovers(ed, colour, opts, min_tets, |picker, comps, local| {
        let choices: Vec<Vec<leftovers::Choice>> = comps
            .par_iter()
            .map(|c| leftovers::choose(picker, c, local, max_picks))
            .collect();
        choices.into_iter().flatten().collect()
    })
}

/// Tets per part `0..np` (every tet coloured).
fn part_sizes(colour: &[u32], np: usize) -> Vec<usize> {
    let mut sizes = vec![0usize; np];
    for &c in colour {
        sizes[c as usize] += 1;
    }
    sizes
}

/// Parts of leftover guards with at most this many tets are offered to their neighbours
/// before merging (module `absorb`, `dissolve`).
const DISSOLVE_MAX_TETS: usize = 64;

/// Parts of leftover guards with at most this many tets are offered to relabelling before
/// merging (module `relabel`).
const RELABEL_MAX_TETS: usize = 256;

/// Parts of leftover guards under this share of the solid's volume are offered to
/// relabelling too, up to [`RELABEL_MAX_SLIVER_TETS`] tets (slivers of many small tets).
const RELABEL_SLIVER_VOLUME: f64 = 0.005;
const RELABEL_MAX_SLIVER_TETS: usize = 2048;

/// The points each part must keep strictly inside its outward faces when it takes tets: its
/// inserted guard and, when known, its verified centre (none for merged or unplaced guards).
fn witnesses_of(metas: &[GuardMeta]) -> Vec<Vec<Point>> {
    metas
        .iter()
        .map(|m| {
            if m.merged_into.is_some() || m.vertex == NONE {
                return Vec::new();
            }
            let mut w = vec![m.position];
            if let Some((c, _, _)) = m.centre {
                w.push(c);
            }
            w
        })
        .collect()
}

/// The parts of non-input guards with 1 to `max` tets (`sizes` per part), smallest first, ties
/// by id.
fn small_parts(sizes: &[usize], metas: &[GuardMeta], max: usize) -> Vec<u32> {
    let mut small: Vec<(usize, u32)> = (0..metas.len())
        .filter(|&k| {
            sizes[k] > 0 && sizes[k] <= max && !matches!(metas[k].origin, GuardOrigin::Input { .. })
        })
        .map(|k| (sizes[k], k as u32))
        .collect();
    small.sort_unstable();
    small.into_iter().map(|(_, k)| k).collect()
}

/// Dissolve, smallest first, the parts of non-input guards with at most [`RELABEL_MAX_TETS`]
/// tets (or slivers) by relabelling a window around each, with interface cuts when asked
/// (module `relabel`); then every other part, smallest first, by relabelling alone.
fn relabel_small_parts(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    metas: &[GuardMeta],
    stats: &mut Stats,
    interface_cuts: bool,
) -> Result<()> {
    let sizes = part_sizes(colour, metas.len());
    let witnesses = witnesses_of(metas);
    let mut volume = vec![0.0f64; metas.len()];
    for (t, &c) in colour.iter().enumerate() {
        if c != NONE {
            let q = ed.mesh.corners(t);
            volume[c as usize] += crate::mesh::tet_volume(q[0], q[1], q[2], q[3]);
        }
    }
    let total: f64 = volume.iter().sum();
    let mut offered = small_parts(&sizes, metas, RELABEL_MAX_TETS);
    let slivers: Vec<u32> = small_parts(&sizes, metas, RELABEL_MAX_SLIVER_TETS)
        .into_iter()
        .filter(|&k| {
            sizes[k as usize] > RELABEL_MAX_TETS
                && volume[k as usize] < RELABEL_SLIVER_VOLUME * total
        })
        .collect();
    offered.extend(slivers);
    // Then every other part (of any guard), smallest first, by relabelling alone: interface
    // cuts copy the mesh per attempt, too dear for every part.
    let small = offered.len();
    let mut rest: Vec<(usize, u32)> = (0..metas.len())
        .filter(|&k| sizes[k] > 0 && !offered.contains(&(k as u32)))
        .map(|k| (sizes[k], k as u32))
        .collect();
    rest.sort_unstable();
    offered.extend(rest.into_iter().map(|(_, k)| k));
    for (i, k) in offered.into_iter().enumerate() {
        let done = if interface_cuts && i < small {
            relabel::dissolve_with_cuts(ed, colour, &witnesses, k)?
        } else {
            relabel::dissolve(ed, colour, &witnesses, k)?.map(|changed| relabel::CutDissolve {
                changed,
                ..Default::default()
            })
        };
        if let Some(d) = done {
            stats.relabelled_parts += 1;
            stats.relabelled_tets += d.changed;
            if d.planes > 0 {
                stats.interface_cut_parts += 1;
                stats.interface_planes += d.planes;
                stats.interface_splits += d.splits;
            }
        }
    }
    Ok(())
}

/// Passes of [`cone_parts`] at most (each after one that dissolved a part).
const CONE_PASSES: usize = 4;

/// Re-mesh every part (of any guard), smallest first, as a cone, and share it among its
/// neighbours when it can be (module `cone`; parts too large for a labelling window are
/// skipped there); then drop the tet slots the re-meshes freed.
fn cone_parts(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    metas: &[GuardMeta],
    stats: &mut Stats,
) -> Result<()> {
    let np = metas.len();
    let sizes = part_sizes(colour, np);
    let mut offered: Vec<(usize, u32)> = (0..np)
        .filter(|&k| sizes[k] > 0)
        .map(|k| (sizes[k], k as u32))
        .collect();
    offered.sort_unstable();
    let witnesses = witnesses_of(metas);
    for (_, k) in offered {
        if let Some(d) = cone::dissolve_by_cone(ed, colour, &witnesses, k)? {
            stats.cone_parts += 1;
            stats.cone_input_tets += d.tets_before;
            stats.cone_tets += d.cone_tets;
        }
    }
    ed.compact(colour);
    Ok(())
}

/// Replace the seeds of the first growth by the cover of module `seeds`: the input guards it
/// does not choose keep their metadata but get an empty DAG (they take no part), the pool
/// candidates it chooses are appended (not inserted yet, like global guards). Nothing changes
/// when no tet is coverable.
fn seed_by_cover(
    ctx: &Context,
    region: &Region,
    metas: &mut Vec<GuardMeta>,
    graphs: &mut Vec<dependency::Graph>,
    stats: &mut Stats,
    opts: &Options,
) -> Result<()> {
    let input_reaches: Vec<Vec<u32>> = graphs
        .iter()
        .map(|g| {
            let mut reach = g.members.indices.clone();
            reach.sort_unstable();
            reach
        })
        .collect();
    let n_inputs = input_reaches.len();
    let Some(cover) = seeds::cover(
        ctx,
        region,
        &input_reaches,
        opts.seed_candidates,
        opts.seed_work,
        opts.rule,
        opts.strict,
    )?
    else {
        return Ok(());
    };
    stats.seed_candidates = cover.candidates;
    stats.seeds = cover.chosen.len();
    stats.input_seeds = cover.chosen.iter().filter(|&&c| c < n_inputs).count();
    stats.seed_lower_bound = cover.lower_bound;
    stats.seed_cover_optimal = cover.status == crate::guard::Status::Optimal;
    stats.seed_uncoverable_tets = cover.uncoverable;
    let n = region.tets.len();
    for (k, g) in graphs.iter_mut().enumerate() {
        if cover.chosen.binary_search(&k).is_err() {
            *g = dependency::Graph::empty(n);
        }
    }
    let fresh: Vec<&seeds::Candidate> = cover
        .chosen
        .iter()
        .filter(|&&c| c >= n_inputs)
        .map(|&c| &cover.pool[c - n_inputs])
        .collect();
    let built: Vec<dependency::Graph> = fresh
        .par_iter()
        .map(|c| dependency::build(ctx, region, &c.point, &c.roots, opts.rule, opts.strict))
        .collect();
    for (c, g) in fresh.into_iter().zip(built) {
        metas.push(GuardMeta {
            vertex: NONE,
            position: c.point,
            origin: GuardOrigin::Cover,
            merged_into: None,
            centre: None,
        });
        graphs.push(g);
    }
    Ok(())
}

/// Insert the guard of `meta` if it is not a mesh vertex yet, keeping `colour` per tet.
fn insert_guard(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    meta: &mut GuardMeta,
    stats: &mut Stats,
) -> Result<()> {
    if meta.vertex != NONE {
        return Ok(());
    }
    let ins = ed.insert(&meta.position, "leftover guard")?;
    if ins.created {
        stats.inserted_vertices += 1;
    }
    colour.resize(ed.mesh.tets.len(), NONE);
    for &(child, parent) in &ins.children {
        colour[child as usize] = colour[parent as usize];
    }
    meta.vertex = ins.vertex;
    Ok(())
}

/// Decompose `mesh` into star-shaped parts seeded by `guards` (see the module doc).
///
/// ```
/// use stardec::{decompose, progress::Progress, shapes, tetrahedralize};
/// let mesh = tetrahedralize::tetrahedralize(&shapes::l_block(1), &Default::default()).unwrap();
/// let guards = [[0.5, 0.5, 0.5]]; // the L-block is star-shaped w.r.t. this point
/// let d = decompose::decompose(&mesh, &guards, &Default::default(), &Progress::hidden()).unwrap();
/// assert_eq!(d.parts.len(), 1);
/// assert!(d.parts[0].certificate.certified);
/// ```
///
/// `guards` may be empty: the whole solid is then treated as a leftover. Errors: malformed
/// mesh (indices, non-positive tets, non-manifold faces), a guard not strictly inside the
/// solid, or (never expected) a failed final audit.
pub fn decompose(
    mesh: &TetMesh,
    guards: &[Point],
    opts: &Options,
    progress: &Progress,
) -> Result<Decomposition> {
    let t_start = Instant::now();
    let mut timings = Timings::default();
    let mut stats = Stats {
        input_guards: guards.len(),
        ..Stats::default()
    };
    check_input(mesh)?;
    let adj = mesh.adjacency()?;
    let input_vertex_count = mesh.positions.len();
    let cut_mesh;
    let mut cut_parent: Option<Vec<u32>> = None;
    let (mesh, neighbors) = if opts.shadow_cut && !guards.is_empty() {
        let t0 = Instant::now();
        let bar = progress.stage("shadow cuts", guards.len() as u64);
        let boundary = mesh.boundary(&adj);
        let scene = crate::visibility::Scene::new(&boundary.surface);
        let face_tets: Vec<u32> = boundary.faces.iter().map(|f| f.0).collect();
        // Each guard cuts only the input tets nearest to it among the guards (centroid
        // distance: it only selects where to cut), within the tet budget.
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
        let mut cutter = cut::Cutter::new(mesh.clone(), adj.neighbors);
        for (i, g) in guards.iter().enumerate() {
            let mine = |t: u32| nearest[t as usize] == i as u32;
            let r = shadow::cut_shadows_within(
                &mut cutter,
                &scene,
                &face_tets,
                g,
                &shadow::ShadowOptions::default(),
                &mine,
                max_tets,
            );
            stats.shadow_planes += r.planes;
            stats.shadow_splits += r.cut.splits;
            stats.shadow_budget_reached |= r.budget_reached;
            bar.inc(1);
        }
        bar.finish();
        cut_parent = Some(cutter.parent);
        cut_mesh = cutter.mesh;
        stats.cut_tets = cut_mesh.tets.len();
        timings.shadow_cut = t0.elapsed().as_secs_f64();
        // The cutter keeps the face adjacency current: no rebuild.
        (&cut_mesh, cutter.neighbors)
    } else {
        (mesh, adj.neighbors)
    };

    // 1. Guard insertion.
    let t0 = Instant::now();
    let bar = progress.stage("insert guards", guards.len() as u64);
    let mut ed = MeshEditor::new(mesh, neighbors);
    let mut metas: Vec<GuardMeta> = Vec::new();
    let mut input_meta: Vec<Option<u32>> = Vec::with_capacity(guards.len());
    for (i, g) in guards.iter().enumerate() {
        let ins = ed.insert(g, &format!("guard {i}"))?;
        if ins.created {
            stats.inserted_vertices += 1;
        }
        if let Some(k) = metas.iter().position(|m| m.vertex == ins.vertex) {
            stats.duplicate_guards += 1;
            input_meta.push(Some(k as u32));
        } else {
            input_meta.push(Some(metas.len() as u32));
            metas.push(GuardMeta {
                vertex: ins.vertex,
                position: *g,
                origin: GuardOrigin::Input { index: i as u32 },
                merged_into: None,
                centre: None,
            });
        }
        bar.inc(1);
    }
    bar.finish();
    timings.insert = t0.elapsed().as_secs_f64();
    let needs_vt = opts.rule != Rule::Face;

    // 2-3. Growth from the guards, then global rounds: one new guard per large leftover
    // component and a regrowth of everything. New guards are not inserted yet (the rule works
    // for any point strictly inside a tet), so the mesh and the cached DAGs stay valid.
    let bar = progress.stage("grow", opts.global_rounds as u64 + 1);
    let n = ed.mesh.tets.len();
    let vt = needs_vt.then(|| ed.mesh.vertex_tets());
    let all: Vec<u32> = (0..n as u32).collect();
    let identity: Vec<u32> = all.clone();
    let ctx = context(&ed, vt.as_ref());
    let region = Region {
        tets: &all,
        local: &identity,
        allowed: None,
    };
    let t = Instant::now();
    let mut graphs: Vec<dependency::Graph> = metas
        .par_iter()
        .map(|m| {
            let roots = ed.tets_containing(&m.position);
            dependency::build(&ctx, &region, &m.position, &roots, opts.rule, opts.strict)
        })
        .collect();
    timings.dependency += t.elapsed().as_secs_f64();
    if opts.seed_candidates > 0 {
        let t = Instant::now();
        seed_by_cover(&ctx, &region, &mut metas, &mut graphs, &mut stats, opts)?;
        timings.seeds = t.elapsed().as_secs_f64();
    }
    let t = Instant::now();
    let mut colour = if graphs.is_empty() {
        vec![NONE; n]
    } else {
        grow::grow(&region, &graphs, opts.priority)
    };
    timings.grow += t.elapsed().as_secs_f64();
    // A next global round can be computed alongside each recentring step, from the colours
    // before the step: it is the round that follows if the step is rejected (with one thread
    // it would only add work, so it is not done then). The result is the same either way.
    let ahead_ok = rayon::current_num_threads() > 1;
    let mut round = 0usize;
    loop {
        let mut left = colour.iter().filter(|&&c| c == NONE).count();
        let left_before_recentre = left;
        let steps = if round == 0 {
            opts.recentre_rounds
        } else {
            opts.recentre_later_rounds
        };
        let mut ahead: Option<Option<NextRound>> = None;
        if left > 0 && opts.chebyshev {
            let t = Instant::now();
            for _ in 0..steps {
                // The step, and whether it is kept (fewer tets left over); a kept step stops
                // the round computed alongside, which is then not needed.
                let stop = AtomicBool::new(false);
                let attempt = || {
                    let r = recentre(&ed, &ctx, &region, &colour, &metas, &graphs, left, opts)?;
                    let left2 = r.2.iter().filter(|&&c| c == NONE).count();
                    let kept = left2 < left;
                    stop.store(kept, Ordering::Relaxed);
                    Some((r, left2, kept))
                };
                let guarded = !metas.is_empty();
                let (attempt, next) = if ahead_ok && round < opts.global_rounds {
                    let (a, b) = rayon::join(attempt, || {
                        next_round(&ed, &ctx, &region, &colour, &graphs, guarded, opts, &stop)
                    });
                    (a, Some(b))
                } else {
                    (attempt(), None)
                };
                let Some(((moved, rebuilt, c2), left2, true)) = attempt else {
                    // Rejected: the round computed alongside ran to its end.
                    ahead = next;
                    break;
                };
                stats.recentred_guards += moved.len();
                stats.recentre_rounds += 1;
                for ((k, x), g) in moved.into_iter().zip(rebuilt) {
                    metas[k].position = x;
                    metas[k].vertex = NONE;
                    graphs[k] = g;
                }
                colour = c2;
                left = left2;
            }
            timings.recentre += t.elapsed().as_secs_f64();
        }
        if round == 0 {
            let mut nonempty = vec![false; metas.len()];
            for &c in &colour {
                if c != NONE {
                    nonempty[c as usize] = true;
                }
            }
            stats.grown_parts = nonempty.iter().filter(|&&x| x).count();
            stats.recentred_leftover_tets = left;
            stats.first_leftover_tets = left_before_recentre;
        }
        bar.inc(1);
        if left == 0 || round >= opts.global_rounds {
            break;
        }
        // (A round computed alongside a recentring step is in `timings.recentre`.)
        let next = ahead.unwrap_or_else(|| {
            let never = AtomicBool::new(false);
            let guarded = !metas.is_empty();
            let next = next_round(&ed, &ctx, &region, &colour, &graphs, guarded, opts, &never);
            if let Some(r) = &next {
                timings.leftovers += r.seconds[0];
                timings.dependency += r.seconds[1];
                timings.grow += r.seconds[2];
            }
            next
        });
        let Some(next) = next else {
            break;
        };
        round += 1;
        stats.global_rounds += 1;
        stats.global_guards += next.choices.len();
        for ch in next.choices {
            metas.push(GuardMeta {
                vertex: ch.vertex.unwrap_or(NONE),
                position: ch.point,
                origin: GuardOrigin::Global {
                    round: round as u32,
                },
                merged_into: None,
                centre: None,
            });
        }
        graphs.extend(next.graphs);
        colour = next.colour;
    }
    bar.finish();
    drop(graphs);
    stats.global_leftover_tets = colour.iter().filter(|&&c| c == NONE).count();
    // Insert the new guards that won a part (their home tet, strictly containing them, is in
    // their part: one-rings are merged first).
    let t = Instant::now();
    let mut has_part = vec![false; metas.len()];
    for &c in &colour {
        if c != NONE {
            has_part[c as usize] = true;
        }
    }
    for k in 0..metas.len() {
        if has_part[k] {
            insert_guard(&mut ed, &mut colour, &mut metas[k], &mut stats)?;
        }
    }
    timings.insert += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let ids: Vec<u32> = (0..metas.len() as u32)
        .filter(|&k| has_part[k as usize])
        .collect();
    let (rp, rt) = certify_and_repair(&ed, &mut colour, &mut metas, &ids, opts);
    stats.repaired_parts += rp;
    stats.repaired_tets += rt;
    timings.certify += t.elapsed().as_secs_f64();

    // 4. Local leftover rounds: new guards grown inside the (small) leftovers only.
    let first_local_left = colour.iter().filter(|&&c| c == NONE).count();
    let bar = progress.stage("leftovers", first_local_left as u64);
    let mut local_rounds = 0usize;
    loop {
        if opts.absorb && colour.contains(&NONE) {
            let t = Instant::now();
            let witnesses = witnesses_of(&metas);
            let done = absorb::absorb(&mut ed, &mut colour, &witnesses)?;
            stats.absorbed_whole += done.whole;
            stats.absorbed_split += done.split;
            stats.inserted_vertices += done.split;
            timings.leftovers += t.elapsed().as_secs_f64();
        }
        let left = colour.iter().filter(|&&c| c == NONE).count();
        bar.set(first_local_left.saturating_sub(left) as u64);
        if left == 0 {
            break;
        }
        local_rounds += 1;
        if local_rounds > opts.max_rounds {
            return Err(Error::stage(
                "decompose",
                format!(
                    "{left} tets still have no part after {} leftover rounds",
                    opts.max_rounds
                ),
            ));
        }
        let t = Instant::now();
        let choices = choose_leftover_guards(&ed, &colour, opts, 1, usize::MAX);
        let first_new = metas.len();
        for ch in &choices {
            let mut meta = GuardMeta {
                vertex: ch.vertex.unwrap_or(NONE),
                position: ch.point,
                origin: GuardOrigin::Leftover {
                    round: local_rounds as u32,
                },
                merged_into: None,
                centre: None,
            };
            insert_guard(&mut ed, &mut colour, &mut meta, &mut stats)?;
            metas.push(meta);
        }
        stats.leftover_guards += metas.len() - first_new;
        if metas.len() == first_new {
            return Err(Error::stage(
                "decompose",
                format!(
                    "no leftover guard could be placed for {left} tets in round {local_rounds}"
                ),
            ));
        }
        // Regions after the splits, and the guards of each.
        let comps = leftovers::components(&ed.neighbors, &colour);
        let mut comp_of = vec![NONE; ed.mesh.tets.len()];
        for (ci, c) in comps.iter().enumerate() {
            for &tt in c {
                comp_of[tt as usize] = ci as u32;
            }
        }
        let vt = ed.mesh.vertex_tets();
        let mut guards_of: Vec<Vec<u32>> = vec![Vec::new(); comps.len()];
        for k in first_new..metas.len() {
            let star = vt.row(metas[k].vertex as usize);
            let ci = star
                .iter()
                .map(|&tt| comp_of[tt as usize])
                .find(|&c| c != NONE)
                .ok_or_else(|| {
                    Error::stage(
                        "decompose",
                        "internal: a leftover guard lies in no leftover",
                    )
                })?;
            guards_of[ci as usize].push(k as u32);
        }
        let keep: Vec<usize> = (0..comps.len())
            .filter(|&i| !guards_of[i].is_empty())
            .collect();
        let regions: Vec<Vec<u32>> = keep.iter().map(|&i| comps[i].clone()).collect();
        let gsets: Vec<Vec<u32>> = keep.iter().map(|&i| guards_of[i].clone()).collect();
        timings.leftovers += t.elapsed().as_secs_f64();
        let vtr = needs_vt.then_some(&vt);
        let (td, tg) = grow_regions(&ed, vtr, &mut colour, &regions, &gsets, &metas, opts);
        timings.dependency += td;
        timings.grow += tg;
        let t = Instant::now();
        let ids: Vec<u32> = (first_new as u32..metas.len() as u32).collect();
        let (rp, rt) = certify_and_repair(&ed, &mut colour, &mut metas, &ids, opts);
        stats.repaired_parts += rp;
        stats.repaired_tets += rt;
        timings.certify += t.elapsed().as_secs_f64();
    }
    bar.finish();
    stats.local_rounds = local_rounds;
    let mut d = finish(
        ed,
        colour,
        metas,
        input_meta,
        round + local_rounds,
        stats,
        timings,
        t_start,
        opts,
    )?;
    if let Some(cp) = cut_parent {
        for p in d.parent.iter_mut() {
            if *p != NONE {
                *p = cp[*p as usize];
            }
        }
        d.input_vertices = input_vertex_count;
    }
    Ok(d)
}

/// Merging, compaction, centres, final audit and the result.
#[allow(clippy::too_many_arguments)]
fn finish(
    mut ed: MeshEditor,
    mut colour: Vec<u32>,
    mut metas: Vec<GuardMeta>,
    input_meta: Vec<Option<u32>>,
    rounds: usize,
    mut stats: Stats,
    mut timings: Timings,
    t_start: Instant,
    opts: &Options,
) -> Result<Decomposition> {
    let input_vertices = ed.input_vertices();
    // 5. Merging.
    let mut sizes = part_sizes(&colour, metas.len());
    if opts.absorb {
        // Small parts of leftover guards: try to share their tets among their neighbours.
        let t = Instant::now();
        let witnesses = witnesses_of(&metas);
        let mut done = absorb::Absorbed::default();
        for k in small_parts(&sizes, &metas, DISSOLVE_MAX_TETS) {
            if absorb::dissolve(&mut ed, &mut colour, &witnesses, k, &mut done)? {
                stats.dissolved_parts += 1;
            }
        }
        stats.absorbed_whole += done.whole;
        stats.absorbed_split += done.split;
        stats.inserted_vertices += done.split;
        sizes = part_sizes(&colour, metas.len());
        timings.leftovers += t.elapsed().as_secs_f64();
    }
    if opts.relabel {
        let t = Instant::now();
        relabel_small_parts(
            &mut ed,
            &mut colour,
            &metas,
            &mut stats,
            opts.interface_cuts,
        )?;
        sizes = part_sizes(&colour, metas.len());
        timings.relabel += t.elapsed().as_secs_f64();
    }
    stats.parts_before_merge = sizes.iter().filter(|&&s| s > 0).count();
    if opts.merge {
        let t = Instant::now();
        let mut positions: Vec<Point> = metas.iter().map(|m| m.position).collect();
        let merges = merge::merge_parts(&mut ed, &mut colour, &mut positions, opts.chebyshev)?;
        stats.merges = merges.len();
        for m in &merges {
            metas[m.absorbed as usize].merged_into = Some(m.kept);
            if let (merge::NewGuard::Insert(c, r), Some(v)) = (&m.guard, m.vertex) {
                stats.inserted_vertices += 1;
                let k = &mut metas[m.kept as usize];
                k.vertex = v;
                k.position = *c;
                k.origin = GuardOrigin::Merge;
                k.centre = Some((*c, CentreSource::Chebyshev, *r));
            } else {
                metas[m.kept as usize].centre = None;
            }
        }
        timings.merge = t.elapsed().as_secs_f64();
        if opts.relabel && !merges.is_empty() {
            // Merged parts have new witnesses and shapes: a second chance for the rest.
            let t = Instant::now();
            relabel_small_parts(
                &mut ed,
                &mut colour,
                &metas,
                &mut stats,
                opts.interface_cuts,
            )?;
            timings.relabel += t.elapsed().as_secs_f64();
        }
    }

    if opts.relabel && opts.cone_cells {
        let t = Instant::now();
        // A part that took a neighbour's tets has new faces: pass again while parts dissolve.
        for _ in 0..CONE_PASSES {
            let before = stats.cone_parts;
            cone_parts(&mut ed, &mut colour, &metas, &mut stats)?;
            if stats.cone_parts == before {
                break;
            }
        }
        timings.relabel += t.elapsed().as_secs_f64();
    }

    // 6. Compact parts, centres, final audit.
    let t = Instant::now();
    let sizes = part_sizes(&colour, metas.len());
    let mut new_id = vec![NONE; metas.len()];
    let mut order: Vec<usize> = Vec::new();
    for k in 0..metas.len() {
        if sizes[k] > 0 {
            new_id[k] = order.len() as u32;
            order.push(k);
        }
    }
    let part_of_tet: Vec<u32> = colour.iter().map(|&c| new_id[c as usize]).collect();
    let positions: Vec<Point> = order.iter().map(|&k| metas[k].position).collect();
    let pre = certify::audit(&ed.mesh, &ed.neighbors, &part_of_tet, &positions, None);
    let tets_of = merge::part_tets(&part_of_tet, order.len());
    let centre_list: Vec<Option<(Point, CentreSource, f64)>> = (0..order.len())
        .into_par_iter()
        .map(|p| {
            let faces = certify::boundary_faces(&ed.mesh, &ed.neighbors, &tets_of[p], |tt| {
                part_of_tet[tt as usize] == p as u32
            });
            let lp = if opts.chebyshev {
                kernel::verified_centre(&ed.mesh, &faces, &tets_of[p])
            } else {
                None
            };
            match lp {
                Some((x, r)) => Some((x, CentreSource::Chebyshev, r)),
                None if pre[p].strict => Some((positions[p], CentreSource::Guard, 0.0)),
                None => metas[order[p]].centre,
            }
        })
        .collect();
    let mut centres = Vec::with_capacity(order.len());
    for (p, c) in centre_list.iter().enumerate() {
        match c {
            Some((x, _, _)) => centres.push(*x),
            None => {
                return Err(Error::stage(
                    "decompose",
                    format!("internal: part {p} has no verified point strictly inside its kernel"),
                ))
            }
        }
    }
    let certs = certify::audit(
        &ed.mesh,
        &ed.neighbors,
        &part_of_tet,
        &positions,
        Some(&centres),
    );
    timings.centres = t.elapsed().as_secs_f64();
    if let Some(c) = certs
        .iter()
        .find(|c| !c.certified || c.centre_strict != Some(true))
    {
        return Err(Error::stage(
            "decompose",
            format!("internal: final audit failed for part {}: {c:?}", c.part),
        ));
    }
    let parts: Vec<Part> = order
        .iter()
        .enumerate()
        .map(|(p, &k)| {
            let vols: Vec<f64> = tets_of[p]
                .iter()
                .map(|&tt| {
                    let c = ed.mesh.corners(tt as usize);
                    tet_volume(c[0], c[1], c[2], c[3])
                })
                .collect();
            let (centre, source, radius) =
                centre_list[p].unwrap_or((positions[p], CentreSource::Guard, 0.0));
            Part {
                id: p as u32,
                guard_vertex: metas[k].vertex,
                guard_position: metas[k].position,
                origin: metas[k].origin,
                centre,
                centre_source: source,
                kernel_radius: radius,
                tets: tets_of[p].len(),
                volume: pairwise_sum(&vols),
                certificate: certs[p].clone(),
            }
        })
        .collect();
    let mut graph: BTreeMap<(u32, u32), (usize, f64)> = BTreeMap::new();
    for (tt, nb) in ed.neighbors.iter().enumerate() {
        let a = part_of_tet[tt];
        for i in 0..4 {
            let n = nb[i];
            if n == NONE || (n as usize) < tt {
                continue;
            }
            let b = part_of_tet[n as usize];
            if a != b {
                let f = ed.mesh.face(tt, i);
                let area = triangle_area([
                    &ed.mesh.positions[f[0] as usize],
                    &ed.mesh.positions[f[1] as usize],
                    &ed.mesh.positions[f[2] as usize],
                ]);
                let e = graph.entry((a.min(b), a.max(b))).or_insert((0, 0.0));
                e.0 += 1;
                e.1 += area;
            }
        }
    }
    let part_graph = graph
        .into_iter()
        .map(|((a, b), (faces, area))| PartEdge { a, b, faces, area })
        .collect();
    let guard_part = input_meta
        .iter()
        .map(|m| {
            let mut k = (*m)? as usize;
            let mut hops = 0;
            while let Some(j) = metas[k].merged_into {
                k = j as usize;
                hops += 1;
                if hops > metas.len() {
                    return None;
                }
            }
            let id = new_id[k];
            (id != NONE).then_some(id)
        })
        .collect();
    timings.total = t_start.elapsed().as_secs_f64();
    let parent = (0..ed.mesh.tets.len() as u32)
        .map(|t| ed.origin(t))
        .collect();
    Ok(Decomposition {
        input_vertices,
        parent,
        mesh: ed.mesh,
        part_of_tet,
        parts,
        part_graph,
        guard_part,
        leftover_rounds: rounds,
        stats,
        timings,
    })
}
