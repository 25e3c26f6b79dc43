//! Surface → tet mesh through TetGen, and plain Delaunay tetrahedralization of a point set.
//!
//! [`tetrahedralize`] fills the solid bounded by a valid surface (closed, edge- and
//! vertex-manifold, consistently outward-oriented, not self-intersecting; see
//! [`crate::mesh::validate::surface`]) with positively oriented tets.
//!
//! Frame: TetGen runs on the surface translated to its bounding box's centre and scaled by a
//! power of two to unit size ([`Frame`]), so a translated or rescaled copy of a solid gets
//! the same mesh up to rounding (TetGen's refinement decisions are floating point on absolute
//! coordinates). The input vertices are then restored exactly as given and the Steiner points
//! mapped back (rounded); every check below is made on the coordinates returned, and if one
//! fails there (a tet that rounding made non-positive), TetGen is re-run on the coordinates
//! as given.
//!
//! Guarantees of a successful [`tetrahedralize`] (each one is *checked* before returning):
//! - With [`Options::preserve_boundary`] (the default, TetGen `-Y`) the boundary of the result
//!   is exactly the input surface: the same triangles with the same orientation (up to a
//!   rotation of each triangle's vertex order) over the same vertex ids. Vertex ids
//!   `0..n` of the result are the input's vertices with bit-identical coordinates; Steiner
//!   (interior) points are appended after them.
//!   TetGen 1.5's `-Y` is best effort: its boundary recovery may insert Steiner points on
//!   input edges and fail to remove them again, on valid (non-self-intersecting) surfaces
//!   with near-degenerate "cap" triangles (an angle close to 180°). The result is then an
//!   error naming the split input edges and triangles (with their largest angles), not a mesh;
//!   neither the quality/volume refinement (`-q`, `-a`) nor the local frame below is the cause
//!   (it happens with `-pzY` alone, on the coordinates as given too).
//! - Every tet is positively oriented (exact [`orient3d`]).
//! - Several disjoint shells are meshed together (one tet mesh with several components).
//!   Nested shells are meshed as a solid with cavities: TetGen removes only what it reaches
//!   from the convex hull, so it may fill regions enclosed by inner shells; every region of
//!   tets that lies on the *outer* side of the input triangles around it (a cavity, whose
//!   bounding shell faces into it) is removed again. The side
//!   of a region is read off combinatorially — the orientation of an input triangle against
//!   the tet face it coincides with — so no point-in-solid test and no tolerance is involved.
//!   Steiner points of removed regions are dropped; ids `0..n` are never renumbered.
//!
//! Input vertices that no triangle uses are passed to TetGen too (so that ids are kept): one
//! inside the solid becomes an interior vertex, one outside belongs to no tet. Remove them
//! first ([`crate::mesh::validate::compact_surface`]) if that matters.
//!
//! [`delaunay`] returns the Delaunay tets of a point set (TetGen without `-p`), positively
//! oriented; exactly duplicated points appear in no tet.
//!
//! Cost: TetGen's Delaunay refinement, O(m log m) in the output size m in practice (a few
//! seconds per 200k tets on the shared development machine, see `benches/validate.rs`); our checks add O(m log m) (one sort of face keys) and O(m) memory.
//!
//! Why a binding of our own: the `tritet` crate hard-codes its switches (`pzAf` + `q`) and
//! cannot preserve the input boundary. stardec ships a small C++ shim (`csrc/tetgen_shim.cpp`,
//! MIT/Apache-2.0) that fills a `tetgenio`, calls `tetrahedralize("pzQJY…")`, catches every C++
//! exception TetGen throws (it reports errors by `throw int`), and copies the result out. The
//! shim is compiled by `build.rs` against `tetgen.h` from tritet's sources and linked to the
//! TetGen objects tritet compiles — a single copy of TetGen in the binary. TetGen keeps
//! process-wide state, so every call is serialized by a process-wide mutex.
//!
//! **License.** TetGen is licensed AGPL-3.0 for this use. It is compiled in only with the
//! default-on cargo feature `tetgen`; a stardec binary built with that feature contains
//! TetGen and is therefore a combined work distributed under the AGPL-3.0. Built with
//! `--no-default-features`, stardec contains no TetGen (and is MIT/Apache-2.0), and
//! [`tetrahedralize`] / [`delaunay`] return an error saying that surface input needs the
//! feature; tet-mesh input works either way.

