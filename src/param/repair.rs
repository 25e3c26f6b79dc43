//! Fixing inverted or flat mapped tets: radial moves, a joint radial linear program, vertex
//! relocation, and refinement of what no move can fix — round after round.
//!
//! Why maps fail on real parts. Most bad tets of a decomposition part have all four vertices
//! on the part's boundary (parts have jagged, staircase boundaries): their image is four
//! fixed points on the sphere, positive iff the radial projection of the boundary is locally
//! Delaunay-like there (a tet holding two boundary faces is positive iff the chord dihedral
//! between them is convex). No radius can fix them; only refinement that gives the tet a free
//! interior vertex can. The others are tets next to those, tets whose faces nearly contain the
//! ray from the pole (grazing), and tets where the fitted `w` is poor.
//!
//! The tools, each proposing moves that the exact [`orient3d`] then accepts or rejects:
//! - Radial moves. With the directions `uᵢ` fixed and `F(pᵢ) = uᵢ/sᵢ`, the signed volume of a
//!   mapped tet times `s₀s₁s₂s₃` is `Σᵢ cᵢsᵢ`, `cᵢ = (−1)ⁱ det(u_j, u_k, u_l)`: *linear* in
//!   the inverse radii. One vertex at a time, the values of `s_v` keeping all its tets
//!   positive form an interval (Gauss–Seidel sweeps); jointly, a linear program (HiGHS,
//!   sequential) over the free inverse radii of the bad tets' neighbourhood (`rings` rings)
//!   asks every tet there for a relative margin `Σcᵢsᵢ ≥ κ·Σ|cᵢ|sᵢ` (`κ = 10⁻⁴`, or the tet's
//!   current margin if smaller and positive; elastic with a large penalty, so the LP is always
//!   feasible and its violated rows are the tets it proves it cannot fix) while moving as
//!   little as possible (relative L1). Tets around the pole (`F = 0` there) have signs that
//!   depend on directions only, and tets with four boundary vertices are fixed.
//! - Relocation. With its neighbours fixed, a vertex's tets are positive iff its image lies in
//!   the kernel of its link: an intersection of half-spaces; its Chebyshev centre (one small
//!   LP in 4 unknowns) is used when the kernel has an interior (this moves the vertex off its
//!   ray, which only changes distortion, never validity).
//! - Refinement. Each tet still bad has an edge bisected: interior edges first (the midpoint
//!   is a free vertex), longest in ball space first; a tet whose edges are all on the boundary
//!   has a boundary edge bisected (creating an interior edge for the next round). A new
//!   interior vertex is placed at the better (fewer bad tets around it) of its harmonic image
//!   and the ball-space midpoint of the edge (which keeps every positive tet around the edge
//!   positive), then relocated if still bad; a new boundary vertex is the radial projection of
//!   the midpoint (so every boundary cone stays positive). A split is made only if both
//!   children are positive in the original space and the boundary halves keep the pole
//!   strictly on their inner side (exact, [`Refiner::split_is_valid`]); splits are recorded so
//!   that [`super::verify()`] can replay them.
//!
//! Search. Refinement is greedy and its outcome sensitive to its choices, so it is run as a
//! fixed portfolio of strategies from the same start (after the first moves), stopping at the
//! first that leaves no bad tet and keeping the best otherwise: (1) aggressive rounds — every
//! bad tet gets the split leaving the fewest bad tets around its new vertex — then careful
//! rounds from the best state reached; (2) careful rounds only — a split is made only if it
//! reduces the bad tets around its edge, or when no split does, keeps their number, or when
//! none does either, any; (3) aggressive rounds choosing by that local change, then careful.
//! Each phase ends in the best state it reached (a round that makes things worse is undone,
//! [`Fix::Rollback`]), so a part is never left worse than after the first moves.
//!
//! Termination: per phase at most `max_rounds` rounds, `max_added` new vertices in all, 6
//! rounds without a new best count, and a stop when the bad tets exceed twice the best count
//! plus 8 (diverging); what is left is reported ([`super::BallMap::bad_tets`]), never hidden.
//!
//! Cost per round: O(k·d) for the sweeps (`k` bad tets, degree `d`), one LP over the O(k·d^r)
//! vertices of the neighbourhood, one 4-unknown LP per relocated vertex, O(d) per split.

use super::refine::{Refiner, Split};
use super::{direction, tet_sign, Fix};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{cross, dot, sub, Point, TET_FACES};
use std::collections::BTreeSet;

