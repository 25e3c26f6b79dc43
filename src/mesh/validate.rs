//! Validation of surfaces and tet meshes: every property the pipeline relies on is checked
//! here, exactly, with an error that names the element at fault.
//!
//! [`surface`] checks, in this order (the first failing check is the error; later facts that
//! are already known are added to its message):
//! 1. finite coordinates, triangle indices in range, no triangle repeating a vertex;
//! 2. closed: every undirected edge in at least two triangles — otherwise "surface is not
//!    closed: H holes (B boundary edges)", where holes are the connected components of the
//!    boundary-edge graph;
//! 3. edge-manifold (no edge in more than two triangles) and consistently oriented (each edge
//!    used once in each direction);
//! 4. vertex-manifold: the triangles around each vertex form a single fan;
//! 5. no exactly degenerate triangle (collinear corners, exact predicate);
//! 6. no self-intersection: an exact triangle–triangle test ([`crate::geometry::tritri`])
//!    over BVH-candidate pairs, in parallel; pairs sharing a vertex or an edge may meet only
//!    there. The reported pair is the lexicographically smallest `(i, j)`, whatever the
//!    thread count;
//! 7. orientation, exactly, per shell (connected component): the winding number of points
//!    next to a vertex, just in front of and just behind one of its triangles, is computed
//!    by exact ray casting ([`crate::geometry::tritri::segment_crossing`], degenerate rays
//!    are retried in other directions). The two points differ in winding by one; the non-zero
//!    winding is +1 for an outward shell and −1 for an inward one. No volume, no tolerance.
//!
//! **Several shells.** The nesting depth of each shell (how many other shells enclose it) is
//! decided by the same exact ray casting from one of its vertices. Shells at even depth are
//! solids and must face outward; shells at odd depth bound cavities and must face inward
//! (into the cavity). So disjoint solids in one file are accepted as separate components, a
//! solid with a cavity is accepted (and [`crate::tetrahedralize::tetrahedralize`] meshes it
//! with the cavity left empty), and a solid inside a cavity is accepted too. If *every*
//! shell is oriented against its role the file is inside-out: all triangles are flipped and a
//! warning is returned ([`Options::fix_orientation`]); if only some are, it is an error
//! naming the first such shell.
//!
//! [`tet_mesh`] checks finite coordinates, indices in range, tets with four distinct
//! vertices, exact positive orientation (all negative: flipped with a warning; mixed: error
//! naming the first tet of the minority sign; zero volume: error naming the tet), conformity
//! (each face in at most two tets, and two tets sharing a face on opposite sides of it), and
//! a boundary that is a closed, edge- and vertex-manifold, consistently oriented surface
//! without self-intersection. Unused vertices are reported as a warning.
//!
//! Warnings are returned in the reports, never printed.
//!
//! Cost: O(n log n) for the combinatorial checks (sorting half-edges / face keys),
//! O(n log n + k) for the self-intersection test (BVH build, k candidate pairs, parallel),
//! O(s · n) worst case for orientation and nesting with s shells (one ray per shell and per
//! bounding-box-nested pair of shells, BVH-pruned), O(n) memory.

use super::{Surface, TetMesh, NONE};
use crate::error::{Error, Result};
use crate::geometry::bvh::Bvh;
use crate::geometry::predicates::{collinear, orient3d, Sign};
use crate::geometry::tritri::{mesh_triangles_intersect, segment_crossing};
use crate::math::Aabb;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

/// Options of [`surface_with`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Options {
    /// Run the exact self-intersection test (default `true`). Without it, orientation and
    /// nesting are still decided but are only meaningful for an embedded surface.
    pub self_intersection: bool,
    /// Flip an inside-out surface (every shell oriented against its role) with a warning
    /// (default `true`); with `false` that is an error.
    pub fix_orientation: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            self_intersection: true,
            fix_orientation: true,
        }
    }
}

/// Facts about one shell (connected component) of a valid surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShellReport {
    /// Smallest triangle index in the shell (identifies it).
    pub first_triangle: u32,
    pub triangles: usize,
    pub vertices: usize,
    pub genus: u32,
    /// Signed enclosed volume (after any flip): positive for a solid, negative for a cavity.
    /// Floating point, for reporting only.
    pub volume: f64,
    pub bbox: Aabb,
    /// Number of other shells that enclose this one.
    pub depth: u32,
    /// Odd depth: the shell bounds a cavity (faces inward).
    pub cavity: bool,
}

/// Facts about a valid surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceReport {
    pub vertices: usize,
    pub used_vertices: usize,
    pub unused_vertices: usize,
    pub triangles: usize,
    pub edges: usize,
    /// Shells in order of their smallest triangle index.
    pub shells: Vec<ShellReport>,
    /// Shells that bound solid material from outside (even depth).
    pub solids: usize,
    /// Shells that bound cavities (odd depth).
    pub cavities: usize,
    /// Sum of the shells' genera.
    pub genus: u32,
    /// Enclosed volume (floating point; solids minus cavities).
    pub volume: f64,
    pub area: f64,
    pub bbox: Aabb,
    /// Whether every triangle was flipped because the surface was inside-out.
    pub flipped: bool,
    pub warnings: Vec<String>,
}

/// Facts about a valid tet mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TetReport {
    pub vertices: usize,
    pub tets: usize,
    pub used_vertices: usize,
    pub unused_vertices: usize,
    pub boundary_vertices: usize,
    pub interior_vertices: usize,
    pub boundary_triangles: usize,
    /// Connected components of the boundary surface.
    pub boundary_shells: usize,
    /// Genus of each boundary shell, in order of their first boundary face.
    pub boundary_genus: Vec<u32>,
    /// Sum of signed tet volumes (floating point).
    pub volume: f64,
    pub bbox: Aabb,
    /// Whether every tet was reoriented because all were negative.
    pub flipped: bool,
    pub warnings: Vec<String>,
}

