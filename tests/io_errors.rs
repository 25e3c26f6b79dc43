//! Malformed input of every class, in every format: a clean `Err` whose message names the
//! file and the location — never a panic, never an allocation sized by a lying header.

mod io_common;
use io_common::*;
use stardec::io;
use std::path::{Path, PathBuf};

fn put(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Minimal valid files with a coordinate placeholder `{X}` and an index placeholder `{I}`,
/// and the valid values for them.
fn templates() -> Vec<(&'static str, &'static str, &'static str)> {
    vec![
        ("obj", "v {X} 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {I}\n", "3"),
        ("off", "OFF\n3 1 0\n{X} 0 0\n1 0 0\n0 1 0\n3 0 1 {I}\n", "2"),
        (
            "stl",
            "solid s\nfacet normal 0 0 1\nouter loop\nvertex {X} 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n{I}",
            "",
        ),
        (
            "ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
             element face 1\nproperty list uchar int vertex_indices\nend_header\n{X} 0 0\n1 0 0\n0 1 0\n3 0 1 {I}\n",
            "2",
        ),
        (
            "mesh",
            "MeshVersionFormatted 2\nDimension 3\nVertices 4\n{X} 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n\
             Tetrahedra 1\n1 2 3 {I} 0\nEnd\n",
            "4",
        ),
        (
            "msh",
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 {X} 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n\
             $Elements\n1\n1 4 2 0 0 1 2 3 {I}\n$EndElements\n",
            "4",
        ),
        (
            "vtk",
            "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n\
             {X} 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 {I}\nCELL_TYPES 1\n10\n",
            "3",
        ),
        (
            "vtu",
            "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" NumberOfCells=\"1\">\n\
             <Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n{X} 0 0 1 0 0\n0 1 0 0 0 1\n</DataArray></Points>\n\
             <Cells><DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2 {I}</DataArray>\n\
             <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">4</DataArray>\n\
             <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray></Cells>\n\
             </Piece></UnstructuredGrid></VTKFile>\n",
            "3",
        ),
    ]
}

fn fill(t: &str, x: &str, i: &str) -> Vec<u8> {
    t.replace("{X}", x).replace("{I}", i).into_bytes()
}

#[test]
fn templates_are_valid() {
    let d = tempfile::tempdir().unwrap();
    for (ext, t, i) in templates() {
        let p = put(d.path(), &format!("ok.{ext}"), &fill(t, "0.5", i));
        io::read(&p).unwrap_or_else(|e| panic!("{ext}: {e}"));
    }
    tetgen_pair(d.path(), "ok", "0.5", "3");
    io::read(&d.path().join("ok.node")).unwrap();
}

fn tetgen_pair(dir: &Path, stem: &str, x: &str, i: &str) {
    put(
        dir,
        &format!("{stem}.node"),
        format!("4 3 0 0\n0 {x} 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n").as_bytes(),
    );
    put(
        dir,
        &format!("{stem}.ele"),
        format!("1 4 0\n0 0 1 2 {i}\n").as_bytes(),
    );
}

#[test]
fn non_finite_coordinates_in_text() {
    let d = tempfile::tempdir().unwrap();
    for x in [
        "nan", "NaN", "inf", "-inf", "infinity", "1e999", "1.0.0", "0x10",
    ] {
        for (ext, t, i) in templates() {
            let p = put(d.path(), &format!("nan.{ext}"), &fill(t, x, i));
            let e = expect_err(io::read(&p), &p);
            assert!(e.contains("line"), "{ext} {x}: {e}");
        }
        tetgen_pair(d.path(), "nan", x, "3");
        let p = d.path().join("nan.node");
        let e = expect_err(io::read(&p), &p);
        assert!(e.contains("line 2"), "{e}");
    }
}

#[test]
fn bad_indices_in_text() {
    let d = tempfile::tempdir().unwrap();
    let bad: [(&str, &[&str]); 8] = [
        ("obj", &["0", "4", "-4", "99999999999999999999", "x"]),
        ("off", &["-1", "3", "1.5", "4294967296"]),
        ("stl", &["garbage"]),
        ("ply", &["-1", "3", "x"]),
        ("mesh", &["0", "5", "-1", "4294967297"]),
        ("msh", &["0", "5", "-1", "9 10"]),
        ("vtk", &["-1", "4", "2.5"]),
        ("vtu", &["-1", "4", "1e3", "3 4"]),
    ];
    for ((ext, t, _), (ext2, values)) in templates().into_iter().zip(bad) {
        assert_eq!(ext, ext2);
        for i in values {
            let p = put(d.path(), &format!("idx.{ext}"), &fill(t, "0", i));
            expect_err(io::read(&p), &p);
        }
    }
    for i in ["-1", "4", "x"] {
        tetgen_pair(d.path(), "idx", "0", i);
        let p = d.path().join("idx.ele");
        let e = expect_err(io::read(&d.path().join("idx.node")), &p);
        assert!(e.contains("line 2"), "{e}");
    }
}

#[test]
fn out_of_range_and_non_finite_in_binary_formats() {
    let d = tempfile::tempdir().unwrap();
    // Writers do not validate, so they can produce broken binary files for the readers.
    let mut s = grid_surface(3);
    s.triangles[2][1] = s.positions.len() as u32;
    for ext in ["stl", "ply", "obj", "off"] {
        let p = d.path().join(format!("oob.{ext}"));
        if ext == "stl" {
            // Soup has no indices: the writer itself refuses, leaving no file.
            assert!(io::write_surface(&p, &s).is_err());
            assert!(!p.exists());
            continue;
        }
        io::write_surface(&p, &s).unwrap();
        expect_err(io::read(&p), &p);
    }
    let mut s = grid_surface(3);
    s.positions[4][2] = f64::NAN;
    for ext in ["stl", "ply", "obj", "off"] {
        let p = d.path().join(format!("nan.{ext}"));
        io::write_surface(&p, &s).unwrap();
        let e = expect_err(io::read(&p), &p);
        assert!(
            e.contains("non-finite") || e.contains("number"),
            "{ext}: {e}"
        );
    }
    let mut m = cube_tets(1);
    m.tets[3][2] = m.positions.len() as u32;
    for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
        let p = d.path().join(format!("oob.{ext}"));
        io::write_tet_mesh(&p, &m).unwrap();
        let e = expect_err(
            io::read(&p),
            &p.with_extension(if ext == "node" { "ele" } else { ext }),
        );
        assert!(
            e.contains("range") || e.contains("not defined"),
            "{ext}: {e}"
        );
    }
    let mut m = cube_tets(1);
    m.positions[5][0] = f64::INFINITY;
    for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
        let p = d.path().join(format!("inf.{ext}"));
        io::write_tet_mesh(&p, &m).unwrap();
        let e = expect_err(io::read(&p), &p);
        assert!(
            e.contains("non-finite") || e.contains("number"),
            "{ext}: {e}"
        );
    }
    // VTU base64 with NaN bits.
    let mut m = cube_tets(1);
    m.positions[0][1] = f64::NAN;
    let p = d.path().join("nan64.vtu");
    io::write_vtu(&p, &m, &[]).unwrap();
    let e = expect_err(io::read(&p), &p);
    assert!(e.contains("point 0"), "{e}");
    // Binary PLY with a negative index: patch the last face's last int to -1.
    let s = grid_surface(3);
    let p = d.path().join("neg.ply");
    io::write_surface(&p, &s).unwrap();
    let mut b = std::fs::read(&p).unwrap();
    let n = b.len();
    b[n - 4..].copy_from_slice(&(-1i32).to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    let e = expect_err(io::read(&p), &p);
    assert!(e.contains("-1") && e.contains("byte"), "{e}");
}