use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::math::{dot, norm, sub, Frame, Point};
use crate::mesh::{validate, Surface, TetMesh, NONE};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Bound on tet volumes (TetGen `-a`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum MaxVolume {
    /// No volume bound: only the quality bound refines.
    Unbounded,
    /// At most this volume per tet (same units as the input, cubed).
    Absolute(f64),
    /// At most this fraction of the solid's enclosed volume per tet (so the tet count is
    /// at least about the inverse, independently of the model's scale).
    FractionOfSolid(f64),
}

/// Tetrahedralization options. The defaults (radius-edge ratio 1.414, tet volume at most
/// 1/60 000 of the solid) give 97k–198k tets on the shared test models, the range of the
/// paper's Table 1 (see the test `tests/tetrahedralize_models.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Keep the input surface exactly (TetGen `-Y`): no Steiner points on the boundary.
    /// Default `true`. With `false`, TetGen may split boundary triangles (the boundary then
    /// covers the same surface up to the rounding of the new boundary points, with more
    /// vertices and triangles); that mode accepts a
    /// single shell only, because cavities are recognised through the input triangles.
    pub preserve_boundary: bool,
    /// Maximal radius-edge ratio of a tet (TetGen `-q`); `None` disables quality refinement.
    /// Must be ≥ 1.0 (TetGen may not terminate below); default `Some(1.414)`.
    pub radius_edge_ratio: Option<f64>,
    /// Minimal dihedral angle in degrees TetGen tries to reach (second `-q` value), in
    /// `[0, 30]`; default `None` (TetGen's 0, i.e. no dihedral-angle refinement).
    pub min_dihedral_deg: Option<f64>,
    /// Volume bound; default [`MaxVolume::FractionOfSolid`]`(1 / 60 000)`.
    pub max_volume: MaxVolume,
    /// Upper bound on the number of Steiner points TetGen may add (TetGen `-S`); `None`
    /// for no bound.
    pub max_steiner_points: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            preserve_boundary: true,
            radius_edge_ratio: Some(1.414),
            min_dihedral_deg: None,
            max_volume: MaxVolume::FractionOfSolid(1.0 / 60_000.0),
            max_steiner_points: None,
        }
    }
}

impl Options {
    /// The TetGen switch string for a solid of enclosed volume `volume` (always starts with
    /// `pzQJ`: PLC input, zero-based ids, quiet, and no jettisoning of duplicated or unused
    /// input points, which would renumber the vertices).
    pub fn switches(&self, volume: f64) -> Result<String> {
        let mut s = String::from("pzQJ");
        if self.preserve_boundary {
            s.push('Y');
        }
        if let Some(q) = self.radius_edge_ratio {
            if !(q.is_finite() && q >= 1.0) {
                return Err(Error::Option(format!(
                    "radius-edge ratio must be a number >= 1.0, got {q}"
                )));
            }
            s.push_str(&format!("q{q}"));
            if let Some(d) = self.min_dihedral_deg {
                if !(d.is_finite() && (0.0..=30.0).contains(&d)) {
                    return Err(Error::Option(format!(
                        "minimal dihedral angle must be in [0, 30] degrees, got {d}"
                    )));
                }
                s.push_str(&format!("/{d}"));
            }
        } else if self.min_dihedral_deg.is_some() {
            return Err(Error::Option(
                "a minimal dihedral angle needs a radius-edge ratio (quality refinement)".into(),
            ));
        }
        let a = match self.max_volume {
            MaxVolume::Unbounded => None,
            MaxVolume::Absolute(a) => Some(a),
            MaxVolume::FractionOfSolid(f) => {
                if !(f.is_finite() && f > 0.0) {
                    return Err(Error::Option(format!(
                        "volume fraction must be a positive number, got {f}"
                    )));
                }
                Some(f * volume)
            }
        };
        if let Some(a) = a {
            if !(a.is_finite() && a > 0.0) {
                return Err(Error::Option(format!(
                    "maximal tet volume must be a positive number, got {a}"
                )));
            }
            // TetGen parses digits, '.', 'e', '+', '-' after 'a' (must start with a digit).
            s.push_str(&format!("a{a:.6e}"));
        }
        if let Some(n) = self.max_steiner_points {
            s.push_str(&format!("S{n}"));
        }
        Ok(s)
    }
}

