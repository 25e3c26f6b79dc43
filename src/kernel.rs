//! The kernel of a part — the intersection of the inner half-spaces of its outward boundary
//! faces, the set of points it is star-shaped from — and the star certificate, for
//! [`crate::decompose`], [`crate::param`] and [`crate::guard`] (column generation).
//!
//! What: the exact tests ([`strictly_inside`], [`not_strictly_inside`], [`point_in_tets`],
//! [`verified`]): a point strictly on the inner side of every boundary face lies in the
//! interior of the part and of its kernel (the argument is in [`crate::decompose::certify`]).
//! And proposals by linear programs ([`crate::lp`]): the Chebyshev centre
//! ([`chebyshev_centre`]: maximise `r` subject to `n̂_f · x + r ≤ n̂_f · a_f` for every face
//! `f`, unit outward normal `n̂_f`; for the few faces of a vertex star, [`star_centre`], by
//! [`crate::lp::dense_simplex`]), the centre of the region where a guard can move inside
//! its own vertex star ([`guard_region_centre`]), and a deep kernel point that clears
//! *blocker* faces ([`unblocking_point`], an L1 program with one slack column per blocker).
//!
//! Guarantee: the tests are exact ([`crate::geometry::predicates`]); the LPs are floating
//! point, in coordinates centred on the part and scaled to unit size so that HiGHS's absolute
//! tolerances are relative to the part, and their answers are only proposals that callers
//! accept after the exact tests. Rows are generated lazily: the LP is solved on a small
//! working set of faces, the faces its solution violates most are added, until none is —
//! then the relaxation's optimum is the full LP's.
//!
//! Cost: the exact tests O(f) predicates for f faces (parallel); an LP proposal O(k · f)
//! float checks for k iterations plus k LPs with 4 columns (3 + b for b blockers) and a few
//! hundred rows (plus b).

use crate::geometry::locate::point_in_tet;
use crate::geometry::predicates::{orient3d, Sign};
use crate::math::{dot, normalize, tri_normal};
use crate::mesh::{sub, Aabb, Point, TetMesh, TET_FACES};
use highs::{RowProblem, Sense};
use rayon::prelude::*;

/// Exact side of `p` with respect to the oriented triangle `f` (`Negative`: inner side of an
/// outward face).
#[inline]
pub fn side(positions: &[Point], f: &[u32; 3], p: &Point) -> Sign {
    orient3d(
        &positions[f[0] as usize],
        &positions[f[1] as usize],
        &positions[f[2] as usize],
        p,
    )
}

/// `p` strictly on the inner side of every outward face of `faces` (exact): for the boundary
/// of a part, `p` is then in the interior of the part's kernel.
pub fn strictly_inside(positions: &[Point], faces: &[[u32; 3]], p: &Point) -> bool {
    faces
        .par_iter()
        .all(|f| side(positions, f, p) == Sign::Negative)
}

/// The faces (ascending indices into `faces`) that do not have `p` strictly on their inner
/// side (exact): empty iff [`strictly_inside`].
pub fn not_strictly_inside(positions: &[Point], faces: &[[u32; 3]], p: &Point) -> Vec<usize> {
    (0..faces.len())
        .into_par_iter()
        .filter(|&k| side(positions, &faces[k], p) != Sign::Negative)
        .collect()
}

/// Whether `p` lies in a closed tet among `tets` of `mesh` (exact).
pub fn point_in_tets(mesh: &TetMesh, tets: impl IntoIterator<Item = u32>, p: &Point) -> bool {
    tets.into_iter()
        .any(|t| in_box(mesh, t as usize, p) && point_in_tet(mesh.corners(t as usize), p).is_some())
}

#[inline]
fn in_box(mesh: &TetMesh, t: usize, p: &Point) -> bool {
    let c = mesh.corners(t);
    (0..3).all(|k| {
        let lo = c[0][k].min(c[1][k]).min(c[2][k]).min(c[3][k]);
        let hi = c[0][k].max(c[1][k]).max(c[2][k]).max(c[3][k]);
        lo <= p[k] && p[k] <= hi
    })
}

