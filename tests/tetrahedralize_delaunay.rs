//! `delaunay`: positive tets, empty circumspheres (exact insphere against every point),
//! volume of the convex hull, duplicates left out.

#![cfg(feature = "tetgen")]

use stardec::geometry::predicates::{insphere, orient3d, Sign};
use stardec::mesh::{tet_volume, Point};
use stardec::tetrahedralize::delaunay;

fn check_delaunay(points: &[Point], tets: &[[u32; 4]]) {
    for (t, tet) in tets.iter().enumerate() {
        let c = tet.map(|v| &points[v as usize]);
        assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Sign::Positive, "tet {t}");
        for (i, p) in points.iter().enumerate() {
            if tet.contains(&(i as u32)) {
                continue;
            }
            assert_ne!(
                insphere(c[0], c[1], c[2], c[3], p),
                Sign::Positive,
                "point {i} inside the circumsphere of tet {t}"
            );
        }
    }
}

#[test]
fn random_points() {
    let mut s = 0x243f6a8885a308d3u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut pts: Vec<Point> = (0..300).map(|_| [rnd(), rnd(), rnd()]).collect();
    // The unit cube's corners make the hull exactly the cube.
    for i in 0..8 {
        pts.push([(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64]);
    }
    let tets = delaunay(&pts).unwrap();
    check_delaunay(&pts, &tets);
    let vol: f64 = tets
        .iter()
        .map(|t| {
            let c = t.map(|v| &pts[v as usize]);
            tet_volume(c[0], c[1], c[2], c[3])
        })
        .sum();
    assert!((vol - 1.0).abs() < 1e-12, "{vol}");
    // Every point is a vertex of some tet.
    let mut used = vec![false; pts.len()];
    for t in &tets {
        for &v in t {
            used[v as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u));
}

#[test]
fn cospherical_grid_and_duplicates() {
    let mut pts: Vec<Point> = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                pts.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    pts.push([1.0, 2.0, 3.0]); // duplicate of an earlier point
    let dup = pts.len() as u32 - 1;
    let tets = delaunay(&pts).unwrap();
    check_delaunay(&pts, &tets);
    let vol: f64 = tets
        .iter()
        .map(|t| {
            let c = t.map(|v| &pts[v as usize]);
            tet_volume(c[0], c[1], c[2], c[3])
        })
        .sum();
    assert!((vol - 27.0).abs() < 1e-12, "{vol}");
    assert!(
        tets.iter().all(|t| !t.contains(&dup)),
        "duplicate point in a tet"
    );
}
