//! Dissolving a small part by redrawing the interfaces around it (beyond the paper).
//!
//! After absorption, most remaining small parts are pockets at a junction of two or three
//! large parts' interfaces: every neighbour has a witness behind some face of the pocket, so
//! no neighbour can take the pocket's tets as they are (module `absorb`). But the neighbours'
//! interfaces near the pocket are staircases that could run differently: [`dissolve`] lets
//! the tets of a *window* (the pocket and a few face rings of its neighbours' tets around it)
//! change hands among those neighbours, and looks for a labelling in which the pocket is gone
//! and every part keeps its witnesses strictly inside its outward faces.
//!
//! The labelling problem: each window tet takes one label among the parts in the window (the
//! pocket's own excluded); a label is *not allowed* for a tet when a face of it on the solid's
//! boundary, or shared with a tet that keeps its label `q ≠ p`, would not separate the
//! witnesses (each strictly on its own side, or `p`'s strictly inside a boundary face); two
//! window tets sharing a face may take different labels only if that face separates them. It
//! is solved in three steps, all on the same exact separation tests:
//! 1. arc consistency over the window faces ([`arc_consistent`]) drops every label that no
//!    labelling can give a tet, which proves most infeasible windows infeasible by itself;
//! 2. a depth-first search that maintains arc consistency ([`search`]: the tet with the
//!    fewest labels first, its current label first) finds a labelling or proves there is
//!    none, within [`SEARCH_BUDGET`] choices;
//! 3. only when the search gives up, a 0/1 program (below) on the tets with more than one
//!    label left.
//!
//! The program (HiGHS MIP): a column `x[t, p]` per window tet `t` and label `p` among the parts
//! in the window (the pocket's own excluded); `Σ_p x[t, p] = 1`; a column is fixed to 0 when a
//! face of `t` on the solid's boundary, or shared with a tet that keeps its label `q ≠ p`, would
//! not separate the witnesses of `p` and `q` (each strictly on its own side, or `p`'s strictly
//! inside a boundary face); for two window tets `t, u` sharing a face and each label `a` of
//! `t`, `x[t, a] + Σ_b x[u, b] ≤ 1` over the labels `b ≠ a` that face does not separate from
//! `a` (and the same from `u`'s side: the pairwise exclusions, aggregated, since `u` holds one
//! label). HiGHS runs without presolve (after arc consistency it finds little). The objective
//! counts tets that change label (fewer changes are preferred, but the first feasible
//! labelling is taken). Every separation test is an exact `orient3d` sign on every witness;
//! the search and the solver only search. Its answer is rounded and then *re-verified* exactly, face by face, and
//! every part whose tets changed must still be face-connected; otherwise nothing changes.
//! Windows grow ([`RINGS`]) until one works, the largest fails, or the window would exceed
//! [`MAX_SEARCH_COLUMNS`] tets × labels; past [`MAX_COLUMNS`] the search decides alone (no
//! MIP).
//!
//! **Interface cuts** ([`dissolve_with_cuts`]; `Options::interface_cuts`, on by default): when
//! no labelling exists, the pocket and [`CUT_RINGS`] face rings around it are cut
//! ([`MeshEditor::cut`], conforming edge splits) along a plane strictly separating the
//! witnesses of each pair of its neighbours, and the search runs again on the pieces: a face
//! on such a plane separates that pair by construction, where a staircase of the input's faces
//! may not. The cut is undone unless the pocket then dissolves, so the mesh grows only where a
//! part goes away. It seldom decides (see `benches/RESULTS.md`): the pockets that stay on
//! cheburashka.msh have every boundary face seen by some neighbour, so what holds them is the
//! neighbours' faces inside the solid, and one plane per pair of neighbours does not free them.
//!
//! Guarantees: [`dissolve`] does not touch the mesh (no vertex is added, no tet split); an
//! interface cut changes it only by conforming edge splits, every new tet positive; each part keeps its
//! witnesses (guard and verified centre) strictly inside every outward face, so a part that
//! was certified and strict stays so (the final audit re-checks every part). Deterministic:
//! the window, columns and rows are built in index order, HiGHS is seeded and limited by
//! nodes and by the first feasible labelling, never by time (the horse decomposition is
//! byte-identical with 1 and 2 threads).
//!
//! Medium parts (hundreds to thousands of tets, from the global rounds) seldom dissolve this
//! way, hence the size limits of the callers.
//!
//! Cost: per attempt O(w · l) exact tests for a window of `w` tets and `l` labels, arc
//! consistency in O(w · l²), a search of at most [`SEARCH_BUDGET`] choices (each O(w) to pick
//! a tet, plus propagation) on at most [`MAX_SEARCH_COLUMNS`] tets × labels, only if it
//! gives up one MIP with at most [`MAX_COLUMNS`] columns, and a connectivity check that searches outwards from the window only until the
//! changed parts' tets near it are joined; milliseconds per small part. An interface cut adds
//! a copy of the mesh (to undo it) and O(r) splits for the `r` tets of its region per plane.

use super::absorb::face_ok;
use super::cut::Plane;
use super::insert::MeshEditor;
use super::run::Run;
use crate::error::{Error, Result};
use crate::geometry::predicates::Sign;
use crate::math::{cross, dot, sub};
use crate::mesh::{Point, NONE};
use highs::{HighsModelStatus, RowProblem, Sense};
use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
use std::time::Instant;

/// Window sizes tried in turn: face rings of neighbour tets around the part.
pub(crate) const RINGS: [usize; 3] = [4, 8, 12];
/// Largest program handed to the MIP: window tets × labels (beyond it a feasible labelling
/// can take HiGHS seconds to find).
pub(crate) const MAX_COLUMNS: usize = 8_000;
/// Largest window (tets × labels) the labelling search takes on alone, without the MIP
/// behind it: arc consistency and a budgeted search stay linear in the window.
pub(crate) const MAX_SEARCH_COLUMNS: usize = 60_000;
/// Choices the labelling search may try before the MIP takes over (a work limit, so the
/// answer is deterministic).
const SEARCH_BUDGET: usize = 20_000;
/// Branch-and-bound node limit per MIP (a work limit, so the answer is deterministic).
const MAX_NODES: i32 = 2_000;

