//! Write → read round trips for every writer/reader pair: positions bit-exact, identical
//! connectivity and labels.

mod io_common;
use io_common::*;
use stardec::io::{self, CellData, CellValues, Format, VtuEncoding, VtuOptions};
use stardec::TetMesh;

#[test]
fn surface_formats_round_trip_bit_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let s = grid_surface(9);
    for ext in ["obj", "off", "ply"] {
        let p = dir.path().join(format!("s.{ext}"));
        io::write_surface(&p, &s).unwrap();
        let r = io::read_surface(&p).unwrap_or_else(|e| panic!("{ext}: {e}"));
        assert!(same_bits(&r.positions, &s.positions), "{ext}: positions");
        assert_eq!(r.triangles, s.triangles, "{ext}: triangles");
    }
}

#[test]
fn stl_round_trips_f32_coordinates_and_welds() {
    let dir = tempfile::tempdir().unwrap();
    let s = f32_surface(7);
    let p = dir.path().join("s.stl");
    io::write_surface(&p, &s).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    assert_eq!(bytes.len(), 84 + 50 * s.triangles.len());
    let r = io::read_surface(&p).unwrap();
    // Triangle soup welded back into the same indexed surface (first-appearance order).
    assert!(same_bits(&r.positions, &s.positions));
    assert_eq!(r.triangles, s.triangles);
}

#[test]
fn stl_rounds_to_nearest_f32() {
    let dir = tempfile::tempdir().unwrap();
    let s = grid_surface(4);
    let p = dir.path().join("r.stl");
    io::write_surface(&p, &s).unwrap();
    let r = io::read_surface(&p).unwrap();
    // Distinct rounded positions => same connectivity; every coordinate is the f32 rounding.
    assert_eq!(r.triangles.len(), s.triangles.len());
    for (t, u) in s.triangles.iter().zip(&r.triangles) {
        for k in 0..3 {
            let a = s.positions[t[k] as usize];
            let b = r.positions[u[k] as usize];
            for c in 0..3 {
                let want = a[c] as f32 as f64;
                assert!(want == b[c], "{} -> {} (want {want})", a[c], b[c]);
            }
        }
    }
}

fn check_tets(name: &str, r: &TetMesh, m: &TetMesh) {
    assert!(same_bits(&r.positions, &m.positions), "{name}: positions");
    assert_eq!(r.tets, m.tets, "{name}: tets");
    assert_eq!(r.labels, m.labels, "{name}: labels");
}

#[test]
fn tet_formats_round_trip_bit_exactly_with_labels() {
    let dir = tempfile::tempdir().unwrap();
    let m = cube_tets(3);
    for f in Format::ALL.iter().filter(|f| f.holds_tets()) {
        let p = dir.path().join(format!("m.{}", f.extension()));
        io::write_tet_mesh(&p, &m).unwrap();
        let r = io::read_tet_mesh(&p).unwrap_or_else(|e| panic!("{f:?}: {e}"));
        check_tets(&format!("{f:?}"), &r, &m);
    }
    // TetGen: reading from the .ele path finds the .node sibling.
    let r = io::read_tet_mesh(&dir.path().join("m.ele")).unwrap();
    check_tets("tetgen via .ele", &r, &m);
}

#[test]
fn tet_formats_without_labels() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = cube_tets(2);
    m.labels = None;
    for f in Format::ALL.iter().filter(|f| f.holds_tets()) {
        let p = dir.path().join(format!("n.{}", f.extension()));
        io::write_tet_mesh(&p, &m).unwrap();
        let r = io::read_tet_mesh(&p).unwrap();
        assert!(same_bits(&r.positions, &m.positions), "{f:?}");
        assert_eq!(r.tets, m.tets, "{f:?}");
        match f {
            // Every element of these formats carries a ref / tag: written as 0.
            Format::Medit | Format::Gmsh => {
                assert_eq!(r.labels, Some(vec![0; m.tets.len()]), "{f:?}")
            }
            _ => assert_eq!(r.labels, None, "{f:?}"),
        }
    }
}

