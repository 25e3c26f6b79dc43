//! Visibility and point-in-solid against brute-force exact references (every segment against
//! every triangle, no BVH; ray parity over all triangles with random rays), on voxel solids
//! built here (cube, comb, staircase: grid coordinates, every degeneracy) and on every shared
//! model (/work/shared/models/*.obj).

#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use stardec::geometry::locate::{Location, SolidLocator};
use stardec::geometry::segment::{self, Contact};
use stardec::mesh::{Point, Surface};
use stardec::progress::Progress;
use stardec::visibility::{self, Engine, Options, Scene};
use std::collections::HashMap;

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models");

/// Closed outward surface of a union of unit voxels (faces between filled and empty cells,
/// each split into two triangles). Manifold when no two voxels touch only along an edge.
fn voxel_surface(cells: &[[i32; 3]]) -> Surface {
    let filled: std::collections::HashSet<[i32; 3]> = cells.iter().copied().collect();
    let mut ids: HashMap<[i32; 3], u32> = HashMap::new();
    let mut s = Surface::default();
    let mut vid = |p: [i32; 3], s: &mut Surface| -> u32 {
        *ids.entry(p).or_insert_with(|| {
            s.positions.push([p[0] as f64, p[1] as f64, p[2] as f64]);
            (s.positions.len() - 1) as u32
        })
    };
    let mut sorted: Vec<[i32; 3]> = filled.iter().copied().collect();
    sorted.sort();
    for c in sorted {
        for k in 0..3 {
            for sign in [1i32, -1] {
                let mut n = c;
                n[k] += sign;
                if filled.contains(&n) {
                    continue;
                }
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let mut base = c;
                if sign > 0 {
                    base[k] += 1;
                }
                let corner = |di: i32, dj: i32| {
                    let mut p = base;
                    p[i] += di;
                    p[j] += dj;
                    p
                };
                let mut q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                if sign < 0 {
                    q.reverse();
                }
                let v: Vec<u32> = q.iter().map(|&p| vid(p, &mut s)).collect();
                s.triangles.push([v[0], v[1], v[2]]);
                s.triangles.push([v[0], v[2], v[3]]);
            }
        }
    }
    s
}

fn cube_cells(n: i32) -> Vec<[i32; 3]> {
    let mut v = Vec::new();
    for x in 0..n {
        for y in 0..n {
            for z in 0..n {
                v.push([x, y, z]);
            }
        }
    }
    v
}

/// A comb: base row y = 0, x in 0..2k+1; teeth at even x, y in 1..=3; one layer z = 0.
fn comb_cells(k: i32) -> Vec<[i32; 3]> {
    let mut v = Vec::new();
    for x in 0..(2 * k + 1) {
        v.push([x, 0, 0]);
        if x % 2 == 0 {
            for y in 1..=3 {
                v.push([x, y, 0]);
            }
        }
    }
    v
}

/// A staircase with saddle and concave corners: columns of height 1..=3 along x, 2 deep in y,
/// plus a side wing.
fn stairs_cells() -> Vec<[i32; 3]> {
    let mut v = Vec::new();
    for x in 0..3 {
        for y in 0..2 {
            for z in 0..=x {
                v.push([x, y, z]);
            }
        }
    }
    v.push([0, 2, 0]);
    v.push([0, 3, 0]);
    v.push([1, 3, 0]);
    v
}

/// Every engine / culling combination (all exact: they must agree).
fn all_options() -> Vec<Options> {
    vec![
        Options {
            engine: Engine::DirectionBins,
            cull_back_faces: true,
        },
        Options {
            engine: Engine::DirectionBins,
            cull_back_faces: false,
        },
        Options {
            engine: Engine::Bvh,
            cull_back_faces: false,
        },
    ]
}

fn brute_clear(s: &Surface, p: &Point, q: &Point) -> bool {
    s.triangles.iter().all(|t| {
        let [a, b, c] = s.tri(t);
        !segment::touches(p, q, a, b, c)
    })
}