/// Whether every witness in `w` is strictly on the inner side of face `i` of tet `t`
/// (`false` for an empty list: nothing can be verified).
fn sees(ed: &MeshEditor, t: usize, i: usize, w: &[Point]) -> bool {
    !w.is_empty() && face_ok(ed, t, i, w)
}

/// The witnesses of part `p` (none for a part without a list).
fn witnesses_for(witnesses: &[Vec<Point>], p: u32) -> &[Point] {
    witnesses.get(p as usize).map_or(&[][..], |w| &w[..])
}

/// Index of `t` among the neighbours of `u`.
fn slot_of(ed: &MeshEditor, u: usize, t: usize) -> usize {
    ed.neighbors[u]
        .iter()
        .position(|&x| x as usize == t)
        .unwrap_or(0)
}

/// Try to dissolve part `part` by relabelling a window around it among its neighbours (see
/// the module doc). On success `colour` is updated and the number of tets that changed label
/// is returned; otherwise `colour` is unchanged and `None` is returned.
pub(crate) fn dissolve(
    ed: &MeshEditor,
    colour: &mut [u32],
    witnesses: &[Vec<Point>],
    part: u32,
) -> Result<Option<usize>> {
    dissolve_within(ed, colour, witnesses, part, Some(SEARCH_BUDGET))
}

/// Face rings of movable tets around the part that interface cuts refine.
pub(crate) const CUT_RINGS: usize = 2;

/// What [`dissolve_with_cuts`] did when it dissolved a part.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CutDissolve {
    /// Tets whose label changed.
    pub changed: usize,
    /// Separating planes cut, and the edge splits they made.
    pub planes: usize,
    pub splits: usize,
}

/// A plane strictly separating the witnesses `wp` (on its negative side) from `wq` (positive),
/// exactly checked: the bisector of their means, on rounded points; `None` if it fails.
fn separating_plane(wp: &[Point], wq: &[Point]) -> Option<Plane> {
    if wp.is_empty() || wq.is_empty() {
        return None;
    }
    let mean = |w: &[Point]| -> Point {
        std::array::from_fn(|k| w.iter().map(|p| p[k]).sum::<f64>() / w.len() as f64)
    };
    let (cp, cq) = (mean(wp), mean(wq));
    let n = sub(&cq, &cp);
    let m: Point = std::array::from_fn(|k| 0.5 * (cp[k] + cq[k]));
    let k = (0..3).min_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))?;
    let mut e = [0.0; 3];
    e[k] = 1.0;
    let u = cross(&n, &e);
    let v = cross(&n, &u);
    let norm = |x: &Point| dot(x, x).sqrt();
    let (lu, lv, ln) = (norm(&u), norm(&v), norm(&n));
    if !(lu > 0.0 && lv > 0.0 && ln > 0.0 && lu.is_finite() && lv.is_finite()) {
        return None;
    }
    let b: Point = std::array::from_fn(|i| m[i] + u[i] * (ln / lu));
    let c: Point = std::array::from_fn(|i| m[i] + v[i] * (ln / lv));
    let mut plane = Plane { a: m, b, c };
    if plane.side(&cq) == Sign::Negative {
        plane = Plane { a: m, b: c, c: b };
    }
    let all = |w: &[Point], s: Sign| w.iter().all(|x| plane.side(x) == s);
    (all(wp, Sign::Negative) && all(wq, Sign::Positive)).then_some(plane)
}

/// [`dissolve`], and when it fails, the same after cutting the part and [`CUT_RINGS`] rings
/// of tets around it along a plane strictly separating the witnesses of each pair of the
/// part's neighbours (an interface on such a plane always separates them, where a staircase
/// of the input's faces may not). The cut is undone when the part still does not dissolve.
pub(crate) fn dissolve_with_cuts(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    witnesses: &[Vec<Point>],
    part: u32,
) -> Result<Option<CutDissolve>> {
    if let Some(changed) = dissolve(ed, colour, witnesses, part)? {
        return Ok(Some(CutDissolve {
            changed,
            ..CutDissolve::default()
        }));
    }
    let n = ed.mesh.tets.len();
    let members: Vec<usize> = (0..n).filter(|&t| colour[t] == part).collect();
    let has_witness = |p: u32| (p as usize) < witnesses.len() && !witnesses[p as usize].is_empty();
    // The part's neighbours with witnesses.
    let mut around: Vec<u32> = members
        .iter()
        .flat_map(|&t| ed.neighbors[t])
        .filter(|&u| u != NONE)
        .map(|u| colour[u as usize])
        .filter(|&q| q != part && q != NONE && has_witness(q))
        .collect();
    around.sort_unstable();
    around.dedup();
    let mut planes = Vec::new();
    for (i, &p) in around.iter().enumerate() {
        for &q in &around[i + 1..] {
            if let Some(h) = separating_plane(&witnesses[p as usize], &witnesses[q as usize]) {
                planes.push(h);
            }
        }
    }
    if planes.is_empty() {
        return Ok(None);
    }
    // The region: the part and CUT_RINGS rings of movable tets.
    let movable = |t: usize| colour[t] == part || (colour[t] != NONE && has_witness(colour[t]));
    let mut in_region = vec![false; n];
    let mut region: Vec<u32> = members.iter().map(|&t| t as u32).collect();
    for &t in &members {
        in_region[t] = true;
    }
    let mut frontier = members.clone();
    for _ in 0..CUT_RINGS {
        let mut next = Vec::new();
        for &t in &frontier {
            for &u in &ed.neighbors[t] {
                if u != NONE && !in_region[u as usize] && movable(u as usize) {
                    in_region[u as usize] = true;
                    next.push(u as usize);
                }
            }
        }
        next.sort_unstable();
        region.extend(next.iter().map(|&t| t as u32));
        frontier = next;
    }
    let saved = ed.snapshot();
    let saved_colour = colour.clone();
    let mut done = CutDissolve::default();
    // Every tet a cut changed or made, inside the region or not (conforming splits reach
    // past it, with rounded vertices).
    let mut touched: Vec<usize> = Vec::new();
    for h in &planes {
        let (r, from) = ed.cut(h, &region);
        if r.splits == 0 {
            continue;
        }
        done.planes += 1;
        done.splits += r.splits;
        let first = colour.len();
        for (i, &f) in from.iter().enumerate() {
            touched.push(f as usize);
            touched.push(first + i);
            colour.push(colour[f as usize]);
            in_region.push(in_region[f as usize]);
            if in_region[f as usize] {
                region.push((first + i) as u32);
            }
        }
    }
    if done.planes > 0 {
        if let Some(changed) = dissolve(ed, colour, witnesses, part)? {
            // The labelling was verified on its window; the split tets of other parts
            // outside it are verified here, exactly, on their rounded vertices.
            touched.sort_unstable();
            touched.dedup();
            let labels: Vec<u32> = touched.iter().map(|&t| colour[t]).collect();
            if verify(ed, colour, witnesses, &touched, &labels) {
                done.changed = changed;
                return Ok(Some(done));
            }
        }
    }
    ed.restore(saved);
    *colour = saved_colour;
    Ok(None)
}

