//! Exact point location: inside / outside / on the boundary of a closed surface
//! ([`point_in_solid`], [`SolidLocator`]), and the tet of a tet mesh that contains a point,
//! with the point's position in it — interior, face, edge or vertex ([`TetLocator`]).
//!
//! ## Point in solid
//! Guarantee: exact for a closed (every edge shared by an even number of triangles)
//! triangle surface, whatever the position of the point — on a face, an edge, a vertex, in
//! the plane of faces, aligned with edges. Method:
//! 1. `OnBoundary` iff the point lies in some closed triangle (exact `orient3d` + `orient2d`).
//! 2. Otherwise ray parity along the segment from `p` to a point `r` outside the bounding box,
//!    with *simulation of simplicity* on `r`: `r` is displaced by the infinitesimal
//!    `(ε, ε², ε³)`, and every sign involving `r` is the sign of the first non-zero term of
//!    its expansion in ε (all terms are exact predicates, see
//!    [`crate::geometry::predicates::orient3d_perturbed`]). The perturbed segment never passes
//!    through an edge or a vertex and never lies in a plane, so each crossing is transversal
//!    through an open triangle and the parity of the crossings is exact. There is no retry
//!    loop and no failure case. Zero-area triangles are never crossed by the perturbed
//!    segment and are skipped.
//!
//! Cost: building a [`SolidLocator`] is O(n log n); a query is a BVH point query plus a BVH
//! segment traversal, O(log n + k) for the k triangles whose boxes the ray crosses.
//! [`point_in_solid`] builds a locator each call (O(n log n)): for many points build one
//! [`SolidLocator`].
//!
//! ## Point in tet mesh
//! [`TetLocator`] holds a BVH over tet boxes; a query tests the tets whose box contains the
//! point with four exact `orient3d` each, O(log n + k). Tets that are not positively oriented
//! (flat or inverted: invalid input) are ignored.

use crate::geometry::bvh::{Bvh, SegmentRay};
use crate::geometry::predicates::{orient3d, orient3d_perturbed, Sign};
use crate::geometry::segment::{point_on_triangle, PointOnTriangle};
use crate::math::{Aabb, Point, TET_FACES};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// A triangle surface as plain arrays, what [`SolidLocator`] reads (`&Surface` converts into
/// it, so `SolidLocator::new(&surface)` works; geometry does not depend on `mesh`).
#[derive(Clone, Copy, Debug)]
pub struct Triangles<'a> {
    pub positions: &'a [Point],
    pub triangles: &'a [[u32; 3]],
}

/// A tet mesh as plain arrays, what [`TetLocator`] reads (`&TetMesh` converts into it).
#[derive(Clone, Copy, Debug)]
pub struct Tets<'a> {
    pub positions: &'a [Point],
    pub tets: &'a [[u32; 4]],
}

impl<'a> Triangles<'a> {
    #[inline]
    fn tri(&self, t: &[u32; 3]) -> [&'a Point; 3] {
        let p = self.positions;
        [&p[t[0] as usize], &p[t[1] as usize], &p[t[2] as usize]]
    }
}

impl<'a> Tets<'a> {
    #[inline]
    fn corners(&self, t: usize) -> [&'a Point; 4] {
        let (p, v) = (self.positions, &self.tets[t]);
        [
            &p[v[0] as usize],
            &p[v[1] as usize],
            &p[v[2] as usize],
            &p[v[3] as usize],
        ]
    }
}

/// Where a point lies relative to a solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Location {
    /// In the open interior.
    Inside,
    /// In the open exterior.
    Outside,
    /// On the closed boundary surface.
    OnBoundary,
}

/// A closed surface prepared for repeated exact point-in-solid queries.
#[derive(Clone, Debug)]
pub struct SolidLocator {
    positions: Vec<Point>,
    triangles: Vec<[u32; 3]>,
    /// Per triangle: zero area (skipped by the parity count).
    flat: Vec<bool>,
    bvh: Bvh,
    bbox: Aabb,
}

