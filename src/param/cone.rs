//! The last-resort ball map of a star part: the (layered) cone from a kernel point.
//!
//! What it computes: with an apex `c` strictly on the inner side of every boundary face of
//! the part, a new tet mesh of the same solid — the cone from `c` over the part's boundary
//! triangles, optionally cut into `L` layers by the points `c + tₖ(v − c)`
//! (`0 < t₁ < … < t_L = 1`, the frustum prism between two layers over a boundary triangle
//! split into 3 tets by the global-order rule on its quad faces, so the mesh is conforming) —
//! and its map onto the ball: `c ↦ 0`, `c + t(v − c) ↦ t·(v − c)/|v − c|`. The boundary and
//! its triangles are the part's own, unchanged: the mesh covers exactly the part.
//!
//! Guarantee: in exact arithmetic every cone tet and every frustum tet is positive in both
//! spaces (the homothety about `c` and the radial projection keep orientation signs); the
//! rounded coordinates are checked with the exact `orient3d` anyway, in the original space
//! (when orienting the tets) and in the ball (the caller's `classify`), and a configuration
//! with any non-positive tet is rejected, never returned as a success.
//!
//! [`relax_sphere`] then offers a second ball map over the same mesh: the boundary's
//! spherical triangulation relaxed (cones from the origin kept positive, exactly), the inner
//! layers following it on their rays; the caller smooths both and keeps the one with the
//! larger smallest scaled Jacobian.
//!
//! Cost: O(b·L) for `b` boundary faces and `L` layers, plus O(b·L) exact predicates; the
//! relaxation O(b) per pass.

use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh};

/// A cone mesh: original-space positions, ball positions, tets (vertex 0 is the apex).
pub(crate) struct Cone {
    pub mesh: TetMesh,
    pub ball: Vec<Point>,
    /// The part's boundary triangles over the outermost layer's ids (1..=`nb`).
    pub faces: Vec<[u32; 3]>,
}

/// The layer parameters `t₁ < … < t_L = 1` for `layers` layers: geometric, so that cells
/// near the apex have the shape of those near the boundary (`t₁ = ratio^{L−1}`).
pub(crate) fn layer_params(layers: usize, ratio: f64) -> Vec<f64> {
    let l = layers.max(1);
    (1..=l)
        .map(|k| {
            if k == l {
                1.0
            } else {
                ratio.powi((l - k) as i32)
            }
        })
        .collect()
}

/// Fewest layers of [`default_layers`]: the plain cone has no vertex between the apex and
/// the sphere, so smoothing cannot touch its needles; with inner layers it can.
const MIN_LAYERS: usize = 3;

/// Most layers of [`default_layers`].
const MAX_LAYERS: usize = 8;

/// Number of layers and their ratio for a part of `tets` tets with `faces` boundary
/// triangles: geometric layers whose thickness near the sphere is about the mean edge length
/// of the mapped boundary, as many as keep the cone mesh at most about as large as the part
/// (every layer but the innermost costs 3 tets per face), within [`MIN_LAYERS`] ..=
/// [`MAX_LAYERS`] (so at least 7 tets per boundary face, more than the part has when it is
/// thin). The innermost cone is homothetic to the plain cone; the smoothing of the map then
/// moves the inner layers' vertices.
pub(crate) fn default_layers(tets: usize, faces: usize) -> (usize, f64) {
    // A unit sphere cut into `faces` triangles has edges of about sqrt(16π/(√3·faces)).
    let f = faces.max(1) as f64;
    let h = (16.0 * std::f64::consts::PI / (3f64.sqrt() * f)).sqrt();
    let ratio = (1.0 / (1.0 + h)).clamp(0.5, 0.98);
    let cap = ((tets as f64 / f + 2.0) / 3.0).floor().max(1.0) as usize;
    (cap.clamp(MIN_LAYERS, MAX_LAYERS), ratio)
}

