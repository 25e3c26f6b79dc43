//! Exact geometric predicates — the only place in stardec where a geometric sign is decided.
//!
//! Built on Shewchuk's adaptive-precision predicates (the `robust` crate): a floating-point
//! filter answers the easy cases, exact expansion arithmetic the rest, so every sign returned
//! here is the sign of the exact determinant of the `f64` inputs. No epsilons.
//!
//! Convention (note: *opposite* to `robust::orient3d`): [`orient3d`]`(a, b, c, d)` is
//! [`Sign::Positive`] when `d` lies on the side of the plane through `a, b, c` that the normal
//! `(b − a) × (c − a)` points to, i.e. when the tetrahedron `(a, b, c, d)` has positive signed
//! volume `det(b − a, c − a, d − a) / 6`. A positively oriented tet in a [`crate::mesh::TetMesh`]
//! is one with `orient3d(v0, v1, v2, v3) == Positive`.
//!
//! Cost: O(1) per call; a few nanoseconds when the filter succeeds, up to ~1 µs in exactly
//! degenerate configurations.

use crate::math::Point;
use robust::{Coord, Coord3D};

/// Sign of an exact determinant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Sign {
    Negative = -1,
    Zero = 0,
    Positive = 1,
}

impl Sign {
    /// Sign of a float (as computed exactly by an adaptive predicate).
    #[inline]
    pub fn of(x: f64) -> Sign {
        if x > 0.0 {
            Sign::Positive
        } else if x < 0.0 {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }

    /// The opposite sign.
    #[inline]
    pub fn flip(self) -> Sign {
        match self {
            Sign::Negative => Sign::Positive,
            Sign::Zero => Sign::Zero,
            Sign::Positive => Sign::Negative,
        }
    }

    /// As an integer in {-1, 0, 1}.
    #[inline]
    pub fn as_i32(self) -> i32 {
        self as i32
    }
}

#[inline]
fn c3(p: &Point) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Exact orientation of `d` relative to the oriented plane `(a, b, c)`; see the module doc.
#[inline]
pub fn orient3d(a: &Point, b: &Point, c: &Point, d: &Point) -> Sign {
    // robust::orient3d is positive when d is *below* (opposite the right-hand normal).
    Sign::of(-robust::orient3d(c3(a), c3(b), c3(c), c3(d)))
}

/// Exact 2D orientation of `(a, b, c)` in the coordinate plane that drops axis `drop_axis`
/// (0 = x, 1 = y, 2 = z). Positive when `a, b, c` turn counter-clockwise in the projected
/// plane with the remaining two axes taken in cyclic order (y,z), (z,x), (x,y).
#[inline]
pub fn orient2d_projected(a: &Point, b: &Point, c: &Point, drop_axis: usize) -> Sign {
    let (i, j) = match drop_axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let p = |q: &Point| Coord { x: q[i], y: q[j] };
    Sign::of(robust::orient2d(p(a), p(b), p(c)))
}

/// Relative error bound factor of the float filters below (see their docs): comfortably above
/// the ≈ 9u of the derivations (u = 2⁻⁵³), to absorb the rounding of the bound itself.
const FILTER_EPS: f64 = 16.0 * f64::EPSILON;
/// Below this permanent the float filters never decide (guards gradual underflow).
const FILTER_MIN_PERM: f64 = 1e-250;

/// A triangle's plane prepared for fast exact side tests: the float normal
/// `n = (b − a) × (c − a)` and the magnitudes `m` of its cofactor terms.
///
/// Filter: for `x`, `v = n · fl(x − a)`; each `n_k` is within `γ₄ m_k` of the exact cofactor
/// and `fl(x − a)` within `u` of the exact difference, so `|v − orient3d| ≤ ≈ 9u Σ|x_k − a_k| m_k`.
/// When `|v|` exceeds [`FILTER_EPS`] times that permanent the sign of `v` is the exact sign;
/// otherwise [`orient3d`] decides.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlaneFilter {
    pub n: [f64; 3],
    pub m: [f64; 3],
}

