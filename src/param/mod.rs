//! # Ball maps of star parts (paper §5)
//!
//! What it computes: for a star part `M` (a positively oriented, face-connected tet mesh that
//! is star-shaped with respect to a guard vertex `g` strictly inside its kernel) a
//! piecewise-linear map onto the solid unit ball,
//! `F(p) = w(p) · (p − g)/|p − g|`, `F(g) = 0`, where `w` is a harmonic radial coordinate with
//! `w(g) = 0` and `w = 1` on `∂M`:
//! - [`ball_map`]: `w` from the part's Green's function fitted by the method of fundamental
//!   solutions ([`mfs`]);
//! - [`fem_ball_map`]: `w` the linear-FEM harmonic function (cotangent stiffness, sparse
//!   Cholesky; [`fem`]), for comparison.
//!
//! Guarantees (checked, never assumed): boundary vertices land on the unit sphere
//! (normalized directions, `||F| − 1| ≤ 1e-9`; smoothing may slide them along it), interior
//! vertices strictly inside, and every
//! mapped tet is tested with the exact [`orient3d`]. When tets are inverted or flat they are
//! fixed for real ([`Fix`]): with directions fixed, the signed volume of a mapped tet is
//! linear in the inverse radii (see `repair`), so the radii of the offending vertices are moved
//! one at a time inside the interval that makes all their tets positive, then jointly by a
//! linear program (closest to the harmonic radii); tets that no radius can save are refined by
//! conforming edge bisection and re-mapped, round after round. This runs as a portfolio
//! (first with every interior edge between two boundary vertices bisected beforehand, then
//! without; each with three rules for the edge to split, [`EdgeRule`]; last two members with
//! *firm* LPs, [`Fix::FirmLp`], whose penalty on a violated tet constraint is 1e7 instead of
//! 1e4: the first pre-split again, then, for coarse meshes, every interior edge that has a
//! boundary end bisected), stopping at the first map without bad tets and else keeping the
//! best. The firm members exist for coarse, thin parts (cheburashka.msh parts 8 and 20:
//! 8 and 24 inverted tets left by the others, none by a firm member; parts 12 and 13 too)
//! and are reached only when the others fail: the firm first LP is up to 4× slower on large
//! parts. If tets are still bad (or the guard is on
//! the kernel's boundary) the guard vertex is moved to the Chebyshev centre of the kernel,
//! then to points between the guard and the centre, and everything is redone, keeping the
//! best map. When more than 1 % of the tets are bad before any fix, the unrepaired map from
//! the kernel's centre is compared first and used if it has less than half the bad tets (a
//! guard near the tip of a long part, where the guard choice may put it, is the usual cause
//! of thousands of repairs). All repairs of a part share one deterministic work budget
//! ([`Options::repair_budget`], in LP rows), so that a hard part stops early instead of
//! running the whole portfolio for minutes.
//!
//! Last resort ([`Options::fallback`]): when the harmonic map stays defective, the part's
//! tets are replaced by the (layered) cone from a kernel point over the part's own boundary
//! triangles, mapped radially (`cone`; [`Construction::Cone`]). For a part with a point
//! strictly inside every boundary face this is always bijective (each cone tet keeps its
//! orientation under radial projection; checked exactly on the rounded coordinates), so no
//! part of a certified decomposition is left without a map; [`BallMap::construction`] says
//! which parts got it.
//!
//! Frame: nothing depends on where the part sits or on its unit. The MFS fit works in
//! coordinates translated to the pole and scaled by the largest boundary distance, the
//! repairs on unit directions from the pole (differences of nearby coordinates, exact), the
//! kernel LP in coordinates normalized around the guard, and every decision is an exact
//! predicate on the part's own coordinates, which are never altered (tested on copies
//! translated by 1e3, 1e6 and scaled by 1e±3).
//!
//! Distortion ([`BallMap::distortion`]): minimum, 1st percentile and median of the scaled
//! Jacobian and of the volume ratio, and the symmetric Dirichlet energy, of the final map.
//! Once a map has every tet positive, its worst tets are smoothed ([`Options::smooth`],
//! recorded as [`Fix::Smooth`]): ball-side vertices other than the guard move one at a time
//! (those on the sphere sliding along it), each move kept only when every tet around it stays
//! positive and every boundary face around it keeps the origin strictly inside, by the exact
//! `orient3d` on the rounded coordinates. It guarantees no bound on the scaled Jacobian (the
//! param bench writes the minimum before and after smoothing to `benches/RESULTS.md`).
//!
//! Nothing is dropped or hidden: the
//! result counts the tets still inverted or flat ([`BallMap::inverted`], [`BallMap::flat`]) and
//! [`BallMap::success`] is false when any remain. [`verify()`] re-checks a map from the part
//! and the map alone.
//!
//! The per-part functions are pure and `Send`; parallelism over parts is the caller's, and
//! inside a part evaluation and checks run on rayon with results combined in a fixed order,
//! so the output does not depend on the thread count (only [`BallMap::seconds`] does).
//!
//! Cost (part with `n` tets, `b` boundary faces, `s` sources, `m ≈ 4s` fit points):
//! validation and adjacency O(n log n); MFS fit O(m·s²) per tried offset (and per pole
//! tried); evaluation O((n + b)·s); exact checks O(n); repairs bounded by the budget; the
//! cone fallback O(b·L) for `L` layers; FEM O(nnz(L)) for the Cholesky factor.

mod cone;
pub mod fem;
pub mod grid;
pub mod mfs;
mod repair;
mod smooth;
pub mod verify;

pub use mfs::{MfsField, Residuals};
pub use repair::EdgeRule;
pub use verify::{same_boundary, verify, verify_meshes, VerifyReport};