/// Tetrahedralize the solid bounded by `surface` (which must be valid: see
/// [`crate::mesh::validate::surface`]). See the module doc for what is guaranteed.
///
/// ```
/// let cube = stardec::shapes::cube(1);
/// let mesh = stardec::tetrahedralize::tetrahedralize(&cube, &Default::default()).unwrap();
/// assert!((mesh.volume() - 1.0).abs() < 1e-9);
/// ```
pub fn tetrahedralize(surface: &Surface, options: &Options) -> Result<TetMesh> {
    check_input(&surface.positions, "surface")?;
    validate::check_surface_indices(surface)?;
    if surface.triangles.len() < 4 {
        return Err(Error::invalid(
            "surface",
            format!(
                "{} triangles cannot bound a solid (at least 4 are needed)",
                surface.triangles.len()
            ),
        ));
    }
    if surface.triangles.len() > i32::MAX as usize {
        return Err(Error::invalid("surface", "too many triangles for TetGen"));
    }
    let volume = surface.signed_volume();
    if volume.is_nan() || volume <= 0.0 {
        return Err(Error::invalid(
            "surface",
            format!(
                "enclosed volume is {volume:e}; tetrahedralize needs an outward-oriented closed \
                 surface (run validation first, which flips inside-out input)"
            ),
        ));
    }
    if !options.preserve_boundary
        && validate::shells(&surface.triangles, surface.positions.len()).1 > 1
    {
        return Err(Error::Option(
            "a surface with several shells needs preserve_boundary (cavities are recognised \
             through the unsplit input triangles)"
                .into(),
        ));
    }
    let frame = Frame::of_points(&surface.positions);
    if !frame.is_identity() {
        // Any failure in the local frame (TetGen's, a check's, or a tet that rounding back
        // made non-positive) falls back to TetGen on the coordinates as given.
        if let Ok(Some(mesh)) = tetrahedralize_in_frame(surface, options, &frame) {
            return Ok(mesh);
        }
    }
    let switches = options.switches(volume)?;
    let raw = backend::run(&switches, &surface.positions, &surface.triangles)?;
    finish_plc(surface, raw, options.preserve_boundary)
}

/// TetGen on the surface moved to `frame` (centred, scaled by a power of two), every check of
/// [`finish_plc`] there, then the input vertices restored exactly as given and the Steiner
/// points mapped back (rounded); `None` when a tet is not positive (exact) on the coordinates
/// returned.
fn tetrahedralize_in_frame(
    surface: &Surface,
    options: &Options,
    frame: &Frame,
) -> Result<Option<TetMesh>> {
    let local = surface.mapped(|p| frame.to_local(p));
    let mut opts = options.clone();
    if let MaxVolume::Absolute(a) = opts.max_volume {
        opts.max_volume = MaxVolume::Absolute(a * frame.scale.powi(3));
    }
    let switches = opts.switches(local.signed_volume())?;
    let raw = backend::run(&switches, &local.positions, &local.triangles)?;
    let mut mesh = finish_plc(&local, raw, options.preserve_boundary)?;
    let n = surface.positions.len();
    for (v, p) in mesh.positions.iter_mut().enumerate() {
        *p = if v < n {
            surface.positions[v]
        } else {
            frame.to_world(p)
        };
    }
    let positive = (0..mesh.tets.len()).all(|t| {
        let c = mesh.corners(t);
        orient3d(c[0], c[1], c[2], c[3]) == Sign::Positive
    });
    Ok(positive.then_some(mesh))
}

/// Delaunay tetrahedralization of `points` (at least 4, not all coplanar), as positively
/// oriented tets over the point ids. Exactly duplicated points are in no tet.
pub fn delaunay(points: &[Point]) -> Result<Vec<[u32; 4]>> {
    check_input(points, "point set")?;
    if points.len() < 4 {
        return Err(Error::invalid(
            "point set",
            format!(
                "{} points have no tetrahedralization (at least 4 are needed)",
                points.len()
            ),
        ));
    }
    // J: keep duplicated points in the output list (unreferenced) instead of renumbering.
    let raw = backend::run("zQJ", points, &[])?;
    if raw.positions.len() < points.len() {
        return Err(Error::stage(
            "delaunay",
            "TetGen returned fewer points than it was given",
        ));
    }
    let mut mesh = TetMesh {
        positions: points.to_vec(),
        tets: raw.tets,
        labels: None,
    };
    if mesh.tets.is_empty() {
        return Err(Error::invalid(
            "point set",
            "the points are coplanar: they span no tetrahedron",
        ));
    }
    orient_positive(&mut mesh, "delaunay")?;
    Ok(mesh.tets)
}

