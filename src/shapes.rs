//! Built-in procedural solids with known answers, for `stardec demo`, tests and benchmarks.
//!
//! Every function returns a closed, outward-oriented, edge- and vertex-manifold,
//! non-self-intersecting [`Surface`] (the crate's tests run each through
//! [`crate::mesh::validate::surface`] and [`crate::tetrahedralize::tetrahedralize`]).
//!
//! Two constructions, both watertight and manifold by construction:
//! - **Axis-aligned solids** ([`cube`], [`l_block`], [`square_frame`], [`comb`]) are the
//!   boundary of a union of unit voxels (integer boxes) in which no two voxels meet only
//!   along an edge or at a vertex. Each unit face is split into `subdivisions × subdivisions`
//!   squares, two triangles each. Coordinates are `i / subdivisions` for integers `i`, so
//!   every flat face is exactly planar.
//! - **Curved solids** ([`torus_cone`]) are the zero level set of an implicit function,
//!   extracted by marching tetrahedra on a regular grid (each cube split into the 6 Kuhn tets
//!   around its main diagonal, identically in every cube, so neighbouring pieces match). A
//!   grid value is "inside" iff it is `< 0`, so no value is ever treated as zero; crossing
//!   points are interpolated along grid edges with the parameter clamped to `[0.1, 0.9]`,
//!   which keeps every vertex strictly inside its grid edge and avoids needle triangles.
//!   Triangles are oriented combinatorially from the (positively oriented) grid tet and its
//!   inside/outside pattern, never from computed normals.
//!
//! Sizes: the voxel solids have `O(s²)` triangles for `s = subdivisions` (times their face
//! area in units); [`torus_cone`]`(n)` has `≈ 17 n²` triangles. Costs are linear in the
//! output (voxel solids) and `O(n³)` for evaluating the implicit function on the grid.
//!
//! Known answers (documented per shape and available as [`Shape::known`]): the minimal number
//! of interior guards that see the whole boundary, and the genus.

use crate::error::{Error, Result};
use crate::math::{Point, TET_FACES};
use crate::mesh::{Surface, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

/// Known answers for a built-in shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Known {
    /// Minimal number of guards (points in the solid) that together see every boundary point.
    /// `None` when not known exactly.
    pub guards: Option<usize>,
    /// Genus of the boundary surface.
    pub genus: u32,
    /// Number of star-shaped parts in the paper's decomposition, where the paper gives one.
    pub paper_parts: Option<usize>,
}

/// A named built-in shape with its known answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    pub name: String,
    pub surface: Surface,
    pub known: Known,
}

/// Names accepted by [`by_name`] (`comb` takes its tooth count as `comb-K`, e.g. `comb-5`).
pub const NAMES: [&str; 5] = ["cube", "l-block", "square-frame", "comb-K", "torus-cone"];

/// A built-in shape by name (see [`NAMES`]) at `resolution` (subdivisions per unit edge for
/// the voxel solids, grid cells across the torus-cone). Unknown names are an
/// [`Error::Option`].
pub fn by_name(name: &str, resolution: u32) -> Result<Shape> {
    let known = |guards, genus, paper_parts| Known {
        guards: Some(guards),
        genus,
        paper_parts,
    };
    let (surface, known) = match name {
        "cube" => (cube(resolution), known(1, 0, None)),
        "l-block" => (l_block(resolution), known(1, 0, None)),
        "square-frame" => (square_frame(resolution), known(2, 1, None)),
        "torus-cone" => (
            torus_cone(resolution),
            Known {
                guards: None,
                genus: 1,
                paper_parts: Some(4),
            },
        ),
        _ => {
            let k = name
                .strip_prefix("comb-")
                .and_then(|k| k.parse::<u32>().ok())
                .filter(|&k| (1..=1000).contains(&k))
                .ok_or_else(|| {
                    Error::Option(format!(
                        "unknown shape {name:?}; built-in shapes: {} (comb-K with 1 <= K <= 1000)",
                        NAMES.join(", ")
                    ))
                })?;
            (comb(k, resolution), known(k as usize, 0, None))
        }
    };
    Ok(Shape {
        name: name.to_string(),
        surface,
        known,
    })
}