impl SolidLocator {
    /// Prepare a closed surface. O(n log n).
    pub fn new<'a>(surface: impl Into<Triangles<'a>>) -> SolidLocator {
        let surface: Triangles<'a> = surface.into();
        let boxes: Vec<Aabb> = surface
            .triangles
            .iter()
            .map(|t| Aabb::of_points(surface.tri(t)))
            .collect();
        let flat = surface
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = surface.tri(t);
                (0..3).all(|axis| {
                    crate::geometry::predicates::orient2d_projected(a, b, c, axis) == Sign::Zero
                })
            })
            .collect();
        let mut bbox = Aabb::EMPTY;
        for b in &boxes {
            bbox.union(b);
        }
        SolidLocator {
            positions: surface.positions.to_vec(),
            triangles: surface.triangles.to_vec(),
            flat,
            bvh: Bvh::build(&boxes),
            bbox,
        }
    }

    #[inline]
    fn corners(&self, t: u32) -> [&Point; 3] {
        let tri = &self.triangles[t as usize];
        [
            &self.positions[tri[0] as usize],
            &self.positions[tri[1] as usize],
            &self.positions[tri[2] as usize],
        ]
    }

    /// Is `p` on some closed triangle? Returns the lowest such triangle id.
    pub fn triangle_containing(&self, p: &Point) -> Option<u32> {
        let q = Aabb { min: *p, max: *p };
        let mut best: Option<u32> = None;
        let _ = self.bvh.for_each_overlap(&q, |t| {
            let [a, b, c] = self.corners(t);
            if point_on_triangle(p, a, b, c) != PointOnTriangle::Outside
                && best.map_or(true, |b| t < b)
            {
                best = Some(t);
            }
            ControlFlow::Continue(())
        });
        best
    }

    /// Exact location of `p`. Points with non-finite coordinates are `Outside`.
    pub fn locate(&self, p: &Point) -> Location {
        self.locate_with_balance(p).0
    }

    /// [`SolidLocator::locate`], plus the *orientation balance* of the parity ray: the number
    /// of crossed triangles that have `p` on their negative (inner) side minus the number
    /// that have it on their positive side. Each crossing from inside to outside of an
    /// outward-oriented surface has `p` on the inner side, so for a closed, consistently
    /// oriented surface the balance is +1 for a point inside an outward surface, -1 inside an
    /// inward one, and 0 outside (or on the boundary, where no ray is cast). Exact.
    pub fn locate_with_balance(&self, p: &Point) -> (Location, i64) {
        if !p.iter().all(|x| x.is_finite()) || self.triangles.is_empty() {
            return (Location::Outside, 0);
        }
        // Outside the bounding box (exact comparisons): outside.
        if (0..3).any(|k| p[k] < self.bbox.min[k] || p[k] > self.bbox.max[k]) {
            return (Location::Outside, 0);
        }
        if self.triangle_containing(p).is_some() {
            return (Location::OnBoundary, 0);
        }
        // Ray along +x to a point strictly beyond the box (exact comparison below guards the
        // rounding of the sum).
        let span = (self.bbox.max[0] - self.bbox.min[0]).abs() + 1.0;
        let mut rx = self.bbox.max[0] + span;
        if rx <= self.bbox.max[0] {
            rx = f64::MAX;
        }
        let r = [rx, p[1], p[2]];
        let ray = SegmentRay::new(p, &r);
        let mut crossings = 0u32;
        let mut balance = 0i64;
        let _ = self.bvh.for_each_segment_candidate(&ray, |t| {
            if !self.flat[t as usize] {
                if let Some(sp) = self.crossing_side(p, &r, t) {
                    crossings += 1;
                    balance += if sp == Sign::Negative { 1 } else { -1 };
                }
            }
            ControlFlow::Continue(())
        });
        let loc = if crossings % 2 == 1 {
            Location::Inside
        } else {
            Location::Outside
        };
        (loc, balance)
    }

    /// True when some triangle has zero area (exactly collinear corners).
    pub fn has_flat_triangles(&self) -> bool {
        self.flat.iter().any(|&f| f)
    }

    /// The surface data (for engines that share this locator's BVH).
    pub(crate) fn parts(&self) -> (&[Point], &[[u32; 3]], &Bvh) {
        (&self.positions, &self.triangles, &self.bvh)
    }

    /// If the perturbed segment `[p, r + (ε, ε², ε³)]` crosses triangle `t`, the side of `p`
    /// (never zero then). `p` is on no triangle; `t` has non-zero area.
    #[inline]
    fn crossing_side(&self, p: &Point, r: &Point, t: u32) -> Option<Sign> {
        let [a, b, c] = self.corners(t);
        let sp = orient3d(a, b, c, p);
        if sp == Sign::Zero {
            // The closed segment meets the plane only at p, which is not on the triangle.
            return None;
        }
        let sr = orient3d_perturbed(a, b, c, r);
        if sr == sp {
            return None;
        }
        // orient3d(p, r, a, b) == orient3d(p, a, b, r) (even permutation).
        let o1 = orient3d_perturbed(p, a, b, r);
        let o2 = orient3d_perturbed(p, b, c, r);
        if o1 != o2 || orient3d_perturbed(p, c, a, r) != o1 {
            return None;
        }
        Some(sp)
    }
}

