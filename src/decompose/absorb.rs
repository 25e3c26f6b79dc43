//! Absorption of leftover tets into neighbouring parts (beyond the paper), before the
//! leftovers get guards of their own.
//!
//! After the global rounds the leftover tets are mostly single tets or small pockets wedged
//! between two or three large parts, at the junction of their interfaces. Every interface
//! face must separate the two guards (each guard strictly on its own side), and a whole
//! leftover tet usually has a face whose plane separates no pair. Without absorption each
//! pocket becomes a part of its own: the bulk of the small parts.
//!
//! [`absorb`] offers every leftover tet `t` that touches a part to its neighbours, in two ways:
//! - **whole**: `t` joins part `P` when every *witness* of `P` is strictly on the inner side of
//!   each face of `t` that `P` does not already hold;
//! - **split**: `t` is split 1 → 4 at a new vertex `x` strictly inside it, and child `i` (the
//!   one on the original face `i`) takes a label among the parts around `t`. The faces between
//!   children with different labels pass through `x`, so whether they separate the witnesses
//!   is *linear* in `x`: a small LP (HiGHS, 4 columns, ≤ 28 rows) proposes the `x` with the
//!   largest margin for a labelling, and exact `orient3d` tests accept it or not. The labellings
//!   are tried in a fixed order: each child's label first the part across its original face,
//!   at most [`MAX_LPS`] LPs per tet.
//!
//! A part's witnesses are its guard and, when known, its verified kernel centre. Every new
//! outward face of the part is tested against every witness, strictly, and the part's old
//! faces stay as they were or become interior. So the guard stays strictly inside every face
//! it was strictly inside before (a strict part stays strict), and the centre stays strictly
//! inside the kernel. Each child labelled `P` shares a face with `P` or with a sibling that
//! does, so `P` stays face-connected. Nothing is taken on trust: the caller's certification
//! and the final audit re-check every part. The tets stay conforming and positively oriented;
//! the split is the insertion of [`super::insert`], checked exactly. New vertices are appended.
//!
//! The passes repeat while a tet was absorbed, because each absorbed tet offers its leftover
//! neighbours a new part face. Deterministic: tets are visited in index order, and the
//! labellings in a fixed order.
//!
//! Cost: per pass O(leftover tets) exact tests, plus at most [`MAX_LPS`] LPs per tet that
//! touches two or more parts. Each LP takes about a tenth of a millisecond.

use super::certify::face_sign;
use super::insert::MeshEditor;
use super::run::Run;
use crate::error::Result;
use crate::geometry::predicates::{orient3d, Sign};
use crate::kernel;
use crate::math::tet_det;
use crate::mesh::{Point, NONE, TET_FACES};
use std::time::Instant;

/// LPs tried per leftover tet and pass (labellings beyond the first few rarely succeed).
pub(crate) const MAX_LPS: usize = 24;
/// Passes over the leftovers (each stops early when nothing changed).
const MAX_PASSES: usize = 64;

/// What [`absorb`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Absorbed {
    /// Leftover tets that joined a part whole.
    pub whole: usize,
    /// Leftover tets split 1 → 4 with their children shared among parts.
    pub split: usize,
    /// LPs solved.
    pub lps: usize,
}

/// Whether every witness is strictly on the inner side of face `i` of tet `t`.
pub(crate) fn face_ok(ed: &MeshEditor, t: usize, i: usize, witnesses: &[Point]) -> bool {
    witnesses
        .iter()
        .all(|q| face_sign(&ed.mesh, t, i, q) == Sign::Negative)
}

/// One requirement on the split point `x`: `orient3d(f[0], f[1], f[2], q)` must be negative,
/// where the slot `slot` of `f` is `x` and the other two are fixed points. For `slot == 3` the
/// requirement is on `orient3d(f[0], f[1], f[2], x)` (`x` strictly inside a face of `t`).
#[derive(Clone, Copy)]
struct Requirement {
    face: [Point; 3],
    slot: usize,
    q: Point,
}

