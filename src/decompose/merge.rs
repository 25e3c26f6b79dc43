//! Part merging (beyond the paper): two face-adjacent parts are merged when their union is
//! itself star-shaped with a kernel that has interior — decided exactly.
//!
//! For a candidate pair the union's outward boundary faces are collected; the union is kept
//! with one of the two guards if that guard lies strictly inside every boundary face (the
//! larger part's guard is tried first), otherwise with the Chebyshev centre of the union's
//! kernel (see [`super::kernel`]) if the exact test accepts it; that point is then inserted
//! into the mesh as the new guard vertex (strictly inside the union, so only the union's tets
//! are split). Pairs are tried smallest part first (leftover slivers first), then by more
//! shared faces, then by ids; a failed pair is not retried until one of its parts changes.
//! Every accepted union is strict by construction of the test, so certificates stay valid.
//!
//! Cost: per tried pair O(size of the union) exact tests plus one LP (as many pairs at once
//! as there are threads); O(n) to rebuild the part adjacency after each merge.

use super::certify::boundary_faces;
use super::insert::MeshEditor;
use super::run::Run;
use super::{CentreSource, GuardOrigin};
use crate::error::Result;
use crate::kernel::{strictly_inside, verified_centre};
use crate::mesh::{Point, NONE};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashSet};
use std::time::Instant;

/// What the merge decided for a pair.
pub(crate) enum NewGuard {
    /// Keep the guard of this part.
    Keep(u32),
    /// A new guard at this point (and its LP radius).
    Insert(Point, f64),
}

/// One accepted merge: `absorbed` joined `kept`.
pub(crate) struct Merge {
    pub kept: u32,
    pub absorbed: u32,
    pub guard: NewGuard,
    /// When a new guard was inserted: its vertex.
    pub vertex: Option<u32>,
}

/// The tets of each part `0..np` (ascending ids); tets with colour `NONE` are skipped.
pub(crate) fn part_tets(colour: &[u32], np: usize) -> Vec<Vec<u32>> {
    let mut tets = vec![Vec::new(); np];
    for (t, &p) in colour.iter().enumerate() {
        if p != NONE {
            tets[p as usize].push(t as u32);
        }
    }
    tets
}

