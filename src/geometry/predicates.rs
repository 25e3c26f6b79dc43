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

use crate::mesh::Point;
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