/// Options of [`tet_mesh_with`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TetOptions {
    /// Test the boundary surface for self-intersection (default `true`).
    pub boundary_self_intersection: bool,
}

impl Default for TetOptions {
    fn default() -> Self {
        TetOptions {
            boundary_self_intersection: true,
        }
    }
}

const SURFACE: &str = "surface";
const TETS: &str = "tet mesh";

/// Validate a surface with default [`Options`]; an inside-out surface is flipped in place.
pub fn surface(s: &mut Surface) -> Result<SurfaceReport> {
    surface_with(s, &Options::default())
}

/// Validate a surface (see the module doc); an inside-out surface is flipped in place when
/// `options.fix_orientation` holds.
pub fn surface_with(s: &mut Surface, options: &Options) -> Result<SurfaceReport> {
    if s.triangles.is_empty() {
        return Err(Error::invalid(SURFACE, "it has no triangles"));
    }
    check_finite(&s.positions, SURFACE)?;
    check_surface_indices(s)?;
    for (f, t) in s.triangles.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(Error::invalid(
                SURFACE,
                format!(
                    "triangle {f} ({}, {}, {}) repeats a vertex: it is degenerate",
                    t[0], t[1], t[2]
                ),
            ));
        }
    }
    let ident = |v: u32| v;
    let edges = check_edges(&s.triangles, &ident, SURFACE, "surface")?;
    // A non-manifold vertex is reported after the self-intersection test, which names a
    // more useful culprit when the surface also crosses itself.
    let fan_problem = vertex_fan_problem(&s.triangles, s.positions.len(), &ident);
    if let Some(f) = s
        .triangles
        .par_iter()
        .position_first(|t| collinear(s.tri(t)[0], s.tri(t)[1], s.tri(t)[2]))
    {
        let t = s.triangles[f];
        return Err(Error::invalid(
            SURFACE,
            format!(
                "triangle {f} ({}, {}, {}) is degenerate: its corners are collinear",
                t[0], t[1], t[2]
            ),
        ));
    }
    let mut warnings = Vec::new();
    let used = used_vertices(s.positions.len(), s.triangles.iter().flatten().copied());
    let used_count = used.iter().filter(|&&u| u).count();
    let unused = s.positions.len() - used_count;
    if unused > 0 {
        let first = used.iter().position(|&u| !u).unwrap_or(0);
        warnings.push(format!(
            "{unused} vertices are not used by any triangle (first: vertex {first})"
        ));
    }
    let bvh = if options.self_intersection {
        let bvh = triangle_bvh(&s.positions, &s.triangles);
        if let Some((i, j)) = first_self_intersection(&s.positions, &s.triangles, &bvh) {
            let (a, b) = (s.triangles[i as usize], s.triangles[j as usize]);
            let also = fan_problem
                .as_ref()
                .map(|m| format!("; also {m}"))
                .unwrap_or_default();
            return Err(Error::invalid(
                SURFACE,
                format!(
                    "surface intersects itself: triangles {i} ({}, {}, {}) and {j} ({}, {}, {}) \
                     intersect{}{also}",
                    a[0],
                    a[1],
                    a[2],
                    b[0],
                    b[1],
                    b[2],
                    shared_note(a, b)
                ),
            ));
        }
        bvh
    } else {
        triangle_bvh(&s.positions, &s.triangles)
    };
    if let Some(m) = fan_problem {
        return Err(Error::invalid(SURFACE, m));
    }

    // Shells, orientation and nesting.
    let (shell_of, n_shells) = shells(&s.triangles, s.positions.len());
    let mut shell_tris: Vec<Vec<u32>> = vec![Vec::new(); n_shells];
    for (f, &sh) in shell_of.iter().enumerate() {
        shell_tris[sh as usize].push(f as u32);
    }
    let shell_boxes: Vec<Aabb> = shell_tris
        .iter()
        .map(|tris| {
            let mut b = Aabb::EMPTY;
            for &f in tris {
                for p in s.tri(&s.triangles[f as usize]) {
                    b.grow(p);
                }
            }
            b
        })
        .collect();
    let ctx = RayContext {
        positions: &s.positions,
        triangles: &s.triangles,
        shell_of: &shell_of,
        bvh: &bvh,
    };
    let orientation: Vec<i32> = (0..n_shells)
        .into_par_iter()
        .map(|sh| shell_orientation(&ctx, sh as u32, &shell_tris[sh], &shell_boxes[sh]))
        .collect::<Result<Vec<i32>>>()?;
    let depth = nesting_depths(&ctx, &shell_tris, &shell_boxes)?;
    let wrong: Vec<usize> = (0..n_shells)
        .filter(|&sh| (orientation[sh] > 0) != (depth[sh] % 2 == 0))
        .collect();
    let mut flipped = false;
    if !wrong.is_empty() {
        if wrong.len() == n_shells && options.fix_orientation {
            s.flip();
            flipped = true;
            warnings.push(if n_shells == 1 {
                "surface is inside-out (its triangles face inward, negative volume): flipped \
                 every triangle"
                    .to_string()
            } else {
                format!(
                    "surface is inside-out (all {n_shells} shells face against their role): \
                     flipped every triangle"
                )
            });
        } else if wrong.len() == n_shells {
            return Err(Error::invalid(
                SURFACE,
                "surface is inside-out: its triangles face inward (negative volume)",
            ));
        } else {
            let sh = wrong[0];
            let role = if depth[sh] % 2 == 0 {
                "a solid's outer boundary, so it must face outward, but it faces inward"
            } else {
                "the boundary of a cavity, so it must face into the cavity, but it faces outward"
            };
            return Err(Error::invalid(
                SURFACE,
                format!(
                    "shell containing triangle {} ({} triangles, nested in {} other shells) is \
                     {role}; {} of {n_shells} shells are oriented against their role",
                    shell_tris[sh][0],
                    shell_tris[sh].len(),
                    depth[sh],
                    wrong.len()
                ),
            ));
        }
    }

    // Facts.
    let mut shell_vertices = vec![0usize; n_shells];
    let mut seen = vec![false; s.positions.len()];
    for (f, t) in s.triangles.iter().enumerate() {
        for &v in t {
            if !seen[v as usize] {
                seen[v as usize] = true;
                shell_vertices[shell_of[f] as usize] += 1;
            }
        }
    }
    let mut shell_reports = Vec::with_capacity(n_shells);
    let mut genus_total = 0u32;
    for sh in 0..n_shells {
        let tris = &shell_tris[sh];
        let nv = shell_vertices[sh] as i64;
        let nf = tris.len() as i64;
        let chi = nv - 3 * nf / 2 + nf;
        let genus = genus_of(chi, tris[0])?;
        genus_total += genus;
        let o = shell_boxes[sh].center();
        let terms: Vec<f64> = tris
            .iter()
            .map(|&f| {
                let [a, b, c] = s.tri(&s.triangles[f as usize]);
                super::tet_volume(&o, a, b, c)
            })
            .collect();
        shell_reports.push(ShellReport {
            first_triangle: tris[0],
            triangles: tris.len(),
            vertices: nv as usize,
            genus,
            volume: super::pairwise_sum(&terms),
            bbox: shell_boxes[sh],
            depth: depth[sh],
            cavity: depth[sh] % 2 == 1,
        });
    }
    let cavities = shell_reports.iter().filter(|r| r.cavity).count();
    Ok(SurfaceReport {
        vertices: s.positions.len(),
        used_vertices: used_count,
        unused_vertices: unused,
        triangles: s.triangles.len(),
        edges,
        solids: n_shells - cavities,
        cavities,
        shells: shell_reports,
        genus: genus_total,
        volume: s.signed_volume(),
        area: s.area(),
        bbox: s.bbox(),
        flipped,
        warnings,
    })
}

