//! The HTML report without a browser: self-contained (nothing fetched), the embedded data
//! decodes back to the scene, user text cannot inject markup, stages that did not run say so,
//! ball maps are re-checked exactly, and bad scenes are errors naming the element.

mod report_support;

use base64::Engine as _;
use report_support::*;
use stardec::mesh::{tet_volume, Point, TetMesh};
use stardec::report::{html, Scene, SceneBallMap};

/// The JSON data block of a report.
fn data(page: &str) -> serde_json::Value {
    let open = "<script id=\"stardec-data\" type=\"application/json\">";
    let i = page.find(open).expect("data block") + open.len();
    let j = i + page[i..].find("</script>").expect("end of data block");
    serde_json::from_str(&page[i..j]).expect("data block is JSON")
}

fn bytes(v: &serde_json::Value) -> (String, Vec<u8>) {
    let t = v["t"].as_str().unwrap().to_string();
    let b = base64::engine::general_purpose::STANDARD
        .decode(v["b"].as_str().unwrap())
        .unwrap();
    (t, b)
}

fn f32s(v: &serde_json::Value) -> Vec<f32> {
    let (t, b) = bytes(v);
    assert_eq!(t, "f32");
    b.chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

fn ints(v: &serde_json::Value) -> Vec<u32> {
    let (t, b) = bytes(v);
    let out: Vec<u32> = match t.as_str() {
        "u8" => b.iter().map(|&x| x as u32).collect(),
        "u16" => b
            .chunks(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]) as u32)
            .collect(),
        "u32" => b
            .chunks(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
        t => panic!("unknown type {t}"),
    };
    assert_eq!(out.len(), v["n"].as_u64().unwrap() as usize);
    out
}

#[test]
fn self_contained_page_without_network_references() {
    let (_, scene) = demo_scene(4);
    let page = html(&scene).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    let lower = page.to_ascii_lowercase();
    for bad in [
        "http://",
        "https://",
        "<link",
        "src=",
        "@import",
        "url(",
        "xmlhttprequest",
        "@font-face",
        "websocket",
        "import(",
    ] {
        assert!(!lower.contains(bad), "the page contains {bad:?}");
    }
    assert_eq!(
        lower.matches("fetch(").count(),
        lower.matches("texelfetch(").count(),
        "the page calls fetch()"
    );
    // Exactly two scripts (data + viewer) and one style, all inline.
    assert_eq!(lower.matches("<script").count(), 2);
    assert_eq!(lower.matches("</script>").count(), 2);
    assert_eq!(lower.matches("<style>").count(), 1);
    assert!(page.contains("getContext('webgl2'"));
    // Same scene, same bytes.
    assert_eq!(page, html(&scene).unwrap());
}

