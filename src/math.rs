//! Vector math and small plain-data types every module speaks: [`Point`], [`Aabb`], the vector
//! operations on points ([`sub`], [`cross`], [`dot`], [`tri_normal`], ...), floating-point
//! measurements ([`tet_volume`], [`triangle_area`], [`pairwise_sum`]), the tet-face convention
//! [`TET_FACES`], compressed sparse rows ([`Csr`]) and the local unit [`Frame`] of a point set.
//!
//! This module sits below both `mesh` and `geometry` and imports neither (nor anything else of
//! the crate), so those two never import each other; `mesh` re-exports its items, so
//! `crate::mesh::{Point, Aabb, Csr, ...}` keeps working.
//!
//! Guarantee: plain IEEE arithmetic, for measurement and rendering only — every geometric
//! *decision* goes through `geometry::predicates`. Each function always evaluates the same
//! operations in the same order, so results are bit-for-bit reproducible.
//!
//! Cost: O(1) per vector operation; [`pairwise_sum`] O(n); [`Csr::transpose`] O(rows + nnz).

use serde::{Deserialize, Serialize};

/// A point in space. One type for the whole crate.
pub type Point = [f64; 3];

/// Local vertex indices of face `i` (opposite vertex `i`) of a tet, ordered so that the face
/// normal (right-hand rule) points *out of* a positively oriented tet.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    pub min: Point,
    pub max: Point,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf).
    pub const EMPTY: Aabb = Aabb {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    /// Smallest box containing `points`.
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point>) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.grow(p);
        }
        b
    }

    /// Enlarge to contain `p`.
    #[inline]
    pub fn grow(&mut self, p: &Point) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    /// Enlarge to contain `other`.
    #[inline]
    pub fn union(&mut self, other: &Aabb) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(other.min[k]);
            self.max[k] = self.max[k].max(other.max[k]);
        }
    }

    /// Edge lengths `max − min`, or `None` for the empty box.
    #[inline]
    pub fn extent(&self) -> Option<Point> {
        if self.min[0] > self.max[0] {
            return None;
        }
        Some(sub(&self.max, &self.min))
    }

    /// Length of the diagonal (0 for an empty or single-point box).
    pub fn diagonal(&self) -> f64 {
        self.extent().map_or(0.0, |d| dot(&d, &d).sqrt())
    }

    /// Closed-box overlap test (touching boxes overlap).
    #[inline]
    pub fn overlaps(&self, other: &Aabb) -> bool {
        (0..3).all(|k| self.min[k] <= other.max[k] && other.min[k] <= self.max[k])
    }

    /// Squared distance from `p` to the closed box (0 inside; +inf for the empty box).
    #[inline]
    pub fn distance_sq(&self, p: &Point) -> f64 {
        if self.min[0] > self.max[0] {
            return f64::INFINITY;
        }
        (0..3)
            .map(|k| {
                let d = (self.min[k] - p[k]).max(p[k] - self.max[k]).max(0.0);
                d * d
            })
            .sum()
    }

    /// Centre of the box.
    pub fn center(&self) -> Point {
        [
            0.5 * (self.min[0] + self.max[0]),
            0.5 * (self.min[1] + self.max[1]),
            0.5 * (self.min[2] + self.max[2]),
        ]
    }
}

/// The local frame of a point set: `local = (p − centre) · scale`, with `centre` the bounding
/// box's centre and `scale` the power of two that brings the box's largest extent into
/// `[1, 2)`. Stages whose floating-point result depends on where the solid sits or on its unit
/// (TetGen's refinement, the skeleton's flow) run in this frame, so a translated or scaled copy
/// of a solid gives the same result up to the rounding of the translation. Scaling by a power
/// of two is exact; only the translation rounds, so [`Frame::to_world`] of
/// [`Frame::to_local`] is within an ulp of the centre's magnitude of the original point, not
/// equal to it — keep the original coordinates where they exist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub centre: Point,
    pub scale: f64,
}

impl Frame {
    /// The identity frame.
    pub const IDENTITY: Frame = Frame {
        centre: [0.0; 3],
        scale: 1.0,
    };

    /// The frame of `points` (the identity for an empty, single-point or non-finite set).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point>) -> Frame {
        let b = Aabb::of_points(points);
        let Some(e) = b.extent() else {
            return Frame::IDENTITY;
        };
        let m = e[0].max(e[1]).max(e[2]);
        if !(m > 0.0 && m.is_finite() && b.center().iter().all(|c| c.is_finite())) {
            return Frame::IDENTITY;
        }
        let k = m.log2().floor();
        if !(-1000.0..=1000.0).contains(&k) {
            return Frame::IDENTITY;
        }
        Frame {
            centre: b.center(),
            scale: 2f64.powi(-(k as i32)),
        }
    }

    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        *self == Frame::IDENTITY
    }

    /// `(p − centre) · scale`.
    #[inline]
    pub fn to_local(&self, p: &Point) -> Point {
        let d = sub(p, &self.centre);
        [d[0] * self.scale, d[1] * self.scale, d[2] * self.scale]
    }

    /// `centre + q / scale`.
    #[inline]
    pub fn to_world(&self, q: &Point) -> Point {
        [
            self.centre[0] + q[0] / self.scale,
            self.centre[1] + q[1] / self.scale,
            self.centre[2] + q[2] / self.scale,
        ]
    }
}

