//! Dissolving a part by re-meshing it as a cone from a point of its kernel (beyond the
//! paper).
//!
//! A part that absorption, relabelling and interface cuts (modules `absorb`, `relabel`)
//! could not share among its neighbours is often held by its tets: some face between two
//! of them separates no pair of neighbours' witnesses. [`dissolve_by_cone`] replaces the
//! part's tets by the cone from an apex `c` strictly inside its kernel over its boundary faces
//! (one tet per face, [`MeshEditor::cone`]) and runs the relabelling again. Each cone tet sits
//! on one boundary face, so the part across it can take the tet, or a neighbour whose
//! witnesses are strictly inside the face; every face between two cone tets passes through
//! `c` and one base edge, so whether it separates two neighbours depends on `c` alone, not on
//! a staircase of input faces. The apex is first the part's verified Chebyshev centre; when
//! that fails, a small mixed program ([`separating_apex`]) looks for an apex and labelling
//! together. The re-mesh is undone unless the part dissolves.
//!
//! Guarantees: the solid is unchanged as a point set, and other parts change only by the
//! relabelling of a window around the part; every cone tet is
//! positive by exact `orient3d` (the apex is verified strictly inside every boundary face);
//! the labelling is the one of `relabel::dissolve`, re-verified exactly face by face, so every
//! part keeps its witnesses strictly inside its outward faces (the final audit re-checks
//! all). Cone tets have no single input tet (origin [`NONE`]); parts whose tets carry
//! different input labels are left alone. Deterministic: parts are visited in the caller's
//! order, HiGHS is seeded and limited by nodes.
//!
//! Cost: per part with at most `MAX_SEARCH_COLUMNS / 2` boundary faces (larger ones are
//! skipped) a Chebyshev LP over them, up to two copies of the mesh (to
//! undo), O(b log b) per cone over `b` faces, up to two relabelling attempts and, for at most
//! [`MAX_CONE_TETS`] cone tets, one mixed program with `3 + 1 + b·l` columns (`l` neighbours)
//! and O(b · l · w) rows (`w` witnesses per neighbour).

use super::absorb;
use super::certify;
use super::insert::MeshEditor;
use super::relabel;
use super::run::Run;
use crate::error::Result;
use crate::kernel;
use crate::math::{cross, dot, normalize, sub, TET_FACES};
use crate::mesh::{Point, NONE};
use highs::{HighsModelStatus, RowProblem, Sense};
use std::collections::HashMap;
use std::time::Instant;

/// What [`dissolve_by_cone`] did when it dissolved a part.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ConeDissolve {
    /// Tets of the part before the re-mesh, and cone tets replacing them.
    pub tets_before: usize,
    pub cone_tets: usize,
}

/// Re-mesh part `part` as a cone and try to dissolve it among its neighbours (see the module
/// doc): first from its kernel centre, then from the apex that best separates the labels its
/// cone tets would naturally take ([`separating_apex`]). On success `colour` (one entry per
/// tet, resized with the mesh) is updated; otherwise the editor and `colour` are as before and
/// `None` is returned.
pub(crate) fn dissolve_by_cone(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    witnesses: &[Vec<Point>],
    part: u32,
) -> Result<Option<ConeDissolve>> {
    let members: Vec<u32> = (0..colour.len() as u32)
        .filter(|&t| colour[t as usize] == part)
        .collect();
    if members.is_empty() {
        return Ok(None);
    }
    if let Some(l) = &ed.mesh.labels {
        let first = l[members[0] as usize];
        if members.iter().any(|&t| l[t as usize] != first) {
            return Ok(None);
        }
    }
    let faces = certify::boundary_faces(&ed.mesh, &ed.neighbors, &members, |t| {
        colour[t as usize] == part
    });
    // One cone tet per face, each with at least two labels: past this no window is searched.
    if 2 * faces.len() > relabel::MAX_SEARCH_COLUMNS {
        return Ok(None);
    }
    let Some((centre, _)) = kernel::verified_centre(&ed.mesh, &faces, &members) else {
        return Ok(None);
    };
    let saved = ed.snapshot();
    let saved_colour = colour.clone();
    let mut apex = Some(centre);
    for attempt in 0..2 {
        let Some(c) = apex.take() else { break };
        if attempt > 0 && !kernel::verified(&ed.mesh, &faces, &members, &c) {
            break;
        }
        let Some(cone) = ed.cone(&members, &c) else {
            break;
        };
        colour.resize(ed.mesh.tets.len(), NONE);
        for &t in &members {
            colour[t as usize] = NONE;
        }
        for &t in &cone {
            colour[t as usize] = part;
        }
        if relabel::dissolve(ed, colour, witnesses, part)?.is_some() {
            return Ok(Some(ConeDissolve {
                tets_before: members.len(),
                cone_tets: cone.len(),
            }));
        }
        if attempt == 0 {
            apex = separating_apex(ed, colour, witnesses, &cone, &c, &faces);
        }
        ed.restore(saved.clone());
        colour.clone_from(&saved_colour);
    }
    Ok(None)
}

