//! The `stardec` binary on good and bad inputs: exit codes, messages that name the file and
//! the fault, and no output file left behind when a command fails.

mod cli_common;

use cli_common::{shared, stardec, text};

#[test]
fn info_on_bad_models_names_the_fault() {
    let o = stardec(&[
        "info",
        shared("models/bad/open-bunny.obj").to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("not closed") && t.contains("5 holes"), "{t}");
    assert!(t.contains("open-bunny.obj"), "{t}");

    let o = stardec(&[
        "info",
        shared("models/bad/open-alligator.obj").to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("not closed") && t.contains("1 hole"), "{t}");

    let o = stardec(&[
        "info",
        shared("models/bad/self-intersecting-cow.obj")
            .to_str()
            .unwrap(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("intersects itself") && t.contains("triangles"),
        "{t}"
    );

    let o = stardec(&[
        "info",
        shared("models/bad/inside-out-horse.obj").to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("inside-out") && t.contains("flipped"), "{t}");
}

#[test]
fn tetrahedralize_refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["open-bunny.obj", "self-intersecting-cow.obj"] {
        let out = dir.path().join(format!("{bad}.mesh"));
        let o = stardec(&[
            "tetrahedralize",
            shared(&format!("models/bad/{bad}")).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{}", text(&o));
        assert!(text(&o).contains(bad), "{}", text(&o));
        assert!(!out.exists());
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn inside_out_horse_is_flipped_and_tetrahedralized() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("horse.mesh");
    let o = stardec(&[
        "tetrahedralize",
        shared("models/bad/inside-out-horse.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("warning:") && t.contains("flipped"), "{t}");
    let m = stardec::io::read_tet_mesh(&out).unwrap();
    assert!(m.tets.len() > 10_000);
    assert!(m.volume() > 0.0);
}

#[test]
fn broken_files_fail_with_file_and_location() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &[u8], &str)] = &[
        (
            "nan.obj",
            b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
            "line 3",
        ),
        (
            "range.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
            "line 4",
        ),
        ("empty.off", b"", "empty"),
        (
            "trunc.mesh",
            b"MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n",
            "trunc.mesh",
        ),
        (
            "garbage.stl",
            &[0xde, 0xad, 0xbe, 0xef, 0x00, 0x13, 0x37],
            "garbage.stl",
        ),
    ];
    for (name, bytes, needle) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let out = dir.path().join(format!("{name}.out.mesh"));
        for args in [
            vec!["info", p.to_str().unwrap()],
            vec!["convert", p.to_str().unwrap(), out.to_str().unwrap()],
        ] {
            let o = stardec(&args);
            let t = text(&o);
            assert!(!o.status.success(), "{name}: {t}");
            assert!(
                t.contains(name),
                "{name}: message does not name the file: {t}"
            );
            assert!(t.contains(needle), "{name}: expected {needle:?} in: {t}");
            assert!(!t.contains("panicked"), "{name}: {t}");
            assert!(!out.exists(), "{name}: output written");
        }
    }
}

#[test]
fn convert_round_trip_through_formats() {
    let dir = tempfile::tempdir().unwrap();
    let src = shared("tetmeshes/spot.node");
    let a = dir.path().join("a.vtu");
    let b = dir.path().join("b.msh");
    let c = dir.path().join("c.mesh");
    let s = dir.path().join("s.ply");
    for (i, o) in [(&src, &a), (&a, &b), (&b, &c)] {
        let r = stardec(&["convert", i.to_str().unwrap(), o.to_str().unwrap()]);
        assert!(r.status.success(), "{}", text(&r));
    }
    let m0 = stardec::io::read_tet_mesh(&src).unwrap();
    let m1 = stardec::io::read_tet_mesh(&c).unwrap();
    assert_eq!(m0.positions, m1.positions);
    assert_eq!(m0.tets, m1.tets);
    // A tet mesh converted to a surface format gives its boundary.
    let r = stardec(&["convert", c.to_str().unwrap(), s.to_str().unwrap()]);
    assert!(r.status.success(), "{}", text(&r));
    let surf = stardec::io::read_surface(&s).unwrap();
    let adj = m0.adjacency().unwrap();
    assert_eq!(surf.triangles.len(), adj.boundary_faces.len());
}
