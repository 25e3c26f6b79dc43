//! Readers on hand-written files covering the variants of each format, against the
//! answers worked out by hand from the file text.

use stardec::io;
use std::path::Path;

fn put(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

const SQUARE_PTS: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];

#[test]
fn obj_variants() {
    let d = tempfile::tempdir().unwrap();
    let src = "# comment\r\nmtllib x.mtl\r\no square\r\nv 0 0 0\r\nv 1 0 0 1.0\r\nvt 0.5 0.5\r\nvn 0 0 1\r\n\
               v 1 1 0 0.2 0.3 0.4\r\nv 0 1 0 # trailing comment\r\ng grp\r\nusemtl m\r\ns off\r\n\
               f 1/1/1 2/1/1 3/1/1 4/1/1\r\nf -4//1 -2//1 -1//1\r\nf 1/1 2/1 3/1\r\nl 1 2\r\n";
    let s = io::read_surface(&put(d.path(), "v.obj", src.as_bytes())).unwrap();
    assert_eq!(s.positions, SQUARE_PTS);
    assert_eq!(
        s.triangles,
        vec![[0, 1, 2], [0, 2, 3], [0, 2, 3], [0, 1, 2]],
        "quad fan-triangulated, negative relative indices resolved"
    );
}

#[test]
fn off_variants() {
    let d = tempfile::tempdir().unwrap();
    let plain = "OFF\n# c\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    let coff =
        "COFF\n4 2 5\n\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 1 1 1 1\n0 1 0 0 0 0 0\n\
                3 0 1 2 255 0 0\n3 0 2 3 # comment\n";
    let noff = "NOFF 4 2 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n3 0 2 3\n";
    for (name, src) in [("p.off", plain), ("c.off", coff), ("n.off", noff)] {
        let s = io::read_surface(&put(d.path(), name, src.as_bytes()))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.positions, SQUARE_PTS, "{name}");
        assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3]], "{name}");
    }
    let e = io::read_surface(&put(d.path(), "4.off", b"4OFF\n1 1 0\n0 0 0 0\n3 0 0 0\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("4OFF"), "{e}");
}

fn tri_soup_ascii(name: &str) -> String {
    format!(
        "solid {name}\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 1 1 0\n  endloop\n endfacet\n\
         facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 1 0\n vertex 0 1 0\n endloop\n endfacet\nendsolid {name}\n"
    )
}

#[test]
fn stl_ascii_and_binary_starting_with_solid() {
    let d = tempfile::tempdir().unwrap();
    let s = io::read_surface(&put(d.path(), "a.stl", tri_soup_ascii("sq").as_bytes())).unwrap();
    assert_eq!(s.positions, SQUARE_PTS);
    assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    // Two solids in one file.
    let two = tri_soup_ascii("a") + &tri_soup_ascii("b");
    let s2 = io::read_surface(&put(d.path(), "two.stl", two.as_bytes())).unwrap();
    assert_eq!(s2.triangles.len(), 4);
    assert_eq!(s2.positions.len(), 4);
    // Binary whose header begins with "solid"; -0.0 welded with 0.0.
    let mut b = Vec::new();
    let mut header = [b' '; 80];
    header[..11].copy_from_slice(b"solid fake ");
    b.extend_from_slice(&header);
    b.extend_from_slice(&2u32.to_le_bytes());
    let tris: [[[f32; 3]; 3]; 2] = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        [[-0.0, 0.0, -0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ];
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    let s3 = io::read_surface(&put(d.path(), "b.stl", &b)).unwrap();
    assert_eq!(s3.positions, SQUARE_PTS);
    assert_eq!(s3.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    // The first appearance keeps its bits (+0.0 here).
    assert!(s3.positions[0][0].is_sign_positive());
}

fn ply_binary(big: bool) -> Vec<u8> {
    let fmt = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = format!(
        "ply\nformat {fmt} 1.0\ncomment extra elements and properties\nobj_info x\n\
         element vertex 4\nproperty float x\nproperty uchar red\nproperty double y\n\
         property list uchar int extra\nproperty short z\n\
         element edge 1\nproperty int vertex1\nproperty int vertex2\n\
         element face 2\nproperty list ushort uint vertex_indices\nproperty list uchar float texcoord\n\
         element material 1\nproperty list int uchar name\nend_header\n"
    )
    .into_bytes();
    macro_rules! put {
        ($v:expr) => {
            if big {
                b.extend_from_slice(&$v.to_be_bytes())
            } else {
                b.extend_from_slice(&$v.to_le_bytes())
            }
        };
    }
    for (i, p) in SQUARE_PTS.iter().enumerate() {
        put!(p[0] as f32);
        put!(7u8);
        put!(p[1]);
        put!(i as u8); // list of i ints
        for k in 0..i {
            put!(k as i32);
        }
        put!(p[2] as i16);
    }
    put!(0i32);
    put!(1i32);
    for f in [[0u32, 1, 2], [0, 2, 3]] {
        put!(3u16);
        for v in f {
            put!(v);
        }
        put!(2u8);
        put!(0.5f32);
        put!(0.25f32);
    }
    put!(3i32);
    b.extend_from_slice(b"abc");
    b
}

#[test]
fn ply_all_encodings_skip_other_elements_and_lists() {
    let d = tempfile::tempdir().unwrap();
    for big in [false, true] {
        let s = io::read_surface(&put(d.path(), "b.ply", &ply_binary(big))).unwrap();
        assert_eq!(s.positions, SQUARE_PTS, "big={big}");
        assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3]], "big={big}");
    }
    let ascii = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n\
                 property double z\nproperty list uchar int junk\nelement face 1\n\
                 property list uchar int vertex_index\nend_header\n0 0 0 0\n1 0 0 2 5 6\n1 1 0 0\n0 1 0 1 9\n4 0 1 2 3\n";
    let s = io::read_surface(&put(d.path(), "a.ply", ascii.as_bytes())).unwrap();
    assert_eq!(s.positions, SQUARE_PTS);
    assert_eq!(s.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

const ONE_TET_PTS: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 1.0],
];

