//! The software PNG preview: decoded and checked against independent references (a brute-force
//! ray caster for what each pixel shows, the palette for part colours, projected guard
//! positions for the markers), plus determinism and error handling.

#![allow(clippy::needless_range_loop)]

mod report_support;

use report_support::*;
use stardec::mesh::Point;
use stardec::report::camera::Camera;
use stardec::report::colors::{self, part_color};
use stardec::report::png::{BACKGROUND_BOTTOM, BACKGROUND_TOP};
use stardec::report::{preview_image, preview_png, PreviewOptions, Scene, SceneGuard};
use stardec::Error;

fn opts(w: u32, h: u32) -> PreviewOptions {
    PreviewOptions {
        width: w,
        height: h,
        legend: false,
        ..PreviewOptions::default()
    }
}

fn count(rgb: &[u8], f: impl Fn([u8; 3]) -> bool) -> usize {
    rgb.chunks(3).filter(|p| f([p[0], p[1], p[2]])).count()
}

fn near_white(p: [u8; 3]) -> bool {
    let (_, s, v) = hsv(p);
    v > 0.72 && s < 0.16
}

#[test]
fn size_part_colours_and_background() {
    let (_, scene) = demo_scene(8);
    let png = preview_png(&scene, &opts(320, 240)).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h, rgb) = decode_png(&png);
    assert_eq!((w, h), (320, 240));
    let total = (w * h) as usize;
    // Every part shows (the default 3/4 view sees all four quadrants), each on a real share
    // of the picture.
    for p in 0..4 {
        let n = count(&rgb, |px| matches_hue(px, part_color(p)));
        assert!(
            n > total / 100,
            "part {p}: only {n} of {total} pixels have its hue"
        );
    }
    // The background gradient is in the corners (none of the model reaches them).
    let px = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    for (x, y, c) in [
        (0, 0, BACKGROUND_TOP),
        (w - 1, 0, BACKGROUND_TOP),
        (0, h - 1, BACKGROUND_BOTTOM),
        (w - 1, h - 1, BACKGROUND_BOTTOM),
    ] {
        let got = px(x, y);
        for k in 0..3 {
            assert!(
                (got[k] as i32 - c[k] as i32).abs() <= 2,
                "corner ({x}, {y}) is {got:?}, expected the background {c:?}"
            );
        }
    }
    // The model covers a good part of the frame but not all of it.
    let bg = count(&rgb, |p| {
        let (_, s, v) = hsv(p);
        s < 0.25 && v < 0.25
    });
    assert!(
        bg > total / 10 && bg < total * 9 / 10,
        "background {bg} of {total}"
    );
}

/// Brute force: cast the ray of every pixel centre through the same camera against every
/// triangle; the nearest hit's part must be the hue of the pixel, a miss must be background.
/// Returns (surface pixels, mismatches). Pixel centres exactly on an edge may differ, so callers
/// allow a small fraction of mismatches.
fn ray_cast_mismatches(
    img: &stardec::report::Image,
    tris: &[([Point; 3], u32)],
    view: &stardec::report::ViewHints,
) -> (usize, usize) {
    let (w, h) = (img.width, img.height);
    let pts: Vec<Point> = tris.iter().flat_map(|t| t.0).collect();
    let cam = Camera::fit_points(view, &pts, w as f64 / h as f64);
    let (mut surface, mut wrong) = (0usize, 0usize);
    for py in 0..h {
        for px in 0..w {
            let xn = 2.0 * (px as f64 + 0.5) / w as f64 - 1.0;
            let yn = 1.0 - 2.0 * (py as f64 + 0.5) / h as f64;
            let dir: Point = [0, 1, 2].map(|a| {
                cam.forward[a] + xn * cam.tan_x * cam.right[a] + yn * cam.tan_y * cam.up[a]
            });
            let mut best = (f64::INFINITY, u32::MAX);
            for (c, part) in tris {
                if let Some(s) = ray_triangle(&cam.eye, &dir, c) {
                    if s < best.0 {
                        best = (s, *part);
                    }
                }
            }
            let got = img.pixel(px, py);
            let ok = if best.1 == u32::MAX {
                let (_, s, v) = hsv(got);
                s < 0.25 && v < 0.3
            } else {
                surface += 1;
                matches_hue(got, part_color(best.1 as usize))
            };
            wrong += !ok as usize;
        }
    }
    (surface, wrong)
}

