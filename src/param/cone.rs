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
//! Cost: O(b·L) for `b` boundary faces and `L` layers, plus O(b·L) exact predicates.

use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh};

/// A cone mesh: original-space positions, ball positions, tets (vertex 0 is the apex).
pub(crate) struct Cone {
    pub mesh: TetMesh,
    pub ball: Vec<Point>,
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
    })
}