/// Reference point location: on a closed triangle → boundary; otherwise parity of crossings
/// along random rays over all triangles, retried until no contact is degenerate.
fn brute_locate(s: &Surface, p: &Point, seed: u64) -> Location {
    for t in &s.triangles {
        let [a, b, c] = s.tri(t);
        if segment::point_on_triangle(p, a, b, c) != segment::PointOnTriangle::Outside {
            return Location::OnBoundary;
        }
    }
    let far = 4.0 * (s.bbox().diagonal() + 1.0);
    let mut st = seed | 1;
    let mut rnd = move || {
        st ^= st << 13;
        st ^= st >> 7;
        st ^= st << 17;
        (st >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    'retry: for _ in 0..100 {
        let r = [
            p[0] + far * rnd(),
            p[1] + far * rnd() + far,
            p[2] + far * rnd(),
        ];
        let mut n = 0;
        for t in &s.triangles {
            let [a, b, c] = s.tri(t);
            match segment::classify(p, &r, a, b, c) {
                Contact::Disjoint => {}
                Contact::Interior => n += 1,
                _ => continue 'retry,
            }
        }
        return if n % 2 == 1 {
            Location::Inside
        } else {
            Location::Outside
        };
    }
    panic!("no generic ray found for {p:?}");
}

#[test]
fn voxel_solids_are_valid() {
    for cells in [cube_cells(2), comb_cells(3), stairs_cells()] {
        let s = voxel_surface(&cells);
        assert!((s.signed_volume() - cells.len() as f64).abs() < 1e-9);
        assert_eq!(s.euler_characteristic(), 2);
    }
}

#[test]
fn convex_solid_interior_point_sees_every_vertex() {
    let s = voxel_surface(&cube_cells(3));
    let cands = [
        [1.5, 1.5, 1.5],
        [0.5, 2.5, 0.5],
        [1.0, 1.0, 1.0],
        [2.9, 0.1, 1.5],
    ];
    let m = visibility::compute(&s, &cands, &Options::default(), &Progress::hidden());
    for c in 0..cands.len() {
        // Every open segment from an interior point to a boundary point of a convex solid
        // runs through the open interior.
        assert_eq!(m.seen_by(c).len(), s.positions.len(), "candidate {c}");
    }
    assert!(m.unseen_vertices().is_empty());
}

#[test]
fn comb_tooth_sees_no_tip_of_another_tooth() {
    let s = voxel_surface(&comb_cells(3));
    // Under tooth 0 (x in [0, 1], y in [1, 4]) and under tooth 2 (x in [4, 5]).
    let cands = [[0.5, 2.5, 0.5], [4.5, 3.0, 0.25]];
    let m = visibility::compute(&s, &cands, &Options::default(), &Progress::hidden());
    let tip = |x0: f64| -> Vec<u32> {
        (0..s.positions.len() as u32)
            .filter(|&v| {
                let p = s.positions[v as usize];
                p[1] == 4.0 && (p[0] == x0 || p[0] == x0 + 1.0)
            })
            .collect()
    };
    for (c, own, others) in [(0usize, 0.0, [2.0, 4.0, 6.0]), (1, 4.0, [0.0, 2.0, 6.0])] {
        let seen = m.seen_by(c);
        for x0 in others {
            let t = tip(x0);
            assert_eq!(t.len(), 4);
            for v in t {
                assert!(
                    !seen.contains(&v),
                    "candidate {c} sees tip vertex {v} of tooth at {x0}"
                );
            }
        }
        // Its own tooth's tip is visible (the tooth is convex).
        for v in tip(own) {
            assert!(seen.contains(&v), "candidate {c} misses own tip {v}");
        }
    }
}

#[test]
fn degenerate_suite_on_stairs() {
    let s = voxel_surface(&stairs_cells());
    let scene = Scene::new(&s);
    // Every ordered pair of grid points of the bounding box (half-integer grid): the scene
    // agrees with brute force for segments through vertices, along edges and faces, from
    // points on the surface, to concave and saddle corners.
    let mut pts = Vec::new();
    for x in -1..=13 {
        for y in -1..=17 {
            for z in -1..=13 {
                pts.push([x as f64 * 0.25, y as f64 * 0.25, z as f64 * 0.25]);
            }
        }
    }
    let loc = SolidLocator::new(&s);
    let sources: Vec<Point> = pts
        .iter()
        .copied()
        .filter(|p| loc.locate(p) != Location::Outside)
        .step_by(37)
        .collect();
    assert!(sources.len() > 20);
    let (mut clear, mut blocked) = (0, 0);
    for p in &sources {
        let got = scene.visible_points(p, &pts);
        for (q, g) in pts.iter().zip(&got) {
            let want = brute_clear(&s, p, q);
            assert_eq!(*g, want, "{p:?} -> {q:?}");
            if want {
                clear += 1
            } else {
                blocked += 1
            }
        }
        let ids: Vec<u32> = (0..s.positions.len() as u32).collect();
        let gv = scene.visible_vertices(p, &ids);
        for v in 0..s.positions.len() {
            assert_eq!(
                gv[v],
                brute_clear(&s, p, &s.positions[v]),
                "{p:?} -> vertex {v}"
            );
        }
    }
    assert!(clear > 1000 && blocked > 1000, "{clear} {blocked}");
}

#[test]
fn point_in_solid_on_voxel_solids_matches_brute_force() {
    for (name, cells) in [
        ("cube", cube_cells(2)),
        ("comb", comb_cells(2)),
        ("stairs", stairs_cells()),
    ] {
        let s = voxel_surface(&cells);
        let loc = SolidLocator::new(&s);
        let mut counts = HashMap::new();
        for x in -1..=12 {
            for y in -1..=10 {
                for z in -1..=7 {
                    let p = [x as f64 * 0.5, y as f64 * 0.5, z as f64 * 0.5];
                    let want = brute_locate(&s, &p, (x * 1000 + y * 100 + z) as u64 + 7);
                    assert_eq!(loc.locate(&p), want, "{name} {p:?}");
                    *counts.entry(format!("{want:?}")).or_insert(0) += 1;
                }
            }
        }
        assert_eq!(counts.len(), 3, "{name}: {counts:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random quarter-grid viewpoints in and on the comb, against brute force, to every point
    /// of the quarter grid (a batch large enough for the direction bins) and to every vertex,
    /// through both engines.
    #[test]
    fn comb_grid_points_match_brute_force(src in (0i32..=28, 0i32..=16, 0i32..=4)) {
        let s = voxel_surface(&comb_cells(3));
        let scene = Scene::new(&s);
        let f = |(x, y, z): (i32, i32, i32)| [x as f64 * 0.25, y as f64 * 0.25, z as f64 * 0.25];
        let p = f(src);
        let mut targets = Vec::new();
        for x in -1..=29 {
            for y in -1..=17 {
                for z in -1..=5 {
                    targets.push(f((x, y, z)));
                }
            }
        }
        let got = scene.visible_points(&p, &targets);
        for (q, g) in targets.iter().zip(&got) {
            prop_assert_eq!(*g, brute_clear(&s, &p, q), "{:?} -> {:?}", p, q);
        }
        let want: Vec<u32> = (0..s.positions.len() as u32)
            .filter(|&v| brute_clear(&s, &p, &s.positions[v as usize]))
            .collect();
        for opts in all_options() {
            prop_assert_eq!(&scene.visible_from(&p, &opts), &want, "{:?}", opts);
        }
    }
}

fn model_paths() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(MODELS);
    assert!(
        dir.is_dir(),
        "shared models directory {MODELS} is missing: these tests need the shared test data"
    );
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    v.sort();
    assert!(
        v.len() >= 8,
        "expected the 8 shared models in {MODELS}, found {}",
        v.len()
    );
    v
}

fn sample_inside(s: &Surface, loc: &SolidLocator, n: usize, seed: u64) -> Vec<Point> {
    let bb = s.bbox();
    let mut st = seed;
    let mut rnd = move || {
        st ^= st << 13;
        st ^= st >> 7;
        st ^= st << 17;
        (st >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::new();
    let mut tries = 0;
    while out.len() < n {
        tries += 1;
        assert!(tries < 100_000, "could not sample inside");
        let p = [
            bb.min[0] + rnd() * (bb.max[0] - bb.min[0]),
            bb.min[1] + rnd() * (bb.max[1] - bb.min[1]),
            bb.min[2] + rnd() * (bb.max[2] - bb.min[2]),
        ];
        if loc.locate(&p) == Location::Inside {
            out.push(p);
        }
    }
    out
}

#[test]
fn shared_models_match_brute_force() {
    for path in model_paths() {
        let s = stardec::io::read_surface(&path).unwrap();
        let loc = SolidLocator::new(&s);
        let cands = sample_inside(&s, &loc, 3, 0x1234_5678_9abc_def1);
        // Point location: sampled points, vertices (on the boundary) and points outside.
        for (i, c) in cands.iter().enumerate() {
            assert_eq!(
                brute_locate(&s, c, i as u64 + 3),
                Location::Inside,
                "{path:?}"
            );
        }
        for v in (0..s.positions.len()).step_by(s.positions.len() / 5) {
            assert_eq!(loc.locate(&s.positions[v]), Location::OnBoundary);
        }
        let bb = s.bbox();
        let out = [bb.max[0] + 1.0, bb.max[1], bb.max[2]];
        assert_eq!(loc.locate(&out), Location::Outside);

        let m = visibility::compute(&s, &cands, &Options::default(), &Progress::hidden());
        for opts in all_options() {
            let mo = visibility::compute(&s, &cands, &opts, &Progress::hidden());
            assert_eq!(m, mo, "{path:?}: {opts:?} disagrees");
        }
        let step = (s.positions.len() / 300).max(1);
        let subset: Vec<u32> = (0..s.positions.len() as u32).step_by(step).collect();
        let scene = Scene::new(&s);
        let (mut seen, mut hidden) = (0, 0);
        for (ci, c) in cands.iter().enumerate() {
            let row = m.seen_by(ci);
            let gv = scene.visible_vertices(c, &subset);
            for (k, &v) in subset.iter().enumerate() {
                let want = brute_clear(&s, c, &s.positions[v as usize]);
                assert_eq!(
                    row.binary_search(&v).is_ok(),
                    want,
                    "{path:?} cand {ci} vertex {v}"
                );
                assert_eq!(gv[k], want);
                if want {
                    seen += 1
                } else {
                    hidden += 1
                }
            }
        }
        assert!(
            seen > 0 && hidden > 0,
            "{path:?}: {seen} seen, {hidden} hidden"
        );
    }
}

/// Known answers on the team's built-in shapes (src/shapes.rs): the k points
/// (2i + 1/2, 1/2, 1/2) in the base of comb-k together see every vertex (k guards suffice),
/// a point in a tooth sees no tip vertex of another tooth, and an interior point of the cube
/// sees every vertex; every row also agrees with brute force.
#[test]
fn builtin_shapes_known_answers() {
    let k = 4;
    let s = stardec::shapes::comb(k, 2);
    let mut cands: Vec<Point> = (0..k).map(|i| [2.0 * i as f64 + 0.5, 0.5, 0.5]).collect();
    cands.push([0.5, 3.0, 0.5]); // inside tooth 0
    cands.push([4.25, 4.5, 0.75]); // inside tooth 2
    let m = visibility::compute(&s, &cands, &Options::default(), &Progress::hidden());
    let base: Vec<u32> = (0..k).collect();
    assert!(m.covers(&base), "the k base points must see every vertex");
    for drop in 0..k {
        let fewer: Vec<u32> = base.iter().copied().filter(|&c| c != drop).collect();
        assert!(!m.covers(&fewer), "k - 1 base points cannot cover comb-{k}");
    }
    let tip_of = |v: u32| -> Option<i32> {
        let p = s.positions[v as usize];
        (p[1] == 5.0).then(|| (p[0] / 2.0).floor() as i32)
    };
    for (c, own) in [(k as usize, 0), (k as usize + 1, 2)] {
        for &v in m.seen_by(c) {
            if let Some(t) = tip_of(v) {
                assert_eq!(t, own, "cand {c} sees a tip vertex of tooth {t}");
            }
        }
        assert!(m.seen_by(c).iter().any(|&v| tip_of(v) == Some(own)));
    }
    for (c, p) in cands.iter().enumerate() {
        let want: Vec<u32> = (0..s.positions.len() as u32)
            .filter(|&v| brute_clear(&s, p, &s.positions[v as usize]))
            .collect();
        assert_eq!(m.seen_by(c), &want[..], "candidate {c}");
    }
    let cube = stardec::shapes::cube(3);
    let mc = visibility::compute(
        &cube,
        &[[0.5, 0.5, 0.5], [0.1, 0.9, 0.3]],
        &Options::default(),
        &Progress::hidden(),
    );
    assert_eq!(mc.seen_by(0).len(), cube.positions.len());
    assert_eq!(mc.seen_by(1).len(), cube.positions.len());
}