#[test]
fn every_pixel_matches_a_brute_force_ray_cast() {
    let (_, scene) = demo_scene(5);
    let o = PreviewOptions {
        supersample: 1,
        guards: false,
        ..opts(160, 120)
    };
    let img = preview_image(&scene, &o).unwrap();
    let parts = scene.triangle_parts();
    let tris: Vec<([Point; 3], u32)> = scene
        .boundary
        .iter()
        .zip(&parts)
        .map(|(t, &p)| (t.map(|v| scene.positions[v as usize]), p))
        .collect();
    let (surface, wrong) = ray_cast_mismatches(&img, &tris, &scene.view);
    eprintln!("ray cast: {surface} surface pixels, {wrong} mismatches");
    assert!(surface > 160 * 120 / 5, "the model covers {surface} pixels");
    assert!(
        wrong * 100 <= 160 * 120,
        "{wrong} pixels differ from the ray cast"
    );
}

/// Möller–Trumbore, both sides; distance along `dir`.
fn ray_triangle(o: &Point, dir: &Point, c: &[Point; 3]) -> Option<f64> {
    let sub = |a: &Point, b: &Point| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: &Point, b: &Point| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: &Point, b: &Point| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let e1 = sub(&c[1], &c[0]);
    let e2 = sub(&c[2], &c[0]);
    let p = cross(dir, &e2);
    let det = dot(&e1, &p);
    if det.abs() < 1e-14 {
        return None;
    }
    let t = sub(o, &c[0]);
    let u = dot(&t, &p) / det;
    let q = cross(&t, &e1);
    let v = dot(dir, &q) / det;
    if u < 0.0 || v < 0.0 || u + v > 1.0 {
        return None;
    }
    let s = dot(&e2, &q) / det;
    (s > 0.0).then_some(s)
}

#[test]
fn guard_markers_appear_where_the_guards_project() {
    let (_, scene) = demo_scene(8);
    let (w, h) = (400u32, 300u32);
    let with = preview_image(&scene, &opts(w, h)).unwrap();
    let without = preview_image(
        &scene,
        &PreviewOptions {
            guards: false,
            ..opts(w, h)
        },
    )
    .unwrap();
    assert_eq!(
        count(&without.rgb, near_white),
        0,
        "no white without guards"
    );
    // Same camera as the preview: fitted to the boundary and the guards.
    let guards = scene.guards.as_ref().unwrap();
    let mut pts: Vec<Point> = scene
        .boundary
        .iter()
        .flat_map(|t| t.map(|v| scene.positions[v as usize]))
        .collect();
    pts.extend(guards.iter().map(|g| g.position));
    let cam = Camera::fit_points(&scene.view, &pts, w as f64 / h as f64);
    for (i, g) in guards.iter().enumerate() {
        let (cx, cy, _) = cam.to_pixel(&g.position, w as f64, h as f64).unwrap();
        let mut white = 0;
        for y in (cy as i64 - 8).max(0)..(cy as i64 + 8).min(h as i64) {
            for x in (cx as i64 - 8).max(0)..(cx as i64 + 8).min(w as i64) {
                white += near_white(with.pixel(x as u32, y as u32)) as usize;
            }
        }
        assert!(
            white >= 12,
            "guard {i}: {white} marker pixels near ({cx:.0}, {cy:.0})"
        );
    }
    // All white pixels belong to some guard marker.
    let mut far = 0;
    for y in 0..h {
        for x in 0..w {
            if near_white(with.pixel(x, y)) {
                let near = guards.iter().any(|g| {
                    let (cx, cy, _) = cam.to_pixel(&g.position, w as f64, h as f64).unwrap();
                    (x as f64 - cx).hypot(y as f64 - cy) < 12.0
                });
                far += !near as usize;
            }
        }
    }
    assert_eq!(far, 0, "white pixels away from every guard");
}

#[test]
fn deterministic_bytes_whatever_the_thread_count() {
    let (_, scene) = demo_scene(6);
    let o = PreviewOptions {
        explode: 0.4,
        ..PreviewOptions::default()
    };
    let a = preview_png(&scene, &o).unwrap();
    let b = preview_png(&scene, &o).unwrap();
    assert_eq!(a, b);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| preview_png(&scene, &o).unwrap());
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| preview_png(&scene, &o).unwrap());
    assert_eq!(a, one);
    assert_eq!(a, three);
}