impl PlaneFilter {
    /// Prepare the plane of `(a, b, c)`.
    #[inline]
    pub fn new(a: &Point, b: &Point, c: &Point) -> PlaneFilter {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        PlaneFilter {
            n: [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ],
            m: [
                (u[1] * w[2]).abs() + (u[2] * w[1]).abs(),
                (u[2] * w[0]).abs() + (u[0] * w[2]).abs(),
                (u[0] * w[1]).abs() + (u[1] * w[0]).abs(),
            ],
        }
    }

    /// `orient3d(a, b, c, x)` (exact), with `a, b, c` the points this filter was built from.
    #[inline]
    pub fn orient(&self, a: &Point, b: &Point, c: &Point, x: &Point) -> Sign {
        let d = [x[0] - a[0], x[1] - a[1], x[2] - a[2]];
        let v = self.n[0] * d[0] + self.n[1] * d[1] + self.n[2] * d[2];
        let perm = self.m[0] * d[0].abs() + self.m[1] * d[1].abs() + self.m[2] * d[2].abs();
        filtered(v, perm).unwrap_or_else(|| orient3d(a, b, c, x))
    }
}

/// The sign of a float determinant `v` whose terms' magnitudes sum to `perm`, when the
/// orient3d error bound (`FILTER_EPS · perm`) certifies it; `None`: the exact test decides.
#[inline]
fn filtered(v: f64, perm: f64) -> Option<Sign> {
    if perm > FILTER_MIN_PERM {
        let bound = FILTER_EPS * perm;
        if v > bound {
            return Some(Sign::Positive);
        }
        if v < -bound {
            return Some(Sign::Negative);
        }
    }
    None
}

/// `orient3d(p, q, a, b)` (exact) given the rounded differences `d = fl(q − p)`,
/// `ar = fl(a − p)`, `br = fl(b − p)` of the same points: a float filter on
/// `d · (ar × br)` with the error bound of Shewchuk's orient3d (the same expression shape:
/// each term a difference times a 2 × 2 minor of differences), falling back to [`orient3d`].
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn orient3d_from_differences(
    d: &Point,
    ar: &Point,
    br: &Point,
    p: &Point,
    q: &Point,
    a: &Point,
    b: &Point,
) -> Sign {
    let x0 = ar[1] * br[2];
    let x1 = ar[2] * br[1];
    let y0 = ar[2] * br[0];
    let y1 = ar[0] * br[2];
    let z0 = ar[0] * br[1];
    let z1 = ar[1] * br[0];
    let v = d[0] * (x0 - x1) + d[1] * (y0 - y1) + d[2] * (z0 - z1);
    let perm = d[0].abs() * (x0.abs() + x1.abs())
        + d[1].abs() * (y0.abs() + y1.abs())
        + d[2].abs() * (z0.abs() + z1.abs());
    filtered(v, perm).unwrap_or_else(|| orient3d(p, q, a, b))
}

/// Sign of `orient3d(a, b, c, d + δ)` for the infinitesimal displacement
/// `δ = (ε, ε², ε³)`, `ε → 0⁺` (simulation of simplicity on `d` alone).
///
/// `orient3d(a, b, c, d + δ) = orient3d(a, b, c, d) + δ · ((b − a) × (c − a))`, so the sign is
/// that of the first non-zero among `orient3d(a, b, c, d)` and the three components of the
/// normal `(b − a) × (c − a)`, which are the exact projected orientations of `(a, b, c)`.
/// Zero only when `a, b, c` are collinear and `d` is in their (degenerate) plane. Exact.
#[inline]
pub fn orient3d_perturbed(a: &Point, b: &Point, c: &Point, d: &Point) -> Sign {
    let s = orient3d(a, b, c, d);
    if s != Sign::Zero {
        return s;
    }
    for axis in 0..3 {
        let n = orient2d_projected(a, b, c, axis);
        if n != Sign::Zero {
            return n;
        }
    }
    Sign::Zero
}

/// Exact 2D orientation of planar points `(a, b, c)` given as `[x, y]`. Positive when
/// counter-clockwise.
#[inline]
pub fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Sign {
    let p = |q: [f64; 2]| Coord { x: q[0], y: q[1] };
    Sign::of(robust::orient2d(p(a), p(b), p(c)))
}

/// True when the three points are exactly collinear (all three projected orientations vanish).
pub fn collinear(a: &Point, b: &Point, c: &Point) -> bool {
    (0..3).all(|axis| orient2d_projected(a, b, c, axis) == Sign::Zero)
}

