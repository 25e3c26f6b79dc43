//! Shared by the report tests and `benches/report.rs`: a structured tet mesh of a box (6 Kuhn
//! tets per cube, positively oriented), split into four parts by quadrant, with guards,
//! a skeleton, candidates and ball maps built the simple way (radial squash of each part's box
//! onto the ball), so every optional stage of a [`Scene`] is exercised.
#![allow(dead_code, clippy::needless_range_loop)]

use stardec::geometry::predicates::{orient3d, Sign};
use stardec::mesh::{Point, TetMesh};
use stardec::report::{Scene, SceneBallMap, SceneGuard};

/// Box `[0, size]` with `n` cubes per axis, 6 tets per cube.
pub fn grid_mesh(n: [usize; 3], size: [f64; 3]) -> TetMesh {
    let id = |i: usize, j: usize, k: usize| (i + (n[0] + 1) * (j + (n[1] + 1) * k)) as u32;
    let mut positions = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                positions.push([
                    size[0] * i as f64 / n[0] as f64,
                    size[1] * j as f64 / n[1] as f64,
                    size[2] * k as f64 / n[2] as f64,
                ]);
            }
        }
    }
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let corner = |b: usize| id(i + (b & 1), j + (b >> 1 & 1), k + (b >> 2 & 1));
                for p in perms {
                    let b1 = 1 << p[0];
                    let b2 = b1 | 1 << p[1];
                    let mut t = [corner(0), corner(b1), corner(b2), corner(7)];
                    let c = |v: u32| &positions[v as usize];
                    if orient3d(c(t[0]), c(t[1]), c(t[2]), c(t[3])) == Sign::Negative {
                        t.swap(2, 3);
                    }
                    tets.push(t);
                }
            }
        }
    }
    TetMesh {
        positions,
        tets,
        labels: None,
    }
}

/// Tet centroid.
pub fn centroid(mesh: &TetMesh, t: usize) -> Point {
    let c = mesh.corners(t);
    [0, 1, 2].map(|a| (c[0][a] + c[1][a] + c[2][a] + c[3][a]) / 4.0)
}

/// Four parts by quadrant of x and z around the box centre.
pub fn quadrant_parts(mesh: &TetMesh) -> Vec<u32> {
    let b = mesh.bbox();
    let mid = b.center();
    (0..mesh.tets.len())
        .map(|t| {
            let c = centroid(mesh, t);
            (c[0] >= mid[0]) as u32 + 2 * (c[2] >= mid[2]) as u32
        })
        .collect()
}

/// Map a point of the box `[lo, hi]` onto the unit ball by squashing along rays from the box
/// centre (the box boundary lands on the sphere).
pub fn squash(p: &Point, lo: &Point, hi: &Point) -> Point {
    let q: Point = [0, 1, 2].map(|a| (2.0 * p[a] - lo[a] - hi[a]) / (hi[a] - lo[a]));
    let inf = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let two = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
    if two == 0.0 {
        [0.0; 3]
    } else {
        q.map(|x| x * inf / two)
    }
}

/// The ball map of `part` (radial squash of the part's bounding box).
pub fn squash_ball_map(mesh: &TetMesh, parts: &[u32], part: u32) -> SceneBallMap {
    let tets: Vec<[u32; 4]> = (0..mesh.tets.len())
        .filter(|&t| parts[t] == part)
        .map(|t| mesh.tets[t])
        .collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in &tets {
        for &v in t {
            for a in 0..3 {
                lo[a] = lo[a].min(mesh.positions[v as usize][a]);
                hi[a] = hi[a].max(mesh.positions[v as usize][a]);
            }
        }
    }
    SceneBallMap::from_global(part, tets, &mesh.positions, |v| {
        squash(&mesh.positions[v as usize], &lo, &hi)
    })
    .expect("valid ball map")
}

