//! Independent re-verification of a ball map from the part and the map alone.
//!
//! What it checks (trusting none of the numbers stored in the [`BallMap`]; the guard at
//! [`BallMap::guard_position`] if a fix moved it): the part is a
//! valid star part for the guard (same validation as [`super::ball_map`], exact star
//! certificate); the recorded edge bisections replay to exactly the stored tets, each split
//! valid (children positive in the original space, boundary halves still facing away from the
//! guard); then, on the replayed mesh and the stored ball coordinates, with exact
//! [`orient3d`]: every mapped tet positive, every mapped boundary triangle with the origin
//! strictly on its inner side, the guard at the origin, boundary vertices on the unit sphere
//! within [`super::SPHERE_TOLERANCE`], all vertices in the closed unit ball, and the mapped
//! boundary winding exactly once around the origin.
//!
//! Why this proves bijectivity onto the polyhedral ball `B'` bounded by the mapped boundary:
//! with every cone `(0, a, b, c)` over a mapped boundary face positive (the cone test), the
//! winding number of the mapped boundary about the origin is the number of those cones that
//! contain a generic ray, counted exactly (`winding`), and it must be 1. (For the maps
//! [`super::ball_map`] makes it is 1 by construction: the star certificate gives winding number 1
//! about `g`, scaling each vertex along its own ray keeps every cone positive, and smoothing
//! slides a sphere vertex only when its cones are positive before and after, so no face
//! crosses the origin along the straight move.) A PL map whose tets are all positively
//! oriented and whose boundary image has degree 1 covers every point of `B'` exactly once.
//!
//! Cost: O(n log n) for `n` tets (adjacency), O(n) exact predicates, O(k·d) for `k` splits,
//! O(b) predicates per ray of the winding count for `b` boundary faces (one ray but for
//! degenerate ones).