/// [`dissolve`] with `budget` choices for the labelling search; `None`: no arc consistency
/// and no search, the MIP decides on every window tet (to test the program on its own).
fn dissolve_within(
    ed: &MeshEditor,
    colour: &mut [u32],
    witnesses: &[Vec<Point>],
    part: u32,
    budget: Option<usize>,
) -> Result<Option<usize>> {
    let n = ed.mesh.tets.len();
    let members: Vec<usize> = (0..n).filter(|&t| colour[t] == part).collect();
    if members.is_empty() {
        return Ok(None);
    }
    let has_witness = |p: u32| (p as usize) < witnesses.len() && !witnesses[p as usize].is_empty();
    let movable = |t: usize| colour[t] == part || (colour[t] != NONE && has_witness(colour[t]));
    // Breadth-first rings of movable tets around the part.
    let mut in_window = vec![false; n];
    let mut window: Vec<usize> = members.clone();
    for &t in &members {
        in_window[t] = true;
    }
    let mut frontier = members.clone();
    let mut rings_done = 0;
    for &rings in &RINGS {
        while rings_done < rings {
            let mut next = Vec::new();
            for &t in &frontier {
                for &u in &ed.neighbors[t] {
                    if u != NONE && !in_window[u as usize] && movable(u as usize) {
                        in_window[u as usize] = true;
                        next.push(u as usize);
                    }
                }
            }
            next.sort_unstable();
            window.extend_from_slice(&next);
            frontier = next;
            rings_done += 1;
        }
        let mut labels: Vec<u32> = window
            .iter()
            .map(|&t| colour[t])
            .filter(|&p| p != part)
            .collect();
        labels.sort_unstable();
        labels.dedup();
        if labels.is_empty() {
            continue;
        }
        let columns = window.len() * labels.len();
        if columns > MAX_SEARCH_COLUMNS {
            break;
        }
        // Past MAX_COLUMNS only the search decides (the MIP would be slow).
        let mip = columns <= MAX_COLUMNS || budget.is_none();
        let win = Window {
            part,
            labels: &labels,
            tets: &window,
            in_window: &in_window,
        };
        let sol = solve(ed, colour, witnesses, &win, budget, mip)?;
        if let Some(new) = sol {
            if verify(ed, colour, witnesses, &window, &new) && connected(ed, colour, &window, &new)
            {
                let mut changed = 0;
                for (k, &t) in window.iter().enumerate() {
                    if colour[t] != new[k] {
                        colour[t] = new[k];
                        changed += 1;
                    }
                }
                return Ok(Some(changed));
            }
        }
        if frontier.is_empty() {
            break;
        }
    }
    Ok(None)
}

