//! Exact triangle–triangle and segment–triangle intersection tests, and the winding number
//! of a closed triangle surface along a segment.
//!
//! Every sign comes from [`crate::geometry::predicates`] (`orient3d`, `orient2d_projected`);
//! there is no tolerance and no constructed point. Triangles are *closed*: touching at a
//! single point counts as intersecting. Triangles must be non-degenerate (corners not
//! collinear); segments must have distinct endpoints.
//!
//! - [`segment_triangle`]: does the closed segment meet the closed triangle? Handles the
//!   coplanar case in the coordinate plane where the triangle projects without degeneracy.
//! - [`triangles_intersect`]: do two closed triangles meet? Two triangles meet iff an edge of
//!   one meets the other (true for crossing, touching and coplanar overlap alike), so this is
//!   six segment–triangle tests after a fast plane-side rejection.
//! - [`mesh_triangles_intersect`]: the test a surface validator needs: triangles given with
//!   vertex ids may share a vertex or an edge, and then may meet *only* in the shared element.
//!   Sharing one vertex `v`: they meet elsewhere iff the edge opposite `v` in one meets the
//!   other (their intersection is convex and contains `v`). Sharing an edge: they meet
//!   elsewhere iff they are coplanar and on the same side of the edge.
//! - [`segment_crossing`]: the signed crossing of a segment through a triangle, or a report
//!   that the configuration is degenerate (the segment touches an edge, a vertex or lies in
//!   the plane), used for exact winding numbers by ray casting with retries.
//!
//! Cost: O(1) per test, at most ~20 predicate calls.

use crate::geometry::predicates::{orient2d_projected, orient3d, Sign};
use crate::math::Point;

/// Coordinate axis to drop so that the (non-degenerate) triangle projects to a
/// non-degenerate triangle, or `None` if the triangle is degenerate (collinear corners).
#[inline]
pub fn projection_axis(a: &Point, b: &Point, c: &Point) -> Option<usize> {
    (0..3)
        .rev()
        .find(|&k| orient2d_projected(a, b, c, k) != Sign::Zero)
}

/// Closed point-in-triangle test for coplanar points, in the projection dropping `axis`.
#[inline]
fn point_in_triangle_2d(p: &Point, a: &Point, b: &Point, c: &Point, axis: usize) -> bool {
    let s1 = orient2d_projected(a, b, p, axis);
    let s2 = orient2d_projected(b, c, p, axis);
    let s3 = orient2d_projected(c, a, p, axis);
    let has_pos = s1 == Sign::Positive || s2 == Sign::Positive || s3 == Sign::Positive;
    let has_neg = s1 == Sign::Negative || s2 == Sign::Negative || s3 == Sign::Negative;
    !(has_pos && has_neg)
}