#[test]
fn medit_skips_sections_and_ignores_keyword_case() {
    let d = tempfile::tempdir().unwrap();
    let src = "# header comment\nmeshversionformatted\n1\n\n DIMENSION 3\nvertices 5\n0 0 0 1 1 0 0 2\n0 1 0 3\n\
               0 0 1 4 1 1 1 5\nEdges 1\n1 2 0\nCorners 2 1 2\nRequiredVertices\n1\n3\nTriangles 2\n1 2 3 7\n1 2 4 7\n\
               Normals 1\n0 0 1\nNormalAtVertices 1 1 1\nTetrahedra 2\n1 2 3 4 -5\n2 3 4 5 12 # comment\nend\n";
    let m = io::read_tet_mesh(&put(d.path(), "m.mesh", src.as_bytes())).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, Some(vec![-5, 12]));
    let e = io::read_tet_mesh(&put(
        d.path(),
        "u.mesh",
        b"MeshVersionFormatted 2\nDimension 3\nMystery 3\n1 2 3\n",
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("Mystery") && e.contains("line 3"), "{e}");
}

#[test]
fn gmsh_22_sparse_tags_and_other_elements() {
    let d = tempfile::tempdir().unwrap();
    let src = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 7 \"vol\"\n$EndPhysicalNames\n\
               $Nodes\n5\n10 0 0 0\n20 1 0 0\n5 0 1 0\n1000000 0 0 1\n7 1 1 1\n$EndNodes\n\
               $Elements\n4\n1 15 2 0 10 10\n2 2 2 0 1 10 20 5\n3 4 2 7 1 10 20 5 1000000\n4 4 3 8 2 0 20 5 1000000 7\n$EndElements\n\
               $NodeData\n1\n\"x\"\n$EndNodeData\n";
    let m = io::read_tet_mesh(&put(d.path(), "g.msh", src.as_bytes())).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, Some(vec![7, 8]));
}

#[test]
fn gmsh_41_entities_blocks_and_physical_tags() {
    let d = tempfile::tempdir().unwrap();
    let src = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
               $Entities\n0 0 0 2\n1 0 0 0 1 1 1 1 42 0\n2 0 0 0 1 1 1 0 0\n$EndEntities\n\
               $Nodes\n2 5 1 9\n3 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n3 2 0 2\n8\n9\n0 0 1\n1 1 1\n$EndNodes\n\
               $Elements\n3 4 1 4\n2 1 2 1\n1 1 2 3\n3 1 4 1\n2 1 2 3 8\n3 2 4 1\n3 2 3 8 9\n$EndElements\n";
    let m = io::read_tet_mesh(&put(d.path(), "g4.msh", src.as_bytes())).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    // Volume 1 has physical tag 42; volume 2 has none, so its entity tag is the label.
    assert_eq!(m.labels, Some(vec![42, 2]));
    let bin = b"$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n";
    let e = io::read_tet_mesh(&put(d.path(), "b.msh", bin))
        .unwrap_err()
        .to_string();
    assert!(e.contains("binary"), "{e}");
}