/// Validate a tet mesh with default [`TetOptions`]; an all-negative mesh is reoriented in
/// place.
pub fn tet_mesh(m: &mut TetMesh) -> Result<TetReport> {
    tet_mesh_with(m, &TetOptions::default())
}

/// Validate a tet mesh (see the module doc).
pub fn tet_mesh_with(m: &mut TetMesh, options: &TetOptions) -> Result<TetReport> {
    if m.tets.is_empty() {
        return Err(Error::invalid(TETS, "it has no tets"));
    }
    check_finite(&m.positions, TETS)?;
    check_tet_indices(m)?;
    if let Some(labels) = &m.labels {
        if labels.len() != m.tets.len() {
            return Err(Error::invalid(
                TETS,
                format!("{} labels for {} tets", labels.len(), m.tets.len()),
            ));
        }
    }
    for (t, tet) in m.tets.iter().enumerate() {
        for i in 0..4 {
            for j in i + 1..4 {
                if tet[i] == tet[j] {
                    return Err(Error::invalid(
                        TETS,
                        format!(
                            "tet {t} ({}, {}, {}, {}) repeats vertex {}: it is degenerate",
                            tet[0], tet[1], tet[2], tet[3], tet[i]
                        ),
                    ));
                }
            }
        }
    }
    // Orientation.
    let signs: Vec<Sign> = (0..m.tets.len())
        .into_par_iter()
        .map(|t| {
            let c = m.corners(t);
            orient3d(c[0], c[1], c[2], c[3])
        })
        .collect();
    if let Some(t) = signs.iter().position(|&s| s == Sign::Zero) {
        let v = m.tets[t];
        return Err(Error::invalid(
            TETS,
            format!(
                "tet {t} ({}, {}, {}, {}) is flat: its four corners are coplanar (zero volume)",
                v[0], v[1], v[2], v[3]
            ),
        ));
    }
    let negative = signs.iter().filter(|&&s| s == Sign::Negative).count();
    let mut warnings = Vec::new();
    let mut flipped = false;
    if negative == m.tets.len() {
        for t in &mut m.tets {
            t.swap(2, 3);
        }
        flipped = true;
        warnings.push(
            "every tet was negatively oriented: swapped two vertices of each tet".to_string(),
        );
    } else if negative > 0 {
        let minority = if 2 * negative <= m.tets.len() {
            Sign::Negative
        } else {
            Sign::Positive
        };
        let t = signs.iter().position(|&s| s == minority).unwrap_or(0);
        let v = m.tets[t];
        return Err(Error::invalid(
            TETS,
            format!(
                "tets are not consistently oriented: {negative} of {} are negative; tet {t} \
                 ({}, {}, {}, {}) is {}",
                m.tets.len(),
                v[0],
                v[1],
                v[2],
                v[3],
                if minority == Sign::Negative {
                    "negative"
                } else {
                    "positive"
                }
            ),
        ));
    }
    // Conformity.
    let adjacency = m.adjacency()?;
    for t in 0..m.tets.len() {
        for i in 0..4 {
            let n = adjacency.neighbors[t][i];
            if n == NONE || (n as usize) < t {
                continue;
            }
            let f = m.face(t, i);
            let key = sorted3(f);
            let j = (0..4)
                .find(|&j| sorted3(m.face(n as usize, j)) == key)
                .unwrap_or(0);
            if canonical3(m.face(n as usize, j)) == canonical3(f) {
                return Err(Error::invalid(
                    TETS,
                    format!(
                        "tets {t} and {n} overlap: both lie on the same side of their shared \
                         face ({}, {}, {})",
                        f[0], f[1], f[2]
                    ),
                ));
            }
        }
    }
    // Boundary.
    let b = m.boundary(&adjacency);
    let to_mesh = |v: u32| b.to_mesh.get(v as usize).copied().unwrap_or(v);
    let what = "tet mesh boundary";
    check_edges(&b.surface.triangles, &to_mesh, TETS, what)?;
    if let Some(m) = vertex_fan_problem(&b.surface.triangles, b.surface.positions.len(), &to_mesh) {
        return Err(Error::invalid(TETS, format!("boundary {m}")));
    }
    if options.boundary_self_intersection {
        let bvh = triangle_bvh(&b.surface.positions, &b.surface.triangles);
        if let Some((i, j)) =
            first_self_intersection(&b.surface.positions, &b.surface.triangles, &bvh)
        {
            let fi = b.faces[i as usize];
            let fj = b.faces[j as usize];
            let (x, y) = (
                m.face(fi.0 as usize, fi.1 as usize),
                m.face(fj.0 as usize, fj.1 as usize),
            );
            return Err(Error::invalid(
                TETS,
                format!(
                    "boundary intersects itself: face ({}, {}, {}) of tet {} and face ({}, {}, \
                     {}) of tet {} intersect",
                    x[0], x[1], x[2], fi.0, y[0], y[1], y[2], fj.0
                ),
            ));
        }
    }
    let (shell_of, n_shells) = shells(&b.surface.triangles, b.surface.positions.len());
    let mut boundary_genus = Vec::with_capacity(n_shells);
    let mut first = vec![NONE; n_shells];
    let mut nf = vec![0i64; n_shells];
    let mut vseen = vec![NONE; b.surface.positions.len()];
    let mut nv = vec![0i64; n_shells];
    for (f, &sh) in shell_of.iter().enumerate() {
        if first[sh as usize] == NONE {
            first[sh as usize] = f as u32;
        }
        nf[sh as usize] += 1;
        for &v in &b.surface.triangles[f] {
            if vseen[v as usize] == NONE {
                vseen[v as usize] = sh;
                nv[sh as usize] += 1;
            }
        }
    }
    for sh in 0..n_shells {
        let chi = nv[sh] - 3 * nf[sh] / 2 + nf[sh];
        boundary_genus.push(genus_of(chi, first[sh]).map_err(|_| {
            Error::invalid(
                TETS,
                "boundary shell has an impossible Euler characteristic",
            )
        })?);
    }
    let used = used_vertices(m.positions.len(), m.tets.iter().flatten().copied());
    let used_count = used.iter().filter(|&&u| u).count();
    let unused = m.positions.len() - used_count;
    if unused > 0 {
        let first = used.iter().position(|&u| !u).unwrap_or(0);
        warnings.push(format!(
            "{unused} vertices are not used by any tet (first: vertex {first})"
        ));
    }
    Ok(TetReport {
        vertices: m.positions.len(),
        tets: m.tets.len(),
        used_vertices: used_count,
        unused_vertices: unused,
        boundary_vertices: b.to_mesh.len(),
        interior_vertices: used_count - b.to_mesh.len(),
        boundary_triangles: b.surface.triangles.len(),
        boundary_shells: n_shells,
        boundary_genus,
        volume: m.volume(),
        bbox: m.bbox(),
        flipped,
        warnings,
    })
}