/// The labelling over `window` (see the module doc): a new label per window tet, or `None`
/// when there is none, or the search gives up and `mip` is false, or the node limit ends the
/// MIP without a labelling.
fn solve(
    ed: &MeshEditor,
    colour: &[u32],
    witnesses: &[Vec<Point>],
    win: &Window,
    budget: Option<usize>,
    mip: bool,
) -> Result<Option<Vec<u32>>> {
    let (part, labels, window, in_window) = (win.part, win.labels, win.tets, win.in_window);
    let nl = labels.len();
    let pos: BTreeMap<usize, usize> = window.iter().enumerate().map(|(k, &t)| (t, k)).collect();
    // ok[k][i][l]: label l's witnesses strictly inside face i of window tet k.
    let ok: Vec<[Vec<bool>; 4]> = window
        .iter()
        .map(|&t| {
            std::array::from_fn(|i| {
                labels
                    .iter()
                    .map(|&p| sees(ed, t, i, &witnesses[p as usize]))
                    .collect()
            })
        })
        .collect();
    // Allowed (tet, label) pairs: boundary faces and faces against fixed tets.
    let mut allowed = vec![vec![true; nl]; window.len()];
    for (k, &t) in window.iter().enumerate() {
        for i in 0..4 {
            let u = ed.neighbors[t][i];
            if u != NONE && in_window[u as usize] {
                continue;
            }
            for l in 0..nl {
                let fine = if u == NONE {
                    ok[k][i][l]
                } else {
                    let q = colour[u as usize];
                    q == labels[l]
                        || (ok[k][i][l]
                            && q != NONE
                            && sees(
                                ed,
                                u as usize,
                                slot_of(ed, u as usize, t),
                                witnesses_for(witnesses, q),
                            ))
                };
                allowed[k][l] &= fine;
            }
        }
    }
    // Window faces: (k, i, m, j) for window tets k < m sharing face i of k, face j of m.
    let mut faces: Vec<(usize, usize, usize, usize)> = Vec::new();
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); window.len()];
    for (k, &t) in window.iter().enumerate() {
        for i in 0..4 {
            let u = ed.neighbors[t][i];
            if u == NONE || (u as usize) < t || !in_window[u as usize] {
                continue;
            }
            let m = pos[&(u as usize)];
            faces_of[k].push(faces.len() as u32);
            faces_of[m].push(faces.len() as u32);
            faces.push((k, i, m, slot_of(ed, u as usize, t)));
        }
    }
    let win = Faces {
        ok: &ok,
        faces: &faces,
        faces_of: &faces_of,
    };
    if allowed.iter().any(|a| !a.iter().any(|&x| x)) {
        return Ok(None);
    }
    let reduce = budget.is_some();
    if reduce && !arc_consistent(&mut allowed, &win) {
        return Ok(None);
    }
    // A labelling by search first; the MIP only when the search gives up.
    let prefer: Vec<Option<usize>> = window
        .iter()
        .map(|&t| labels.iter().position(|&p| p == colour[t]))
        .collect();
    let mut found = allowed.clone();
    let mut budget = budget.unwrap_or(0);
    let outcome = if reduce {
        search(&mut found, &win, &prefer, &mut budget)
    } else {
        Search::GaveUp
    };
    match outcome {
        // Every tet has one label left: the closed tets below are the whole labelling.
        Search::Found => allowed = found,
        Search::None => return Ok(None),
        Search::GaveUp if !mip => return Ok(None),
        Search::GaveUp => {}
    }
    // Tets left with one label keep it; only the others are the program's.
    let mut new = vec![part; window.len()];
    // (Without arc consistency every tet is the program's: a closed tet's neighbours could
    // still hold labels its own contradicts.)
    let open: Vec<bool> = allowed
        .iter()
        .map(|a| !reduce || a.iter().filter(|&&x| x).count() > 1)
        .collect();
    for (k, a) in allowed.iter().enumerate() {
        if !open[k] {
            if let Some(l) = a.iter().position(|&x| x) {
                new[k] = labels[l];
            }
        }
    }
    if !open.contains(&true) {
        return Ok(Some(new));
    }
    let mut pb = RowProblem::default();
    let mut col = vec![vec![None; nl]; window.len()];
    for (k, &t) in window.iter().enumerate() {
        if !open[k] {
            continue;
        }
        for l in 0..nl {
            if allowed[k][l] {
                let cost = if colour[t] == labels[l] { 0.0 } else { 1.0 };
                col[k][l] = Some(pb.add_integer_column(cost, 0.0..=1.0));
            }
        }
    }
    for k in 0..window.len() {
        if open[k] {
            let row: Vec<_> = col[k].iter().flatten().map(|&c| (c, 1.0)).collect();
            pb.add_row(1.0..=1.0, row);
        }
    }
    // Faces with a closed side need no row: arc consistency left the open side only labels
    // the closed side's label is compatible with.
    for &(k, i, m, j) in &faces {
        if open[k] && open[m] {
            // x[t, a] + Σ_{b: (a, b) not separated} x[u, b] ≤ 1, and the same from u's side
            // (u holds one label, so this is the pairwise exclusion, aggregated).
            let separated = |a: usize, b: usize| ok[k][i][a] && ok[m][j][b];
            exclusion_rows(&mut pb, &col[k], &col[m], separated);
            exclusion_rows(&mut pb, &col[m], &col[k], |b, a| separated(a, b));
        }
    }
    let solved = crate::lp::solve_rows(&pb, Sense::Minimise, |model| {
        model.try_set_option("random_seed", 0).ok()?;
        model.try_set_option("mip_max_nodes", MAX_NODES).ok()?;
        // Any labelling will do (the objective only prefers fewer changes): stop at the first.
        model.try_set_option("mip_max_improving_sols", 1).ok()?;
        // No presolve: after arc consistency it finds little and was most of the time of the
        // large programs (bench decompose: one 407-open-tet × 9-label window 0.36 → 0.09 s;
        // the MIPs of rocker-arm, horse, armadillo and bunny 1.20 → 0.93 s). Before arc
        // consistency presolve paid off, without its probing rule.
        model.try_set_option("presolve", "off").ok()?;
        Some(())
    })
    .ok_or_else(|| Error::stage("decompose", "HiGHS relabelling MIP failed"))?;
    match solved.status() {
        HighsModelStatus::Optimal
        | HighsModelStatus::ReachedIterationLimit
        | HighsModelStatus::ReachedSolutionLimit => {}
        _ => return Ok(None),
    }
    let x = solved.get_solution().columns().to_vec();
    let mut next = 0usize;
    for (k, row) in col.iter().enumerate() {
        if !open[k] {
            continue;
        }
        let mut best: Option<(f64, u32)> = None;
        for (l, c) in row.iter().enumerate() {
            if c.is_some() {
                let v = x.get(next).copied().unwrap_or(0.0);
                next += 1;
                if v > 0.5 && best.map_or(true, |(bv, _)| v > bv) {
                    best = Some((v, labels[l]));
                }
            }
        }
        match best {
            Some((_, p)) => new[k] = p,
            None => return Ok(None),
        }
    }
    Ok(Some(new))
}

/// Arc consistency over the window faces (AC-3), in place on `allowed`: a label `b` stays
/// allowed for a tet only while, across each of its window faces, the tet on the other side
/// has an allowed label `a` it is compatible with (`a == b`, or the face separates `a` from
/// `b`: `ok` on both sides). Removing unsupported labels loses no labelling, since every
/// labelling satisfies every face. `false` when some tet is left with no label (no labelling
/// exists). Cost: O(l) per revision of a face for `l` labels; a tet is queued again only when
/// it loses a label, so O(w · l²) in all for `w` tets.
fn arc_consistent(allowed: &mut [Vec<bool>], win: &Faces) -> bool {
    let all: Vec<usize> = (0..allowed.len()).collect();
    propagate(allowed, win, &all, &mut Vec::new())
}

/// The window's faces and separation table, as arc consistency and the search read them.
struct Faces<'a> {
    /// `ok[k][i][l]`: label `l`'s witnesses strictly inside face `i` of window tet `k`.
    ok: &'a [[Vec<bool>; 4]],
    /// (k, i, m, j): window tets `k` and `m` share face `i` of `k`, face `j` of `m`.
    faces: &'a [(usize, usize, usize, usize)],
    /// The faces of each window tet (indices into `faces`).
    faces_of: &'a [Vec<u32>],
}

