//! Shared helpers of the decomposition tests and benchmark: structured grid tet meshes of
//! voxel shapes, and independent brute-force checks of a decomposition.
#![allow(dead_code)]

use stardec::decompose::Decomposition;
use stardec::geometry::predicates::{orient3d, Sign};
use stardec::mesh::{Point, TetMesh, TET_FACES};
use std::collections::HashMap;

/// Tet mesh of a union of unit cubes (integer min corners), 6 Kuhn tets per cube (conforming
/// across cubes), positively oriented ([`stardec::shapes::kuhn_mesh`], vertices in
/// lexicographic order). Coordinates are multiplied by `scale` (> 0).
pub fn voxel_mesh(cells: &[[i32; 3]], scale: f64) -> TetMesh {
    let mut cells: Vec<[i64; 3]> = cells.iter().map(|c| c.map(i64::from)).collect();
    cells.sort_unstable();
    cells.dedup();
    stardec::shapes::kuhn_mesh(&cells, false, [0, 1, 2, 3, 4, 5], |k| {
        [
            k[0] as f64 * scale,
            k[1] as f64 * scale,
            k[2] as f64 * scale,
        ]
    })
}

/// Cells of an `nx × ny × nz` box at the origin.
pub fn box_cells(nx: i32, ny: i32, nz: i32) -> Vec<[i32; 3]> {
    let mut c = Vec::new();
    for x in 0..nx {
        for y in 0..ny {
            for z in 0..nz {
                c.push([x, y, z]);
            }
        }
    }
    c
}

/// A comb: a spine `(2k+1)·w × d × h` (x, y, z) with `k` teeth of width `w` and length `len`
/// rising in +z from it at x = w, 3w, 5w, …
pub fn comb_cells(k: i32, w: i32, d: i32, h: i32, len: i32) -> Vec<[i32; 3]> {
    let mut c = Vec::new();
    for x in 0..(2 * k + 1) * w {
        for y in 0..d {
            for z in 0..h {
                c.push([x, y, z]);
            }
        }
    }
    for i in 0..k {
        let x0 = (2 * i + 1) * w;
        for x in x0..x0 + w {
            for y in 0..d {
                for z in h..h + len {
                    c.push([x, y, z]);
                }
            }
        }
    }
    c
}

/// An L-block: an `n × n × 1` square minus its `[a, n) × [a, n)` corner.
pub fn l_cells(n: i32, a: i32, nz: i32) -> Vec<[i32; 3]> {
    box_cells(n, n, nz)
        .into_iter()
        .filter(|c| !(c[0] >= a && c[1] >= a))
        .collect()
}

/// A square frame: `n × n` with the `[w, n−w)²` hole, `nz` thick.
pub fn frame_cells(n: i32, w: i32, nz: i32) -> Vec<[i32; 3]> {
    box_cells(n, n, nz)
        .into_iter()
        .filter(|c| !(c[0] >= w && c[0] < n - w && c[1] >= w && c[1] < n - w))
        .collect()
}

/// A plus (cross) plate: a horizontal bar `[0, 2a+1) × [a, a+1)` and a vertical bar
/// `[a, a+1) × [0, 2a+1)`, `nz` thick (in cells of size 1; use a refinement `r` per cell).
pub fn plus_cells(a: i32, r: i32, nz: i32) -> Vec<[i32; 3]> {
    let n = (2 * a + 1) * r;
    box_cells(n, n, nz)
        .into_iter()
        .filter(|c| {
            let (x, y) = (c[0] / r, c[1] / r);
            x == a || y == a
        })
        .collect()
}

/// Outward boundary triangles of the tets `tets` (own face matching, independent of the
/// library's adjacency).
pub fn boundary_of(mesh: &TetMesh, tets: &[u32]) -> Vec<[u32; 3]> {
    let mut count: HashMap<[u32; 3], (usize, [u32; 3])> = HashMap::new();
    for &t in tets {
        let v = mesh.tets[t as usize];
        for f in TET_FACES {
            let tri = [v[f[0]], v[f[1]], v[f[2]]];
            let mut k = tri;
            k.sort_unstable();
            let e = count.entry(k).or_insert((0, tri));
            e.0 += 1;
        }
    }
    let mut out: Vec<[u32; 3]> = count
        .into_values()
        .filter(|(c, _)| *c == 1)
        .map(|(_, t)| t)
        .collect();
    out.sort_unstable();
    out
}