#[test]
fn vtk_legacy_42_mixed_cells_and_cell_data() {
    let d = tempfile::tempdir().unwrap();
    let src = "# vtk DataFile Version 4.2\ntitle line\nASCII\nDATASET UNSTRUCTURED_GRID\n\
               FIELD FieldData 1\nTIME 1 1 double\n0.5\n\
               POINTS 5 float\n0 0 0 1 0 0 0 1 0\n0 0 1 1 1 1\n\
               CELLS 4 16\n1 4\n4 0 1 2 3\n3 0 1 2\n4 1 2 3 4\nCELL_TYPES 4\n1 10 5 10\n\
               CELL_DATA 4\nSCALARS quality float 1\nLOOKUP_TABLE default\n0.1 0.2 0.3 0.4\n\
               FIELD fd 2\nregion 1 4 int\n9 3 9 4\nvec 3 4 double\n0 0 0 0 0 0 0 0 0 0 0 0\n\
               POINT_DATA 5\nVECTORS v double\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";
    let m = io::read_tet_mesh(&put(d.path(), "l.vtk", src.as_bytes())).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, Some(vec![3, 4]));
}

fn be<T: Copy>(v: &[T], f: impl Fn(T) -> Vec<u8>) -> Vec<u8> {
    v.iter().flat_map(|&x| f(x)).collect()
}

#[test]
fn vtk_legacy_binary_42_and_51() {
    let d = tempfile::tempdir().unwrap();
    let pts: Vec<f64> = ONE_TET_PTS.iter().flatten().copied().collect();
    let mut b =
        b"# vtk DataFile Version 4.2\nbin\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n"
            .to_vec();
    b.extend(be(&pts, |x: f64| x.to_be_bytes().to_vec()));
    b.extend_from_slice(b"\nCELLS 2 10\n");
    b.extend(be(&[4, 0, 1, 2, 3, 4, 1, 2, 3, 4], |x: i32| {
        x.to_be_bytes().to_vec()
    }));
    b.extend_from_slice(b"\nCELL_TYPES 2\n");
    b.extend(be(&[10, 10], |x: i32| x.to_be_bytes().to_vec()));
    b.extend_from_slice(b"\nCELL_DATA 2\nSCALARS label int 1\nLOOKUP_TABLE default\n");
    b.extend(be(&[-1, 6], |x: i32| x.to_be_bytes().to_vec()));
    b.push(b'\n');
    let m = io::read_tet_mesh(&put(d.path(), "b42.vtk", &b)).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, Some(vec![-1, 6]));

    let mut b =
        b"# vtk DataFile Version 5.1\nbin\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 float\n"
            .to_vec();
    b.extend(be(&pts, |x: f64| (x as f32).to_be_bytes().to_vec()));
    b.extend_from_slice(b"\nCELLS 3 8\nOFFSETS vtktypeint64\n");
    b.extend(be(&[0i64, 4, 8], |x: i64| x.to_be_bytes().to_vec()));
    b.extend_from_slice(b"\nCONNECTIVITY vtktypeint64\n");
    b.extend(be(&[0i64, 1, 2, 3, 1, 2, 3, 4], |x: i64| {
        x.to_be_bytes().to_vec()
    }));
    b.extend_from_slice(b"\nCELL_TYPES 2\n");
    b.extend(be(&[10, 10], |x: i32| x.to_be_bytes().to_vec()));
    b.extend_from_slice(b"\n\nMETADATA\nINFORMATION 0\n\n");
    let m = io::read_tet_mesh(&put(d.path(), "b51.vtk", &b)).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, None);
}