#[test]
fn vtu_every_encoding_with_cell_data() {
    let dir = tempfile::tempdir().unwrap();
    let m = cube_tets(3);
    let nt = m.tets.len();
    let part: Vec<i32> = (0..nt as i32).map(|i| i / 5).collect();
    let quality: Vec<f64> = (0..nt).map(|i| awkward(i) * 0.5).collect();
    let data = [
        CellData::i32("part", part.clone()),
        CellData::f64("quality", quality.clone()),
    ];
    for (enc, compress) in [
        (VtuEncoding::Ascii, false),
        (VtuEncoding::Base64, false),
        (VtuEncoding::Base64, true),
    ] {
        let p = dir.path().join(format!("c-{enc:?}-{compress}.vtu"));
        io::write_vtu_with(
            &p,
            &m,
            &data,
            &VtuOptions {
                encoding: enc,
                compress,
            },
        )
        .unwrap();
        let r = io::read_tet_mesh(&p).unwrap_or_else(|e| panic!("{enc:?} {compress}: {e}"));
        check_tets(&format!("vtu {enc:?} {compress}"), &r, &m);
    }
    // Without mesh labels the first integer array ("part") becomes the labels.
    let mut nolab = m.clone();
    nolab.labels = None;
    let p = dir.path().join("part.vtu");
    io::write_vtu(&p, &nolab, &data).unwrap();
    assert_eq!(io::read_tet_mesh(&p).unwrap().labels, Some(part.clone()));
    // Same for legacy VTK.
    let p = dir.path().join("part.vtk");
    io::vtk::write(&p, &nolab, &data).unwrap();
    assert_eq!(io::read_tet_mesh(&p).unwrap().labels, Some(part));
    if let CellValues::F64(q) = &data[1].values {
        assert_eq!(q.len(), nt);
    }
}

#[test]
fn cell_data_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let m = cube_tets(1);
    let p = dir.path().join("bad.vtu");
    for data in [
        vec![CellData::i32("part", vec![1, 2])],
        vec![CellData::i32("label", vec![0; 6])],
        vec![CellData::i32("has space", vec![0; 6])],
        vec![
            CellData::i32("a", vec![0; 6]),
            CellData::f64("a", vec![0.0; 6]),
        ],
    ] {
        let e = io::write_vtu(&p, &m, &data).unwrap_err().to_string();
        assert!(e.contains("bad.vtu"), "{e}");
        assert!(!p.exists());
    }
    let mut short = m.clone();
    short.labels = Some(vec![1]);
    for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
        let q = dir.path().join(format!("short.{ext}"));
        assert!(io::write_tet_mesh(&q, &short).is_err(), "{ext}");
    }
}

#[test]
fn writers_refuse_the_wrong_kind() {
    let dir = tempfile::tempdir().unwrap();
    assert!(io::write_surface(&dir.path().join("x.mesh"), &grid_surface(3)).is_err());
    assert!(io::write_tet_mesh(&dir.path().join("x.obj"), &cube_tets(1)).is_err());
    assert!(io::write_tet_mesh(&dir.path().join("x.xyz"), &cube_tets(1)).is_err());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn converting_between_all_tet_formats_is_lossless() {
    // A chain mesh -> msh -> vtk -> vtu -> node -> mesh keeps everything.
    let dir = tempfile::tempdir().unwrap();
    let m = cube_tets(2);
    let mut cur = m.clone();
    for ext in ["mesh", "msh", "vtk", "vtu", "node", "mesh"] {
        let p = dir.path().join(format!("chain.{ext}"));
        io::write_tet_mesh(&p, &cur).unwrap();
        cur = io::read_tet_mesh(&p).unwrap();
    }
    check_tets("chain", &cur, &m);
}