/// An axis-aligned box of unit voxels, `[min, max)` in integer units.
pub type IntBox = [[i32; 3]; 2];

/// Unit cube `[0, 1]³`. Convex: **1 guard**, genus 0.
pub fn cube(subdivisions: u32) -> Surface {
    voxel_union(&[[[0, 0, 0], [1, 1, 1]]], subdivisions)
}

/// L-block: `[0,2]×[0,1]×[0,1] ∪ [0,1]×[0,2]×[0,1]` (three unit cubes in an L). Star-shaped
/// with kernel `[0,1]³`: **1 guard** (e.g. `(1/2, 1/2, 1/2)`), genus 0.
pub fn l_block(subdivisions: u32) -> Surface {
    voxel_union(
        &[[[0, 0, 0], [2, 1, 1]], [[0, 1, 0], [1, 2, 1]]],
        subdivisions,
    )
}

/// Square frame: `[0,3]×[0,3]×[0,1]` minus the hole `[1,2]×[1,2]×[0,1]`. Genus 1. **2
/// guards**: a point in a corner block sees the two arms meeting there (an L, star-shaped
/// w.r.t. the interior of the corner block), so `(1/2, 1/2, 1/2)` and `(5/2, 5/2, 1/2)`
/// suffice; no single point sees every face of the hole (the hole face across the hole from
/// the point is seen only through the hole, which is outside).
pub fn square_frame(subdivisions: u32) -> Surface {
    voxel_union(
        &[
            [[0, 0, 0], [3, 1, 1]],
            [[0, 2, 0], [3, 3, 1]],
            [[0, 1, 0], [1, 2, 1]],
            [[2, 1, 0], [3, 2, 1]],
        ],
        subdivisions,
    )
}

/// Comb with `teeth` teeth (at least 1): a base `[0, 2k−1] × [0, 1] × [0, 1]` and teeth
/// `[2i, 2i+1] × [1, 5] × [0, 1]` for `i < k` (width 1, gap 1, length 4). Genus 0.
///
/// **Exactly `k` guards.** The solid is a prism over its `xy` profile, so visibility is
/// decided in the profile. A point `p` of the base sees a point of tooth `i`'s tip (at
/// height 5) only if the segment crosses the tooth's root `y = 1` inside `[2i, 2i+1]`,
/// which forces `p_x ∈ [2i − 1/4, 2i + 1 + 1/4]` (base height 1, tooth length 4); these
/// intervals are disjoint for different teeth, and a point inside a tooth sees no other
/// tooth. So no point sees the tips of two teeth: at least `k` guards. The `k` points
/// `(2i + 1/2, 1/2, 1/2)` in the base under each tooth each see the whole (convex) base and
/// their whole tooth (every segment to the tooth crosses its root strictly inside): `k`
/// guards suffice, also under the strict visibility of [`crate::visibility`] (an open
/// segment may not touch the boundary).
pub fn comb(teeth: u32, subdivisions: u32) -> Surface {
    let k = teeth.max(1) as i32;
    let mut boxes = vec![[[0, 0, 0], [2 * k - 1, 1, 1]]];
    for i in 0..k {
        boxes.push([[2 * i, 1, 0], [2 * i + 1, 5, 1]]);
    }
    voxel_union(&boxes, subdivisions)
}