/// Exact location of `p` relative to the closed surface `surface` (builds a
/// [`SolidLocator`]: O(n log n); use one locator for many points).
pub fn point_in_solid<'a>(surface: impl Into<Triangles<'a>>, p: &Point) -> Location {
    SolidLocator::new(surface).locate(p)
}

/// Where a point lies in a (closed) tet, by local indices `0..4` of its corners.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum InTet {
    /// Strictly inside.
    Interior,
    /// In the relative interior of local face `i` (the face opposite corner `i`).
    Face(u8),
    /// In the relative interior of the edge between corners `a < b`.
    Edge(u8, u8),
    /// At corner `i`.
    Vertex(u8),
}

/// A tet containing a point and the point's position in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TetHit {
    pub tet: u32,
    pub position: InTet,
}

/// Exact position of `p` in the closed tet `c` (positively oriented), or `None` if outside.
pub fn point_in_tet(c: [&Point; 4], p: &Point) -> Option<InTet> {
    let mut zero = [false; 4];
    for i in 0..4 {
        let f = TET_FACES[i];
        match orient3d(c[f[0]], c[f[1]], c[f[2]], p) {
            Sign::Positive => return None,
            Sign::Zero => zero[i] = true,
            Sign::Negative => {}
        }
    }
    let nz: Vec<u8> = (0..4u8).filter(|&i| zero[i as usize]).collect();
    let others: Vec<u8> = (0..4u8).filter(|&i| !zero[i as usize]).collect();
    Some(match nz.len() {
        0 => InTet::Interior,
        1 => InTet::Face(nz[0]),
        // On faces i and j: on the edge joining the two other corners.
        2 => InTet::Edge(others[0], others[1]),
        // On three faces: the corner opposite none of them. (Four zeros is impossible for
        // a positively oriented tet.)
        _ => InTet::Vertex(*others.first().unwrap_or(&0)),
    })
}

/// A tet mesh prepared for exact point location (BVH over tet boxes).
#[derive(Clone, Debug)]
pub struct TetLocator<'a> {
    mesh: Tets<'a>,
    bvh: Bvh,
    /// Per tet: positively oriented (others are skipped).
    valid: Vec<bool>,
}

