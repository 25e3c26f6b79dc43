//! Exact point-in-solid classification for a closed surface, used by the skeleton stage to
//! keep Voronoi poles, skeleton nodes and candidates strictly inside the solid.
//!
//! Method: exact ray parity. From the query point `p` a segment is cast to a point `q`
//! outside the bounding box; every triangle the segment may touch (BVH, conservative
//! slab test on enlarged boxes) is classified with [`orient3d`] / [`orient2d_projected`]
//! only. `p` lying on a triangle is reported as [`Location::OnBoundary`]. When the segment
//! meets an edge or a vertex exactly, or lies in a triangle's plane, the parity argument
//! does not apply and the query is repeated with another deterministic direction; a proper
//! crossing count is exact, so the answer is exact. (After 64 degenerate directions — never
//! observed — the point is reported `OnBoundary`, which callers treat as "not strictly
//! inside": conservative.)
//!
//! Note: the visibility engineer's `geometry::locate::point_in_solid` is the team's shared
//! implementation; this module exists because the skeleton stage needs the test before that
//! lands, and is built on `geometry::predicates` only, as the team requires.
//!
//! Cost: O(n log n) to build (BVH over n triangles); a query visits the O(log n + k) boxes
//! the ray passes near, k the triangles it passes through.

use crate::geometry::bvh::Bvh;
use crate::geometry::predicates::{orient2d_projected, orient3d, Sign};
use crate::mesh::{Aabb, Point, Surface};
use std::ops::ControlFlow;

/// Where a point lies relative to a closed solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Location {
    Inside,
    Outside,
    OnBoundary,
}

/// A closed surface prepared for exact inside/outside queries.
pub struct SolidLocator<'a> {
    surface: &'a Surface,
    bvh: Bvh,
    bbox: Aabb,
    /// Length scale used to place ray end points outside the box.
    scale: f64,
}

/// Deterministic, generic ray directions (no two coordinates in simple ratios).
fn direction(k: usize) -> Point {
    // Points on a sphere by a golden-angle spiral, rotated off the axes.
    let golden = 2.399_963_229_728_653_f64;
    let n = 64.0;
    let z = 1.0 - (2.0 * k as f64 + 1.0) / n;
    let r = (1.0 - z * z).sqrt();
    let a = golden * k as f64 + 0.312_345_6;
    [r * a.cos() + 0.013_1, r * a.sin() - 0.007_3, z + 0.002_9]
}