/// Relative margin asked of every tet by the joint radial LP.
const KAPPA: f64 = 1e-4;
/// Cost of leaving a tet's margin unmet, per unit of relative margin (moving an inverse
/// radius by its own value costs 1).
const PENALTY: f64 = 100.0 / KAPPA;
/// Rounds without a new best count after which refinement stops.
const STALL_ROUNDS: usize = 6;
/// Refinement stops when the bad tets exceed twice the best count plus this.
const DIVERGE_SLACK: usize = 8;

/// Limits of [`State::fix`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Limits {
    pub max_rounds: usize,
    pub max_added: usize,
    pub lp_rings: usize,
}

/// The map under construction.
#[derive(Clone)]
pub(crate) struct State {
    pub mesh: Refiner,
    /// The pole's vertex id (mapped to the origin).
    pub pole: u32,
    pub pole_pos: Point,
    /// Unit direction of each vertex's image (`[0; 3]` at the pole).
    pub dirs: Vec<Point>,
    /// Inverse radius of each vertex's image (`∞` at the pole).
    pub s: Vec<f64>,
    pub mapped: Vec<Point>,
    pub splits: Vec<[u32; 2]>,
}

#[inline]
fn scale(r: f64, u: &Point) -> Point {
    [r * u[0], r * u[1], r * u[2]]
}

#[inline]
fn norm(a: &Point) -> f64 {
    dot(a, a).sqrt()
}

impl State {
    /// The map `F(v) = radii[v] · (v − pole)/|v − pole|` on `mesh`.
    pub fn new(mesh: Refiner, pole: u32, pole_pos: Point, radii: &[f64]) -> State {
        let dirs: Vec<Point> = mesh.orig.iter().map(|p| direction(p, &pole_pos)).collect();
        // A computed radius outside (0, 1) at an interior vertex (a poor fit) is clamped into
        // it, so that every free inverse radius is finite (the exact checks then decide).
        let radii: Vec<f64> = radii
            .iter()
            .enumerate()
            .map(|(v, &r)| {
                if v as u32 == pole || mesh.is_boundary[v] || (r > 0.0 && r < 1.0) {
                    r
                } else if r >= 1.0 {
                    1.0 - 1e-6
                } else {
                    1e-6
                }
            })
            .collect();
        let mapped = dirs.iter().zip(&radii).map(|(u, &r)| scale(r, u)).collect();
        let s = radii
            .iter()
            .map(|&r| if r > 0.0 { 1.0 / r } else { f64::INFINITY })
            .collect();
        State {
            mesh,
            pole,
            pole_pos,
            dirs,
            s,
            mapped,
            splits: Vec::new(),
        }
    }

    pub fn orig(&self) -> &[Point] {
        &self.mesh.orig
    }

    #[inline]
    fn is_free(&self, v: u32) -> bool {
        v != self.pole && !self.mesh.is_boundary[v as usize]
    }

    fn recheck(&self, tets: &[u32], bad: &mut BTreeSet<u32>) {
        for &t in tets {
            if tet_sign(&self.mapped, &self.mesh.tets[t as usize]) == Sign::Positive {
                bad.remove(&t);
            } else {
                bad.insert(t);
            }
        }
    }

    /// Number of non-positive tets around `v` (exact).
    fn bad_around(&self, v: u32) -> usize {
        self.mesh.vertex_tets[v as usize]
            .iter()
            .filter(|&&t| tet_sign(&self.mapped, &self.mesh.tets[t as usize]) != Sign::Positive)
            .count()
    }

    /// Move `v` along its ray to inverse radius `s`.
    fn set_s(&mut self, v: u32, s: f64) {
        self.s[v as usize] = s;
        self.mapped[v as usize] = scale(1.0 / s, &self.dirs[v as usize]);
    }

    /// Move `v` to the ball point `x` (`x ≠ 0`).
    pub fn set_pos(&mut self, v: u32, x: Point) {
        let r = norm(&x);
        self.dirs[v as usize] = [x[0] / r, x[1] / r, x[2] / r];
        self.s[v as usize] = 1.0 / r;
        self.mapped[v as usize] = x;
    }

    /// Volume coefficients of tet `t` (see the module doc).
    fn coefficients(&self, t: u32) -> [f64; 4] {
        let tet = &self.mesh.tets[t as usize];
        volume_coefficients([
            &self.dirs[tet[0] as usize],
            &self.dirs[tet[1] as usize],
            &self.dirs[tet[2] as usize],
            &self.dirs[tet[3] as usize],
        ])
    }

