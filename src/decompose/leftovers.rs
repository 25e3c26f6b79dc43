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
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Csr, Point, NONE};
use rayon::prelude::*;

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

fn spread<T: Copy>(items: &[T], m: usize) -> Vec<T> {
    if items.len() <= m {
        return items.to_vec();
    }
    let mut idx: Vec<usize> = (0..m).map(|i| i * items.len() / m).collect();
    idx.dedup();
    idx.into_iter().map(|i| items[i]).collect()
}

fn centroid(c: [&Point; 4]) -> Point {
    let mut p = [0.0; 3];
    for k in 0..3 {
        p[k] = (c[0][k] + c[1][k] + c[2][k] + c[3][k]) * 0.25;
    }
    p
}

/// Choose up to `max_picks` guards for one component `comp` (ascending tets; `local` maps
/// tets to positions in it). `vertex_tets` is the mesh's vertex → tets map and `on_boundary`
/// flags the vertices of the solid's boundary.
pub(crate) fn choose(
    ctx: &Context,
    vertex_tets: &Csr,
    on_boundary: &[bool],
    comp: &[u32],
    local: &[u32],
    rule: Rule,
    strict: bool,
    max_candidates: usize,
    max_picks: usize,
) -> Vec<Choice> {
    let n = comp.len();
    let mut allowed = vec![true; n];
    let mut left = n;
    let mut choices = Vec::new();
    let m = max_candidates.max(2);
    while left > 0 && choices.len() < max_picks {
        let region = Region {
            tets: comp,
            local,
            allowed: Some(&allowed),
            colour: None,
        };
        let free: Vec<u32> = (0..n as u32).filter(|&l| allowed[l as usize]).collect();
        let mut verts: Vec<u32> = free
            .iter()
            .flat_map(|&l| ctx.mesh.tets[comp[l as usize] as usize])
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
        let inner: Vec<(u32, Point)> = free
            .iter()
            .filter_map(|&l| {
                let t = comp[l as usize];
                let c = ctx.mesh.corners(t as usize);
                let p = centroid(c);
                let strictly = (0..4).all(|i| {
                    let f = ctx.mesh.face(t as usize, i);
                    orient3d(
                        &ctx.mesh.positions[f[0] as usize],
                        &ctx.mesh.positions[f[1] as usize],
                        &ctx.mesh.positions[f[2] as usize],
                        &p,
                    ) == Sign::Negative
                });
                strictly.then_some((t, p))
            })
            .collect();
        let want = m - cands.len();
        cands.extend(spread(&inner, want).into_iter().map(|(t, p)| Choice {
            point: p,
            vertex: None,
            tet: Some(t),
        }));
        if cands.is_empty() {
            // Only possible for tets so flat that no centroid is strictly inside (cannot happen
            // for positively oriented tets, whose centroid rounds inside unless degenerate in
            // floating point); claim them so the caller reports them.
            break;
        }
        let scored: Vec<(usize, Vec<u32>)> = cands
            .par_iter()
            .map(|c| {
                let g = dependency::build(ctx, &region, NONE, &c.point, rule, strict);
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