/// Raw TetGen output: points and tets (ids checked to be in range).
struct Raw {
    positions: Vec<Point>,
    tets: Vec<[u32; 4]>,
}

fn check_input(points: &[Point], what: &str) -> Result<()> {
    if points.len() > (i32::MAX / 4) as usize {
        return Err(Error::invalid(what, "too many points for TetGen"));
    }
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(Error::invalid(
                what,
                format!("vertex {i} has a non-finite coordinate {p:?}"),
            ));
        }
    }
    Ok(())
}

/// Make every tet positively oriented: TetGen's output is consistently oriented, so a tet of
/// negative exact orientation is reordered; a zero-volume tet is an error.
fn orient_positive(mesh: &mut TetMesh, stage: &str) -> Result<()> {
    for t in 0..mesh.tets.len() {
        let c = mesh.corners(t);
        match orient3d(c[0], c[1], c[2], c[3]) {
            Sign::Positive => {}
            Sign::Negative => mesh.tets[t].swap(2, 3),
            Sign::Zero => {
                return Err(Error::stage(
                    stage,
                    format!(
                        "TetGen produced a flat tet {t} {:?} (zero exact volume)",
                        mesh.tets[t]
                    ),
                ))
            }
        }
    }
    Ok(())
}

/// Canonical rotation of an oriented triangle: smallest id first, cyclic order kept.
fn canonical(t: [u32; 3]) -> [u32; 3] {
    let m = if t[0] <= t[1] && t[0] <= t[2] {
        0
    } else if t[1] <= t[2] {
        1
    } else {
        2
    };
    [t[m], t[(m + 1) % 3], t[(m + 2) % 3]]
}

fn sorted(t: [u32; 3]) -> [u32; 3] {
    let mut k = t;
    k.sort_unstable();
    k
}

/// Orientation fix, cavity removal, Steiner-point compaction and boundary check of a PLC
/// tetrahedralization.
fn finish_plc(surface: &Surface, raw: Raw, preserve_boundary: bool) -> Result<TetMesh> {
    let n = surface.positions.len();
    let stage = "tetrahedralize";
    if raw.tets.is_empty() {
        return Err(Error::stage(
            stage,
            "TetGen produced no tets: the surface encloses no volume (is it closed?)",
        ));
    }
    if raw.positions.len() < n {
        return Err(Error::stage(
            stage,
            format!(
                "TetGen returned {} vertices for {n} input vertices",
                raw.positions.len()
            ),
        ));
    }
    if let Some(v) = (0..n).find(|&v| raw.positions[v] != surface.positions[v]) {
        return Err(Error::stage(
            stage,
            format!(
                "TetGen moved input vertex {v} from {:?} to {:?}",
                surface.positions[v], raw.positions[v]
            ),
        ));
    }
    let mut mesh = TetMesh {
        positions: raw.positions,
        tets: raw.tets,
        labels: None,
    };
    orient_positive(&mut mesh, stage)?;
    let adjacency = mesh.adjacency()?;

    // Side of each tet face that coincides with an input triangle: +1 when the tet is on the
    // inner side (the tet's outward face has the triangle's orientation), -1 on the outer side.
    let mut input: HashMap<[u32; 3], [u32; 3]> = HashMap::with_capacity(surface.triangles.len());
    for t in &surface.triangles {
        input.insert(sorted(*t), canonical(*t));
    }
    let side = |t: usize, i: usize| -> i8 {
        let f = mesh.face(t, i);
        match input.get(&sorted(f)) {
            None => 0,
            Some(c) if *c == canonical(f) => 1,
            Some(_) => -1,
        }
    };

    // Regions: connected components of tets across faces that are not input triangles.
    let nt = mesh.tets.len();
    let mut region = vec![NONE; nt];
    let mut keep_region: Vec<bool> = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..nt {
        if region[seed] != NONE {
            continue;
        }
        let r = keep_region.len() as u32;
        let mut verdict = 0i8;
        region[seed] = r;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            for i in 0..4 {
                let s = side(t, i);
                if s != 0 {
                    if verdict == 0 {
                        verdict = s;
                    } else if verdict != s && preserve_boundary {
                        return Err(Error::stage(
                            stage,
                            format!(
                                "tet region {r} lies inside some input triangles and outside \
                                 others; the input surface is not a consistently oriented solid"
                            ),
                        ));
                    }
                    continue;
                }
                let nb = adjacency.neighbors[t][i];
                if nb != NONE && region[nb as usize] == NONE {
                    region[nb as usize] = r;
                    stack.push(nb as usize);
                }
            }
        }
        // Without -Y, TetGen splits input triangles, so regions bounded only by split faces
        // have no verdict; they are kept (TetGen has already removed the exterior).
        keep_region.push(verdict >= 0);
    }
    if keep_region.iter().any(|k| !k) {
        let mut t = 0;
        mesh.tets.retain(|_| {
            let k = keep_region[region[t] as usize];
            t += 1;
            k
        });
        if mesh.tets.is_empty() {
            return Err(Error::stage(stage, "no tets are inside the surface"));
        }
    }
    compact_steiner(&mut mesh, n);

    if preserve_boundary {
        let adjacency = mesh.adjacency()?;
        let mut got: Vec<[u32; 3]> = adjacency
            .boundary_faces
            .iter()
            .map(|&(t, i)| canonical(mesh.face(t as usize, i as usize)))
            .collect();
        let mut want: Vec<[u32; 3]> = surface.triangles.iter().map(|t| canonical(*t)).collect();
        got.sort_unstable();
        want.sort_unstable();
        if got != want {
            return Err(boundary_mismatch(surface, &got, &want));
        }
    }
    Ok(mesh)
}

