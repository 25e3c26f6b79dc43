//! Leftovers: the face-connected components of uncoloured tets after a growth round, and the
//! choice of new guards for each of them (paper §4.2, "we collect each uncolored connected
//! component and respectively compute their guarding").
//!
//! Guarding a component is a small set cover over its *tets*: candidates are the component's
//! interior vertices (whose whole star is uncoloured and unclaimed) and the centroids of its
//! tets that lie strictly inside their tet (tested exactly); a candidate's cover is the set of
//! tets it could colour alone (its alive set under the growth rule, restricted to the
//! component: exactly what it can take). Greedy: take the candidate with the largest cover
//! (ties: lowest candidate index), claim its cover, repeat until every tet is claimed. Every
//! pick claims at least its own star, so the loop ends, and every chosen guard lies strictly
//! inside its component with its whole star uncoloured — its part always keeps that star,
//! whose kernel has interior. Covering tets (not only boundary vertices) matters here: a
//! guard that sees a component's boundary need not be able to take its tets (paper Fig. 2).
//!
//! This exact, self-contained method stands in for "visibility to the component's boundary
//! vertices + set cover" (the crate's `visibility::compute` and `guard` are not in main
//! yet); it is already correct and exact. The candidates per pick are capped
//! (`Options::leftover_candidates`, spread evenly over the component) to bound the cost.
//!
//! Cost: per pick, O(m · c) for m candidates and c tets in the component (one dependency
//! graph per candidate, evaluated in parallel).

use super::dependency::{self, Context, Region, Rule};
use super::grow;
use super::insert::MeshEditor;
use super::run::{context, GuardMeta, Run};
use super::GuardOrigin;
use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Csr, Point, NONE};
use rayon::prelude::*;
use std::time::Instant;

/// What guard picking reads: the mesh, its vertex → tets map, the solid's boundary vertices,
/// the growth rule and how many candidates to evaluate per pick.
pub(crate) struct Picker<'a> {
    pub ctx: Context<'a>,
    pub vertex_tets: &'a Csr,
    pub on_boundary: &'a [bool],
    pub rule: Rule,
    pub strict: bool,
    pub max_candidates: usize,
}

/// A chosen leftover guard.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Choice {
    pub point: Point,
    /// The existing vertex it is at, if any (otherwise it is strictly inside `tet`).
    pub vertex: Option<u32>,
    pub tet: Option<u32>,
}

/// Face-connected components of the tets with `colour == NONE`, each ascending, ordered by
/// their smallest tet.
pub(crate) fn components(neighbors: &[[u32; 4]], colour: &[u32]) -> Vec<Vec<u32>> {
    let n = colour.len();
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for s in 0..n {
        if seen[s] || colour[s] != NONE {
            continue;
        }
        seen[s] = true;
        stack.push(s as u32);
        let mut comp = Vec::new();
        while let Some(t) = stack.pop() {
            comp.push(t);
            for &nb in &neighbors[t as usize] {
                if nb != NONE && !seen[nb as usize] && colour[nb as usize] == NONE {
                    seen[nb as usize] = true;
                    stack.push(nb);
                }
            }
        }
        comp.sort_unstable();
        out.push(comp);
    }
    out
}

/// At most `m` of `items`, spread evenly (indices `i · len / m`, in order).
pub(crate) fn spread<T: Copy>(items: &[T], m: usize) -> Vec<T> {
    if items.len() <= m {
        return items.to_vec();
    }
    let mut idx: Vec<usize> = (0..m).map(|i| i * items.len() / m).collect();
    idx.dedup();
    idx.into_iter().map(|i| items[i]).collect()
}

/// A point strictly inside tet `t` (exact test): the centroid, or failing that (a very flat
/// tet whose rounded centroid lands on a face) one of a few other barycentric points.
pub(crate) fn interior_point(mesh: &crate::mesh::TetMesh, t: usize) -> Option<Point> {
    let v = mesh.tets[t];
    interior_point_of(v.map(|x| &mesh.positions[x as usize]))
}

/// [`interior_point`] for the corners of a positively oriented tet: a point `p` is strictly
/// inside when each corner replaced by `p` leaves the tet positively oriented (exact).
pub(crate) fn interior_point_of(c: [&Point; 4]) -> Option<Point> {
    let weights = [
        [0.25, 0.25, 0.25, 0.25],
        [0.4, 0.2, 0.2, 0.2],
        [0.2, 0.4, 0.2, 0.2],
        [0.2, 0.2, 0.4, 0.2],
        [0.2, 0.2, 0.2, 0.4],
    ];
    weights.iter().find_map(|w| {
        let p: Point = std::array::from_fn(|k| {
            w[0] * c[0][k] + w[1] * c[1][k] + w[2] * c[2][k] + w[3] * c[3][k]
        });
        let strictly = (0..4).all(|i| {
            let mut q = c;
            q[i] = &p;
            orient3d(q[0], q[1], q[2], q[3]) == Sign::Positive
        });
        strictly.then_some(p)
    })
}