/// Every tet index is in range.
pub fn check_tet_indices(mesh: &TetMesh) -> Result<()> {
    let n = mesh.positions.len();
    for (t, tet) in mesh.tets.iter().enumerate() {
        for &v in tet {
            if v as usize >= n {
                return Err(Error::invalid(
                    "tet mesh",
                    format!("tet {t} references vertex {v}, but there are only {n} vertices"),
                ));
            }
        }
    }
    Ok(())
}

/// Every triangle index is in range.
pub fn check_surface_indices(surface: &Surface) -> Result<()> {
    let n = surface.positions.len();
    for (f, tri) in surface.triangles.iter().enumerate() {
        for &v in tri {
            if v as usize >= n {
                return Err(Error::invalid(
                    SURFACE,
                    format!("triangle {f} references vertex {v}, but there are only {n} vertices"),
                ));
            }
        }
    }
    Ok(())
}

/// The surface without the vertices no triangle uses (the others keep their relative order),
/// and for each old vertex id its new id, or [`NONE`] for a dropped vertex. Indices must be
/// in range.
pub fn compact_surface(surface: &Surface) -> (Surface, Vec<u32>) {
    let used = used_vertices(
        surface.positions.len(),
        surface.triangles.iter().flatten().copied(),
    );
    let mut map = vec![NONE; surface.positions.len()];
    let mut positions = Vec::new();
    for (v, &u) in used.iter().enumerate() {
        if u {
            map[v] = positions.len() as u32;
            positions.push(surface.positions[v]);
        }
    }
    let triangles = surface
        .triangles
        .iter()
        .map(|t| t.map(|v| map[v as usize]))
        .collect();
    (
        Surface {
            positions,
            triangles,
        },
        map,
    )
}

