//! Star decomposition of a tet mesh with a certificate for every part (paper §4).
//!
//! Guarding is not decomposing: `n` guards that see the whole boundary need not give `n`
//! star-shaped parts (paper Fig. 2). [`decompose`] splits the tets into face-connected parts,
//! each star-shaped w.r.t. its own guard, and proves it. It runs these steps in order, each a
//! method of the run state (`run::Run`: mesh editor, colour per tet, guards, DAGs, counters)
//! in the module its step names (`rounds` runs steps 2–4):
//!
//! 0. **Shadow cuts** (opt-in, [`Options::shadow_cut`]; modules `shadow`, `cut`): cut the
//!    tets along the shadow planes of each guard first, within [`Options::max_tet_growth`].
//! 1. **Insert** every guard as a mesh vertex (exact location; split 1→4, 2→6 or k→2k, or
//!    reuse a coincident vertex; module `insert`). Guards must be strictly inside the solid.
//! 2. **Dependency** (paper §4.1; module `dependency`): per guard, in parallel, the DAG of
//!    "tet `t` may join only after its predecessors" ([`Rule`]: the face-based rule that makes
//!    every part star-shaped *by construction*, the paper's vertex one-ring rule `T̃`, or
//!    both), cycles contracted, and the cost `f(g, n)` on a spanning forest. **Seeding by
//!    cover** (opt-in, [`Options::seed_candidates`]; module `seeds`): start instead from the
//!    fewest candidates whose *reaches* (what each could take alone) cover the tets, an exact
//!    set cover whose size bounds the parts from below.
//! 3. **Grow** (paper §4.2; module `grow`): pre-merge one-rings, then exclusive nodes, then by
//!    [`Priority`]. **Recentre** (module `recentre`): each guard moves into its part's kernel
//!    (the Chebyshev centre, or with [`Options::unblock`] the kernel point that clears the
//!    most back-facing boundary faces blocking it), exactly verified, and all parts regrow,
//!    kept while fewer tets are left over ([`Options::recentre_rounds`],
//!    [`Options::recentre_later_rounds`]).
//! 4. **Global rounds** (module `rounds`, which runs steps 2–4): the tets no guard could take
//!    form leftover components; new guards are chosen inside them (a greedy cover by what
//!    each candidate could take in the whole mesh; module `leftovers`) and everything regrows
//!    from the enlarged guard set. The guards that won a part are then inserted.
//! 5. **Certify** every part exactly ([`certify()`]); a part that fails, or has no point
//!    strictly inside its kernel, is reduced to its largest subset closed under the strict
//!    face rule and the removed tets return to the leftovers.
//! 6. **Absorb** (module `absorb`): every leftover tet is offered to the parts around it,
//!    whole or split 1 → 4 at an LP-chosen point, accepted only when every new outward face
//!    keeps the part's witnesses strictly inside (exact).
//! 7. **Local leftover rounds** (the paper's iteration; module `leftovers`): each remaining
//!    leftover component gets its own guard(s), grown inside it only and certified (step 5),
//!    with step 6 before each round, until every tet has a part.
//! 8. **Dissolve parts**: small parts of non-input guards are offered to their neighbours by
//!    absorption, then by *relabelling* a window of their neighbours' tets (module `relabel`:
//!    a labelling search, every interface face separating the two witnesses, exactly
//!    verified); failing that, after *interface cuts* along planes that separate the
//!    neighbours' witnesses (kept only when the part then dissolves; off with
//!    [`Options::interface_cuts`] = false, CLI `--keep-mesh`). Then every other part, of any
//!    guard and size, smallest first, is offered to relabelling alone.
//! 9. **Merge** (optional; module `merge`): adjacent parts whose union is still star-shaped
//!    with a kernel that has interior are merged (exact test; the new guard is an old guard or
//!    the union's Chebyshev centre, inserted); relabelling then runs again.
//! 10. **Cone cells** (module `cone`): each part still left (of any guard, smallest first) is
//!     re-meshed as the cone from a point of its kernel over its boundary faces and relabelled
//!     again (a window of its neighbours' tets may change hands), in passes while parts
//!     dissolve; kept only when the part dissolves (off with [`Options::cone_cells`] = false,
//!     CLI `--keep-mesh`). Its tets have no single input tet ([`Decomposition::parent`]
//!     [`NONE`]).
//! 11. **Centres** (module `centres`): the Chebyshev centre of each part's kernel (LP, HiGHS),
//!     accepted only when strictly inside every boundary face and inside the part (exact);
//!     otherwise the guard when it is strict. The ball map needs such a point. Then the final
//!     audit.
//!
//! Guarantees: every tet has exactly one part; every part is face-connected, certified
//! star-shaped w.r.t. its guard, and has a centre strictly inside its kernel — all checked by
//! a final exact audit (a failure is an error, never a silently wrong result). Each output
//! tet records its input tet ([`Decomposition::parent`]; [`NONE`] for cone cells).
//! Deterministic: parallel stages combine results in a fixed order; ties break by index; the
//! result is the same for any thread count.
//!
//! What limits the part count: a guard can only take a tet if every tet on the way from the
//! guard (across its entry faces) is in its part too, and that closure fans out wider than
//! the guard's rays; a tet that straddles a shadow surface costs the guard what lies behind
//! it. `benches/decompose.rs` and `benches/cut.rs` measure part counts per input and option.
//!
//! Cost: per guard O(a) exact tests and graph work for its `a` reachable tets (face rule),
//! O(N log N) for the priority queue over all N (guard, tet) options, one small LP per
//! part and per merge attempt; see each submodule.