use super::repair::Refiner;
use super::{classify, prepare, BallMap, Construction, SPHERE_TOLERANCE};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh, TET_FACES};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Outcome of [`verify`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VerifyReport {
    /// Every check passed.
    pub ok: bool,
    pub vertices: usize,
    pub tets: usize,
    /// Mapped tets with negative / zero exact orientation.
    pub inverted: usize,
    pub flat: usize,
    /// Replayed tets that are not positive in the original space.
    pub original_nonpositive: usize,
    /// Boundary faces (original space) that do not have the guard strictly inside.
    pub star_violations: usize,
    /// Mapped boundary faces that do not have the origin strictly inside.
    pub cone_violations: usize,
    /// Largest `||F(v)| − 1|` over boundary vertices.
    pub sphere_error: f64,
    /// Largest `|F(v)|`.
    pub max_radius: f64,
    /// Vertices with `|F(v)| > 1 + tolerance`.
    pub outside_ball: usize,
    /// The guard vertex maps to exactly the origin.
    pub guard_at_origin: bool,
    /// The map was made with the guard moved (checked with the guard at its recorded
    /// position, which must be strictly inside the kernel and keep its tets positive).
    pub guard_moved: bool,
    /// Structural problems (invalid part, bad split list, stored tets differ, ...).
    pub problems: Vec<String>,
}

/// Re-verify `map` for `part`. Never panics on inconsistent data: problems are reported.
pub fn verify(part: &TetMesh, map: &BallMap) -> VerifyReport {
    if let Construction::Cone { layers, ratio } = map.construction {
        return verify_cone(part, map, layers, ratio);
    }
    let mut rep = VerifyReport::default();
    let g = map.guard_vertex as usize;
    if g >= part.positions.len() {
        rep.problems.push(format!(
            "guard vertex {g} is out of range ({} vertices)",
            part.positions.len()
        ));
        return rep;
    }
    // A map made after moving the guard (Fix::MoveGuard) is checked on the part with the
    // guard at the recorded position — which must itself pass every check below.
    let moved;
    let part = if map.guard_position != part.positions[g] {
        rep.guard_moved = true;
        let mut m = part.clone();
        m.positions[g] = map.guard_position;
        moved = m;
        &moved
    } else {
        part
    };
    let prep = match prepare(part, map.guard_vertex) {
        Ok(p) => p,
        Err(e) => {
            rep.problems.push(e.to_string());
            return rep;
        }
    };
    let mut mesh = Refiner::new(part, &prep.boundary_faces, prep.is_boundary.clone());
    mesh.build_vertex_tets();
    for (k, &[a, b]) in map.splits.iter().enumerate() {
        let n = mesh.orig.len() as u32;
        if a >= n || b >= n || a == b {
            rep.problems.push(format!(
                "split {k}: edge ({a}, {b}) is not an edge of the mesh"
            ));
            return rep;
        }
        if !mesh.split_is_valid(a, b, Some(&prep.pole)) {
            rep.problems.push(format!(
                "split {k}: bisecting edge ({a}, {b}) is not valid (no such edge, a child not positive, or a boundary half facing the guard)"
            ));
            return rep;
        }
        mesh.split(a, b);
    }
    rep.vertices = mesh.orig.len();
    rep.tets = mesh.tets.len();
    if map.positions.len() != mesh.orig.len() {
        rep.problems.push(format!(
            "the map has {} positions but the (refined) part has {} vertices",
            map.positions.len(),
            mesh.orig.len()
        ));
        return rep;
    }
    if map.tets != mesh.tets {
        rep.problems
            .push("the stored tets differ from the replayed refinement of the part".into());
    }
    if map.parent != mesh.parent {
        rep.problems
            .push("the stored parent tets differ from the replayed refinement".into());
    }
    if let Some(v) = map
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        rep.problems
            .push(format!("ball position of vertex {v} is not finite"));
        return rep;
    }
    let pos = &map.positions;
    rep.original_nonpositive = mesh
        .tets
        .par_iter()
        .filter(|t| {
            let p = |i: usize| &mesh.orig[t[i] as usize];
            orient3d(p(0), p(1), p(2), p(3)) != Sign::Positive
        })
        .count();
    let (inv, flat, _) = classify(pos, &mesh.tets);
    rep.inverted = inv;
    rep.flat = flat;
    let origin = [0.0; 3];
    let faces: Vec<[u32; 3]> = mesh
        .tets
        .iter()
        .zip(&mesh.bflags)
        .flat_map(|(t, &f)| {
            (0..4).filter(move |i| f & (1 << i) != 0).map(move |i| {
                let l = TET_FACES[i];
                [t[l[0]], t[l[1]], t[l[2]]]
            })
        })
        .collect();
    rep.star_violations = faces
        .par_iter()
        .filter(|f| {
            let p = |i: usize| &mesh.orig[f[i] as usize];
            orient3d(p(0), p(1), p(2), &prep.pole) != Sign::Negative
        })
        .count();
    rep.cone_violations = faces
        .par_iter()
        .filter(|f| {
            let p = |i: usize| &pos[f[i] as usize];
            orient3d(p(0), p(1), p(2), &origin) != Sign::Negative
        })
        .count();
    if rep.cone_violations == 0 {
        match winding(pos, &faces) {
            Some(1) => {}
            Some(k) => rep.problems.push(format!(
                "the mapped boundary winds {k} times around the origin (not once)"
            )),
            None => rep
                .problems
                .push("the winding number of the mapped boundary is undecided".into()),
        }
    }
    for (v, p) in pos.iter().enumerate() {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        rep.max_radius = rep.max_radius.max(r);
        if r > 1.0 + SPHERE_TOLERANCE {
            rep.outside_ball += 1;
        }
        if mesh.is_boundary[v] {
            rep.sphere_error = rep.sphere_error.max((r - 1.0).abs());
        }
    }
    rep.guard_at_origin = pos[map.guard_vertex as usize] == origin;
    rep.ok = rep.problems.is_empty()
        && rep.inverted == 0
        && rep.flat == 0
        && rep.original_nonpositive == 0
        && rep.star_violations == 0
        && rep.cone_violations == 0
        && rep.outside_ball == 0
        && rep.sphere_error <= SPHERE_TOLERANCE
        && rep.guard_at_origin;
    rep
}