// ---------------------------------------------------------------------------------------
// Combinatorial checks.

fn check_finite(positions: &[crate::math::Point], what: &str) -> Result<()> {
    if let Some(i) = positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(Error::invalid(
            what,
            format!("vertex {i} has a non-finite coordinate {:?}", positions[i]),
        ));
    }
    Ok(())
}

fn used_vertices(n: usize, ids: impl Iterator<Item = u32>) -> Vec<bool> {
    let mut used = vec![false; n];
    for v in ids {
        used[v as usize] = true;
    }
    used
}

#[inline]
fn edge_key(a: u32, b: u32) -> u64 {
    let (a, b) = if a < b { (a, b) } else { (b, a) };
    ((a as u64) << 32) | b as u64
}

#[inline]
fn directed_key(a: u32, b: u32) -> u64 {
    ((a as u64) << 32) | b as u64
}

fn sorted3(t: [u32; 3]) -> [u32; 3] {
    let mut k = t;
    k.sort_unstable();
    k
}

fn canonical3(t: [u32; 3]) -> [u32; 3] {
    let m = if t[0] <= t[1] && t[0] <= t[2] {
        0
    } else if t[1] <= t[2] {
        1
    } else {
        2
    };
    [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
}

/// Closed, edge-manifold and consistently oriented; returns the number of edges. `name`
/// maps vertex ids to the ids printed in messages; `what` names the surface in messages.
fn check_edges(
    triangles: &[[u32; 3]],
    name: &dyn Fn(u32) -> u32,
    kind: &str,
    what: &str,
) -> Result<usize> {
    // (undirected key, triangle, forward?) sorted.
    let mut half: Vec<(u64, u32, bool)> = triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(f, t)| {
            (0..3).map(move |i| {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                (edge_key(a, b), f as u32, a < b)
            })
        })
        .collect();
    half.par_sort_unstable();
    let mut edges = 0usize;
    let mut boundary: Vec<(u32, u32, u32)> = Vec::new(); // (a, b, triangle)
    let mut nonmanifold: Option<(u64, Vec<u32>)> = None;
    let mut nonmanifold_count = 0usize;
    let mut misoriented: Option<(u64, u32, u32)> = None;
    let mut misoriented_count = 0usize;
    let mut i = 0;
    while i < half.len() {
        let mut j = i + 1;
        while j < half.len() && half[j].0 == half[i].0 {
            j += 1;
        }
        edges += 1;
        let key = half[i].0;
        match j - i {
            1 => boundary.push(((key >> 32) as u32, key as u32, half[i].1)),
            2 => {
                if half[i].2 == half[i + 1].2 {
                    misoriented_count += 1;
                    if misoriented.is_none() {
                        misoriented = Some((key, half[i].1, half[i + 1].1));
                    }
                }
            }
            _ => {
                nonmanifold_count += 1;
                if nonmanifold.is_none() {
                    nonmanifold = Some((key, half[i..j].iter().map(|h| h.1).collect()));
                }
            }
        }
        i = j;
    }
    let e = |key: u64| {
        let (a, b) = (name((key >> 32) as u32), name(key as u32));
        (a.min(b), a.max(b))
    };
    let nonmanifold_note = |n: usize| {
        if n > 0 {
            format!("; also {n} edges are shared by more than two triangles")
        } else {
            String::new()
        }
    };
    if !boundary.is_empty() {
        let holes = boundary_loops(&boundary);
        let (a, b, f) = boundary[0];
        let plural = if holes == 1 { "hole" } else { "holes" };
        return Err(Error::invalid(
            kind,
            format!(
                "{what} is not closed: {holes} {plural} ({} boundary edges, e.g. edge ({}, {}) \
                 of triangle {f} has no neighbour){}",
                boundary.len(),
                name(a),
                name(b),
                nonmanifold_note(nonmanifold_count)
            ),
        ));
    }
    if let Some((key, faces)) = nonmanifold {
        let (a, b) = e(key);
        let list: Vec<String> = faces.iter().map(|f| f.to_string()).collect();
        return Err(Error::invalid(
            kind,
            format!(
                "{what} is not edge-manifold: edge ({a}, {b}) is shared by {} triangles ({}); \
                 edges shared by more than two triangles: {nonmanifold_count}",
                faces.len(),
                list.join(", ")
            ),
        ));
    }
    if let Some((key, f, g)) = misoriented {
        let (a, b) = e(key);
        return Err(Error::invalid(
            kind,
            format!(
                "{what} is not consistently oriented: triangles {f} and {g} both traverse edge \
                 ({a}, {b}) in the same direction ({misoriented_count} such edges); each edge \
                 must be used once in each direction"
            ),
        ));
    }
    Ok(edges)
}

/// Number of connected components of the graph formed by the boundary edges.
fn boundary_loops(boundary: &[(u32, u32, u32)]) -> usize {
    let mut ids: Vec<u32> = boundary.iter().flat_map(|&(a, b, _)| [a, b]).collect();
    ids.sort_unstable();
    ids.dedup();
    let idx = |v: u32| ids.binary_search(&v).unwrap_or(0);
    let mut uf = UnionFind::new(ids.len());
    for &(a, b, _) in boundary {
        uf.union(idx(a), idx(b));
    }
    (0..ids.len()).filter(|&i| uf.find(i) == i).count()
}