    /// The inverse radius for `v` nearest to its current value inside the interval that
    /// makes all its tets positive (with a relative margin), if one exists and differs.
    fn interval_value(&self, v: u32) -> Option<f64> {
        const ETA: f64 = 1e-7;
        let mut lo = 1.0f64;
        let mut hi = f64::INFINITY;
        for &t in &self.mesh.vertex_tets[v as usize] {
            let tet = self.mesh.tets[t as usize];
            if tet.contains(&self.pole) {
                continue;
            }
            let c = self.coefficients(t);
            let k = tet.iter().position(|&x| x == v)?;
            let mut rest = 0.0;
            let mut rabs = 0.0;
            for i in 0..4 {
                if i != k {
                    let x = self.s[tet[i] as usize] * c[i];
                    rest += x;
                    rabs += x.abs();
                }
            }
            let need = -rest + ETA * rabs;
            if c[k] > 0.0 {
                lo = lo.max(need / c[k]);
            } else if c[k] < 0.0 {
                hi = hi.min(need / c[k]);
            } else if need >= 0.0 {
                return None;
            }
        }
        if lo.is_nan() || hi.is_nan() || lo >= hi || !lo.is_finite() {
            return None;
        }
        let (a, b) = if hi.is_finite() {
            (lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo))
        } else {
            (lo * 1.05, f64::INFINITY)
        };
        let cur = self.s[v as usize];
        let s_new = cur.clamp(a, b);
        if s_new == cur || !s_new.is_finite() {
            None
        } else {
            Some(s_new)
        }
    }

    /// Gauss–Seidel sweeps of single-vertex radial moves over the vertices of bad tets.
    /// Returns the number of distinct vertices moved.
    fn radial_sweeps(&mut self, bad: &mut BTreeSet<u32>) -> usize {
        let mut moved = BTreeSet::new();
        for _sweep in 0..8 {
            if bad.is_empty() {
                break;
            }
            let mut progress = false;
            for v in self.free_vertices_of(bad) {
                let before = self.bad_around(v);
                if before == 0 {
                    continue;
                }
                let Some(s_new) = self.interval_value(v) else {
                    continue;
                };
                let old = self.s[v as usize];
                self.set_s(v, s_new);
                if self.bad_around(v) < before {
                    let around = self.mesh.vertex_tets[v as usize].clone();
                    self.recheck(&around, bad);
                    moved.insert(v);
                    progress = true;
                } else {
                    self.set_s(v, old);
                }
            }
            if !progress {
                break;
            }
        }
        moved.len()
    }

    /// Free vertices of the listed tets, ascending.
    fn free_vertices_of(&self, tets: &BTreeSet<u32>) -> Vec<u32> {
        let mut vs: BTreeSet<u32> = BTreeSet::new();
        for &t in tets {
            for &v in &self.mesh.tets[t as usize] {
                if self.is_free(v) {
                    vs.insert(v);
                }
            }
        }
        vs.into_iter().collect()
    }

    /// The joint radial LP (see the module doc) over the free vertices of the bad tets and
    /// `rings` rings around them. Kept only if the exact re-check shows fewer bad tets.
    /// Returns the number of vertices moved.
    fn radial_lp(&mut self, bad: &mut BTreeSet<u32>, rings: usize) -> usize {
        use highs::{HighsModelStatus, RowProblem, Sense};
        let mut var: BTreeSet<u32> = self.free_vertices_of(bad).into_iter().collect();
        if var.is_empty() {
            return 0;
        }
        for _ in 0..rings {
            let mut next = var.clone();
            for &v in &var {
                for &t in &self.mesh.vertex_tets[v as usize] {
                    for &w in &self.mesh.tets[t as usize] {
                        if self.is_free(w) {
                            next.insert(w);
                        }
                    }
                }
            }
            var = next;
        }
        let vars: Vec<u32> = var.iter().copied().collect();
        let mut col_of = std::collections::HashMap::with_capacity(vars.len());
        let mut pb = RowProblem::default();
        let mut cols = Vec::with_capacity(vars.len());
        for (k, &v) in vars.iter().enumerate() {
            let cur = self.s[v as usize];
            let sv = pb.add_column(0.0, (1.0 + 1e-6)..=1e6);
            let dp = pb.add_column(1.0 / cur, 0.0..);
            let dm = pb.add_column(1.0 / cur, 0.0..);
            pb.add_row(cur..=cur, [(sv, 1.0), (dp, -1.0), (dm, 1.0)]);
            col_of.insert(v, k);
            cols.push(sv);
        }
        let mut tets: BTreeSet<u32> = BTreeSet::new();
        for &v in &vars {
            for &t in &self.mesh.vertex_tets[v as usize] {
                if !self.mesh.tets[t as usize].contains(&self.pole) {
                    tets.insert(t);
                }
            }
        }
        for &t in &tets {
            let tet = self.mesh.tets[t as usize];
            let c = self.coefficients(t);
            let n: f64 = (0..4).map(|i| (c[i] * self.s[tet[i] as usize]).abs()).sum();
            if !(n > 0.0 && n.is_finite()) {
                continue;
            }
            let nu: f64 = (0..4).map(|i| c[i] * self.s[tet[i] as usize]).sum::<f64>() / n;
            let kappa = if bad.contains(&t) || nu.is_nan() || nu <= 0.0 {
                KAPPA
            } else {
                KAPPA.min(nu)
            };
            let mut row = Vec::with_capacity(5);
            let mut fixed = 0.0;
            for i in 0..4 {
                let v = tet[i];
                match col_of.get(&v) {
                    Some(&k) => row.push((cols[k], c[i] / n)),
                    None => fixed += c[i] / n * self.s[v as usize],
                }
            }
            if !fixed.is_finite() || row.iter().any(|r| !r.1.is_finite()) {
                continue;
            }
            let slack = pb.add_column(PENALTY, 0.0..);
            row.push((slack, 1.0));
            pb.add_row((kappa - fixed).., row);
        }
        let Ok(mut model) = pb.try_optimise(Sense::Minimise) else {
            return Default::default();
        };
        model.make_quiet();
        // Sequential simplex: the same answer whatever the machine's thread count. The
        // `threads` option is deliberately not set: HiGHS refuses to run (error status) when it
        // differs from the global scheduler's, which the guard ILP initializes first in a
        // pipeline run — every LP here then silently failed.
        let _ = model.try_set_option("parallel", "off");
        let _ = model.try_set_option("primal_feasibility_tolerance", 1e-9);
        let Ok(solved) = model.try_solve() else {
            return Default::default();
        };
        if solved.status() != HighsModelStatus::Optimal {
            return 0;
        }

        let sol = solved.get_solution();
        let x = sol.columns();
        let old: Vec<f64> = vars.iter().map(|&v| self.s[v as usize]).collect();
        let mut changed = Vec::new();
        for (k, &v) in vars.iter().enumerate() {
            let s = x[3 * k];
            if s.is_finite() && s > 1.0 && (s - old[k]).abs() > 1e-12 * old[k] {
                self.set_s(v, s);
                changed.push(k);
            }
        }
        if changed.is_empty() {
            return 0;
        }
        let mut touched: BTreeSet<u32> = BTreeSet::new();
        for &k in &changed {
            touched.extend(self.mesh.vertex_tets[vars[k] as usize].iter().copied());
        }
        let touched: Vec<u32> = touched.into_iter().collect();
        let mut trial = bad.clone();
        self.recheck(&touched, &mut trial);
        if trial.len() < bad.len() {
            *bad = trial;
            changed.len()
        } else {
            for &k in &changed {
                self.set_s(vars[k], old[k]);
            }
            0
        }
    }

    /// Chebyshev centre of the kernel of `v`'s link in the ball (the positions making all
    /// its tets positive with its neighbours fixed), with its radius, when it has an
    /// interior.
    fn kernel_point(&self, v: u32) -> Option<(Point, f64)> {
        let mut faces = Vec::with_capacity(self.mesh.vertex_tets[v as usize].len());
        for &t in &self.mesh.vertex_tets[v as usize] {
            let tet = self.mesh.tets[t as usize];
            let k = tet.iter().position(|&w| w == v)?;
            let f = TET_FACES[k];
            faces.push([
                self.mapped[tet[f[0]] as usize],
                self.mapped[tet[f[1]] as usize],
                self.mapped[tet[f[2]] as usize],
            ]);
        }
        chebyshev_centre(&faces)
    }

    /// Sweeps of vertex relocation over the free vertices of bad tets. Returns the number of
    /// distinct vertices moved.
    fn relocation_sweeps(&mut self, bad: &mut BTreeSet<u32>) -> usize {
        let mut moved = BTreeSet::new();
        for _sweep in 0..4 {
            if bad.is_empty() {
                break;
            }
            let mut progress = false;
            for v in self.free_vertices_of(bad) {
                let before = self.bad_around(v);
                if before == 0 {
                    continue;
                }
                let Some((p, _)) = self.kernel_point(v) else {
                    continue;
                };
                let old = (
                    self.dirs[v as usize],
                    self.s[v as usize],
                    self.mapped[v as usize],
                );
                self.set_pos(v, p);
                if self.bad_around(v) < before {
                    let around = self.mesh.vertex_tets[v as usize].clone();
                    self.recheck(&around, bad);
                    moved.insert(v);
                    progress = true;
                } else {
                    self.dirs[v as usize] = old.0;
                    self.s[v as usize] = old.1;
                    self.mapped[v as usize] = old.2;
                }
            }
            if !progress {
                break;
            }
        }
        moved.len()
    }

    /// Radial sweeps, joint LP and relocation until none of them helps; records the fixes.
    fn smooth(&mut self, bad: &mut BTreeSet<u32>, rings: usize, fixes: &mut Vec<Fix>) {
        for _pass in 0..4 {
            if bad.is_empty() {
                return;
            }
            let start = bad.len();
            let before = bad.len();
            let moved = self.radial_sweeps(bad);
            if moved > 0 {
                fixes.push(Fix::RadialRepair {
                    vertices_moved: moved,
                    bad_before: before,
                    bad_after: bad.len(),
                });
            }
            if !bad.is_empty() {
                let before = bad.len();
                let moved = self.radial_lp(bad, rings);
                if moved > 0 {
                    fixes.push(Fix::JointRadialRepair {
                        vertices_moved: moved,
                        bad_before: before,
                        bad_after: bad.len(),
                    });
                }
            }
            if !bad.is_empty() {
                let before = bad.len();
                let moved = self.relocation_sweeps(bad);
                if moved > 0 {
                    fixes.push(Fix::Relocate {
                        vertices_moved: moved,
                        bad_before: before,
                        bad_after: bad.len(),
                    });
                }
            }
            if bad.len() >= start {
                return;
            }
        }
    }

    /// The edges of bad tet `t` in the order refinement tries them. A tet with four
    /// boundary vertices: first the edges shared by two of its boundary faces (a ridge whose
    /// chord dihedral is reflex — bisecting it makes the halves locally Delaunay-like), then
    /// the other edges of its boundary faces, then interior edges; any other tet: interior
    /// edges first (the midpoint is a free vertex), then boundary edges. Longest in ball
    /// space first within each class, ties by vertex ids.
    fn edge_order(&self, t: u32) -> Vec<(u32, u32)> {
        let tet = self.mesh.tets[t as usize];
        let flags = self.mesh.bflags[t as usize];
        let all_fixed = tet.iter().all(|&v| !self.is_free(v));
        let mut edges: Vec<(u8, f64, u32, u32)> = Vec::with_capacity(6);
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (tet[i].min(tet[j]), tet[i].max(tet[j]));
                let d = sub(&self.mapped[a as usize], &self.mapped[b as usize]);
                // Boundary faces of this tet containing the edge: local faces k ∉ {i, j}.
                let in_faces = (0..4)
                    .filter(|&k| k != i && k != j && flags & (1 << k) != 0)
                    .count();
                let class = if all_fixed {
                    match in_faces {
                        2 => 0,
                        1 => 1,
                        _ => {
                            let around = self.mesh.edge_tets(a, b);
                            if self.mesh.edge_on_boundary(a, b, &around) {
                                3
                            } else {
                                2
                            }
                        }
                    }
                } else {
                    let around = self.mesh.edge_tets(a, b);
                    u8::from(self.mesh.edge_on_boundary(a, b, &around))
                };
                edges.push((class, dot(&d, &d), a, b));
            }
        }
        edges.sort_by(|x, y| {
            x.0.cmp(&y.0)
                .then(y.1.total_cmp(&x.1))
                .then((x.2, x.3).cmp(&(y.2, y.3)))
        });
        edges.into_iter().map(|e| (e.2, e.3)).collect()
    }

    /// Plan the bisection of edge `(a, b)` without applying it: `None` when the split is not
    /// valid; otherwise the image of the new vertex and the number of non-positive tets
    /// around it. A boundary midpoint is radially projected; an interior one goes to the
    /// best of its harmonic image, the ball-space midpoint of the edge (which keeps every
    /// positive tet around the edge positive) and the Chebyshev centre of the kernel of its
    /// link (see the module doc).
    fn plan_split(
        &self,
        a: u32,
        b: u32,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    ) -> Option<Plan> {
        if !self.mesh.split_is_valid(a, b, Some(&self.pole_pos)) {
            return None;
        }
        let around = self.mesh.edge_tets(a, b);
        let on_boundary = self.mesh.edge_on_boundary(a, b, &around);
        let mp = self.mesh.midpoint(a, b);
        let u = direction(&mp, &self.pole_pos);
        // Children of the tets around the edge: (tet, replaced vertex).
        let bad_children = |x: &Point| {
            let mut n = 0;
            for &t in &around {
                let old = self.mesh.tets[t as usize];
                for rep in [a, b] {
                    let p = |i: usize| {
                        if old[i] == rep {
                            x
                        } else {
                            &self.mapped[old[i] as usize]
                        }
                    };
                    if orient3d(p(0), p(1), p(2), p(3)) != Sign::Positive {
                        n += 1;
                    }
                }
            }
            n
        };
        if on_boundary {
            return Some(Plan {
                a,
                b,
                pos: u,
                boundary: true,
                bad: bad_children(&u),
            });
        }
        let (ra, rb) = (1.0 / self.s[a as usize], 1.0 / self.s[b as usize]);
        let r = new_radius(&mp, ra, rb);
        let r = if r > 0.0 && r < 1.0 {
            r
        } else {
            (0.5 * (ra + rb)).clamp(1e-6, 1.0 - 1e-6)
        };
        let mut best = Plan {
            a,
            b,
            pos: scale(r, &u),
            boundary: false,
            bad: 0,
        };
        best.bad = bad_children(&best.pos);
        if best.bad == 0 {
            return Some(best);
        }
        let (xa, xb) = (self.mapped[a as usize], self.mapped[b as usize]);
        let mid = [
            0.5 * (xa[0] + xb[0]),
            0.5 * (xa[1] + xb[1]),
            0.5 * (xa[2] + xb[2]),
        ];
        if norm(&mid) > 0.0 && norm(&mid) < 1.0 {
            let n = bad_children(&mid);
            if n < best.bad {
                best.pos = mid;
                best.bad = n;
            }
        }
        if best.bad > 0 {
            let mut faces = Vec::with_capacity(2 * around.len());
            for &t in &around {
                let old = self.mesh.tets[t as usize];
                for rep in [a, b] {
                    let k = old.iter().position(|&x| x == rep).unwrap_or(0);
                    let f = TET_FACES[k];
                    faces.push([
                        self.mapped[old[f[0]] as usize],
                        self.mapped[old[f[1]] as usize],
                        self.mapped[old[f[2]] as usize],
                    ]);
                }
            }
            if let Some((p, _)) = chebyshev_centre(&faces) {
                let n = bad_children(&p);
                if n < best.bad {
                    best.pos = p;
                    best.bad = n;
                }
            }
        }
        Some(best)
    }

    /// Apply a planned split.
    fn apply(&mut self, plan: &Plan) -> Option<Split> {
        let split = self.mesh.split(plan.a, plan.b)?;
        self.splits.push([plan.a, plan.b]);
        let x = plan.pos;
        let r = norm(&x);
        self.dirs.push([x[0] / r, x[1] / r, x[2] / r]);
        self.s.push(if plan.boundary { 1.0 } else { 1.0 / r });
        self.mapped.push(x);
        Some(split)
    }

    /// Bisect one edge of every bad tet (see the module doc). Returns the numbers of
    /// interior and boundary edges split.
    fn refine_pass(
        &mut self,
        bad: &mut BTreeSet<u32>,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
        budget: usize,
        slack: i64,
        by_gain: bool,
    ) -> (usize, usize) {
        let list: Vec<u32> = bad.iter().copied().collect();
        let (mut interior, mut boundary) = (0, 0);
        for t in list {
            if interior + boundary >= budget {
                break;
            }
            if !bad.contains(&t) {
                continue;
            }
            // Every valid split of the tet's edges, planned; the one with the smallest change
            // in bad tets around the edge wins (ties: the order of `edge_order`); it is made
            // only if that change is below `slack` (0: strictly fewer bad tets; MAX: any).
            let mut best: Option<(i64, Plan)> = None;
            for (a, b) in self.edge_order(t) {
                if let Some(p) = self.plan_split(a, b, new_radius) {
                    let before = self
                        .mesh
                        .edge_tets(a, b)
                        .iter()
                        .filter(|x| bad.contains(x))
                        .count();
                    let gain = p.bad as i64 - before as i64;
                    // `by_gain`: the smallest change wins; otherwise the fewest bad left.
                    let key = if by_gain { gain } else { p.bad as i64 };
                    if best.as_ref().map_or(true, |q| key < q.0) {
                        best = Some((key, p));
                    }
                    if best.as_ref().is_some_and(|q| q.1.bad == 0) {
                        break;
                    }
                }
            }
            let Some((key, plan)) = best else {
                continue;
            };
            if slack != i64::MAX && key >= slack {
                continue;
            }
            let Some(split) = self.apply(&plan) else {
                continue;
            };
            if plan.boundary {
                boundary += 1;
            } else {
                interior += 1;
            }
            self.recheck(&split.tets, bad);
        }
        (interior, boundary)
    }

    /// Moves, then rounds of refinement + moves, recording the fixes (see the module doc).
    pub fn fix(
        &mut self,
        bad: Vec<u32>,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
        limits: Limits,
        fixes: &mut Vec<Fix>,
    ) {
        self.mesh.build_vertex_tets();
        let mut bad: BTreeSet<u32> = bad.into_iter().collect();
        self.smooth(&mut bad, limits.lp_rings, fixes);
        if bad.is_empty() {
            return;
        }
        // Refinement is a greedy search whose outcome is sensitive to its choices: a fixed
        // portfolio of strategies is tried in order from the same start, stopping at the
        // first that leaves no bad tet, keeping the best (first on ties) otherwise.
        // A strategy is a list of phases `(slacks, by_gain)`, each run from the best state
        // of the previous one (see `refine_rounds`).
        const ANY: i64 = i64::MAX;
        let strategies: [&[(&[i64], bool)]; 3] = [
            // Aggressive rounds (one split per bad tet), then careful ones.
            &[(&[ANY], false), (&[0, 1, ANY], true)],
            // Careful rounds only.
            &[(&[0, 1, ANY], true)],
            // Aggressive rounds choosing by local gain, then careful ones.
            &[(&[ANY], true), (&[0, 1, ANY], true)],
        ];
        let start = (self.clone(), bad.clone());
        let mut best: Option<(State, BTreeSet<u32>, Vec<Fix>)> = None;
        for strategy in strategies {
            let (mut state, mut set) = (start.0.clone(), start.1.clone());
            let mut log = fixes.clone();
            let (mut added, mut round) = (0, 0);
            for &(slacks, by_gain) in strategy {
                if set.is_empty() {
                    break;
                }
                state.refine_rounds(
                    &mut set, new_radius, limits, slacks, by_gain, &mut added, &mut round, &mut log,
                );
            }
            let done = set.is_empty();
            if best.as_ref().map_or(true, |b| set.len() < b.1.len()) {
                best = Some((state, set, log));
            }
            if done {
                break;
            }
        }
        if let Some((state, _, log)) = best {
            *self = state;
            *fixes = log;
        }
    }

    /// Rounds of refinement + moves (at most `limits.max_rounds`), ending in the best state
    /// reached. In each round the first slack of `slacks` that allows a split is used (see
    /// [`State::refine_pass`]).
    #[allow(clippy::too_many_arguments)]
    fn refine_rounds(
        &mut self,
        bad: &mut BTreeSet<u32>,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
        limits: Limits,
        slacks: &[i64],
        by_gain: bool,
        added: &mut usize,
        round: &mut usize,
        fixes: &mut Vec<Fix>,
    ) {
        let mut best = bad.len();
        // The state with the fewest bad tets so far (with its bad set and the length of the
        // fix log then): a refinement round can make things worse, and the result is the
        // best state reached, not the last one.
        let mut snapshot: Option<(State, BTreeSet<u32>, usize)> = None;
        let mut stalled = 0;
        for _ in 0..limits.max_rounds {
            if bad.is_empty() || *added >= limits.max_added || stalled >= STALL_ROUNDS {
                break;
            }
            if snapshot.as_ref().map_or(true, |s| bad.len() < s.1.len()) {
                snapshot = Some((self.clone(), bad.clone(), fixes.len()));
            }
            *round += 1;
            let before = bad.len();
            let mut done = (0, 0);
            for &slack in slacks {
                done = self.refine_pass(bad, new_radius, limits.max_added - *added, slack, by_gain);
                if done.0 + done.1 > 0 {
                    break;
                }
            }
            let (interior, boundary) = done;
            *added += interior + boundary;
            if interior + boundary == 0 {
                break;
            }
            let after_split = bad.len();
            self.smooth(bad, limits.lp_rings, fixes);
            fixes.push(Fix::Refine {
                round: *round,
                edges_split: interior + boundary,
                boundary_edges_split: boundary,
                bad_before: before,
                bad_after_split: after_split,
                bad_after: bad.len(),
            });
            if bad.len() < best {
                best = bad.len();
                stalled = 0;
            } else {
                stalled += 1;
                if bad.len() > 2 * best + DIVERGE_SLACK {
                    // Diverging (every split adding bad tets): more rounds only cost time.
                    break;
                }
            }
        }
        if let Some((state, set, nfix)) = snapshot {
            if set.len() < bad.len() {
                *self = state;
                fixes.truncate(nfix);
                fixes.push(Fix::Rollback {
                    bad_before: bad.len(),
                    bad_after: set.len(),
                });
                *bad = set;
            }
        }
    }
}