/// Boundary of the union of integer boxes, each unit face split into `subdivisions²`
/// squares (two triangles each), outward-oriented. The union must not have two voxels that
/// meet only along an edge or at a vertex (the result would not be manifold); boxes may
/// overlap. `subdivisions` below 1 is taken as 1.
pub fn voxel_union(boxes: &[IntBox], subdivisions: u32) -> Surface {
    let s = subdivisions.max(1) as i64;
    let mut filled: std::collections::HashSet<[i32; 3]> = std::collections::HashSet::new();
    for b in boxes {
        for x in b[0][0]..b[1][0] {
            for y in b[0][1]..b[1][1] {
                for z in b[0][2]..b[1][2] {
                    filled.insert([x, y, z]);
                }
            }
        }
    }
    let mut cells: Vec<[i32; 3]> = filled.iter().copied().collect();
    cells.sort_unstable();
    let mut vertex_of: HashMap<[i64; 3], u32> = HashMap::new();
    let mut surface = Surface::default();
    let mut vid = |q: [i64; 3], surface: &mut Surface| -> u32 {
        *vertex_of.entry(q).or_insert_with(|| {
            surface.positions.push([
                q[0] as f64 / s as f64,
                q[1] as f64 / s as f64,
                q[2] as f64 / s as f64,
            ]);
            (surface.positions.len() - 1) as u32
        })
    };
    for c in &cells {
        for axis in 0..3 {
            for dir in [-1i32, 1] {
                let mut nb = *c;
                nb[axis] += dir;
                if filled.contains(&nb) {
                    continue;
                }
                // Face of cell c on side `dir` of `axis`; (u, v, axis) is right-handed.
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut base = [c[0] as i64 * s, c[1] as i64 * s, c[2] as i64 * s];
                if dir > 0 {
                    base[axis] += s;
                }
                for i in 0..s {
                    for j in 0..s {
                        let corner = |di: i64, dj: i64| {
                            let mut q = base;
                            q[u] += i + di;
                            q[v] += j + dj;
                            q
                        };
                        let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                        let ids = q.map(|q| vid(q, &mut surface));
                        // Counter-clockwise seen from +axis; reversed for the -axis side.
                        if dir > 0 {
                            surface.triangles.push([ids[0], ids[1], ids[2]]);
                            surface.triangles.push([ids[0], ids[2], ids[3]]);
                        } else {
                            surface.triangles.push([ids[0], ids[2], ids[1]]);
                            surface.triangles.push([ids[0], ids[3], ids[2]]);
                        }
                    }
                }
            }
        }
    }
    surface
}

/// Torus-cone, after the paper's Fig. 4 and 6: a solid torus of major radius 1 and minor
/// radius 0.35 around the `z` axis (in the plane `z = 0`), joined with an upright solid cone
/// whose base disc (radius 0.33, centred on the torus's core circle at `(1, 0, 0)`, in the
/// plane `z = 0`) lies inside the tube and whose apex is at `(1, 0, 1.5)`. Genus 1; the paper
/// decomposes it into **4 star-shaped parts**. Bounding box ≈ `[−1.35, 1.35]² × [−0.35, 1.5]`.
///
/// `resolution` is the number of grid cells across the bounding box's `x` extent (at least
/// 8); the surface has about `17 · resolution²` triangles. See [`scale_family`] for sizes
/// that tetrahedralize to about 50k, 200k and 1M tets.
pub fn torus_cone(resolution: u32) -> Surface {
    let (big_r, small_r) = (1.0f64, 0.35f64);
    let (base_r, height) = (0.33f64, 1.5f64);
    let slant = (height * height + base_r * base_r).sqrt();
    let f = move |p: &Point| -> f64 {
        let q = (p[0] * p[0] + p[1] * p[1]).sqrt() - big_r;
        let torus = (q * q + p[2] * p[2]).sqrt() - small_r;
        let rho = ((p[0] - big_r).powi(2) + p[1] * p[1]).sqrt();
        // Distance-like lateral term of the cone (exact distance on the lateral surface).
        let lateral = (rho - base_r * (1.0 - p[2] / height)) * height / slant;
        let cone = lateral.max(-p[2]);
        torus.min(cone)
    };
    let lo = [-(big_r + small_r), -(big_r + small_r), -small_r];
    let hi = [big_r + small_r, big_r + small_r, height];
    marching_tets(f, lo, hi, resolution.max(8))
}