/// Largest number of rays tried by [`winding`] before it gives up.
const WINDING_RAYS: usize = 64;

/// The winding number of the closed triangle surface `faces` over `pos` about the origin,
/// when every face has the origin strictly on its inner side (the cone test): then it is the
/// number of faces whose cone from the origin contains a ray, decided exactly (three
/// `orient3d` per face). The ray goes through the corner sum of a face; a ray on the plane of a
/// cone's side is skipped for the next face's. `None` when every ray tried was such.
fn winding(pos: &[Point], faces: &[[u32; 3]]) -> Option<usize> {
    let origin = [0.0; 3];
    'rays: for f in faces.iter().take(WINDING_RAYS) {
        let q: Point = std::array::from_fn(|k| f.iter().map(|&v| pos[v as usize][k]).sum::<f64>());
        if !q.iter().all(|x| x.is_finite()) || q == origin {
            continue;
        }
        let mut count = 0;
        for g in faces {
            let [a, b, c] = g.map(|v| &pos[v as usize]);
            let s = [
                orient3d(&origin, a, b, &q),
                orient3d(&origin, b, c, &q),
                orient3d(&origin, c, a, &q),
            ];
            if s.contains(&Sign::Negative) {
                continue;
            }
            if s.contains(&Sign::Zero) {
                continue 'rays;
            }
            count += 1;
        }
        return Some(count);
    }
    None
}

/// A cone map ([`Construction::Cone`]): the apex strictly inside every boundary face of the
/// part, the stored mesh exactly the cone rebuilt from the part's boundary, then every check
/// of [`verify_meshes`] on that mesh and the stored ball coordinates.
fn verify_cone(part: &TetMesh, map: &BallMap, layers: usize, ratio: f64) -> VerifyReport {
    let mut rep = VerifyReport::default();
    let prep = match super::validate_part(part, map.guard_vertex) {
        Ok(p) => p,
        Err(e) => {
            rep.problems.push(e.to_string());
            return rep;
        }
    };
    let apex = map.guard_position;
    rep.guard_moved = apex != part.positions[map.guard_vertex as usize];
    if !crate::kernel::strictly_inside(&part.positions, &prep.boundary_triangles, &apex) {
        rep.problems
            .push("the cone apex is not strictly inside every boundary face of the part".into());
        return rep;
    }
    if !((1..=1000).contains(&layers) && ratio > 0.0 && ratio < 1.0) {
        rep.problems
            .push(format!("invalid cone layers {layers} / ratio {ratio}"));
        return rep;
    }
    let params = super::cone::layer_params(layers, ratio);
    let Some(cone) = super::cone::build(&part.positions, &prep.boundary_triangles, &apex, &params)
    else {
        rep.problems
            .push("the cone over the part's boundary has a flat tet".into());
        return rep;
    };
    if cone.mesh.tets != map.tets || cone.mesh.positions != map.mesh_positions {
        rep.problems
            .push("the stored mesh is not the cone over the part's boundary".into());
    }
    let mut r = verify_meshes(&cone.mesh, &map.positions, 0);
    r.guard_moved = rep.guard_moved;
    r.problems.extend(rep.problems);
    r.ok &= r.problems.is_empty();
    r
}