use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::kernel;
use crate::mesh::{sub, tet_volume, Point, TetMesh, NONE};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Options of [`ball_map`] and [`fem_ball_map`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Initial number of MFS sources (fewer for small parts: at most one per 8 boundary
    /// samples).
    pub sources: usize,
    /// Upper bound on the sources after adaptive additions near badly fitted points.
    pub max_sources: usize,
    /// Fit points per source (least squares is over-determined by this factor).
    pub fit_ratio: usize,
    /// Candidate source offsets, in units of the mean source spacing; the one with the
    /// smallest boundary error in a pilot fit is kept.
    pub offsets: Vec<f64>,
    /// Largest acceptable boundary error `|w − 1|`; above it sources are added.
    pub target_residual: f64,
    /// Rounds of adding sources near the worst-fitted boundary points (each a new, larger
    /// least-squares fit), run while the mean held-out error exceeds `target_residual` and
    /// kept only if it drops. Default 1, measured on the shared models (all parts; CPU
    /// seconds / mean held-out `|w − 1|`, 0 rounds → 1 round): cheburashka 2.2 / 0.151 →
    /// 2.6 / 0.041, armadillo 10.0 / 0.0122 → 12.3 / 0.0105, horse 4.4 / 0.021 → 4.5 / 0.019,
    /// rocker-arm 3.5 / 0.0139 → 4.2 / 0.0150. More rounds cost more and gained nothing.
    #[serde(default = "one_round")]
    pub source_rounds: usize,
    /// Fix inverted or flat tets (radial repair, then refinement). When false, the map is
    /// returned as computed, with its defects counted.
    pub repair: bool,
    /// Rounds of refinement (each splits one edge of every tet still bad, then repairs
    /// radii); stops early after 10 rounds without a new best, keeping the best map.
    pub max_refine_rounds: usize,
    /// Cap on vertices added by refinement; 0 means automatic (`vertices/10 + 1000`).
    pub max_added_vertices: usize,
    /// When the map stays defective after the fixes, or the guard is not strictly inside
    /// the kernel, retry with the guard vertex moved to the kernel's Chebyshev centre.
    pub move_guard: bool,
    /// When the harmonic map stays defective (and `repair` is on), replace it by the cone
    /// map from a kernel point over the part's boundary (always bijective for a strictly star
    /// part; see [`Construction::Cone`]).
    #[serde(default = "yes")]
    pub fallback: bool,
    /// Work budget of the repairs of one part, shared by the whole portfolio and every moved
    /// guard, in units of about one LP constraint row (see `repair::Budget`); when it is spent
    /// the repairs stop (and the cone fallback takes over). Deterministic, unlike a time
    /// limit. 0: no repair at all.
    #[serde(default = "default_repair_budget")]
    pub repair_budget: u64,
    /// Budget added per tet of the part (units as [`Options::repair_budget`]), so that a
    /// larger part gets proportionally more repair work before the cone takes over.
    #[serde(default = "default_repair_budget_per_tet")]
    pub repair_budget_per_tet: u64,
    /// Wall-clock safety net of the same budget, in seconds (0, the default: none). Results
    /// are deterministic for parts that do not reach it; one that does falls back to the
    /// cone map, recorded as [`Fix::BudgetSpent`]. Off by default: parts are mapped in
    /// parallel and a part's wall time includes the work its thread steals from others.
    #[serde(default = "default_repair_seconds")]
    pub repair_seconds: f64,
    /// Once the map is bijective, move the free vertices of its worst tets to raise their
    /// scaled Jacobian, keeping every tet positive (exact; see `smooth`). Default on.
    #[serde(default = "yes")]
    pub smooth: bool,
}

/// Default of [`Options::repair_seconds`].
pub const DEFAULT_REPAIR_SECONDS: f64 = 0.0;

fn default_repair_seconds() -> f64 {
    DEFAULT_REPAIR_SECONDS
}

/// Default of [`Options::repair_budget`].
pub const DEFAULT_REPAIR_BUDGET: u64 = 400_000;

fn default_repair_budget() -> u64 {
    DEFAULT_REPAIR_BUDGET
}

/// Default of [`Options::repair_budget_per_tet`]: sized so that a part of 30k tets spends at
/// most about 10 s in repairs (measured in the param bench).
pub const DEFAULT_REPAIR_BUDGET_PER_TET: u64 = 75;

fn default_repair_budget_per_tet() -> u64 {
    DEFAULT_REPAIR_BUDGET_PER_TET
}

fn yes() -> bool {
    true
}

fn one_round() -> usize {
    1
}

impl Default for Options {
    fn default() -> Self {
        Options {
            sources: 400,
            max_sources: 600,
            fit_ratio: 4,
            offsets: vec![0.5, 1.0],
            target_residual: 1e-2,
            source_rounds: 1,
            repair: true,
            max_refine_rounds: 40,
            max_added_vertices: 0,
            move_guard: true,
            fallback: true,
            repair_budget: DEFAULT_REPAIR_BUDGET,
            repair_budget_per_tet: default_repair_budget_per_tet(),
            repair_seconds: DEFAULT_REPAIR_SECONDS,
            smooth: true,
        }
    }
}

/// How `w` was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Green's function by the method of fundamental solutions.
    Mfs,
    /// Linear finite elements (cotangent stiffness).
    Fem,
}

/// A fix applied to reach a map without inverted or flat tets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Fix {
    /// Sources added near the worst-fitted boundary points.
    MoreSources { from: usize, to: usize },
    /// Radii of interior vertices moved (directions kept) to make their tets positive.
    RadialRepair {
        vertices_moved: usize,
        bad_before: usize,
        bad_after: usize,
    },
    /// Inverse radii of the vertices around bad tets chosen jointly by a linear program
    /// (closest to the harmonic values with every tet around them positive).
    JointRadialRepair {
        vertices_moved: usize,
        bad_before: usize,
        bad_after: usize,
    },
    /// The guard vertex moved to the Chebyshev centre of the part's kernel (intersected with
    /// the region keeping the guard's tets positive; `margin` is that ball's radius) or, when
    /// that map is defective too, to a point between the guard and the centre (`margin` is
    /// then its distance to the nearest boundary-face plane).
    MoveGuard { from: Point, to: Point, margin: f64 },
    /// Refinement ended worse than after round `to_round` (0: before any refinement); the
    /// map of that round (its mesh, splits and radii) is the one kept.
    Rollback {
        to_round: usize,
        bad_before: usize,
        bad_after: usize,
    },
    /// Every interior edge between two boundary vertices (the portfolio's last member: every
    /// interior edge with a boundary end) bisected before the repairs.
    SplitBoundaryPairs {
        edges_split: usize,
        bad_after: usize,
    },
    /// The refinement rule used (`attempt` counts from 0), recorded when the earlier rules
    /// of the portfolio left tets bad; the fixes that follow are this attempt's, restarted
    /// from the harmonic radii.
    OtherEdgeRule { rule: EdgeRule, attempt: usize },
    /// The joint LPs of this attempt (a last member of the portfolio) penalize violated tet
    /// constraints by `penalty` instead of the default 1e4, so that near-flat tets are not
    /// left inverted to save radius moves.
    FirmLp { penalty: f64 },
    /// The harmonic map was left with `bad_left` inverted or flat tets (or its repairs ran
    /// out of budget): the cone fallback ([`Construction::Cone`]) replaced it.
    ConeFallback { bad_left: usize, layers: usize },
    /// The cone map's boundary triangulation was relaxed on the sphere before smoothing (the
    /// inner layers following it on their rays), which gave the larger smallest scaled
    /// Jacobian.
    ConeRelax,
    /// The repair budget ([`Options::repair_budget`]) was spent; the portfolio stopped there.
    BudgetSpent { units: u64 },
    /// The free vertices of the worst tets of the bijective map moved to raise the smallest
    /// scaled Jacobian from `min_before` to `min_after` (every tet kept positive, exactly).
    Smooth {
        vertices_moved: usize,
        min_before: f64,
        min_after: f64,
    },
    /// Conforming edge bisection of tets no radius could fix, then re-mapping (followed by
    /// radial repairs).
    Refine {
        round: usize,
        edges_split: usize,
        bad_before: usize,
        bad_after: usize,
    },
}

/// Minimum and mean of a per-tet quantity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MinMean {
    pub min: f64,
    pub mean: f64,
}

/// Minimum, 1st percentile and median of a per-tet quantity (the sorted values at ranks
/// `0`, `⌊0.01·(n−1)⌋` and `⌊(n−1)/2⌋`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    pub min: f64,
    pub p01: f64,
    pub median: f64,
}

