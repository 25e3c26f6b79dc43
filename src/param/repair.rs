//! Fixing inverted or flat mapped tets: radial repair, then conforming edge bisection.
//!
//! Radial repair. With the directions `uᵢ = (pᵢ − g)/|pᵢ − g|` fixed and `F(pᵢ) = rᵢuᵢ`, the
//! signed volume of a mapped tet times `s₀s₁s₂s₃` (`sᵢ = 1/rᵢ`) is
//! `Σᵢ sᵢ (−1)ⁱ det(u_j, u_k, u_l)` (rows `j < k < l`, `≠ i`): *linear* in the inverse radii.
//! So, the other radii fixed, the values of `s_v` that make every tet around an interior
//! vertex `v` positive form an interval, intersected with `s_v > 1` (strictly inside the
//! ball). A vertex of a bad tet is moved to the point of that interval nearest to its harmonic
//! value, with a margin; every changed tet is re-checked with the exact `orient3d`.
//! Tets around the guard (`F(g) = 0`) have a sign that depends on directions only and are
//! left to refinement, as are tets with all vertices on the boundary (radius fixed to 1).
//! When single-vertex moves are not enough (neighbouring vertices must move together), a
//! linear program (HiGHS, sequential) chooses the inverse radii of the vertices of the bad
//! tets and rings around them jointly (four rings at first, one in the refinement rounds):
//! minimize the relative L1 distance to the harmonic values subject to
//! `Σ cᵢsᵢ ≥ 1e-7·Σ|cᵢ|sᵢ` for every tet around them (soft, with a penalty, so the LP is
//! always feasible) and `sᵢ > 1`. The penalty per unit of violation (rows normalized by
//! `Σ|cᵢ|sᵢ`) is [`LP_PENALTY`] = 1e4; the portfolio's last members use
//! [`FIRM_LP_PENALTY`] = 1e7, because on coarse, thin parts the radii near the sphere differ
//! by ~1e-3 and a near-flat tet left inverted costs less at 1e4 than the moves that fix it
//! (cheburashka.msh part 8: 10 tets left by the first LP at 1e4, none at 1e7); the firm LP is
//! slower (the first LP of fandisk part 0: 21 s at 1e4, 89 s at 1e7), so it is not the
//! default. The variables split into regions that share no tet; each
//! region is its own LP, and its result is kept only if the exact re-check shows fewer bad
//! tets there.
//!
//! Refinement. One edge of each tet still bad is bisected, chosen by an [`EdgeRule`]; every
//! tet around the edge is split in two, so the mesh stays conforming. A split is made only if
//! both children are positively oriented in the original space and the halves of boundary
//! faces keep the guard strictly on their inner side (exact checks); the new vertex is a
//! boundary vertex (radius 1) iff the edge is on the boundary, otherwise its radius is the
//! radial coordinate at the midpoint. Splits are recorded so that [`super::verify()`] can
//! replay them. Before the repairs, [`State::split_fixed_pairs`] can bisect every interior
//! edge whose two ends are on the boundary: a tet with four boundary vertices has a fixed
//! image, and three boundary vertices that are not a boundary face can demand a radius no
//! free vertex can take; after the split both are rare. Rounds of refinement + repair stop
//! after [`STALL_ROUNDS`] without a new best, and the best state seen is kept
//! ([`super::Fix::Rollback`]).
//!
//! Why this is hand-written: no crate untangles a tet mesh under a fixed-direction
//! constraint; the LP itself is HiGHS.
//!
//! Cost: O(k · d) for `k` bad tets and vertex degree `d` per sweep; one LP over the O(k·d⁴)
//! vertices and tets of the neighbourhood per round; refinement O(d) per split plus O(n) to
//! build the vertex→tet lists once.

use super::{direction, tet_sign, Fix, Prepared};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh, TET_FACES};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// Work units charged per edge bisection of a refinement round (its re-mapping and exact
/// re-checks; the LPs that follow are charged by their size).
const SPLIT_COST: u64 = 20;

/// Work units charged per joint LP on top of its rows (HiGHS' set-up and the re-checks make
/// many small LPs cost more than their rows say).
const LP_COST: u64 = 1000;

/// An LP's simplex iterations are charged `rows / ITER_ROWS` units each (an iteration costs
/// about as much as its rows; the iteration limit given to HiGHS is what the budget can
/// still pay, so one LP cannot overrun it).
const ITER_ROWS: u64 = 100;

/// Work units charged per refinement round on top of its bisections.
const ROUND_COST: u64 = 1000;

/// The budget of the repairs of one part: deterministic work units (every joint LP is
/// charged its rows + variables + [`LP_COST`] and its simplex iterations × rows /
/// [`ITER_ROWS`], every refinement round [`ROUND_COST`] +
/// [`SPLIT_COST`] per bisection) and, as a safety net, a
/// wall-clock deadline (also passed to HiGHS as its time limit). Shared by every member of
/// the portfolio and every moved guard: when it is spent the repairs stop and the caller
/// falls back to the cone map. Work units keep results identical across machines and thread
/// counts; only a part that reaches the deadline (recorded, [`super::Fix::BudgetSpent`]) may
/// end differently elsewhere.
#[derive(Debug)]
pub(crate) struct Budget {
    units: std::sync::atomic::AtomicU64,
    deadline: Option<std::time::Instant>,
}

impl Budget {
    pub fn new(units: u64, seconds: f64) -> Budget {
        Budget {
            units: std::sync::atomic::AtomicU64::new(units),
            deadline: (seconds > 0.0 && seconds.is_finite())
                .then(|| std::time::Instant::now() + std::time::Duration::from_secs_f64(seconds)),
        }
    }

    #[cfg(test)]
    pub fn unlimited() -> Budget {
        Budget::new(u64::MAX, 0.0)
    }

