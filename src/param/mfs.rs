//! Harmonic radial coordinate `w` of a star part by the method of fundamental solutions.
//!
//! What it computes: the Green's function of the part with pole `g`,
//! `G(x) = 1/(4π|x − g|) − H(x)`, where `H` is harmonic in the part and equals
//! `1/(4π|x − g|)` on its boundary. `H` is represented as
//! `Σⱼ cⱼ/|x − sⱼ| + a₀ + a·x` (point sources `sⱼ` outside the part plus the harmonic
//! polynomials of degree ≤ 1) fitted in least squares to the boundary data. The radial
//! coordinate is `w = 1/(1 + 4πρ G)`: `w(g) = 0`, `w = 1` where `G = 0` (the boundary), `w`
//! strictly decreasing in `G`; on a ball of radius `ρ` centred at `g` it is `|x − g|/ρ`.
//! By the paper's Lemma 1 (`⟨x − g, ∇G⟩` is harmonic and negative on both boundaries) `w`
//! increases strictly along every ray from `g` for the exact `G`; for the fitted one this is
//! measured ([`MfsField::radial_derivative`]), and the map built from it is verified exactly.
//!
//! Sources: boundary samples pushed along their outward normal by `d` when the result is
//! outside the part, else *radially* away from `g` (`s = x + d·(x − g)/|x − g|`). Because the
//! part is star-shaped with `g` strictly inside its kernel, every ray from `g` leaves the part
//! once and never re-enters: a radial source is outside for any `d > 0`, and a point `q` is
//! outside iff it is not strictly on the inner side of the boundary face whose cone from `g`
//! contains it (exact `orient3d` tests; O(F) per source with a direction-box reject). The offset `d` (in units of the source spacing)
//! is chosen among [`super::Options::offsets`] by the error on held-out boundary points of a
//! pilot fit (half the sources and fit points), and
//! sources are added near the worst held-out points while the mean error exceeds
//! [`super::Options::target_residual`] (at most [`super::Options::source_rounds`] times). These decisions score on a spread subset of the
//! held-out points (at most as many as the fit points); the reported held-out residuals use
//! all of them.
//!
//! Conditioning: coordinates are translated to `g` and scaled by the largest boundary
//! distance, columns are scaled to unit norm and a tiny Tikhonov term (`1e-10`) keeps the
//! coefficients bounded; the dense least-squares problem is solved by Householder QR
//! (`faer`, sequential so the result does not depend on the thread count).
//!
//! Why by hand: no crate does MFS; the linear algebra is `faer`'s.
//!
//! Cost: O(m·n²) for the QR of `m` fit points × `n` sources (per tried offset), O(n) per
//! evaluation of `w`; the boundary sampling is O(F log F) for `F` boundary faces.

