//! The exact segment kernel and point location against independent integer references on
//! grid coordinates (where every degeneracy occurs): the open-segment/closed-triangle test
//! against parametric clipping in exact integer arithmetic, tet location against exact
//! integer barycentric coordinates.

use proptest::prelude::*;
use stardec::geometry::locate::{point_in_tet, InTet, TetLocator};
use stardec::geometry::segment::{self, Contact};
use stardec::mesh::{Point, TetMesh};

type I = i128;

fn iv(p: &Point) -> [I; 3] {
    [p[0] as I, p[1] as I, p[2] as I]
}
fn sub(a: [I; 3], b: [I; 3]) -> [I; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [I; 3], b: [I; 3]) -> [I; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [I; 3], b: [I; 3]) -> I {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Rational t = num / den with den > 0.
#[derive(Clone, Copy)]
struct Q(I, I);
fn le(a: Q, b: Q) -> bool {
    a.0 * b.1 <= b.0 * a.1
}
fn lt(a: Q, b: Q) -> bool {
    a.0 * b.1 < b.0 * a.1
}

/// Reference: does the open segment (p, q) meet the closed triangle (a, b, c)? Integer
/// coordinates, non-degenerate triangle. Parametric clipping: the set of t in [0, 1] with
/// p + t (q - p) in the closed triangle is an interval, computed exactly.
pub fn reference_touches(p: &Point, q: &Point, a: &Point, b: &Point, c: &Point) -> Option<bool> {
    let (p, q, a, b, c) = (iv(p), iv(q), iv(a), iv(b), iv(c));
    let n = cross(sub(b, a), sub(c, a));
    if n == [0, 0, 0] {
        return None;
    }
    let d = sub(q, p);
    if d == [0, 0, 0] {
        return Some(false);
    }
    let alpha = dot(n, sub(p, a));
    let beta = dot(n, d);
    let (mut lo, mut hi) = if beta == 0 {
        if alpha != 0 {
            return Some(false);
        }
        (Q(0, 1), Q(1, 1))
    } else {
        let t = if beta > 0 {
            Q(-alpha, beta)
        } else {
            Q(alpha, -beta)
        };
        if lt(t, Q(0, 1)) || lt(Q(1, 1), t) {
            return Some(false);
        }
        (t, t)
    };
    for (e0, e1) in [(a, b), (b, c), (c, a)] {
        // g(x) = ((e1 - e0) x (x - e0)) . n >= 0 inside; g(p + t d) = g0 + t g1.
        let e = sub(e1, e0);
        let g0 = dot(cross(e, sub(p, e0)), n);
        let g1 = dot(cross(e, d), n);
        if g1 == 0 {
            if g0 < 0 {
                return Some(false);
            }
        } else if g1 > 0 {
            // t >= -g0 / g1
            let t = Q(-g0, g1);
            if lt(lo, t) {
                lo = t;
            }
        } else {
            // t <= g0 / -g1
            let t = Q(g0, -g1);
            if lt(t, hi) {
                hi = t;
            }
        }
    }
    Some(le(lo, hi) && lt(lo, Q(1, 1)) && lt(Q(0, 1), hi))
}

fn grid_point(r: i32) -> impl Strategy<Value = Point> {
    (-r..=r, -r..=r, -r..=r).prop_map(|(x, y, z)| [x as f64, y as f64, z as f64])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20000, ..ProptestConfig::default() })]

    #[test]
    fn segment_triangle_matches_integer_reference(
        p in grid_point(3), q in grid_point(3),
        a in grid_point(2), b in grid_point(2), c in grid_point(2),
    ) {
        let got = segment::touches(&p, &q, &a, &b, &c);
        let cls = segment::classify(&p, &q, &a, &b, &c);
        prop_assert_eq!(got, cls.touches());
        prop_assert_eq!(got, segment::touches(&q, &p, &a, &b, &c));
        prop_assert_eq!(got, segment::touches(&p, &q, &b, &c, &a));
        prop_assert_eq!(got, segment::touches(&p, &q, &a, &c, &b));
        if let Some(want) = reference_touches(&p, &q, &a, &b, &c) {
            prop_assert_eq!(got, want, "p={:?} q={:?} tri={:?} {:?} {:?} class {:?}", p, q, a, b, c, cls);
        }
    }

    /// Flattened cases: everything in the plane z = 0 (coplanar contacts dominate).
    #[test]
    fn coplanar_segment_triangle_matches_integer_reference(
        p in (-3i32..=3, -3i32..=3), q in (-3i32..=3, -3i32..=3),
        a in (-2i32..=2, -2i32..=2), b in (-2i32..=2, -2i32..=2), c in (-2i32..=2, -2i32..=2),
        tilt in 0i32..3,
    ) {
        // A plane through the origin: z = tilt * x (exact on integers).
        let lift = |(x, y): (i32, i32)| [x as f64, y as f64, (tilt * x) as f64];
        let (p, q, a, b, c) = (lift(p), lift(q), lift(a), lift(b), lift(c));
        let got = segment::touches(&p, &q, &a, &b, &c);
        if let Some(want) = reference_touches(&p, &q, &a, &b, &c) {
            prop_assert_eq!(got, want, "p={:?} q={:?} tri={:?} {:?} {:?}", p, q, a, b, c);
            prop_assert_eq!(segment::classify(&p, &q, &a, &b, &c) == Contact::Coplanar, got);
        }
    }
}