/// A planned edge bisection: the new vertex's image and the bad tets it leaves around it.
struct Plan {
    a: u32,
    b: u32,
    pos: Point,
    boundary: bool,
    bad: usize,
}

/// Chebyshev centre (and radius) of `{x : x strictly on the inner side of every face}`
/// (faces outward-oriented, right-hand rule), inside the unit ball, when that set has an
/// interior: one LP in `(x, ρ)` (HiGHS, sequential).
fn chebyshev_centre(faces: &[[Point; 3]]) -> Option<(Point, f64)> {
    use highs::{HighsModelStatus, RowProblem, Sense};
    let mut pb = RowProblem::default();
    let x = pb.add_column(0.0, -1.0..=1.0);
    let y = pb.add_column(0.0, -1.0..=1.0);
    let z = pb.add_column(0.0, -1.0..=1.0);
    let r = pb.add_column(-1.0, -1.0..=1.0);
    for q in faces {
        let n = cross(&sub(&q[1], &q[0]), &sub(&q[2], &q[0]));
        let l = norm(&n);
        if !(l > 0.0 && l.is_finite()) {
            return None;
        }
        let n = [n[0] / l, n[1] / l, n[2] / l];
        // n·p + ρ ≤ n·q0
        pb.add_row(
            ..=dot(&n, &q[0]),
            [(x, n[0]), (y, n[1]), (z, n[2]), (r, 1.0)],
        );
    }
    let Ok(mut model) = pb.try_optimise(Sense::Minimise) else {
        return Default::default();
    };
    model.make_quiet();
    let _ = model.try_set_option("parallel", "off");
    let Ok(solved) = model.try_solve() else {
        return Default::default();
    };
    if solved.status() != HighsModelStatus::Optimal {
        return None;
    }
    let sol = solved.get_solution();
    let c = sol.columns();
    let p = [c[0], c[1], c[2]];
    let rp = norm(&p);
    if c[3].is_nan() || c[3] <= 0.0 || !(rp > 0.0 && rp < 1.0) {
        return None;
    }
    Some((p, c[3]))
}

