//! Exact contact tests between an **open** segment `(p, q)` and a **closed** triangle, a
//! closed segment or a point — the kernel of visibility (paper §3.1, Definition 1).
//!
//! What it computes: whether the open segment `(p, q) = [p, q] \ {p, q}` has a point in
//! common with the closed triangle `abc` (interior, edges and corners), and, for
//! [`classify`], how: through the triangle's interior, through the relative interior of an
//! edge, through a corner, or lying in the triangle's plane.
//!
//! Guarantee: every decision is a sign of [`crate::geometry::predicates`] (`orient3d`,
//! `orient2d_projected`) on the input coordinates, or an exact comparison of input
//! coordinates — no epsilon anywhere — so the answer is the exact one for the `f64` inputs,
//! including every degenerate contact: the segment passing exactly through a corner or along
//! an edge line, lying in the triangle's plane (overlap, along an edge, ending on it),
//! touching the plane only at an endpoint (which is *not* a contact: endpoints are excluded),
//! zero-length segments (the open segment is empty) and zero-area triangles (treated as the
//! union of their closed edges).
//!
//! Method: the two plane sides `orient3d(a, b, c, p)`, `orient3d(a, b, c, q)` separate the
//! transversal case (strictly opposite sides: the crossing point is strictly inside the
//! segment; three `orient3d(p, q, ·, ·)` edge signs place it in the closed triangle) from the
//! coplanar case (both zero), which is solved exactly in 2D after dropping an axis along which
//! the triangle does not project to a line (the projection is then an affine bijection of the
//! plane, so it preserves every incidence). One endpoint on the plane and the other off it is
//! never a contact. Written by hand because no crate offers exact open-segment/closed-triangle
//! classification with degenerate contacts (parry and friends work in floating point with
//! tolerances).
//!
//! Cost: O(1); 2 `orient3d` for the common rejection, at most 5 `orient3d` in the transversal
//! case, a bounded number of `orient2d` in the coplanar case.

use crate::geometry::predicates::{orient2d_projected, orient3d, Sign};
use crate::math::Point;

/// How an open segment meets a closed triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Contact {
    /// No common point.
    Disjoint,
    /// The segment crosses the triangle's plane at a point of the open triangle.
    Interior,
    /// The segment crosses the plane at a point in the relative interior of edge `k`
    /// (edge `k` joins corners `k` and `(k + 1) % 3`).
    Edge(u8),
    /// The segment crosses the plane exactly at corner `k`.
    Vertex(u8),
    /// The segment lies in the triangle's plane and has a point in common with it
    /// (overlap, along an edge, through a corner...). Also used for zero-area triangles.
    Coplanar,
}

impl Contact {
    /// True for every contact except [`Contact::Disjoint`].
    #[inline]
    pub fn touches(self) -> bool {
        self != Contact::Disjoint
    }
}

#[inline]
fn mul(a: Sign, b: Sign) -> i32 {
    a.as_i32() * b.as_i32()
}

/// Does the open segment `(p, q)` touch the closed triangle `(a, b, c)`?
#[inline]
pub fn touches(p: &Point, q: &Point, a: &Point, b: &Point, c: &Point) -> bool {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    touches_given_sides(p, q, a, b, c, sp, sq)
}

/// [`touches`] when the plane sides `sp = orient3d(a, b, c, p)` and
/// `sq = orient3d(a, b, c, q)` are already known (for instance `sq == Zero` because `q` is a
/// corner of the triangle). Passing wrong signs gives wrong answers.
#[inline]
pub fn touches_given_sides(
    p: &Point,
    q: &Point,
    a: &Point,
    b: &Point,
    c: &Point,
    sp: Sign,
    sq: Sign,
) -> bool {
    match (sp, sq) {
        (Sign::Zero, Sign::Zero) => coplanar_touches(p, q, a, b, c),
        (Sign::Zero, _) | (_, Sign::Zero) => false,
        _ if sp == sq => false,
        _ => {
            // Transversal: the line pq meets the closed triangle iff the three edge signs
            // never take both strict signs.
            let o1 = orient3d(p, q, a, b);
            let o2 = orient3d(p, q, b, c);
            if mul(o1, o2) < 0 {
                return false;
            }
            let o3 = orient3d(p, q, c, a);
            mul(o1, o3) >= 0 && mul(o2, o3) >= 0
        }
    }
}