/// The cone over `triangles` (outward, over `positions`) from `apex` with layers at
/// `params` (last = 1). Vertices: 0 the apex, then for each layer `k` (outermost first) the
/// boundary vertices in increasing id. `None` when a tet is flat in the original space.
pub(crate) fn build(
    positions: &[Point],
    triangles: &[[u32; 3]],
    apex: &Point,
    params: &[f64],
) -> Option<Cone> {
    let mut bverts: Vec<u32> = triangles.iter().flatten().copied().collect();
    bverts.sort_unstable();
    bverts.dedup();
    let nb = bverts.len();
    let index = |v: u32| bverts.binary_search(&v).ok().map(|i| i as u32);
    let l = params.len();
    if l == 0 || params[l - 1] != 1.0 {
        return None;
    }
    // Layer k (0 = outermost, t = 1) of boundary vertex i: id 1 + k·nb + i.
    let id = |k: usize, i: u32| 1 + (k * nb) as u32 + i;
    let mut pos = Vec::with_capacity(1 + nb * l);
    let mut ball = Vec::with_capacity(1 + nb * l);
    pos.push(*apex);
    ball.push([0.0; 3]);
    for k in 0..l {
        let t = params[l - 1 - k];
        for &v in &bverts {
            let p = positions[v as usize];
            let d = [p[0] - apex[0], p[1] - apex[1], p[2] - apex[2]];
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if !(n > 0.0 && n.is_finite()) {
                return None;
            }
            let u = [d[0] / n, d[1] / n, d[2] / n];
            if k == 0 {
                pos.push(p);
                ball.push(u);
            } else {
                pos.push([apex[0] + t * d[0], apex[1] + t * d[1], apex[2] + t * d[2]]);
                ball.push([t * u[0], t * u[1], t * u[2]]);
            }
        }
    }
    let mut faces = Vec::with_capacity(triangles.len());
    let mut tets = Vec::with_capacity(triangles.len() * (3 * l - 2));
    let push = |t: [u32; 4], tets: &mut Vec<[u32; 4]>| -> Option<()> {
        let c = |i: usize| &pos[t[i] as usize];
        match orient3d(c(0), c(1), c(2), c(3)) {
            Sign::Positive => tets.push(t),
            Sign::Negative => tets.push([t[1], t[0], t[2], t[3]]),
            Sign::Zero => return None,
        }
        Some(())
    };
    for tri in triangles {
        // Sorted by id, for the conforming prism split.
        let mut s = [index(tri[0])?, index(tri[1])?, index(tri[2])?];
        faces.push(s.map(|i| id(0, i)));
        s.sort_unstable();
        let inner = l - 1;
        push(
            [0, id(inner, s[0]), id(inner, s[1]), id(inner, s[2])],
            &mut tets,
        )?;
        for k in (0..inner).rev() {
            // Prism between layer k + 1 (inner, x) and layer k (outer, y); the diagonal of
            // the quad over edge (i < j) joins x_i and y_j.
            let x = |i: usize| id(k + 1, s[i]);
            let y = |i: usize| id(k, s[i]);
            push([x(0), x(1), x(2), y(2)], &mut tets)?;
            push([x(0), x(1), y(1), y(2)], &mut tets)?;
            push([x(0), y(0), y(1), y(2)], &mut tets)?;
        }
    }
    Some(Cone {
        mesh: TetMesh {
            positions: pos,
            tets,
            labels: None,
        },
        ball,
        faces,
    })
}

/// Most passes of [`relax_sphere`].
const RELAX_PASSES: usize = 500;