impl Quantiles {
    /// Of `values` (NaN sorts last; an empty slice gives zeros).
    pub fn of(values: &[f64]) -> Quantiles {
        if values.is_empty() {
            return Quantiles::default();
        }
        let mut v = values.to_vec();
        v.sort_by(|a, b| a.total_cmp(b));
        let n = v.len() - 1;
        Quantiles {
            min: v[0],
            p01: v[n / 100],
            median: v[n / 2],
        }
    }
}

/// The distribution of the distortion of a map (measurement only).
///
/// The symmetric Dirichlet energy of a tet is `|J|²_F + |J⁻¹|²_F` for the Jacobian `J` of
/// the affine map from the original tet (scaled so that the part has the volume of its
/// image) to the mapped tet: 6 for a rigid motion, large for a distorted tet, infinite for a
/// flat or inverted one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Distortion {
    /// Scaled Jacobian of the mapped tets (1 for a regular tet).
    pub scaled_jacobian: Quantiles,
    /// Per-tet `(mapped volume / total mapped) / (original volume / total original)`.
    pub volume_ratio: Quantiles,
    /// Symmetric Dirichlet energy: mean weighted by original volume, and the maximum.
    pub symmetric_dirichlet_mean: f64,
    pub symmetric_dirichlet_max: f64,
}

/// How the mapped mesh was made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Construction {
    /// The part's own tets (possibly refined by edge bisection), mapped by `F = w·u`.
    #[default]
    Harmonic,
    /// The last resort: the part's boundary triangles coned from a kernel point
    /// ([`BallMap::guard_position`]), cut into `layers` layers at `t = ratio^k` (see
    /// `cone`); the mapped mesh replaces the part's tets (same boundary triangles, same
    /// solid) and its original-space positions are [`BallMap::mesh_positions`].
    Cone { layers: usize, ratio: f64 },
}

/// The ball map of one part (plain data).
///
/// Vertex ids: `0..part.positions.len()` are the part's vertices in its order; refinement
/// appends vertices, the `k`-th being the midpoint of edge `splits[k]` (ids in the mesh at
/// that moment). `tets` are the tets actually mapped (equal to the part's when `splits` is
/// empty); `parent[t]` is the part tet that contains `tets[t]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallMap {
    pub method: Method,
    pub guard_vertex: u32,
    /// Position of the guard vertex used for the map: the part's, unless a
    /// [`Fix::MoveGuard`] moved it (the part is then to be read with this position).
    pub guard_position: Point,
    /// Ball coordinates of every vertex.
    pub positions: Vec<Point>,
    /// Edge bisections applied by refinement, in order.
    pub splits: Vec<[u32; 2]>,
    pub tets: Vec<[u32; 4]>,
    /// Empty for [`Construction::Cone`] (its tets are not inside single part tets).
    pub parent: Vec<u32>,
    /// Boundary residual `|w − 1|` of the MFS fit (None for FEM, exact on vertices).
    pub residuals: Option<Residuals>,
    /// Inverted (negative) and flat (zero volume) mapped tets before any fix.
    pub initial_inverted: usize,
    pub initial_flat: usize,
    /// Inverted and flat mapped tets of the final map (exact `orient3d`).
    pub inverted: usize,
    pub flat: usize,
    /// Ids (in `tets`) of the tets still inverted or flat.
    pub bad_tets: Vec<u32>,
    /// Interior vertices where the computed `w` was outside `(0, 1)` (before fixes).
    pub w_out_of_range: usize,
    /// Interior vertices where `w` does not increase along the ray from the guard (MFS:
    /// radial derivative ≤ 0; FEM: not measured, 0).
    pub nonmonotone_vertices: usize,
    /// Largest `||F(v)| − 1|` over boundary vertices.
    pub sphere_error: f64,
    /// Largest `|F(v)|` over all vertices.
    pub max_radius: f64,
    /// Per-tet `(mapped volume / total mapped) / (original volume / total original)`.
    pub volume_ratio: MinMean,
    /// Scaled Jacobian of the mapped tets (1 for a regular tet).
    pub scaled_jacobian: MinMean,
    /// MFS sources used (0 for FEM).
    pub sources: usize,
    /// MFS source offset chosen, in units of the source spacing (0 for FEM).
    pub offset: f64,
    pub fixes: Vec<Fix>,
    /// Wall time of the call.
    pub seconds: f64,
    /// The fitted radial coordinate (MFS), to evaluate `w` anywhere in the part.
    pub field: Option<MfsField>,
    /// No inverted or flat tet, boundary on the sphere within 1e-9, all vertices in the
    /// closed unit ball.
    pub success: bool,
    /// How the mapped mesh was made (the harmonic map of the part's tets, or the cone
    /// fallback).
    #[serde(default)]
    pub construction: Construction,
    /// Original-space positions of the mapped mesh when it is not a refinement of the part
    /// ([`Construction::Cone`]: vertex 0 is the apex); empty otherwise.
    #[serde(default)]
    pub mesh_positions: Vec<Point>,
    /// Distribution of the distortion.
    #[serde(default)]
    pub distortion: Distortion,
}

impl BallMap {
    /// The id of the guard (the point mapped to the origin) in the mapped mesh.
    pub fn mesh_guard_vertex(&self) -> u32 {
        match self.construction {
            Construction::Harmonic => self.guard_vertex,
            Construction::Cone { .. } => 0,
        }
    }
}

/// A validated part: boundary, star certificate.
pub(crate) struct Prepared<'a> {
    pub part: &'a TetMesh,
    pub guard: u32,
    pub pole: Point,
    pub is_boundary: Vec<bool>,
    /// Outward boundary triangles (part vertex ids).
    pub boundary_triangles: Vec<[u32; 3]>,
    /// `(tet, local face)` of each boundary triangle.
    pub boundary_faces: Vec<(u32, u8)>,
}

/// Tolerance on `||F| − 1|` for boundary vertices and on `|F| ≤ 1` for all vertices.
pub const SPHERE_TOLERANCE: f64 = 1e-9;

/// Radii before any repair: 0 at the guard, 1 on the part's boundary, `interior(v)` at every
/// other vertex `v` (in parallel).
pub(crate) fn initial_radii(prep: &Prepared, interior: impl Fn(usize) -> f64 + Sync) -> Vec<f64> {
    (0..prep.part.positions.len())
        .into_par_iter()
        .map(|v| {
            if v as u32 == prep.guard {
                0.0
            } else if prep.is_boundary[v] {
                1.0
            } else {
                interior(v)
            }
        })
        .collect()
}

/// Validate a part and its guard, including the exact star certificate. Errors name the
/// element at fault.
pub(crate) fn prepare(part: &TetMesh, guard_vertex: u32) -> Result<Prepared<'_>> {
    let prep = validate_part(part, guard_vertex)?;
    star_certificate(&prep)?;
    Ok(prep)
}