/// Valid files of every format, written by our writers (plus text STL / ASCII PLY).
fn valid_files(dir: &Path) -> Vec<PathBuf> {
    let s = grid_surface(6);
    let m = cube_tets(2);
    let mut out = Vec::new();
    for ext in ["obj", "off", "stl", "ply"] {
        let p = dir.join(format!("v.{ext}"));
        let s = if ext == "stl" {
            f32_surface(6)
        } else {
            s.clone()
        };
        io::write_surface(&p, &s).unwrap();
        out.push(p);
    }
    for ext in ["mesh", "msh", "vtk", "vtu", "ele"] {
        let p = dir.join(format!("v.{ext}"));
        io::write_tet_mesh(&p, &m).unwrap();
        out.push(p);
    }
    out.push(dir.join("v.node"));
    let mut opts = io::VtuOptions {
        compress: true,
        ..Default::default()
    };
    let p = dir.join("z.vtu");
    io::write_vtu_with(&p, &m, &[], &opts).unwrap();
    out.push(p);
    opts.encoding = io::VtuEncoding::Ascii;
    let p = dir.join("a.vtu");
    io::write_vtu_with(&p, &m, &[], &opts).unwrap();
    out.push(p);
    let mut stl = String::from("solid x\n");
    for t in &s.triangles {
        stl += "facet normal 0 0 0\nouter loop\n";
        for &v in t {
            let q = s.positions[v as usize];
            stl += &format!("vertex {:?} {:?} {:?}\n", q[0], q[1], q[2]);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid x\n";
    out.push(put(dir, "t.stl", stl.as_bytes()));
    out
}

#[test]
fn truncated_files_fail_cleanly_at_every_cut() {
    let d = tempfile::tempdir().unwrap();
    let cut = tempfile::tempdir().unwrap();
    for p in valid_files(d.path()) {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let b = std::fs::read(&p).unwrap();
        assert!(io::read(&p).is_ok(), "{name} must be valid");
        for frac in [1, 3, 10, 25, 40, 50, 60, 75, 90, 97] {
            let k = b.len() * frac / 100;
            let q = if name.ends_with(".node") || name.ends_with(".ele") {
                // Truncate one file of the pair, keep the sibling intact.
                let other = if name.ends_with(".node") {
                    "ele"
                } else {
                    "node"
                };
                std::fs::copy(
                    p.with_extension(other),
                    cut.path().join(format!("c.{other}")),
                )
                .unwrap();
                put(
                    cut.path(),
                    &format!("c.{}", p.extension().unwrap().to_string_lossy()),
                    &b[..k],
                )
            } else {
                put(cut.path(), &name, &b[..k])
            };
            let r = io::read(&q);
            if name == "v.obj" {
                // OBJ has no counts: a cut at a line end is a valid, smaller file.
                if let Err(e) = r {
                    assert!(e.to_string().contains(&name), "{e}");
                }
                continue;
            }
            let e = expect_err(r, &q);
            let _ = e;
        }
    }
}

#[test]
fn empty_garbage_and_non_files() {
    let d = tempfile::tempdir().unwrap();
    let exts = [
        "obj", "off", "stl", "ply", "mesh", "msh", "vtk", "vtu", "node", "ele",
    ];
    for ext in exts {
        let p = put(d.path(), &format!("empty.{ext}"), b"");
        if ext == "ele" {
            put(d.path(), "empty.node", b"1 3 0 0\n0 0 0 0\n");
        }
        let e = expect_err(io::read(&p), &p);
        assert!(e.contains("empty"), "{e}");
    }
    // Parsers called directly on empty bytes also refuse cleanly.
    let p = Path::new("direct.x");
    assert!(io::obj::parse(p, b"").is_err());
    assert!(io::off::parse(p, b"").is_err());
    assert!(io::stl::parse(p, b"").is_err());
    assert!(io::ply::parse(p, b"").is_err());
    assert!(io::medit::parse(p, b"").is_err());
    assert!(io::gmsh::parse(p, b"").is_err());
    assert!(io::vtk::parse(p, b"").is_err());
    assert!(io::vtu::parse(p, b"").is_err());
    assert!(io::tetgen::parse(p, b"", p, b"").is_err());
    // Pseudo-random garbage (fixed seed), with and without a plausible first line.
    let mut x: u64 = 0x9E3779B97F4A7C15;
    let mut rnd = |n: usize| -> Vec<u8> {
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 24) as u8
            })
            .collect()
    };
    let heads: [(&str, &[u8]); 10] = [
        ("obj", b"v "),
        ("off", b"OFF\n"),
        ("stl", b"solid "),
        (
            "ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n",
        ),
        ("mesh", b"MeshVersionFormatted 2\n"),
        ("msh", b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"),
        (
            "vtk",
            b"# vtk DataFile Version 4.2\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 9 float\n",
        ),
        ("vtu", b"<VTKFile type=\"UnstructuredGrid\">"),
        ("node", b"3 3 0 0\n"),
        ("ele", b"1 4 0\n"),
    ];
    for (ext, head) in heads {
        for n in [1, 7, 100, 5000] {
            for with_head in [false, true] {
                let mut b = if with_head { head.to_vec() } else { Vec::new() };
                b.extend(rnd(n));
                let p = put(d.path(), &format!("junk.{ext}"), &b);
                if ext == "ele" || ext == "node" {
                    put(
                        d.path(),
                        &format!("junk.{}", if ext == "ele" { "node" } else { "ele" }),
                        b"",
                    );
                }
                let r = io::read(&p);
                assert!(r.is_err(), "{ext} garbage of {n} bytes parsed");
                let e = r.unwrap_err().to_string();
                assert!(e.contains("junk."), "{e}");
            }
        }
    }
    // A directory, /dev/null behind a mesh extension, a missing file.
    let dirp = d.path().join("folder.obj");
    std::fs::create_dir(&dirp).unwrap();
    let e = expect_err(io::read(&dirp), &dirp);
    assert!(e.contains("directory"), "{e}");
    let null = d.path().join("null.mesh");
    std::os::unix::fs::symlink("/dev/null", &null).unwrap();
    let e = expect_err(io::read(&null), &null);
    assert!(e.contains("regular file"), "{e}");
    let missing = d.path().join("missing.vtu");
    let e = io::read(&missing).unwrap_err().to_string();
    assert!(e.contains("missing.vtu"), "{e}");
}