/// Vertex-manifold: the triangles around each vertex form one fan; otherwise a message
/// naming the first vertex that is not. Requires a closed, edge-manifold, consistently
/// oriented surface.
fn vertex_fan_problem(
    triangles: &[[u32; 3]],
    n_vertices: usize,
    name: &dyn Fn(u32) -> u32,
) -> Option<String> {
    // Directed edge → triangle.
    let mut directed: Vec<(u64, u32)> = triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(f, t)| (0..3).map(move |i| (directed_key(t[i], t[(i + 1) % 3]), f as u32)))
        .collect();
    directed.par_sort_unstable();
    let tri_of = |a: u32, b: u32| -> Option<u32> {
        directed
            .binary_search_by_key(&directed_key(a, b), |x| x.0)
            .ok()
            .map(|k| directed[k].1)
    };
    // Degree and one incident triangle per vertex.
    let mut degree = vec![0u32; n_vertices];
    let mut some_tri = vec![NONE; n_vertices];
    for (f, t) in triangles.iter().enumerate() {
        for &v in t {
            degree[v as usize] += 1;
            if some_tri[v as usize] == NONE {
                some_tri[v as usize] = f as u32;
            }
        }
    }
    let bad = (0..n_vertices).into_par_iter().find_first(|&v| {
        if degree[v] == 0 {
            return false;
        }
        let v32 = v as u32;
        let start = some_tri[v];
        let mut f = start;
        let mut steps = 0u32;
        loop {
            steps += 1;
            let t = triangles[f as usize];
            let k = (0..3).find(|&k| t[k] == v32).unwrap_or(0);
            let prev = t[(k + 2) % 3];
            match tri_of(v32, prev) {
                Some(g) => f = g,
                None => return true,
            }
            if f == start || steps > degree[v] {
                break;
            }
        }
        steps != degree[v]
    });
    bad.map(|v| {
        format!(
            "vertex {} is not manifold: its {} triangles do not form a single fan (the \
             surface touches itself at this vertex)",
            name(v as u32),
            degree[v]
        )
    })
}

/// Connected components of triangles (through shared vertices), numbered in order of their
/// smallest triangle index: the component of each triangle, and the number of components.
pub(crate) fn shells(triangles: &[[u32; 3]], n_vertices: usize) -> (Vec<u32>, usize) {
    let mut uf = UnionFind::new(n_vertices);
    for t in triangles {
        uf.union(t[0] as usize, t[1] as usize);
        uf.union(t[0] as usize, t[2] as usize);
    }
    let mut number = vec![NONE; n_vertices];
    let mut count = 0u32;
    let shell_of = triangles
        .iter()
        .map(|t| {
            let r = uf.find(t[0] as usize);
            if number[r] == NONE {
                number[r] = count;
                count += 1;
            }
            number[r]
        })
        .collect();
    (shell_of, count as usize)
}

fn genus_of(chi: i64, first_triangle: u32) -> Result<u32> {
    if chi > 2 || (2 - chi) % 2 != 0 {
        return Err(Error::invalid(
            SURFACE,
            format!(
                "shell containing triangle {first_triangle} has Euler characteristic {chi}, \
                 impossible for a closed orientable surface"
            ),
        ));
    }
    Ok(((2 - chi) / 2) as u32)
}

struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
        }
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] as usize != x {
            let p = self.parent[x] as usize;
            self.parent[x] = self.parent[p];
            x = p;
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // Smaller root wins: deterministic.
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi] = lo as u32;
        }
    }
}

// ---------------------------------------------------------------------------------------
// Self-intersection.

/// The lexicographically smallest pair `(i, j)`, `i < j`, of triangles of `surface` that
/// intersect other than in the vertices or edge they share (exact, BVH-accelerated, parallel,
/// deterministic). Triangles must be non-degenerate and indices in range (see [`surface`]).
pub fn self_intersection(surface: &Surface) -> Option<(u32, u32)> {
    let bvh = triangle_bvh(&surface.positions, &surface.triangles);
    first_self_intersection(&surface.positions, &surface.triangles, &bvh)
}

fn triangle_bvh(positions: &[crate::math::Point], triangles: &[[u32; 3]]) -> Bvh {
    let boxes: Vec<Aabb> = triangles
        .par_iter()
        .map(|t| Aabb::of_points(t.iter().map(|&v| &positions[v as usize])))
        .collect();
    Bvh::build(&boxes)
}

fn shared_note(a: [u32; 3], b: [u32; 3]) -> String {
    let shared: Vec<String> = a
        .iter()
        .filter(|v| b.contains(v))
        .map(|v| v.to_string())
        .collect();
    match shared.len() {
        0 => String::new(),
        1 => format!(" (they share vertex {} and meet elsewhere too)", shared[0]),
        _ => format!(
            " (they share edge ({}) and overlap beyond it)",
            shared.join(", ")
        ),
    }
}

/// The lexicographically smallest pair `(i, j)`, `i < j`, of triangles that intersect other
/// than in shared vertices/edges.
fn first_self_intersection(
    positions: &[crate::math::Point],
    triangles: &[[u32; 3]],
    bvh: &Bvh,
) -> Option<(u32, u32)> {
    let tri = |t: &[u32; 3]| {
        [
            &positions[t[0] as usize],
            &positions[t[1] as usize],
            &positions[t[2] as usize],
        ]
    };
    (0..triangles.len()).into_par_iter().find_map_first(|i| {
        let mut cand: Vec<u32> = Vec::new();
        let _ = bvh.for_each_overlap(&bvh.boxes[i], |j| {
            if j as usize > i {
                cand.push(j);
            }
            ControlFlow::Continue(())
        });
        cand.sort_unstable();
        let (ti, pi) = (triangles[i], tri(&triangles[i]));
        cand.into_iter()
            .find(|&j| {
                let tj = triangles[j as usize];
                mesh_triangles_intersect(ti, pi, tj, tri(&tj))
            })
            .map(|j| (i as u32, j))
    })
}