impl Requirement {
    fn holds(&self, x: &Point) -> bool {
        let mut f = self.face;
        let s = if self.slot == 3 {
            orient3d(&f[0], &f[1], &f[2], x)
        } else {
            f[self.slot] = *x;
            orient3d(&f[0], &f[1], &f[2], &self.q)
        };
        s == Sign::Negative
    }

    /// The affine function `x ↦ orient3d-determinant` in the scaled frame (`(p − o) / s`),
    /// as `(n, d)` with value `n · x + d`.
    fn affine(&self, o: &Point, s: f64) -> ([f64; 3], f64) {
        let sc = |p: &Point| [(p[0] - o[0]) / s, (p[1] - o[1]) / s, (p[2] - o[2]) / s];
        let det = |x: &Point| -> f64 {
            let mut f = [sc(&self.face[0]), sc(&self.face[1]), sc(&self.face[2])];
            let d = if self.slot == 3 {
                *x
            } else {
                f[self.slot] = *x;
                sc(&self.q)
            };
            // orient3d(a, b, c, d) = (b − a) · ((c − a) × (d − a)).
            let a = &f[0];
            tet_det(a, &f[1], &f[2], &d)
        };
        let d0 = det(&[0.0, 0.0, 0.0]);
        let n = [
            det(&[1.0, 0.0, 0.0]) - d0,
            det(&[0.0, 1.0, 0.0]) - d0,
            det(&[0.0, 0.0, 1.0]) - d0,
        ];
        (n, d0)
    }
}

/// The labellings of the four children to try, in order: every child labelled from `labels`
/// (the distinct parts around the tet), at least two distinct labels, each used label held
/// by a child whose original face borders that part; sorted by the number of children not
/// labelled with the part across their face, then lexicographically.
fn labellings(across: &[u32; 4], labels: &[u32]) -> Vec<[u32; 4]> {
    let k = labels.len();
    let mut out: Vec<(usize, [u32; 4])> = Vec::new();
    let mut idx = [0usize; 4];
    loop {
        let lab = [
            labels[idx[0]],
            labels[idx[1]],
            labels[idx[2]],
            labels[idx[3]],
        ];
        let distinct = lab.iter().any(|&l| l != lab[0]);
        let connected = lab
            .iter()
            .all(|&l| (0..4).any(|i| lab[i] == l && across[i] == l));
        if distinct && connected {
            let unnatural = (0..4).filter(|&i| lab[i] != across[i]).count();
            out.push((unnatural, lab));
        }
        let mut d = 0;
        loop {
            if d == 4 {
                out.sort();
                return out.into_iter().map(|(_, l)| l).collect();
            }
            idx[d] += 1;
            if idx[d] < k {
                break;
            }
            idx[d] = 0;
            d += 1;
        }
    }
}