/// Up to `m` guard candidates in the allowed tets of `region` (one component): interior
/// vertices whose whole star is allowed (at most half), then interior points of tets, both
/// spread evenly over the component.
fn candidates(pk: &Picker, region: &Region, m: usize) -> Vec<Choice> {
    let (ctx, vertex_tets, on_boundary) = (&pk.ctx, pk.vertex_tets, pk.on_boundary);
    let n = region.tets.len();
    let free: Vec<u32> = (0..n as u32)
        .filter(|&l| region.allowed.map_or(true, |a| a[l as usize]))
        .collect();
    let mut verts: Vec<u32> = free
        .iter()
        .flat_map(|&l| ctx.mesh.tets[region.tets[l as usize] as usize])
        .collect();
    verts.sort_unstable();
    verts.dedup();
    verts.retain(|&v| {
        !on_boundary[v as usize]
            && vertex_tets
                .row(v as usize)
                .iter()
                .all(|&t| region.index(t).is_some())
    });
    let mut cands: Vec<Choice> = spread(&verts, m / 2)
        .into_iter()
        .map(|v| Choice {
            point: ctx.mesh.positions[v as usize],
            vertex: Some(v),
            tet: None,
        })
        .collect();
    let want = m.saturating_sub(cands.len());
    let picked = spread(&free, want);
    for l in picked {
        let t = region.tets[l as usize];
        if let Some(p) = interior_point(ctx.mesh, t as usize) {
            cands.push(Choice {
                point: p,
                vertex: None,
                tet: Some(t),
            });
        }
    }
    cands
}

/// Tets of `star(v)` or the tet holding a candidate: its roots.
fn roots_of(c: &Choice, vertex_tets: &Csr) -> Vec<u32> {
    match (c.vertex, c.tet) {
        (Some(v), _) => vertex_tets.row(v as usize).to_vec(),
        (None, Some(t)) => vec![t],
        (None, None) => Vec::new(),
    }
}

/// New guards for a global round: candidates from every component (ascending, each with
/// up to `m` candidates, one per 32 tets, at least 2), each evaluated on the *whole* mesh (its alive set as a lone guard),
/// chosen greedily by how many still uncovered leftover tets (`colour == NONE`) they could
/// take, until no candidate adds `min_gain` tets. Ties: lowest candidate index.
pub(crate) fn choose_global(
    pk: &Picker,
    comps: &[Vec<u32>],
    local: &[u32],
    colour: &[u32],
    min_gain: usize,
) -> Vec<Choice> {
    let (ctx, vertex_tets) = (&pk.ctx, pk.vertex_tets);
    let m = pk.max_candidates;
    let cands: Vec<Choice> = comps
        .iter()
        .flat_map(|c| {
            let region = Region {
                tets: c,
                local,
                allowed: None,
            };
            // Small components need few candidates.
            let mc = (c.len() / 32).clamp(2, m.max(2));
            candidates(pk, &region, mc)
        })
        .collect();
    let n = ctx.mesh.tets.len();
    let all: Vec<u32> = (0..n as u32).collect();
    let whole = Region {
        tets: &all,
        local: &all,
        allowed: None,
    };
    // Each candidate's leftover tets (ascending).
    let covers: Vec<Vec<u32>> = cands
        .par_iter()
        .map(|c| {
            let g = dependency::build(
                ctx,
                &whole,
                &c.point,
                &roots_of(c, vertex_tets),
                pk.rule,
                pk.strict,
            );
            let mut cov: Vec<u32> = g
                .members
                .indices
                .iter()
                .copied()
                .filter(|&t| colour[t as usize] == NONE)
                .collect();
            cov.sort_unstable();
            cov
        })
        .collect();
    let mut covered = vec![false; n];
    let mut used = vec![false; cands.len()];
    let mut chosen = Vec::new();
    loop {
        let mut best: Option<(usize, usize)> = None;
        for (i, cov) in covers.iter().enumerate() {
            if used[i] {
                continue;
            }
            // A candidate whose own tet (or star) is already covered would collide with an
            // earlier pick's region; skip it.
            if roots_of(&cands[i], vertex_tets)
                .iter()
                .any(|&t| covered[t as usize])
            {
                continue;
            }
            let gain = cov.iter().filter(|&&t| !covered[t as usize]).count();
            if best.map_or(true, |(_, bg)| gain > bg) {
                best = Some((i, gain));
            }
        }
        match best {
            Some((i, gain)) if gain >= min_gain.max(1) => {
                used[i] = true;
                for &t in &covers[i] {
                    covered[t as usize] = true;
                }
                chosen.push(cands[i].clone());
            }
            _ => break,
        }
    }
    chosen
}