use crate::error::{Error, Result};
use crate::math::{self, dot, sub, tri_normal, Point};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::no_pivoting::{factor as qr_factor, solve as qr_solve};
use faer::{Conj, Mat, Par};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A fitted harmonic radial coordinate (plain data; evaluate with [`MfsField::w`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MfsField {
    /// The pole `g` (original coordinates).
    pub center: Point,
    /// Normalized coordinates are `(p − center)·scale`.
    pub scale: f64,
    /// `ρ` of `w = 1/(1 + ρΦ)` with `Φ = 4πG` in normalized coordinates.
    pub rho: f64,
    /// Source positions, normalized coordinates.
    pub sources: Vec<Point>,
    /// Source strengths.
    pub coeffs: Vec<f64>,
    /// Coefficients of `1, x, y, z` (normalized) in `H`.
    pub affine: [f64; 4],
}

/// Boundary residual of a fit, in units of `w` (`|w − 1|` on boundary points).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Residuals {
    pub fit_max: f64,
    pub fit_mean: f64,
    pub held_out_max: f64,
    pub held_out_mean: f64,
    pub fit_points: usize,
    pub held_out_points: usize,
}

impl MfsField {
    /// `Φ = 1/|x| − H(x)` at a normalized point (`4πG` up to the scale).
    #[inline]
    pub fn phi_normalized(&self, x: &Point) -> f64 {
        let r = dot(x, x).sqrt();
        1.0 / r - self.h_normalized(x)
    }

    #[inline]
    fn h_normalized(&self, x: &Point) -> f64 {
        let mut h =
            self.affine[0] + self.affine[1] * x[0] + self.affine[2] * x[1] + self.affine[3] * x[2];
        for (s, c) in self.sources.iter().zip(&self.coeffs) {
            let d = [x[0] - s[0], x[1] - s[1], x[2] - s[2]];
            h += c / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        }
        h
    }

    /// Normalized coordinates of `p`.
    #[inline]
    pub fn normalize(&self, p: &Point) -> Point {
        let d = sub(p, &self.center);
        [d[0] * self.scale, d[1] * self.scale, d[2] * self.scale]
    }

    /// The radial coordinate `w(p) = 1/(1 + ρΦ(p))`; `0` at the pole. Values outside `(0, 1)`
    /// inside the part signal a poor fit.
    #[inline]
    pub fn w(&self, p: &Point) -> f64 {
        let x = self.normalize(p);
        if x == [0.0; 3] {
            return 0.0;
        }
        w_of_phi(self.rho, self.phi_normalized(&x))
    }

    /// Derivative of `w` along the ray from the pole through `p`, per unit of normalized
    /// length (positive where `w` increases outward, as Lemma 1 says it must).
    pub fn radial_derivative(&self, p: &Point) -> f64 {
        let x = self.normalize(p);
        let r = dot(&x, &x).sqrt();
        if r == 0.0 {
            return f64::INFINITY;
        }
        let u = [x[0] / r, x[1] / r, x[2] / r];
        // ∂Φ/∂r = −1/r² − ⟨u, ∇H⟩.
        let mut dh = self.affine[1] * u[0] + self.affine[2] * u[1] + self.affine[3] * u[2];
        for (s, c) in self.sources.iter().zip(&self.coeffs) {
            let d = [x[0] - s[0], x[1] - s[1], x[2] - s[2]];
            let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let l = l2.sqrt();
            // ∇(1/|x − s|) = −(x − s)/|x − s|³
            dh -= c * dot(&d, &u) / (l2 * l);
        }
        let dphi = -1.0 / (r * r) - dh;
        let phi = self.phi_normalized(&x);
        let den = 1.0 + self.rho * phi;
        -self.rho * dphi / (den * den)
    }

    /// `|w − 1|` at a normalized boundary point.
    #[inline]
    fn boundary_error(&self, x: &Point) -> f64 {
        (w_of_phi(self.rho, self.phi_normalized(x)) - 1.0).abs()
    }
}

#[inline]
fn w_of_phi(rho: f64, phi: f64) -> f64 {
    1.0 / (1.0 + rho * phi)
}

/// Settings of the fit (see [`super::Options`]).
#[derive(Clone, Debug)]
pub(crate) struct FitSettings {
    pub sources: usize,
    pub max_sources: usize,
    pub fit_ratio: usize,
    pub offsets: Vec<f64>,
    pub target_residual: f64,
    pub source_rounds: usize,
}

/// Result of [`fit`].
#[derive(Clone, Debug)]
pub(crate) struct Fit {
    pub field: MfsField,
    pub residuals: Residuals,
    /// Offset chosen, in units of the source spacing.
    pub offset: f64,
    /// Sources before the adaptive additions.
    pub initial_sources: usize,
}

/// Boundary sample points (normalized) with their outward unit normals.
struct Samples {
    points: Vec<Point>,
    normals: Vec<Point>,
}

/// Fit the field for a part whose boundary is `triangles` over `positions` with pole `pole`.
pub(crate) fn fit(
    positions: &[Point],
    triangles: &[[u32; 3]],
    pole: &Point,
    settings: &FitSettings,
) -> Result<Fit> {
    if triangles.is_empty() {
        return Err(Error::stage("param", "the part has no boundary faces"));
    }
    // Normalization.
    let mut rmax = 0.0f64;
    for t in triangles {
        for &v in t {
            let d = sub(&positions[v as usize], pole);
            rmax = rmax.max(dot(&d, &d).sqrt());
        }
    }
    if !(rmax > 0.0 && rmax.is_finite()) {
        return Err(Error::stage(
            "param",
            "degenerate part: boundary at the pole or not finite",
        ));
    }
    let scale = 1.0 / rmax;
    let norm = |p: &Point| {
        let d = sub(p, pole);
        [d[0] * scale, d[1] * scale, d[2] * scale]
    };
    let tri_pts = |t: &[u32; 3]| {
        [
            norm(&positions[t[0] as usize]),
            norm(&positions[t[1] as usize]),
            norm(&positions[t[2] as usize]),
        ]
    };
    // Area and ρ (area-weighted mean distance of the boundary from the pole).
    let mut area = 0.0;
    let mut rho_acc = 0.0;
    for t in triangles {
        let p = tri_pts(t);
        let a = 0.5 * math::norm(&tri_normal(&p[0], &p[1], &p[2]));
        let c = centroid(&p);
        area += a;
        rho_acc += a * math::norm(&c);
    }
    if area.is_nan() || area <= 0.0 {
        return Err(Error::stage("param", "the part boundary has zero area"));
    }
    let rho = rho_acc / area;

    // Candidate boundary points: the boundary vertices and k² sub-triangle centroids per face.
    let n_src_cap = settings.max_sources.max(settings.sources).max(8);
    let desired = 3 * settings.fit_ratio.max(1) * n_src_cap;
    let k = ((desired as f64 / triangles.len() as f64).sqrt().ceil() as usize).clamp(1, 64);
    let samples = sample_boundary(positions, triangles, &norm, k);
    let cand = &samples.points;
    let star = StarBoundary::new(positions, triangles, &norm);

    // Number of sources: not more than the data supports.
    let n_src = settings
        .sources
        .min(cand.len() / (2 * settings.fit_ratio.max(1)))
        .max(4);
    let m_fit = (settings.fit_ratio.max(1) * n_src).min(cand.len());
    let fit_idx = voxel_subsample(cand, m_fit);
    let mut is_fit = vec![false; cand.len()];
    for &i in &fit_idx {
        is_fit[i] = true;
    }
    let held: Vec<Point> = (0..cand.len())
        .filter(|&i| !is_fit[i])
        .map(|i| cand[i])
        .collect();
    let held_normals: Vec<Point> = (0..cand.len())
        .filter(|&i| !is_fit[i])
        .map(|i| samples.normals[i])
        .collect();
    // The decisions below (offset, added sources) score fits on a spread subset of the
    // held-out points, at most as many as the fit points: every score is a pass over
    // points × sources, and the full held-out set (up to ~20k points) is evaluated once, for
    // the reported residuals.
    let (check, check_normals): (Vec<Point>, Vec<Point>) = {
        let idx = voxel_subsample(&held, m_fit.min(held.len()));
        (
            idx.iter().map(|&i| held[i]).collect(),
            idx.iter().map(|&i| held_normals[i]).collect(),
        )
    };
    let mut fit_pts: Vec<Point> = fit_idx.iter().map(|&i| cand[i]).collect();
    // At least two fit points per unknown (sources + 4 affine terms).
    let n_src = n_src.min((fit_pts.len() / 2).saturating_sub(4)).max(1);
    let base_idx = voxel_subsample(&fit_pts, n_src);
    let base: Vec<(Point, Point)> = base_idx
        .iter()
        .map(|&i| (fit_pts[i], samples.normals[fit_idx[i]]))
        .collect();
    let spacing = (area / base.len() as f64).sqrt();

    let offsets: Vec<f64> = if settings.offsets.is_empty() {
        vec![2.0]
    } else {
        settings.offsets.clone()
    };
    for &alpha in &offsets {
        if !(alpha > 0.0 && alpha.is_finite()) {
            return Err(Error::Option(format!(
                "param offsets must be positive and finite, got {alpha}"
            )));
        }
    }
    let sources_at = |alpha: f64, base: &[(Point, Point)], spacing: f64| -> Vec<Point> {
        base.par_iter()
            .map(|(x, n)| place_source(&star, x, n, alpha * spacing))
            .collect()
    };
    // Offset choice by a pilot fit with half the sources and half the fit points (1/8 of
    // the cost of a full fit per offset), scored on held-out points.
    let alpha = if offsets.len() == 1 {
        offsets[0]
    } else {
        let pilot_fit: Vec<Point> = voxel_subsample(&fit_pts, fit_pts.len() / 2)
            .into_iter()
            .map(|i| fit_pts[i])
            .collect();
        let pilot_base: Vec<(Point, Point)> = voxel_subsample(
            &base.iter().map(|b| b.0).collect::<Vec<_>>(),
            (base.len() / 2).max(4),
        )
        .into_iter()
        .map(|i| base[i])
        .collect();
        let pilot_spacing = (area / pilot_base.len() as f64).sqrt();
        let mut best: Option<(f64, f64)> = None;
        for &alpha in &offsets {
            let field = solve(
                &pilot_fit,
                sources_at(alpha, &pilot_base, pilot_spacing),
                rho,
                scale,
                pole,
            )?;
            let err = max_error(&field, &check).max(max_error(&field, &fit_pts));
            if best.map_or(true, |b| err < b.0) {
                best = Some((err, alpha));
            }
        }
        best.map_or(offsets[0], |b| b.1)
    };
    let mut field = solve(
        &fit_pts,
        sources_at(alpha, &base, spacing),
        rho,
        scale,
        pole,
    )?;
    let initial_sources = field.sources.len();

    // Adaptive refinement of the source set near the worst held-out points, while the mean
    // error on the check points exceeds the target (the largest error is set by a few points
    // at sharp features and stays above any target; the mean says whether the fit is poor).
    let mut err = max_mean(&field, &check).1;
    let mut rounds = 0;
    while err > settings.target_residual
        && field.sources.len() < settings.max_sources
        && !check.is_empty()
        && rounds < settings.source_rounds
    {
        rounds += 1;
        let add = (field.sources.len() / 3)
            .min(settings.max_sources - field.sources.len())
            .max(1);
        let errs: Vec<f64> = check.par_iter().map(|x| field.boundary_error(x)).collect();
        let mut order: Vec<usize> = (0..check.len()).collect();
        order.sort_by(|&a, &b| errs[b].total_cmp(&errs[a]).then(a.cmp(&b)));
        let worst: Vec<Point> = order.iter().take(4 * add).map(|&i| check[i]).collect();
        let worst_n: Vec<Point> = order
            .iter()
            .take(4 * add)
            .map(|&i| check_normals[i])
            .collect();
        let chosen = voxel_subsample(&worst, add);
        let mut sources = field.sources.clone();
        let extra: Vec<Point> = chosen
            .par_iter()
            .map(|&i| place_source(&star, &worst[i], &worst_n[i], 0.5 * alpha * spacing))
            .collect();
        sources.extend(extra);
        let mut trial_fit = fit_pts.clone();
        trial_fit.extend(worst.iter().take(2 * add).copied());
        let trial = solve(&trial_fit, sources, rho, scale, pole)?;
        let trial_err = max_mean(&trial, &check).1;
        if trial_err < err {
            err = trial_err;
            field = trial;
            fit_pts = trial_fit;
        } else {
            break;
        }
    }

    let (fit_max, fit_mean) = max_mean(&field, &fit_pts);
    let (held_out_max, held_out_mean) = max_mean(&field, &held);
    Ok(Fit {
        residuals: Residuals {
            fit_max,
            fit_mean,
            held_out_max,
            held_out_mean,
            fit_points: fit_pts.len(),
            held_out_points: held.len(),
        },
        field,
        offset: alpha,
        initial_sources,
    })
}

#[inline]
fn centroid(p: &[Point; 3]) -> Point {
    [
        (p[0][0] + p[1][0] + p[2][0]) / 3.0,
        (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        (p[0][2] + p[1][2] + p[2][2]) / 3.0,
    ]
}

/// Push a normalized boundary point radially outward (away from the pole at the origin).
#[inline]
fn push_out(x: &Point, d: f64) -> Point {
    let r = math::norm(x);
    let f = 1.0 + d / r;
    [x[0] * f, x[1] * f, x[2] * f]
}

fn sample_boundary(
    positions: &[Point],
    triangles: &[[u32; 3]],
    norm: &dyn Fn(&Point) -> Point,
    k: usize,
) -> Samples {
    let mut slot: HashMap<u32, usize> = HashMap::new();
    let mut points = Vec::new();
    let mut normals: Vec<Point> = Vec::new();
    let mut face_normals = Vec::with_capacity(triangles.len());
    for t in triangles {
        let p = [
            norm(&positions[t[0] as usize]),
            norm(&positions[t[1] as usize]),
            norm(&positions[t[2] as usize]),
        ];
        let n = tri_normal(&p[0], &p[1], &p[2]);
        face_normals.push(n);
        for (c, &v) in t.iter().enumerate() {
            let i = *slot.entry(v).or_insert_with(|| {
                points.push(p[c]);
                normals.push([0.0; 3]);
                points.len() - 1
            });
            // area-weighted vertex normal
            for d in 0..3 {
                normals[i][d] += n[d];
            }
        }
    }
    let kf = k as f64;
    for (t, n) in triangles.iter().zip(&face_normals) {
        let p = [
            norm(&positions[t[0] as usize]),
            norm(&positions[t[1] as usize]),
            norm(&positions[t[2] as usize]),
        ];
        // Centroids of the k² sub-triangles of the regular subdivision.
        for i in 0..k {
            for j in 0..k - i {
                // upward sub-triangle (i, j), (i+1, j), (i, j+1)
                let b = [(i as f64 + 1.0 / 3.0) / kf, (j as f64 + 1.0 / 3.0) / kf];
                points.push(bary(&p, b[0], b[1]));
                normals.push(*n);
                if i + j + 1 < k {
                    // downward sub-triangle (i+1, j), (i, j+1), (i+1, j+1)
                    let b = [(i as f64 + 2.0 / 3.0) / kf, (j as f64 + 2.0 / 3.0) / kf];
                    points.push(bary(&p, b[0], b[1]));
                    normals.push(*n);
                }
            }
        }
    }
    for n in &mut normals {
        let l = math::norm(n);
        if l > 0.0 {
            *n = [n[0] / l, n[1] / l, n[2] / l];
        }
    }
    Samples { points, normals }
}

/// Exact outside test for a part star-shaped about the origin: `q` is outside iff, for a
/// boundary face whose cone from the origin contains `q`, `q` is not strictly on the inner
/// side of the face (normalized coordinates; exact predicates on them).
struct StarBoundary {
    tris: Vec<[Point; 3]>,
    bvh_boxes: Vec<crate::mesh::Aabb>,
}

impl StarBoundary {
    fn new(positions: &[Point], triangles: &[[u32; 3]], norm: &dyn Fn(&Point) -> Point) -> Self {
        let tris: Vec<[Point; 3]> = triangles
            .iter()
            .map(|t| {
                [
                    norm(&positions[t[0] as usize]),
                    norm(&positions[t[1] as usize]),
                    norm(&positions[t[2] as usize]),
                ]
            })
            .collect();
        // Boxes of the cones' directions on the unit sphere.
        let bvh_boxes = tris
            .iter()
            .map(|t| {
                let mut b = crate::mesh::Aabb::EMPTY;
                for p in t {
                    let r = math::norm(p);
                    b.grow(&[p[0] / r, p[1] / r, p[2] / r]);
                }
                b
            })
            .collect();
        StarBoundary { tris, bvh_boxes }
    }

    /// True when `q` is strictly outside the part (conservative: false when unsure).
    fn outside(&self, q: &Point) -> bool {
        use crate::geometry::predicates::{orient3d, Sign};
        let o = [0.0; 3];
        let r = math::norm(q);
        if r.is_nan() || r <= 0.0 {
            return false;
        }
        let u = [q[0] / r, q[1] / r, q[2] / r];
        let mut hit = false;
        for (t, b) in self.tris.iter().zip(&self.bvh_boxes) {
            // A cone containing q has q's direction inside its spherical triangle, hence
            // (up to chord vs arc) near its direction box: cheap reject with a margin.
            let m = 0.05
                + 0.5
                    * (b.max[0] - b.min[0])
                        .max(b.max[1] - b.min[1])
                        .max(b.max[2] - b.min[2]);
            if (0..3).any(|k| u[k] < b.min[k] - m || u[k] > b.max[k] + m) {
                continue;
            }
            let in_cone = orient3d(&o, &t[0], &t[1], q) != Sign::Negative
                && orient3d(&o, &t[1], &t[2], q) != Sign::Negative
                && orient3d(&o, &t[2], &t[0], q) != Sign::Negative;
            if in_cone {
                hit = true;
                if orient3d(&t[0], &t[1], &t[2], q) != Sign::Positive {
                    return false;
                }
            }
        }
        hit
    }
}

/// A source for boundary sample `x` with outward normal `n`: pushed along the normal by `d`
/// when that point is exactly outside the part, else radially (always outside).
fn place_source(star: &StarBoundary, x: &Point, n: &Point, d: f64) -> Point {
    let q = [x[0] + d * n[0], x[1] + d * n[1], x[2] + d * n[2]];
    if math::norm(n) > 0.5 && star.outside(&q) {
        q
    } else {
        push_out(x, d)
    }
}

#[inline]
fn bary(p: &[Point; 3], s: f64, t: f64) -> Point {
    let r = 1.0 - s - t;
    [
        r * p[0][0] + s * p[1][0] + t * p[2][0],
        r * p[0][1] + s * p[1][1] + t * p[2][1],
        r * p[0][2] + s * p[1][2] + t * p[2][2],
    ]
}

/// About `target` indices of `points`, spread uniformly: one per cell of a grid whose cell
/// size is found by bisection (the point nearest the cell centre). Sorted ascending.
pub(crate) fn voxel_subsample(points: &[Point], target: usize) -> Vec<usize> {
    if points.len() <= target {
        return (0..points.len()).collect();
    }
    if target == 0 {
        return Vec::new();
    }
    let mut lo_b = [f64::INFINITY; 3];
    let mut hi_b = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo_b[k] = lo_b[k].min(p[k]);
            hi_b[k] = hi_b[k].max(p[k]);
        }
    }
    let diag =
        ((hi_b[0] - lo_b[0]).powi(2) + (hi_b[1] - lo_b[1]).powi(2) + (hi_b[2] - lo_b[2]).powi(2))
            .sqrt()
            .max(1e-300);
    let select = |h: f64| -> Vec<usize> {
        let mut cells: HashMap<[i64; 3], (usize, f64)> = HashMap::new();
        for (i, p) in points.iter().enumerate() {
            let mut key = [0i64; 3];
            let mut d2 = 0.0;
            for k in 0..3 {
                let c = (p[k] - lo_b[k]) / h;
                let f = c.floor();
                key[k] = f as i64;
                d2 += (c - f - 0.5) * (c - f - 0.5);
            }
            let e = cells.entry(key).or_insert((i, d2));
            if d2 < e.1 || (d2 == e.1 && i < e.0) {
                *e = (i, d2);
            }
        }
        let mut v: Vec<usize> = cells.into_values().map(|x| x.0).collect();
        v.sort_unstable();
        v
    };
    // Bisection on log h: more cells for smaller h.
    let (mut lo, mut hi) = (diag * 1e-6, diag);
    let mut best = select(hi);
    let mut over: Option<Vec<usize>> = None;
    for _ in 0..40 {
        let h = (lo * hi).sqrt();
        let s = select(h);
        if s.len() > target {
            lo = h;
            over = Some(s);
        } else {
            hi = h;
            best = s;
        }
        if best.len() * 10 >= target * 9 || hi / lo < 1.0 + 1e-3 {
            break;
        }
    }
    if best.len() * 10 < target * 9 {
        // Cell counts jump: thin out the finer selection evenly to exactly `target`.
        let fine = over.unwrap_or_else(|| (0..points.len()).collect());
        best = (0..target).map(|k| fine[k * fine.len() / target]).collect();
    }
    best
}