/// `a - b`.
#[inline]
pub fn sub(a: &Point, b: &Point) -> Point {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The cross product `a × b`.
#[inline]
pub fn cross(a: &Point, b: &Point) -> Point {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The dot product `a · b`.
#[inline]
pub fn dot(a: &Point, b: &Point) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The (unnormalized) normal of triangle `(a, b, c)`: `(b − a) × (c − a)`, of length twice its
/// area, pointing to the side from which `a, b, c` turn counter-clockwise.
#[inline]
pub fn tri_normal(a: &Point, b: &Point, c: &Point) -> Point {
    cross(&sub(b, a), &sub(c, a))
}

/// Squared distance from `p` to the closed triangle `a b c` (floating point; the closest
/// point by its region: vertex, edge or interior). A degenerate triangle gives the distance to
/// its nearest edge.
pub fn point_triangle_distance_sq(p: &Point, a: &Point, b: &Point, c: &Point) -> f64 {
    let d2 = |q: &Point| {
        let d = sub(p, q);
        dot(&d, &d)
    };
    let on_segment = |u: &Point, v: &Point| {
        let e = sub(v, u);
        let l = dot(&e, &e);
        let t = if l > 0.0 {
            (dot(&sub(p, u), &e) / l).clamp(0.0, 1.0)
        } else {
            0.0
        };
        d2(&lerp(u, v, t))
    };
    let edges = || on_segment(a, b).min(on_segment(b, c)).min(on_segment(c, a));
    let n = cross(&sub(b, a), &sub(c, a));
    let nn = dot(&n, &n);
    if !(nn > 0.0 && nn.is_finite()) {
        return edges();
    }
    // Inside the prism over the triangle: the distance to its plane.
    let ap = sub(p, a);
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(u, v)| dot(&cross(&sub(v, u), &sub(p, u)), &n) >= 0.0);
    if inside {
        let h = dot(&ap, &n);
        h * h / nn
    } else {
        edges()
    }
}

/// The Euclidean length `|a|`.
#[inline]
pub fn norm(a: &Point) -> f64 {
    dot(a, a).sqrt()
}

/// `a / |a|`, or `None` when `|a|` is zero or not finite.
#[inline]
pub fn normalize(a: &Point) -> Option<Point> {
    let l = dot(a, a).sqrt();
    (l > 0.0 && l.is_finite()).then(|| [a[0] / l, a[1] / l, a[2] / l])
}

/// `a / |a|`, or `fallback` when `a` has no direction ([`normalize`] is `None`).
#[inline]
pub fn normalize_or(a: &Point, fallback: Point) -> Point {
    normalize(a).unwrap_or(fallback)
}

/// `a + t (b − a)`.
#[inline]
pub fn lerp(a: &Point, b: &Point, t: f64) -> Point {
    [
        a[0] + t * (b[0] - a[0]),
        a[1] + t * (b[1] - a[1]),
        a[2] + t * (b[2] - a[2]),
    ]
}

/// `(b − a) · ((c − a) × (d − a))`: six times the floating-point signed volume of the tet
/// `(a, b, c, d)`, the value whose sign `orient3d` decides exactly (for measurement and
/// proposals, never decisions).
#[inline]
pub fn tet_det(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    dot(&sub(b, a), &tri_normal(a, c, d))
}

/// Floating-point signed volume of the tet `(a, b, c, d)` (for measurement, never decisions).
#[inline]
pub fn tet_volume(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    tet_det(a, b, c, d) / 6.0
}

/// Area of a triangle given by its corners. Measurement only.
pub fn triangle_area(p: [&Point; 3]) -> f64 {
    let n = tri_normal(p[0], p[1], p[2]);
    0.5 * dot(&n, &n).sqrt()
}

/// Sum with pairwise (cascade) summation: error O(log n · ε) instead of O(n · ε).
pub fn pairwise_sum(x: &[f64]) -> f64 {
    if x.len() <= 16 {
        x.iter().sum()
    } else {
        let (a, b) = x.split_at(x.len() / 2);
        pairwise_sum(a) + pairwise_sum(b)
    }
}

/// Compressed sparse rows: row `r` holds `indices[offsets[r]..offsets[r + 1]]`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Csr {
    pub offsets: Vec<usize>,
    pub indices: Vec<u32>,
}

impl Csr {
    /// Number of rows.
    #[inline]
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Entries of row `r`.
    #[inline]
    pub fn row(&self, r: usize) -> &[u32] {
        &self.indices[self.offsets[r]..self.offsets[r + 1]]
    }

    /// Build from per-row lists.
    pub fn from_rows<I, R>(rows: I) -> Csr
    where
        I: IntoIterator<Item = R>,
        R: AsRef<[u32]>,
    {
        let mut offsets = vec![0usize];
        let mut indices = Vec::new();
        for r in rows {
            indices.extend_from_slice(r.as_ref());
            offsets.push(indices.len());
        }
        Csr { offsets, indices }
    }

    /// Transpose to `n_cols` rows; each output row is sorted ascending when input rows are
    /// visited in order.
    pub fn transpose(&self, n_cols: usize) -> Csr {
        let mut counts = vec![0usize; n_cols + 1];
        for &c in &self.indices {
            counts[c as usize + 1] += 1;
        }
        for i in 0..n_cols {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut indices = vec![0u32; self.indices.len()];
        for r in 0..self.rows() {
            for &c in self.row(r) {
                indices[fill[c as usize]] = r as u32;
                fill[c as usize] += 1;
            }
        }
        Csr {
            offsets: counts,
            indices,
        }
    }

    /// Total number of entries.
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }
}