/// Validate a part and its guard, without the star certificate.
pub(crate) fn validate_part(part: &TetMesh, guard_vertex: u32) -> Result<Prepared<'_>> {
    crate::mesh::validate::check_tet_indices(part)?;
    if part.tets.is_empty() {
        return Err(Error::invalid("part", "the part has no tets"));
    }
    let nv = part.positions.len();
    if guard_vertex as usize >= nv {
        return Err(Error::invalid(
            "part",
            format!("guard vertex {guard_vertex} is out of range ({nv} vertices)"),
        ));
    }
    if let Some(v) = part
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::invalid(
            "part",
            format!("vertex {v} has a non-finite coordinate"),
        ));
    }
    let bad = (0..part.tets.len()).into_par_iter().find_first(|&t| {
        let c = part.corners(t);
        orient3d(c[0], c[1], c[2], c[3]) != Sign::Positive
    });
    if let Some(t) = bad {
        return Err(Error::invalid(
            "part",
            format!("tet {t} {:?} is not positively oriented", part.tets[t]),
        ));
    }
    let mut used = vec![false; nv];
    for t in &part.tets {
        for &v in t {
            used[v as usize] = true;
        }
    }
    if let Some(v) = used.iter().position(|&u| !u) {
        return Err(Error::invalid(
            "part",
            format!("vertex {v} is not used by any tet (parts must be compacted)"),
        ));
    }
    let adj = part.adjacency()?;
    // Face-connectedness.
    let mut seen = vec![false; part.tets.len()];
    let mut stack = vec![0usize];
    seen[0] = true;
    let mut count = 1;
    while let Some(t) = stack.pop() {
        for &n in &adj.neighbors[t] {
            if n != NONE && !seen[n as usize] {
                seen[n as usize] = true;
                count += 1;
                stack.push(n as usize);
            }
        }
    }
    if count != part.tets.len() {
        let t = seen.iter().position(|&s| !s).unwrap_or(0);
        return Err(Error::invalid(
            "part",
            format!("the part is not face-connected (tet {t} is not reachable from tet 0)"),
        ));
    }
    let mut is_boundary = vec![false; nv];
    let mut boundary_triangles = Vec::with_capacity(adj.boundary_faces.len());
    for &(t, i) in &adj.boundary_faces {
        let f = part.face(t as usize, i as usize);
        for &v in &f {
            is_boundary[v as usize] = true;
        }
        boundary_triangles.push(f);
    }
    if is_boundary[guard_vertex as usize] {
        return Err(Error::stage(
            "param",
            format!(
                "guard vertex {guard_vertex} lies on the part boundary; it must be strictly inside the kernel"
            ),
        ));
    }
    let pole = part.positions[guard_vertex as usize];
    Ok(Prepared {
        part,
        guard: guard_vertex,
        pole,
        is_boundary,
        boundary_triangles,
        boundary_faces: adj.boundary_faces,
    })
}

/// The exact star certificate: the guard strictly on the inner side of every boundary face.
pub(crate) fn star_certificate(prep: &Prepared<'_>) -> Result<()> {
    let part = prep.part;
    let pole = prep.pole;
    let guard_vertex = prep.guard;
    let boundary_triangles = &prep.boundary_triangles;
    let violations = kernel::not_strictly_inside(&part.positions, boundary_triangles, &pole);
    if let Some(&k) = violations.first() {
        let f = boundary_triangles[k];
        let (t, i) = prep.boundary_faces[k];
        let s = kernel::side(&part.positions, &f, &pole);
        return Err(Error::stage(
            "param",
            format!(
                "the part is not star-shaped with respect to guard vertex {guard_vertex}: {} of {} boundary faces do not have it strictly on their inner side (first: face {:?} = local face {i} of tet {t}, guard {})",
                violations.len(),
                boundary_triangles.len(),
                f,
                if s == Sign::Zero { "on its plane" } else { "on its outer side" }
            ),
        ));
    }
    Ok(())
}

/// Unit direction from `pole` to `p` (`[0; 3]` at the pole).
#[inline]
pub(crate) fn direction(p: &Point, pole: &Point) -> Point {
    let d = sub(p, pole);
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if n == 0.0 {
        [0.0; 3]
    } else {
        [d[0] / n, d[1] / n, d[2] / n]
    }
}

/// Exact orientation class of a mapped tet.
#[inline]
pub(crate) fn tet_sign(pos: &[Point], t: &[u32; 4]) -> Sign {
    orient3d(
        &pos[t[0] as usize],
        &pos[t[1] as usize],
        &pos[t[2] as usize],
        &pos[t[3] as usize],
    )
}

/// Count inverted and flat tets (exact) and list the bad ones, in increasing order.
pub(crate) fn classify(pos: &[Point], tets: &[[u32; 4]]) -> (usize, usize, Vec<u32>) {
    let signs: Vec<Sign> = tets.par_iter().map(|t| tet_sign(pos, t)).collect();
    let mut inv = 0;
    let mut flat = 0;
    let mut bad = Vec::new();
    for (i, s) in signs.iter().enumerate() {
        match s {
            Sign::Negative => {
                inv += 1;
                bad.push(i as u32);
            }
            Sign::Zero => {
                flat += 1;
                bad.push(i as u32);
            }
            Sign::Positive => {}
        }
    }
    (inv, flat, bad)
}

/// Map the part with the MFS Green's-function radial coordinate. See the module doc.
///
/// ```
/// use stardec::{decompose, param, pipeline, progress::Progress, shapes, tetrahedralize};
/// let mesh = tetrahedralize::tetrahedralize(&shapes::cube(1), &Default::default()).unwrap();
/// let d = decompose::decompose(&mesh, &[[0.5, 0.5, 0.5]], &Default::default(), &Progress::hidden())
///     .unwrap();
/// let (part, global) = pipeline::part_mesh(&d.mesh, &d.part_of_tet, 0);
/// let guard = global.binary_search(&d.parts[0].guard_vertex).unwrap() as u32;
/// let map = param::ball_map(&part, guard, &Default::default()).unwrap();
/// assert!(map.success && map.inverted == 0);
/// ```
///
/// `guard_vertex` is the id (in `part`) of the guard. Errors: invalid part, guard not
/// strictly inside the kernel (the part is then not star-shaped with respect to it), or a
/// failed fit. Remaining inverted tets are not an error: see [`BallMap::success`].
pub fn ball_map(part: &TetMesh, guard_vertex: u32, options: &Options) -> Result<BallMap> {
    run(part, guard_vertex, options, Method::Mfs)
}

/// Map the part with the linear-FEM harmonic radial coordinate (for comparison with
/// [`ball_map`]): `w` solves the cotangent-Laplacian system with `w = 0` at the guard and
/// `w = 1` on the boundary. Same checks and fixes as [`ball_map`] (refinement interpolates `w`
/// linearly, i.e. evaluates the FEM solution at the new vertex).
pub fn fem_ball_map(part: &TetMesh, guard_vertex: u32, options: &Options) -> Result<BallMap> {
    run(part, guard_vertex, options, Method::Fem)
}

/// The harmonic map ([`run_harmonic`]); when it stays defective and `options.fallback`, the
/// cone fallback.
fn run(part: &TetMesh, guard: u32, options: &Options, method: Method) -> Result<BallMap> {
    let start = Instant::now();
    let harmonic = run_harmonic(part, guard, options, method);
    if !options.fallback || !options.repair {
        return harmonic;
    }
    let harmonic = match harmonic {
        Ok(m) if m.success => return Ok(m),
        other => other,
    };
    let prep = validate_part(part, guard)?;
    // An error stays an error unless the part is star-shaped with respect to its guard (then
    // only the fit failed, and the cone from the guard is a map).
    if harmonic.is_err() && star_certificate(&prep).is_err() {
        return harmonic;
    }
    let Some(mut m) = cone_fallback(&prep, harmonic.as_ref().ok(), options.smooth) else {
        return harmonic;
    };
    m.seconds = start.elapsed().as_secs_f64();
    Ok(m)
}

