//! Chebyshev centre of a part's kernel: the centre of the largest ball inside the
//! intersection of the inner half-spaces of the part's outward boundary faces (that
//! intersection *is* the kernel, and lies inside the part; see [`super::certify`]).
//!
//! A small linear program solved by HiGHS (the `highs` crate): maximise `r` subject to
//! `n̂_f · x + r ≤ n̂_f · a_f` for every boundary face `f` (unit outward normal `n̂_f`, vertex
//! `a_f`), in coordinates centred on the faces' bounding box and scaled to unit size so that
//! HiGHS's absolute tolerances are relative to the part. The LP is floating point; its answer
//! is only a *proposal*: the caller accepts the centre only after the exact test (strictly
//! inside every boundary face, and inside a tet of the part).
//!
//! Rows are generated lazily: the LP is solved on a small working set of faces, the faces
//! its solution violates most are added, and so on until none is violated — then the
//! relaxation's optimum is the full LP's optimum. Typically a few small solves instead of one
//! with thousands of rows.
//!
//! Cost: O(k · f) float checks for f boundary faces and k iterations, plus k LPs with 4
//! columns and a few hundred rows.

use crate::mesh::{cross, dot, sub, Aabb, Point, TetMesh};
use highs::{HighsModelStatus, RowProblem, Sense};

/// The Chebyshev centre of the part made of `tets` with outward boundary faces `faces`,
/// accepted only when the exact tests put it strictly on the inner side of every face and
/// inside one of the tets (the LP only proposes); with its LP radius.
pub(crate) fn verified_centre(
    mesh: &TetMesh,
    faces: &[[u32; 3]],
    tets: &[u32],
) -> Option<(Point, f64)> {
    chebyshev_centre(mesh, faces).filter(|(x, _)| {
        super::certify::strictly_inside_faces(mesh, faces, x)
            && super::certify::point_in_tets(mesh, tets.iter().copied(), x)
    })
}

/// Proposed Chebyshev centre and radius of the polyhedron `{x : x on the inner side of every
/// face}` for outward faces `faces`, or `None` when the LP fails or the radius is not
/// positive.
pub(crate) fn chebyshev_centre(mesh: &TetMesh, faces: &[[u32; 3]]) -> Option<(Point, f64)> {
    if faces.len() < 4 {
        return None;
    }
    let bbox = Aabb::of_points(
        faces
            .iter()
            .flat_map(|f| f.iter().map(|&v| &mesh.positions[v as usize])),
    );
    let o = bbox.center();
    let s = 0.5 * bbox.diagonal();
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let scaled = |v: u32| -> Point {
        let p = &mesh.positions[v as usize];
        [(p[0] - o[0]) / s, (p[1] - o[1]) / s, (p[2] - o[2]) / s]
    };
    // Rows (unit normal, offset), deduplicated exactly on their f64 values.
    let mut rows: Vec<([f64; 3], f64)> = Vec::with_capacity(faces.len());
    for f in faces {
        let (a, b, c) = (scaled(f[0]), scaled(f[1]), scaled(f[2]));
        let n = cross(&sub(&b, &a), &sub(&c, &a));
        let len = dot(&n, &n).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        let u = [n[0] / len, n[1] / len, n[2] / len];
        // Offset from the face centroid (more symmetric rounding than a single vertex).
        let m = [
            (a[0] + b[0] + c[0]) / 3.0,
            (a[1] + b[1] + c[1]) / 3.0,
            (a[2] + b[2] + c[2]) / 3.0,
        ];
        rows.push((u, dot(&u, &m)));
    }
    rows.sort_by(|x, y| {
        x.0[0]
            .total_cmp(&y.0[0])
            .then(x.0[1].total_cmp(&y.0[1]))
            .then(x.0[2].total_cmp(&y.0[2]))
            .then(x.1.total_cmp(&y.1))
    });
    rows.dedup();
    // Row generation: solve on a working set, add the rows the solution violates most,
    // repeat. A relaxation's optimum that satisfies every row is the full LP's optimum.
    let m = rows.len();
    let mut active = vec![false; m];
    let stride = (m / INITIAL_ROWS).max(1);
    for i in (0..m).step_by(stride) {
        active[i] = true;
    }
    for _ in 0..MAX_ITERATIONS {
        let idx: Vec<usize> = (0..m).filter(|&i| active[i]).collect();
        let sol = solve(&rows, &idx)?;
        let mut violated: Vec<(f64, usize)> = (0..m)
            .filter(|&i| !active[i])
            .filter_map(|i| {
                let (u, b) = &rows[i];
                let lhs = u[0] * sol[0] + u[1] * sol[1] + u[2] * sol[2] + sol[3];
                let excess = lhs - b;
                (excess > 1e-12).then_some((excess, i))
            })
            .collect();
        if violated.is_empty() {
            if sol[3].is_nan() || sol[3] <= 0.0 {
                return None;
            }
            let c = [o[0] + s * sol[0], o[1] + s * sol[1], o[2] + s * sol[2]];
            if !c.iter().all(|v| v.is_finite()) {
                return None;
            }
            return Some((c, s * sol[3]));
        }
        violated.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        for &(_, i) in violated.iter().take(ADD_ROWS) {
            active[i] = true;
        }
    }
    None
}

/// Rows of the first working set.
const INITIAL_ROWS: usize = 64;
/// Rows added per iteration (the most violated).
const ADD_ROWS: usize = 64;
/// Iterations before giving up (each adds rows, so the last ones solve the full LP).
const MAX_ITERATIONS: usize = 64;

/// Solve max r s.t. u·x + r <= b over the rows `idx`; returns (x, y, z, r).
pub(crate) fn solve(rows: &[([f64; 3], f64)], idx: &[usize]) -> Option<[f64; 4]> {
    let mut pb = RowProblem::default();
    let x = pb.add_column(0.0, -2.0..=2.0);
    let y = pb.add_column(0.0, -2.0..=2.0);
    let z = pb.add_column(0.0, -2.0..=2.0);
    let r = pb.add_column(1.0, 0.0..=2.0);
    for &i in idx {
        let (u, b) = &rows[i];
        pb.add_row(..=*b, [(x, u[0]), (y, u[1]), (z, u[2]), (r, 1.0)]);
    }
    let solved = crate::guard::ilp::solve_with_threads(|| {
        let mut model = pb.clone().try_optimise(Sense::Maximise).ok()?;
        model.make_quiet();
        Some(model)
    })?;
    if solved.status() != HighsModelStatus::Optimal {
        return None;
    }
    let cols = solved.get_solution().columns().to_vec();
    (cols.len() == 4).then(|| [cols[0], cols[1], cols[2], cols[3]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_of_a_tet_is_its_incentre() {
        let m = TetMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3]],
            labels: None,
        };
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