impl<'a> TetLocator<'a> {
    /// Prepare `mesh` (indices must be in range, see `mesh::validate`). O(n log n).
    pub fn new(mesh: impl Into<Tets<'a>>) -> TetLocator<'a> {
        let mesh: Tets<'a> = mesh.into();
        let boxes: Vec<Aabb> = (0..mesh.tets.len())
            .map(|t| Aabb::of_points(mesh.corners(t)))
            .collect();
        let valid = (0..mesh.tets.len())
            .map(|t| {
                let c = mesh.corners(t);
                orient3d(c[0], c[1], c[2], c[3]) == Sign::Positive
            })
            .collect();
        TetLocator {
            mesh,
            bvh: Bvh::build(&boxes),
            valid,
        }
    }

    /// The lowest-id tet whose closed point set contains `p`, with `p`'s position in it;
    /// `None` when `p` is in no tet.
    pub fn locate(&self, p: &Point) -> Option<TetHit> {
        let mut best: Option<TetHit> = None;
        self.visit(p, |hit| {
            if best.map_or(true, |b| hit.tet < b.tet) {
                best = Some(hit);
            }
        });
        best
    }

    /// Every tet whose closed point set contains `p` (all tets around a vertex or an edge,
    /// both tets of a face), sorted by tet id.
    pub fn containing_tets(&self, p: &Point) -> Vec<TetHit> {
        let mut all = Vec::new();
        self.visit(p, |hit| all.push(hit));
        all.sort_unstable_by_key(|h| h.tet);
        all
    }

    fn visit(&self, p: &Point, mut f: impl FnMut(TetHit)) {
        let q = Aabb { min: *p, max: *p };
        let _ = self.bvh.for_each_overlap(&q, |t| {
            if self.valid[t as usize] {
                if let Some(position) = point_in_tet(self.mesh.corners(t as usize), p) {
                    f(TetHit { tet: t, position });
                }
            }
            ControlFlow::Continue(())
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Surface;

    fn cube() -> Surface {
        crate::test_fixtures::cube_surface()
    }

    #[test]
    fn cube_locations_including_degenerate_rays() {
        let s = cube();
        assert!(s.signed_volume() > 0.0);
        let loc = SolidLocator::new(&s);
        // The +x ray from these points runs along faces, through edges and vertices.
        assert_eq!(loc.locate(&[1.0, 1.0, 1.0]), Location::Inside);
        assert_eq!(loc.locate(&[1.0, 1.0, 0.0]), Location::OnBoundary);
        assert_eq!(loc.locate(&[1.0, 0.0, 0.0]), Location::OnBoundary);
        assert_eq!(loc.locate(&[0.0, 0.0, 0.0]), Location::OnBoundary);
        assert_eq!(loc.locate(&[-1.0, 0.0, 0.0]), Location::Outside);
        assert_eq!(loc.locate(&[-1.0, 1.0, 1.0]), Location::Outside);
        assert_eq!(loc.locate(&[-1.0, 2.0, 2.0]), Location::Outside);
        assert_eq!(loc.locate(&[1.0, 1.0, 1.0]), Location::Inside);
        // Ray through the diagonal of a face (shared edge of its two triangles).
        assert_eq!(loc.locate(&[0.5, 0.5, 0.5]), Location::Inside);
        assert_eq!(loc.locate(&[1.0, 1.0, 2.0 + 1e-15]), Location::Outside);
        assert_eq!(loc.locate(&[1.0, 1.0, 2.0 - 1e-15]), Location::Inside);
    }

    #[test]
    fn tet_positions() {
        let m = crate::test_fixtures::two_tets();
        let loc = TetLocator::new(&m);
        let h = loc.locate(&[0.1, 0.1, 0.1]).unwrap();
        assert_eq!(
            h,
            TetHit {
                tet: 0,
                position: InTet::Interior
            }
        );
        assert_eq!(loc.locate(&[2.0, 0.0, 0.0]), None);
        let all = loc.containing_tets(&[1.0 / 4.0, 1.0 / 4.0, 1.0 / 2.0]);
        assert_eq!(all.len(), 2);
        assert_eq!(all[0].position, InTet::Face(0));
        assert_eq!(
            loc.locate(&[0.5, 0.0, 0.0]).unwrap().position,
            InTet::Edge(0, 1)
        );
        assert_eq!(
            loc.locate(&[0.0, 0.0, 1.0]).unwrap().position,
            InTet::Vertex(3)
        );
        assert_eq!(loc.containing_tets(&[0.0, 0.0, 1.0]).len(), 2);
    }
}