    /// Seconds left before the deadline (infinite without one).
    pub fn seconds_left(&self) -> f64 {
        self.deadline.map_or(f64::INFINITY, |d| {
            d.saturating_duration_since(std::time::Instant::now())
                .as_secs_f64()
        })
    }

    pub fn exhausted(&self) -> bool {
        self.left() == 0 || self.seconds_left() <= 0.0
    }

    pub fn left(&self) -> u64 {
        self.units.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Pay `units` if they are left and the deadline is not passed (true), else empty the
    /// budget (false).
    pub fn charge(&self, units: u64) -> bool {
        let left = self.left();
        if units <= left && self.seconds_left() > 0.0 {
            self.units
                .store(left - units, std::sync::atomic::Ordering::Relaxed);
            true
        } else {
            self.units.store(0, std::sync::atomic::Ordering::Relaxed);
            false
        }
    }

    /// Pay `units`, or whatever is left.
    pub fn charge_saturating(&self, units: u64) {
        let left = self.left();
        self.units.store(
            left.saturating_sub(units),
            std::sync::atomic::Ordering::Relaxed,
        );
    }
}

/// A tet mesh under conforming edge bisection (shared by the fixer and the verifier).
#[derive(Clone)]
pub(crate) struct Refiner {
    pub orig: Vec<Point>,
    pub tets: Vec<[u32; 4]>,
    pub parent: Vec<u32>,
    /// Bit `i` set when local face `i` of the tet is a boundary face.
    pub bflags: Vec<u8>,
    pub is_boundary: Vec<bool>,
    /// Vertex → incident tets (built on first use).
    pub vertex_tets: Vec<Vec<u32>>,
}

/// What a split changed.
pub(crate) struct Split {
    pub new_vertex: u32,
    /// Tets modified or created.
    pub tets: Vec<u32>,
}

impl Refiner {
    pub fn new(part: &TetMesh, boundary_faces: &[(u32, u8)], is_boundary: Vec<bool>) -> Refiner {
        let mut bflags = vec![0u8; part.tets.len()];
        for &(t, i) in boundary_faces {
            bflags[t as usize] |= 1 << i;
        }
        Refiner {
            orig: part.positions.clone(),
            tets: part.tets.clone(),
            parent: (0..part.tets.len() as u32).collect(),
            bflags,
            is_boundary,
            vertex_tets: Vec::new(),
        }
    }

    pub fn build_vertex_tets(&mut self) {
        if !self.vertex_tets.is_empty() {
            return;
        }
        let mut vt = vec![Vec::new(); self.orig.len()];
        for (t, tet) in self.tets.iter().enumerate() {
            for &v in tet {
                vt[v as usize].push(t as u32);
            }
        }
        self.vertex_tets = vt;
    }