/// The best cone map of a part (apex at the kernel's Chebyshev centre, else at the guard;
/// layered, else a plain cone), if one has every tet positive; `harmonic` is the defective
/// map it replaces (its fit and fixes are kept for the record).
pub(crate) fn cone_fallback(
    prep: &Prepared<'_>,
    harmonic: Option<&BallMap>,
    smooth: bool,
) -> Option<BallMap> {
    let mut apexes = Vec::new();
    if let Some((c, _)) =
        kernel::guard_region_centre(prep.part, prep.guard, &prep.boundary_triangles)
    {
        apexes.push(c);
    }
    if !apexes.contains(&prep.pole) {
        apexes.push(prep.pole);
    }
    let (layers, ratio) = cone::default_layers(prep.part.tets.len(), prep.boundary_triangles.len());
    for apex in apexes {
        // The apex must be strictly on the inner side of every boundary face (exact).
        if !kernel::strictly_inside(&prep.part.positions, &prep.boundary_triangles, &apex) {
            continue;
        }
        let mut tried = vec![(layers, ratio)];
        if layers > 1 {
            tried.push((1, ratio));
        }
        for (l, r) in tried {
            let Some(c) = cone::build(
                &prep.part.positions,
                &prep.boundary_triangles,
                &apex,
                &cone::layer_params(l, r),
            ) else {
                continue;
            };
            let m = cone_ball_map(prep, harmonic, apex, c, l, r, smooth);
            if m.success {
                return Some(m);
            }
        }
    }
    None
}

/// The [`BallMap`] of a cone mesh (exact classification, statistics).
fn cone_ball_map(
    prep: &Prepared<'_>,
    harmonic: Option<&BallMap>,
    apex: Point,
    cone: cone::Cone,
    layers: usize,
    ratio: f64,
    smooth: bool,
) -> BallMap {
    let tets = cone.mesh.tets;
    let mut ball = cone.ball;
    let n_boundary = (ball.len() - 1) / layers;
    let mut fixes = harmonic.map_or_else(Vec::new, |h| h.fixes.clone());
    fixes.push(Fix::ConeFallback {
        bad_left: harmonic.map_or(0, |h| h.inverted + h.flat),
        layers,
    });
    if smooth && classify(&ball, &tets).2.is_empty() {
        // The apex and the outermost layer (the part's boundary, on the sphere) stay.
        let free: Vec<bool> = (0..ball.len()).map(|v| v > n_boundary).collect();
        let sphere: Vec<bool> = (0..ball.len())
            .map(|v| (1..=n_boundary).contains(&v))
            .collect();
        // Also from the boundary's relaxed spherical triangulation (inner layers on their
        // rays; only when every rounded tet is positive): the smoothed map with the larger
        // smallest scaled Jacobian is kept (ties: the radial one).
        let mut relaxed = ball.clone();
        let params = cone::layer_params(layers, ratio);
        let relaxed_ok = cone::relax_sphere(&mut relaxed, &cone.faces, n_boundary, &params) > 0
            && classify(&relaxed, &tets).2.is_empty();
        let fix = smoothed(&mut ball, &tets, &free, &sphere);
        if relaxed_ok {
            let fix_relaxed = smoothed(&mut relaxed, &tets, &free, &sphere);
            if min_quality(&relaxed, &tets) > min_quality(&ball, &tets) {
                ball = relaxed;
                fixes.push(Fix::ConeRelax);
                fixes.extend(fix_relaxed);
            } else {
                fixes.extend(fix);
            }
        } else {
            fixes.extend(fix);
        }
    }
    let (inverted, flat, bad_tets) = classify(&ball, &tets);
    let stats = distortion(&cone.mesh.positions, &ball, &tets);
    let mut sphere_error = 0.0f64;
    let mut max_radius = 0.0f64;
    for (v, p) in ball.iter().enumerate() {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        max_radius = max_radius.max(r);
        if (1..=n_boundary).contains(&v) {
            sphere_error = sphere_error.max((r - 1.0).abs());
        }
    }
    let success = inverted == 0
        && flat == 0
        && sphere_error <= SPHERE_TOLERANCE
        && max_radius <= 1.0 + SPHERE_TOLERANCE;
    BallMap {
        method: harmonic.map_or(Method::Mfs, |h| h.method),
        guard_vertex: prep.guard,
        guard_position: apex,
        positions: ball,
        splits: Vec::new(),
        tets,
        parent: Vec::new(),
        residuals: harmonic.and_then(|h| h.residuals),
        initial_inverted: harmonic.map_or(0, |h| h.initial_inverted),
        initial_flat: harmonic.map_or(0, |h| h.initial_flat),
        inverted,
        flat,
        bad_tets,
        w_out_of_range: harmonic.map_or(0, |h| h.w_out_of_range),
        nonmonotone_vertices: harmonic.map_or(0, |h| h.nonmonotone_vertices),
        sphere_error,
        max_radius,
        volume_ratio: stats.0,
        scaled_jacobian: stats.1,
        sources: harmonic.map_or(0, |h| h.sources),
        offset: harmonic.map_or(0.0, |h| h.offset),
        fixes,
        seconds: 0.0,
        field: None,
        success,
        construction: Construction::Cone { layers, ratio },
        mesh_positions: cone.mesh.positions,
        distortion: stats.2,
    }
}

/// Map, and when the map stays defective (or the guard is not strictly inside the kernel)
/// and `options.move_guard`, retry with the guard moved to the kernel's Chebyshev centre;
/// keep the better map.
fn run_harmonic(part: &TetMesh, guard: u32, options: &Options, method: Method) -> Result<BallMap> {
    let start = Instant::now();
    check_options(options)?;
    let units = if options.repair_budget == 0 {
        0
    } else {
        options.repair_budget.saturating_add(
            options
                .repair_budget_per_tet
                .saturating_mul(part.tets.len() as u64),
        )
    };
    let budget = repair::Budget::new(units, options.repair_seconds);
    let mut best = run_poles(part, guard, options, method, &budget)?;
    if budget.exhausted() && !best.success {
        best.fixes.push(Fix::BudgetSpent { units });
    }
    best.seconds = start.elapsed().as_secs_f64();
    Ok(best)
}