/// Face-connected components of `tets` (own face matching).
pub fn component_count(mesh: &TetMesh, tets: &[u32]) -> usize {
    let mut by_face: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
    for (i, &t) in tets.iter().enumerate() {
        let v = mesh.tets[t as usize];
        for f in TET_FACES {
            let mut k = [v[f[0]], v[f[1]], v[f[2]]];
            k.sort_unstable();
            by_face.entry(k).or_default().push(i);
        }
    }
    let mut parent: Vec<usize> = (0..tets.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for v in by_face.values() {
        for w in v.windows(2) {
            let (a, b) = (find(&mut parent, w[0]), find(&mut parent, w[1]));
            if a != b {
                parent[a] = b;
            }
        }
    }
    (0..tets.len())
        .filter(|&i| find(&mut parent, i) == i)
        .count()
}

/// Whether the closed segment `[p, q]` touches the closed triangle `tri` (exact; a coplanar
/// segment counts as touching — conservative).
pub fn segment_touches_triangle(p: &Point, q: &Point, tri: [&Point; 3]) -> bool {
    let sp = orient3d(tri[0], tri[1], tri[2], p);
    let sq = orient3d(tri[0], tri[1], tri[2], q);
    if sp == sq && sp != Sign::Zero {
        return false;
    }
    if sp == Sign::Zero && sq == Sign::Zero {
        return true;
    }
    let o = [
        orient3d(p, q, tri[0], tri[1]),
        orient3d(p, q, tri[1], tri[2]),
        orient3d(p, q, tri[2], tri[0]),
    ];
    !(o.contains(&Sign::Positive) && o.contains(&Sign::Negative))
}

/// Whether the open segment `(p, q)` crosses the triangle's interior transversally.
pub fn segment_crosses_triangle(p: &Point, q: &Point, tri: [&Point; 3]) -> bool {
    let sp = orient3d(tri[0], tri[1], tri[2], p);
    let sq = orient3d(tri[0], tri[1], tri[2], q);
    if sp == Sign::Zero || sq == Sign::Zero || sp == sq {
        return false;
    }
    let o = [
        orient3d(p, q, tri[0], tri[1]),
        orient3d(p, q, tri[1], tri[2]),
        orient3d(p, q, tri[2], tri[0]),
    ];
    o.iter().all(|&s| s == Sign::Positive) || o.iter().all(|&s| s == Sign::Negative)
}

/// Small deterministic generator.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Sample points strictly inside tets of `tets`: every `step`-th tet's centroid plus a
/// random interior point of it.
pub fn samples(mesh: &TetMesh, tets: &[u32], max: usize, rng: &mut Rng) -> Vec<Point> {
    let step = (tets.len() / max.max(1)).max(1);
    let mut out = Vec::new();
    for &t in tets.iter().step_by(step) {
        let c = mesh.corners(t as usize);
        let mut w = [
            rng.next_f64() + 0.05,
            rng.next_f64() + 0.05,
            rng.next_f64() + 0.05,
            rng.next_f64() + 0.05,
        ];
        let s: f64 = w.iter().sum();
        for x in &mut w {
            *x /= s;
        }
        for ws in [[0.25; 4], w] {
            let mut p = [0.0; 3];
            for k in 0..3 {
                p[k] = ws[0] * c[0][k] + ws[1] * c[1][k] + ws[2] * c[2][k] + ws[3] * c[3][k];
            }
            out.push(p);
        }
    }
    out
}

/// Independent checks of a decomposition of `input` (panics with a message on failure):
/// partition, refined mesh (input vertices kept, volume kept, tets positive), each part
/// face-connected, and star-shaped by brute force: from its centre, segments to sampled
/// interior points touch no boundary triangle of the part; from its guard, no segment
/// crosses one (and touches none when the certificate is strict).
pub fn check_decomposition(input: &TetMesh, d: &Decomposition, samples_per_part: usize) {
    let m = &d.mesh;
    assert_eq!(d.part_of_tet.len(), m.tets.len(), "one part id per tet");
    assert_eq!(d.input_vertices, input.positions.len());
    assert_eq!(&m.positions[..input.positions.len()], &input.positions[..]);
    for t in 0..m.tets.len() {
        let c = m.corners(t);
        assert_eq!(
            orient3d(c[0], c[1], c[2], c[3]),
            Sign::Positive,
            "tet {t} not positive"
        );
    }
    let (v0, v1) = (input.volume(), m.volume());
    assert!(
        (v0 - v1).abs() <= 1e-9 * v0.abs().max(1.0),
        "volume {v0} became {v1}"
    );
    let np = d.parts.len();
    let mut tets_of = vec![Vec::new(); np];
    for (t, &p) in d.part_of_tet.iter().enumerate() {
        assert!((p as usize) < np, "tet {t} has part {p} of {np}");
        tets_of[p as usize].push(t as u32);
    }
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for (p, part) in d.parts.iter().enumerate() {
        assert_eq!(part.id as usize, p);
        assert_eq!(part.tets, tets_of[p].len());
        assert!(part.tets > 0, "part {p} is empty");
        assert!(part.certificate.certified, "part {p} not certified");
        assert_eq!(part.certificate.centre_strict, Some(true));
        assert_eq!(
            m.positions[part.guard_vertex as usize], part.guard_position,
            "guard vertex of part {p}"
        );
        assert_eq!(
            component_count(m, &tets_of[p]),
            1,
            "part {p} not face-connected"
        );
        let bnd = boundary_of(m, &tets_of[p]);
        assert_eq!(bnd.len(), part.certificate.faces_checked);
        let tri = |f: &[u32; 3]| {
            [
                &m.positions[f[0] as usize],
                &m.positions[f[1] as usize],
                &m.positions[f[2] as usize],
            ]
        };
        for q in samples(m, &tets_of[p], samples_per_part, &mut rng) {
            for f in &bnd {
                assert!(
                    !segment_touches_triangle(&part.centre, &q, tri(f)),
                    "part {p}: segment from the centre {:?} to {q:?} touches boundary face {f:?}",
                    part.centre
                );
                if part.certificate.strict {
                    assert!(
                        !segment_touches_triangle(&part.guard_position, &q, tri(f)),
                        "part {p}: segment from the guard to {q:?} touches boundary face {f:?}"
                    );
                } else {
                    assert!(
                        !segment_crosses_triangle(&part.guard_position, &q, tri(f)),
                        "part {p}: segment from the guard to {q:?} crosses boundary face {f:?}"
                    );
                }
            }
        }
    }
}

/// A quick guard set for tests and benchmarks (a stand-in for the skeleton + guard stages):
/// candidates are tet centroids with a large clearance (distance to the nearest boundary
/// vertex, like skeleton points), spread out; visibility to the boundary vertices is exact
/// ([`stardec::visibility::compute`]); the cover is a plain greedy one (most new vertices
/// first, lowest candidate id on ties). Returns the guards and how many boundary vertices no
/// candidate sees.
pub fn greedy_guards(mesh: &TetMesh, max_candidates: usize) -> (Vec<Point>, usize) {
    let adj = mesh.adjacency().expect("adjacency");
    let b = mesh.boundary(&adj);
    let bbox = mesh.bbox();
    let diag = bbox.diagonal();
    // Grid of boundary vertices for nearest-vertex queries.
    let cell = diag / 64.0;
    let key = |p: &Point| -> [i64; 3] {
        [
            ((p[0] - bbox.min[0]) / cell).floor() as i64,
            ((p[1] - bbox.min[1]) / cell).floor() as i64,
            ((p[2] - bbox.min[2]) / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, p) in b.surface.positions.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i as u32);
    }
    let clearance = |p: &Point| -> f64 {
        let k = key(p);
        let mut best = f64::INFINITY;
        for r in 0..64i64 {
            for dx in -r..=r {
                for dy in -r..=r {
                    for dz in -r..=r {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                            continue;
                        }
                        if let Some(vs) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            for &v in vs {
                                let q = &b.surface.positions[v as usize];
                                let d = (p[0] - q[0]).powi(2)
                                    + (p[1] - q[1]).powi(2)
                                    + (p[2] - q[2]).powi(2);
                                best = best.min(d);
                            }
                        }
                    }
                }
            }
            if best.sqrt() < (r as f64) * cell {
                break;
            }
        }
        best.sqrt()
    };
    let step = (mesh.tets.len() / (20 * max_candidates.max(1))).max(1);
    let mut pool: Vec<(f64, Point)> = (0..mesh.tets.len())
        .step_by(step)
        .map(|t| {
            let c = mesh.corners(t);
            let mut p = [0.0; 3];
            for k in 0..3 {
                p[k] = 0.25 * (c[0][k] + c[1][k] + c[2][k] + c[3][k]);
            }
            (clearance(&p), p)
        })
        .collect();
    pool.sort_by(|a, b| b.0.total_cmp(&a.0));
    // Spread: farthest-first by clearance, keeping candidates apart.
    let sep = diag / (2.0 * (max_candidates as f64).cbrt());
    let mut cands: Vec<Point> = Vec::new();
    for (_, p) in &pool {
        if cands.len() >= max_candidates {
            break;
        }
        let far = cands.iter().all(|q| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt() > sep
        });
        if far {
            cands.push(*p);
        }
    }
    for (_, p) in &pool {
        if cands.len() >= max_candidates {
            break;
        }
        if !cands.contains(p) {
            cands.push(*p);
        }
    }
    let vis = stardec::visibility::compute(
        &b.surface,
        &cands,
        &stardec::visibility::Options::default(),
        &stardec::progress::Progress::hidden(),
    );
    let nv = vis.n_vertices;
    let mut covered = vec![false; nv];
    let unseen = vis.unseen_vertices();
    for &v in &unseen {
        covered[v as usize] = true;
    }
    let mut left = nv - unseen.len();
    let mut guards = Vec::new();
    while left > 0 {
        let (best, gain) = (0..vis.n_candidates)
            .map(|c| {
                let g = vis
                    .seen_by(c)
                    .iter()
                    .filter(|&&v| !covered[v as usize])
                    .count();
                (c, g)
            })
            .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
            .expect("candidates");
        if gain == 0 {
            break;
        }
        for &v in vis.seen_by(best) {
            if !covered[v as usize] {
                covered[v as usize] = true;
                left -= 1;
            }
        }
        guards.push(cands[best]);
    }
    (guards, unseen.len())
}