/// [`arc_consistent`] from the tets `start` only (the others are consistent already), each
/// removed (tet, label) pushed onto `trail` so that a search can undo it.
fn propagate(
    allowed: &mut [Vec<bool>],
    win: &Faces,
    start: &[usize],
    trail: &mut Vec<(usize, usize)>,
) -> bool {
    let nl = allowed.first().map_or(0, |a| a.len());
    let mut queued = vec![false; allowed.len()];
    let mut queue: VecDeque<usize> = VecDeque::new();
    for &k in start {
        if !queued[k] {
            queued[k] = true;
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        queued[k] = false;
        // Revise every neighbour of k against k's labels.
        for &f in &win.faces_of[k] {
            let (a_t, a_i, b_t, b_i) = win.faces[f as usize];
            let (src, si, dst, di) = if a_t == k {
                (a_t, a_i, b_t, b_i)
            } else {
                (b_t, b_i, a_t, a_i)
            };
            let src_ok = (0..nl).any(|a| allowed[src][a] && win.ok[src][si][a]);
            let mut changed = false;
            for b in 0..nl {
                if !allowed[dst][b] {
                    continue;
                }
                let supported = allowed[src][b] || (src_ok && win.ok[dst][di][b]);
                if !supported {
                    allowed[dst][b] = false;
                    trail.push((dst, b));
                    changed = true;
                }
            }
            if changed {
                if !allowed[dst].iter().any(|&x| x) {
                    return false;
                }
                if !queued[dst] {
                    queued[dst] = true;
                    queue.push_back(dst);
                }
            }
        }
    }
    true
}

/// A relabelling window: the part to dissolve, the labels it may be shared among, the window
/// tets (ascending rings around the part) and a flag per mesh tet.
struct Window<'a> {
    part: u32,
    labels: &'a [u32],
    tets: &'a [usize],
    in_window: &'a [bool],
}

/// What the labelling search found.
#[derive(Debug, PartialEq)]
enum Search {
    /// Every tet has one label left: a labelling (arc consistency makes every face hold).
    Found,
    /// The search was exhausted: no labelling exists.
    None,
    /// The node budget ran out first.
    GaveUp,
}

/// Depth-first search for a labelling, maintaining arc consistency (each choice is propagated
/// with [`propagate`] and undone on failure): the open tet with the fewest labels first (ties:
/// lowest index), its current label first (`prefer`, so fewer tets change), then ascending.
/// At most `budget` choices are tried; `allowed` holds the labelling when `Found` (otherwise
/// it is restored). Deterministic: no randomness, no time limit. Recursive: the depth is at
/// most the number of tets with more than one label, at most [`MAX_COLUMNS`] / 2 (a window
/// with more columns is never searched), a few hundred bytes of stack per level.
fn search(
    allowed: &mut [Vec<bool>],
    win: &Faces,
    prefer: &[Option<usize>],
    budget: &mut usize,
) -> Search {
    let pick = (0..allowed.len())
        .map(|k| (allowed[k].iter().filter(|&&x| x).count(), k))
        .filter(|&(c, _)| c > 1)
        .min();
    let Some((_, k)) = pick else {
        return Search::Found;
    };
    let nl = allowed[k].len();
    let order: Vec<usize> = prefer[k]
        .filter(|&l| allowed[k][l])
        .into_iter()
        .chain((0..nl).filter(|&l| allowed[k][l] && Some(l) != prefer[k]))
        .collect();
    let mut trail: Vec<(usize, usize)> = Vec::new();
    for l in order {
        if *budget == 0 {
            return Search::GaveUp;
        }
        *budget -= 1;
        trail.clear();
        for b in 0..nl {
            if b != l && allowed[k][b] {
                allowed[k][b] = false;
                trail.push((k, b));
            }
        }
        if propagate(allowed, win, &[k], &mut trail) {
            match search(allowed, win, prefer, budget) {
                Search::None => {}
                done => return done,
            }
        }
        for &(t, b) in trail.iter().rev() {
            allowed[t][b] = true;
        }
    }
    Search::None
}

/// For each label `a` of one tet (columns `own`): `own[a] + Σ other[b] ≤ 1` over the labels `b`
/// of the tet across the face that the face does not separate from `a`.
fn exclusion_rows(
    pb: &mut RowProblem,
    own: &[Option<highs::Col>],
    other: &[Option<highs::Col>],
    separated: impl Fn(usize, usize) -> bool,
) {
    for (a, ca) in own.iter().enumerate() {
        let Some(ca) = *ca else { continue };
        let row: Vec<_> = (0..other.len())
            .filter(|&b| b != a && !separated(a, b))
            .filter_map(|b| other[b])
            .map(|cb| (cb, 1.0))
            .chain(std::iter::once((ca, 1.0)))
            .collect();
        if row.len() > 1 {
            pb.add_row(..=1.0, row);
        }
    }
}

/// Each tet's label under the proposed labelling `new` of `window` (others keep `colour`).
fn relabelled<'a>(colour: &'a [u32], window: &[usize], new: &[u32]) -> impl Fn(usize) -> u32 + 'a {
    let label_of: HashMap<usize, u32> = window.iter().copied().zip(new.iter().copied()).collect();
    move |t| label_of.get(&t).copied().unwrap_or(colour[t])
}

/// Exact re-check of a proposed labelling: every face of a window tet that ends up between
/// two labels separates their witnesses strictly, and every boundary face of a window tet has
/// its label's witnesses strictly inside.
fn verify(
    ed: &MeshEditor,
    colour: &[u32],
    witnesses: &[Vec<Point>],
    window: &[usize],
    new: &[u32],
) -> bool {
    let lab = relabelled(colour, window, new);
    let w = |p: u32| witnesses_for(witnesses, p);
    window.iter().zip(new).all(|(&t, &p)| {
        (0..4).all(|i| {
            let u = ed.neighbors[t][i];
            if u == NONE {
                return sees(ed, t, i, w(p));
            }
            let q = lab(u as usize);
            q == p
                || (q != NONE
                    && sees(ed, t, i, w(p))
                    && sees(ed, u as usize, slot_of(ed, u as usize, t), w(q)))
        })
    })
}

