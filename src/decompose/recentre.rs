//! Recentring (step 3 of [`decompose`](super::decompose()), beyond the paper): a part is
//! star-shaped with respect to every point of its kernel, and a guard near the kernel's
//! boundary casts long shadows, so each grown part's guard moves to a point deep in its
//! kernel and everything regrows.
//!
//! What: the point is the kernel's Chebyshev centre or, with
//! [`Options::unblock`](super::Options::unblock), the kernel point an L1 program finds on the
//! inner side of the most *blockers* (back-facing boundary faces at the head of chains of
//! waiting tets) when that clears more of them. The caller (module `rounds`) keeps a step
//! only when fewer tets are left over.
//!
//! Guarantee: a new guard passes the exact test (strictly inside every boundary face of its
//! part and inside one of its tets); blockers are counted with exact `orient3d`.
//!
//! Cost: per part one small LP (two with `unblock`) and O(tets) exact tests, then one DAG per
//! moved guard and one growth.

use super::certify;
use super::dependency::{self, Region};
use super::grow;
use super::merge;
use super::rounds::Whole;
use super::run::Run;
use crate::geometry::predicates::{orient3d, Sign};
use crate::kernel;
use crate::mesh::{Point, TetMesh, NONE};
use rayon::prelude::*;

/// Moved guards (index, new position), their DAGs after the move (in the same order), the
/// colours of the regrowth.
pub(super) type Recentred = (Vec<(usize, Point)>, Vec<dependency::Graph>, Vec<u32>);

impl Run<'_> {
    /// One recentring step: every grown part's guard is moved into its kernel (see the module
    /// doc), the dependency DAGs of the moved guards are rebuilt and everything regrows. The
    /// centre lies far from the kernel's boundary planes and therefore reaches tets the
    /// original guard (often near a kernel boundary) could not. Returns the moved guards, the
    /// new DAGs and colours, or `None` when no guard moved or the regrowth would leave `left`
    /// or more tets over (it is given up as soon as that many are certain to stay
    /// uncoloured).
    pub(super) fn recentre(&self, whole: &Whole, left: usize) -> Option<Recentred> {
        let (ed, opts) = (&self.ed, self.opts);
        let (ctx, region) = (whole.context(ed), whole.region());
        let tets_of = merge::part_tets(&self.colour, self.metas.len());
        let moved: Vec<(usize, Point)> = tets_of
            .par_iter()
            .enumerate()
            .filter_map(|(k, tets)| {
                if tets.is_empty() {
                    return None;
                }
                let faces = certify::boundary_faces(&ed.mesh, &ed.neighbors, tets, |t| {
                    self.colour[t as usize] == k as u32
                });
                let x = if opts.unblock {
                    let bl = self.blockers(&region, k as u32, tets);
                    unblocked_centre(&ed.mesh, &faces, tets, &bl)?
                } else {
                    kernel::verified_centre(&ed.mesh, &faces, tets)?.0
                };
                (x != self.metas[k].position).then_some((k, x))
            })
            .collect();
        if moved.is_empty() {
            return None;
        }
        let rebuilt: Vec<dependency::Graph> = moved
            .par_iter()
            .map(|(_, x)| {
                let roots = ed.tets_containing(x);
                dependency::build(&ctx, &region, x, &roots, opts.rule, opts.strict)
            })
            .collect();
        let mut g2: Vec<&dependency::Graph> = self.graphs.iter().collect();
        for ((k, _), g) in moved.iter().zip(&rebuilt) {
            g2[*k] = g;
        }
        let c2 = grow::grow_below(&region, &g2, opts.priority, left)?;
        Some((moved, rebuilt, c2))
    }

    /// The *blockers* of part `k` (member tets `tets`, guard `g` at `metas[k]`, DAG
    /// `graphs[k]`): the boundary faces that are entry faces seen from `g` (back-facing, or
    /// through `g`'s plane with `strict`) of the tets `g` can never take that lie behind the
    /// part's frontier — found by walking from the part's dead neighbours (no node in the
    /// DAG) across their entry faces through dead tets, at most `tets.len()` tets. Such a face
    /// is where a chain of tets the part cannot take starts: a tet can join only after the
    /// tets across its entry faces, and one with a back-facing boundary face never can, so it
    /// costs the guard every tet whose entry faces lead to it. Sorted, deduplicated. Exact
    /// orient3d; O(visited tets).
    fn blockers(&self, region: &Region, k: u32, tets: &[u32]) -> Vec<[u32; 3]> {
        let (ed, colour, graph) = (&self.ed, &self.colour, &self.graphs[k as usize]);
        let g = &self.metas[k as usize].position;
        let strict = self.opts.strict;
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
}

/// The point a recentring step moves a part's guard to: a point strictly inside the part's
/// kernel (outward faces `faces`) and inside one of its `tets`, verified exactly — the kernel
/// point of `kernel::unblocking_point` when it clears (exactly) more of the part's
/// `blockers` (see `Run::blockers`) than the Chebyshev centre does, otherwise the Chebyshev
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