/// Ellipsoid with semi-axes `radii` centred at the origin: an icosahedron whose triangles are
/// each split into 4 `subdivisions` times, vertices projected onto the unit sphere, then
/// scaled per axis (`20 · 4^subdivisions` triangles). Convex: **1 guard**, genus 0. The
/// issue-24 solid (`radii = [1, 0.5, 0.3]`) is the frame-invariance case of the param bench
/// and of `tests/pipeline_frame.rs`.
pub fn ellipsoid(subdivisions: u32, radii: [f64; 3]) -> Surface {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<Point> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .to_vec();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions.min(8) {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Point>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (positions[a as usize], positions[b as usize]);
                positions.push([
                    0.5 * (p[0] + q[0]),
                    0.5 * (p[1] + q[1]),
                    0.5 * (p[2] + q[2]),
                ]);
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(4 * triangles.len());
        for &[a, b, c] in &triangles {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    for p in &mut positions {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        *p = [
            radii[0] * p[0] / n,
            radii[1] * p[1] / n,
            radii[2] * p[2] / n,
        ];
    }
    Surface {
        positions,
        triangles,
    }
}

/// One size of the scale family: a torus-cone surface and the tetrahedralization options
/// that give it about `target_tets` tets.
#[derive(Clone, Debug)]
pub struct ScaleCase {
    pub name: String,
    pub surface: Surface,
    pub options: crate::tetrahedralize::Options,
    /// The approximate tet count these options give (measured: see the shapes tests).
    pub target_tets: usize,
}

/// Torus-cones at growing resolution for scale tests: about 50k, 200k and 1M tets after
/// [`crate::tetrahedralize::tetrahedralize`] with the returned options.
pub fn scale_family() -> Vec<ScaleCase> {
    use crate::tetrahedralize::{MaxVolume, Options};
    [
        (24u32, 20_000.0, 50_000usize),
        (48, 50_000.0, 200_000),
        (96, 250_000.0, 1_000_000),
    ]
    .into_iter()
    .map(|(res, inv_fraction, target)| ScaleCase {
        name: format!("torus-cone-{res}"),
        surface: torus_cone(res),
        options: Options {
            max_volume: MaxVolume::FractionOfSolid(1.0 / inv_fraction),
            ..Options::default()
        },
        target_tets: target,
    })
    .collect()
}

/// The six Kuhn (Freudenthal) tets of the unit cube around its main diagonal `0–7`, as corner
/// ids (bit 0 = x, bit 1 = y, bit 2 = z), each positively oriented: for the axis order
/// `(p0, p1, p2)` (lexicographic), the tet `0, e_p0, e_p0 + e_p1, 7`, its last two corners
/// swapped for an odd order. Identical in every cube, so a grid of them is conforming.
pub const KUHN_TETS: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 7, 5],
    [0, 2, 7, 3],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 7, 6],
];

/// Tet mesh of the unit cubes `cells` (integer min corners, in the order given, each once),
/// each split into the six [`KUHN_TETS`], taken in the order `tet_order` (indices into
/// [`KUHN_TETS`]): conforming, positively oriented for a `coord` that
/// preserves orientation. Vertices are the cube corners used, at `coord(corner)`, numbered in
/// grid order: x fastest when `x_fastest`, else x slowest (lexicographic).
///
/// Cost: O(cells · log cells).
pub fn kuhn_mesh(
    cells: &[[i64; 3]],
    x_fastest: bool,
    tet_order: [usize; 6],
    coord: impl Fn([i64; 3]) -> Point,
) -> TetMesh {
    let key = |c: [i64; 3]| if x_fastest { [c[2], c[1], c[0]] } else { c };
    let corner = |c: &[i64; 3], b: usize| {
        [
            c[0] + (b & 1) as i64,
            c[1] + ((b >> 1) & 1) as i64,
            c[2] + (b >> 2) as i64,
        ]
    };
    let mut ids: BTreeMap<[i64; 3], u32> = BTreeMap::new();
    for c in cells {
        for b in 0..8 {
            ids.insert(key(corner(c, b)), 0);
        }
    }
    let mut positions = Vec::with_capacity(ids.len());
    for (k, id) in ids.iter_mut() {
        *id = positions.len() as u32;
        positions.push(coord(key(*k)));
    }
    let tets = cells
        .iter()
        .flat_map(|c| tet_order.map(|k| KUHN_TETS[k].map(|b| ids[&key(corner(c, b))])))
        .collect();
    TetMesh {
        positions,
        tets,
        labels: None,
    }
}

