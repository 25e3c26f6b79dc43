//! Inner Voronoi poles of the boundary vertices (Amenta–Bern): for each surface vertex `v`,
//! among the circumcentres of the Delaunay tets incident to `v` (the Voronoi vertices of
//! `v`'s cell), the one farthest from `v` against the outward normal — kept only if it lies
//! strictly inside the solid (exact test). Poles approximate the medial axis; the skeleton
//! uses them as attractors during contraction and to centre skeleton nodes.
//!
//! The Delaunay tetrahedralization comes from TetGen through
//! [`crate::tetrahedralize::delaunay`] (which serializes calls: TetGen is not thread-safe).
//!
//! Guarantee: every returned pole is strictly inside the solid (checked with the exact
//! [`SolidLocator`] of [`crate::geometry::locate`]); a vertex with no inner circumcentre (or
//! a duplicated input point) gets `None`.
//!
//! Cost: O(n log n) expected for the Delaunay tetrahedralization of n points, plus O(1)
//! exact point-in-solid queries per vertex (O(log n) each) in the usual case.

use super::strictly_inside;
use crate::error::Result;
use crate::geometry::locate::SolidLocator;
use crate::math::{cross, dot, sub, tri_normal, Point};
use crate::mesh::Surface;

/// Delaunay tetrahedralization of `points` (TetGen, serialized by
/// [`crate::tetrahedralize`]).
pub fn delaunay(points: &[Point]) -> Result<Vec<[u32; 4]>> {
    crate::tetrahedralize::delaunay(points)
}

/// Circumcentre of a tet (floating point; `None` for a flat tet). Measurement only.
pub fn circumcenter(a: &Point, b: &Point, c: &Point, d: &Point) -> Option<Point> {
    let ba = sub(b, a);
    let ca = sub(c, a);
    let da = sub(d, a);
    let det = 2.0 * dot(&ba, &cross(&ca, &da));
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let (lb, lc, ld) = (dot(&ba, &ba), dot(&ca, &ca), dot(&da, &da));
    let t1 = cross(&ca, &da);
    let t2 = cross(&da, &ba);
    let t3 = cross(&ba, &ca);
    let mut o = [0.0; 3];
    for k in 0..3 {
        o[k] = a[k] + (lb * t1[k] + lc * t2[k] + ld * t3[k]) / det;
    }
    o.iter().all(|x| x.is_finite()).then_some(o)
}

/// Area-weighted vertex normals (unnormalized) of a surface.
pub fn vertex_normals(surface: &Surface) -> Vec<Point> {
    let mut n = vec![[0.0; 3]; surface.positions.len()];
    for t in &surface.triangles {
        let p = surface.tri(t);
        let f = tri_normal(p[0], p[1], p[2]);
        for &v in t {
            for k in 0..3 {
                n[v as usize][k] += f[k];
            }
        }
    }
    n
}

/// Inner Voronoi pole of every vertex of `surface` (see the module doc).
pub fn inner_poles(surface: &Surface, locator: &SolidLocator) -> Result<Vec<Option<Point>>> {
    let cells = delaunay(&surface.positions)?;
    let nv = surface.positions.len();
    let centers: Vec<Option<Point>> = cells
        .iter()
        .map(|t| {
            let p = |i: usize| &surface.positions[t[i] as usize];
            circumcenter(p(0), p(1), p(2), p(3))
        })
        .collect();
    // Vertex -> incident cells (CSR).
    let mut offsets = vec![0usize; nv + 1];
    for t in &cells {
        for &v in t {
            offsets[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        offsets[i + 1] += offsets[i];
    }
    let mut fill = offsets.clone();
    let mut inc = vec![0u32; offsets[nv]];
    for (c, t) in cells.iter().enumerate() {
        for &v in t {
            inc[fill[v as usize]] = c as u32;
            fill[v as usize] += 1;
        }
    }
    let normals = vertex_normals(surface);
    use rayon::prelude::*;
    let poles = (0..nv)
        .into_par_iter()
        .map(|v| {
            let pv = &surface.positions[v];
            let n = &normals[v];
            // Candidates against the normal, deepest first (ties by cell id).
            let mut cand: Vec<(f64, u32)> = inc[offsets[v]..offsets[v + 1]]
                .iter()
                .filter_map(|&c| {
                    let o = centers[c as usize]?;
                    let t = dot(&sub(&o, pv), n);
                    (t < 0.0).then_some((t, c))
                })
                .collect();
            cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            cand.into_iter()
                .filter_map(|(_, c)| centers[c as usize])
                .find(|o| strictly_inside(locator, o))
        })
        .collect();
    Ok(poles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circumcenter_is_equidistant() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        let c = [0.0, 2.0, 0.0];
        let d = [0.0, 0.0, 3.0];
        let o = circumcenter(&a, &b, &c, &d).unwrap();
        let r = |p: &Point| dot(&sub(p, &o), &sub(p, &o));
        for p in [&b, &c, &d] {
            assert!((r(p) - r(&a)).abs() < 1e-12);
        }
        assert!(circumcenter(&a, &b, &[2.0, 0.0, 0.0], &d).is_none());
    }

    #[test]
    fn delaunay_has_empty_circumspheres() {
        // Random points: every tet's circumsphere contains no other point (exact insphere).
        let mut s = 7u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 100_000) as f64 / 1000.0
        };
        let pts: Vec<Point> = (0..200).map(|_| [rnd(), rnd(), rnd()]).collect();
        let tets = delaunay(&pts).unwrap();
        assert!(!tets.is_empty());
        use crate::geometry::predicates::{insphere, orient3d, Sign};
        let mut vol = 0.0;
        for t in &tets {
            let p = |i: usize| &pts[t[i] as usize];
            let o = orient3d(p(0), p(1), p(2), p(3));
            assert_ne!(o, Sign::Zero);
            vol += crate::math::tet_volume(p(0), p(1), p(2), p(3)).abs();
            for (i, q) in pts.iter().enumerate() {
                if t.contains(&(i as u32)) {
                    continue;
                }
                let s = insphere(p(0), p(1), p(2), p(3), q);
                let inside = if o == Sign::Positive { s } else { s.flip() };
                assert_ne!(
                    inside,
                    Sign::Positive,
                    "point {i} inside circumsphere of {t:?}"
                );
            }
        }
        assert!(vol > 0.0);
    }
}