/// Exact `insphere`: positive when `e` lies strictly inside the sphere through `a, b, c, d`,
/// provided `orient3d(a, b, c, d)` is positive (the sign flips for a negative tet).
#[inline]
pub fn insphere(a: &Point, b: &Point, c: &Point, d: &Point, e: &Point) -> Sign {
    // robust::insphere is positive inside when (a,b,c,d) is positive in *its* convention,
    // which is our negative; so flip.
    Sign::of(-robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e)))
}

/// Exact sign of the dot product `(b − a) · (d − c)` is *not* generally representable with
/// these predicates; callers that need comparisons along a line use [`orient3d`] with
/// auxiliary points instead. This helper gives the exact sign of `(p − o) · (q − o)` for the
/// special case needed by segment tests, computed with error-free transformations.
pub fn dot_sign(o: &Point, p: &Point, q: &Point) -> Sign {
    // Exact: each coordinate difference is computed as a two-term expansion, then the dot
    // product of expansions is summed exactly with two-product / two-sum.
    let mut terms: Vec<f64> = Vec::with_capacity(24);
    for k in 0..3 {
        let (a_hi, a_lo) = two_diff(p[k], o[k]);
        let (b_hi, b_lo) = two_diff(q[k], o[k]);
        for (x, y) in [(a_hi, b_hi), (a_hi, b_lo), (a_lo, b_hi), (a_lo, b_lo)] {
            let (h, l) = two_product(x, y);
            terms.push(h);
            terms.push(l);
        }
    }
    expansion_sign(&terms)
}

#[inline]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let x = a - b;
    let bv = a - x;
    let av = x + bv;
    let br = bv - b;
    let ar = a - av;
    (x, ar + br)
}

#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    let br = b - bv;
    let ar = a - av;
    (x, ar + br)
}

#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let x = a * b;
    (x, a.mul_add(b, -x))
}