#[test]
fn vtu_appended_raw_and_base64_big_endian_uint32() {
    use base64::Engine as _;
    let d = tempfile::tempdir().unwrap();
    let pts: Vec<u8> = ONE_TET_PTS
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let conn: Vec<u8> = [0i32, 1, 2, 3, 4, 0, 1, 2, 1, 2, 3, 4]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let offs: Vec<u8> = [4i32, 5, 8, 12]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let types = [10u8, 1, 5, 10];
    let lab: Vec<u8> = [3i16, 0, 0, -2]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let arrays = [&pts[..], &conn, &offs, &types, &lab];
    let mut raw = Vec::new();
    let mut offsets = Vec::new();
    for a in arrays {
        offsets.push(raw.len());
        raw.extend_from_slice(&(a.len() as u64).to_le_bytes());
        raw.extend_from_slice(a);
    }
    let xml = |o: &[usize], enc: &str| {
        format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n\
             <UnstructuredGrid><Piece NumberOfPoints=\"5\" NumberOfCells=\"4\">\n\
             <PointData></PointData>\n\
             <Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/></Points>\n\
             <Cells><DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\n\
             <DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\n\
             <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/></Cells>\n\
             <CellData><DataArray type=\"Int16\" Name=\"tag\" format=\"appended\" offset=\"{}\"/></CellData>\n\
             </Piece></UnstructuredGrid>\n<AppendedData encoding=\"{enc}\">\n   _",
            o[0], o[1], o[2], o[3], o[4]
        )
    };
    let mut file = xml(&offsets, "raw").into_bytes();
    file.extend_from_slice(&raw);
    file.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    let m = io::read_tet_mesh(&put(d.path(), "raw.vtu", &file)).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, Some(vec![3, -2]));

    // Appended base64, each array's header and data encoded separately (as VTK does).
    let e = base64::engine::general_purpose::STANDARD;
    let mut text = String::new();
    let mut o64 = Vec::new();
    for a in arrays {
        o64.push(text.len());
        text += &e.encode((a.len() as u64).to_le_bytes());
        text += &e.encode(a);
    }
    let file = xml(&o64, "base64") + &text + "\n</AppendedData>\n</VTKFile>\n";
    let m2 = io::read_tet_mesh(&put(d.path(), "b64.vtu", file.as_bytes())).unwrap();
    assert_eq!(m2, m);

    // Inline binary, big-endian, UInt32 headers, joint header+data encoding.
    let bev = |v: Vec<u8>| {
        let mut h = (v.len() as u32).to_be_bytes().to_vec();
        h.extend(v);
        e.encode(h)
    };
    let pts_be: Vec<u8> = ONE_TET_PTS
        .iter()
        .flatten()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    let conn_be: Vec<u8> = [0u64, 1, 2, 3, 1, 2, 3, 4]
        .iter()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    let offs_be: Vec<u8> = [4u64, 8].iter().flat_map(|x| x.to_be_bytes()).collect();
    let file = format!(
        "<VTKFile type=\"UnstructuredGrid\" byte_order=\"BigEndian\">\n<UnstructuredGrid><Piece NumberOfPoints=\"5\" NumberOfCells=\"2\">\n\
         <Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">\n  {}\n  </DataArray></Points>\n\
         <Cells><DataArray type=\"UInt64\" Name=\"connectivity\" format=\"binary\">{}</DataArray>\n\
         <DataArray type=\"UInt64\" Name=\"offsets\" format=\"binary\">{}</DataArray>\n\
         <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10 10</DataArray></Cells>\n\
         </Piece></UnstructuredGrid></VTKFile>",
        bev(pts_be),
        bev(conn_be),
        bev(offs_be)
    );
    let m3 = io::read_tet_mesh(&put(d.path(), "be.vtu", file.as_bytes())).unwrap();
    assert_eq!(m3.positions, ONE_TET_PTS);
    assert_eq!(m3.tets, m.tets);
    assert_eq!(m3.labels, None);
}

#[test]
fn tetgen_one_based_attributes_markers_and_ten_node_tets() {
    let d = tempfile::tempdir().unwrap();
    put(
        d.path(),
        "t.node",
        b"# points\n5 3 2 1\n1 0 0 0 9 9 1\n2 1 0 0 9 9 0\n3 0 1 0 9 9 0\n4 0 0 1 9 9 0\n5 1 1 1 9 9 1\n",
    );
    put(
        d.path(),
        "t.ele",
        b"2 10 2\n1 1 2 3 4 1 1 1 1 1 1 -1.0 0.5\n# c\n2 2 3 4 5 1 1 1 1 1 1 7 0.25\n",
    );
    let m = io::read_tet_mesh(&d.path().join("t.node")).unwrap();
    assert_eq!(m.positions, ONE_TET_PTS);
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.labels, Some(vec![-1, 7]));
    // A missing sibling is a clear I/O error naming it.
    put(d.path(), "lonely.node", b"1 3 0 0\n0 0 0 0\n");
    let e = io::read_tet_mesh(&d.path().join("lonely.node"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("lonely.ele"), "{e}");
}