#[test]
fn huge_header_counts_with_short_bodies() {
    // 10^15 records: any allocation sized from the header would abort the test process.
    let d = tempfile::tempdir().unwrap();
    const N: &str = "1000000000000000";
    let mut cases: Vec<(String, Vec<u8>)> = vec![
        ("off".into(), format!("OFF\n{N} 1 0\n0 0 0\n").into_bytes()),
        ("off".into(), format!("OFF\n3 {N} 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").into_bytes()),
        (
            "ply".into(),
            format!("ply\nformat binary_little_endian 1.0\nelement vertex {N}\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0").into_bytes(),
        ),
        (
            "ply".into(),
            format!("ply\nformat ascii 1.0\nelement vertex {N}\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n").into_bytes(),
        ),
        ("mesh".into(), format!("MeshVersionFormatted 2\nDimension 3\nVertices {N}\n0 0 0 0\n").into_bytes()),
        (
            "mesh".into(),
            format!("MeshVersionFormatted 2\nDimension 3\nVertices 1\n0 0 0 0\nTetrahedra {N}\n1 1 1 1 0\n").into_bytes(),
        ),
        ("msh".into(), format!("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{N}\n1 0 0 0\n").into_bytes()),
        (
            "msh".into(),
            format!("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 {N} 1 1\n3 1 0 {N}\n1\n").into_bytes(),
        ),
        (
            "vtk".into(),
            format!("# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {N} double\n0 0 0\n").into_bytes(),
        ),
        (
            "vtk".into(),
            format!("# vtk DataFile Version 4.2\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS {N} double\n\0\0\0\0").into_bytes(),
        ),
        (
            "vtk".into(),
            format!("# vtk DataFile Version 5.1\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n0 0 0\nCELLS {N} {N}\nOFFSETS vtktypeint64\n0\n").into_bytes(),
        ),
        (
            "vtu".into(),
            format!("<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"{N}\" NumberOfCells=\"1\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0</DataArray></Points></Piece></UnstructuredGrid></VTKFile>").into_bytes(),
        ),
        (
            "vtu".into(),
            // A base64 header claiming 2^40 bytes.
            b"<VTKFile type=\"UnstructuredGrid\" header_type=\"UInt64\"><UnstructuredGrid><Piece NumberOfPoints=\"1\" NumberOfCells=\"1\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">AAAAAAAB AAA=</DataArray></Points></Piece></UnstructuredGrid></VTKFile>".to_vec(),
        ),
        ("node".into(), format!("{N} 3 0 0\n0 0 0 0\n").into_bytes()),
    ];
    // Binary STL whose count says 2^32-1 triangles.
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&u32::MAX.to_le_bytes());
    stl.extend_from_slice(&[0u8; 50]);
    cases.push(("stl".into(), stl));
    for (k, (ext, b)) in cases.iter().enumerate() {
        let p = put(d.path(), &format!("huge{k}.{ext}"), b);
        if ext == "node" {
            put(d.path(), &format!("huge{k}.ele"), b"1 4 0\n0 0 0 0 0\n");
        }
        expect_err(io::read(&p), &p);
    }
}