impl<'a> SolidLocator<'a> {
    /// Prepare `surface` (closed, triangle indices in range).
    pub fn new(surface: &'a Surface) -> SolidLocator<'a> {
        let bbox = surface.bbox();
        let diag = bbox.diagonal();
        let maxabs = bbox
            .min
            .iter()
            .chain(bbox.max.iter())
            .fold(0.0f64, |m, &c| m.max(c.abs()));
        let scale = diag + maxabs + 1.0;
        // Boxes enlarged far beyond any rounding of the slab test below.
        let pad = 1e-9 * scale;
        let boxes: Vec<Aabb> = surface
            .triangles
            .iter()
            .map(|t| {
                let mut b = Aabb::of_points(surface.tri(t));
                for k in 0..3 {
                    b.min[k] -= pad;
                    b.max[k] += pad;
                }
                b
            })
            .collect();
        SolidLocator {
            surface,
            bvh: Bvh::build(&boxes),
            bbox,
            scale,
        }
    }

    /// The surface queried.
    pub fn surface(&self) -> &Surface {
        self.surface
    }

    /// Exact location of `p`.
    pub fn locate(&self, p: &Point) -> Location {
        if !p.iter().all(|c| c.is_finite()) {
            return Location::Outside;
        }
        if (0..3).any(|k| p[k] < self.bbox.min[k] || p[k] > self.bbox.max[k]) {
            return Location::Outside;
        }
        for k in 0..64 {
            let d = direction(k);
            let mut len = 2.0 * self.scale;
            let q = loop {
                let q = [p[0] + len * d[0], p[1] + len * d[1], p[2] + len * d[2]];
                if (0..3).any(|a| q[a] < self.bbox.min[a] || q[a] > self.bbox.max[a]) {
                    break q;
                }
                len *= 2.0;
            };
            match self.cast(p, &q) {
                Cast::Parity(odd) => {
                    return if odd {
                        Location::Inside
                    } else {
                        Location::Outside
                    }
                }
                Cast::OnBoundary => return Location::OnBoundary,
                Cast::Degenerate => continue,
            }
        }
        Location::OnBoundary
    }

    /// True iff `p` lies in the open interior of the solid.
    #[inline]
    pub fn strictly_inside(&self, p: &Point) -> bool {
        self.locate(p) == Location::Inside
    }

    fn cast(&self, p: &Point, q: &Point) -> Cast {
        let mut crossings = 0usize;
        let mut result = None;
        let dir = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let _ = self.bvh.traverse(
            |b| segment_hits_box(p, &dir, b),
            |t| {
                let tri = self.surface.tri(&self.surface.triangles[t as usize]);
                match classify(p, q, tri) {
                    Hit::None => ControlFlow::Continue(()),
                    Hit::Cross => {
                        crossings += 1;
                        ControlFlow::Continue(())
                    }
                    Hit::OnTriangle => {
                        result = Some(Cast::OnBoundary);
                        ControlFlow::Break(())
                    }
                    Hit::Degenerate => {
                        result = Some(Cast::Degenerate);
                        ControlFlow::Break(())
                    }
                }
            },
        );
        result.unwrap_or(Cast::Parity(crossings % 2 == 1))
    }
}

enum Cast {
    Parity(bool),
    OnBoundary,
    Degenerate,
}

enum Hit {
    None,
    Cross,
    OnTriangle,
    Degenerate,
}

/// Conservative float slab test of the segment `p + t·dir, t ∈ [0, 1]` against a box that
/// was enlarged well beyond rounding: never rejects a box the exact segment meets.
fn segment_hits_box(p: &Point, dir: &Point, b: &Aabb) -> bool {
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for k in 0..3 {
        if dir[k] == 0.0 {
            if p[k] < b.min[k] || p[k] > b.max[k] {
                return false;
            }
            continue;
        }
        let inv = 1.0 / dir[k];
        let (mut a, mut c) = ((b.min[k] - p[k]) * inv, (b.max[k] - p[k]) * inv);
        if a > c {
            std::mem::swap(&mut a, &mut c);
        }
        // Widen the parameter interval slightly against rounding of the division.
        let slack = 1e-12 * (a.abs() + c.abs()) + 1e-300;
        t0 = t0.max(a - slack);
        t1 = t1.min(c + slack);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// True when `p` lies in the closed triangle `t` whose plane contains it.
fn coplanar_point_in_triangle(p: &Point, t: [&Point; 3]) -> Option<bool> {
    let axis = (0..3).find(|&a| orient2d_projected(t[0], t[1], t[2], a) != Sign::Zero)?;
    let s = orient2d_projected(t[0], t[1], t[2], axis);
    let ok = |x: Sign| x == Sign::Zero || x == s;
    Some(
        ok(orient2d_projected(t[0], t[1], p, axis))
            && ok(orient2d_projected(t[1], t[2], p, axis))
            && ok(orient2d_projected(t[2], t[0], p, axis)),
    )
}

/// `p` on the closed segment `[a, b]` (exactly collinear and between).
fn on_segment(p: &Point, a: &Point, b: &Point) -> bool {
    if !crate::geometry::predicates::collinear(a, b, p) {
        return false;
    }
    (0..3).all(|k| p[k] >= a[k].min(b[k]) && p[k] <= a[k].max(b[k]))
}

/// Exact classification of the segment `[p, q]` (q outside the solid's box) against one
/// triangle, for the parity count from `p`.
fn classify(p: &Point, q: &Point, t: [&Point; 3]) -> Hit {
    let s1 = orient3d(t[0], t[1], t[2], p);
    let s2 = orient3d(t[0], t[1], t[2], q);
    if s1 == Sign::Zero {
        match coplanar_point_in_triangle(p, t) {
            Some(true) => return Hit::OnTriangle,
            Some(false) => {}
            None => {
                // Degenerate (collinear) triangle: it bounds nothing; only contact matters.
                if on_segment(p, t[0], t[1])
                    || on_segment(p, t[1], t[2])
                    || on_segment(p, t[2], t[0])
                {
                    return Hit::OnTriangle;
                }
                return Hit::None;
            }
        }
        // p is off the triangle; the segment leaves the plane at p unless it lies in it.
        return if s2 == Sign::Zero {
            Hit::Degenerate
        } else {
            Hit::None
        };
    }
    if s2 == Sign::Zero || s1 == s2 {
        // q is outside the box, hence off the triangle: touching the plane at q only is no hit.
        return Hit::None;
    }
    let o1 = orient3d(p, q, t[0], t[1]);
    let o2 = orient3d(p, q, t[1], t[2]);
    let o3 = orient3d(p, q, t[2], t[0]);
    let signs = [o1, o2, o3];
    let pos = signs.iter().filter(|&&s| s == Sign::Positive).count();
    let neg = signs.iter().filter(|&&s| s == Sign::Negative).count();
    if pos > 0 && neg > 0 {
        Hit::None
    } else if pos == 3 || neg == 3 {
        Hit::Cross
    } else if pos + neg == 0 {
        // Cannot happen for a non-degenerate triangle crossed by a non-degenerate segment;
        // treat as degenerate.
        Hit::Degenerate
    } else {
        // Through an edge or a vertex of the triangle.
        Hit::Degenerate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit cube [0,1]^3 as 12 outward triangles.
    pub(crate) fn cube() -> Surface {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
        ];
        let quads = [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [1, 2, 6, 5],
            [0, 4, 7, 3],
        ];
        let mut triangles = Vec::new();
        for q in quads {
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
        }
        Surface {
            positions,
            triangles,
        }
    }

    #[test]
    fn cube_known_answers() {
        let s = cube();
        assert!(s.signed_volume() > 0.0);
        let loc = SolidLocator::new(&s);
        assert_eq!(loc.locate(&[0.5, 0.5, 0.5]), Location::Inside);
        assert_eq!(loc.locate(&[1e-300, 0.5, 0.5]), Location::Inside);
        assert_eq!(loc.locate(&[0.0, 0.5, 0.5]), Location::OnBoundary);
        assert_eq!(loc.locate(&[0.5, 0.5, 1.0]), Location::OnBoundary);
        // On a diagonal of a face (shared edge of two triangles), on an edge, at a corner.
        assert_eq!(loc.locate(&[0.25, 0.25, 0.0]), Location::OnBoundary);
        assert_eq!(loc.locate(&[1.0, 1.0, 0.5]), Location::OnBoundary);
        assert_eq!(loc.locate(&[1.0, 1.0, 1.0]), Location::OnBoundary);
        assert_eq!(loc.locate(&[1.0 + 1e-15, 0.5, 0.5]), Location::Outside);
        assert_eq!(loc.locate(&[-1.0, 0.5, 0.5]), Location::Outside);
        // Points exactly on the plane of a face but outside the face.
        assert_eq!(loc.locate(&[0.5, 0.5, 0.0]).clone(), Location::OnBoundary);
    }

    #[test]
    fn grid_points_match_box_membership() {
        // Every point of a grid that hits faces, edges and vertices exactly.
        let s = cube();
        let loc = SolidLocator::new(&s);
        for i in -1..=5 {
            for j in -1..=5 {
                for k in -1..=5 {
                    let p = [i as f64 / 4.0, j as f64 / 4.0, k as f64 / 4.0];
                    let inside = |c: f64| c > 0.0 && c < 1.0;
                    let closed = |c: f64| (0.0..=1.0).contains(&c);
                    let want = if p.iter().all(|&c| inside(c)) {
                        Location::Inside
                    } else if p.iter().all(|&c| closed(c)) {
                        Location::OnBoundary
                    } else {
                        Location::Outside
                    };
                    assert_eq!(loc.locate(&p), want, "{p:?}");
                }
            }
        }
    }
}