/// The error for a boundary that differs from the input surface (`got`, `want`: sorted
/// canonical triangles), naming the input triangles and edges TetGen did not keep and the
/// Steiner points it left on them (why TetGen does this: the module doc), with the
/// triangles' largest angles as the diagnosis.
fn boundary_mismatch(surface: &Surface, got: &[[u32; 3]], want: &[[u32; 3]]) -> Error {
    const SHOWN: usize = 8;
    let n = surface.positions.len() as u32;
    let edge = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut boundary_edges: Vec<(u32, u32)> = got
        .iter()
        .flat_map(|f| [edge(f[0], f[1]), edge(f[1], f[2]), edge(f[2], f[0])])
        .collect();
    boundary_edges.sort_unstable();
    boundary_edges.dedup();
    let mut steiner: Vec<u32> = got.iter().flatten().copied().filter(|&v| v >= n).collect();
    steiner.sort_unstable();
    steiner.dedup();
    // Input triangles (by index) missing from the boundary, and their edges that no boundary
    // face has (split by a Steiner point, or replaced by another edge).
    let mut missing: Vec<usize> = Vec::new();
    let mut split_edges: Vec<(u32, u32)> = Vec::new();
    for (i, t) in surface.triangles.iter().enumerate() {
        if got.binary_search(&canonical(*t)).is_ok() {
            continue;
        }
        missing.push(i);
        for k in 0..3 {
            let e = edge(t[k], t[(k + 1) % 3]);
            if boundary_edges.binary_search(&e).is_err() {
                split_edges.push(e);
            }
        }
    }
    split_edges.sort_unstable();
    split_edges.dedup();
    let largest_angle = |t: [u32; 3]| -> f64 {
        let p = |k: usize| surface.positions[t[k % 3] as usize];
        (0..3)
            .map(|k| {
                let (u, w) = (sub(&p(k + 1), &p(k)), sub(&p(k + 2), &p(k)));
                (dot(&u, &w) / (norm(&u) * norm(&w)))
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees()
            })
            .fold(0.0, f64::max)
    };
    let more = |shown: usize, total: usize| {
        if total > shown {
            format!(", … ({total} in all)")
        } else {
            String::new()
        }
    };
    let triangles: Vec<String> = missing
        .iter()
        .take(SHOWN)
        .map(|&i| {
            let t = surface.triangles[i];
            format!(
                "{i} ({}, {}, {}; largest angle {:.1}°)",
                t[0],
                t[1],
                t[2],
                largest_angle(t)
            )
        })
        .collect();
    let triangles = format!("{}{}", triangles.join(", "), more(SHOWN, missing.len()));
    let edges: Vec<String> = split_edges
        .iter()
        .take(SHOWN)
        .map(|(a, b)| format!("({a}, {b})"))
        .collect();
    let edges = format!("{}{}", edges.join(", "), more(SHOWN, split_edges.len()));
    let counts = format!(
        "{} boundary faces for {} input triangles",
        got.len(),
        want.len()
    );
    if !steiner.is_empty() {
        Error::stage(
            "tetrahedralize",
            format!(
                "TetGen could not keep the input surface: its boundary recovery left {} \
                 Steiner point(s) on the surface that it failed to remove again (TetGen's \
                 boundary preservation, -Y, is best effort), splitting input edges {edges} of \
                 input triangles {triangles} ({counts}). The surface passed validation (it is \
                 closed and not self-intersecting); TetGen fails this way on near-degenerate \
                 triangles (an angle close to 180°) whose long edge is far from Delaunay. \
                 Remesh those triangles, or let TetGen split them (--no-preserve-boundary, \
                 Options::preserve_boundary = false)",
                steiner.len()
            ),
        )
    } else {
        let extra = got.iter().find(|t| want.binary_search(t).is_err());
        Error::stage(
            "tetrahedralize",
            format!(
                "the boundary of TetGen's mesh differs from the input surface ({counts}; input \
                 triangles not on the boundary: {triangles}; their edges not on the boundary: \
                 {edges}; first boundary face not in the input: {extra:?})"
            ),
        )
    }
}