/// Kuhn grid of `n[0]×n[1]×n[2]` cells over the box `[lo, hi]` ([`kuhn_mesh`]), keeping cells
/// whose centre satisfies `keep`. Cells in grid order and vertices numbered in grid order
/// (x fastest), unused ones dropped; in each cube the three even axis orders first (the
/// order the ball-map tests and benches were tuned on).
pub fn kuhn_grid(n: [usize; 3], lo: Point, hi: Point, keep: impl Fn(&Point) -> bool) -> TetMesh {
    let h = [
        (hi[0] - lo[0]) / n[0] as f64,
        (hi[1] - lo[1]) / n[1] as f64,
        (hi[2] - lo[2]) / n[2] as f64,
    ];
    let mut cells = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let c = [
                    lo[0] + h[0] * (i as f64 + 0.5),
                    lo[1] + h[1] * (j as f64 + 0.5),
                    lo[2] + h[2] * (k as f64 + 0.5),
                ];
                if keep(&c) {
                    cells.push([i as i64, j as i64, k as i64]);
                }
            }
        }
    }
    kuhn_mesh(&cells, true, [0, 3, 4, 1, 5, 2], |v| {
        [
            lo[0] + h[0] * v[0] as f64,
            lo[1] + h[1] * v[1] as f64,
            lo[2] + h[2] * v[2] as f64,
        ]
    })
}

/// Parity of a permutation of `0..4` (true = even).
fn is_even(p: [usize; 4]) -> bool {
    let mut inv = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if p[i] > p[j] {
                inv += 1;
            }
        }
    }
    inv % 2 == 0
}