/// Choose up to `max_picks` guards for one component `comp` (ascending tets; `local` maps
/// tets to positions in it). `vertex_tets` is the mesh's vertex → tets map and `on_boundary`
/// flags the vertices of the solid's boundary.
pub(crate) fn choose(pk: &Picker, comp: &[u32], local: &[u32], max_picks: usize) -> Vec<Choice> {
    let (ctx, vertex_tets) = (&pk.ctx, pk.vertex_tets);
    let n = comp.len();
    let mut allowed = vec![true; n];
    let mut left = n;
    let mut choices = Vec::new();
    let m = pk.max_candidates.max(2);
    while left > 0 && choices.len() < max_picks {
        let region = Region {
            tets: comp,
            local,
            allowed: Some(&allowed),
        };
        let cands = candidates(pk, &region, m);
        if cands.is_empty() {
            // Only possible when no allowed tet has a representable interior point (extremely
            // flat tets); the caller reports the tets left.
            break;
        }
        let scored: Vec<(usize, Vec<u32>)> = cands
            .par_iter()
            .map(|c| {
                let g = dependency::build(
                    ctx,
                    &region,
                    &c.point,
                    &roots_of(c, vertex_tets),
                    pk.rule,
                    pk.strict,
                );
                let mut cover: Vec<u32> = Vec::with_capacity(g.alive_tets);
                for v in 0..g.n_nodes() {
                    cover.extend_from_slice(g.members.row(v));
                }
                (cover.len(), cover)
            })
            .collect();
        let mut best = 0usize;
        for i in 1..scored.len() {
            if scored[i].0 > scored[best].0 {
                best = i;
            }
        }
        if scored[best].0 == 0 {
            break;
        }
        for &t in &scored[best].1 {
            let l = local[t as usize];
            if l != NONE && allowed[l as usize] {
                allowed[l as usize] = false;
                left -= 1;
            }
        }
        choices.push(cands[best].clone());
    }
    choices
}