/// Drop vertices with id ≥ `keep` that no tet uses (Steiner points of removed regions),
/// renumbering only those ids.
fn compact_steiner(mesh: &mut TetMesh, keep: usize) {
    let mut used = vec![false; mesh.positions.len()];
    for t in &mesh.tets {
        for &v in t {
            used[v as usize] = true;
        }
    }
    if used[keep..].iter().all(|&u| u) {
        return;
    }
    let mut map: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    let mut next = keep;
    for v in keep..mesh.positions.len() {
        if used[v] {
            map[v] = next as u32;
            mesh.positions[next] = mesh.positions[v];
            next += 1;
        }
    }
    mesh.positions.truncate(next);
    for t in &mut mesh.tets {
        for v in t.iter_mut() {
            *v = map[*v as usize];
        }
    }
}

#[cfg(feature = "tetgen")]
mod backend {
    //! FFI to csrc/tetgen_shim.cpp.
    use super::Raw;
    use crate::error::{Error, Result};
    use crate::math::Point;
    use std::ffi::{c_char, c_void, CString};
    use std::sync::Mutex;
    // Links tritet, whose build script compiles TetGen (the shim's `tetrahedralize`).
    use tritet as _;

    extern "C" {
        fn stardec_tetgen_run(
            switches: *const c_char,
            points: *const f64,
            n_points: i32,
            triangles: *const i32,
            n_triangles: i32,
            code: *mut i32,
            message: *mut c_char,
            message_len: usize,
        ) -> *mut c_void;
        fn stardec_tetgen_num_points(handle: *const c_void) -> i32;
        fn stardec_tetgen_num_tets(handle: *const c_void) -> i32;
        fn stardec_tetgen_copy(handle: *const c_void, points: *mut f64, tets: *mut i32);
        fn stardec_tetgen_free(handle: *mut c_void);
    }

    /// TetGen keeps process-wide state: one call at a time.
    static TETGEN: Mutex<()> = Mutex::new(());

    /// Frees the shim's output on every path.
    struct Handle(*mut c_void);
    impl Drop for Handle {
        fn drop(&mut self) {
            // SAFETY: the pointer came from stardec_tetgen_run and is freed once.
            unsafe { stardec_tetgen_free(self.0) }
        }
    }