/// The Chebyshev centre of the part made of `tets` with outward boundary faces `faces`,
/// accepted only when the exact tests put it strictly on the inner side of every face and
/// inside one of the tets (the LP only proposes); with its LP radius.
pub(crate) fn verified_centre(
    mesh: &TetMesh,
    faces: &[[u32; 3]],
    tets: &[u32],
) -> Option<(Point, f64)> {
    chebyshev_centre(mesh, faces).filter(|(x, _)| verified(mesh, faces, tets, x))
}

/// The exact acceptance test of a proposed kernel point `x` of the part made of `tets` with
/// outward boundary faces `faces`: strictly on the inner side of every face, and inside one
/// of the tets.
pub(crate) fn verified(mesh: &TetMesh, faces: &[[u32; 3]], tets: &[u32], x: &Point) -> bool {
    strictly_inside(&mesh.positions, faces, x) && point_in_tets(mesh, tets.iter().copied(), x)
}

/// The LP frame of a part: coordinates centred on its faces' bounding box and scaled to unit
/// size, so that HiGHS's absolute tolerances are relative to the part.
pub(crate) struct Frame {
    pub o: Point,
    pub s: f64,
}

impl Frame {
    pub(crate) fn of(mesh: &TetMesh, faces: &[[u32; 3]]) -> Option<Frame> {
        let bbox = Aabb::of_points(
            faces
                .iter()
                .flat_map(|f| f.iter().map(|&v| &mesh.positions[v as usize])),
        );
        let s = 0.5 * bbox.diagonal();
        (s > 0.0 && s.is_finite()).then(|| Frame {
            o: bbox.center(),
            s,
        })
    }

    fn scaled(&self, mesh: &TetMesh, v: u32) -> Point {
        let (p, o, s) = (&mesh.positions[v as usize], &self.o, self.s);
        [(p[0] - o[0]) / s, (p[1] - o[1]) / s, (p[2] - o[2]) / s]
    }

    /// `p` in the frame's coordinates.
    pub(crate) fn local(&self, p: &Point) -> Point {
        let (o, s) = (&self.o, self.s);
        [(p[0] - o[0]) / s, (p[1] - o[1]) / s, (p[2] - o[2]) / s]
    }

    pub(crate) fn unscaled(&self, x: &[f64]) -> Point {
        let (o, s) = (&self.o, self.s);
        [o[0] + s * x[0], o[1] + s * x[1], o[2] + s * x[2]]
    }

    /// The row `u · x ≤ b` of the inner side of outward face `f` (unit normal `u`, offset from
    /// the face centroid: more symmetric rounding than a single vertex); `None` when `f` is
    /// degenerate in floating point.
    fn row(&self, mesh: &TetMesh, f: &[u32; 3]) -> Option<([f64; 3], f64)> {
        let (a, b, c) = (
            self.scaled(mesh, f[0]),
            self.scaled(mesh, f[1]),
            self.scaled(mesh, f[2]),
        );
        let u = normalize(&tri_normal(&a, &b, &c))?;
        let m = [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ];
        Some((u, dot(&u, &m)))
    }

    /// The rows of `faces`, deduplicated exactly on their f64 values (sorted).
    pub(crate) fn rows(&self, mesh: &TetMesh, faces: &[[u32; 3]]) -> Vec<([f64; 3], f64)> {
        let mut rows: Vec<([f64; 3], f64)> =
            faces.iter().filter_map(|f| self.row(mesh, f)).collect();
        rows.sort_by(|x, y| {
            x.0[0]
                .total_cmp(&y.0[0])
                .then(x.0[1].total_cmp(&y.0[1]))
                .then(x.0[2].total_cmp(&y.0[2]))
                .then(x.1.total_cmp(&y.1))
        });
        rows.dedup();
        rows
    }
}