/// Marching tetrahedra of `{f < 0}` over the box `[lo, hi]` with `cells` cells across x
/// (cubic cells), padded by two cells on every side. See the module doc for the guarantees.
fn marching_tets<F>(f: F, lo: Point, hi: Point, cells: u32) -> Surface
where
    F: Fn(&Point) -> f64 + Sync,
{
    let h = (hi[0] - lo[0]) / cells as f64;
    let pad = 2usize;
    let dims: [usize; 3] =
        std::array::from_fn(|k| ((hi[k] - lo[k]) / h).ceil() as usize + 2 * pad + 1);
    let origin: Point = std::array::from_fn(|k| lo[k] - pad as f64 * h);
    let idx = |i: usize, j: usize, k: usize| (k * dims[1] + j) * dims[0] + i;
    let pos = |g: usize| -> Point {
        let i = g % dims[0];
        let j = (g / dims[0]) % dims[1];
        let k = g / (dims[0] * dims[1]);
        [
            origin[0] + i as f64 * h,
            origin[1] + j as f64 * h,
            origin[2] + k as f64 * h,
        ]
    };
    let values: Vec<f64> = (0..dims[0] * dims[1] * dims[2])
        .into_par_iter()
        .map(|g| f(&pos(g)))
        .collect();
    let inside = |g: usize| values[g] < 0.0;

    let mut surface = Surface::default();
    let mut vertex_of: HashMap<(usize, usize), u32> = HashMap::new();
    let mut edge_vertex = |a: usize, b: usize, surface: &mut Surface| -> u32 {
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        *vertex_of.entry((a, b)).or_insert_with(|| {
            let (fa, fb) = (values[a], values[b]);
            let t = (fa / (fa - fb)).clamp(0.1, 0.9);
            let (pa, pb) = (pos(a), pos(b));
            surface
                .positions
                .push(std::array::from_fn(|k| pa[k] + t * (pb[k] - pa[k])));
            (surface.positions.len() - 1) as u32
        })
    };
    for k in 0..dims[2] - 1 {
        for j in 0..dims[1] - 1 {
            for i in 0..dims[0] - 1 {
                let corner = |c: usize| idx(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
                let cube: [usize; 8] = std::array::from_fn(corner);
                let n_in = cube.iter().filter(|&&g| inside(g)).count();
                if n_in == 0 || n_in == 8 {
                    continue;
                }
                for kt in &KUHN_TETS {
                    let g: [usize; 4] = kt.map(|c| cube[c]);
                    let ins: Vec<usize> = (0..4).filter(|&l| inside(g[l])).collect();
                    let outs: Vec<usize> = (0..4).filter(|&l| !inside(g[l])).collect();
                    match ins.len() {
                        1 => {
                            let i0 = ins[0];
                            let fc = TET_FACES[i0];
                            let tri = fc.map(|l| edge_vertex(g[i0], g[l], &mut surface));
                            surface.triangles.push(tri);
                        }
                        3 => {
                            let o = outs[0];
                            let fc = TET_FACES[o];
                            let tri = fc.map(|l| edge_vertex(g[o], g[l], &mut surface));
                            surface.triangles.push([tri[0], tri[2], tri[1]]);
                        }
                        2 => {
                            let (i1, i2) = (ins[0], ins[1]);
                            let (mut o1, mut o2) = (outs[0], outs[1]);
                            if !is_even([i1, i2, o1, o2]) {
                                std::mem::swap(&mut o1, &mut o2);
                            }
                            let a = edge_vertex(g[i1], g[o1], &mut surface);
                            let b = edge_vertex(g[i1], g[o2], &mut surface);
                            let c = edge_vertex(g[i2], g[o2], &mut surface);
                            let d = edge_vertex(g[i2], g[o1], &mut surface);
                            // Split along the shorter diagonal (a construction choice only).
                            let p = |v: u32| surface.positions[v as usize];
                            let d2 = |x: Point, y: Point| {
                                (0..3).map(|m| (x[m] - y[m]).powi(2)).sum::<f64>()
                            };
                            if d2(p(a), p(c)) <= d2(p(b), p(d)) {
                                surface.triangles.push([a, b, c]);
                                surface.triangles.push([a, c, d]);
                            } else {
                                surface.triangles.push([a, b, d]);
                                surface.triangles.push([b, c, d]);
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    surface
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kuhn_tets_tile_the_cube_positively() {
        let t = KUHN_TETS;
        // Six tets of volume 1/6 each, all containing the main diagonal 0–7.
        for tet in &t {
            assert!(tet.contains(&0) && tet.contains(&7));
        }
        let mut all: Vec<[usize; 4]> = t.to_vec();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 6);
        // Positively oriented, as the axis-order construction of the doc gives them.
        let corner = |c: usize| [(c & 1) as f64, ((c >> 1) & 1) as f64, (c >> 2) as f64];
        let perms = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        for (tet, p) in t.iter().zip(perms) {
            let c = tet.map(corner);
            let s = crate::geometry::predicates::orient3d(&c[0], &c[1], &c[2], &c[3]);
            assert_eq!(s, crate::geometry::predicates::Sign::Positive, "{tet:?}");
            let (a, b) = (1 << p[0], (1 << p[0]) | (1 << p[1]));
            let mut want = [0, a, b, 7];
            if !is_even([0, p[0] + 1, p[1] + 1, p[2] + 1]) {
                want.swap(2, 3);
            }
            assert_eq!(*tet, want);
        }
    }

    #[test]
    fn parity() {
        assert!(is_even([0, 1, 2, 3]));
        assert!(!is_even([1, 0, 2, 3]));
        assert!(is_even([1, 0, 3, 2]));
    }

    #[test]
    fn voxel_counts() {
        // Unit cube at subdivision 2: 6 faces × 4 squares × 2 triangles; 26 vertices.
        let c = cube(2);
        assert_eq!(c.triangles.len(), 48);
        assert_eq!(c.positions.len(), 26);
        assert_eq!(c.euler_characteristic(), 2);
        assert!((c.signed_volume() - 1.0).abs() < 1e-14);
        let f = square_frame(1);
        assert_eq!(f.euler_characteristic(), 0);
        assert!((f.signed_volume() - 8.0).abs() < 1e-13);
        let k = comb(3, 1);
        assert!((k.signed_volume() - (5.0 + 3.0 * 4.0)).abs() < 1e-13);
        assert_eq!(k.euler_characteristic(), 2);
    }

    #[test]
    fn unknown_name_is_an_option_error() {
        assert!(matches!(by_name("teapot", 4), Err(Error::Option(_))));
        assert!(matches!(by_name("comb-0", 4), Err(Error::Option(_))));
        assert_eq!(by_name("comb-4", 1).unwrap().known.guards, Some(4));
    }
}