#[test]
fn legend_shows_exact_palette_swatches_and_stages() {
    let (_, scene) = demo_scene(6);
    let img = preview_image(&scene, &PreviewOptions::default()).unwrap();
    // The legend box is in the top-left corner; each part swatch holds its exact colour.
    let region = |c: [u8; 3]| {
        let mut n = 0;
        for y in 0..200 {
            for x in 0..300 {
                n += (img.pixel(x, y) == c) as usize;
            }
        }
        n
    };
    for p in 0..4 {
        assert!(region(part_color(p)) >= 36, "swatch of part {p}");
    }
    assert!(region(colors::GUARD) >= 36, "guard swatch");
    // Legend text is light on the dark box.
    let text = (0..40)
        .flat_map(|y| (0..300).map(move |x| (x, y)))
        .filter(|&(x, y)| img.pixel(x, y).iter().all(|&c| c >= 0xd0))
        .count();
    assert!(text > 50, "title text pixels: {text}");
    // Without the legend, that corner is background only.
    let bare = preview_image(
        &scene,
        &PreviewOptions {
            legend: false,
            ..PreviewOptions::default()
        },
    )
    .unwrap();
    for p in 0..4 {
        let n = (0..40)
            .flat_map(|y| (0..300).map(move |x| (x, y)))
            .filter(|&(x, y)| bare.pixel(x, y) == part_color(p))
            .count();
        assert_eq!(n, 0);
    }
}

