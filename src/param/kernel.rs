//! Moving the guard inside the kernel of a part (a fix for maps that stay inverted, and for a
//! guard that is on, not strictly inside, the kernel's boundary).
//!
//! What it computes: the centre of the largest ball inside the polyhedron
//! `{x : x is on the inner side of every boundary face of the part, and of every face
//! opposite the guard in the guard's vertex star}` — the part's kernel intersected with the
//! region where the guard's own tets stay positive — by one linear program (HiGHS, Chebyshev
//! centre). The candidate is only a proposal: the caller re-validates the part with the guard
//! moved there using the exact predicates (every tet positive, guard strictly inside the
//! kernel) before using it.
//!
//! Cost: one LP with 4 variables and `b + d` rows (`b` boundary faces, `d` tets around the
//! guard); in practice milliseconds for 10⁴ faces.

use crate::mesh::{cross, dot, sub, Point, TetMesh, TET_FACES};

/// Chebyshev centre of the guard's feasible region, with its radius (in model units), or
/// `None` when the region has no interior (or the LP fails).
pub(crate) fn kernel_center(
    part: &TetMesh,
    guard: u32,
    boundary_triangles: &[[u32; 3]],
) -> Option<(Point, f64)> {
    use highs::{HighsModelStatus, RowProblem, Sense};
    let g = part.positions[guard as usize];
    // Normalized coordinates around the guard, for conditioning.
    let scale = {
        let b = part.bbox();
        let d = b.diagonal();
        if d > 0.0 && d.is_finite() {
            1.0 / d
        } else {
            return None;
        }
    };
    let norm = |p: &Point| {
        let d = sub(p, &g);
        [d[0] * scale, d[1] * scale, d[2] * scale]
    };
    let mut planes: Vec<(Point, f64)> = Vec::with_capacity(boundary_triangles.len() + 32);
    let mut add_plane = |a: Point, b: Point, c: Point| {
        let n = cross(&sub(&b, &a), &sub(&c, &a));
        let l = dot(&n, &n).sqrt();
        if l > 0.0 && l.is_finite() {
            let n = [n[0] / l, n[1] / l, n[2] / l];
            planes.push((n, dot(&n, &a)));
        }
    };
    for t in boundary_triangles {
        add_plane(
            norm(&part.positions[t[0] as usize]),
            norm(&part.positions[t[1] as usize]),
            norm(&part.positions[t[2] as usize]),
        );
    }
    for tet in &part.tets {
        if let Some(k) = tet.iter().position(|&v| v == guard) {
            let f = TET_FACES[k];
            add_plane(
                norm(&part.positions[tet[f[0]] as usize]),
                norm(&part.positions[tet[f[1]] as usize]),
                norm(&part.positions[tet[f[2]] as usize]),
            );
        }
    }
    let mut pb = RowProblem::default();
    let x = pb.add_column(0.0, -10.0..=10.0);
    let y = pb.add_column(0.0, -10.0..=10.0);
    let z = pb.add_column(0.0, -10.0..=10.0);
    let r = pb.add_column(-1.0, 0.0..=1.0);
    for (n, d) in &planes {
        // n·p + r ≤ d  (unit normals: r is the distance to every plane)
        pb.add_row(..=*d, [(x, n[0]), (y, n[1]), (z, n[2]), (r, 1.0)]);
    }
    // HiGHS errors (never expected) mean no proposal, not a panic.
    let solved = crate::guard::ilp::solve_with_threads(|| {
        let mut model = pb.clone().try_optimise(Sense::Minimise).ok()?;
        model.make_quiet();
        let _ = model.try_set_option("parallel", "off");
        Some(model)
    })?;
    if solved.status() != HighsModelStatus::Optimal {
        return None;
    }
    let sol = solved.get_solution();
    let c = sol.columns();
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