/// Whether every part that gains or loses a tet under the proposed labelling is still
/// face-connected.
///
/// Local. Precondition (true for the labels of [`solve`], taken from the window): a part that
/// gains tets already has one in the window or next to it, or has none at all. Each touched
/// part was connected before and only window tets change, so each of its tets outside the
/// window still reaches, within the new part, one of its tets in the window or next to it
/// (follow an old path towards such a tet: where it would enter the window, the tet before
/// is unchanged). The new part is therefore connected exactly when those tets (the *seeds*)
/// are connected to each other: one breadth-first search per part from its first seed,
/// stopped as soon as every seed is reached (usually near the window).
fn connected(ed: &MeshEditor, colour: &[u32], window: &[usize], new: &[u32]) -> bool {
    let lab = relabelled(colour, window, new);
    let mut touched: Vec<u32> = window
        .iter()
        .zip(new)
        .filter(|(&t, &p)| colour[t] != p)
        .flat_map(|(&t, &p)| [colour[t], p])
        .collect();
    touched.sort_unstable();
    touched.dedup();
    let mut near: Vec<usize> = window.to_vec();
    for &t in window {
        near.extend(
            ed.neighbors[t]
                .iter()
                .filter(|&&u| u != NONE)
                .map(|&u| u as usize),
        );
    }
    near.sort_unstable();
    near.dedup();
    debug_assert!(new
        .iter()
        .all(|&p| near.iter().any(|&t| colour[t] == p) || !colour.contains(&p)));
    touched.iter().all(|&p| {
        let seeds: Vec<usize> = near.iter().copied().filter(|&t| lab(t) == p).collect();
        let Some(&first) = seeds.first() else {
            return true; // the part is gone
        };
        let mut missing: HashSet<usize> = seeds[1..].iter().copied().collect();
        let mut seen: HashSet<usize> = HashSet::from([first]);
        let mut queue = VecDeque::from([first]);
        while let Some(t) = queue.pop_front() {
            if missing.is_empty() {
                return true;
            }
            for &u in &ed.neighbors[t] {
                if u == NONE {
                    continue;
                }
                let u = u as usize;
                if lab(u) == p && seen.insert(u) {
                    missing.remove(&u);
                    queue.push_back(u);
                }
            }
        }
        missing.is_empty()
    })
}

/// Parts of non-input guards with at most this many tets are offered to relabelling with
/// interface cuts ([`Run::relabel_small_parts`]).
const RELABEL_MAX_TETS: usize = 256;

/// Parts of non-input guards under this share of the solid's volume are offered too, up to
/// [`RELABEL_MAX_SLIVER_TETS`] tets (slivers of many small tets).
const RELABEL_SLIVER_VOLUME: f64 = 0.005;
const RELABEL_MAX_SLIVER_TETS: usize = 2048;