// ---------------------------------------------------------------------------------------
// Exact winding numbers by ray casting.

struct RayContext<'a> {
    positions: &'a [crate::math::Point],
    triangles: &'a [[u32; 3]],
    shell_of: &'a [u32],
    bvh: &'a Bvh,
}

/// Generic directions for rays (deterministic; no two parallel, none axis-aligned).
fn ray_directions() -> impl Iterator<Item = [f64; 3]> {
    let mut s = 0x853c49e6748fea9bu64;
    std::iter::from_fn(move || {
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        Some([r(), r(), r()])
    })
    .filter(|d| d.iter().map(|c| c * c).sum::<f64>() > 0.05)
    .take(32)
}

/// A point `from + s · dir` strictly outside `bbox` (checked exactly on the computed point).
fn beyond_box(
    from: &crate::math::Point,
    dir: &[f64; 3],
    bbox: &Aabb,
) -> Option<crate::math::Point> {
    let size = bbox.diagonal().max(1e-300);
    let mut s = 2.0
        * (size
            + (0..3)
                .map(|k| (from[k] - bbox.center()[k]).abs())
                .sum::<f64>())
        / dir.iter().map(|c| c.abs()).fold(0.0, f64::max);
    for _ in 0..64 {
        let p = [
            from[0] + s * dir[0],
            from[1] + s * dir[1],
            from[2] + s * dir[2],
        ];
        if !p.iter().all(|c| c.is_finite()) {
            return None;
        }
        if (0..3).any(|k| p[k] > bbox.max[k] || p[k] < bbox.min[k]) {
            return Some(p);
        }
        s *= 2.0;
    }
    None
}

impl RayContext<'_> {
    /// Winding number, with respect to shell `shell`, of the points of the segment
    /// `from → to` next to `from` (where `to` is outside the shell's box), or `None` if the
    /// ray is degenerate. `from` may be a vertex of the shell (`from_vertex`), in which case
    /// its incident triangles are skipped after checking that the segment is not in their
    /// plane.
    fn winding(
        &self,
        shell: u32,
        from: &crate::math::Point,
        from_vertex: Option<u32>,
        to: &crate::math::Point,
    ) -> Option<i32> {
        let query = Aabb::of_points([from, to]);
        let mut sum = 0i32;
        let mut degenerate = false;
        let _ = self.bvh.for_each_overlap(&query, |f| {
            if self.shell_of[f as usize] != shell {
                return ControlFlow::Continue(());
            }
            let t = self.triangles[f as usize];
            let [a, b, c] = t.map(|v| &self.positions[v as usize]);
            if from_vertex.is_some_and(|v| t.contains(&v)) {
                if orient3d(a, b, c, to) == Sign::Zero {
                    degenerate = true;
                    return ControlFlow::Break(());
                }
                return ControlFlow::Continue(());
            }
            match segment_crossing(from, to, a, b, c) {
                Some(x) => {
                    sum += x;
                    ControlFlow::Continue(())
                }
                None => {
                    degenerate = true;
                    ControlFlow::Break(())
                }
            }
        });
        (!degenerate).then_some(sum)
    }
}

/// +1 if the shell faces outward (winding +1 inside), −1 if inward. Exact (see module doc).
fn shell_orientation(ctx: &RayContext, shell: u32, tris: &[u32], bbox: &Aabb) -> Result<i32> {
    let etas = [0.5, 0.1, 0.02, 4e-3, 1e-4, 1e-6];
    for &f in tris.iter().take(16) {
        let t = ctx.triangles[f as usize];
        let [a, b, c] = t.map(|v| &ctx.positions[v as usize]);
        let centroid: [f64; 3] = std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0);
        let n = crate::math::tri_normal(a, b, c);
        let toward: [f64; 3] = std::array::from_fn(|k| centroid[k] - a[k]);
        let (ln, lt) = (
            crate::math::dot(&n, &n).sqrt(),
            crate::math::dot(&toward, &toward).sqrt(),
        );
        if !(ln > 0.0 && lt > 0.0) {
            continue;
        }
        for &eta in &etas {
            let w: Vec<Option<i32>> = [1.0, -1.0]
                .iter()
                .map(|&side| {
                    let d: [f64; 3] =
                        std::array::from_fn(|k| toward[k] + side * eta * lt / ln * n[k]);
                    let to = beyond_box(a, &d, bbox)?;
                    ctx.winding(shell, a, Some(t[0]), &to)
                })
                .collect();
            if let [Some(w1), Some(w2)] = w[..] {
                if w1 != w2 {
                    let w = if w1 != 0 { w1 } else { w2 };
                    if w.abs() == 1 && (w1 == 0 || w2 == 0) {
                        return Ok(w);
                    }
                    return Err(Error::invalid(
                        SURFACE,
                        format!(
                            "shell containing triangle {} has winding numbers {w1} and {w2} \
                             around triangle {f}; it is not an embedded closed surface",
                            tris[0]
                        ),
                    ));
                }
            }
        }
    }
    Err(Error::stage(
        "validate",
        format!(
            "could not decide the orientation of the shell containing triangle {} exactly \
             (every ray tried was degenerate)",
            tris[0]
        ),
    ))
}