/// Whether two tet meshes have the same boundary triangles (same coordinates, same
/// orientation, any order and any rotation of each triangle): then a mesh that passes
/// [`verify_meshes`] covers exactly the solid of the other. `Err` names the first
/// difference.
pub fn same_boundary(a: &TetMesh, b: &TetMesh) -> std::result::Result<(), String> {
    fn key(m: &TetMesh) -> std::result::Result<Vec<[[u64; 3]; 3]>, String> {
        crate::mesh::validate::check_tet_indices(m).map_err(|e| e.to_string())?;
        let adj = m.adjacency().map_err(|e| e.to_string())?;
        let mut v: Vec<[[u64; 3]; 3]> = adj
            .boundary_faces
            .iter()
            .map(|&(t, i)| {
                let f = m.face(t as usize, i as usize);
                let p = f.map(|v| m.positions[v as usize].map(f64::to_bits));
                // The rotation starting at the smallest corner.
                let k = (0..3).min_by_key(|&k| p[k]).unwrap_or(0);
                [p[k], p[(k + 1) % 3], p[(k + 2) % 3]]
            })
            .collect();
        v.sort_unstable();
        Ok(v)
    }
    let (ka, kb) = (key(a)?, key(b)?);
    if ka.len() != kb.len() {
        return Err(format!(
            "{} boundary triangles instead of {}",
            kb.len(),
            ka.len()
        ));
    }
    match ka.iter().zip(&kb).position(|(x, y)| x != y) {
        None => Ok(()),
        Some(_) => Err("the boundary triangles differ".into()),
    }
}

/// Re-verify a ball map given only as files: the part's (already refined) mesh in original
/// coordinates, the ball coordinates of its vertices (same order), and the guard's vertex
/// id. Nothing computed earlier is trusted: this is [`verify`] on a map with no recorded
/// refinement, so every check is made from the two meshes alone.
pub fn verify_meshes(part: &TetMesh, ball: &[Point], guard_vertex: u32) -> VerifyReport {
    let guard_position = part
        .positions
        .get(guard_vertex as usize)
        .copied()
        .unwrap_or([f64::NAN; 3]);
    let map = BallMap {
        method: super::Method::Mfs,
        guard_vertex,
        guard_position,
        positions: ball.to_vec(),
        splits: Vec::new(),
        tets: part.tets.clone(),
        parent: (0..part.tets.len() as u32).collect(),
        residuals: None,
        initial_inverted: 0,
        initial_flat: 0,
        inverted: 0,
        flat: 0,
        bad_tets: Vec::new(),
        w_out_of_range: 0,
        nonmonotone_vertices: 0,
        sphere_error: 0.0,
        max_radius: 0.0,
        volume_ratio: Default::default(),
        scaled_jacobian: Default::default(),
        sources: 0,
        offset: 0.0,
        fixes: Vec::new(),
        seconds: 0.0,
        field: None,
        success: false,
        construction: Default::default(),
        mesh_positions: Vec::new(),
        distortion: Default::default(),
    };
    verify(part, &map)
}

#[cfg(test)]
mod tests {
    use super::winding;

    /// A tetrahedron's outward faces around the origin, once and twice over.
    #[test]
    fn winding_counts_the_turns_around_the_origin() {
        let pos = [
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, -1.0, 1.0],
            [-1.0, 1.0, -1.0],
        ];
        // Positive tet (0, 1, 2, 3); its outward faces in `TET_FACES` order.
        let faces: Vec<[u32; 3]> = crate::mesh::TET_FACES
            .iter()
            .map(|l| l.map(|k| k as u32))
            .collect();
        let c = |f: &[u32; 3]| f.map(|v| &pos[v as usize]);
        let o = [0.0; 3];
        assert!(faces.iter().all(|f| {
            let [a, b, d] = c(f);
            crate::geometry::predicates::orient3d(a, b, d, &o)
                == crate::geometry::predicates::Sign::Negative
        }));
        assert_eq!(winding(&pos, &faces), Some(1));
        let twice: Vec<[u32; 3]> = faces.iter().chain(&faces).copied().collect();
        assert_eq!(winding(&pos, &twice), Some(2));
    }
}