    /// Tets containing edge `(a, b)`, ascending.
    pub fn edge_tets(&self, a: u32, b: u32) -> Vec<u32> {
        let mut v: Vec<u32> = self.vertex_tets[a as usize]
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].contains(&b))
            .collect();
        v.sort_unstable();
        v
    }

    /// Midpoint of `a` and `b`, computed the one way the verifier also uses.
    pub fn midpoint(&self, a: u32, b: u32) -> Point {
        let p = &self.orig[a as usize];
        let q = &self.orig[b as usize];
        [
            0.5 * (p[0] + q[0]),
            0.5 * (p[1] + q[1]),
            0.5 * (p[2] + q[2]),
        ]
    }

    /// Whether the edge is on the boundary (some boundary face contains it).
    pub fn edge_on_boundary(&self, a: u32, b: u32, around: &[u32]) -> bool {
        around.iter().any(|&t| {
            let tet = &self.tets[t as usize];
            let flags = self.bflags[t as usize];
            (0..4).any(|i| flags & (1 << i) != 0 && tet[i] != a && tet[i] != b)
        })
    }

    /// The two children of tet `t` when edge `(a, b)` is split at vertex `m`.
    fn children(&self, t: u32, a: u32, b: u32, m: u32) -> ([u32; 4], u8, [u32; 4], u8) {
        let old = self.tets[t as usize];
        let ka = old.iter().position(|&x| x == a).unwrap_or(0);
        let kb = old.iter().position(|&x| x == b).unwrap_or(0);
        let flags = self.bflags[t as usize];
        let mut t1 = old;
        t1[kb] = m;
        let mut t2 = old;
        t2[ka] = m;
        (t1, flags & !(1 << ka), t2, flags & !(1 << kb))
    }

    /// Check a split without applying it: children positive in the original space and, when
    /// `pole` is given, every boundary face of the children strictly facing away from it.
    pub fn split_is_valid(&self, a: u32, b: u32, pole: Option<&Point>) -> bool {
        let around = self.edge_tets(a, b);
        if around.is_empty() {
            return false;
        }
        let m = self.midpoint(a, b);
        let mid = self.orig.len() as u32;
        let pos = |v: u32| if v == mid { &m } else { &self.orig[v as usize] };
        for &t in &around {
            let (t1, f1, t2, f2) = self.children(t, a, b, mid);
            for (c, flags) in [(t1, f1), (t2, f2)] {
                if orient3d(pos(c[0]), pos(c[1]), pos(c[2]), pos(c[3])) != Sign::Positive {
                    return false;
                }
                if let Some(g) = pole {
                    for i in 0..4 {
                        if flags & (1 << i) != 0 {
                            let f = TET_FACES[i];
                            if orient3d(pos(c[f[0]]), pos(c[f[1]]), pos(c[f[2]]), g)
                                != Sign::Negative
                            {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }

    /// Split edge `(a, b)` at its midpoint (no validity check; see [`Self::split_is_valid`]).
    /// Returns `None` when no tet contains the edge.
    pub fn split(&mut self, a: u32, b: u32) -> Option<Split> {
        let around = self.edge_tets(a, b);
        if around.is_empty() {
            return None;
        }
        let m = self.midpoint(a, b);
        let mid = self.orig.len() as u32;
        let on_boundary = self.edge_on_boundary(a, b, &around);
        self.orig.push(m);
        self.is_boundary.push(on_boundary);
        self.vertex_tets.push(Vec::new());
        let mut changed = Vec::with_capacity(2 * around.len());
        for &t in &around {
            let (t1, f1, t2, f2) = self.children(t, a, b, mid);
            let t2_id = self.tets.len() as u32;
            self.tets[t as usize] = t1;
            self.bflags[t as usize] = f1;
            self.tets.push(t2);
            self.bflags.push(f2);
            self.parent.push(self.parent[t as usize]);
            self.vertex_tets[b as usize].retain(|&x| x != t);
            self.vertex_tets[mid as usize].push(t);
            for &v in &t2 {
                self.vertex_tets[v as usize].push(t2_id);
            }
            changed.push(t);
            changed.push(t2_id);
        }
        Some(Split {
            new_vertex: mid,
            tets: changed,
        })
    }
}

/// Which edge of a bad tet refinement splits (the first valid one in this order; ties by
/// length in ball space, longest first). The rules are tried in turn (a portfolio, see
/// `finish` in the module root) because each fixes parts the others do not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdgeRule {
    /// An interior edge between two fixed (boundary) vertices, whose midpoint becomes a free
    /// vertex; then an edge of the tet's own boundary faces (a boundary face seen edge-on from
    /// the guard maps to a chord plane tilted towards the centre, and halving its edges
    /// flattens it by 4); then any other edge; last a boundary edge of a tet whose four
    /// vertices are fixed.
    BoundaryFaceFirst,
    /// An interior edge between two fixed vertices; then any edge; boundary edges of an
    /// all-fixed tet last.
    FixedPairFirst,
    /// The longest edge; for an all-fixed tet, interior edges first.
    Longest,
}

impl EdgeRule {
    /// The portfolio, in the order tried.
    pub const ALL: [EdgeRule; 3] = [
        EdgeRule::BoundaryFaceFirst,
        EdgeRule::FixedPairFirst,
        EdgeRule::Longest,
    ];
}

/// Which edges are bisected before the repairs (a dimension of the portfolio).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PreSplit {
    None,
    /// Interior edges between two boundary vertices ([`State::split_fixed_pairs`]).
    FixedPairs,
    /// Those, then every interior edge with a boundary end
    /// ([`State::split_boundary_adjacent`]; for coarse meshes).
    BoundaryAdjacent,
}

/// Refinement stops after this many rounds without a new best (and keeps the best map).
const STALL_ROUNDS: usize = 10;

/// Cost per unit of violation of a soft tet constraint in the joint LP (rows are normalized
/// by `Σ|cᵢ|sᵢ`, the objective is the relative L1 distance to the harmonic inverse radii).
/// The default: higher penalties make the large first LP slower (fandisk part 0, one LP over
/// 7300 vertices: 21 s at 1e4, 47 s at 1e5, 80 s at 1e6, 89 s at 1e7) for the same result.
pub(crate) const LP_PENALTY: f64 = 1e4;

/// The penalty of the portfolio's last members ([`super::Fix::FirmLp`]). Near the sphere of
/// a coarse, thin part, radii differ by ~1e-3 and a tet's normalized volume is of that order
/// or far less, so leaving a near-flat tet inverted costs less at [`LP_PENALTY`] than the
/// radius moves that fix it: cheburashka.msh part 8 keeps 8 inverted tets at 1e4 and has
/// none at 1e6 or 1e7 (part 20: 24 → 0 at 1e7).
pub(crate) const FIRM_LP_PENALTY: f64 = 1e7;

/// The map under construction.
#[derive(Clone)]
pub(crate) struct State {
    pub edge_rule: EdgeRule,
    /// Penalty of the soft constraints of the joint LP ([`LP_PENALTY`] unless the portfolio
    /// says otherwise).
    pub lp_penalty: f64,
    pub mesh: Refiner,
    pub guard: u32,
    pub pole: Point,
    pub dirs: Vec<Point>,
    pub radii: Vec<f64>,
    /// Harmonic radii (what repair tries to stay close to).
    pub target: Vec<f64>,
    pub mapped: Vec<Point>,
    pub splits: Vec<[u32; 2]>,
}

#[inline]
fn scale(r: f64, u: &Point) -> Point {
    [r * u[0], r * u[1], r * u[2]]
}

impl State {
    pub fn new(prep: &Prepared<'_>, radii: Vec<f64>) -> State {
        let part = prep.part;
        let dirs: Vec<Point> = part
            .positions
            .iter()
            .map(|p| direction(p, &prep.pole))
            .collect();
        let mapped = dirs.iter().zip(&radii).map(|(u, &r)| scale(r, u)).collect();
        State {
            edge_rule: EdgeRule::BoundaryFaceFirst,
            lp_penalty: LP_PENALTY,
            mesh: Refiner::new(part, &prep.boundary_faces, prep.is_boundary.clone()),
            guard: prep.guard,
            pole: prep.pole,
            dirs,
            target: radii.clone(),
            radii,
            mapped,
            splits: Vec::new(),
        }
    }

    // Accessors used by `finish`.
    pub fn orig(&self) -> &[Point] {
        &self.mesh.orig
    }

    #[inline]
    fn is_free(&self, v: u32) -> bool {
        v != self.guard && !self.mesh.is_boundary[v as usize]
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

    /// The new inverse radius for `v` that makes all its tets positive, if one exists and
    /// differs from the current one.
    fn repair_value(&self, v: u32) -> Option<f64> {
        const ETA: f64 = 1e-7;
        let mut lo = 1.0f64;
        let mut hi = f64::INFINITY;
        for &t in &self.mesh.vertex_tets[v as usize] {
            let tet = self.mesh.tets[t as usize];
            if tet.contains(&self.guard) {
                continue;
            }
            let u: [&Point; 4] = [
                &self.dirs[tet[0] as usize],
                &self.dirs[tet[1] as usize],
                &self.dirs[tet[2] as usize],
                &self.dirs[tet[3] as usize],
            ];
            let s: [f64; 4] = [
                1.0 / self.radii[tet[0] as usize],
                1.0 / self.radii[tet[1] as usize],
                1.0 / self.radii[tet[2] as usize],
                1.0 / self.radii[tet[3] as usize],
            ];
            let k = tet.iter().position(|&x| x == v)?;
            let mut r = 0.0;
            let mut rabs = 0.0;
            let mut ck = 0.0;
            for i in 0..4 {
                let o: Vec<usize> = (0..4).filter(|&j| j != i).collect();
                let m = det3(u[o[0]], u[o[1]], u[o[2]]);
                let c = if i % 2 == 0 { m } else { -m };
                if i == k {
                    ck = c;
                } else {
                    r += s[i] * c;
                    rabs += (s[i] * c).abs();
                }
            }
            let need = -r + ETA * rabs;
            if ck > 0.0 {
                lo = lo.max(need / ck);
            } else if ck < 0.0 {
                hi = hi.min(need / ck);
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
        let t = self.target[v as usize];
        let want = if t > 0.0 && t < 1.0 { 1.0 / t } else { a };
        let s_new = want.clamp(a, b);
        let s_cur = 1.0 / self.radii[v as usize];
        if s_new == s_cur || !s_new.is_finite() {
            None
        } else {
            Some(s_new)
        }
    }

    fn set_radius(&mut self, v: u32, r: f64) {
        self.radii[v as usize] = r;
        self.mapped[v as usize] = scale(r, &self.dirs[v as usize]);
    }

    /// Gauss–Seidel sweeps of radial repair over the vertices of bad tets. Returns the number
    /// of distinct vertices moved.
    fn radial_repair(&mut self, bad: &mut BTreeSet<u32>) -> usize {
        let mut moved = BTreeSet::new();
        for _sweep in 0..8 {
            if bad.is_empty() {
                break;
            }
            let mut progress = false;
            let list: Vec<u32> = bad.iter().copied().collect();
            for t in list {
                if !bad.contains(&t) {
                    continue;
                }
                let tet = self.mesh.tets[t as usize];
                for &v in &tet {
                    if !self.is_free(v) {
                        continue;
                    }
                    let Some(s_new) = self.repair_value(v) else {
                        continue;
                    };
                    let old = self.radii[v as usize];
                    let around = &self.mesh.vertex_tets[v as usize];
                    let before = around.iter().filter(|x| bad.contains(x)).count();
                    self.set_radius(v, 1.0 / s_new);
                    let around = &self.mesh.vertex_tets[v as usize];
                    let signs: Vec<(u32, bool)> = around
                        .iter()
                        .map(|&x| {
                            let ok = tet_sign(&self.mapped, &self.mesh.tets[x as usize])
                                == Sign::Positive;
                            (x, ok)
                        })
                        .collect();
                    let after = signs.iter().filter(|s| !s.1).count();
                    let t_fixed = signs.iter().any(|&(x, ok)| x == t && ok);
                    if after < before || (t_fixed && after <= before) {
                        for (x, ok) in signs {
                            if ok {
                                bad.remove(&x);
                            } else {
                                bad.insert(x);
                            }
                        }
                        moved.insert(v);
                        progress = true;
                    } else {
                        self.set_radius(v, old);
                    }
                    if !bad.contains(&t) {
                        break;
                    }
                }
            }
            if !progress {
                break;
            }
        }
        moved.len()
    }

    /// Split the longest valid edge of each bad tet. Returns the number of edges split.
    fn refine(
        &mut self,
        bad: &mut BTreeSet<u32>,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
        budget: usize,
    ) -> usize {
        let list: Vec<u32> = bad.iter().copied().collect();
        let mut done = 0;
        for t in list {
            if done >= budget {
                break;
            }
            if !bad.contains(&t) {
                continue;
            }
            let tet = self.mesh.tets[t as usize];
            // Which edge to split: see [`EdgeRule`].
            let all_fixed = tet.iter().all(|&v| !self.is_free(v));
            let mut edges: Vec<(u8, f64, u32, u32)> = Vec::with_capacity(6);
            for i in 0..4 {
                for j in i + 1..4 {
                    let (a, b) = (tet[i].min(tet[j]), tet[i].max(tet[j]));
                    let p = &self.mapped[a as usize];
                    let q = &self.mapped[b as usize];
                    let l = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                    let both_fixed = !self.is_free(a) && !self.is_free(b);
                    let on_b = both_fixed && {
                        let around = self.mesh.edge_tets(a, b);
                        self.mesh.edge_on_boundary(a, b, &around)
                    };
                    let in_boundary_face = (0..4)
                        .any(|f| self.mesh.bflags[t as usize] & (1 << f) != 0 && i != f && j != f);
                    let rank = match self.edge_rule {
                        EdgeRule::Longest => u8::from(all_fixed && on_b),
                        EdgeRule::FixedPairFirst => {
                            match (both_fixed && !on_b, all_fixed && on_b) {
                                (true, _) => 0,
                                (false, false) => 1,
                                (false, true) => 2,
                            }
                        }
                        EdgeRule::BoundaryFaceFirst => {
                            if both_fixed && !on_b {
                                0
                            } else if in_boundary_face {
                                1
                            } else if all_fixed && on_b {
                                3
                            } else {
                                2
                            }
                        }
                    };
                    edges.push((rank, l, a, b));
                }
            }
            edges.sort_by(|x, y| {
                x.0.cmp(&y.0)
                    .then(y.1.total_cmp(&x.1))
                    .then((x.2, x.3).cmp(&(y.2, y.3)))
            });
            for &(_, _, a, b) in &edges {
                if !self.mesh.split_is_valid(a, b, Some(&self.pole)) {
                    continue;
                }
                let Some(split) = self.split_edge(a, b, new_radius) else {
                    continue;
                };
                self.recheck(&split.tets, bad);
                done += 1;
                break;
            }
        }
        done
    }

    /// Split edge `(a, b)` (already checked valid) and map its midpoint: radius 1 on the
    /// boundary, else the radial coordinate there (the mean of the ends' radii when that is
    /// not inside `(0, 1)`). The split is recorded for the verifier.
    fn split_edge(
        &mut self,
        a: u32,
        b: u32,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    ) -> Option<Split> {
        let split = self.mesh.split(a, b)?;
        let m = split.new_vertex;
        let mp = self.mesh.orig[m as usize];
        let u = direction(&mp, &self.pole);
        let (ra, rb) = (self.radii[a as usize], self.radii[b as usize]);
        let r = if self.mesh.is_boundary[m as usize] {
            1.0
        } else {
            let r = new_radius(&mp, ra, rb);
            if r > 0.0 && r < 1.0 {
                r
            } else {
                (0.5 * (ra + rb)).min(1.0 - 1e-6)
            }
        };
        self.dirs.push(u);
        self.radii.push(r);
        self.target.push(r);
        self.mapped.push(scale(r, &u));
        self.splits.push([a, b]);
        Some(split)
    }

    /// Bisect edges before the repairs, as `level` says. Returns the number of edges split.
    pub fn presplit(
        &mut self,
        level: PreSplit,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    ) -> usize {
        match level {
            PreSplit::None => 0,
            PreSplit::FixedPairs => self.split_fixed_pairs(new_radius),
            PreSplit::BoundaryAdjacent => {
                self.split_fixed_pairs(new_radius) + self.split_boundary_adjacent(new_radius)
            }
        }
    }

    /// Split every interior edge whose two ends are on the boundary (where valid), so that
    /// every tet has a free vertex and three boundary vertices of a tet are, as a rule, a
    /// boundary face (whose constraint on the free vertex, "below the chord plane", can
    /// always be met alone). Returns the number of edges split.
    pub fn split_fixed_pairs(
        &mut self,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    ) -> usize {
        self.split_interior_edges(|st, a, b| !st.is_free(a) && !st.is_free(b), new_radius)
    }

    /// Split every interior edge with a boundary end (where valid): on coarse meshes, where
    /// most tets have three or four boundary vertices, this gives every boundary vertex free
    /// neighbours halfway in. Returns the number of edges split.
    pub fn split_boundary_adjacent(
        &mut self,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    ) -> usize {
        self.split_interior_edges(
            |st, a, b| st.mesh.is_boundary[a as usize] || st.mesh.is_boundary[b as usize],
            new_radius,
        )
    }

    /// Split, in increasing order, every edge of the current mesh that `select` picks, is not
    /// on the boundary, does not touch the guard and passes [`Refiner::split_is_valid`].
    fn split_interior_edges(
        &mut self,
        select: impl Fn(&State, u32, u32) -> bool,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    ) -> usize {
        self.mesh.build_vertex_tets();
        let mut edges: BTreeSet<(u32, u32)> = BTreeSet::new();
        for tet in &self.mesh.tets {
            for i in 0..4 {
                for j in i + 1..4 {
                    let (a, b) = (tet[i].min(tet[j]), tet[i].max(tet[j]));
                    if a != self.guard && b != self.guard && select(self, a, b) {
                        edges.insert((a, b));
                    }
                }
            }
        }
        let mut done = 0;
        for (a, b) in edges {
            let around = self.mesh.edge_tets(a, b);
            if around.is_empty() || self.mesh.edge_on_boundary(a, b, &around) {
                continue;
            }
            if !self.mesh.split_is_valid(a, b, Some(&self.pole)) {
                continue;
            }
            if self.split_edge(a, b, new_radius).is_some() {
                done += 1;
            }
        }
        done
    }

    /// Joint radial repair by linear programming (HiGHS): the inverse radii of the free
    /// vertices of bad tets and `rings` rings around them are chosen together, as close as
    /// possible (relative L1) to the harmonic values, subject to every tet around them being
    /// positive with a margin (soft constraints with a large penalty, so the LP is always
    /// feasible; tets whose constraint stays violated are left to refinement). Returns the
    /// number of vertices moved.
    fn lp_repair(&mut self, bad: &mut BTreeSet<u32>, rings: usize, budget: &Budget) -> usize {
        // Variable vertices.
        let mut var: BTreeSet<u32> = BTreeSet::new();
        for &t in bad.iter() {
            for &v in &self.mesh.tets[t as usize] {
                if self.is_free(v) {
                    var.insert(v);
                }
            }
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
        if var.is_empty() {
            return 0;
        }
        // One LP per connected region: variable vertices are linked by the tets (the guard's
        // excepted) that contain both, so the regions share no constraint and their LPs are
        // independent; many small LPs are far cheaper than one large one, and each region's
        // proposal is accepted or rejected on its own.
        let vars: Vec<u32> = var.iter().copied().collect();
        let index: std::collections::HashMap<u32, usize> =
            vars.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        let mut parent: Vec<usize> = (0..vars.len()).collect();
        fn root(parent: &mut [usize], mut x: usize) -> usize {
            while parent[x] != x {
                parent[x] = parent[parent[x]];
                x = parent[x];
            }
            x
        }
        for (k, &v) in vars.iter().enumerate() {
            for &t in &self.mesh.vertex_tets[v as usize] {
                let tet = self.mesh.tets[t as usize];
                if tet.contains(&self.guard) {
                    continue;
                }
                for w in tet {
                    if let Some(&j) = index.get(&w) {
                        let (a, b) = (root(&mut parent, k), root(&mut parent, j));
                        if a != b {
                            parent[a.max(b)] = a.min(b);
                        }
                    }
                }
            }
        }
        let mut regions: std::collections::BTreeMap<usize, Vec<u32>> = Default::default();
        for (k, &v) in vars.iter().enumerate() {
            let r = root(&mut parent, k);
            regions.entry(r).or_default().push(v);
        }
        let mut moved = 0;
        for (_, region) in regions {
            moved += self.lp_region(region, bad, budget);
        }
        moved
    }

    /// The LP of [`Self::lp_repair`] over one region of variable vertices (sorted ids).
    fn lp_region(&mut self, vars: Vec<u32>, bad: &mut BTreeSet<u32>, budget: &Budget) -> usize {
        use highs::{HighsModelStatus, RowProblem, Sense};
        let mut col_of = std::collections::HashMap::with_capacity(vars.len());
        let mut pb = RowProblem::default();
        let mut cols = Vec::with_capacity(vars.len());
        for (k, &v) in vars.iter().enumerate() {
            let t = self.target[v as usize];
            let s_star = if t > 0.0 && t < 1.0 {
                1.0 / t
            } else {
                1.0 / self.radii[v as usize]
            };
            let s_star = if s_star.is_finite() {
                s_star.max(1.0 + 1e-3)
            } else {
                2.0
            };
            let sv = pb.add_column(0.0, (1.0 + 1e-6)..=1e9);
            let dp = pb.add_column(1.0 / s_star, 0.0..);
            let dm = pb.add_column(1.0 / s_star, 0.0..);
            // s − d⁺ + d⁻ = s*
            pb.add_row(s_star..=s_star, [(sv, 1.0), (dp, -1.0), (dm, 1.0)]);
            col_of.insert(v, k);
            cols.push(sv);
        }
        // Constraints: every tet around a variable vertex (once), except the guard's.
        let mut tets: BTreeSet<u32> = BTreeSet::new();
        for &v in &vars {
            for &t in &self.mesh.vertex_tets[v as usize] {
                if !self.mesh.tets[t as usize].contains(&self.guard) {
                    tets.insert(t);
                }
            }
        }
        // The LP's cost is charged to the budget before it is built (an LP the budget cannot
        // pay for is not solved, and empties the budget).
        let rows = (tets.len() + vars.len()) as u64;
        if !budget.charge(rows + LP_COST) {
            return 0;
        }
        const MARGIN: f64 = 1e-7;
        for &t in &tets {
            let tet = self.mesh.tets[t as usize];
            let u = [
                &self.dirs[tet[0] as usize],
                &self.dirs[tet[1] as usize],
                &self.dirs[tet[2] as usize],
                &self.dirs[tet[3] as usize],
            ];
            let c = volume_coefficients(u);
            let scale: f64 = (0..4)
                .map(|i| (c[i] / self.radii[tet[i] as usize]).abs())
                .sum();
            if !(scale > 0.0 && scale.is_finite()) {
                continue;
            }
            let mut row = Vec::with_capacity(5);
            let mut fixed = 0.0;
            for i in 0..4 {
                let v = tet[i];
                match col_of.get(&v) {
                    Some(&k) => row.push((cols[k], c[i] / scale)),
                    None => fixed += c[i] / scale / self.radii[v as usize],
                }
            }
            if !fixed.is_finite() || row.iter().any(|r| !r.1.is_finite()) {
                continue;
            }
            let slack = pb.add_column(self.lp_penalty, 0.0..);
            row.push((slack, 1.0));
            pb.add_row((MARGIN - fixed).., row);
        }
        // HiGHS errors (never expected) mean no proposal, not a panic.
        let solved = crate::lp::solve_rows(&pb, Sense::Minimise, |model| {
            // Sequential simplex: the same answer whatever the machine's thread count.
            let _ = model.try_set_option("parallel", "off");
            // Deterministic cap: the iterations the budget can still pay for.
            let cap = (budget.left().saturating_mul(ITER_ROWS) / rows.max(1)).min(i32::MAX as u64);
            let _ = model.try_set_option("simplex_iteration_limit", cap as i32);
            let left = budget.seconds_left();
            if left.is_finite() {
                let _ = model.try_set_option("time_limit", left.max(0.01));
            }
            Some(())
        });
        let Some(solved) = solved else {
            return 0;
        };
        let iterations = solved.simplex_iteration_count().max(0) as u64;
        budget.charge_saturating(iterations.saturating_mul(rows) / ITER_ROWS);
        if solved.status() != HighsModelStatus::Optimal {
            return 0;
        }
        let sol = solved.get_solution();
        let x = sol.columns();
        let mut moved = 0;
        let old: Vec<f64> = vars.iter().map(|&v| self.radii[v as usize]).collect();
        for (k, &v) in vars.iter().enumerate() {
            let s = x[3 * k];
            if s.is_finite() && s > 1.0 {
                self.set_radius(v, 1.0 / s);
            }
        }
        let all: Vec<u32> = tets.iter().copied().collect();
        let mut trial = bad.clone();
        self.recheck(&all, &mut trial);
        if trial.len() < bad.len() {
            for (k, &v) in vars.iter().enumerate() {
                if self.radii[v as usize] != old[k] {
                    moved += 1;
                }
            }
            *bad = trial;
            moved
        } else {
            for (k, &v) in vars.iter().enumerate() {
                self.set_radius(v, old[k]);
            }
            0
        }
    }

    /// Radial repair, then rounds of refinement + repair, recording the fixes.
    pub fn fix(
        &mut self,
        bad: Vec<u32>,
        new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
        rounds: usize,
        max_added: usize,
        fixes: &mut Vec<Fix>,
        budget: &Budget,
    ) {
        self.mesh.build_vertex_tets();
        let mut bad: BTreeSet<u32> = bad.into_iter().collect();
        let before = bad.len();
        let moved = self.radial_repair(&mut bad);
        if moved > 0 {
            fixes.push(Fix::RadialRepair {
                vertices_moved: moved,
                bad_before: before,
                bad_after: bad.len(),
            });
        }
        if !bad.is_empty() {
            let before = bad.len();
            let moved = self.lp_repair(&mut bad, 4, budget);
            if moved > 0 {
                fixes.push(Fix::JointRadialRepair {
                    vertices_moved: moved,
                    bad_before: before,
                    bad_after: bad.len(),
                });
            }
        }
        let mut added = 0;
        let mut best = bad.len();
        // The state with the fewest bad tets so far (refinement can make things worse before
        // it makes them better; the map returned is never worse than the best one seen).
        let mut best_state: Option<(usize, State, BTreeSet<u32>)> =
            (!bad.is_empty()).then(|| (0, self.clone(), bad.clone()));
        let mut stalled = 0;
        for round in 1..=rounds {
            if bad.is_empty() || added >= max_added || stalled >= STALL_ROUNDS || budget.exhausted()
            {
                break;
            }
            let before = bad.len();
            let split = self.refine(&mut bad, new_radius, max_added - added);
            added += split;
            if split == 0 {
                break;
            }
            budget.charge_saturating(split as u64 * SPLIT_COST + ROUND_COST);
            self.radial_repair(&mut bad);
            if !bad.is_empty() {
                // One ring in the rounds: the bad tets are few and local by then, and four rings
                // merge them into LPs that cost seconds each (fandisk: 21 s instead of 583 s).
                self.lp_repair(&mut bad, 1, budget);
            }
            fixes.push(Fix::Refine {
                round,
                edges_split: split,
                bad_before: before,
                bad_after: bad.len(),
            });
            if bad.len() < best {
                best = bad.len();
                stalled = 0;
                best_state = if bad.is_empty() {
                    None
                } else {
                    Some((round, self.clone(), bad.clone()))
                };
            } else {
                stalled += 1;
            }
        }
        if let Some((round, state, best_bad)) = best_state {
            if best_bad.len() < bad.len() {
                fixes.push(Fix::Rollback {
                    to_round: round,
                    bad_before: bad.len(),
                    bad_after: best_bad.len(),
                });
                *self = state;
            }
        }
    }
}

/// Coefficients `cᵢ = (−1)ⁱ det(u_j, u_k, u_l)`: the mapped tet is positive iff
/// `Σ cᵢ sᵢ > 0` (`sᵢ` inverse radii).
#[inline]
fn volume_coefficients(u: [&Point; 4]) -> [f64; 4] {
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
        let mut f = 0.0;
        for i in 0..4 {
            let o: Vec<usize> = (0..4).filter(|&j| j != i).collect();
            let m = det3(&u[o[0]], &u[o[1]], &u[o[2]]);
            f += s[i] * if i % 2 == 0 { m } else { -m };
        }
        let lhs = vol * s.iter().product::<f64>() * 6.0;
        assert!((lhs - f).abs() < 1e-12 * f.abs().max(1.0), "{lhs} vs {f}");
    }

    /// The hard part of the shared tet mesh `cheburashka.msh` (part 8): decomposed from the
    /// guards the default pipeline chose for it when this part was found
    /// ([`CHEBURASHKA_MSH_GUARDS`], pinned so that skeleton and guarding changes do not move
    /// it), the part whose guard is nearest to where that part's guard is. Read from
    /// `../shared/` (never copied into the repository); panics when it is missing.
    fn cheburashka_msh_part() -> (TetMesh, u32) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/tetmeshes/cheburashka.msh"
        );
        let path = std::path::Path::new(path);
        assert!(
            path.exists(),
            "shared test data missing: {}",
            path.display()
        );
        let mesh = crate::io::read_tet_mesh(path).unwrap();
        let prepared =
            crate::pipeline::prepare(crate::io::Input::Tets(mesh), &Default::default()).unwrap();
        let d = crate::decompose::decompose(
            &prepared.mesh,
            &CHEBURASHKA_MSH_GUARDS,
            &Default::default(),
            &crate::progress::Progress::hidden(),
        )
        .unwrap();
        let want = [0.3495, 0.3346, 0.4944];
        let dist = |p: &Point| (0..3).map(|k| (p[k] - want[k]).powi(2)).sum::<f64>();
        let k = (0..d.parts.len())
            .min_by(|&a, &b| {
                dist(&d.parts[a].guard_position).total_cmp(&dist(&d.parts[b].guard_position))
            })
            .unwrap();
        let (part, global) = crate::pipeline::part_mesh(&d.mesh, &d.part_of_tet, k as u32);
        let g = global
            .iter()
            .position(|&v| v == d.parts[k].guard_vertex)
            .unwrap() as u32;
        (part, g)
    }

    /// The guards of `cheburashka.msh` by the default pipeline at 3dbbac9.
    const CHEBURASHKA_MSH_GUARDS: [Point; 10] = [
        [0.70160737948741, 0.3249755275203031, 0.4806845903972457],
        [0.28300710466881757, 0.33880782042888063, 0.4714343200261817],
        [0.8897133217634786, 0.7565485388555391, 0.4889559791333304],
        [0.5595670296146802, 0.7583729544198032, 0.46457816389032935],
        [0.7513314787767211, 0.6719759049013293, 0.4895755900994443],
        [0.19578586938513481, 0.739738766378436, 0.5019488967002443],
        [0.48288192005051644, 0.7235601103400445, 0.6479673919058477],
        [0.5366047692779996, 0.17193437108593335, 0.5598003831964941],
        [0.34827278398625783, 0.36311270432467363, 0.4791040943677683],
        [0.48620570201270064, 0.14730191182996502, 0.4312056578172218],
    ];

    #[test]
    fn firm_lp_fixes_near_flat_tets_that_the_default_penalty_leaves_inverted() {
        // Part 8 of cheburashka.msh (coarse and thin: most vertices on the boundary, a poor
        // MFS fit). After the first pre-split and the single-vertex repairs, the joint LP at
        // the default penalty leaves tets inverted (leaving them costs less than the radius
        // moves); at the firm penalty the same LP leaves none (exact check).
        let (part, g) = cheburashka_msh_part();
        let prep = crate::param::prepare(&part, g).unwrap();
        let settings = crate::param::fit_settings(&crate::param::Options::default());
        let fit = crate::param::mfs::fit(
            &part.positions,
            &prep.boundary_triangles,
            &prep.pole,
            &settings,
        )
        .unwrap();
        let field = fit.field;
        let radii = crate::param::initial_radii(&prep, |v| field.w(&part.positions[v]));
        let bad_after_lp = |penalty: f64| {
            let mut st = State::new(&prep, radii.clone());
            st.lp_penalty = penalty;
            st.split_fixed_pairs(&|p: &Point, _, _| field.w(p));
            let (_, _, bad) = crate::param::classify(&st.mapped, &st.mesh.tets);
            let mut bad: BTreeSet<u32> = bad.into_iter().collect();
            assert!(!bad.is_empty());
            st.radial_repair(&mut bad);
            st.lp_repair(&mut bad, 4, &Budget::unlimited());
            let (inv, flat, list) = crate::param::classify(&st.mapped, &st.mesh.tets);
            assert_eq!(list.len(), bad.len(), "the tracked bad set is exact");
            inv + flat
        };
        let default = bad_after_lp(LP_PENALTY);
        let firm = bad_after_lp(FIRM_LP_PENALTY);
        assert!(
            default > 0,
            "the default penalty fixes this part ({default})"
        );
        assert_eq!(firm, 0, "the firm LP leaves {firm} bad tets");
    }

    #[test]
    fn split_keeps_conformity_and_volume() {
        // Two tets sharing face (1,2,3); split the shared edge (1,2).
        let m = crate::test_fixtures::two_tets();
        let adj = m.adjacency().unwrap();
        let mut is_b = vec![true; 5];
        is_b[0] = true;
        let mut r = Refiner::new(&m, &adj.boundary_faces, is_b);
        r.build_vertex_tets();
        assert!(r.split_is_valid(1, 2, None));
        let s = r.split(1, 2).unwrap();
        assert_eq!(s.new_vertex, 5);
        assert_eq!(r.tets.len(), 4);
        let refined = TetMesh {
            positions: r.orig.clone(),
            tets: r.tets.clone(),
            labels: None,
        };
        assert!((refined.volume() - m.volume()).abs() < 1e-15);
        let adj2 = refined.adjacency().unwrap();
        // The boundary of the refined mesh = 6 original faces, 4 of which contain edge (1,2)?
        // Faces containing edge 1-2: (0,1,2) [tet 0] and (1,2,4) [tet 1]: each split in two.
        assert_eq!(adj2.boundary_faces.len(), 8);
        assert!(r.is_boundary[5]);
        // Boundary flags agree with the recomputed adjacency.
        let mut flags = vec![0u8; r.tets.len()];
        for &(t, i) in &adj2.boundary_faces {
            flags[t as usize] |= 1 << i;
        }
        assert_eq!(flags, r.bflags);
        assert_eq!(r.parent, vec![0, 1, 0, 1]);
    }

    #[test]
    fn split_fixed_pairs_leaves_no_interior_edge_between_boundary_vertices() {
        let (part, g) = crate::param::grid::plus_block(2).unwrap();
        let prep = crate::param::prepare(&part, g).unwrap();
        let radii = crate::param::initial_radii(&prep, |_| 0.5);
        let mut st = State::new(&prep, radii);
        let n = st.split_fixed_pairs(&|_, a, b| 0.5 * (a + b));
        assert!(n > 0, "a plus block of Kuhn cells has such edges");
        assert_eq!(st.splits.len(), n);
        let refined = TetMesh {
            positions: st.mesh.orig.clone(),
            tets: st.mesh.tets.clone(),
            labels: None,
        };
        assert!((refined.volume() - part.volume()).abs() <= 1e-12 * part.volume());
        for t in &refined.tets {
            let c = |i: usize| &refined.positions[t[i] as usize];
            assert_eq!(orient3d(c(0), c(1), c(2), c(3)), Sign::Positive);
        }
        // Every interior edge now has a free end (the guard's edges excepted).
        let adj = refined.adjacency().unwrap();
        let mut boundary_edges = BTreeSet::new();
        for &(t, i) in &adj.boundary_faces {
            let f = refined.face(t as usize, i as usize);
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                boundary_edges.insert((a.min(b), a.max(b)));
            }
        }
        for t in &refined.tets {
            for i in 0..4 {
                for j in i + 1..4 {
                    let (a, b) = (t[i].min(t[j]), t[i].max(t[j]));
                    if a == g || b == g || boundary_edges.contains(&(a, b)) {
                        continue;
                    }
                    assert!(
                        !st.mesh.is_boundary[a as usize] || !st.mesh.is_boundary[b as usize],
                        "interior edge {a}-{b} joins two boundary vertices"
                    );
                }
            }
        }
        // New vertices are interior and mapped strictly inside the ball.
        for v in part.positions.len()..st.mapped.len() {
            assert!(!st.mesh.is_boundary[v]);
            assert!(st.radii[v] > 0.0 && st.radii[v] < 1.0);
        }
    }
}