mod absorb;
mod centres;
pub mod certify;
mod cone;
pub mod cut;
mod dependency;
mod grow;
mod insert;
mod leftovers;
mod merge;
mod options;
mod recentre;
mod relabel;
mod rounds;
mod run;
mod seeds;
pub mod shadow;

pub use certify::{certify, certify_with_centres, Certificate};
pub use dependency::Rule;
pub use grow::Priority;
pub use options::{Options, Stats, Timings};

use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{validate, Point, TetMesh, NONE};
use crate::progress::Progress;
use dependency::{Context, Region};
use rayon::prelude::*;
use run::Run;
use serde::{Deserialize, Serialize};
use std::time::Instant;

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
    let start = Instant::now();
    check_input(mesh)?;
    let adj = mesh.adjacency()?;
    // 0. The run works on the cut mesh when there is one.
    let (cuts, neighbors) = if opts.shadow_cut && !guards.is_empty() {
        let (cuts, neighbors) = shadow::GuardCuts::new(mesh, adj, guards, opts, progress);
        (Some(cuts), neighbors)
    } else {
        (None, adj.neighbors)
    };
    let base = cuts.as_ref().map_or(mesh, |c| &c.mesh);
    let mut run = Run::new(base, neighbors, guards.len(), opts, progress, start);
    if let Some(c) = &cuts {
        run.record_shadow_cuts(c);
    }
    run.insert_input_guards(guards)?; // 1
    run.grow_globally()?; // 2–4
    let winners = run.insert_winners()?;
    run.certify_and_repair(&winners); // 5
    run.local_rounds()?; // 6–7
    if opts.absorb {
        run.dissolve_small_parts()?; // 8
    }
    if opts.relabel {
        run.relabel_small_parts()?;
    }
    run.stats.parts_before_merge = run.part_sizes().iter().filter(|&&s| s > 0).count();
    if opts.merge {
        run.merge()?; // 9
    }
    if opts.relabel && opts.cone_cells {
        run.cone_cells()?; // 10
    }
    let mut d = run.finish()?; // 11
    if let Some(c) = cuts {
        for p in d.parent.iter_mut() {
            if *p != NONE {
                *p = c.parent[*p as usize];
            }
        }
        d.input_vertices = mesh.positions.len();
    }
    Ok(d)
}

/// The input [`decompose`] needs: valid indices, at least one tet, finite coordinates, every
/// tet positively oriented (exact `orient3d`).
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