/// Relabelling in step 8 of [`decompose`](super::decompose()) (and again after merges,
/// step 9).
impl Run<'_> {
    /// Dissolve, smallest first, the parts of non-input guards with at most
    /// [`RELABEL_MAX_TETS`] tets (or slivers) by relabelling a window around each, with
    /// interface cuts when [`Options::interface_cuts`](super::Options::interface_cuts) asks
    /// ([`dissolve_with_cuts`]); then every other part, smallest first, by relabelling alone
    /// ([`dissolve`]).
    pub(super) fn relabel_small_parts(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let sizes = self.part_sizes();
        let witnesses = self.witnesses();
        let np = self.metas.len();
        let mut volume = vec![0.0f64; np];
        for (t, &c) in self.colour.iter().enumerate() {
            if c != NONE {
                let q = self.ed.mesh.corners(t);
                volume[c as usize] += crate::mesh::tet_volume(q[0], q[1], q[2], q[3]);
            }
        }
        let total: f64 = volume.iter().sum();
        let mut offered = self.small_parts(&sizes, RELABEL_MAX_TETS);
        let slivers: Vec<u32> = self
            .small_parts(&sizes, RELABEL_MAX_SLIVER_TETS)
            .into_iter()
            .filter(|&k| {
                sizes[k as usize] > RELABEL_MAX_TETS
                    && volume[k as usize] < RELABEL_SLIVER_VOLUME * total
            })
            .collect();
        offered.extend(slivers);
        // Then every other part (of any guard), smallest first, by relabelling alone:
        // interface cuts copy the mesh per attempt, too dear for every part.
        let small = offered.len();
        let mut rest: Vec<(usize, u32)> = (0..np)
            .filter(|&k| sizes[k] > 0 && !offered.contains(&(k as u32)))
            .map(|k| (sizes[k], k as u32))
            .collect();
        rest.sort_unstable();
        offered.extend(rest.into_iter().map(|(_, k)| k));
        let (ed, colour) = (&mut self.ed, &mut self.colour);
        for (i, k) in offered.into_iter().enumerate() {
            let done = if self.opts.interface_cuts && i < small {
                dissolve_with_cuts(ed, colour, &witnesses, k)?
            } else {
                dissolve(ed, colour, &witnesses, k)?.map(|changed| CutDissolve {
                    changed,
                    ..Default::default()
                })
            };
            if let Some(d) = done {
                let stats = &mut self.stats;
                stats.relabelled_parts += 1;
                stats.relabelled_tets += d.changed;
                if d.planes > 0 {
                    stats.interface_cut_parts += 1;
                    stats.interface_planes += d.planes;
                    stats.interface_splits += d.splits;
                }
            }
        }
        self.timings.relabel += t0.elapsed().as_secs_f64();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decompose::{absorb, certify};
    use crate::mesh::{Point, TetMesh};
    use crate::shapes::kuhn_grid;

    fn centroid(m: &TetMesh, t: usize) -> Point {
        let c = m.corners(t);
        std::array::from_fn(|k| (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4.0)
    }

    /// A 2×1×1 box of Kuhn tets: part 0 left of a staircase, part 1 right of it, part 2 a
    /// pocket of tets near the middle. The staircase (`x + 0.5 y < 1.1`) is not what the two
    /// witnesses can share near the pocket; the plane `x = 1` is.
    fn pocket() -> (TetMesh, Vec<u32>, Vec<Vec<Point>>) {
        let m = kuhn_grid([8, 4, 4], [0.0; 3], [2.0, 1.0, 1.0], |_| true);
        let colour: Vec<u32> = (0..m.tets.len())
            .map(|t| {
                let c = centroid(&m, t);
                let d = ((c[0] - 1.0).powi(2) + (c[1] - 0.5).powi(2) + (c[2] - 0.5).powi(2)).sqrt();
                if d < 0.2 {
                    2
                } else if c[0] < 1.0 {
                    0
                } else {
                    1
                }
            })
            .collect();
        let w = vec![
            vec![[0.45, 0.5, 0.5]],
            vec![[1.55, 0.5, 0.5]],
            vec![[1.0, 0.55, 0.45]],
        ];
        (m, colour, w)
    }

    #[test]
    fn a_pocket_dissolves_and_both_parts_stay_certified() {
        let (m, mut colour, w) = pocket();
        let n_pocket = colour.iter().filter(|&&c| c == 2).count();
        assert!(n_pocket > 0);
        let ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let before = colour.clone();
        let changed = dissolve(&ed, &mut colour, &w, 2).unwrap();
        let changed = changed.expect("the pocket can be shared along x = 1");
        assert!(changed >= n_pocket);
        assert!(!colour.contains(&2), "the pocket is gone");
        let moved = (0..colour.len())
            .filter(|&t| colour[t] != before[t])
            .count();
        assert_eq!(moved, changed);
        // Both parts, re-certified from scratch against their witnesses: star-shaped, strict.
        let guards = [w[0][0], w[1][0]];
        let certs = certify::certify(&m, &colour, &guards).unwrap();
        assert_eq!(certs.len(), 2);
        for c in &certs {
            assert!(c.certified && c.strict, "{c:?}");
        }
    }

    /// The separating plane puts every witness of the first list strictly on its negative side
    /// and every one of the second strictly on its positive side, or is refused.
    #[test]
    fn separating_planes_separate_exactly() {
        let a = vec![[0.1, 0.2, 0.3], [0.2, 0.1, 0.35]];
        let b = vec![[1.1, 0.9, -0.3], [1.0, 1.2, 0.0]];
        for (wp, wq) in [(&a, &b), (&b, &a)] {
            let h = separating_plane(wp, wq).expect("the means are far apart");
            assert!(wp.iter().all(|x| h.side(x) == Sign::Negative));
            assert!(wq.iter().all(|x| h.side(x) == Sign::Positive));
        }
        // Means that coincide, or lists that no bisector of the means separates.
        assert!(separating_plane(&a, &a).is_none());
        let c = vec![[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        let d = vec![[1.4, 0.0, 0.0], [1.6, 0.1, 0.0]];
        assert!(separating_plane(&c, &d).is_none());
        assert!(separating_plane(&[], &d).is_none());
    }

    /// Cutting the editor's mesh keeps its volume and a valid adjacency, records an input
    /// tet for every new tet, and a restore gives back exactly the mesh before the cut.
    #[test]
    fn editor_cuts_and_restores() {
        let m = kuhn_grid([4, 4, 4], [0.0; 3], [1.0, 1.0, 1.0], |_| true);
        let mut ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let saved = ed.snapshot();
        let h = separating_plane(&[[0.21, 0.33, 0.41]], &[[0.83, 0.62, 0.71]]).unwrap();
        let region: Vec<u32> = (0..m.tets.len() as u32).collect();
        let (r, from) = ed.cut(&h, &region);
        assert!(r.splits > 0 && r.straddling == 0, "{r:?}");
        assert_eq!(from.len() + m.tets.len(), ed.mesh.tets.len());
        assert!((ed.mesh.volume() - m.volume()).abs() < 1e-12);
        assert_eq!(ed.neighbors, ed.mesh.adjacency().unwrap().neighbors);
        for t in 0..ed.mesh.tets.len() {
            assert!((ed.origin(t as u32) as usize) < m.tets.len());
        }
        ed.restore(saved);
        assert_eq!(ed.mesh, m);
        assert_eq!(ed.neighbors, m.adjacency().unwrap().neighbors);
    }

    /// The program on its own (no arc consistency, no search: the MIP that takes over when the
    /// search gives up) dissolves the pocket too, with both parts certified and strict.
    #[test]
    fn the_program_alone_dissolves_the_pocket() {
        let (m, mut colour, w) = pocket();
        let ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let changed = dissolve_within(&ed, &mut colour, &w, 2, None).unwrap();
        assert!(changed.is_some(), "the pocket can be shared along x = 1");
        assert!(!colour.contains(&2), "the pocket is gone");
        let certs = certify::certify(&m, &colour, &[w[0][0], w[1][0]]).unwrap();
        for c in &certs {
            assert!(c.certified && c.strict, "{c:?}");
        }
    }

    /// The local connectivity check agrees with whole-mesh components on slabs cut through a
    /// part (disconnecting it) and on changes that keep every part whole.
    #[test]
    fn local_connectivity_matches_whole_mesh_components() {
        let m = kuhn_grid([8, 4, 4], [0.0; 3], [2.0, 1.0, 1.0], |_| true);
        let ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let colour: Vec<u32> = (0..m.tets.len())
            .map(|t| u32::from(centroid(&m, t)[0] >= 1.0))
            .collect();
        let whole = |c: &[u32]| {
            let mut comps = [0usize; 3];
            for p in 0..3u32 {
                let tets: Vec<usize> = (0..c.len()).filter(|&t| c[t] == p).collect();
                let mut seen: HashSet<usize> = HashSet::new();
                for &s in &tets {
                    if seen.insert(s) {
                        comps[p as usize] += 1;
                        let mut stack = vec![s];
                        while let Some(t) = stack.pop() {
                            for &u in &ed.neighbors[t] {
                                if u != NONE && c[u as usize] == p && seen.insert(u as usize) {
                                    stack.push(u as usize);
                                }
                            }
                        }
                    }
                }
            }
            comps.iter().all(|&k| k <= 1)
        };
        // Windows: slabs `lo <= x < hi` of part 0 given to a new label 2 (a slab through the
        // middle of part 0 cuts it in two) or to part 1 (next to it; its tets near the window
        // are seeds).
        let cases: [(f64, f64, u32); 4] = [
            (0.25, 0.5, 2),
            (0.0, 0.25, 2),
            (0.75, 1.0, 1),
            (0.5, 1.0, 1),
        ];
        for (lo, hi, to) in cases {
            let window: Vec<usize> = (0..m.tets.len())
                .filter(|&t| {
                    let x = centroid(&m, t)[0];
                    lo <= x && x < hi
                })
                .collect();
            let new = vec![to; window.len()];
            let mut after = colour.clone();
            for &t in &window {
                after[t] = to;
            }
            assert_eq!(
                connected(&ed, &colour, &window, &new),
                whole(&after),
                "slab [{lo}, {hi}) to {to}"
            );
        }
        // The middle slab to a new label disconnects part 0; the outer ones do not.
        let mid: Vec<usize> = (0..m.tets.len())
            .filter(|&t| (0.25..0.5).contains(&centroid(&m, t)[0]))
            .collect();
        assert!(!connected(&ed, &colour, &mid, &vec![2; mid.len()]));
    }

    #[test]
    fn a_pocket_no_labelling_can_share_is_left_unchanged() {
        let (m, mut colour, _) = pocket();
        let ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        // Both neighbours share one witness: no interface can separate it from itself.
        let p = [1.0, 0.5, 0.5];
        let w = vec![vec![p], vec![p], vec![p]];
        let before = colour.clone();
        assert_eq!(dissolve(&ed, &mut colour, &w, 2).unwrap(), None);
        assert_eq!(colour, before);
        // A part with no witnessed neighbour is left alone too.
        let w = vec![Vec::new(), Vec::new(), vec![p]];
        assert_eq!(dissolve(&ed, &mut colour, &w, 2).unwrap(), None);
        assert_eq!(colour, before);
    }

    /// On the same pocket, absorption alone (whole tets or 1 → 4 splits, neighbours fixed)
    /// cannot dissolve it: relabelling the neighbours' tets is what does it.
    #[test]
    fn absorption_alone_cannot_dissolve_the_pocket() {
        let (m, colour, w) = pocket();
        let mut ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let mut c = colour.clone();
        let mut done = absorb::Absorbed::default();
        let gone = absorb::dissolve(&mut ed, &mut c, &w, 2, &mut done).unwrap();
        assert!(!gone, "{done:?}");
        assert!(c.iter().take(colour.len()).eq(colour.iter()), "restored");
    }

    /// Whether `lab` (a label per tet) satisfies every face of the toy window: equal labels, or
    /// the face separates them (`ok` on both sides).
    fn satisfies(
        lab: &[usize],
        ok: &[[Vec<bool>; 4]],
        faces: &[(usize, usize, usize, usize)],
    ) -> bool {
        faces
            .iter()
            .all(|&(k, i, m, j)| lab[k] == lab[m] || (ok[k][i][lab[k]] && ok[m][j][lab[m]]))
    }

    proptest::proptest! {
        /// Arc consistency and the labelling search against brute force on random toy windows
        /// (up to 6 tets, 3 labels, random faces and separations): arc consistency never
        /// removes a label some labelling uses and reports "none" only when no labelling
        /// exists; the search finds a valid labelling exactly when one exists.
        #[test]
        fn arc_consistency_loses_no_labelling(
            nt in 2usize..=6,
            nl in 2usize..=3,
            edges in proptest::collection::vec(
                (0usize..6, 0usize..6, 0usize..4, 0usize..4),
                1..10,
            ),
            bits in proptest::collection::vec(proptest::bool::ANY, 6 * 4 * 3 + 6 * 3),
        ) {
            let ok: Vec<[Vec<bool>; 4]> = (0..nt)
                .map(|k| {
                    std::array::from_fn(|i| (0..nl).map(|l| bits[(k * 4 + i) * 3 + l]).collect())
                })
                .collect();
            let mut allowed: Vec<Vec<bool>> = (0..nt)
                .map(|k| (0..nl).map(|l| bits[72 + k * 3 + l] || l == k % nl).collect())
                .collect();
            let mut faces = Vec::new();
            let mut faces_of = vec![Vec::new(); nt];
            let mut used = HashSet::new();
            for &(a, b, i, j) in &edges {
                let (a, b) = (a % nt, b % nt);
                if a == b || !used.insert((a, i)) || !used.insert((b, j)) {
                    continue;
                }
                faces_of[a].push(faces.len() as u32);
                faces_of[b].push(faces.len() as u32);
                faces.push((a, i, b, j));
            }
            // Every labelling within the original domains.
            let mut usable = vec![vec![false; nl]; nt];
            let mut any = false;
            for code in 0..nl.pow(nt as u32) {
                let lab: Vec<usize> = (0..nt).map(|k| code / nl.pow(k as u32) % nl).collect();
                if (0..nt).all(|k| allowed[k][lab[k]]) && satisfies(&lab, &ok, &faces) {
                    any = true;
                    for k in 0..nt {
                        usable[k][lab[k]] = true;
                    }
                }
            }
            let original = allowed.clone();
            let win = Faces {
                ok: &ok,
                faces: &faces,
                faces_of: &faces_of,
            };
            let consistent = arc_consistent(&mut allowed, &win);
            if any {
                proptest::prop_assert!(consistent);
            }
            // The search on top: a labelling within the original labels that satisfies every
            // face when one exists, "none" only when none does.
            if consistent {
                let mut found = allowed.clone();
                let prefer: Vec<Option<usize>> = (0..nt).map(|k| Some((k + 1) % nl)).collect();
                let outcome = search(&mut found, &win, &prefer, &mut usize::MAX.clone());
                proptest::prop_assert_eq!(outcome == Search::Found, any);
                if outcome == Search::Found {
                    let lab: Vec<usize> = found
                        .iter()
                        .map(|a| a.iter().position(|&x| x).unwrap())
                        .collect();
                    proptest::prop_assert!(found.iter().all(|a| a.iter().filter(|&&x| x).count() == 1));
                    proptest::prop_assert!((0..nt).all(|k| original[k][lab[k]]));
                    proptest::prop_assert!(satisfies(&lab, &ok, &faces));
                } else {
                    proptest::prop_assert_eq!(&found, &allowed, "restored");
                }
            }
            if consistent {
                for k in 0..nt {
                    for l in 0..nl {
                        proptest::prop_assert!(
                            !usable[k][l] || allowed[k][l],
                            "tet {} lost label {}",
                            k,
                            l
                        );
                    }
                }
            }
        }
    }
}