/// Offer every leftover tet (colour `NONE`) to its neighbouring parts (see the module doc).
/// `witnesses[p]` are the points that must stay strictly inside every outward face of part
/// `p`. Splits are applied to `ed`; `colour` grows with the mesh.
pub(crate) fn absorb(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    witnesses: &[Vec<Point>],
) -> Result<Absorbed> {
    let mut done = Absorbed::default();
    let has_witness = |p: u32| (p as usize) < witnesses.len() && !witnesses[p as usize].is_empty();
    for _ in 0..MAX_PASSES {
        let mut changed = false;
        let n = ed.mesh.tets.len();
        for t in 0..n {
            if colour[t] != NONE {
                continue;
            }
            let nb = ed.neighbors[t];
            let across: [u32; 4] = std::array::from_fn(|i| {
                if nb[i] == NONE {
                    NONE
                } else {
                    colour[nb[i] as usize]
                }
            });
            let mut labels: Vec<u32> = across
                .iter()
                .copied()
                .filter(|&p| p != NONE && has_witness(p))
                .collect();
            labels.sort_unstable();
            labels.dedup();
            if labels.is_empty() {
                continue;
            }
            // Whole.
            if let Some(&p) = labels.iter().find(|&&p| {
                let w = &witnesses[p as usize];
                (0..4).all(|i| across[i] == p || face_ok(ed, t, i, w))
            }) {
                colour[t] = p;
                done.whole += 1;
                changed = true;
                continue;
            }
            if labels.len() < 2 {
                continue;
            }
            if let Some((x, lab)) = split_point(ed, t, &across, &labels, witnesses, &mut done) {
                let ins = ed.insert(&x, "absorption vertex")?;
                colour.resize(ed.mesh.tets.len(), NONE);
                let v = ins.vertex;
                for &(c, _) in &ins.children {
                    let slot = ed.mesh.tets[c as usize]
                        .iter()
                        .position(|&u| u == v)
                        .unwrap_or(0);
                    colour[c as usize] = lab[slot];
                }
                done.split += 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    Ok(done)
}

/// Try to dissolve part `part`: its tets become leftovers and are offered to the parts
/// around them ([`absorb`]; `part` then has no tet, so it is never offered one). If every tet finds a part, the
/// part is gone and `true` is returned. Otherwise every tet that was in `part`, and every
/// child split off one, returns to it: a split at an interior point keeps the original faces
/// whole, so the part's outward faces, and its certificate, are what they were. (The split
/// vertices stay in the mesh.)
pub(crate) fn dissolve(
    ed: &mut MeshEditor,
    colour: &mut Vec<u32>,
    witnesses: &[Vec<Point>],
    part: u32,
    done: &mut Absorbed,
) -> Result<bool> {
    let n_before = ed.mesh.tets.len();
    let members: Vec<usize> = (0..n_before).filter(|&t| colour[t] == part).collect();
    if members.is_empty() || colour.contains(&NONE) {
        return Ok(false);
    }
    for &t in &members {
        colour[t] = NONE;
    }
    let got = absorb(ed, colour, witnesses)?;
    if !colour.contains(&NONE) {
        done.whole += got.whole;
        done.split += got.split;
        done.lps += got.lps;
        return Ok(true);
    }
    done.lps += got.lps;
    for t in members.into_iter().chain(n_before..ed.mesh.tets.len()) {
        colour[t] = part;
    }
    Ok(false)
}

/// A split point strictly inside tet `t` and a labelling of its children (by original face)
/// that satisfy every witness requirement, verified exactly; `None` if no labelling tried
/// works.
fn split_point(
    ed: &MeshEditor,
    t: usize,
    across: &[u32; 4],
    labels: &[u32],
    witnesses: &[Vec<Point>],
    done: &mut Absorbed,
) -> Option<(Point, [u32; 4])> {
    let verts = ed.mesh.tets[t];
    let pos = |v: u32| ed.mesh.positions[v as usize];
    let corners = [pos(verts[0]), pos(verts[1]), pos(verts[2]), pos(verts[3])];
    // x strictly inside t: strictly on the inner side of every original face.
    let inside: Vec<Requirement> = (0..4)
        .map(|i| {
            let f = TET_FACES[i];
            Requirement {
                face: [corners[f[0]], corners[f[1]], corners[f[2]]],
                slot: 3,
                q: [0.0; 3],
            }
        })
        .collect();
    let o = [
        (corners[0][0] + corners[1][0] + corners[2][0] + corners[3][0]) / 4.0,
        (corners[0][1] + corners[1][1] + corners[2][1] + corners[3][1]) / 4.0,
        (corners[0][2] + corners[1][2] + corners[2][2] + corners[3][2]) / 4.0,
    ];
    let s = corners
        .iter()
        .map(|c| ((c[0] - o[0]).powi(2) + (c[1] - o[1]).powi(2) + (c[2] - o[2]).powi(2)).sqrt())
        .fold(0.0f64, f64::max);
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    // Per child and label: does the fixed original face allow it?
    let fixed_ok = |i: usize, l: u32| across[i] == l || face_ok(ed, t, i, &witnesses[l as usize]);
    let mut lps = 0;
    for lab in labellings(across, labels) {
        if !(0..4).all(|i| fixed_ok(i, lab[i])) {
            continue;
        }
        if lps == MAX_LPS {
            break;
        }
        // Child i: corners with slot i replaced by x. Its face j (j ≠ i) is shared with child
        // j; when the labels differ, child i's witnesses must be strictly inside it.
        let mut reqs = inside.clone();
        for i in 0..4 {
            for j in 0..4 {
                if j == i || lab[j] == lab[i] {
                    continue;
                }
                let f = TET_FACES[j];
                let Some(slot) = f.iter().position(|&k| k == i) else {
                    continue;
                };
                let face = [corners[f[0]], corners[f[1]], corners[f[2]]];
                for q in &witnesses[lab[i] as usize] {
                    reqs.push(Requirement { face, slot, q: *q });
                }
            }
        }
        lps += 1;
        done.lps += 1;
        let rows: Vec<([f64; 3], f64)> = reqs
            .iter()
            .filter_map(|r| {
                // n · x + d < 0  ⇔  n̂ · x + r ≤ −d / |n| with margin r.
                let (n, d) = r.affine(&o, s);
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                (len > 0.0 && len.is_finite())
                    .then(|| ([n[0] / len, n[1] / len, n[2] / len], -d / len))
            })
            .collect();
        if rows.len() != reqs.len() {
            continue;
        }
        let idx: Vec<usize> = (0..rows.len()).collect();
        let Some(sol) = kernel::solve(&rows, &idx) else {
            continue;
        };
        if sol[3].is_nan() || sol[3] <= 0.0 {
            continue;
        }
        let x = [o[0] + s * sol[0], o[1] + s * sol[1], o[2] + s * sol[2]];
        if x.iter().all(|c| c.is_finite()) && reqs.iter().all(|r| r.holds(&x)) {
            return Some((x, lab));
        }
    }
    None
}

/// Parts of non-input guards with at most this many tets are offered to their neighbours
/// before merging ([`Run::dissolve_small_parts`]).
const DISSOLVE_MAX_TETS: usize = 64;

/// Step 6 of [`decompose`](super::decompose()), and the first offer of step 8.
impl Run<'_> {
    /// Offer every leftover tet to the parts around it, whole or split ([`absorb`]).
    pub(super) fn absorb_leftovers(&mut self) -> Result<()> {
        let t = Instant::now();
        let witnesses = self.witnesses();
        let done = absorb(&mut self.ed, &mut self.colour, &witnesses)?;
        self.count_absorbed(&done);
        self.timings.leftovers += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Share the tets of each small part of a non-input guard (at most
    /// [`DISSOLVE_MAX_TETS`] tets), smallest first, among its neighbours ([`dissolve`]).
    pub(super) fn dissolve_small_parts(&mut self) -> Result<()> {
        let t = Instant::now();
        let sizes = self.part_sizes();
        let witnesses = self.witnesses();
        let mut done = Absorbed::default();
        for k in self.small_parts(&sizes, DISSOLVE_MAX_TETS) {
            if dissolve(&mut self.ed, &mut self.colour, &witnesses, k, &mut done)? {
                self.stats.dissolved_parts += 1;
            }
        }
        self.count_absorbed(&done);
        self.timings.leftovers += t.elapsed().as_secs_f64();
        Ok(())
    }

    fn count_absorbed(&mut self, done: &Absorbed) {
        self.stats.absorbed_whole += done.whole;
        self.stats.absorbed_split += done.split;
        self.stats.inserted_vertices += done.split;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TetMesh;

    #[test]
    fn labellings_are_connected_and_ordered() {
        let across = [1, 2, NONE, 1];
        let ls = labellings(&across, &[1, 2]);
        // The natural labelling first: children 0 and 3 to part 1, child 1 to part 2.
        assert_eq!(ls[0][0], 1);
        assert_eq!(ls[0][1], 2);
        assert_eq!(ls[0][3], 1);
        for l in &ls {
            assert!(l.iter().any(|&p| p != l[0]), "{l:?} has one label");
            // Part 2 can only hold children if child 1 (across part 2) is one of them.
            if l.contains(&2) {
                assert_eq!(l[1], 2, "{l:?}");
            }
        }
        // Child 1 must be labelled 2 (no other child borders part 2, and a labelling uses both
        // parts), and child 0 or 3 labelled 1: 2^3 - 2 of the 2^3 labellings of children 0, 2, 3.
        assert_eq!(ls.len(), 6);
    }

    /// Tet 0 = the unit corner tet, with one tet beyond each face `i` (tet `1 + i`).
    fn wedged() -> TetMesh {
        let mut positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut tets = vec![[0, 1, 2, 3]];
        // One tet beyond each face of tet 0: (its outward face, an apex outside it).
        let apex = [
            [1.0, 1.0, 1.0],
            [-1.0, 0.3, 0.3],
            [0.3, -1.0, 0.3],
            [0.3, 0.3, -1.0],
        ];
        for (i, a) in apex.iter().enumerate() {
            let f = TET_FACES[i];
            positions.push(*a);
            tets.push([f[0] as u32, f[1] as u32, f[2] as u32, 4 + i as u32]);
        }
        let m = TetMesh {
            positions,
            tets,
            labels: None,
        };
        for t in 0..m.tets.len() {
            let c = m.corners(t);
            assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive, "tet {t}");
        }
        m
    }

    /// A part that cannot be shared among its neighbours is restored, children included.
    #[test]
    fn a_part_that_cannot_dissolve_is_restored() {
        let m = wedged();
        let adj = m.adjacency().unwrap();
        let mut ed = MeshEditor::new(&m, adj.neighbors);
        let mut colour = vec![2, 1, 0, 1, 0];
        // One point as the witness of both parts: no interface can separate it from itself,
        // and neither part sees every face of tet 0 it would not share.
        let p = [-5.0, -5.0, -5.0];
        let w = vec![vec![p], vec![p], vec![[0.1, 0.1, 0.1]]];
        let mut done = Absorbed::default();
        assert!(!dissolve(&mut ed, &mut colour, &w, 2, &mut done).unwrap());
        assert_eq!(colour.len(), ed.mesh.tets.len());
        assert_eq!(&colour[..5], &[2, 1, 0, 1, 0]);
        assert!(colour[5..].iter().all(|&c| c == 2));
        // With witnesses the split can serve, the same part dissolves.
        let w = vec![
            vec![[-1.37, -1.42, -0.96]],
            vec![[2.49, -0.49, -0.01]],
            vec![[0.1, 0.1, 0.1]],
        ];
        let mut ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let mut colour = vec![2, 1, 0, 1, 0];
        assert!(dissolve(&mut ed, &mut colour, &w, 2, &mut done).unwrap());
        assert!(!colour.contains(&2) && !colour.contains(&NONE));
        assert_eq!(done.split, 1);
    }

    /// A leftover tet wedged between two parts (faces 0 and 2 border part 1, faces 1 and 3
    /// part 0) that neither can take whole: split at a point found by the LP, each child
    /// joins the part across its face, and both parts keep their witnesses strictly inside.
    #[test]
    fn a_tet_between_two_parts_is_split_between_them() {
        let m = wedged();
        let adj = m.adjacency().unwrap();
        let mut ed = MeshEditor::new(&m, adj.neighbors);
        // Tet 1 + i lies beyond face i: faces 0, 2 border part 1; faces 1, 3 part 0.
        let mut colour = vec![NONE, 1, 0, 1, 0];
        let w = vec![vec![[-1.37, -1.42, -0.96]], vec![[2.49, -0.49, -0.01]]];
        for (p, ws) in w.iter().enumerate() {
            let nb = ed.neighbors[0];
            let ok = (0..4).all(|i| {
                (nb[i] != NONE && colour[nb[i] as usize] == p as u32) || face_ok(&ed, 0, i, ws)
            });
            assert!(!ok, "part {p} could take the tet whole");
        }
        let done = absorb(&mut ed, &mut colour, &w).unwrap();
        assert_eq!(done.whole, 0);
        assert_eq!(done.split, 1);
        assert!(colour.iter().all(|&c| c != NONE));
        assert_eq!(ed.mesh.tets.len(), 8);
        // The children (tet 0 and the appended 5..8): each part's witness strictly inside
        // every face of a child that its part does not hold on both sides.
        for t in [0, 5, 6, 7] {
            let c = ed.mesh.corners(t);
            assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive);
            let p = colour[t];
            for i in 0..4 {
                let n = ed.neighbors[t][i];
                if n != NONE && colour[n as usize] == p {
                    continue;
                }
                assert!(face_ok(&ed, t, i, &w[p as usize]), "tet {t} face {i}");
            }
        }
    }
}