/// [`run_harmonic`] with the budget.
fn run_poles(
    part: &TetMesh,
    guard: u32,
    options: &Options,
    method: Method,
    budget: &repair::Budget,
) -> Result<BallMap> {
    let start = Instant::now();
    let prep = validate_part(part, guard)?;
    let star = star_certificate(&prep);
    let centred;
    let first = match star {
        Ok(()) => {
            let (m, c) = if options.repair && options.move_guard && method == Method::Mfs {
                centred_first(&prep, options, budget)?
            } else {
                (map_once(&prep, options, method, budget)?, false)
            };
            centred = c;
            if m.success || !options.repair || !options.move_guard || budget.exhausted() {
                let mut m = m;
                m.seconds = start.elapsed().as_secs_f64();
                return Ok(m);
            }
            Some(m)
        }
        Err(e) => {
            if !options.move_guard {
                return Err(e);
            }
            let moved = moved_guard(&prep);
            let Some((moved_part, margin)) = moved else {
                return Err(e);
            };
            let mprep = prepare(&moved_part, guard).map_err(|_| e)?;
            let mut m = map_once(&mprep, options, method, budget)?;
            m.fixes.insert(
                0,
                Fix::MoveGuard {
                    from: prep.pole,
                    to: mprep.pole,
                    margin,
                },
            );
            m.guard_position = mprep.pole;
            m.seconds = start.elapsed().as_secs_f64();
            return Ok(m);
        }
    };
    let first = first.expect("set above");
    let mut best = first;
    // Other poles, while the map stays defective: the kernel's Chebyshev centre `c`, then
    // points between the guard `g` and `c` (inside the kernel, which is convex; each is
    // re-certified exactly). A different pole changes every direction, and with them the
    // configurations that no radius or split could fix.
    if let Some((centre_part, margin)) = moved_guard(&prep) {
        let c = centre_part.positions[guard as usize];
        let g = prep.pole;
        for t in [1.0, 0.5, 0.25, 0.75] {
            if best.success || budget.exhausted() {
                break;
            }
            if t == 1.0 && centred {
                continue;
            }
            let mut moved_part = centre_part.clone();
            moved_part.positions[guard as usize] = if t == 1.0 {
                c
            } else {
                [
                    g[0] + t * (c[0] - g[0]),
                    g[1] + t * (c[1] - g[1]),
                    g[2] + t * (c[2] - g[2]),
                ]
            };
            let Ok(mprep) = prepare(&moved_part, guard) else {
                continue;
            };
            let Ok(mut m) = map_once(&mprep, options, method, budget) else {
                continue;
            };
            if m.inverted + m.flat < best.inverted + best.flat || (m.success && !best.success) {
                let mut fixes = best.fixes.clone();
                fixes.push(Fix::MoveGuard {
                    from: prep.pole,
                    to: mprep.pole,
                    margin: if t == 1.0 {
                        margin
                    } else {
                        plane_margin(&mprep)
                    },
                });
                fixes.append(&mut m.fixes);
                m.fixes = fixes;
                m.guard_position = mprep.pole;
                best = m;
            }
        }
    }
    best.seconds = start.elapsed().as_secs_f64();
    Ok(best)
}

/// Share of the tets (1 in `POOR_POLE`) inverted or flat before any fix above which the map
/// is also tried from the kernel's Chebyshev centre.
const POOR_POLE: usize = 100;

/// The pole decides most of the map: a guard near the tip of a long part (where the guard
/// choice put it, which depends on the tet mesh and on the solid's position and unit) gives a
/// poor fit and thousands of tets to repair where the kernel's Chebyshev centre needs few.
/// When more than 1 in [`POOR_POLE`] tets are bad before any fix, the unrepaired maps from
/// the guard and from the centre are compared, and when the centre's has less than half the
/// bad tets the map is made from there (recorded as [`Fix::MoveGuard`]). `None`: keep the
/// guard. Cost: one or two extra fits, only for such parts.
fn centred_first(
    prep: &Prepared<'_>,
    options: &Options,
    budget: &repair::Budget,
) -> Result<(BallMap, bool)> {
    let probe = Options {
        repair: false,
        ..options.clone()
    };
    let fit_g = fit_mfs(prep, options)?;
    let at_guard = map_with_fit(prep, fit_g.clone(), &probe, budget);
    let bad_g = at_guard.inverted + at_guard.flat;
    if bad_g == 0 {
        // Nothing to repair: the unrepaired map is the map.
        return Ok((at_guard, false));
    }
    let keep = |fit_g: mfs::Fit| Ok((map_with_fit(prep, fit_g, options, budget), false));
    if bad_g * POOR_POLE <= prep.part.tets.len() {
        return keep(fit_g);
    }
    let Some((centre_part, margin)) = moved_guard(prep) else {
        return keep(fit_g);
    };
    let Ok(cprep) = prepare(&centre_part, prep.guard) else {
        return keep(fit_g);
    };
    let Ok(fit_c) = fit_mfs(&cprep, options) else {
        return keep(fit_g);
    };
    let at_centre = map_with_fit(&cprep, fit_c.clone(), &probe, budget);
    if 2 * (at_centre.inverted + at_centre.flat) >= bad_g {
        return keep(fit_g);
    }
    let mut m = if at_centre.success {
        at_centre
    } else {
        map_with_fit(&cprep, fit_c, options, budget)
    };
    m.fixes.insert(
        0,
        Fix::MoveGuard {
            from: prep.pole,
            to: cprep.pole,
            margin,
        },
    );
    m.guard_position = cprep.pole;
    Ok((m, true))
}

