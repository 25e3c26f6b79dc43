//! The state of one [`decompose`](super::decompose()) call, threaded through its steps.
//!
//! What: [`Run`] owns the mesh being refined, the guard (provisional part) of every tet, the
//! guards with what is known of them, the growth's DAGs, the counters and the timings. Each
//! step of the module doc is a method of `Run` in the file of its step: `insert` (1),
//! `rounds` (2–4, with `recentre` and `seeds`), `certify` (5), `absorb` (6, and the start of
//! 8), `leftovers` (7), `relabel` (8), `merge` (9), `cone` (10) and `centres` (11). This
//! file holds the state and what several steps read.
//!
//! Cost: the state is O(tets + guards); the helpers here are O(tets).

use super::dependency::{self, Context};
use super::insert::MeshEditor;
use super::options::{Options, Stats, Timings};
use super::{CentreSource, GuardOrigin};
use crate::mesh::{Csr, Point, TetMesh, NONE};
use crate::progress::Progress;
use std::time::Instant;

/// A guard of the run (one per provisional part).
#[derive(Clone, Debug)]
pub(super) struct GuardMeta {
    pub vertex: u32,
    pub position: Point,
    pub origin: GuardOrigin,
    /// Part it was merged into.
    pub merged_into: Option<u32>,
    /// A verified centre (point, source, radius) when known.
    pub centre: Option<(Point, CentreSource, f64)>,
}

impl GuardMeta {
    /// A guard at mesh vertex `vertex` (`NONE`: not inserted yet), not merged, centre unknown.
    pub fn new(vertex: u32, position: Point, origin: GuardOrigin) -> GuardMeta {
        GuardMeta {
            vertex,
            position,
            origin,
            merged_into: None,
            centre: None,
        }
    }
}

/// What every step reads and changes.
pub(super) struct Run<'m> {
    /// The mesh, refined as the steps go (guards inserted, tets split, cut or re-meshed).
    pub ed: MeshEditor<'m>,
    /// Guard (index into `metas`, i.e. provisional part) of every tet of `ed.mesh`, `NONE`
    /// for a leftover tet; empty until the first growth.
    pub colour: Vec<u32>,
    /// Every guard so far: input guards first (duplicates left out), then the ones the steps
    /// add.
    pub metas: Vec<GuardMeta>,
    /// For each input guard, its entry of `metas` (that of the earlier guard at the same
    /// vertex for a duplicate).
    pub input_meta: Vec<Option<u32>>,
    /// Dependency DAG of every guard over the whole mesh, by guard (steps 2–4; empty after).
    pub graphs: Vec<dependency::Graph>,
    pub stats: Stats,
    pub timings: Timings,
    pub opts: &'m Options,
    pub progress: &'m Progress,
    /// When the run started (for [`Timings::total`]).
    pub start: Instant,
}

impl<'m> Run<'m> {
    /// A run over `mesh` (face adjacency `neighbors`) for `input_guards` guards, none inserted
    /// yet.
    pub fn new(
        mesh: &'m TetMesh,
        neighbors: Vec<[u32; 4]>,
        input_guards: usize,
        opts: &'m Options,
        progress: &'m Progress,
        start: Instant,
    ) -> Run<'m> {
        Run {
            ed: MeshEditor::new(mesh, neighbors),
            colour: Vec::new(),
            metas: Vec::new(),
            input_meta: Vec::with_capacity(input_guards),
            graphs: Vec::new(),
            stats: Stats {
                input_guards,
                ..Stats::default()
            },
            timings: Timings::default(),
            opts,
            progress,
            start,
        }
    }
}

impl Run<'_> {
    /// Tets without a part.
    pub fn left(&self) -> usize {
        self.colour.iter().filter(|&&c| c == NONE).count()
    }

    /// Tets per guard (every tet coloured).
    pub fn part_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![0usize; self.metas.len()];
        for &c in &self.colour {
            sizes[c as usize] += 1;
        }
        sizes
    }

    /// The points each part must keep strictly inside its outward faces when it takes tets:
    /// its inserted guard and, when known, its verified centre (none for merged or unplaced
    /// guards).
    pub fn witnesses(&self) -> Vec<Vec<Point>> {
        self.metas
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

    /// The parts of non-input guards with 1 to `max` tets (`sizes` per part), smallest
    /// first, ties by id.
    pub fn small_parts(&self, sizes: &[usize], max: usize) -> Vec<u32> {
        let mut small: Vec<(usize, u32)> = (0..self.metas.len())
            .filter(|&k| {
                sizes[k] > 0
                    && sizes[k] <= max
                    && !matches!(self.metas[k].origin, GuardOrigin::Input { .. })
            })
            .map(|k| (sizes[k], k as u32))
            .collect();
        small.sort_unstable();
        small.into_iter().map(|(_, k)| k).collect()
    }
}

/// The dependency rule's inputs over the current mesh of `ed`.
pub(super) fn context<'a>(ed: &'a MeshEditor, vertex_tets: Option<&'a Csr>) -> Context<'a> {
    Context {
        mesh: &ed.mesh,
        neighbors: &ed.neighbors,
        vertex_tets,
    }
}