/// Shared face counts of adjacent parts `(a, b)` with `a < b`.
pub(crate) fn part_pairs(neighbors: &[[u32; 4]], colour: &[u32]) -> BTreeMap<(u32, u32), usize> {
    let mut pairs = BTreeMap::new();
    for (t, nb) in neighbors.iter().enumerate() {
        let a = colour[t];
        if a == NONE {
            continue;
        }
        for &n in nb {
            if n == NONE || (n as usize) < t {
                continue;
            }
            let b = colour[n as usize];
            if b == NONE || b == a {
                continue;
            }
            *pairs.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    pairs
}

/// Merge parts greedily. `guards[p]` is the guard position of part `p`. Returns the merges
/// in the order applied; `colour` and the mesh are updated (absorbed parts become empty).
pub(crate) fn merge_parts(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    guards: &mut [Point],
    use_lp: bool,
) -> Result<Vec<Merge>> {
    let np = guards.len();
    let mut version = vec![0u32; np];
    let mut failed: HashSet<(u32, u32, u32, u32)> = HashSet::new();
    let mut merges = Vec::new();
    loop {
        let tets = part_tets(colour, np);
        let pairs = part_pairs(&ed.neighbors, colour);
        let mut cands: Vec<(usize, std::cmp::Reverse<usize>, u32, u32)> = pairs
            .iter()
            .filter(|(&(a, b), _)| {
                !failed.contains(&(a, b, version[a as usize], version[b as usize]))
            })
            .map(|(&(a, b), &f)| {
                let small = tets[a as usize].len().min(tets[b as usize].len());
                (small, std::cmp::Reverse(f), a, b)
            })
            .collect();
        cands.sort_unstable();
        // The pairs are decided in order, a few at a time in parallel (each decision depends
        // only on the pair): the first that merges wins, exactly as one by one; decisions
        // after it in its batch are dropped.
        let decide = |a: u32, b: u32| -> Option<NewGuard> {
            let (big, small) = if tets[a as usize].len() >= tets[b as usize].len() {
                (a, b)
            } else {
                (b, a)
            };
            let mut union: Vec<u32> = tets[a as usize]
                .iter()
                .chain(tets[b as usize].iter())
                .copied()
                .collect();
            union.sort_unstable();
            let col: &[u32] = colour;
            let faces = boundary_faces(&ed.mesh, &ed.neighbors, &union, |t| {
                col[t as usize] == a || col[t as usize] == b
            });
            if strictly_inside(&ed.mesh.positions, &faces, &guards[big as usize]) {
                Some(NewGuard::Keep(big))
            } else if strictly_inside(&ed.mesh.positions, &faces, &guards[small as usize]) {
                Some(NewGuard::Keep(small))
            } else if use_lp {
                verified_centre(&ed.mesh, &faces, &union).map(|(c, r)| NewGuard::Insert(c, r))
            } else {
                None
            }
        };
        let mut done = None;
        for batch in cands.chunks(rayon::current_num_threads().max(1)) {
            let decisions: Vec<Option<NewGuard>> =
                batch.par_iter().map(|&(_, _, a, b)| decide(a, b)).collect();
            for (&(_, _, a, b), decision) in batch.iter().zip(decisions) {
                match decision {
                    Some(d) => {
                        done = Some((a, b, d));
                        break;
                    }
                    None => {
                        failed.insert((a, b, version[a as usize], version[b as usize]));
                    }
                }
            }
            if done.is_some() {
                break;
            }
        }
        let Some((a, b, d)) = done else {
            break;
        };
        let (kept, absorbed) = match d {
            NewGuard::Keep(k) => (k, if k == a { b } else { a }),
            NewGuard::Insert(..) => (a.min(b), a.max(b)),
        };
        for &t in &tets[absorbed as usize] {
            colour[t as usize] = kept;
        }
        let mut vertex = None;
        if let NewGuard::Insert(c, _) = &d {
            let ins = ed.insert(c, "merged part centre")?;
            colour.resize(ed.mesh.tets.len(), NONE);
            for &(child, parent) in &ins.children {
                colour[child as usize] = colour[parent as usize];
            }
            // Children of the parent that replaced it keep its colour; appended ones copy it.
            guards[kept as usize] = *c;
            vertex = Some(ins.vertex);
        } else {
            // Keep(k): guard position unchanged.
        }
        version[kept as usize] += 1;
        version[absorbed as usize] += 1;
        merges.push(Merge {
            kept,
            absorbed,
            guard: d,
            vertex,
        });
    }
    Ok(merges)
}

/// Step 9 of [`decompose`](super::decompose()).
impl Run<'_> {
    /// Merge adjacent parts whose union is star-shaped ([`merge_parts`]); the kept part
    /// takes the new guard when one was inserted. Parts merged have new witnesses and shapes:
    /// with [`Options::relabel`](super::Options::relabel), relabelling gets a second chance.
    pub(super) fn merge(&mut self) -> Result<()> {
        let t = Instant::now();
        let mut positions: Vec<Point> = self.metas.iter().map(|m| m.position).collect();
        let merges = merge_parts(
            &mut self.ed,
            &mut self.colour,
            &mut positions,
            self.opts.chebyshev,
        )?;
        self.stats.merges = merges.len();
        for m in &merges {
            self.metas[m.absorbed as usize].merged_into = Some(m.kept);
            if let (NewGuard::Insert(c, r), Some(v)) = (&m.guard, m.vertex) {
                self.stats.inserted_vertices += 1;
                let k = &mut self.metas[m.kept as usize];
                k.vertex = v;
                k.position = *c;
                k.origin = GuardOrigin::Merge;
                k.centre = Some((*c, CentreSource::Chebyshev, *r));
            } else {
                self.metas[m.kept as usize].centre = None;
            }
        }
        self.timings.merge = t.elapsed().as_secs_f64();
        if self.opts.relabel && !merges.is_empty() {
            self.relabel_small_parts()?;
        }
        Ok(())
    }
}