/// Step 7 of [`decompose`](super::decompose()) (with step 6 before each round), and the
/// leftover components the global rounds of step 4 read.
impl Run<'_> {
    /// Local leftover rounds: each leftover component gets its own guards (a greedy cover of
    /// its tets, inserted at once), grown inside it only and certified, until every tet has
    /// a part. Before each round, with [`Options::absorb`](super::Options::absorb), the
    /// leftover tets are offered to the parts around them. Errors after
    /// [`Options::max_rounds`](super::Options::max_rounds) rounds, or when no guard can be
    /// placed.
    pub(super) fn local_rounds(&mut self) -> Result<()> {
        let first_left = self.left();
        let bar = self.progress.stage("leftovers", first_left as u64);
        loop {
            if self.opts.absorb && self.colour.contains(&NONE) {
                self.absorb_leftovers()?;
            }
            let left = self.left();
            bar.set(first_left.saturating_sub(left) as u64);
            if left == 0 {
                break;
            }
            self.stats.local_rounds += 1;
            if self.stats.local_rounds > self.opts.max_rounds {
                return Err(Error::stage(
                    "decompose",
                    format!(
                        "{left} tets still have no part after {} leftover rounds",
                        self.opts.max_rounds
                    ),
                ));
            }
            self.local_round(left)?;
        }
        bar.finish();
        Ok(())
    }

    /// Round `stats.local_rounds` of [`Run::local_rounds`], with `left` tets without a part.
    fn local_round(&mut self, left: usize) -> Result<()> {
        let round = self.stats.local_rounds;
        let t = Instant::now();
        let choices = self.choose_leftover_guards(1, usize::MAX);
        let first_new = self.metas.len();
        for ch in &choices {
            let vertex = ch.vertex.unwrap_or(NONE);
            let origin = GuardOrigin::Leftover {
                round: round as u32,
            };
            self.metas.push(GuardMeta::new(vertex, ch.point, origin));
            self.insert_guard(self.metas.len() - 1)?;
        }
        self.stats.leftover_guards += self.metas.len() - first_new;
        if self.metas.len() == first_new {
            return Err(Error::stage(
                "decompose",
                format!("no leftover guard could be placed for {left} tets in round {round}"),
            ));
        }
        let vt = self.ed.mesh.vertex_tets();
        let regions = self.regions_of(first_new, &vt)?;
        self.timings.leftovers += t.elapsed().as_secs_f64();
        let vt = (self.opts.rule != Rule::Face).then_some(&vt);
        let (td, tg) = self.grow_regions(vt, &regions);
        self.timings.dependency += td;
        self.timings.grow += tg;
        let ids: Vec<u32> = (first_new as u32..self.metas.len() as u32).collect();
        self.certify_and_repair(&ids);
        Ok(())
    }

    /// The leftover components (after the new guards' splits) that hold a guard
    /// `first_new..`, in [`components`] order, and the guards of each (`vt`: the vertex →
    /// tets map of the current mesh).
    fn regions_of(&self, first_new: usize, vt: &Csr) -> Result<Regions> {
        let comps = components(&self.ed.neighbors, &self.colour);
        let mut comp_of = vec![NONE; self.ed.mesh.tets.len()];
        for (ci, c) in comps.iter().enumerate() {
            for &tt in c {
                comp_of[tt as usize] = ci as u32;
            }
        }
        let mut guards_of: Vec<Vec<u32>> = vec![Vec::new(); comps.len()];
        for k in first_new..self.metas.len() {
            let star = vt.row(self.metas[k].vertex as usize);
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
        Ok(Regions {
            tets: keep.iter().map(|&i| comps[i].clone()).collect(),
            guards: keep.iter().map(|&i| guards_of[i].clone()).collect(),
        })
    }

    /// Grow the guards of every region over its tets, all regions in parallel, starting from
    /// the guards' one-rings; write the winners into `colour`. `vertex_tets` is needed by
    /// the vertex rules only. Returns (dependency, grow) seconds.
    fn grow_regions(&mut self, vertex_tets: Option<&Csr>, regions: &Regions) -> (f64, f64) {
        let (ed, opts) = (&self.ed, self.opts);
        let (guards, regions) = (&regions.guards, &regions.tets);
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
                        let g = &self.metas[k as usize].position;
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
                    self.colour[r[i] as usize] = gs[c as usize];
                }
            }
        }
        (t_dep, t1.elapsed().as_secs_f64())
    }

    /// `f` applied to a guard picker over the mesh, the leftover components of `colour` with
    /// at least `min_tets` tets (ascending tets, in [`components`] order), and each tet's
    /// position in its component (`NONE` outside them).
    pub(super) fn with_leftovers<R>(
        &self,
        min_tets: usize,
        f: impl FnOnce(&Picker, &[Vec<u32>], &[u32]) -> R,
    ) -> R {
        let ed = &self.ed;
        let vt = ed.mesh.vertex_tets();
        let on_boundary = boundary_vertex_flags(ed);
        let comps: Vec<Vec<u32>> = components(&ed.neighbors, &self.colour)
            .into_iter()
            .filter(|c| c.len() >= min_tets)
            .collect();
        let mut local = vec![NONE; ed.mesh.tets.len()];
        for c in &comps {
            for (i, &t) in c.iter().enumerate() {
                local[t as usize] = i as u32;
            }
        }
        let picker = Picker {
            ctx: context(ed, Some(&vt)),
            vertex_tets: &vt,
            on_boundary: &on_boundary,
            rule: self.opts.rule,
            strict: self.opts.strict,
            max_candidates: self.opts.leftover_candidates,
        };
        f(&picker, &comps, &local)
    }

    /// Leftover components (at least `min_tets` tets) and, for each, a greedy cover of its
    /// tets by guards inside it (at most `max_picks`). Choices are in component order.
    fn choose_leftover_guards(&self, min_tets: usize, max_picks: usize) -> Vec<Choice> {
        self.with_leftovers(min_tets, |picker, comps, local| {
            let choices: Vec<Vec<Choice>> = comps
                .par_iter()
                .map(|c| choose(picker, c, local, max_picks))
                .collect();
            choices.into_iter().flatten().collect()
        })
    }
}

/// The regions of a local round: `tets[r]` (ascending) and the guards grown there,
/// `guards[r]` (indices into `metas`).
struct Regions {
    tets: Vec<Vec<u32>>,
    guards: Vec<Vec<u32>>,
}

/// Which vertices of `ed`'s mesh lie on the solid's boundary.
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