/// Exact classification of the open segment `(p, q)` against the closed triangle `(a, b, c)`.
pub fn classify(p: &Point, q: &Point, a: &Point, b: &Point, c: &Point) -> Contact {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    match (sp, sq) {
        (Sign::Zero, Sign::Zero) => {
            if coplanar_touches(p, q, a, b, c) {
                Contact::Coplanar
            } else {
                Contact::Disjoint
            }
        }
        (Sign::Zero, _) | (_, Sign::Zero) => Contact::Disjoint,
        _ if sp == sq => Contact::Disjoint,
        _ => {
            let o = [
                orient3d(p, q, a, b),
                orient3d(p, q, b, c),
                orient3d(p, q, c, a),
            ];
            let pos = o.contains(&Sign::Positive);
            let neg = o.contains(&Sign::Negative);
            if pos && neg {
                return Contact::Disjoint;
            }
            let zeros: Vec<usize> = (0..3).filter(|&k| o[k] == Sign::Zero).collect();
            match zeros.as_slice() {
                [] => Contact::Interior,
                [k] => Contact::Edge(*k as u8),
                // Edges k and k+1 share corner k+1; edges 2 and 0 share corner 0.
                [0, 1] => Contact::Vertex(1),
                [1, 2] => Contact::Vertex(2),
                [0, 2] => Contact::Vertex(0),
                // Three zero edge signs would put the line in the plane, contradicting
                // sp != 0; kept total for safety.
                _ => Contact::Coplanar,
            }
        }
    }
}

/// An axis along which the triangle `(a, b, c)` does not project to a line, with the sign of
/// its projected orientation; `None` for a zero-area triangle. The float normal only orders
/// the tries; each try is an exact sign.
#[inline]
fn projection_axis(a: &Point, b: &Point, c: &Point) -> Option<(usize, Sign)> {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        (u[1] * v[2] - u[2] * v[1]).abs(),
        (u[2] * v[0] - u[0] * v[2]).abs(),
        (u[0] * v[1] - u[1] * v[0]).abs(),
    ];
    let first = if n[0] >= n[1] && n[0] >= n[2] {
        0
    } else if n[1] >= n[2] {
        1
    } else {
        2
    };
    for axis in [first, (first + 1) % 3, (first + 2) % 3] {
        let s = orient2d_projected(a, b, c, axis);
        if s != Sign::Zero {
            return Some((axis, s));
        }
    }
    None
}

#[inline]
fn same_point(p: &Point, q: &Point) -> bool {
    p[0] == q[0] && p[1] == q[1] && p[2] == q[2]
}

/// An axis along which `p` and `q` differ (`None` when they are equal).
#[inline]
fn differing_axis(p: &Point, q: &Point) -> Option<usize> {
    (0..3).find(|&k| p[k] != q[k])
}

/// For points known to be collinear with the line `pq` (`p != q`): does the open interval
/// `(p, q)` meet the closed interval `[u, w]`? Exact: along a line, order is the order of any
/// coordinate that varies.
#[inline]
fn collinear_overlap(p: &Point, q: &Point, u: &Point, w: &Point) -> bool {
    let Some(k) = differing_axis(p, q) else {
        return false;
    };
    let (lo, hi) = if p[k] < q[k] {
        (p[k], q[k])
    } else {
        (q[k], p[k])
    };
    let (m, mm) = if u[k] <= w[k] {
        (u[k], w[k])
    } else {
        (w[k], u[k])
    };
    m < hi && mm > lo
}

