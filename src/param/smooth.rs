//! Smoothing of the worst tets of a bijective ball map.
//!
//! What it does: after the map has every tet positive, the vertices of the tets whose scaled
//! Jacobian is below a target are moved, one at a time in a fixed order, to the best of a few
//! candidate positions — the average of the
//! points that would make each incident tet regular over its opposite face, the centroid of
//! the neighbours (for a vertex on the sphere also that of its neighbours on the sphere), the
//! point that makes the worst incident tet regular, and, when these leave a
//! tet around the vertex below [`LP_BELOW`], the Chebyshev centre of the kernel of its star
//! (the point of largest smallest distance to the planes of the faces opposite it,
//! [`crate::kernel::star_centre`]), each also at ½, ¼ and ⅛ of the way — keeping the move
//! that most lowers `Σ 1/q` over the vertex's tets
//! (`q` the scaled Jacobian: a barrier the worst tets dominate; each kept move lowers the
//! same sum over the whole mesh). Free vertices (inside) must stay strictly inside the unit
//! ball; vertices on the sphere slide along it (each candidate projected back onto it), and
//! only while every boundary face around them keeps the origin strictly on its inner side. The
//! guard does not move.
//!
//! Guarantee: every tet stays positive — a move is kept only if each tet around the vertex
//! is positive by the exact `orient3d` on the rounded coordinates it will have, and only
//! those tets change. The mapped boundary keeps winding once around the origin: a sliding
//! vertex's boundary faces have the origin strictly inside before and after (exact), and the
//! orientation of a face with one corner moving on a segment is linear along it, so no face
//! crosses the origin. Sphere vertices stay on the sphere within rounding (a normalized
//! vector). The result is the same for any thread count (sequential, fixed order).
//!
//! Cost: O(n) to rank the tets, then O(k·d) per pass for `k` vertices of bad tets of degree
//! `d` (plus, for at most `n/8 + 200` visits, a dense simplex of 4 rows and `d` columns), at
//! most [`MAX_PASSES`] passes and a number of vertex visits proportional to the tets.

use super::scaled_jacobian_of;
use crate::geometry::predicates::{orient3d, Sign};
use crate::math::{cross, dot, sub, Csr, Point, TET_FACES};
use rayon::prelude::*;

/// Tets of scaled Jacobian below this are improved.
pub(crate) const TARGET: f64 = 0.05;

/// At most this many passes over the vertices of the tets still below [`TARGET`].
pub(crate) const MAX_PASSES: usize = 12;

/// The kernel-centre candidate (an LP) is tried only when the other candidates leave a tet
/// around the vertex below this, and at most `tets / 8 + 200` times per map.
pub(crate) const LP_BELOW: f64 = 1e-3;

/// Vertices on the sphere slide only for tets below this (sliding is the costlier move: its
/// tets are the many next to the sphere).
pub(crate) const SLIDE_BELOW: f64 = 0.01;

/// What smoothing did.
pub(crate) struct Smoothed {
    pub vertices_moved: usize,
    pub min_before: f64,
    pub min_after: f64,
}

fn quality(pos: &[Point], t: &[u32; 4]) -> f64 {
    scaled_jacobian_of(
        &pos[t[0] as usize],
        &pos[t[1] as usize],
        &pos[t[2] as usize],
        &pos[t[3] as usize],
    )
}