#[test]
fn reference_sanity() {
    // The reference itself on hand-checked cases.
    let a = [0.0, 0.0, 0.0];
    let b = [2.0, 0.0, 0.0];
    let c = [0.0, 2.0, 0.0];
    let r = |p: Point, q: Point| reference_touches(&p, &q, &a, &b, &c).unwrap();
    assert!(r([1.0, 0.0, -1.0], [0.0, 1.0, 1.0]));
    assert!(!r([3.0, 3.0, -1.0], [3.0, 3.0, 1.0]));
    assert!(!r([-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]));
    assert!(r([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]));
    assert!(!r([1.0, 1.0, 0.0], [1.0, 1.0, 3.0]));
}

/// Unit cubes of an n x n x n grid, each split into 6 positively oriented tets along its
/// main diagonal (conforming across cubes).
fn grid_tets(n: usize) -> TetMesh {
    let id = |x: usize, y: usize, z: usize| (x + (n + 1) * (y + (n + 1) * z)) as u32;
    let mut positions = Vec::new();
    for z in 0..=n {
        for y in 0..=n {
            for x in 0..=n {
                positions.push([x as f64, y as f64, z as f64]);
            }
        }
    }
    let mut tets = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let c = |dx: usize, dy: usize, dz: usize| id(x + dx, y + dy, z + dz);
                let v0 = c(0, 0, 0);
                let v7 = c(1, 1, 1);
                // Paths 0 -> 7 through the axis permutations.
                for perm in [
                    [0, 1, 2],
                    [0, 2, 1],
                    [1, 0, 2],
                    [1, 2, 0],
                    [2, 0, 1],
                    [2, 1, 0],
                ] {
                    let mut d = [0usize; 3];
                    d[perm[0]] = 1;
                    let v1 = c(d[0], d[1], d[2]);
                    d[perm[1]] = 1;
                    let v2 = c(d[0], d[1], d[2]);
                    let mut t = [v0, v1, v2, v7];
                    let pt = |v: u32| {
                        let p: [f64; 3] = positions[v as usize];
                        [p[0] as i64, p[1] as i64, p[2] as i64]
                    };
                    let (a, b, cc, dd) = (pt(t[0]), pt(t[1]), pt(t[2]), pt(t[3]));
                    let vol = det(a, b, cc, dd);
                    if vol < 0 {
                        t.swap(1, 2);
                    }
                    tets.push(t);
                }
            }
        }
    }
    TetMesh {
        positions,
        tets,
        labels: None,
    }
}

fn det(a: [i64; 3], b: [i64; 3], c: [i64; 3], d: [i64; 3]) -> i64 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0])
}

/// Reference position from exact integer barycentric coordinates (points on the quarter grid,
/// scaled by 4 to integers).
fn reference_in_tet(m: &TetMesh, t: usize, p: &Point) -> Option<InTet> {
    let s = |q: &Point| {
        [
            (4.0 * q[0]) as i64,
            (4.0 * q[1]) as i64,
            (4.0 * q[2]) as i64,
        ]
    };
    let c: Vec<[i64; 3]> = m.tets[t]
        .iter()
        .map(|&v| s(&m.positions[v as usize]))
        .collect();
    let x = s(p);
    let total = det(c[0], c[1], c[2], c[3]);
    assert!(total > 0);
    // Barycentric weight of corner i: volume with corner i replaced by x.
    let mut w = [0i64; 4];
    for i in 0..4 {
        let mut cc = [c[0], c[1], c[2], c[3]];
        cc[i] = x;
        w[i] = det(cc[0], cc[1], cc[2], cc[3]);
    }
    if w.iter().any(|&wi| wi < 0) {
        return None;
    }
    let nz: Vec<u8> = (0..4u8).filter(|&i| w[i as usize] > 0).collect();
    Some(match nz.len() {
        4 => InTet::Interior,
        3 => InTet::Face((0..4u8).find(|i| !nz.contains(i)).unwrap()),
        2 => InTet::Edge(nz[0], nz[1]),
        _ => InTet::Vertex(nz[0]),
    })
}

#[test]
fn tet_location_matches_barycentric_reference() {
    let m = grid_tets(3);
    let loc = TetLocator::new(&m);
    let mut kinds = [0usize; 5];
    for x in -1..=13 {
        for y in -1..=13 {
            for z in -1..=13 {
                let p = [x as f64 * 0.25, y as f64 * 0.25, z as f64 * 0.25];
                let want: Vec<(u32, InTet)> = (0..m.tets.len())
                    .filter_map(|t| reference_in_tet(&m, t, &p).map(|k| (t as u32, k)))
                    .collect();
                let got: Vec<(u32, InTet)> = loc
                    .containing_tets(&p)
                    .into_iter()
                    .map(|h| (h.tet, h.position))
                    .collect();
                assert_eq!(got, want, "point {p:?}");
                for (t, k) in &want {
                    assert_eq!(point_in_tet(m.corners(*t as usize), &p), Some(*k));
                }
                let first = loc.locate(&p);
                assert_eq!(first.map(|h| h.tet), want.first().map(|w| w.0));
                match want.first().map(|w| w.1) {
                    None => kinds[0] += 1,
                    Some(InTet::Interior) => kinds[1] += 1,
                    Some(InTet::Face(_)) => kinds[2] += 1,
                    Some(InTet::Edge(..)) => kinds[3] += 1,
                    Some(InTet::Vertex(_)) => kinds[4] += 1,
                }
            }
        }
    }
    // Every kind of position was exercised.
    assert!(kinds.iter().all(|&k| k > 0), "{kinds:?}");
}