/// Coplanar case: `p`, `q`, `a`, `b`, `c` lie in one plane (or the triangle has zero area).
pub fn coplanar_touches(p: &Point, q: &Point, a: &Point, b: &Point, c: &Point) -> bool {
    if same_point(p, q) {
        return false;
    }
    let Some((axis, sigma)) = projection_axis(a, b, c) else {
        // Zero-area triangle: its closed point set is the union of its closed edges.
        return segment_touches_closed_segment(p, q, a, b)
            || segment_touches_closed_segment(p, q, b, c)
            || segment_touches_closed_segment(p, q, c, a);
    };
    let corners = [a, b, c];
    // d[i](x) > 0: x strictly on the inner side of edge i (edge i = corners i, i+1).
    let side = |i: usize, x: &Point| -> Sign {
        let s = orient2d_projected(corners[i], corners[(i + 1) % 3], x, axis);
        if sigma == Sign::Negative {
            s.flip()
        } else {
            s
        }
    };
    let dp = [side(0, p), side(1, p), side(2, p)];
    let dq = [side(0, q), side(1, q), side(2, q)];
    // Both endpoints strictly outside one edge line: separated.
    if (0..3).any(|i| dp[i] == Sign::Negative && dq[i] == Sign::Negative) {
        return false;
    }
    // An endpoint strictly inside: the open segment enters the interior.
    if dp.iter().all(|&s| s == Sign::Positive) || dq.iter().all(|&s| s == Sign::Positive) {
        return true;
    }
    // The open segment meets a closed edge.
    for i in 0..3 {
        if open_closed_2d(p, q, corners[i], corners[(i + 1) % 3], axis) {
            return true;
        }
    }
    // Both endpoints on the boundary, not on a common edge: the chord runs through the
    // interior without touching the boundary again.
    let on_boundary = |d: &[Sign; 3]| d.iter().all(|&s| s != Sign::Negative);
    if on_boundary(&dp) && on_boundary(&dq) {
        let common_edge = (0..3).any(|i| dp[i] == Sign::Zero && dq[i] == Sign::Zero);
        return !common_edge;
    }
    false
}

/// Coplanar 2D test in the projection dropping `axis` (a bijection of the common plane):
/// does the open segment `(p, q)` meet the closed segment `[u, w]` (`u != w`, `p != q`)?
#[inline]
fn open_closed_2d(p: &Point, q: &Point, u: &Point, w: &Point, axis: usize) -> bool {
    let o1 = orient2d_projected(p, q, u, axis);
    let o2 = orient2d_projected(p, q, w, axis);
    if o1 == Sign::Zero && o2 == Sign::Zero {
        return collinear_overlap(p, q, u, w);
    }
    if mul(o1, o2) > 0 {
        return false;
    }
    let o3 = orient2d_projected(u, w, p, axis);
    let o4 = orient2d_projected(u, w, q, axis);
    mul(o3, o4) < 0
}

/// Does the open segment `(p, q)` meet the closed segment `[u, w]` in 3D? (`u == w` allowed:
/// then `[u, w]` is a point.) Exact.
pub fn segment_touches_closed_segment(p: &Point, q: &Point, u: &Point, w: &Point) -> bool {
    if same_point(p, q) {
        return false;
    }
    if same_point(u, w) {
        return open_segment_contains(p, q, u);
    }
    if orient3d(p, q, u, w) != Sign::Zero {
        return false;
    }
    // Coplanar: find a projection that is a bijection of the common plane, i.e. one in which
    // some non-collinear triple of the four points keeps a non-zero orientation.
    for axis in 0..3 {
        if orient2d_projected(p, q, u, axis) != Sign::Zero
            || orient2d_projected(p, q, w, axis) != Sign::Zero
        {
            return open_closed_2d(p, q, u, w, axis);
        }
    }
    // u and w both on the line pq (in every projection): a 1D problem.
    collinear_overlap(p, q, u, w)
}

/// Is `x` a point of the open segment `(p, q)`? Exact.
pub fn open_segment_contains(p: &Point, q: &Point, x: &Point) -> bool {
    let Some(k) = differing_axis(p, q) else {
        return false;
    };
    if !crate::geometry::predicates::collinear(p, q, x) {
        return false;
    }
    let (lo, hi) = if p[k] < q[k] {
        (p[k], q[k])
    } else {
        (q[k], p[k])
    };
    lo < x[k] && x[k] < hi
}

/// Where a point lies relative to a closed triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PointOnTriangle {
    /// Not a point of the closed triangle.
    Outside,
    /// In the open triangle.
    Interior,
    /// In the relative interior of edge `k` (corners `k`, `(k + 1) % 3`).
    Edge(u8),
    /// At corner `k`.
    Vertex(u8),
}