/// Smooth `pos` (ball coordinates of `tets`, all positive) moving only vertices with
/// `free[v]`. See the module doc.
pub(crate) fn smooth(
    pos: &mut [Point],
    tets: &[[u32; 4]],
    free: &[bool],
    sphere: &[bool],
) -> Smoothed {
    let mut q: Vec<f64> = tets.par_iter().map(|t| quality(pos, t)).collect();
    let min_before = q.iter().copied().fold(f64::INFINITY, f64::min);
    let mut moved = vec![false; pos.len()];
    if min_before.is_nan() || min_before >= TARGET {
        return Smoothed {
            vertices_moved: 0,
            min_before,
            min_after: min_before,
        };
    }
    let mut rows = vec![Vec::new(); pos.len()];
    for (t, tet) in tets.iter().enumerate() {
        for &v in tet {
            rows[v as usize].push(t as u32);
        }
    }
    let vertex_tets = Csr::from_rows(rows);
    let vertex_faces = sphere_faces(tets, sphere);
    let mut visits_left = 2 * pos.len() * MAX_PASSES + 1000;
    let mut lps_left = tets.len() / 8 + 200;
    for _ in 0..MAX_PASSES {
        // The free vertices of the tets below the target, worst tet first (ties by id).
        let mut bad: Vec<u32> = (0..tets.len() as u32)
            .filter(|&t| q[t as usize] < TARGET)
            .collect();
        if bad.is_empty() {
            break;
        }
        bad.sort_by(|&a, &b| q[a as usize].total_cmp(&q[b as usize]).then(a.cmp(&b)));
        let mut seen = vec![false; pos.len()];
        let mut order = Vec::new();
        for &t in &bad {
            for &v in &tets[t as usize] {
                let slides = sphere[v as usize] && q[t as usize] < SLIDE_BELOW;
                if (free[v as usize] || slides) && !seen[v as usize] {
                    seen[v as usize] = true;
                    order.push(v);
                }
            }
        }
        let mut improved = false;
        for v in order {
            if visits_left == 0 {
                break;
            }
            visits_left -= 1;
            let slide = sphere[v as usize].then(|| vertex_faces[v as usize].as_slice());
            if improve_vertex(
                pos,
                tets,
                vertex_tets.row(v as usize),
                v,
                slide,
                &mut q,
                &mut lps_left,
            ) {
                moved[v as usize] = true;
                improved = true;
            }
        }
        if !improved || visits_left == 0 {
            break;
        }
    }
    Smoothed {
        vertices_moved: moved.iter().filter(|&&m| m).count(),
        min_before,
        min_after: q.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

/// For every vertex with `sphere[v]`, the outward boundary faces of `tets` around it (a face
/// of one tet only; [`TET_FACES`] order, so the inside is on its negative side).
fn sphere_faces(tets: &[[u32; 4]], sphere: &[bool]) -> Vec<Vec<[u32; 3]>> {
    // Only faces with three sphere vertices can be boundary faces.
    let mut faces: Vec<([u32; 3], [u32; 3])> = Vec::new();
    for tet in tets {
        for l in TET_FACES {
            let f = l.map(|k| tet[k]);
            if f.iter().all(|&v| sphere[v as usize]) {
                let mut key = f;
                key.sort_unstable();
                faces.push((key, f));
            }
        }
    }
    faces.sort_unstable();
    let mut rows = vec![Vec::new(); sphere.len()];
    let mut i = 0;
    while i < faces.len() {
        let mut j = i + 1;
        while j < faces.len() && faces[j].0 == faces[i].0 {
            j += 1;
        }
        if j == i + 1 {
            for &v in &faces[i].1 {
                rows[v as usize].push(faces[i].1);
            }
        }
        i = j;
    }
    rows
}

/// The point that makes tet `tet` regular over the face opposite `v`, on `v`'s side.
fn ideal(pos: &[Point], tet: &[u32; 4], v: u32) -> Option<Point> {
    let i = tet.iter().position(|&w| w == v)?;
    let f = TET_FACES[i].map(|k| &pos[tet[k] as usize]);
    let n = cross(&sub(f[1], f[0]), &sub(f[2], f[0]));
    let len = dot(&n, &n).sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let edge = |a: &Point, b: &Point| {
        let d = sub(a, b);
        dot(&d, &d).sqrt()
    };
    let mean = (edge(f[0], f[1]) + edge(f[1], f[2]) + edge(f[2], f[0])) / 3.0;
    // The outward normal of the face points away from `v`.
    let h = -(2.0f64 / 3.0).sqrt() * mean / len;
    Some(std::array::from_fn(|k| {
        (f[0][k] + f[1][k] + f[2][k]) / 3.0 + h * n[k]
    }))
}

/// The Chebyshev centre of the kernel of `v`'s star (the tets `around`): the point farthest
/// from the planes of the faces opposite `v`, so the one that maximises the smallest height
/// of the tets around `v` ([`crate::kernel::star_centre`]; a proposal, checked by the caller).
fn link_kernel_centre(pos: &[Point], tets: &[[u32; 4]], around: &[u32], v: u32) -> Option<Point> {
    let faces = around
        .iter()
        .map(|&t| {
            let tet = &tets[t as usize];
            let i = tet.iter().position(|&w| w == v)?;
            Some(TET_FACES[i].map(|k| tet[k]))
        })
        .collect::<Option<Vec<[u32; 3]>>>()?;
    crate::kernel::star_centre(pos, &faces, &pos[v as usize]).map(|(c, _)| c)
}

/// Try the candidate positions of `v` (tets `around`); keep the one of least energy
/// (`Σ 1/q` over the tets around `v`) if it is below the current energy and every tet there
/// is positive (exact). Updates `q`.
fn improve_vertex(
    pos: &mut [Point],
    tets: &[[u32; 4]],
    around: &[u32],
    v: u32,
    slide: Option<&[[u32; 3]]>,
    q: &mut [f64],
    lps_left: &mut usize,
) -> bool {
    let cur = pos[v as usize];
    // A vertex on the sphere slides along it: each candidate is projected back onto it.
    let place = |p: Point| -> Option<Point> {
        let p = if slide.is_some() {
            let n = dot(&p, &p).sqrt();
            if n.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            [p[0] / n, p[1] / n, p[2] / n]
        } else {
            p
        };
        (p.iter().all(|x| x.is_finite()) && (slide.is_some() || dot(&p, &p) < 1.0)).then_some(p)
    };
    // Σ 1/q over the tets around `v`: a barrier that the worst tets dominate, so moves that
    // lower it raise the worst tets first while still letting improvements spread.
    let energy_of = |q: &mut dyn Iterator<Item = f64>| {
        q.map(|x| if x > 0.0 { 1.0 / x } else { f64::INFINITY })
            .sum::<f64>()
    };
    let energy_at =
        |pos: &[Point]| energy_of(&mut around.iter().map(|&t| quality(pos, &tets[t as usize])));
    let current = energy_of(&mut around.iter().map(|&t| q[t as usize]));
    let mut targets: Vec<Point> = Vec::with_capacity(4);
    let ideals: Vec<Point> = around
        .iter()
        .filter_map(|&t| ideal(pos, &tets[t as usize], v))
        .collect();
    if !ideals.is_empty() {
        let k = ideals.len() as f64;
        targets.push(std::array::from_fn(|c| {
            ideals.iter().map(|p| p[c]).sum::<f64>() / k
        }));
    }
    let mut nb: Vec<u32> = around
        .iter()
        .flat_map(|&t| tets[t as usize])
        .filter(|&w| w != v)
        .collect();
    nb.sort_unstable();
    nb.dedup();
    if !nb.is_empty() {
        let k = nb.len() as f64;
        targets.push(std::array::from_fn(|c| {
            nb.iter().map(|&w| pos[w as usize][c]).sum::<f64>() / k
        }));
    }
    if let Some(faces) = slide {
        // On the sphere: the centroid of the neighbours along the boundary only.
        let mut ring: Vec<u32> = faces
            .iter()
            .flatten()
            .copied()
            .filter(|&w| w != v)
            .collect();
        ring.sort_unstable();
        ring.dedup();
        if !ring.is_empty() {
            let k = ring.len() as f64;
            targets.push(std::array::from_fn(|c| {
                ring.iter().map(|&w| pos[w as usize][c]).sum::<f64>() / k
            }));
        }
    }
    if let Some(&worst) = around
        .iter()
        .min_by(|&&a, &&b| q[a as usize].total_cmp(&q[b as usize]).then(a.cmp(&b)))
    {
        if let Some(p) = ideal(pos, &tets[worst as usize], v) {
            targets.push(p);
        }
    }
    // The best (energy, position, worst q there) among the targets, each at 1, ½, ¼, ⅛ of
    // the way.
    let mut best: Option<(f64, Point, f64)> = None;
    let try_targets = |pos: &mut [Point],
                       targets: &[Point],
                       best: &mut Option<(f64, Point, f64)>| {
        for t in targets {
            for a in [1.0, 0.5, 0.25, 0.125] {
                let Some(p) = place(std::array::from_fn(|c| cur[c] + a * (t[c] - cur[c]))) else {
                    continue;
                };
                if p == cur {
                    continue;
                }
                pos[v as usize] = p;
                let e = energy_at(pos);
                if e < best.map_or(current, |b| b.0) {
                    let worst = around
                        .iter()
                        .map(|&t| quality(pos, &tets[t as usize]))
                        .fold(f64::INFINITY, f64::min);
                    *best = Some((e, p, worst));
                }
            }
        }
        pos[v as usize] = cur;
    };
    try_targets(pos, &targets, &mut best);
    // The kernel centre of the star (an LP) only when the cheap targets leave a tet around
    // `v` below `LP_BELOW`.
    let worst_now = around
        .iter()
        .map(|&t| q[t as usize])
        .fold(f64::INFINITY, f64::min);
    if best.map_or(worst_now, |b| b.2) < LP_BELOW && *lps_left > 0 {
        *lps_left -= 1;
        if let Some(c) = link_kernel_centre(pos, tets, around, v) {
            try_targets(pos, &[c], &mut best);
        }
    }
    let Some((_, p, _)) = best else {
        return false;
    };
    pos[v as usize] = p;
    let origin = [0.0; 3];
    let positive = around.iter().all(|&t| {
        let c = tets[t as usize].map(|w| &pos[w as usize]);
        orient3d(c[0], c[1], c[2], c[3]) == Sign::Positive
    }) && slide.map_or(true, |faces| {
        // Each boundary face around a sliding vertex keeps the origin strictly inside.
        faces.iter().all(|f| {
            let c = f.map(|w| &pos[w as usize]);
            orient3d(c[0], c[1], c[2], &origin) == Sign::Negative
        })
    });
    if !positive {
        pos[v as usize] = cur;
        return false;
    }
    for &t in around {
        q[t as usize] = quality(pos, &tets[t as usize]);
    }
    true
}