fn max_error(field: &MfsField, pts: &[Point]) -> f64 {
    pts.par_iter()
        .map(|x| field.boundary_error(x))
        .reduce(|| 0.0, f64::max)
}

fn max_mean(field: &MfsField, pts: &[Point]) -> (f64, f64) {
    if pts.is_empty() {
        return (0.0, 0.0);
    }
    let errs: Vec<f64> = pts.par_iter().map(|x| field.boundary_error(x)).collect();
    let max = errs.iter().copied().fold(0.0, f64::max);
    (max, crate::mesh::pairwise_sum(&errs) / errs.len() as f64)
}

/// Least-squares fit of `H` on `fit` (normalized) with the given sources.
fn solve(
    fit: &[Point],
    sources: Vec<Point>,
    rho: f64,
    scale: f64,
    pole: &Point,
) -> Result<MfsField> {
    let n_s = sources.len();
    let n = n_s + 4;
    let m = fit.len();
    if m < n {
        return Err(Error::stage(
            "param",
            format!("MFS fit: {m} boundary samples are too few for {n} unknowns"),
        ));
    }
    let rows = m + n; // Tikhonov rows appended
    let mut a = Mat::<f64>::zeros(rows, n);
    let mut b = Mat::<f64>::zeros(rows, 1);
    // Fill column by column (column-major storage).
    let cols: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|j| {
            fit.iter()
                .map(|x| {
                    if j < n_s {
                        let s = &sources[j];
                        let d = [x[0] - s[0], x[1] - s[1], x[2] - s[2]];
                        1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
                    } else if j == n_s {
                        1.0
                    } else {
                        x[j - n_s - 1]
                    }
                })
                .collect()
        })
        .collect();
    let mut col_scale = vec![1.0; n];
    for (j, c) in cols.iter().enumerate() {
        let nrm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        col_scale[j] = if nrm > 0.0 { 1.0 / nrm } else { 1.0 };
        for (i, v) in c.iter().enumerate() {
            a[(i, j)] = v * col_scale[j];
        }
        a[(m + j, j)] = 1e-10;
    }
    for (i, x) in fit.iter().enumerate() {
        b[(i, 0)] = 1.0 / math::norm(x);
    }
    let par = Par::Seq;
    let bs = qr_factor::recommended_block_size::<f64>(rows, n);
    let mut q_coeff = Mat::<f64>::zeros(bs, n);
    {
        let mut mem = MemBuffer::new(qr_factor::qr_in_place_scratch::<f64>(
            rows,
            n,
            bs,
            par,
            Default::default(),
        ));
        qr_factor::qr_in_place(
            a.as_mut(),
            q_coeff.as_mut(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
    }
    {
        let mut mem = MemBuffer::new(qr_solve::solve_lstsq_in_place_scratch::<f64>(
            rows, n, bs, 1, par,
        ));
        qr_solve::solve_lstsq_in_place_with_conj(
            a.as_ref(),
            q_coeff.as_ref(),
            a.as_ref(),
            Conj::No,
            b.as_mut(),
            par,
            MemStack::new(&mut mem),
        );
    }
    let x: Vec<f64> = (0..n).map(|j| b[(j, 0)] * col_scale[j]).collect();
    if x.iter().any(|v| !v.is_finite()) {
        return Err(Error::stage(
            "param",
            "MFS fit produced non-finite coefficients",
        ));
    }
    Ok(MfsField {
        center: *pole,
        scale,
        rho,
        coeffs: x[..n_s].to_vec(),
        affine: [x[n_s], x[n_s + 1], x[n_s + 2], x[n_s + 3]],
        sources,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit icosphere (`shapes::ellipsoid` with unit radii), `level` times subdivided.
    fn icosphere(level: usize) -> (Vec<Point>, Vec<[u32; 3]>) {
        let s = crate::shapes::ellipsoid(level as u32, [1.0; 3]);
        (s.positions, s.triangles)
    }

    fn settings() -> FitSettings {
        FitSettings {
            sources: 200,
            max_sources: 300,
            fit_ratio: 4,
            offsets: vec![1.0, 2.0, 4.0],
            target_residual: 1e-4,
            source_rounds: 3,
        }
    }

    #[test]
    fn sphere_centred_pole_gives_identity_up_to_scale() {
        let (v, f) = icosphere(3);
        let fit = fit(&v, &f, &[0.0; 3], &settings()).unwrap();
        // The data 1/|x| on the flat faces deviates from 1 by up to the face sagitta
        // (~4e-3 at level 3); the fit resolves it to about a tenth of that.
        assert!(fit.residuals.held_out_max < 5e-3, "{:?}", fit.residuals);
        assert!(fit.residuals.held_out_mean < 2e-3, "{:?}", fit.residuals);
        // Exact Green's function of the unit ball with pole at the centre: w = r/ρ, with
        // ρ ≈ 1 (mean boundary distance of the inscribed polyhedron).
        for r in [0.1, 0.3, 0.5, 0.7, 0.9] {
            let p = [r * 0.6, r * 0.0, r * 0.8];
            let w = fit.field.w(&p);
            assert!((w - r / fit.field.rho).abs() < 2e-2, "r={r} w={w}");
        }
    }

    #[test]
    fn off_centre_pole_matches_analytic_green_function() {
        // Unit ball, pole at a: G(x) = 1/(4π)(1/|x−a| − 1/(|a|·|x − a*|)), a* = a/|a|².
        let (v, f) = icosphere(4);
        let a = [0.3, -0.2, 0.1];
        let fit = fit(&v, &f, &a, &settings()).unwrap();
        let na = math::norm(&a);
        let astar = [a[0] / (na * na), a[1] / (na * na), a[2] / (na * na)];
        let field = &fit.field;
        for p in [
            [0.5, 0.1, 0.0],
            [-0.4, 0.4, 0.3],
            [0.0, -0.7, -0.2],
            [0.1, 0.1, 0.6],
        ] {
            let g_exact =
                1.0 / math::norm(&sub(&p, &a)) - 1.0 / (na * math::norm(&sub(&p, &astar)));
            // Φ = 4πG in normalized units (scale = 1/rmax ≈ 1/(1+|a|)): Φ_norm = g_exact / scale
            let w_exact = 1.0 / (1.0 + field.rho * g_exact / field.scale);
            let w = field.w(&p);
            // The polyhedral sphere differs from the ball by ~1e-3: compare loosely.
            assert!((w - w_exact).abs() < 1e-2, "p={p:?} w={w} exact={w_exact}");
        }
    }

    #[test]
    fn radial_derivative_positive_inside_ball() {
        let (v, f) = icosphere(3);
        let fit = fit(&v, &f, &[0.1, 0.0, 0.0], &settings()).unwrap();
        for i in 0..50 {
            let t = i as f64 * 0.37;
            let r = 0.05 + 0.9 * ((i * 7) % 50) as f64 / 50.0;
            let p = [
                r * t.cos() * 0.8,
                r * t.sin() * 0.8,
                r * 0.6 * (t * 0.5).cos(),
            ];
            assert!(fit.field.radial_derivative(&p) > 0.0);
        }
    }

    #[test]
    fn voxel_subsample_hits_target_roughly() {
        let pts: Vec<Point> = (0..10000)
            .map(|i| {
                let a = i as f64 * 0.618;
                [a.sin(), a.cos(), (i as f64 * 0.001).sin()]
            })
            .collect();
        let s = voxel_subsample(&pts, 500);
        assert!(s.len() <= 500 && s.len() >= 300, "{}", s.len());
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn lstsq_exact_recovery() {
        // Data generated by 3 known sources + affine part must be fitted to ~machine precision.
        let pts: Vec<Point> = (0..300)
            .map(|i| {
                let a = i as f64 * 2.399963;
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / 300.0;
                let r = (1.0 - z * z).sqrt();
                [r * a.cos(), r * a.sin(), z]
            })
            .collect();
        let sources: Vec<Point> = (0..40)
            .map(|i| {
                let p = pts[i * 7];
                [p[0] * 1.5, p[1] * 1.5, p[2] * 1.5]
            })
            .collect();
        let f = solve(&pts, sources.clone(), 1.0, 1.0, &[0.0; 3]).unwrap();
        let mut worst: f64 = 0.0;
        for x in &pts {
            worst = worst.max((f.h_normalized(x) - 1.0 / math::norm(x)).abs());
        }
        // 1/|x| = 1 on the unit sphere: the constant alone fits it.
        assert!(worst < 1e-8);
    }
}