#[test]
fn embedded_arrays_decode_to_the_scene() {
    let (mesh, scene) = demo_scene(5);
    let page = html(&scene).unwrap();
    let d = data(&page);
    let origin: Vec<f64> = d["origin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let centre = scene.bbox().center();
    assert_eq!(origin, centre.to_vec());
    let pos = f32s(&d["positions"]);
    assert_eq!(pos.len(), 3 * mesh.positions.len());
    for (v, p) in mesh.positions.iter().enumerate() {
        for a in 0..3 {
            assert_eq!(pos[3 * v + a], (p[a] - centre[a]) as f32);
        }
    }
    let tets = ints(&d["tets"]);
    assert_eq!(
        tets,
        mesh.tets.iter().flatten().copied().collect::<Vec<_>>()
    );
    let boundary = ints(&d["boundary"]);
    assert_eq!(
        boundary,
        scene.boundary.iter().flatten().copied().collect::<Vec<_>>()
    );
    assert_eq!(ints(&d["boundary_tet"]), scene.boundary_tet);
    assert_eq!(
        ints(&d["part_of_tet"]),
        scene.parts.as_ref().unwrap().part_of_tet
    );
    // Parts: palette colours and exploded offsets from volume-weighted centroids.
    let parts = d["parts"].as_array().unwrap();
    assert_eq!(parts.len(), 4);
    for (p, part) in parts.iter().enumerate() {
        let c = stardec::report::colors::part_color(p);
        let got: Vec<u64> = part["color"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        assert_eq!(got, c.iter().map(|&x| x as u64).collect::<Vec<_>>());
        let n = scene
            .parts
            .as_ref()
            .unwrap()
            .part_of_tet
            .iter()
            .filter(|&&q| q as usize == p)
            .count();
        assert_eq!(part["tets"].as_u64().unwrap(), n as u64);
    }
    // Guards with their parts, skeleton, candidates.
    let g = f32s(&d["guards"]);
    let guards = scene.guards.as_ref().unwrap();
    assert_eq!(g.len(), 3 * guards.len());
    for (i, gd) in guards.iter().enumerate() {
        assert_eq!(g[3 * i + 1], (gd.position[1] - centre[1]) as f32);
        assert_eq!(d["guard_part"][i].as_i64().unwrap(), i as i64);
    }
    assert_eq!(ints(&d["skeleton"]["edges"]), vec![0, 1, 0, 2, 0, 3, 0, 4]);
    assert_eq!(f32s(&d["candidates"]).len(), 60);
    // Ball maps: three parts (0, 1, 2), ball coordinates as given.
    let balls = d["balls"].as_array().unwrap();
    assert_eq!(balls.len(), 3);
    for (b, map) in balls.iter().zip(scene.ball_maps.as_ref().unwrap()) {
        assert_eq!(b["part"].as_u64().unwrap(), map.part as u64);
        let ball = f32s(&b["ball"]);
        for (v, p) in map.ball.iter().enumerate() {
            assert_eq!(ball[3 * v + 2], p[2] as f32);
        }
        assert_eq!(
            ints(&b["tets"]),
            map.tets.iter().flatten().copied().collect::<Vec<_>>()
        );
    }
}

#[test]
fn user_text_cannot_inject_markup() {
    let (_, scene) = demo_scene(3);
    let evil = "</script><script>alert(1)</script><img src=x onerror=alert(2)>";
    let scene = scene
        .row(evil, evil)
        .with_part_notes(vec![evil.into(), "ok".into(), "".into(), evil.into()])
        .unwrap();
    let mut scene = scene;
    scene.title = evil.into();
    let page = html(&scene).unwrap();
    assert!(!page.contains("<script>alert"));
    assert!(!page.contains("<img"));
    assert_eq!(page.to_ascii_lowercase().matches("<script").count(), 2);
    // The title survives intact through the JSON.
    assert_eq!(data(&page)["title"].as_str().unwrap(), evil);
    assert!(page.contains("&lt;/script&gt;&lt;script&gt;alert(1)"));
}

#[test]
fn stages_that_did_not_run_say_so() {
    let mesh = grid_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
    let scene = Scene::from_tet_mesh("bare mesh", &mesh).unwrap();
    let page = html(&scene).unwrap();
    let stages = &page[page.find("id=\"stages\"").unwrap()..page.find("</table>").unwrap()];
    for stage in [
        "skeleton",
        "candidates",
        "guards",
        "decomposition",
        "ball maps",
    ] {
        let row = format!("<tr><td>{stage}</td><td class=\"not-run\">not run</td></tr>");
        assert!(stages.contains(&row), "missing {row}");
    }
    assert!(page.contains("decomposition not run"));
    assert!(page.contains("The ball-map stage was not run."));
    let d = data(&page);
    for k in ["guards", "skeleton", "candidates", "balls", "part_of_tet"] {
        assert!(d[k].is_null(), "{k} should be null");
    }
    // With every stage, no "not run" in the stage table.
    let (_, full) = demo_scene(3);
    let page = html(&full).unwrap();
    let stages = &page[page.find("id=\"stages\"").unwrap()..page.find("</table>").unwrap()];
    assert!(!stages.contains("not run"));
    assert!(stages.contains("3 of 4 parts mapped; 0 inverted, 0 flat tets"));
    // A part without a ball map is named as such.
    assert!(page.contains("3 of 4 parts have a ball map"));
}

#[test]
fn ball_maps_are_rechecked_exactly() {
    let (mesh, scene) = demo_scene(3);
    let parts = scene.parts.as_ref().unwrap().part_of_tet.clone();
    let mut map = squash_ball_map(&mesh, &parts, 3);
    // Break it: swap two vertices' ball positions (inverts tets around them), and make one tet
    // exactly flat (a new vertex on top of one of its corners).
    map.ball.swap(0, 1);
    let flat_tet = map.tets.len() - 1;
    let t = map.tets[flat_tet];
    let copy: Point = map.ball[t[0] as usize];
    map.ball.push(copy);
    map.positions.push(mesh.positions[0]);
    let new = (map.ball.len() - 1) as u32;
    map.tets[flat_tet] = [t[0], t[1], new, t[3]];
    // Independent reference: signed volume in f64 (these configurations are far from
    // degenerate except the collinear one, which is exactly flat by construction).
    let mut expected_bad = Vec::new();
    let mut expected_inv = 0;
    for (k, tet) in map.tets.iter().enumerate() {
        let p = |i: usize| &map.ball[tet[i] as usize];
        let v = tet_volume(p(0), p(1), p(2), p(3));
        if k == flat_tet {
            expected_bad.push(k as u64);
        } else if v < 0.0 {
            expected_bad.push(k as u64);
            expected_inv += 1;
        } else {
            assert!(v > 1e-9, "unexpectedly near-flat tet {k}");
        }
    }
    assert!(expected_inv > 0);
    let scene = scene.with_ball_map(map).unwrap();
    let page = html(&scene).unwrap();
    let d = data(&page);
    let b = &d["balls"][3];
    assert_eq!(b["part"].as_u64().unwrap(), 3);
    assert_eq!(b["inverted"].as_u64().unwrap(), expected_inv);
    assert_eq!(b["flat"].as_u64().unwrap(), 1);
    let bad: Vec<u64> = b["bad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(bad, expected_bad);
    assert!(page.contains(&format!("{expected_inv} inverted, 1 flat tets")));
}

#[test]
fn bad_scenes_are_errors_naming_the_element() {
    let (mesh, scene) = demo_scene(3);
    let msg = |s: &Scene| html(s).unwrap_err().to_string();
    let mut s = scene.clone();
    s.tets[4][2] = 1_000_000;
    assert!(msg(&s).contains("tet 4 references vertex 1000000"));
    let mut s = scene.clone();
    s.skeleton.as_mut().unwrap().edges[2] = [0, 9];
    assert!(msg(&s).contains("skeleton edge 2 references node 9"));
    let mut s = scene.clone();
    s.ball_maps.as_mut().unwrap()[1].part = 8;
    assert!(msg(&s).contains("ball map 1 (part 8)"));
    let mut s = scene.clone();
    s.ball_maps.as_mut().unwrap()[0].ball.pop();
    assert!(msg(&s).contains("ball coordinates for"));
    let mut s = scene.clone();
    s.positions[3] = [f64::NAN, 0.0, 0.0];
    assert!(msg(&s).contains("vertex 3 has a non-finite coordinate"));
    let mut s = scene.clone();
    s.positions[3] = [1e300, 0.0, 0.0];
    assert!(msg(&s).contains("too large for the viewer"));
    // A face shared by three tets.
    let mut m = mesh.clone();
    m.tets.push(m.tets[0]);
    let e = Scene::from_tet_mesh("x", &m).unwrap_err().to_string();
    assert!(e.contains("shared by 3 tets"), "{e}");
    let mut s = scene;
    s.tets.push(s.tets[0]);
    s.parts.as_mut().unwrap().part_of_tet.push(0);
    assert!(msg(&s).contains("shared by 3 tets"));
    // Builders check lengths and part ids.
    assert!(Scene::from_tet_mesh("x", &mesh)
        .unwrap()
        .with_parts(vec![0; 3])
        .is_err());
    let mut ids = vec![0u32; mesh.tets.len()];
    ids[2] = 4_000_000_000;
    let e = Scene::from_tet_mesh("x", &mesh)
        .unwrap()
        .with_parts(ids)
        .unwrap_err()
        .to_string();
    assert!(e.contains("part id 4000000000"), "{e}");
    assert!(SceneBallMap::from_part(
        0,
        &TetMesh {
            positions: vec![[0.0; 3]; 4],
            tets: vec![[0, 1, 2, 3]],
            labels: None
        },
        vec![[0.0; 3]; 3]
    )
    .is_err());
}

#[test]
fn surface_only_scene_has_no_tets_and_still_renders() {
    let mesh = grid_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
    let s = Scene::from_tet_mesh("b", &mesh).unwrap();
    let surface = stardec::mesh::Surface {
        positions: s.positions.clone(),
        triangles: s.boundary.clone(),
    };
    let scene = Scene::from_surface("surface", &surface).unwrap();
    let page = html(&scene).unwrap();
    let d = data(&page);
    assert!(d["tets"].is_null() && d["boundary_tet"].is_null());
    assert_eq!(ints(&d["boundary"]).len(), 3 * surface.triangles.len());
    assert!(!d["decomposed"].as_bool().unwrap());
}

#[test]
fn a_130k_tet_model_stays_a_few_megabytes() {
    // 28³ cubes × 6 = 131,712 tets, 24,389 vertices, 9,408 boundary triangles; every part
    // with a ball map (the ball maps double the tet data).
    let mesh = grid_mesh([28, 28, 28], [1.0, 1.0, 1.0]);
    let parts = quadrant_parts(&mesh);
    let maps = (0..4).map(|p| squash_ball_map(&mesh, &parts, p)).collect();
    let scene = Scene::from_tet_mesh("big", &mesh)
        .unwrap()
        .with_parts(parts)
        .unwrap()
        .with_ball_maps(maps)
        .unwrap();
    let page = html(&scene).unwrap();
    eprintln!(
        "report.html for {} tets, {} vertices, {} boundary triangles, 4 ball maps: {:.2} MB",
        scene.tets.len(),
        scene.positions.len(),
        scene.boundary.len(),
        page.len() as f64 / 1e6
    );
    assert!(page.len() < 6_000_000, "{} bytes", page.len());
}