/// Cone tets beyond which [`separating_apex`] does not try (its program grows with them).
const MAX_CONE_TETS: usize = 192;
/// Branch-and-bound nodes of the apex program (a work limit: deterministic).
const MAX_NODES: i32 = 500;
/// The program's big M, in the part's unit frame: the distance of an apex in the frame's box
/// to any plane through a part vertex is below it.
const BIG_M: f64 = 8.0;

/// The apex for a second cone, and a labelling with it, from one mixed program (HiGHS): a
/// 0/1 column `x[k, p]` per cone tet `k` (of the cone from `apex`) and neighbour `p` whose
/// witnesses are strictly inside the tet's base face (or that lies across it), `Σ_p x[k, p] =
/// 1`; the apex `y` (3 columns, in the part's unit frame) and a margin `t`, maximised; `y`
/// at distance `t` inside every face of the part's kernel (`faces`); and for each face between
/// two cone tets `k, m` through the apex and their common base edge, each label `p` of `k`
/// and witness `w` of `p`: when `x[k, p] = 1` and `x[m, p] = 0`, `w` at distance `t` on `k`'s
/// side of that plane (linear in `y` for a fixed edge and witness; big-M rows otherwise).
/// A proposal: `None` when the program finds no positive margin, and the caller re-verifies
/// the apex exactly and the relabelling re-verifies every face.
fn separating_apex(
    ed: &MeshEditor,
    colour: &[u32],
    witnesses: &[Vec<Point>],
    cone: &[u32],
    apex: &Point,
    faces: &[[u32; 3]],
) -> Option<Point> {
    if cone.len() > MAX_CONE_TETS {
        return None;
    }
    let w = |q: u32| witnesses.get(q as usize).map_or(&[][..], |w| &w[..]);
    let pos = &ed.mesh.positions;
    let base = |s: u32| -> usize {
        let v = ed.mesh.tets[s as usize];
        (0..4).find(|&i| pos[v[i] as usize] == *apex).unwrap_or(0)
    };
    let slot: HashMap<u32, usize> = cone.iter().enumerate().map(|(k, &s)| (s, k)).collect();
    // Labels: the neighbours across the base faces that have witnesses.
    let mut labels: Vec<u32> = cone
        .iter()
        .map(|&s| ed.neighbors[s as usize][base(s)])
        .filter(|&n| n != NONE)
        .map(|n| colour[n as usize])
        .filter(|&q| q != NONE && !w(q).is_empty())
        .collect();
    labels.sort_unstable();
    labels.dedup();
    if labels.len() < 2 {
        return None;
    }
    let fr = kernel::Frame::of(&ed.mesh, faces)?;
    let mut pb = RowProblem::default();
    let y: Vec<highs::Col> = (0..3).map(|_| pb.add_column(0.0, -2.0..=2.0)).collect();
    let t = pb.add_column(1.0, 0.0..=1.0);
    let mut col: Vec<Vec<Option<highs::Col>>> = vec![vec![None; labels.len()]; cone.len()];
    for (k, &s) in cone.iter().enumerate() {
        let i = base(s);
        let n = ed.neighbors[s as usize][i];
        let across = if n == NONE { NONE } else { colour[n as usize] };
        for (l, &p) in labels.iter().enumerate() {
            if p == across || absorb::face_ok(ed, s as usize, i, w(p)) {
                col[k][l] = Some(pb.add_integer_column(0.0, 0.0..=1.0));
            }
        }
        let row: Vec<_> = col[k].iter().flatten().map(|&c| (c, 1.0)).collect();
        if row.is_empty() {
            return None;
        }
        pb.add_row(1.0..=1.0, row);
    }
    for (u, b) in fr.rows(&ed.mesh, faces) {
        pb.add_row(..=b, [(y[0], u[0]), (y[1], u[1]), (y[2], u[2]), (t, 1.0)]);
    }
    let y0 = fr.local(apex);
    for (k, &s) in cone.iter().enumerate() {
        let vs = ed.mesh.tets[s as usize];
        let i = base(s);
        for j in (0..4).filter(|&j| j != i) {
            let u = ed.neighbors[s as usize][j];
            let Some(&m) = slot.get(&u) else { continue };
            // The face between s and u: the apex and the base edge (e0, e1); `opp` is the
            // vertex of s off it.
            let f = TET_FACES[j];
            let mut e = f.iter().map(|&x| vs[x]).filter(|&v| v != vs[i]);
            let (Some(e0), Some(e1)) = (e.next(), e.next()) else {
                return None;
            };
            let (e0, e1) = (fr.local(&pos[e0 as usize]), fr.local(&pos[e1 as usize]));
            let d = sub(&e1, &e0);
            let opp = fr.local(&pos[vs[j] as usize]);
            // sigma * (y - e0) . m(x) > 0 puts x on s's side of the plane (e0, e1, y).
            let sigma = dot(&sub(&y0, &e0), &cross(&sub(&opp, &e0), &d)).signum();
            for (l, &p) in labels.iter().enumerate() {
                let Some(xk) = col[k][l] else { continue };
                for x in w(p) {
                    let mh = normalize(&cross(&sub(&fr.local(x), &e0), &d))?;
                    let a = [sigma * mh[0], sigma * mh[1], sigma * mh[2]];
                    // a . y - t - M x[k,p] + M x[m,p] >= a . e0 - M
                    let mut row = vec![
                        (y[0], a[0]),
                        (y[1], a[1]),
                        (y[2], a[2]),
                        (t, -1.0),
                        (xk, -BIG_M),
                    ];
                    if let Some(xm) = col[m][l] {
                        row.push((xm, BIG_M));
                    }
                    pb.add_row(dot(&a, &e0) - BIG_M.., row);
                }
            }
        }
    }
    let solved = crate::lp::solve_rows(&pb, Sense::Maximise, |model| {
        model.try_set_option("random_seed", 0).ok()?;
        model.try_set_option("mip_max_nodes", MAX_NODES).ok()?;
        Some(())
    })?;
    match solved.status() {
        HighsModelStatus::Optimal
        | HighsModelStatus::ReachedIterationLimit
        | HighsModelStatus::ReachedSolutionLimit => {}
        _ => return None,
    }
    let cols = solved.get_solution().columns().to_vec();
    if cols.len() < 4 || cols[3].is_nan() || cols[3] <= 1e-9 {
        return None;
    }
    let c = fr.unscaled(&cols[..3]);
    c.iter().all(|v| v.is_finite()).then_some(c)
}