    pub(super) fn run(switches: &str, points: &[Point], triangles: &[[u32; 3]]) -> Result<Raw> {
        let stage = if switches.contains('p') {
            "tetrahedralize"
        } else {
            "delaunay"
        };
        let sw = CString::new(switches)
            .map_err(|_| Error::Option(format!("bad TetGen switches {switches:?}")))?;
        let n = points.len();
        for t in triangles {
            if t.iter().any(|&v| v as usize >= n) {
                return Err(Error::invalid("surface", "triangle index out of range"));
            }
        }
        let flat_tris: Vec<i32> = triangles
            .iter()
            .flat_map(|t| t.iter().map(|&v| v as i32))
            .collect();
        let mut code = 0i32;
        let mut message = vec![0u8; 512];
        let _guard = TETGEN.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: all buffers are valid for the lengths passed; ids are in range (checked);
        // the shim catches every C++ exception.
        let handle = unsafe {
            stardec_tetgen_run(
                sw.as_ptr(),
                points.as_ptr() as *const f64,
                n as i32,
                if flat_tris.is_empty() {
                    std::ptr::null()
                } else {
                    flat_tris.as_ptr()
                },
                triangles.len() as i32,
                &mut code,
                message.as_mut_ptr() as *mut c_char,
                message.len(),
            )
        };
        if handle.is_null() {
            let len = message
                .iter()
                .position(|&b| b == 0)
                .unwrap_or(message.len());
            let text = String::from_utf8_lossy(&message[..len]).into_owned();
            return Err(Error::stage(
                stage,
                format!("{text} (TetGen code {code}, switches \"{switches}\")"),
            ));
        }
        let handle = Handle(handle);
        // SAFETY: handle is a live shim output.
        let (np, nt) = unsafe {
            (
                stardec_tetgen_num_points(handle.0),
                stardec_tetgen_num_tets(handle.0),
            )
        };
        if np < 0 || nt < 0 {
            return Err(Error::stage(stage, "TetGen returned negative counts"));
        }
        let (np, nt) = (np as usize, nt as usize);
        let mut pts = vec![0.0f64; 3 * np];
        let mut tets = vec![0i32; 4 * nt];
        // SAFETY: buffers sized from the counts the shim reported.
        unsafe { stardec_tetgen_copy(handle.0, pts.as_mut_ptr(), tets.as_mut_ptr()) };
        drop(handle);
        drop(_guard);
        let positions: Vec<Point> = pts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let mut out = Vec::with_capacity(nt);
        for (t, c) in tets.chunks_exact(4).enumerate() {
            let mut tet = [0u32; 4];
            for k in 0..4 {
                if c[k] < 0 || c[k] as usize >= np {
                    return Err(Error::stage(
                        stage,
                        format!(
                            "TetGen returned tet {t} with vertex id {} out of range",
                            c[k]
                        ),
                    ));
                }
                tet[k] = c[k] as u32;
            }
            out.push(tet);
        }
        Ok(Raw {
            positions,
            tets: out,
        })
    }
}

#[cfg(not(feature = "tetgen"))]
mod backend {
    use super::Raw;
    use crate::error::{Error, Result};
    use crate::math::Point;

    pub(super) fn run(switches: &str, _: &[Point], _: &[[u32; 3]]) -> Result<Raw> {
        let what = if switches.contains('p') {
            "tetrahedralizing surface input"
        } else {
            "Delaunay tetrahedralization"
        };
        Err(Error::stage(
            "tetrahedralize",
            format!(
                "{what} needs TetGen, which this stardec was built without: rebuild with the \
                 default `tetgen` cargo feature (AGPL-3.0), or give a tet mesh as input"
            ),
        ))
    }
}

#[cfg(all(test, feature = "tetgen"))]
mod tests {
    use super::*;