/// For each shell, the number of other shells that enclose it (exact ray casting from one of
/// its vertices; only shells whose bounding box contains its box are tested).
fn nesting_depths(ctx: &RayContext, shell_tris: &[Vec<u32>], boxes: &[Aabb]) -> Result<Vec<u32>> {
    let n = shell_tris.len();
    if n == 1 {
        return Ok(vec![0]);
    }
    let shell_bvh = Bvh::build(boxes);
    let contains = |outer: &Aabb, inner: &Aabb| {
        (0..3).all(|k| outer.min[k] <= inner.min[k] && inner.max[k] <= outer.max[k])
    };
    (0..n)
        .into_par_iter()
        .map(|a| {
            let v = ctx.triangles[shell_tris[a][0] as usize][0];
            let p = &ctx.positions[v as usize];
            let mut outer: Vec<u32> = Vec::new();
            let _ = shell_bvh.for_each_overlap(&boxes[a], |b| {
                if b as usize != a && contains(&boxes[b as usize], &boxes[a]) {
                    outer.push(b);
                }
                ControlFlow::Continue(())
            });
            outer.sort_unstable();
            let mut depth = 0u32;
            for b in outer {
                let inside = ray_directions()
                    .find_map(|d| {
                        let to = beyond_box(p, &d, &boxes[b as usize])?;
                        ctx.winding(b, p, None, &to)
                    })
                    .ok_or_else(|| {
                        Error::stage(
                            "validate",
                            format!(
                                "could not decide exactly whether vertex {v} lies inside the \
                                 shell containing triangle {} (every ray tried was degenerate)",
                                shell_tris[b as usize][0]
                            ),
                        )
                    })?;
                if inside != 0 {
                    depth += 1;
                }
            }
            Ok(depth)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> Surface {
        Surface {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            // Outward faces of the positive tet (0, 1, 2, 3): TET_FACES.
            triangles: vec![[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]],
        }
    }

    #[test]
    fn tetrahedron_is_valid() {
        let mut s = tetra();
        let r = surface(&mut s).unwrap();
        assert_eq!(r.shells.len(), 1);
        assert_eq!(r.genus, 0);
        assert_eq!(r.edges, 6);
        assert!(!r.flipped);
        assert!((r.volume - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn inverted_tetrahedron_is_flipped() {
        let mut s = tetra();
        s.flip();
        let r = surface(&mut s).unwrap();
        assert!(r.flipped);
        assert_eq!(r.warnings.len(), 1);
        assert!(r.volume > 0.0);
        let mut s2 = tetra();
        s2.flip();
        let strict = Options {
            fix_orientation: false,
            ..Options::default()
        };
        let e = surface_with(&mut s2, &strict).unwrap_err().to_string();
        assert!(e.contains("inside-out"), "{e}");
    }

    #[test]
    fn open_and_nonmanifold_and_misoriented() {
        let mut s = tetra();
        s.triangles.pop();
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("not closed: 1 hole (3 boundary edges"), "{e}");

        let mut s = tetra();
        s.triangles[0].swap(1, 2);
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("not consistently oriented"), "{e}");

        // Two tetrahedra glued along an edge (0, 1): that edge is in four triangles.
        let mut s = tetra();
        s.positions.push([0.0, -1.0, 0.0]);
        s.positions.push([0.0, 0.0, -1.0]);
        // Second tet (0, 1, 4, 5): negative of the first's shape mirrored; build its outward
        // faces from a positive ordering.
        let t = [0u32, 1, 5, 4];
        for f in crate::math::TET_FACES {
            s.triangles.push([t[f[0]], t[f[1]], t[f[2]]]);
        }
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(
            e.contains("not edge-manifold: edge (0, 1) is shared by 4"),
            "{e}"
        );
    }

    #[test]
    fn degenerate_faces() {
        let mut s = tetra();
        s.triangles[0] = [1, 1, 3];
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("triangle 0 (1, 1, 3) repeats a vertex"), "{e}");
        let mut s = tetra();
        s.positions[3] = [0.5, 0.5, 0.0]; // on edge (1, 2): face (1, 2, 3) collinear
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("collinear"), "{e}");
    }

    #[test]
    fn bad_values_and_indices() {
        let mut s = tetra();
        s.positions[2][1] = f64::NAN;
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("vertex 2 has a non-finite"), "{e}");
        let mut s = tetra();
        s.triangles[3][0] = 9;
        let e = surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("triangle 3 references vertex 9"), "{e}");
    }

    #[test]
    fn tet_mesh_orientation_cases() {
        let mut m = TetMesh {
            positions: tetra().positions,
            tets: vec![[0, 1, 3, 2]],
            labels: None,
        };
        let r = tet_mesh(&mut m).unwrap();
        assert!(r.flipped);
        assert_eq!(r.boundary_triangles, 4);
        assert!((r.volume - 1.0 / 6.0).abs() < 1e-15);
        m.positions[3] = [0.2, 0.2, 0.0];
        let e = tet_mesh(&mut m).unwrap_err().to_string();
        assert!(e.contains("tet 0") && e.contains("flat"), "{e}");
    }

    #[test]
    fn compact_keeps_order() {
        let mut s = tetra();
        s.positions.insert(0, [9.0, 9.0, 9.0]);
        for t in &mut s.triangles {
            for v in t.iter_mut() {
                *v += 1;
            }
        }
        let (c, map) = compact_surface(&s);
        assert_eq!(map, vec![NONE, 0, 1, 2, 3]);
        assert_eq!(c.triangles, tetra().triangles);
        let r = surface(&mut s).unwrap();
        assert_eq!(r.unused_vertices, 1);
        assert!(
            r.warnings[0].contains("1 vertices are not used"),
            "{:?}",
            r.warnings
        );
    }
}