/// Passes of [`Run::cone_pass`] at most (each after one that dissolved a part).
const CONE_PASSES: usize = 4;

/// Step 10 of [`decompose`](super::decompose()).
impl Run<'_> {
    /// Cone passes while parts dissolve: a part that took a neighbour's tets has new faces.
    pub(super) fn cone_cells(&mut self) -> Result<()> {
        let t = Instant::now();
        for _ in 0..CONE_PASSES {
            let before = self.stats.cone_parts;
            self.cone_pass()?;
            if self.stats.cone_parts == before {
                break;
            }
        }
        self.timings.relabel += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Re-mesh every part (of any guard), smallest first, as a cone, and share it among its
    /// neighbours when it can be ([`dissolve_by_cone`]; parts too large for a labelling
    /// window are skipped there); then drop the tet slots the re-meshes freed.
    fn cone_pass(&mut self) -> Result<()> {
        let sizes = self.part_sizes();
        let mut offered: Vec<(usize, u32)> = (0..self.metas.len())
            .filter(|&k| sizes[k] > 0)
            .map(|k| (sizes[k], k as u32))
            .collect();
        offered.sort_unstable();
        let witnesses = self.witnesses();
        for (_, k) in offered {
            if let Some(d) = dissolve_by_cone(&mut self.ed, &mut self.colour, &witnesses, k)? {
                self.stats.cone_parts += 1;
                self.stats.cone_input_tets += d.tets_before;
                self.stats.cone_tets += d.cone_tets;
            }
        }
        self.ed.compact(&mut self.colour);
        Ok(())
    }
}