    fn cube() -> Surface {
        let positions = (0..8)
            .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
            .collect();
        // Outward quads of the unit cube, vertex i = (x, y, z) bits.
        let quads = [
            [0, 2, 3, 1], // z = 0
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Surface {
            positions,
            triangles,
        }
    }

    #[test]
    fn cube_volume_and_boundary() {
        let s = cube();
        assert!((s.signed_volume() - 1.0).abs() < 1e-15);
        let m = tetrahedralize(&s, &Options::default()).unwrap();
        assert!((m.volume() - 1.0).abs() < 1e-12, "volume {}", m.volume());
        assert_eq!(&m.positions[..8], &s.positions[..]);
        assert!(m.tets.len() >= 5);
    }

    #[test]
    fn switches_render() {
        let o = Options::default();
        let s = o.switches(4.0).unwrap();
        assert_eq!(s, "pzQJYq1.414a6.666667e-5");
        let bad = Options {
            radius_edge_ratio: Some(0.5),
            ..Options::default()
        };
        assert!(matches!(bad.switches(1.0), Err(Error::Option(_))));
    }

    #[test]
    fn delaunay_of_cube_corners_and_centre() {
        let mut pts: Vec<Point> = cube().positions;
        pts.push([0.5, 0.5, 0.5]);
        let tets = delaunay(&pts).unwrap();
        let vol: f64 = tets
            .iter()
            .map(|t| {
                crate::math::tet_volume(
                    &pts[t[0] as usize],
                    &pts[t[1] as usize],
                    &pts[t[2] as usize],
                    &pts[t[3] as usize],
                )
            })
            .sum();
        assert!((vol - 1.0).abs() < 1e-12);
        // The centre is a vertex of the triangulation.
        assert!(tets.iter().any(|t| t.contains(&8)));
    }

    #[test]
    fn delaunay_rejects_coplanar_and_few_points() {
        let flat: Vec<Point> = (0..6).map(|i| [i as f64, (i * i) as f64, 0.0]).collect();
        assert!(delaunay(&flat).is_err());
        assert!(delaunay(&flat[..3]).is_err());
    }

    /// A "twisted bar": the icosphere (5120 triangles) mapped by `sign(x)·|x|^0.5` per axis,
    /// scaled to 2.5 × 0.5 × 0.35 and twisted by up to ±108° about x (0.6 π; twists of 0.65,
    /// 0.68, 0.72 and 0.75 π make TetGen 1.5 abort the process on an assertion, 0.55 and 0.7 π
    /// are meshed with the boundary kept).
    /// Valid (closed, not self-intersecting) but with cap triangles of angles up to ~170°.
    fn twisted_bar() -> Surface {
        let mut s = crate::shapes::ellipsoid(4, [1.0, 1.0, 1.0]);
        for p in &mut s.positions {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            let b: Vec<f64> = (0..3)
                .map(|k| (p[k] / r).signum() * (p[k] / r).abs().sqrt() * [2.5, 0.5, 0.35][k])
                .collect();
            let a = b[0] / 2.5 * std::f64::consts::PI * 0.6;
            *p = [
                b[0],
                b[1] * a.cos() - b[2] * a.sin(),
                b[1] * a.sin() + b[2] * a.cos(),
            ];
        }
        if s.signed_volume() < 0.0 {
            for t in &mut s.triangles {
                t.swap(1, 2);
            }
        }
        s
    }

    #[test]
    fn twisted_bar_boundary_steiner_points_are_named() {
        let mut s = twisted_bar();
        validate::surface(&mut s).expect("the twisted bar is a valid surface");
        let options = Options {
            radius_edge_ratio: None,
            max_volume: MaxVolume::Unbounded,
            ..Options::default()
        };
        // TetGen 1.5 leaves Steiner points on input edges of this surface; the error
        // must name them (before: "the boundary of TetGen's mesh differs ...").
        let msg = tetrahedralize(&s, &options).unwrap_err().to_string();
        assert!(msg.contains("Steiner point(s) on the surface"), "{msg}");
        assert!(msg.contains("splitting input edges ("), "{msg}");
        assert!(msg.contains("largest angle"), "{msg}");
        assert!(msg.contains("passed validation"), "{msg}");
    }

    #[test]
    fn boundary_mismatch_names_split_edges_and_triangles() {
        let s = cube();
        // Split the diagonal (0, 3) of the z = 0 face by a Steiner point 8.
        let mut got: Vec<[u32; 3]> = s.triangles[2..].iter().map(|t| canonical(*t)).collect();
        got.extend([[0, 2, 8], [2, 3, 8], [3, 1, 8], [1, 0, 8]].map(canonical));
        got.sort_unstable();
        let mut want: Vec<[u32; 3]> = s.triangles.iter().map(|t| canonical(*t)).collect();
        want.sort_unstable();
        let msg = boundary_mismatch(&s, &got, &want).to_string();
        assert!(msg.contains("left 1 Steiner point(s)"), "{msg}");
        assert!(msg.contains("splitting input edges (0, 3) of input triangles 0 (0, 2, 3; largest angle 90.0°), 1 (0, 3, 1; largest angle 90.0°) (14 boundary faces for 12 input triangles)"), "{msg}");
        // Without Steiner points (a flipped diagonal), the other message.
        let mut got: Vec<[u32; 3]> = s.triangles[2..].iter().map(|t| canonical(*t)).collect();
        got.extend([[0, 2, 1], [2, 3, 1]].map(canonical));
        got.sort_unstable();
        let msg = boundary_mismatch(&s, &got, &want).to_string();
        assert!(msg.contains("differs from the input surface (12 boundary faces for 12 input triangles; input triangles not on the boundary: 0 (0, 2, 3"), "{msg}");
    }
}
