//! Structured tet meshes for tests and benchmarks of the ball map.
//!
//! What it builds: a Kuhn grid ([`kuhn_grid`]: cubes split into the six tets around their
//! main diagonal — a conforming, positively oriented mesh) restricted to the cells a
//! predicate keeps, optionally deformed by a point map (orientation re-checked exactly).
//! Shapes: [`cube`], [`ball`], [`l_block`], [`plus_block`], [`star_blob`]; each returns the mesh
//! and the id of a guard vertex strictly inside its kernel.
//!
//! Cost: O(cells) time and memory.

use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh};
use crate::shapes::kuhn_grid;

/// Apply `f` to every vertex; fails (naming the tet) if a tet is no longer positive.
pub fn deform(mesh: &TetMesh, f: impl Fn(&Point) -> Point) -> Result<TetMesh> {
    let positions: Vec<Point> = mesh.positions.iter().map(f).collect();
    let out = TetMesh {
        positions,
        tets: mesh.tets.clone(),
        labels: mesh.labels.clone(),
    };
    for t in 0..out.tets.len() {
        let c = out.corners(t);
        if orient3d(c[0], c[1], c[2], c[3]) != Sign::Positive {
            return Err(Error::invalid(
                "deformed grid",
                format!("tet {t} is not positive after deformation"),
            ));
        }
    }
    Ok(out)
}

/// Id of the vertex at exactly `p`.
pub fn vertex_at(mesh: &TetMesh, p: &Point) -> Option<u32> {
    mesh.positions.iter().position(|q| q == p).map(|i| i as u32)
}

fn with_guard(mesh: TetMesh, g: Point) -> Result<(TetMesh, u32)> {
    let id = vertex_at(&mesh, &g)
        .ok_or_else(|| Error::invalid("grid", format!("no vertex at guard position {g:?}")))?;
    Ok((mesh, id))
}

/// The cube `[−1, 1]³` with `n` cells per side (`n` even), guard at the centre.
pub fn cube(n: usize) -> Result<(TetMesh, u32)> {
    let n = n.max(2) & !1;
    with_guard(kuhn_grid([n; 3], [-1.0; 3], [1.0; 3], |_| true), [0.0; 3])
}

/// A unit ball: the cube grid pushed radially onto the ball (`p ↦ p·|p|∞/|p|₂`), guard at
/// the centre. Boundary vertices lie on the unit sphere (to rounding).
pub fn ball(n: usize) -> Result<(TetMesh, u32)> {
    let (c, g) = cube(n)?;
    let m = deform(&c, |p| {
        let l2 = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if l2 == 0.0 {
            return *p;
        }
        let linf = p[0].abs().max(p[1].abs()).max(p[2].abs());
        let f = linf / l2;
        [p[0] * f, p[1] * f, p[2] * f]
    })?;
    Ok((m, g))
}

/// A star-shaped blob: the [`cube`] scaled along each ray by
/// `1 + amplitude·r²·sin(3x)·cos(2y)·cos(z)` of the ray direction `(x, y, z)` at distance `r`
/// from the centre (the `r²` keeps the deformation smooth at the centre).
pub fn star_blob(n: usize, amplitude: f64) -> Result<(TetMesh, u32)> {
    let (b, g) = cube(n)?;
    let m = deform(&b, |p| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        if l == 0.0 {
            return *p;
        }
        let u = [p[0] / l, p[1] / l, p[2] / l];
        let f = 1.0 + amplitude * l * l * (3.0 * u[0]).sin() * (2.0 * u[1]).cos() * u[2].cos();
        [p[0] * f, p[1] * f, p[2] * f]
    })?;
    Ok((m, g))
}

/// An L-shaped block `[0,2]×[0,2]×[0,1] ∖ [1,2]×[1,2]×[0,1]` with `n` cells per unit length
/// (`n` even); guard at `(½, ½, ½)` (the kernel is the unit cube at the corner).
pub fn l_block(n: usize) -> Result<(TetMesh, u32)> {
    let n = n.max(2) & !1;
    let m = kuhn_grid([2 * n, 2 * n, n], [0.0; 3], [2.0, 2.0, 1.0], |c| {
        !(c[0] > 1.0 && c[1] > 1.0)
    });
    with_guard(m, [0.5; 3])
}

/// A 3D plus: three orthogonal bars `[−1,1]` long and `⅔` thick through the origin, with
/// `3n` cells over `[−1, 1]`; guard at the origin.
pub fn plus_block(n: usize) -> Result<(TetMesh, u32)> {
    let n = n.max(2) & !1;
    let a = 1.0 / 3.0;
    let m = kuhn_grid([3 * n; 3], [-1.0; 3], [1.0; 3], |c| {
        let inside = |x: f64| x.abs() < a;
        (inside(c[1]) && inside(c[2]))
            || (inside(c[0]) && inside(c[2]))
            || (inside(c[0]) && inside(c[1]))
    });
    with_guard(m, [0.0; 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_conforming_positive_and_has_expected_volume() {
        let (m, _) = cube(4).unwrap();
        assert_eq!(m.tets.len(), 6 * 64);
        assert_eq!(m.positions.len(), 125);
        assert!((m.volume() - 8.0).abs() < 1e-12);
        let adj = m.adjacency().unwrap();
        // 6 faces × 16 squares × 2 triangles.
        assert_eq!(adj.boundary_faces.len(), 192);
        let (l, g) = l_block(2).unwrap();
        assert!((l.volume() - 3.0).abs() < 1e-12);
        assert_eq!(l.positions[g as usize], [0.5; 3]);
        let (p, _) = plus_block(2).unwrap();
        // Volume: 3 bars of 2×⅔×⅔ minus 2 overlaps of the central (⅔)³ cube.
        let expected = 3.0 * 2.0 * (4.0 / 9.0) - 2.0 * (8.0 / 27.0);
        assert!((p.volume() - expected).abs() < 1e-12);
    }
}