/// Row generation over `rows` (`u · x + r_coef · r ≤ b − offset`): solve on a working set,
/// add the rows the solution violates most, repeat; a relaxation's optimum that satisfies
/// every row is the full program's optimum. `solve(idx)` solves on the rows `idx` and returns
/// the solution (x, y, z, r).
fn generate_rows(
    rows: &[([f64; 3], f64)],
    r_coef: f64,
    offset: f64,
    mut solve: impl FnMut(&[usize]) -> Option<[f64; 4]>,
) -> Option<[f64; 4]> {
    let m = rows.len();
    let mut active = vec![false; m];
    let stride = (m / INITIAL_ROWS).max(1);
    for i in (0..m).step_by(stride) {
        active[i] = true;
    }
    for _ in 0..MAX_ITERATIONS {
        let idx: Vec<usize> = (0..m).filter(|&i| active[i]).collect();
        let sol = solve(&idx)?;
        let mut violated: Vec<(f64, usize)> = (0..m)
            .filter(|&i| !active[i])
            .filter_map(|i| {
                let (u, b) = &rows[i];
                let lhs = u[0] * sol[0] + u[1] * sol[1] + u[2] * sol[2] + r_coef * sol[3];
                let excess = lhs - (b - offset);
                (excess > 1e-12).then_some((excess, i))
            })
            .collect();
        if violated.is_empty() {
            return Some(sol);
        }
        violated.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        for &(_, i) in violated.iter().take(ADD_ROWS) {
            active[i] = true;
        }
    }
    None
}

/// Proposed Chebyshev centre and radius of the polyhedron `{x : x on the inner side of every
/// face}` for outward faces `faces`, or `None` when the LP fails or the radius is not
/// positive.
pub(crate) fn chebyshev_centre(mesh: &TetMesh, faces: &[[u32; 3]]) -> Option<(Point, f64)> {
    if faces.len() < 4 {
        return None;
    }
    let fr = Frame::of(mesh, faces)?;
    let rows = fr.rows(mesh, faces);
    let sol = generate_rows(&rows, 1.0, 0.0, |idx| solve(&rows, idx))?;
    if sol[3].is_nan() || sol[3] <= 0.0 {
        return None;
    }
    let c = fr.unscaled(&sol);
    if !c.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some((c, fr.s * sol[3]))
}

/// Proposed Chebyshev centre and radius of the kernel of a small closed polyhedron, given by
/// its outward faces `faces` over `positions` — the star of an interior vertex (the faces
/// opposite it), for [`crate::param`]'s smoothing: `max r` subject to `n̂_f · x + r ≤ n̂_f ·
/// a_f`, solved through its dual (`min Σ λ_f n̂_f · a_f` subject to `Σ λ_f n̂_f = 0`,
/// `Σ λ_f = 1`, `λ ≥ 0`: four rows) by [`crate::lp::dense_simplex`], whose row multipliers are
/// `(x, r)`. In coordinates centred at `origin` and scaled by the largest distance from it to
/// a face vertex. `None` when the radius is unbounded or not positive (an empty kernel), or
/// the solve fails; a bounded polyhedron such as a vertex star has one. A proposal: the
/// caller checks what it does with it exactly. Cost: O(f) per pivot, a few dozen pivots.
pub(crate) fn star_centre(
    positions: &[Point],
    faces: &[[u32; 3]],
    origin: &Point,
) -> Option<(Point, f64)> {
    let s = faces
        .iter()
        .flatten()
        .map(|&v| crate::math::norm(&sub(&positions[v as usize], origin)))
        .fold(0.0f64, f64::max);
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let local = |v: u32| {
        let d = sub(&positions[v as usize], origin);
        [d[0] / s, d[1] / s, d[2] / s]
    };
    let m = faces.len();
    let mut a = vec![0.0; 4 * m];
    let mut c = Vec::with_capacity(m);
    for (j, f) in faces.iter().enumerate() {
        let (p, q, r) = (local(f[0]), local(f[1]), local(f[2]));
        let u = normalize(&tri_normal(&p, &q, &r))?;
        let centroid = [
            (p[0] + q[0] + r[0]) / 3.0,
            (p[1] + q[1] + r[1]) / 3.0,
            (p[2] + q[2] + r[2]) / 3.0,
        ];
        for k in 0..3 {
            a[k * m + j] = u[k];
        }
        a[3 * m + j] = 1.0;
        c.push(dot(&u, &centroid));
    }
    let sol = crate::lp::dense_simplex(&a, &[0.0, 0.0, 0.0, 1.0], &c)?;
    let y = &sol.duals;
    if !y.iter().all(|v| v.is_finite()) || y[3] <= 0.0 {
        return None;
    }
    let x = [
        origin[0] + s * y[0],
        origin[1] + s * y[1],
        origin[2] + s * y[2],
    ];
    Some((x, s * y[3]))
}