/// Exact location of `x` relative to the closed triangle `(a, b, c)`. A zero-area triangle is
/// its closed edges: a point on it reports the first edge (or corner) containing it.
pub fn point_on_triangle(x: &Point, a: &Point, b: &Point, c: &Point) -> PointOnTriangle {
    if orient3d(a, b, c, x) != Sign::Zero {
        return PointOnTriangle::Outside;
    }
    let corners = [a, b, c];
    for (k, v) in corners.iter().enumerate() {
        if same_point(x, v) {
            return PointOnTriangle::Vertex(k as u8);
        }
    }
    let Some((axis, sigma)) = projection_axis(a, b, c) else {
        for k in 0..3 {
            if open_segment_contains(corners[k], corners[(k + 1) % 3], x) {
                return PointOnTriangle::Edge(k as u8);
            }
        }
        return PointOnTriangle::Outside;
    };
    let mut zero = None;
    for i in 0..3 {
        let mut s = orient2d_projected(corners[i], corners[(i + 1) % 3], x, axis);
        if sigma == Sign::Negative {
            s = s.flip();
        }
        match s {
            Sign::Negative => return PointOnTriangle::Outside,
            Sign::Zero => zero = Some(i),
            Sign::Positive => {}
        }
    }
    // Two zero edge signs would make x a corner, handled above.
    match zero {
        None => PointOnTriangle::Interior,
        Some(i) => PointOnTriangle::Edge(i as u8),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Point = [0.0, 0.0, 0.0];
    const B: Point = [4.0, 0.0, 0.0];
    const C: Point = [0.0, 4.0, 0.0];

    fn cl(p: Point, q: Point) -> Contact {
        let c = classify(&p, &q, &A, &B, &C);
        assert_eq!(c.touches(), touches(&p, &q, &A, &B, &C), "{p:?} {q:?}");
        // Symmetric in the endpoints.
        assert_eq!(
            c.touches(),
            touches(&q, &p, &A, &B, &C),
            "asymmetric {p:?} {q:?}"
        );
        c
    }

    #[test]
    fn transversal_cases() {
        assert_eq!(cl([1.0, 1.0, -1.0], [1.0, 1.0, 1.0]), Contact::Interior);
        assert_eq!(cl([2.0, 0.0, -1.0], [2.0, 0.0, 1.0]), Contact::Edge(0));
        assert_eq!(cl([2.0, 2.0, -1.0], [2.0, 2.0, 1.0]), Contact::Edge(1));
        assert_eq!(cl([0.0, 2.0, -1.0], [0.0, 2.0, 1.0]), Contact::Edge(2));
        assert_eq!(cl([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]), Contact::Vertex(0));
        assert_eq!(cl([4.0, 0.0, -1.0], [4.0, 0.0, 1.0]), Contact::Vertex(1));
        assert_eq!(cl([0.0, 4.0, -1.0], [0.0, 4.0, 1.0]), Contact::Vertex(2));
        assert_eq!(cl([3.0, 3.0, -1.0], [3.0, 3.0, 1.0]), Contact::Disjoint);
        // Same side.
        assert_eq!(cl([1.0, 1.0, 1.0], [1.0, 1.0, 2.0]), Contact::Disjoint);
    }

    #[test]
    fn endpoint_on_triangle_is_not_a_contact() {
        assert_eq!(cl([1.0, 1.0, 0.0], [1.0, 1.0, 1.0]), Contact::Disjoint);
        assert_eq!(cl([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]), Contact::Disjoint);
        assert_eq!(cl([1.0, 1.0, 1.0], [2.0, 0.0, 0.0]), Contact::Disjoint);
    }

    #[test]
    fn coplanar_cases() {
        // Overlapping the interior.
        assert_eq!(cl([-1.0, 1.0, 0.0], [5.0, 1.0, 0.0]), Contact::Coplanar);
        // Along edge 0, beyond both corners.
        assert_eq!(cl([-1.0, 0.0, 0.0], [5.0, 0.0, 0.0]), Contact::Coplanar);
        // Along edge 0 from a corner to the inside of the edge.
        assert_eq!(cl([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), Contact::Coplanar);
        // On edge line, touching only at the endpoint corner: no contact.
        assert_eq!(cl([-2.0, 0.0, 0.0], [0.0, 0.0, 0.0]), Contact::Disjoint);
        // Collinear with edge 0, disjoint.
        assert_eq!(cl([5.0, 0.0, 0.0], [6.0, 0.0, 0.0]), Contact::Disjoint);
        // From a corner out of the triangle.
        assert_eq!(cl([0.0, 0.0, 0.0], [-1.0, -1.0, 0.0]), Contact::Disjoint);
        // From a corner into the triangle.
        assert_eq!(cl([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]), Contact::Coplanar);
        // Chord between two edges.
        assert_eq!(cl([2.0, 0.0, 0.0], [0.0, 2.0, 0.0]), Contact::Coplanar);
        // Through a corner only.
        assert_eq!(cl([-1.0, 5.0, 0.0], [1.0, 3.0, 0.0]), Contact::Coplanar);
        // Passing by a corner.
        assert_eq!(cl([-1.0, 5.0, 0.0], [1.0, 3.5, 0.0]), Contact::Disjoint);
        // Inside to inside.
        assert_eq!(cl([0.5, 0.5, 0.0], [1.0, 1.0, 0.0]), Contact::Coplanar);
        // Zero length.
        assert_eq!(cl([0.5, 0.5, 0.0], [0.5, 0.5, 0.0]), Contact::Disjoint);
    }

    #[test]
    fn degenerate_triangle() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 1.0, 1.0];
        let c = [2.0, 2.0, 2.0];
        assert!(touches(&[1.0, 0.0, 1.0], &[1.0, 2.0, 1.0], &a, &b, &c));
        assert!(!touches(&[1.0, 0.0, 1.0], &[1.0, 2.0, 1.5], &a, &b, &c));
        assert!(touches(&[-1.0, -1.0, -1.0], &[0.5, 0.5, 0.5], &a, &b, &c));
        assert!(!touches(&[-1.0, -1.0, -1.0], &[0.0, 0.0, 0.0], &a, &b, &c));
        // Point triangle.
        let p = [1.0, 2.0, 3.0];
        assert!(touches(&[0.0, 0.0, 0.0], &[2.0, 4.0, 6.0], &p, &p, &p));
        assert!(!touches(&[0.0, 0.0, 0.0], &[1.0, 2.0, 3.0], &p, &p, &p));
    }

    #[test]
    fn point_location_on_triangle() {
        use PointOnTriangle::*;
        assert_eq!(point_on_triangle(&[1.0, 1.0, 0.0], &A, &B, &C), Interior);
        assert_eq!(point_on_triangle(&[1.0, 0.0, 0.0], &A, &B, &C), Edge(0));
        assert_eq!(point_on_triangle(&[2.0, 2.0, 0.0], &A, &B, &C), Edge(1));
        assert_eq!(point_on_triangle(&[0.0, 3.0, 0.0], &A, &B, &C), Edge(2));
        assert_eq!(point_on_triangle(&[0.0, 4.0, 0.0], &A, &B, &C), Vertex(2));
        assert_eq!(point_on_triangle(&[3.0, 3.0, 0.0], &A, &B, &C), Outside);
        assert_eq!(point_on_triangle(&[1.0, 1.0, 1e-300], &A, &B, &C), Outside);
    }

    #[test]
    fn skew_and_coplanar_segments() {
        let u = [0.0, 0.0, 0.0];
        let w = [2.0, 0.0, 0.0];
        assert!(segment_touches_closed_segment(
            &[1.0, -1.0, 0.0],
            &[1.0, 1.0, 0.0],
            &u,
            &w
        ));
        assert!(!segment_touches_closed_segment(
            &[1.0, -1.0, 0.1],
            &[1.0, 1.0, 0.0],
            &u,
            &w
        ));
        assert!(!segment_touches_closed_segment(
            &[1.0, 0.0, 0.0],
            &[1.0, 1.0, 0.0],
            &u,
            &w
        ));
        assert!(segment_touches_closed_segment(
            &[1.0, 0.0, 0.0],
            &[3.0, 0.0, 0.0],
            &u,
            &w
        ));
        assert!(!segment_touches_closed_segment(
            &[2.0, 0.0, 0.0],
            &[3.0, 0.0, 0.0],
            &u,
            &w
        ));
    }
}