/// Exact sign of a sum of doubles (no overflow assumed), by repeated distillation.
fn expansion_sign(terms: &[f64]) -> Sign {
    // Grow an expansion with zero elimination (Shewchuk's grow-expansion); its most
    // significant non-zero component has the sign of the exact sum.
    let mut e: Vec<f64> = Vec::with_capacity(terms.len() * 2);
    for &t in terms {
        let mut q = t;
        let mut next = Vec::with_capacity(e.len() + 1);
        for &c in &e {
            let (s, r) = two_sum(q, c);
            if r != 0.0 {
                next.push(r);
            }
            q = s;
        }
        if q != 0.0 {
            next.push(q);
        }
        e = next;
    }
    e.last().map_or(Sign::Zero, |&x| Sign::of(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orient3d_convention_matches_signed_volume() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        let c = [0.0, 1.0, 0.0];
        assert_eq!(orient3d(&a, &b, &c, &[0.0, 0.0, 1.0]), Sign::Positive);
        assert_eq!(orient3d(&a, &b, &c, &[0.0, 0.0, -1.0]), Sign::Negative);
        assert_eq!(orient3d(&a, &b, &c, &[0.3, 0.3, 0.0]), Sign::Zero);
    }

    #[test]
    fn orient3d_exact_on_near_degenerate_input() {
        // Points on the plane x + y + z = 1 that round badly in floating point.
        let a = [0.1, 0.2, 0.7];
        let b = [0.7, 0.1, 0.2];
        let c = [0.2, 0.7, 0.1];
        let d = [1.0 / 3.0, 1.0 / 3.0, 1.0 - 2.0 / 3.0];
        // Whatever the answer, it must be antisymmetric under a swap.
        let s1 = orient3d(&a, &b, &c, &d);
        let s2 = orient3d(&b, &a, &c, &d);
        assert_eq!(s1, s2.flip());
    }

    #[test]
    fn orient2d_projection_axes() {
        let a = [0.0, 0.0, 5.0];
        let b = [1.0, 0.0, 5.0];
        let c = [0.0, 1.0, 5.0];
        assert_eq!(orient2d_projected(&a, &b, &c, 2), Sign::Positive);
        assert!(!collinear(&a, &b, &c));
        assert!(collinear(&a, &b, &[2.0, 0.0, 5.0]));
    }

    #[test]
    fn dot_sign_exact() {
        let o = [0.0, 0.0, 0.0];
        assert_eq!(dot_sign(&o, &[1.0, 0.0, 0.0], &[0.0, 1.0, 0.0]), Sign::Zero);
        assert_eq!(
            dot_sign(&o, &[1.0, 1e-300, 0.0], &[-1e-300, 1.0, 0.0]),
            Sign::Zero
        );
        assert_eq!(
            dot_sign(&o, &[1.0, 0.0, 0.0], &[1e-30, 1.0, 0.0]),
            Sign::Positive
        );
        assert_eq!(
            // 0.1 - 1e-17 rounds to the double just below 0.1: the exact dot is negative.
            dot_sign(&[0.1, 0.2, 0.3], &[0.4, 0.2, 0.3], &[0.1 - 1e-17, 5.0, 0.3]),
            Sign::Negative
        );
    }

    #[test]
    fn perturbed_orient3d_breaks_ties_like_a_small_displacement() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        let c = [0.0, 1.0, 0.0];
        // Normal +z; d in the plane: the displacement's z part (ε³) decides.
        assert_eq!(
            orient3d_perturbed(&a, &b, &c, &[5.0, 5.0, 0.0]),
            Sign::Positive
        );
        assert_eq!(
            orient3d_perturbed(&b, &a, &c, &[5.0, 5.0, 0.0]),
            Sign::Negative
        );
        // Plane x = 0 with normal +x: the ε term decides.
        let e = [0.0, 0.0, 1.0];
        assert_eq!(
            orient3d_perturbed(&a, &c, &e, &[0.0, 3.0, 3.0]),
            Sign::Positive
        );
        // Check against an actual small displacement.
        let d = [0.0, 3.0, 3.0];
        let dd = [1e-6, 3.0 + 1e-12, 3.0];
        assert_eq!(
            orient3d(&a, &c, &e, &dd),
            orient3d_perturbed(&a, &c, &e, &d)
        );
        // Collinear a, b, c: no plane.
        assert_eq!(
            orient3d_perturbed(&a, &b, &[2.0, 0.0, 0.0], &[1.0, 1.0, 1.0]),
            Sign::Zero
        );
    }

    #[test]
    fn float_filters_agree_with_exact_orient3d() {
        let mut s = 0x2545_F491_4F6C_DD1Du64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..20000 {
            // Mix generic points with nearly and exactly coplanar ones.
            let a = [rnd(), rnd(), rnd()];
            let b = [rnd(), rnd(), rnd()];
            let c = [rnd(), rnd(), rnd()];
            let t = rnd();
            let x = match i % 3 {
                0 => [rnd(), rnd(), rnd()],
                1 => [
                    a[0] + t * (b[0] - a[0]),
                    a[1] + t * (b[1] - a[1]),
                    a[2] + t * (b[2] - a[2]),
                ],
                _ => [(i % 7) as f64, 0.0, 0.0],
            };
            let (a, b, c, x) = if i % 5 == 0 {
                // Grid points: exact zeros.
                let g = |p: Point| {
                    [
                        (p[0] * 4.0).floor(),
                        (p[1] * 4.0).floor(),
                        (p[2] * 4.0).floor(),
                    ]
                };
                (g(a), g(b), g(c), g(x))
            } else {
                (a, b, c, x)
            };
            let f = PlaneFilter::new(&a, &b, &c);
            assert_eq!(f.orient(&a, &b, &c, &x), orient3d(&a, &b, &c, &x));
            let d = |u: &Point, v: &Point| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
            assert_eq!(
                orient3d_from_differences(&d(&x, &a), &d(&b, &a), &d(&c, &a), &a, &x, &b, &c),
                orient3d(&a, &x, &b, &c)
            );
        }
    }

    #[test]
    fn insphere_convention() {
        let a = [0.0, 0.0, 0.0];
        let b = [1.0, 0.0, 0.0];
        let c = [0.0, 1.0, 0.0];
        let d = [0.0, 0.0, 1.0];
        assert_eq!(orient3d(&a, &b, &c, &d), Sign::Positive);
        assert_eq!(insphere(&a, &b, &c, &d, &[0.2, 0.2, 0.2]), Sign::Positive);
        assert_eq!(insphere(&a, &b, &c, &d, &[5.0, 5.0, 5.0]), Sign::Negative);
    }
}