#[test]
fn non_utf8_text_is_refused_with_its_line() {
    let d = tempfile::tempdir().unwrap();
    for (ext, t, i) in templates() {
        if ext == "stl" {
            continue;
        }
        let mut b = fill(t, "0", i);
        // Corrupt a byte on the third line.
        let nl: Vec<usize> = b
            .iter()
            .enumerate()
            .filter(|(_, &c)| c == b'\n')
            .map(|(k, _)| k)
            .collect();
        // (Line 3 of a VTK file names the encoding; corrupt a data line there.)
        let line = if ext == "vtk" { 5 } else { 3 };
        b.insert(nl[line - 2] + 1, 0xE9);
        let p = put(d.path(), &format!("latin1.{ext}"), &b);
        let e = expect_err(io::read(&p), &p);
        assert!(e.contains("UTF-8") || e.contains("text"), "{ext}: {e}");
        assert!(e.contains(&format!("line {line}")), "{ext}: {e}");
    }
    let mut b = b"solid x\nfacet normal 0 0 1\n".to_vec();
    b.push(0xFF);
    let p = put(d.path(), "bin.stl", &b);
    expect_err(io::read(&p), &p);
}

#[test]
fn wrong_or_missing_headers() {
    let d = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &str); 10] = [
        (
            "off",
            b"3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
            "OFF header",
        ),
        ("ply", b"format ascii 1.0\nend_header\n", "ply"),
        (
            "ply",
            b"ply\nformat ascii 2.0 x\nelement vertex 0\nend_header\n",
            "face",
        ),
        (
            "ply",
            b"ply\nformat middle_endian 1.0\nend_header\n",
            "format",
        ),
        ("mesh", b"Dimension 3\nVertices 0\n", "MeshVersionFormatted"),
        (
            "mesh",
            b"MeshVersionFormatted 2\nDimension 2\n",
            "Dimension 2",
        ),
        ("msh", b"$Nodes\n0\n$EndNodes\n", "$MeshFormat"),
        ("msh", b"$MeshFormat\n3.0 0 8\n$EndMeshFormat\n", "version"),
        ("vtk", b"vtk file\nx\nASCII\n", "header"),
        (
            "vtu",
            b"<VTKFile type=\"PolyData\"></VTKFile>",
            "UnstructuredGrid",
        ),
    ];
    for (ext, b, needle) in cases {
        let p = put(d.path(), &format!("head.{ext}"), b);
        let e = expect_err(io::read(&p), &p);
        assert!(e.contains(needle), "{ext}: {e}");
    }
    let p = put(d.path(), "x.unknown", b"v 0 0 0\n");
    let e = io::read(&p).unwrap_err().to_string();
    assert!(e.contains("unknown extension"), "{e}");
}
