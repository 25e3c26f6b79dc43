//! The options of [`decompose`](super::decompose) and the counters and timings it reports.
//!
//! What: [`Options`] (every step's switches and budgets, with the defaults of the paper's
//! variant plus the repairs that lower the part count), [`Stats`] (what each step did;
//! `result.json` records them) and [`Timings`] (seconds per step; `timings.json`). Plain
//! serde data.

use super::dependency::Rule;
use super::grow::Priority;
use serde::{Deserialize, Serialize};

/// Options of [`decompose`](super::decompose()).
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
    /// tets each record their input tet ([`Decomposition::parent`](super::Decomposition::parent)).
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