/// Depth of the kernel points [`unblocking_point`] may use, as a fraction of the Chebyshev
/// radius: they keep at least this distance from every kernel plane (a guard near its
/// kernel's boundary casts long shadows, the reason for recentring at all).
const UNBLOCK_DEPTH: f64 = 0.3;

/// Margin, in the part's unit frame, by which [`unblocking_point`] asks to clear a blocker's
/// plane (far above rounding, so the exact test then agrees with the LP).
const UNBLOCK_MARGIN: f64 = 1e-6;

/// A proposed point of the kernel of the part with outward faces `faces` that puts as many as
/// it can of the outward faces `blockers` on their inner side: an L1 program, minimise
/// `Σ s_f` subject to `u_f · x − s_f ≤ b_f − margin` for each blocker and
/// `u · x ≤ b − depth · r` for each kernel face (`r`: the Chebyshev radius `radius`, `depth`:
/// [`UNBLOCK_DEPTH`]). Its optimum tends to satisfy many blockers exactly (sparse slacks).
/// Floating point, a proposal only: the caller verifies it exactly and counts the blockers it
/// really clears. `None` without blockers or when the LP fails.
pub(crate) fn unblocking_point(
    mesh: &TetMesh,
    faces: &[[u32; 3]],
    blockers: &[[u32; 3]],
    radius: f64,
) -> Option<Point> {
    if faces.len() < 4 || blockers.is_empty() {
        return None;
    }
    let fr = Frame::of(mesh, faces)?;
    let rows = fr.rows(mesh, faces);
    let soft = fr.rows(mesh, blockers);
    let depth = UNBLOCK_DEPTH * radius / fr.s;
    if soft.is_empty() || !(depth > 0.0 && depth.is_finite()) {
        return None;
    }
    let sol = generate_rows(&rows, 0.0, depth, |idx| {
        let mut pb = RowProblem::default();
        let x = pb.add_column(0.0, -2.0..=2.0);
        let y = pb.add_column(0.0, -2.0..=2.0);
        let z = pb.add_column(0.0, -2.0..=2.0);
        for &i in idx {
            let (u, b) = &rows[i];
            pb.add_row(..=*b - depth, [(x, u[0]), (y, u[1]), (z, u[2])]);
        }
        for (u, b) in &soft {
            let sl = pb.add_column(1.0, 0.0..=4.0);
            pb.add_row(
                ..=*b - UNBLOCK_MARGIN,
                [(x, u[0]), (y, u[1]), (z, u[2]), (sl, -1.0)],
            );
        }
        let cols = crate::lp::optimal_columns(&pb, Sense::Minimise, |_| Some(()))?;
        (cols.len() >= 3).then(|| [cols[0], cols[1], cols[2], 0.0])
    })?;
    let p = fr.unscaled(&sol);
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// Rows of the first working set.
const INITIAL_ROWS: usize = 64;
/// Rows added per iteration (the most violated).
const ADD_ROWS: usize = 64;
/// Iterations before giving up (each adds rows, so the last ones solve the full LP).
const MAX_ITERATIONS: usize = 64;

/// Solve max r s.t. u·x + r <= b over the rows `idx`; returns (x, y, z, r).
pub(crate) fn solve(rows: &[([f64; 3], f64)], idx: &[usize]) -> Option<[f64; 4]> {
    chebyshev_lp(rows, idx, 2.0, 2.0, |_| Some(()))
}

/// The Chebyshev LP over the rows `idx` of `rows` (`u · x + r ≤ b`, unit `u`): maximise `r`
/// with `x ∈ [−half_width, half_width]³` and `r ∈ [0, max_radius]`, HiGHS options from
/// `configure`; returns (x, y, z, r), or `None` when the LP fails or is not optimal.
fn chebyshev_lp(
    rows: &[([f64; 3], f64)],
    idx: &[usize],
    half_width: f64,
    max_radius: f64,
    configure: impl FnMut(&mut highs::Model) -> Option<()>,
) -> Option<[f64; 4]> {
    let mut pb = RowProblem::default();
    let x = pb.add_column(0.0, -half_width..=half_width);
    let y = pb.add_column(0.0, -half_width..=half_width);
    let z = pb.add_column(0.0, -half_width..=half_width);
    let r = pb.add_column(1.0, 0.0..=max_radius);
    for &i in idx {
        let (u, b) = &rows[i];
        pb.add_row(..=*b, [(x, u[0]), (y, u[1]), (z, u[2]), (r, 1.0)]);
    }
    let cols = crate::lp::optimal_columns(&pb, Sense::Maximise, configure)?;
    (cols.len() == 4).then(|| [cols[0], cols[1], cols[2], cols[3]])
}

/// Chebyshev centre, with its radius (in model units), of the region where the guard vertex
/// `guard` of `part` may move: the kernel of the part (outward boundary faces
/// `boundary_triangles`) intersected with the inner sides of the faces opposite the guard in
/// its own tets (so those tets stay positive). In coordinates centred on the guard and scaled
/// by the part's diagonal; sequential simplex. `None` when the region has no interior (or the
/// LP fails). A proposal: the caller re-validates the part with the guard moved there.
pub(crate) fn guard_region_centre(
    part: &TetMesh,
    guard: u32,
    boundary_triangles: &[[u32; 3]],
) -> Option<(Point, f64)> {
    let g = part.positions[guard as usize];
    // Normalized coordinates around the guard, for conditioning.
    let scale = {
        let d = part.bbox().diagonal();
        if d > 0.0 && d.is_finite() {
            1.0 / d
        } else {
            return None;
        }
    };
    let norm = |v: u32| {
        let d = sub(&part.positions[v as usize], &g);
        [d[0] * scale, d[1] * scale, d[2] * scale]
    };
    let mut planes: Vec<(Point, f64)> = Vec::with_capacity(boundary_triangles.len() + 32);
    let mut add_plane = |f: [u32; 3]| {
        let a = norm(f[0]);
        if let Some(n) = normalize(&tri_normal(&a, &norm(f[1]), &norm(f[2]))) {
            planes.push((n, dot(&n, &a)));
        }
    };
    for t in boundary_triangles {
        add_plane(*t);
    }
    for tet in &part.tets {
        if let Some(k) = tet.iter().position(|&v| v == guard) {
            let f = TET_FACES[k];
            add_plane([tet[f[0]], tet[f[1]], tet[f[2]]]);
        }
    }
    let all: Vec<usize> = (0..planes.len()).collect();
    // Sequential simplex: the same answer whatever the machine's thread count.
    let c = chebyshev_lp(&planes, &all, 10.0, 1.0, |model| {
        let _ = model.try_set_option("parallel", "off");
        Some(())
    })?;
    if c[3].is_nan() || c[3] <= 0.0 {
        return None;
    }
    let p = [
        g[0] + c[0] / scale,
        g[1] + c[1] / scale,
        g[2] + c[2] / scale,
    ];
    Some((p, c[3] / scale))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn star_centre_agrees_with_the_chebyshev_centre() {
        // The unit cube's outward triangles, seen from a corner-near origin and from far
        // away (the frame is the function's own), and its HiGHS Chebyshev centre.
        let crate::mesh::Surface {
            positions,
            triangles,
        } = crate::shapes::cube(1);
        for (shift, scale) in [(0.0, 1.0), (1e6, 1.0), (0.0, 1e-3), (-1e3, 1e3)] {
            let pos: Vec<Point> = positions
                .iter()
                .map(|p| p.map(|x| shift + scale * x))
                .collect();
            let origin = [shift + 0.1 * scale; 3];
            let (c, r) = star_centre(&pos, &triangles, &origin).unwrap();
            let m = TetMesh {
                positions: pos.clone(),
                tets: Vec::new(),
                labels: None,
            };
            let (h, hr) = chebyshev_centre(&m, &triangles).unwrap();
            assert!((r - 0.5 * scale).abs() <= 1e-9 * scale, "{r} {hr}");
            for k in 0..3 {
                assert!(
                    (c[k] - (shift + 0.5 * scale)).abs() <= 1e-9 * scale,
                    "{c:?}"
                );
                assert!((c[k] - h[k]).abs() <= 1e-6 * scale, "{c:?} {h:?}");
            }
            assert!(strictly_inside(&pos, &triangles, &c));
        }
        // The faces of one side only: the radius is unbounded.
        let side: Vec<[u32; 3]> = triangles
            .iter()
            .copied()
            .filter(|f| f.iter().all(|&v| positions[v as usize][0] == 0.0))
            .collect();
        assert_eq!(side.len(), 2);
        assert!(star_centre(&positions, &side, &[0.1; 3]).is_none());
    }

    #[test]
    fn unblocking_point_clears_the_blockers_it_can_and_stays_deep_in_the_kernel() {
        // The unit cube [0, 1]³ (outward triangles) as the kernel.
        let crate::mesh::Surface {
            positions: mut pos,
            triangles: faces,
        } = crate::shapes::cube(1);
        // Blocker 1: the plane x = 0.2 with outward normal +x (inner side x < 0.2), which
        // the centre (0.5, 0.5, 0.5) does not clear. Blocker 2: the plane x = -1, outward
        // +x: no kernel point clears it.
        // Blocker 3: the plane y = 0.75 with outward normal -y (inner side y > 0.75).
        let base = pos.len() as u32;
        for x in [0.2, -1.0] {
            pos.extend([[x, 0.0, 0.0], [x, 1.0, 0.0], [x, 0.0, 1.0]]);
        }
        pos.extend([[0.0, 0.75, 0.0], [1.0, 0.75, 0.0], [0.0, 0.75, 1.0]]);
        let blockers = vec![
            [base, base + 1, base + 2],
            [base + 3, base + 4, base + 5],
            [base + 6, base + 7, base + 8],
        ];
        let m = TetMesh {
            positions: pos,
            tets: Vec::new(),
            labels: None,
        };
        // Orientation check of the test data: the blocker's normal is +x.
        let o = |f: &[u32; 3], p: &Point| {
            crate::geometry::predicates::orient3d(
                &m.positions[f[0] as usize],
                &m.positions[f[1] as usize],
                &m.positions[f[2] as usize],
                p,
            )
        };
        use crate::geometry::predicates::Sign;
        assert_eq!(o(&blockers[0], &[0.0, 0.5, 0.5]), Sign::Negative);
        let (c, r) = chebyshev_centre(&m, &faces).unwrap();
        assert!((r - 0.5).abs() < 1e-6 && (c[0] - 0.5).abs() < 1e-6);
        assert_eq!(o(&blockers[0], &c), Sign::Positive);
        let p = unblocking_point(&m, &faces, &blockers, r).unwrap();
        // Clears blockers 1 and 3 exactly, cannot clear blocker 2, and keeps UNBLOCK_DEPTH * r from
        // every kernel plane.
        assert_eq!(o(&blockers[0], &p), Sign::Negative, "{p:?}");
        assert_eq!(o(&blockers[1], &p), Sign::Positive);
        assert_eq!(o(&blockers[2], &p), Sign::Negative, "{p:?}");
        assert_eq!(o(&blockers[2], &[0.5, 0.9, 0.5]), Sign::Negative);
        let depth = UNBLOCK_DEPTH * r;
        for k in 0..3 {
            assert!(p[k] >= depth - 1e-9 && p[k] <= 1.0 - depth + 1e-9, "{p:?}");
        }
        // Without blockers there is nothing to propose.
        assert!(unblocking_point(&m, &faces, &[], r).is_none());
    }

    #[test]
    fn centre_of_a_tet_is_its_incentre() {
        let m = crate::test_fixtures::unit_tet();
        let faces: Vec<[u32; 3]> = (0..4).map(|i| m.face(0, i)).collect();
        let (c, r) = chebyshev_centre(&m, &faces).unwrap();
        // Inradius of the corner tet: 1 / (3 + sqrt(3)); incentre (r, r, r).
        let want = 1.0 / (3.0 + 3f64.sqrt());
        assert!((r - want).abs() < 1e-6, "r = {r}");
        for k in 0..3 {
            assert!((c[k] - want).abs() < 1e-6);
        }
    }
}