/// Coefficients `cᵢ = (−1)ⁱ det(u_j, u_k, u_l)`: the mapped tet is positive iff
/// `Σ cᵢ sᵢ > 0` (`sᵢ` inverse radii).
#[inline]
pub(crate) fn volume_coefficients(u: [&Point; 4]) -> [f64; 4] {
    let mut c = [0.0; 4];
    for i in 0..4 {
        let o: [usize; 3] = match i {
            0 => [1, 2, 3],
            1 => [0, 2, 3],
            2 => [0, 1, 3],
            _ => [0, 1, 2],
        };
        let m = det3(u[o[0]], u[o[1]], u[o[2]]);
        c[i] = if i % 2 == 0 { m } else { -m };
    }
    c
}

#[inline]
fn det3(a: &Point, b: &Point, c: &Point) -> f64 {
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::tet_volume;

    #[test]
    fn inverse_radius_volume_identity() {
        // vol(r_i u_i) · Π s_i == Σ s_i (−1)^i det(others)/6, for random data.
        let u: [Point; 4] = [
            [0.6, 0.8, 0.0],
            [0.0, 0.6, 0.8],
            [0.8, 0.0, 0.6],
            [-0.48, 0.6, 0.64],
        ];
        let r = [0.9, 0.7, 0.4, 0.55];
        let p: Vec<Point> = (0..4).map(|i| scale(r[i], &u[i])).collect();
        let vol = tet_volume(&p[0], &p[1], &p[2], &p[3]);
        let s: Vec<f64> = r.iter().map(|x| 1.0 / x).collect();
        let c = volume_coefficients([&u[0], &u[1], &u[2], &u[3]]);
        let f: f64 = (0..4).map(|i| s[i] * c[i]).sum();
        let lhs = vol * s.iter().product::<f64>() * 6.0;
        assert!((lhs - f).abs() < 1e-12 * f.abs().max(1.0), "{lhs} vs {f}");
        // Σ cᵢ uᵢ = 0: adding a linear function of the direction to s keeps every sign.
        for k in 0..3 {
            let z: f64 = (0..4).map(|i| c[i] * u[i][k]).sum();
            assert!(z.abs() < 1e-12, "{z}");
        }
    }
}