/// Distance from the pole to the nearest plane of a boundary face (a measurement, not a
/// decision: the exact star certificate decides).
fn plane_margin(prep: &Prepared<'_>) -> f64 {
    let pos = &prep.part.positions;
    prep.boundary_triangles
        .iter()
        .map(|f| {
            let a = &pos[f[0] as usize];
            let n = crate::math::tri_normal(a, &pos[f[1] as usize], &pos[f[2] as usize]);
            let len = crate::mesh::dot(&n, &n).sqrt();
            (crate::mesh::dot(&n, &sub(&prep.pole, a)) / len).abs()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The part with its guard moved to the Chebyshev centre of its feasible region, and the
/// radius of the ball around it, when that region has an interior.
fn moved_guard(prep: &Prepared<'_>) -> Option<(TetMesh, f64)> {
    let (c, radius) = kernel::guard_region_centre(prep.part, prep.guard, &prep.boundary_triangles)?;
    if c == prep.pole {
        return None;
    }
    let mut moved = prep.part.clone();
    moved.positions[prep.guard as usize] = c;
    Some((moved, radius))
}

/// One map with the guard where it is (the part already validated and certified).
fn map_once(
    prep: &Prepared<'_>,
    options: &Options,
    method: Method,
    budget: &repair::Budget,
) -> Result<BallMap> {
    match method {
        Method::Mfs => map_once_mfs(prep, options, budget),
        Method::Fem => map_once_fem(prep, options, budget),
    }
}

/// The MFS fit settings that `options` ask for.
pub(crate) fn fit_settings(options: &Options) -> mfs::FitSettings {
    mfs::FitSettings {
        sources: options.sources,
        max_sources: options.max_sources,
        fit_ratio: options.fit_ratio,
        offsets: options.offsets.clone(),
        target_residual: options.target_residual,
        source_rounds: options.source_rounds,
    }
}

fn map_once_mfs(
    prep: &Prepared<'_>,
    options: &Options,
    budget: &repair::Budget,
) -> Result<BallMap> {
    let fit = fit_mfs(prep, options)?;
    Ok(map_with_fit(prep, fit, options, budget))
}

fn fit_mfs(prep: &Prepared<'_>, options: &Options) -> Result<mfs::Fit> {
    mfs::fit(
        &prep.part.positions,
        &prep.boundary_triangles,
        &prep.pole,
        &fit_settings(options),
    )
}

/// The MFS map with a given fit: radii, exact check, fixes, statistics.
fn map_with_fit(
    prep: &Prepared<'_>,
    fit: mfs::Fit,
    options: &Options,
    budget: &repair::Budget,
) -> BallMap {
    let part = prep.part;
    let guard_vertex = prep.guard;
    let field = fit.field;
    let mut fixes = Vec::new();
    if field.sources.len() > fit.initial_sources {
        fixes.push(Fix::MoreSources {
            from: fit.initial_sources,
            to: field.sources.len(),
        });
    }
    let radii = initial_radii(prep, |v| field.w(&part.positions[v]));
    let nonmonotone = (0..part.positions.len())
        .into_par_iter()
        .filter(|&v| {
            v as u32 != guard_vertex
                && !prep.is_boundary[v]
                && field
                    .radial_derivative(&part.positions[v])
                    .partial_cmp(&0.0)
                    != Some(std::cmp::Ordering::Greater)
        })
        .count();
    let mut map = finish(
        prep,
        Method::Mfs,
        radii,
        &|p: &Point, _ra: f64, _rb: f64| field.w(p),
        options,
        fixes,
        budget,
    );
    map.residuals = Some(fit.residuals);
    map.nonmonotone_vertices = nonmonotone;
    map.sources = field.sources.len();
    map.offset = fit.offset;
    map.field = Some(field);
    map
}

fn map_once_fem(
    prep: &Prepared<'_>,
    options: &Options,
    budget: &repair::Budget,
) -> Result<BallMap> {
    let w = fem::harmonic_radial(prep.part, &prep.is_boundary, prep.guard)?;
    Ok(finish(
        prep,
        Method::Fem,
        w,
        &|_p: &Point, ra: f64, rb: f64| 0.5 * (ra + rb),
        options,
        Vec::new(),
        budget,
    ))
}

fn check_options(o: &Options) -> Result<()> {
    if o.sources < 4 {
        return Err(Error::Option(format!(
            "param sources must be at least 4, got {}",
            o.sources
        )));
    }
    if o.fit_ratio < 2 {
        return Err(Error::Option(format!(
            "param fit_ratio must be at least 2, got {}",
            o.fit_ratio
        )));
    }
    if o.target_residual.is_nan() || o.target_residual <= 0.0 {
        return Err(Error::Option(
            "param target_residual must be positive".into(),
        ));
    }
    Ok(())
}

/// Radii → map, exact check, fixes, statistics.
fn finish(
    prep: &Prepared<'_>,
    method: Method,
    radii: Vec<f64>,
    new_radius: &(dyn Fn(&Point, f64, f64) -> f64 + Sync),
    options: &Options,
    mut fixes: Vec<Fix>,
    budget: &repair::Budget,
) -> BallMap {
    let part = prep.part;
    let w_out_of_range = (0..radii.len())
        .filter(|&v| {
            v as u32 != prep.guard && !prep.is_boundary[v] && !(radii[v] > 0.0 && radii[v] < 1.0)
        })
        .count();
    let mut state = repair::State::new(prep, radii.clone());
    let (initial_inverted, initial_flat, bad) = classify(&state.mapped, &state.mesh.tets);
    if options.repair && !bad.is_empty() && !budget.exhausted() {
        let max_added = if options.max_added_vertices == 0 {
            part.positions.len() / 10 + 1000
        } else {
            options.max_added_vertices
        };
        // The refinement rules are a portfolio: each fixes parts the others do not, so the
        // next is tried (from the harmonic radii again) while tets stay bad; the map with the
        // fewest bad tets is kept (the earlier rule on ties).
        let mut first = Some(state);
        let mut best: Option<(repair::State, Vec<Fix>, usize)> = None;
        use repair::{PreSplit, FIRM_LP_PENALTY, LP_PENALTY};
        let mut attempts: Vec<(repair::EdgeRule, PreSplit, f64)> =
            [PreSplit::FixedPairs, PreSplit::None]
                .into_iter()
                .flat_map(|pre| {
                    repair::EdgeRule::ALL
                        .into_iter()
                        .map(move |r| (r, pre, LP_PENALTY))
                })
                .collect();
        // Last, with firm LPs (slower, see `FIRM_LP_PENALTY`): the first pre-split, then, for
        // coarse meshes, every interior edge with a boundary end bisected.
        for pre in [PreSplit::FixedPairs, PreSplit::BoundaryAdjacent] {
            attempts.push((repair::EdgeRule::BoundaryFaceFirst, pre, FIRM_LP_PENALTY));
        }
        for (attempt, &(rule, presplit, penalty)) in attempts.iter().enumerate() {
            if budget.exhausted() {
                break;
            }
            let mut trial = first
                .take()
                .unwrap_or_else(|| repair::State::new(prep, radii.clone()));
            trial.edge_rule = rule;
            trial.lp_penalty = penalty;
            let mut trial_fixes = Vec::new();
            if attempt > 0 {
                trial_fixes.push(Fix::OtherEdgeRule { rule, attempt });
            }
            if penalty != LP_PENALTY {
                trial_fixes.push(Fix::FirmLp { penalty });
            }
            let mut bad = bad.clone();
            if presplit != PreSplit::None {
                let n = trial.presplit(presplit, new_radius);
                bad = classify(&trial.mapped, &trial.mesh.tets).2;
                trial_fixes.push(Fix::SplitBoundaryPairs {
                    edges_split: n,
                    bad_after: bad.len(),
                });
            }
            trial.fix(
                bad,
                new_radius,
                options.max_refine_rounds,
                max_added,
                &mut trial_fixes,
                budget,
            );
            let (i, f, _) = classify(&trial.mapped, &trial.mesh.tets);
            if best.as_ref().map_or(true, |b| i + f < b.2) {
                best = Some((trial, trial_fixes, i + f));
            }
            if i + f == 0 {
                break;
            }
        }
        match best {
            Some((s, mut f, _)) => {
                state = s;
                fixes.append(&mut f);
            }
            None => {
                state = first
                    .take()
                    .unwrap_or_else(|| repair::State::new(prep, radii.clone()))
            }
        }
    }
    if options.smooth && classify(&state.mapped, &state.mesh.tets).2.is_empty() {
        let free: Vec<bool> = (0..state.mapped.len())
            .map(|v| v as u32 != prep.guard && !state.mesh.is_boundary[v])
            .collect();
        fixes.extend(smoothed(
            &mut state.mapped,
            &state.mesh.tets,
            &free,
            &state.mesh.is_boundary,
        ));
    }
    let (inverted, flat, bad_tets) = classify(&state.mapped, &state.mesh.tets);
    let stats = distortion(state.orig(), &state.mapped, &state.mesh.tets);
    let mut sphere_error = 0.0f64;
    let mut max_radius = 0.0f64;
    for (v, p) in state.mapped.iter().enumerate() {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        max_radius = max_radius.max(r);
        if state.mesh.is_boundary[v] {
            sphere_error = sphere_error.max((r - 1.0).abs());
        }
    }
    let success = inverted == 0
        && flat == 0
        && sphere_error <= SPHERE_TOLERANCE
        && max_radius <= 1.0 + SPHERE_TOLERANCE;
    BallMap {
        method,
        guard_vertex: prep.guard,
        guard_position: prep.pole,
        positions: state.mapped,
        splits: state.splits,
        tets: state.mesh.tets,
        parent: state.mesh.parent,
        residuals: None,
        initial_inverted,
        initial_flat,
        inverted,
        flat,
        bad_tets,
        w_out_of_range,
        nonmonotone_vertices: 0,
        sphere_error,
        max_radius,
        volume_ratio: stats.0,
        scaled_jacobian: stats.1,
        sources: 0,
        offset: 0.0,
        fixes,
        seconds: 0.0,
        field: None,
        success,
        construction: Construction::Harmonic,
        mesh_positions: Vec::new(),
        distortion: stats.2,
    }
}

/// [`smooth::smooth`] of a map with every tet positive, as the [`Fix`] it records (`None`
/// when no vertex moved).
fn smoothed(ball: &mut [Point], tets: &[[u32; 4]], free: &[bool], sphere: &[bool]) -> Option<Fix> {
    let s = smooth::smooth(ball, tets, free, sphere);
    (s.vertices_moved > 0).then_some(Fix::Smooth {
        vertices_moved: s.vertices_moved,
        min_before: s.min_before,
        min_after: s.min_after,
    })
}

/// The smallest scaled Jacobian of `tets` over `pos` (+∞ without tets).
fn min_quality(pos: &[Point], tets: &[[u32; 4]]) -> f64 {
    tets.par_iter()
        .map(|t| {
            scaled_jacobian_of(
                &pos[t[0] as usize],
                &pos[t[1] as usize],
                &pos[t[2] as usize],
                &pos[t[3] as usize],
            )
        })
        .reduce(|| f64::INFINITY, f64::min)
}

/// Volume ratio and scaled Jacobian statistics, and their distribution with the symmetric
/// Dirichlet energy (measurement only).
pub(crate) fn distortion(
    orig: &[Point],
    mapped: &[Point],
    tets: &[[u32; 4]],
) -> (MinMean, MinMean, Distortion) {
    let vol = |pos: &[Point], t: &[u32; 4]| {
        tet_volume(
            &pos[t[0] as usize],
            &pos[t[1] as usize],
            &pos[t[2] as usize],
            &pos[t[3] as usize],
        )
    };
    let vo: Vec<f64> = tets.par_iter().map(|t| vol(orig, t)).collect();
    let vm: Vec<f64> = tets.par_iter().map(|t| vol(mapped, t)).collect();
    let so = crate::mesh::pairwise_sum(&vo);
    let sm = crate::mesh::pairwise_sum(&vm);
    let ratios: Vec<f64> = vo
        .iter()
        .zip(&vm)
        .map(|(o, m)| (m / sm) / (o / so))
        .collect();
    let sj: Vec<f64> = tets
        .par_iter()
        .map(|t| scaled_jacobian(mapped, t))
        .collect();
    // Original lengths scaled by (sm/so)^(1/3): the energy measures shape, not size.
    let k = (sm / so).cbrt();
    let sd: Vec<f64> = tets
        .par_iter()
        .map(|t| symmetric_dirichlet(orig, mapped, t, k))
        .collect();
    let weighted: Vec<f64> = sd.iter().zip(&vo).map(|(e, v)| e * v).collect();
    let mm = |x: &[f64]| MinMean {
        min: x.iter().copied().fold(f64::INFINITY, f64::min),
        mean: crate::mesh::pairwise_sum(x) / x.len().max(1) as f64,
    };
    let d = Distortion {
        scaled_jacobian: Quantiles::of(&sj),
        volume_ratio: Quantiles::of(&ratios),
        symmetric_dirichlet_mean: crate::mesh::pairwise_sum(&weighted) / so,
        symmetric_dirichlet_max: sd.iter().copied().fold(0.0, f64::max),
    };
    (mm(&ratios), mm(&sj), d)
}

/// Symmetric Dirichlet energy `|J|²_F + |J⁻¹|²_F` of the affine map from tet `t` over
/// `orig` (lengths scaled by `k`) to `t` over `mapped`; infinite when either is flat or the
/// map inverts the tet.
pub fn symmetric_dirichlet(orig: &[Point], mapped: &[Point], t: &[u32; 4], k: f64) -> f64 {
    let edges = |pos: &[Point], s: f64| -> [Point; 3] {
        let o = &pos[t[0] as usize];
        let e = |i: usize| {
            let d = sub(&pos[t[i] as usize], o);
            [d[0] * s, d[1] * s, d[2] * s]
        };
        [e(1), e(2), e(3)]
    };
    // Columns: E (original edges), M (mapped); J = M E⁻¹.
    let e = edges(orig, k);
    let m = edges(mapped, 1.0);
    let inv = |c: &[Point; 3]| -> Option<[Point; 3]> {
        // Rows of the inverse of the matrix with columns c: cross products / det.
        let det = crate::mesh::dot(&c[0], &crate::mesh::cross(&c[1], &c[2]));
        if det.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !det.is_finite() {
            return None;
        }
        let r0 = crate::mesh::cross(&c[1], &c[2]);
        let r1 = crate::mesh::cross(&c[2], &c[0]);
        let r2 = crate::mesh::cross(&c[0], &c[1]);
        Some([
            [r0[0] / det, r0[1] / det, r0[2] / det],
            [r1[0] / det, r1[1] / det, r1[2] / det],
            [r2[0] / det, r2[1] / det, r2[2] / det],
        ])
    };
    let (Some(ei), Some(mi)) = (inv(&e), inv(&m)) else {
        return f64::INFINITY;
    };
    // J[a][b] = Σ_i m_i[a] ei[i][b]; J⁻¹[a][b] = Σ_i e_i[a] mi[i][b].
    let frob = |c: &[Point; 3], r: &[Point; 3]| -> f64 {
        let mut s = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                let v: f64 = (0..3).map(|i| c[i][a] * r[i][b]).sum();
                s += v * v;
            }
        }
        s
    };
    frob(&m, &ei) + frob(&e, &mi)
}

/// Scaled Jacobian of a tet: min over corners of `det(e₁, e₂, e₃)/(|e₁||e₂||e₃|)`, times √2
/// (1 for a regular tet, negative when inverted).
pub fn scaled_jacobian(pos: &[Point], t: &[u32; 4]) -> f64 {
    scaled_jacobian_of(
        &pos[t[0] as usize],
        &pos[t[1] as usize],
        &pos[t[2] as usize],
        &pos[t[3] as usize],
    )
}

/// [`scaled_jacobian`] of the tet with corners `a, b, c, d`.
pub(crate) fn scaled_jacobian_of(a: &Point, b: &Point, c: &Point, d: &Point) -> f64 {
    // Even permutations: each corner with its three edges in positive order.
    const CORNERS: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]];
    let pos = [a, b, c, d];
    let mut best = f64::INFINITY;
    for c in CORNERS {
        let o = pos[c[0]];
        let e1 = sub(pos[c[1]], o);
        let e2 = sub(pos[c[2]], o);
        let e3 = sub(pos[c[3]], o);
        let det = crate::mesh::dot(&e1, &crate::mesh::cross(&e2, &e3));
        let l =
            (crate::mesh::dot(&e1, &e1) * crate::mesh::dot(&e2, &e2) * crate::mesh::dot(&e3, &e3))
                .sqrt();
        let q = if l > 0.0 { det / l } else { 0.0 };
        best = best.min(q);
    }
    best * std::f64::consts::SQRT_2
}