/// Relax the sphere positions of a cone's outermost layer (ids `1..=nb`, faces `faces`) and
/// put every inner layer `k` on the rays again (`tₖ·s(v)`, `params` as in [`build`]).
///
/// Each vertex in turn (fixed order, passes until none moves) tries the normalized centroid
/// of its neighbours on the sphere, also ½, ¼ and ⅛ of the way; a move is kept when every
/// face around it keeps the origin strictly on its inner side (exact `orient3d` of the
/// rounded point) and the barrier `Σ 1/q` over those faces drops (`q` the scaled Jacobian of
/// the cone `(0, a, b, c)`). Why it is a map: the layered cone over any spherical triangulation whose cones are
/// all positive has all its tets positive (the same homothety argument as for the radial
/// projection); the caller checks the rounded ball exactly anyway. Cost: O(b) per pass,
/// at most [`RELAX_PASSES`] passes. Returns the number of vertices moved.
pub(crate) fn relax_sphere(
    ball: &mut [Point],
    faces: &[[u32; 3]],
    nb: usize,
    params: &[f64],
) -> usize {
    let o = [0.0; 3];
    // Faces oriented so that the cone (0, a, b, c) is positive.
    let mut oriented = Vec::with_capacity(faces.len());
    for f in faces {
        let p = |i: usize| &ball[f[i] as usize];
        match orient3d(&o, p(0), p(1), p(2)) {
            Sign::Positive => oriented.push(*f),
            Sign::Negative => oriented.push([f[1], f[0], f[2]]),
            Sign::Zero => return 0,
        }
    }
    let mut around = vec![Vec::new(); nb + 1];
    let mut nbrs = vec![Vec::new(); nb + 1];
    for (k, f) in oriented.iter().enumerate() {
        for j in 0..3 {
            let v = f[j] as usize;
            around[v].push(k);
            nbrs[v].push(f[(j + 1) % 3]);
            nbrs[v].push(f[(j + 2) % 3]);
        }
    }
    for n in &mut nbrs {
        n.sort_unstable();
        n.dedup();
    }
    let quality = |ball: &[Point], f: &[u32; 3], v: u32, p: &Point| {
        let q = |i: usize| if f[i] == v { p } else { &ball[f[i] as usize] };
        super::scaled_jacobian_of(&o, q(0), q(1), q(2))
    };
    let valid = |ball: &[Point], f: &[u32; 3], v: u32, p: &Point| {
        let q = |i: usize| if f[i] == v { p } else { &ball[f[i] as usize] };
        orient3d(&o, q(0), q(1), q(2)) == Sign::Positive
    };
    let normalize = |p: Point| {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        (n > 0.0 && n.is_finite()).then(|| [p[0] / n, p[1] / n, p[2] / n])
    };
    let mut moved = vec![false; nb + 1];
    for _ in 0..RELAX_PASSES {
        let mut any = false;
        for v in 1..=nb {
            if around[v].is_empty() {
                continue;
            }
            let x = ball[v];
            // The barrier Σ 1/q over the faces around v (lower is better).
            let worst = |p: &Point| {
                -around[v]
                    .iter()
                    .map(|&k| 1.0 / quality(ball, &oriented[k], v as u32, p))
                    .sum::<f64>()
            };
            let mut best = (worst(&x), x);
            let mut c = [0.0; 3];
            for &w in &nbrs[v] {
                for (ck, wk) in c.iter_mut().zip(&ball[w as usize]) {
                    *ck += wk;
                }
            }
            for s in [1.0, 0.5, 0.25, 0.125] {
                let Some(p) = normalize(std::array::from_fn(|k| {
                    x[k] + s * (c[k] - x[k] * nbrs[v].len() as f64) / nbrs[v].len() as f64
                })) else {
                    continue;
                };
                if !around[v]
                    .iter()
                    .all(|&k| valid(ball, &oriented[k], v as u32, &p))
                {
                    continue;
                }
                let q = worst(&p);
                if q > best.0 {
                    best = (q, p);
                }
            }
            if best.1 != x {
                ball[v] = best.1;
                moved[v] = true;
                any = true;
            }
        }
        if !any {
            break;
        }
    }
    let l = params.len();
    let layers = (ball.len() - 1) / nb.max(1);
    for k in 1..layers.min(l) {
        let t = params[l - 1 - k];
        for i in 1..=nb {
            let u = ball[i];
            ball[k * nb + i] = [t * u[0], t * u[1], t * u[2]];
        }
    }
    moved.iter().filter(|&&m| m).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxing_the_sphere_keeps_every_tet_positive_and_lowers_the_barrier() {
        // An icosphere stretched 10× along x.
        let crate::mesh::Surface {
            positions: p,
            triangles: t,
        } = crate::shapes::ellipsoid(2, [10.0, 1.0, 1.0]);
        let params = layer_params(3, 0.8);
        let cone = build(&p, &t, &[0.1, 0.0, 0.0], &params).unwrap();
        let nb = (cone.ball.len() - 1) / 3;
        let o = [0.0; 3];
        let barrier = |b: &[Point]| -> f64 {
            cone.faces
                .iter()
                .map(|f| {
                    let c = |i: usize| &b[f[i] as usize];
                    1.0 / crate::param::scaled_jacobian_of(&o, c(0), c(1), c(2)).abs()
                })
                .sum()
        };
        let mut ball = cone.ball.clone();
        let moved = relax_sphere(&mut ball, &cone.faces, nb, &params);
        assert!(moved > 0);
        assert!(
            barrier(&ball) < 0.5 * barrier(&cone.ball),
            "{} vs {}",
            barrier(&ball),
            barrier(&cone.ball)
        );
        for (v, q) in ball.iter().enumerate().skip(1).take(nb) {
            let r = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
            assert!((r - 1.0).abs() < 1e-12, "vertex {v} off the sphere");
        }
        for tet in &cone.mesh.tets {
            let c = |i: usize| &ball[tet[i] as usize];
            assert_eq!(orient3d(c(0), c(1), c(2), c(3)), Sign::Positive);
        }
    }
}