/// The exploded preview against a ray cast of independently built geometry: every face of a
/// tet whose neighbour across it is in another part (or absent), moved by
/// `explode × (part centroid − solid centroid)` (all tets have the same volume here, so the
/// centroids are plain means of tet centroids).
#[test]
fn exploded_view_matches_a_brute_force_ray_cast() {
    let (mesh, scene) = demo_scene(4);
    let explode = 0.8;
    let o = PreviewOptions {
        explode,
        supersample: 1,
        guards: false,
        ..opts(160, 120)
    };
    let img = preview_image(&scene, &o).unwrap();
    let parts = &scene.parts.as_ref().unwrap().part_of_tet;
    let mut sums = [[0.0f64; 4]; 4];
    for t in 0..mesh.tets.len() {
        let c = centroid(&mesh, t);
        let s = &mut sums[parts[t] as usize];
        for a in 0..3 {
            s[a] += c[a];
        }
        s[3] += 1.0;
    }
    let all: Vec<f64> = (0..3)
        .map(|a| sums.iter().map(|s| s[a]).sum::<f64>() / mesh.tets.len() as f64)
        .collect();
    let offset: Vec<Point> = sums
        .iter()
        .map(|s| [0, 1, 2].map(|a| explode * (s[a] / s[3] - all[a])))
        .collect();
    let key = |f: [u32; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let mut tris = Vec::new();
    for t in 0..mesh.tets.len() {
        for i in 0..4 {
            let f = mesh.face(t, i);
            let same_part_neighbour = (0..mesh.tets.len()).any(|u| {
                u != t && parts[u] == parts[t] && (0..4).any(|j| key(mesh.face(u, j)) == key(f))
            });
            if !same_part_neighbour {
                let p = parts[t];
                let off = offset[p as usize];
                tris.push((
                    f.map(|v| {
                        let q = mesh.positions[v as usize];
                        [q[0] + off[0], q[1] + off[1], q[2] + off[2]]
                    }),
                    p,
                ));
            }
        }
    }
    let (surface, wrong) = ray_cast_mismatches(&img, &tris, &scene.view);
    eprintln!("ray cast: {surface} surface pixels, {wrong} mismatches");
    assert!(surface > 160 * 120 / 8, "the parts cover {surface} pixels");
    assert!(
        wrong * 100 <= 160 * 120,
        "{wrong} pixels differ from the ray cast"
    );
    // And it is a different picture from the assembled one.
    let assembled = preview_image(
        &scene,
        &PreviewOptions {
            explode: 0.0,
            ..o.clone()
        },
    )
    .unwrap();
    assert_ne!(img, assembled);
}

#[test]
fn interfaces_match_brute_force_face_pairs() {
    let (mesh, scene) = demo_scene(4);
    let parts = &scene.parts.as_ref().unwrap().part_of_tet;
    let faces = scene.part_interfaces().unwrap();
    // Brute force over all tet pairs: faces shared by tets of different parts.
    let key = |f: [u32; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let mut expected = Vec::new();
    for t in 0..mesh.tets.len() {
        for i in 0..4 {
            let f = mesh.face(t, i);
            for u in 0..mesh.tets.len() {
                if u != t && parts[u] != parts[t] && (0..4).any(|j| key(mesh.face(u, j)) == key(f))
                {
                    expected.push((t as u32, f));
                }
            }
        }
    }
    let got: Vec<(u32, [u32; 3])> = faces.iter().map(|f| (f.tet, f.vertices)).collect();
    assert_eq!(got, expected);
    assert!(faces.iter().all(|f| f.part == parts[f.tet as usize]));
    assert!(!faces.is_empty());
}

#[test]
fn scene_without_stages_renders_neutral() {
    let mesh = grid_mesh([3, 3, 3], [1.0, 1.0, 1.0]);
    let scene = Scene::from_tet_mesh("bare", &mesh).unwrap();
    let img = preview_image(&scene, &opts(200, 150)).unwrap();
    let neutral = count(&img.rgb, |p| {
        let (_, s, v) = hsv(p);
        let (_, _, nv) = hsv(colors::NEUTRAL);
        s < 0.12 && v > 0.35 && v <= nv + 0.01
    });
    assert!(neutral > 2000, "neutral surface pixels: {neutral}");
    for p in 0..4 {
        assert_eq!(count(&img.rgb, |px| matches_hue(px, part_color(p))), 0);
    }
}

#[test]
fn bad_options_and_bad_scenes_are_errors() {
    let (_, scene) = demo_scene(3);
    for o in [
        PreviewOptions {
            width: 0,
            ..PreviewOptions::default()
        },
        PreviewOptions {
            supersample: 9,
            ..PreviewOptions::default()
        },
        PreviewOptions {
            explode: f64::NAN,
            ..PreviewOptions::default()
        },
    ] {
        assert!(matches!(preview_png(&scene, &o), Err(Error::Option(_))));
    }
    let mut bad = scene.clone();
    bad.boundary[7] = [0, 1, 99_999];
    let e = preview_png(&bad, &PreviewOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("boundary triangle 7") && e.to_string().contains("99999"),
        "{e}"
    );
    let mut bad = scene.clone();
    bad.guards = Some(vec![SceneGuard {
        position: [0.0, f64::INFINITY, 0.0],
        part: None,
    }]);
    let e = preview_png(&bad, &PreviewOptions::default()).unwrap_err();
    assert!(e.to_string().contains("guard 0"), "{e}");
    let mut bad = scene;
    bad.parts.as_mut().unwrap().part_of_tet[5] = 17;
    let e = preview_png(&bad, &PreviewOptions::default()).unwrap_err();
    assert!(e.to_string().contains("tet 5 is in part 17"), "{e}");
    // An empty scene is still a picture (background only), not a panic.
    let img = preview_image(&Scene::default(), &opts(64, 48)).unwrap();
    assert_eq!(img.rgb.len(), 64 * 48 * 3);
}

#[test]
fn shared_model_preview_is_a_shaded_surface() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/models/spot.obj");
    assert!(
        std::path::Path::new(path).exists(),
        "missing shared test model {path}: the shared data directory must be next to the checkout"
    );
    let s = stardec::io::read_surface(std::path::Path::new(path)).unwrap();
    let scene = Scene::from_surface("spot", &s).unwrap();
    let img = preview_image(&scene, &opts(320, 240)).unwrap();
    let lit = count(&img.rgb, |p| {
        let (_, s, v) = hsv(p);
        s < 0.12 && v > 0.35
    });
    assert!(lit > 320 * 240 / 20, "surface pixels: {lit}");
}

/// The same ray-cast check on irregular TetGen tets of the built-in torus-cone (curved, genus
/// 1, Z up: the tube hides parts of itself, so occlusion is really exercised).
#[cfg(feature = "tetgen")]
#[test]
fn torus_cone_preview_matches_a_brute_force_ray_cast() {
    let (_, scene) = torus_cone_scene(16);
    let o = PreviewOptions {
        supersample: 1,
        guards: false,
        ..opts(160, 120)
    };
    let img = preview_image(&scene, &o).unwrap();
    let parts = scene.triangle_parts();
    let tris: Vec<([Point; 3], u32)> = scene
        .boundary
        .iter()
        .zip(&parts)
        .map(|(t, &p)| (t.map(|v| scene.positions[v as usize]), p))
        .collect();
    let (surface, wrong) = ray_cast_mismatches(&img, &tris, &scene.view);
    eprintln!("torus-cone ray cast: {surface} surface pixels, {wrong} mismatches");
    assert!(surface > 160 * 120 / 8, "the model covers {surface} pixels");
    assert!(
        wrong * 100 <= 2 * 160 * 120,
        "{wrong} pixels differ from the ray cast"
    );
}