/// A scene with every stage: 4 quadrant parts, a guard per part, a skeleton cross, candidates,
/// ball maps of parts 0..3 (part 3 has none), summary rows.
pub fn demo_scene(n: usize) -> (TetMesh, Scene) {
    let mesh = grid_mesh([n, n, n], [2.0, 1.0, 1.6]);
    let parts = quadrant_parts(&mesh);
    let mut guards = Vec::new();
    for p in 0..4u32 {
        let mut acc = [0.0; 3];
        let mut k = 0.0;
        for t in 0..mesh.tets.len() {
            if parts[t] == p {
                let c = centroid(&mesh, t);
                for a in 0..3 {
                    acc[a] += c[a];
                }
                k += 1.0;
            }
        }
        guards.push(SceneGuard {
            position: acc.map(|x| x / k),
            part: Some(p),
        });
    }
    let c = mesh.bbox().center();
    let nodes = vec![
        c,
        [0.3, c[1], c[2]],
        [1.7, c[1], c[2]],
        [c[0], c[1], 0.25],
        [c[0], c[1], 1.35],
    ];
    let edges = vec![[0, 1], [0, 2], [0, 3], [0, 4]];
    let candidates: Vec<Point> = (0..20)
        .map(|i| [0.1 + 0.09 * i as f64, c[1], c[2]])
        .collect();
    let maps = (0..3).map(|p| squash_ball_map(&mesh, &parts, p)).collect();
    let scene = Scene::from_tet_mesh("grid block (4 quadrant parts)", &mesh)
        .unwrap()
        .with_parts(parts)
        .unwrap()
        .with_guards(guards)
        .unwrap()
        .with_skeleton(nodes, edges)
        .unwrap()
        .with_candidates(candidates)
        .unwrap()
        .with_ball_maps(maps)
        .unwrap()
        .row("guards", "4 (lower bound 2)")
        .row("parts", "4, all certified")
        .row("time", "0.01 s");
    (mesh, scene)
}

/// Hue (degrees), saturation, value of an RGB pixel.
pub fn hsv(c: [u8; 3]) -> (f64, f64, f64) {
    stardec::report::colors::hsv(c)
}

/// Smallest angular distance between two hues, degrees.
pub fn hue_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Whether a pixel is a (shaded) version of `palette`: same hue, clearly saturated.
pub fn matches_hue(px: [u8; 3], palette: [u8; 3]) -> bool {
    let (h, s, v) = hsv(px);
    let (ph, ps, _) = hsv(palette);
    s > 0.6 * ps && v > 0.05 && hue_distance(h, ph) < 7.0
}

/// Decode a PNG to (width, height, RGB bytes); RGBA is converted by dropping alpha.
pub fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    let (w, h) = (info.width, info.height);
    let ch = info.color_type.samples();
    let mut rgb = Vec::with_capacity((w * h * 3) as usize);
    for px in buf[..info.buffer_size()].chunks(ch) {
        match ch {
            1 | 2 => rgb.extend_from_slice(&[px[0], px[0], px[0]]),
            _ => rgb.extend_from_slice(&px[..3]),
        }
    }
    (w, h, rgb)
}

/// The built-in torus-cone (Z up), tetrahedralized coarsely by TetGen, split into four parts
/// by the signs of x and y (test data for irregular tets; not a star decomposition).
#[cfg(feature = "tetgen")]
pub fn torus_cone_scene(resolution: u32) -> (TetMesh, Scene) {
    use stardec::tetrahedralize::{tetrahedralize, MaxVolume, Options};
    let surface = stardec::shapes::torus_cone(resolution);
    let mesh = tetrahedralize(
        &surface,
        &Options {
            max_volume: MaxVolume::FractionOfSolid(1.0 / 3000.0),
            ..Options::default()
        },
    )
    .expect("torus-cone tetrahedralizes");
    let parts: Vec<u32> = (0..mesh.tets.len())
        .map(|t| {
            let c = centroid(&mesh, t);
            (c[0] >= 0.0) as u32 + 2 * (c[1] >= 0.0) as u32
        })
        .collect();
    let maps = vec![squash_ball_map(&mesh, &parts, 1)];
    let mut scene = Scene::from_tet_mesh("torus-cone (test split by quadrant)", &mesh)
        .unwrap()
        .with_parts(parts)
        .unwrap()
        .with_ball_maps(maps)
        .unwrap();
    scene.view.up = stardec::report::UpAxis::Z;
    (mesh, scene)
}