/// Closed segment–segment test for coplanar segments, in the projection dropping `axis`.
fn segments_intersect_2d(p: &Point, q: &Point, r: &Point, s: &Point, axis: usize) -> bool {
    let o1 = orient2d_projected(p, q, r, axis);
    let o2 = orient2d_projected(p, q, s, axis);
    let o3 = orient2d_projected(r, s, p, axis);
    let o4 = orient2d_projected(r, s, q, axis);
    if o1 == Sign::Zero && o2 == Sign::Zero && o3 == Sign::Zero && o4 == Sign::Zero {
        // Collinear (in projection, hence in space, as the points are coplanar and the
        // projection is injective on their plane): compare intervals along a coordinate in
        // which the line is not constant. Exact comparisons of input coordinates.
        let (i, j) = match axis {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        let k = if p[i] != q[i] || r[i] != s[i] { i } else { j };
        let (lo1, hi1) = (p[k].min(q[k]), p[k].max(q[k]));
        let (lo2, hi2) = (r[k].min(s[k]), r[k].max(s[k]));
        return lo1 <= hi2 && lo2 <= hi1;
    }
    o1.as_i32() * o2.as_i32() <= 0 && o3.as_i32() * o4.as_i32() <= 0
}

/// Does the closed segment `pq` meet the closed triangle `abc`? (Exact.)
pub fn segment_triangle(p: &Point, q: &Point, a: &Point, b: &Point, c: &Point) -> bool {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    if sp == sq && sp != Sign::Zero {
        return false;
    }
    if sp == Sign::Zero && sq == Sign::Zero {
        let Some(axis) = projection_axis(a, b, c) else {
            return false;
        };
        return point_in_triangle_2d(p, a, b, c, axis)
            || point_in_triangle_2d(q, a, b, c, axis)
            || segments_intersect_2d(p, q, a, b, axis)
            || segments_intersect_2d(p, q, b, c, axis)
            || segments_intersect_2d(p, q, c, a, axis);
    }
    // The segment's line crosses the plane at one point, which lies on the closed segment.
    // It lies in the closed triangle iff the line's orientations against the three edges do
    // not have strictly opposite signs.
    let e1 = orient3d(p, q, a, b);
    let e2 = orient3d(p, q, b, c);
    let e3 = orient3d(p, q, c, a);
    let has_pos = e1 == Sign::Positive || e2 == Sign::Positive || e3 == Sign::Positive;
    let has_neg = e1 == Sign::Negative || e2 == Sign::Negative || e3 == Sign::Negative;
    !(has_pos && has_neg)
}

/// Do the closed triangles `t` and `u` meet? (Exact; triangles non-degenerate.)
pub fn triangles_intersect(t: [&Point; 3], u: [&Point; 3]) -> bool {
    // Fast rejection: all of one triangle strictly on one side of the other's plane.
    let su = u.map(|p| orient3d(t[0], t[1], t[2], p));
    if su[0] != Sign::Zero && su[0] == su[1] && su[1] == su[2] {
        return false;
    }
    let st = t.map(|p| orient3d(u[0], u[1], u[2], p));
    if st[0] != Sign::Zero && st[0] == st[1] && st[1] == st[2] {
        return false;
    }
    (0..3).any(|i| segment_triangle(t[i], t[(i + 1) % 3], u[0], u[1], u[2]))
        || (0..3).any(|i| segment_triangle(u[i], u[(i + 1) % 3], t[0], t[1], t[2]))
}

/// Do two triangles of a mesh, with vertex ids `ti`, `ui` and corners `t`, `u`, meet
/// anywhere other than in the vertices or edge they share? Triangles with the same three
/// vertex ids (a duplicated face) always count as intersecting.
pub fn mesh_triangles_intersect(
    ti: [u32; 3],
    t: [&Point; 3],
    ui: [u32; 3],
    u: [&Point; 3],
) -> bool {
    // Shared ids: (position in t, position in u).
    let mut shared = [(0usize, 0usize); 3];
    let mut n = 0;
    for i in 0..3 {
        for j in 0..3 {
            if ti[i] == ui[j] {
                shared[n] = (i, j);
                n += 1;
            }
        }
    }
    match n {
        0 => triangles_intersect(t, u),
        1 => {
            let (i, j) = shared[0];
            let (t1, t2) = (t[(i + 1) % 3], t[(i + 2) % 3]);
            let (u1, u2) = (u[(j + 1) % 3], u[(j + 2) % 3]);
            segment_triangle(t1, t2, u[0], u[1], u[2]) || segment_triangle(u1, u2, t[0], t[1], t[2])
        }
        2 => {
            // Shared edge (x, y); the third corners a (of t) and b (of u).
            let (i0, _) = shared[0];
            let (i1, j1) = shared[1];
            let j0 = shared[0].1;
            let ia = 3 - i0 - i1;
            let jb = 3 - j0 - j1;
            let (x, y, a, b) = (t[i0], t[i1], t[ia], u[jb]);
            if orient3d(x, y, a, b) != Sign::Zero {
                return false;
            }
            let Some(axis) = projection_axis(x, y, a) else {
                return true;
            };
            orient2d_projected(x, y, a, axis) == orient2d_projected(x, y, b, axis)
        }
        _ => true,
    }
}

/// Signed crossing of the segment `p → q` through the closed triangle `abc`.
///
/// Returns `Some(0)` if they do not meet, `Some(+1)` if the segment crosses the triangle's
/// interior from its negative side to its positive side (the side its right-hand normal
/// points to), `Some(−1)` for the opposite direction, and `None` when the configuration is
/// degenerate for ray casting: the segment meets the triangle's boundary, lies in its plane
/// while meeting it, or has an endpoint on the triangle. Endpoints merely in the triangle's
/// *plane* (but off the triangle) are fine.
pub fn segment_crossing(p: &Point, q: &Point, a: &Point, b: &Point, c: &Point) -> Option<i32> {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    if sp == sq && sp != Sign::Zero {
        return Some(0);
    }
    if sp == Sign::Zero || sq == Sign::Zero {
        // An endpoint in the plane (or both): degenerate iff the segment meets the triangle.
        return if segment_triangle(p, q, a, b, c) {
            None
        } else {
            Some(0)
        };
    }
    let e1 = orient3d(p, q, a, b);
    let e2 = orient3d(p, q, b, c);
    let e3 = orient3d(p, q, c, a);
    if e1 != Sign::Zero && e1 == e2 && e2 == e3 {
        return Some(sq.as_i32());
    }
    let has_pos = e1 == Sign::Positive || e2 == Sign::Positive || e3 == Sign::Positive;
    let has_neg = e1 == Sign::Negative || e2 == Sign::Negative || e3 == Sign::Negative;
    if has_pos && has_neg {
        Some(0)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Point = [0.0, 0.0, 0.0];
    const B: Point = [1.0, 0.0, 0.0];
    const C: Point = [0.0, 1.0, 0.0];

    fn tri(p: [Point; 3]) -> [Point; 3] {
        p
    }

    fn refs(p: &[Point; 3]) -> [&Point; 3] {
        [&p[0], &p[1], &p[2]]
    }

    #[test]
    fn segment_cases() {
        // Crossing the interior.
        assert!(segment_triangle(
            &[0.2, 0.2, -1.0],
            &[0.2, 0.2, 1.0],
            &A,
            &B,
            &C
        ));
        // Missing.
        assert!(!segment_triangle(
            &[0.8, 0.8, -1.0],
            &[0.8, 0.8, 1.0],
            &A,
            &B,
            &C
        ));
        // Touching at an endpoint on the face.
        assert!(segment_triangle(
            &[0.2, 0.2, 0.0],
            &[0.2, 0.2, 1.0],
            &A,
            &B,
            &C
        ));
        // Through a vertex.
        assert!(segment_triangle(
            &[0.0, 0.0, -1.0],
            &[0.0, 0.0, 1.0],
            &A,
            &B,
            &C
        ));
        // Coplanar, crossing an edge.
        assert!(segment_triangle(
            &[-1.0, 0.5, 0.0],
            &[2.0, 0.5, 0.0],
            &A,
            &B,
            &C
        ));
        // Coplanar, outside.
        assert!(!segment_triangle(
            &[2.0, 2.0, 0.0],
            &[3.0, 1.5, 0.0],
            &A,
            &B,
            &C
        ));
        // Coplanar, collinear with an edge and overlapping it.
        assert!(segment_triangle(
            &[0.5, 0.0, 0.0],
            &[3.0, 0.0, 0.0],
            &A,
            &B,
            &C
        ));
        // Coplanar, collinear with an edge but beyond it.
        assert!(!segment_triangle(
            &[1.5, 0.0, 0.0],
            &[3.0, 0.0, 0.0],
            &A,
            &B,
            &C
        ));
    }

    #[test]
    fn triangle_pairs() {
        let t = tri([A, B, C]);
        // Piercing.
        let u = tri([[0.2, 0.2, -1.0], [0.3, 0.2, 1.0], [0.2, 0.3, 1.0]]);
        assert!(triangles_intersect(refs(&t), refs(&u)));
        // Parallel, apart.
        let u = tri([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]);
        assert!(!triangles_intersect(refs(&t), refs(&u)));
        // Coplanar, one inside the other (no edge crossings).
        let u = tri([[0.1, 0.1, 0.0], [0.2, 0.1, 0.0], [0.1, 0.2, 0.0]]);
        assert!(triangles_intersect(refs(&t), refs(&u)));
        assert!(triangles_intersect(refs(&u), refs(&t)));
        // Touching at one point (vertex of u on t's interior).
        let u = tri([[0.2, 0.2, 0.0], [0.2, 0.2, 1.0], [0.3, 0.2, 1.0]]);
        assert!(triangles_intersect(refs(&t), refs(&u)));
    }

    #[test]
    fn mesh_pairs_sharing_elements() {
        let p: Vec<Point> = vec![A, B, C, [1.0, 1.0, 0.0], [0.3, 0.3, 1.0], [0.3, 0.3, -1.0]];
        let r = |t: [u32; 3]| [&p[t[0] as usize], &p[t[1] as usize], &p[t[2] as usize]];
        // Coplanar neighbours across edge (1, 2) on opposite sides: fine.
        assert!(!mesh_triangles_intersect(
            [0, 1, 2],
            r([0, 1, 2]),
            [2, 1, 3],
            r([2, 1, 3])
        ));
        // A folded neighbour across edge (0, 1) lying on top of the first: overlap.
        let q: Vec<Point> = vec![A, B, C, [0.5, 0.2, 0.0]];
        let rq = |t: [u32; 3]| [&q[t[0] as usize], &q[t[1] as usize], &q[t[2] as usize]];
        assert!(mesh_triangles_intersect(
            [0, 1, 2],
            rq([0, 1, 2]),
            [1, 0, 3],
            rq([1, 0, 3])
        ));
        // Non-coplanar neighbours across an edge never intersect elsewhere.
        assert!(!mesh_triangles_intersect(
            [0, 1, 2],
            r([0, 1, 2]),
            [1, 0, 4],
            r([1, 0, 4])
        ));
        // Sharing vertex 0 only; triangle (0, 4, 5) pierces (0, 1, 2) along a segment.
        assert!(mesh_triangles_intersect(
            [0, 1, 2],
            r([0, 1, 2]),
            [0, 4, 5],
            r([0, 4, 5])
        ));
        // Sharing vertex 3 only, meeting only there.
        let s: Vec<Point> = vec![A, B, C, [2.0, 2.0, 0.0], [3.0, 2.0, 0.0], [2.0, 3.0, 1.0]];
        let rs = |t: [u32; 3]| [&s[t[0] as usize], &s[t[1] as usize], &s[t[2] as usize]];
        assert!(!mesh_triangles_intersect(
            [1, 2, 3],
            rs([1, 2, 3]),
            [3, 4, 5],
            rs([3, 4, 5])
        ));
        // Duplicate face.
        assert!(mesh_triangles_intersect(
            [0, 1, 2],
            r([0, 1, 2]),
            [2, 1, 0],
            r([2, 1, 0])
        ));
    }

    #[test]
    fn crossing_signs_and_degeneracies() {
        // Normal of (A, B, C) is +z.
        assert_eq!(
            segment_crossing(&[0.2, 0.2, -1.0], &[0.2, 0.2, 1.0], &A, &B, &C),
            Some(1)
        );
        assert_eq!(
            segment_crossing(&[0.2, 0.2, 1.0], &[0.2, 0.2, -1.0], &A, &B, &C),
            Some(-1)
        );
        assert_eq!(
            segment_crossing(&[0.8, 0.8, 1.0], &[0.8, 0.8, -1.0], &A, &B, &C),
            Some(0)
        );
        // Through an edge or a vertex: degenerate.
        assert_eq!(
            segment_crossing(&[0.5, 0.0, 1.0], &[0.5, 0.0, -1.0], &A, &B, &C),
            None
        );
        assert_eq!(
            segment_crossing(&[0.0, 0.0, 1.0], &[0.0, 0.0, -1.0], &A, &B, &C),
            None
        );
        // Endpoint in the plane but off the triangle: no crossing.
        assert_eq!(
            segment_crossing(&[2.0, 2.0, 0.0], &[2.0, 2.0, 1.0], &A, &B, &C),
            Some(0)
        );
        // In the plane, through the triangle: degenerate.
        assert_eq!(
            segment_crossing(&[-1.0, 0.3, 0.0], &[2.0, 0.3, 0.0], &A, &B, &C),
            None
        );
    }

    /// Independent reference: the closed triangles meet iff the linear system
    /// `Σ αᵢ tᵢ = Σ βⱼ uⱼ, Σ α = 1, Σ β = 1, α, β ≥ 0` is feasible; a feasible system has a
    /// basic feasible solution, so we enumerate all column subsets and solve each exactly in
    /// rational arithmetic (small integer coordinates). Returns the basic feasible solutions.
    fn basic_feasible_solutions(t: &[Point; 3], u: &[Point; 3]) -> Vec<[Frac; 6]> {
        let mut cols = [[0i128; 5]; 6];
        for i in 0..3 {
            cols[i] = [t[i][0] as i128, t[i][1] as i128, t[i][2] as i128, 1, 0];
            cols[3 + i] = [-u[i][0] as i128, -u[i][1] as i128, -u[i][2] as i128, 0, 1];
        }
        let rhs = [0i128, 0, 0, 1, 1];
        let mut out = Vec::new();
        for mask in 1u32..64 {
            let idx: Vec<usize> = (0..6).filter(|&k| mask & (1 << k) != 0).collect();
            if let Some(x) = solve(&idx.iter().map(|&k| cols[k]).collect::<Vec<_>>(), &rhs) {
                if x.iter().all(|f| f.num >= 0) {
                    let mut full = [Frac { num: 0, den: 1 }; 6];
                    for (j, &k) in idx.iter().enumerate() {
                        full[k] = x[j];
                    }
                    out.push(full);
                }
            }
        }
        out
    }

    #[derive(Clone, Copy, Debug)]
    struct Frac {
        num: i128,
        den: i128, // > 0
    }

    fn gcd(a: i128, b: i128) -> i128 {
        if b == 0 {
            a.abs()
        } else {
            gcd(b, a % b)
        }
    }

    fn frac(num: i128, den: i128) -> Frac {
        let g = gcd(num, den).max(1);
        let s = if den < 0 { -1 } else { 1 };
        Frac {
            num: s * num / g,
            den: s * den / g,
        }
    }

    /// Unique solution of `A x = b` for the given columns if the columns are independent and
    /// the system is consistent (exact Gaussian elimination over the rationals).
    fn solve(cols: &[[i128; 5]], b: &[i128; 5]) -> Option<Vec<Frac>> {
        let n = cols.len();
        // Augmented 5 × (n + 1) matrix of fractions.
        let mut m: Vec<Vec<Frac>> = (0..5)
            .map(|r| {
                let mut row: Vec<Frac> = (0..n).map(|c| frac(cols[c][r], 1)).collect();
                row.push(frac(b[r], 1));
                row
            })
            .collect();
        let sub = |x: Frac, y: Frac| frac(x.num * y.den - y.num * x.den, x.den * y.den);
        let mul = |x: Frac, y: Frac| frac(x.num * y.num, x.den * y.den);
        let div = |x: Frac, y: Frac| frac(x.num * y.den, x.den * y.num);
        let mut row = 0;
        for c in 0..n {
            let piv = (row..5).find(|&r| m[r][c].num != 0)?;
            m.swap(row, piv);
            for r in 0..5 {
                if r != row && m[r][c].num != 0 {
                    let f = div(m[r][c], m[row][c]);
                    for k in 0..=n {
                        m[r][k] = sub(m[r][k], mul(f, m[row][k]));
                    }
                }
            }
            row += 1;
        }
        // Consistency: remaining rows must have zero right-hand side.
        if (row..5).any(|r| m[r][n].num != 0) {
            return None;
        }
        Some((0..n).map(|c| div(m[c][n], m[c][c])).collect())
    }

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 4) as f64
        }
    }

    #[test]
    fn triangles_intersect_matches_lp_reference_on_integer_grids() {
        let mut rnd = lcg(0x9e3779b97f4a7c15);
        let (mut yes, mut no) = (0, 0);
        for _ in 0..6_000 {
            let t: [Point; 3] = std::array::from_fn(|_| [rnd(), rnd(), rnd()]);
            let u: [Point; 3] = std::array::from_fn(|_| [rnd(), rnd(), rnd()]);
            if projection_axis(&t[0], &t[1], &t[2]).is_none()
                || projection_axis(&u[0], &u[1], &u[2]).is_none()
            {
                continue;
            }
            let want = !basic_feasible_solutions(&t, &u).is_empty();
            assert_eq!(triangles_intersect(refs(&t), refs(&u)), want, "{t:?} {u:?}");
            if want {
                yes += 1;
            } else {
                no += 1;
            }
        }
        assert!(yes > 300 && no > 300, "{yes} {no}");
    }

    #[test]
    fn mesh_triangles_intersect_matches_lp_reference() {
        let mut rnd = lcg(0x2545f4914f6cdd1d);
        let mut counts = [[0usize; 2]; 2];
        for round in 0..9_000 {
            let t: [Point; 3] = std::array::from_fn(|_| [rnd(), rnd(), rnd()]);
            let mut u: [Point; 3] = std::array::from_fn(|_| [rnd(), rnd(), rnd()]);
            let ti = [0u32, 1, 2];
            let mut ui = [3u32, 4, 5];
            let shared = 1 + round % 2; // one vertex or one edge
                                        // u's corner j takes t's corner i (edge: also the next corner, reversed order).
            let (i, j) = ((round / 2) % 3, (round / 6) % 3);
            u[j] = t[i];
            ui[j] = ti[i];
            if shared == 2 {
                let (i2, j2) = ((i + 1) % 3, (j + 2) % 3);
                u[j2] = t[i2];
                ui[j2] = ti[i2];
            }
            if projection_axis(&t[0], &t[1], &t[2]).is_none()
                || projection_axis(&u[0], &u[1], &u[2]).is_none()
            {
                continue;
            }
            // Improper iff some basic feasible solution puts weight on a non-shared corner
            // of t (barycentric coordinates in a non-degenerate triangle are unique, and the
            // maximum of that weight over the intersection is attained at a vertex).
            let non_shared: Vec<usize> = (0..3).filter(|&k| !ui.contains(&ti[k])).collect();
            let want = basic_feasible_solutions(&t, &u)
                .iter()
                .any(|x| non_shared.iter().any(|&k| x[k].num > 0));
            let got = mesh_triangles_intersect(ti, refs(&t), ui, refs(&u));
            assert_eq!(got, want, "shared {shared}: {t:?} {u:?}");
            counts[shared - 1][want as usize] += 1;
        }
        for c in counts {
            assert!(c[0] > 150 && c[1] > 150, "{counts:?}");
        }
    }
}
