//! A malformed-input corpus the test builds itself, run through the library's readers
//! (`io::read*`) and validators (`mesh::validate::*`): every input gives either a clear
//! error naming the file and the line / byte / element at fault, or the documented correct
//! handling (several solids, cavities, inside-out surfaces, unused duplicate vertices).
//!
//! Classes: truncation at pseudo-random offsets (every format, text and binary), NaN/inf
//! coordinates, indices out of range or negative, duplicate vertices, zero-area triangles
//! and zero-volume tets, non-manifold edges and vertices, several disjoint solids in one
//! file, nested shells (a solid with a cavity, a solid in a cavity), huge header counts
//! with short bodies, and non-files (a directory, `/dev/null`) behind every extension.

mod gmsh_writer;
mod io_common;
use io_common::{cube_tets, expect_err, f32_surface, grid_surface};
use stardec::io::{self, Input};
use stardec::mesh::validate;
use stardec::{shapes, Surface, TetMesh};
use std::path::{Path, PathBuf};

fn put(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Deterministic xorshift.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn bits(p: &[[f64; 3]]) -> Vec<[u64; 3]> {
    p.iter().map(|q| q.map(f64::to_bits)).collect()
}

/// A valid `k × k × k` grid of unit cubes, 6 positive tets each (Kuhn), labels per cube
/// (the `io_common` mesh has awkward coordinates that make some tets flat).
fn kuhn_tets(k: usize) -> TetMesh {
    let mut m = cube_tets(k);
    let n = k + 1;
    for (q, p) in m.positions.iter_mut().enumerate() {
        *p = [(q % n) as f64, ((q / n) % n) as f64, (q / (n * n)) as f64];
    }
    m
}

/// Read `path` and, if it parsed, validate it; the error text of whichever failed.
fn read_and_validate(path: &Path) -> Result<(), String> {
    match io::read(path).map_err(|e| e.to_string())? {
        Input::Surface(mut s) => validate::surface(&mut s)
            .map(|_| ())
            .map_err(|e| e.with_path(path).to_string()),
        Input::Tets(mut m) => validate::tet_mesh(&mut m)
            .map(|_| ())
            .map_err(|e| e.with_path(path).to_string()),
    }
}

/// The surface as a file of each surface format, and `(extension, bytes)` of each.
fn surface_files(s: &Surface) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for ext in ["obj", "off", "stl", "ply"] {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(format!("s.{ext}"));
        io::write_surface(&p, s).unwrap();
        out.push((ext.to_string(), std::fs::read(&p).unwrap()));
    }
    out
}

/// Valid closed solids in every format: the cube surface as OBJ/OFF/STL/PLY (+ ASCII STL
/// and PLY), a tet mesh of the cube as Medit/Gmsh (ASCII and binary 2.2/4.1 both byte
/// orders)/VTK/VTU (3 encodings)/TetGen.
fn valid_files(dir: &Path) -> Vec<PathBuf> {
    let s = shapes::cube(2);
    let mut out = Vec::new();
    for (ext, b) in surface_files(&s) {
        out.push(put(dir, &format!("v.{ext}"), &b));
    }
    let mut a = String::from("solid x\n");
    for t in &s.triangles {
        a += "facet normal 0 0 0\nouter loop\n";
        for &v in t {
            let q = s.positions[v as usize];
            a += &format!("vertex {:?} {:?} {:?}\n", q[0], q[1], q[2]);
        }
        a += "endloop\nendfacet\n";
    }
    a += "endsolid x\n";
    out.push(put(dir, "a.stl", a.as_bytes()));
    let mut a = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty double x\nproperty double y\n\
         property double z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        s.positions.len(),
        s.triangles.len()
    );
    for q in &s.positions {
        a += &format!("{:?} {:?} {:?}\n", q[0], q[1], q[2]);
    }
    for t in &s.triangles {
        a += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    out.push(put(dir, "a.ply", a.as_bytes()));
    let m = kuhn_tets(2);
    for ext in ["mesh", "msh", "vtk", "vtu"] {
        let p = dir.join(format!("v.{ext}"));
        io::write_tet_mesh(&p, &m).unwrap();
        out.push(p);
    }
    io::write_tet_mesh(&dir.join("v.node"), &m).unwrap();
    out.push(dir.join("v.node"));
    out.push(dir.join("v.ele"));
    for (enc, compress, name) in [
        (io::VtuEncoding::Ascii, false, "a.vtu"),
        (io::VtuEncoding::Base64, true, "z.vtu"),
    ] {
        let p = dir.join(name);
        let o = io::VtuOptions {
            encoding: enc,
            compress,
        };
        io::write_vtu_with(&p, &m, &[], &o).unwrap();
        out.push(p);
    }
    for v41 in [false, true] {
        for big in [false, true] {
            let o = gmsh_writer::Opts {
                v41,
                big,
                size_t: 8,
                extras: v41 == big,
            };
            let name = format!("b{}{}.msh", if v41 { 41 } else { 22 }, big as u8);
            out.push(put(dir, &name, &gmsh_writer::binary_msh(&m, &o)));
        }
    }
    out
}

#[test]
fn valid_corpus_reads_and_validates() {
    let d = tempfile::tempdir().unwrap();
    for p in valid_files(d.path()) {
        read_and_validate(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
}

/// Cut every file of the corpus at 40 pseudo-random offsets: the reader refuses with an
/// error naming the file and a location, or — where a cut can leave a valid file (OBJ has
/// no counts; trailing sections, whitespace) — the result either is the whole mesh or fails
/// validation (a truncated closed surface is open) with an error naming the file.
#[test]
fn truncation_at_random_offsets() {
    let d = tempfile::tempdir().unwrap();
    let cut = tempfile::tempdir().unwrap();
    let mut rng = Rng(0x2545F4914F6CDD1D);
    let mut refused = 0;
    let mut invalid = 0;
    for p in valid_files(d.path()) {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let full = io::read(&p).unwrap();
        let b = std::fs::read(&p).unwrap();
        for _ in 0..40 {
            let k = rng.below(b.len());
            let q = if name == "v.node" || name == "v.ele" {
                let other = if name == "v.node" { "v.ele" } else { "v.node" };
                std::fs::copy(d.path().join(other), cut.path().join(other)).unwrap();
                put(cut.path(), &name, &b[..k])
            } else {
                put(cut.path(), &name, &b[..k])
            };
            match io::read(&q) {
                Err(e) => {
                    let e = e.to_string();
                    // The error names the truncated file (for TetGen pairs, either file).
                    assert!(e.contains(&name) || e.contains("v."), "{name} cut {k}: {e}");
                    if k > 0 {
                        assert!(
                            ["line ", "byte ", "cell", "point", "header", "element", "truncat"]
                                .iter()
                                .any(|w| e.contains(w)),
                            "{name} cut {k}: no location: {e}"
                        );
                    }
                    refused += 1;
                }
                Ok(got) => {
                    let whole = match (&got, &full) {
                        (Input::Surface(a), Input::Surface(b)) => {
                            bits(&a.positions) == bits(&b.positions) && a.triangles == b.triangles
                        }
                        (Input::Tets(a), Input::Tets(b)) => {
                            bits(&a.positions) == bits(&b.positions)
                                && a.tets == b.tets
                                && a.labels == b.labels
                        }
                        _ => false,
                    };
                    if !whole {
                        let e = read_and_validate(&q)
                            .expect_err(&format!("{name} cut at {k} of {} validates", b.len()));
                        assert!(e.contains(&name), "{e}");
                        invalid += 1;
                    }
                }
            }
        }
    }
    eprintln!("truncation: {refused} refused by the reader, {invalid} by validation");
    assert!(refused > 500, "{refused}");
}

#[test]
fn nan_and_inf_coordinates() {
    let d = tempfile::tempdir().unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        // Every surface format (the writers do not validate).
        let mut s = shapes::cube(1);
        s.positions[3][1] = bad;
        for (ext, b) in surface_files(&s) {
            let p = put(d.path(), &format!("nan.{ext}"), &b);
            let e = expect_err(io::read(&p), &p);
            assert!(
                e.contains("non-finite") || e.contains("number"),
                "{ext}: {e}"
            );
        }
        // Every tet format, including binary Gmsh.
        let mut m = cube_tets(1);
        m.positions[5][2] = bad;
        for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
            let p = d.path().join(format!("nan.{ext}"));
            io::write_tet_mesh(&p, &m).unwrap();
            expect_err(io::read(&p), &p);
        }
        for v41 in [false, true] {
            let o = gmsh_writer::Opts {
                v41,
                big: v41,
                size_t: 8,
                extras: false,
            };
            let p = put(d.path(), "nanb.msh", &gmsh_writer::binary_msh(&m, &o));
            let e = expect_err(io::read(&p), &p);
            assert!(e.contains("non-finite") && e.contains("byte "), "{e}");
        }
        // In memory: validation names the vertex.
        let e = validate::surface(&mut s).unwrap_err().to_string();
        assert!(e.contains("vertex 3") && e.contains("non-finite"), "{e}");
        let e = validate::tet_mesh(&mut m).unwrap_err().to_string();
        assert!(e.contains("vertex 5") && e.contains("non-finite"), "{e}");
    }
}

#[test]
fn indices_out_of_range_or_negative() {
    let d = tempfile::tempdir().unwrap();
    // Text formats, each with index N (one past the end) and -1 (or 0 where 1-based).
    let cases: [(&str, String); 9] = [
        ("obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {I}\n".into()),
        ("off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 {I}\n".into()),
        (
            "ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
             end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 {I}\n"
                .into(),
        ),
        (
            "mesh",
            "MeshVersionFormatted 2\nDimension 3\nVertices 4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n\
             0 0 1 0\nTetrahedra 1\n1 2 3 {I} 0\nEnd\n"
                .into(),
        ),
        (
            "msh",
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n\
             4 0 0 1\n$EndNodes\n$Elements\n1\n1 4 2 0 0 1 2 3 {I}\n$EndElements\n"
                .into(),
        ),
        (
            "msh41",
            "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n3\n4\n\
             0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n$Elements\n1 1 1 1\n3 1 4 1\n\
             1 1 2 3 {I}\n$EndElements\n"
                .into(),
        ),
        (
            "vtk",
            "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n\
             0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 {I}\nCELL_TYPES 1\n10\n"
                .into(),
        ),
        (
            "vtu",
            "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"4\" \
             NumberOfCells=\"1\">\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" \
             format=\"ascii\">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>\n<Cells><DataArray \
             type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2 {I}</DataArray>\n\
             <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">4</DataArray>\n\
             <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray></Cells>\n\
             </Piece></UnstructuredGrid></VTKFile>\n"
                .into(),
        ),
        ("ele", "1 4 0\n0 0 1 2 {I}\n".into()),
    ];
    let one_based = ["obj", "mesh", "msh", "msh41"];
    for (ext, t) in &cases {
        let n = if ["obj", "off", "ply"].contains(ext) {
            3
        } else {
            4
        };
        let bad: Vec<i64> = if one_based.contains(ext) {
            vec![n + 1, 0, -1, -(n + 1), 1 << 40]
        } else {
            vec![n, -1, 1 << 40]
        };
        for i in bad {
            if *ext == "obj" && i < 0 && i >= -n {
                continue; // OBJ's relative indices: -1..=-n are valid.
            }
            let body = t.replace("{I}", &i.to_string());
            let (file, p) = if *ext == "ele" {
                put(
                    d.path(),
                    "idx.node",
                    b"4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n",
                );
                (
                    d.path().join("idx.node"),
                    put(d.path(), "idx.ele", body.as_bytes()),
                )
            } else {
                let e = if *ext == "msh41" { "msh" } else { ext };
                let p = put(d.path(), &format!("idx.{e}"), body.as_bytes());
                (p.clone(), p)
            };
            let e = expect_err(io::read(&file), &p);
            // Text formats name the line; VTK/VTU name the cell.
            assert!(
                e.contains("line ") || e.contains("cell 0"),
                "{ext} {i}: {e}"
            );
        }
    }
    // Binary formats: PLY (little-endian int list) and binary Gmsh 2.2/4.1.
    let mut s = grid_surface(3);
    s.triangles[1][2] = 9;
    let p = d.path().join("idx.ply");
    io::write_surface(&p, &s).unwrap();
    let e = expect_err(io::read(&p), &p);
    assert!(e.contains("byte ") && e.contains('9'), "{e}");
    let mut m = cube_tets(1);
    m.tets[2][3] = 99; // the writer's tag of a vertex that does not exist
    for v41 in [false, true] {
        let o = gmsh_writer::Opts {
            v41,
            big: false,
            size_t: 8,
            extras: false,
        };
        let p = put(d.path(), "idx.msh", &gmsh_writer::binary_msh(&m, &o));
        let e = expect_err(io::read(&p), &p);
        assert!(e.contains("node tag 100") && e.contains("byte "), "{e}");
    }
    // In memory: validation names the element.
    let e = validate::surface(&mut s).unwrap_err().to_string();
    assert!(e.contains("triangle 1") && e.contains("vertex 9"), "{e}");
    let e = validate::tet_mesh(&mut m).unwrap_err().to_string();
    assert!(e.contains("tet 2") && e.contains("vertex 99"), "{e}");
}

/// A closed tetrahedron surface, 0..=3 ids, outward.
fn tetra() -> Surface {
    Surface {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

fn translated(s: &Surface, d: [f64; 3], scale: f64) -> Surface {
    Surface {
        positions: s
            .positions
            .iter()
            .map(|p| [0, 1, 2].map(|k| p[k] * scale + d[k]))
            .collect(),
        triangles: s.triangles.clone(),
    }
}

fn union(a: &Surface, b: &Surface) -> Surface {
    let mut s = a.clone();
    let off = s.positions.len() as u32;
    s.positions.extend(&b.positions);
    s.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + off)));
    s
}

/// Write `s` as OBJ, read it back, validate: the validation result with the file named.
fn via_file(
    dir: &Path,
    name: &str,
    s: &Surface,
) -> (Surface, stardec::Result<validate::SurfaceReport>) {
    let p = dir.join(name);
    io::write_surface(&p, s).unwrap();
    let mut back = io::read_surface(&p).unwrap();
    let r = validate::surface(&mut back).map_err(|e| e.with_path(&p));
    (back, r)
}

#[test]
fn duplicate_vertices() {
    let d = tempfile::tempdir().unwrap();
    // An unused duplicate of a vertex: valid, with a warning naming it.
    let mut s = tetra();
    s.positions.push(s.positions[2]);
    let (_, r) = via_file(d.path(), "dup-unused.obj", &s);
    let r = r.unwrap();
    assert_eq!(r.unused_vertices, 1);
    assert!(
        r.warnings.iter().any(|w| w.contains("vertex 4")),
        "{:?}",
        r.warnings
    );
    // A used duplicate that splits a vertex's fan: two triangles use the copy, so the
    // edges between the halves lose their twins — the surface is open.
    let mut s = tetra();
    s.positions.push(s.positions[0]);
    s.triangles[0][0] = 4;
    let (_, r) = via_file(d.path(), "dup-split.off", &s);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("dup-split.off") && e.contains("not closed") && e.contains("triangle"),
        "{e}"
    );
    // Fully duplicated coincident solids (same positions, separate ids): the copies cross.
    let s = union(&tetra(), &tetra());
    let (_, r) = via_file(d.path(), "dup-solid.ply", &s);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("intersects itself") && e.contains("triangles"),
        "{e}"
    );
    // STL is a triangle soup: coincident corners are welded, so the tetrahedron is closed.
    let p = d.path().join("weld.stl");
    io::write_surface(&p, &tetra()).unwrap();
    let mut back = io::read_surface(&p).unwrap();
    assert_eq!(back.positions.len(), 4);
    validate::surface(&mut back).unwrap();
    // Tet mesh whose second tet uses a duplicate of a shared vertex: the shared face is
    // broken, so the boundary has two faces over the same three points.
    let mut m = TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [0.0, 1.0, 0.0],
        ],
        tets: vec![[0, 1, 2, 3], [0, 5, 1, 4]],
        labels: None,
    };
    let e = validate::tet_mesh(&mut m).unwrap_err().to_string();
    assert!(e.contains("boundary"), "{e}");
}

#[test]
fn zero_area_and_zero_volume_elements() {
    let d = tempfile::tempdir().unwrap();
    // A triangle repeating a vertex, read from OBJ: the error names the triangle.
    let mut s = tetra();
    s.triangles.push([1, 1, 2]);
    let (_, r) = via_file(d.path(), "rep.obj", &s);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("rep.obj") && e.contains("triangle 4") && e.contains("repeats"),
        "{e}"
    );
    // Collinear corners: a flat "tetrahedron" whose apex lies on an edge's line. Build a
    // closed octahedron-like surface with one triangle degenerate: split edge (1,2) of the
    // tetrahedron at its midpoint m and keep the old triangle (1, m, 2) as a sliver.
    let mut s = tetra();
    s.positions.push([0.5, 0.5, 0.0]); // 4 = midpoint of 1-2
    s.triangles = vec![
        [0, 2, 4],
        [0, 4, 1],
        [0, 1, 3],
        [0, 3, 2],
        [1, 4, 3],
        [4, 2, 3],
    ];
    validate::surface(&mut s.clone()).unwrap();
    // Flatten: move 4 onto the line through 0 and 1 — triangle (0, 4, 1) becomes degenerate.
    s.positions[4] = [0.5, 0.0, 0.0];
    let (_, r) = via_file(d.path(), "flat.off", &s);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("flat.off") && e.contains("degenerate") && e.contains("triangle 1"),
        "{e}"
    );
    // Zero-volume tets: four coplanar corners, and a repeated vertex; read from a file.
    let m = TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ],
        tets: vec![[0, 1, 2, 3]],
        labels: None,
    };
    for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
        let p = d.path().join(format!("flat.{ext}"));
        io::write_tet_mesh(&p, &m).unwrap();
        let mut back = io::read_tet_mesh(&p).unwrap();
        let e = validate::tet_mesh(&mut back)
            .unwrap_err()
            .with_path(&p)
            .to_string();
        assert!(e.contains("tet 0") && e.contains("coplanar"), "{ext}: {e}");
    }
    let mut m = cube_tets(1);
    m.tets[4][2] = m.tets[4][0];
    let e = validate::tet_mesh(&mut m).unwrap_err().to_string();
    assert!(e.contains("tet 4") && e.contains("repeats vertex"), "{e}");
}

#[test]
fn non_manifold_edges_and_vertices() {
    let d = tempfile::tempdir().unwrap();
    // Edge (0, 1) shared by four triangles: two tetrahedra glued along an edge.
    let a = tetra();
    let mut b = translated(&tetra(), [0.0, 0.0, 0.0], 1.0);
    // Rotate b by 180° about the x axis so it shares edge 0-1 but lies on the other side.
    for p in &mut b.positions {
        *p = [p[0], -p[1], -p[2]];
    }
    let mut s = union(&a, &b);
    // Weld b's copies of vertices 0 and 1 onto a's.
    for t in &mut s.triangles[4..] {
        for v in t.iter_mut() {
            if *v == 4 {
                *v = 0;
            } else if *v == 5 {
                *v = 1;
            }
        }
    }
    let (_, r) = via_file(d.path(), "edge.obj", &s);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("edge.obj") && e.contains("not edge-manifold") && e.contains("edge (0, 1)"),
        "{e}"
    );
    // Two tetrahedra sharing only vertex 0 (a bow tie): not vertex-manifold.
    let mut s = union(&tetra(), &translated(&tetra(), [0.0, 0.0, 0.0], -1.0));
    for t in &mut s.triangles[4..] {
        for v in t.iter_mut() {
            if *v == 4 {
                *v = 0;
            }
        }
    }
    // (The mirrored copy is inside-out; flip its triangles so both face outward.)
    for t in &mut s.triangles[4..] {
        t.swap(1, 2);
    }
    let (_, r) = via_file(d.path(), "vertex.ply", &s);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("vertex.ply") && e.contains("vertex 0 is not manifold"),
        "{e}"
    );
    // Tet meshes: two tets sharing only an edge; two tets sharing only a vertex.
    let edge_pair = TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ],
        tets: vec![[0, 1, 2, 3], [0, 1, 4, 5]],
        labels: None,
    };
    let mut vertex_pair = edge_pair.clone();
    vertex_pair.positions.push([-1.0, 0.0, 0.0]);
    vertex_pair.tets[1] = [0, 6, 4, 5];
    for (name, m) in [("edge.mesh", edge_pair), ("vertex.vtu", vertex_pair)] {
        let mut m = m;
        for t in &mut m.tets {
            let [a, b, c, dd] = t.map(|v| m.positions[v as usize]);
            if stardec::mesh::tet_volume(&a, &b, &c, &dd) < 0.0 {
                t.swap(0, 1);
            }
        }
        let p = d.path().join(name);
        io::write_tet_mesh(&p, &m).unwrap();
        let mut back = io::read_tet_mesh(&p).unwrap();
        let e = validate::tet_mesh(&mut back)
            .unwrap_err()
            .with_path(&p)
            .to_string();
        assert!(e.contains(name) && e.contains("manifold"), "{name}: {e}");
    }
}

#[test]
fn several_disjoint_solids_in_one_file() {
    let d = tempfile::tempdir().unwrap();
    let s = union(
        &shapes::cube(1),
        &translated(&tetra(), [3.0, 0.0, 0.0], 1.0),
    );
    for ext in ["obj", "off", "stl", "ply"] {
        let (_, r) = via_file(d.path(), &format!("two.{ext}"), &s);
        let r = r.unwrap_or_else(|e| panic!("{ext}: {e}"));
        assert_eq!((r.solids, r.cavities, r.shells.len()), (2, 0, 2), "{ext}");
        assert!(r.shells.iter().all(|sh| sh.volume > 0.0 && sh.depth == 0));
    }
    // Tets: two separate tets give two boundary shells.
    let m = TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [5.0, 0.0, 0.0],
            [6.0, 0.0, 0.0],
            [5.0, 1.0, 0.0],
            [5.0, 0.0, 1.0],
        ],
        tets: vec![[0, 1, 2, 3], [4, 5, 6, 7]],
        labels: Some(vec![1, 2]),
    };
    for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
        let p = d.path().join(format!("two.{ext}"));
        io::write_tet_mesh(&p, &m).unwrap();
        let mut back = io::read_tet_mesh(&p).unwrap();
        let r = validate::tet_mesh(&mut back).unwrap_or_else(|e| panic!("{ext}: {e}"));
        assert_eq!(r.boundary_shells, 2, "{ext}");
    }
}

#[test]
fn nested_shells() {
    let d = tempfile::tempdir().unwrap();
    let outer = translated(&shapes::cube(1), [0.0, 0.0, 0.0], 4.0);
    let mut cavity = translated(&shapes::cube(1), [1.0, 1.0, 1.0], 2.0);
    cavity.flip();
    // A solid with a cavity (inner shell faces into the cavity): valid, 1 cavity.
    let s = union(&outer, &cavity);
    let (_, r) = via_file(d.path(), "cavity.off", &s);
    let r = r.unwrap();
    assert_eq!((r.solids, r.cavities), (1, 1));
    assert!(r.shells[1].cavity && r.shells[1].volume < 0.0 && r.shells[1].depth == 1);
    assert!((r.volume - (64.0 - 8.0)).abs() < 1e-9, "{}", r.volume);
    // A solid inside the cavity: depth 2, a solid again.
    let island = translated(&tetra(), [1.5, 1.5, 1.5], 0.5);
    let (_, r) = via_file(d.path(), "island.obj", &union(&s, &island));
    let r = r.unwrap();
    assert_eq!((r.solids, r.cavities), (2, 1));
    assert_eq!(r.shells[2].depth, 2);
    // The cavity facing outward (against its role) while the outer shell is right: error
    // naming the shell.
    let bad = union(&outer, &translated(&shapes::cube(1), [1.0, 1.0, 1.0], 2.0));
    let (_, r) = via_file(d.path(), "badcavity.ply", &bad);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("badcavity.ply")
            && e.contains("cavity")
            && e.contains("shell containing triangle 12"),
        "{e}"
    );
    // Everything inside-out: flipped with a warning.
    let mut all = s.clone();
    all.flip();
    let (back, r) = via_file(d.path(), "inside-out.obj", &all);
    let r = r.unwrap();
    assert!(r.flipped && r.warnings.iter().any(|w| w.contains("inside-out")));
    let _ = back;
    // Overlapping (not nested) shells: the surfaces cross.
    let cross = union(&outer, &translated(&shapes::cube(1), [3.0, 1.0, 1.0], 2.0));
    let (_, r) = via_file(d.path(), "cross.obj", &cross);
    let e = r.unwrap_err().to_string();
    assert!(e.contains("intersects itself"), "{e}");
}

#[test]
fn huge_header_counts_with_short_bodies() {
    // 10^15 records (or 2^60 in binary): an allocation sized from the header would abort.
    let d = tempfile::tempdir().unwrap();
    const N: &str = "1000000000000000";
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        (
            "off",
            format!("OFF\n3 {N} 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").into_bytes(),
        ),
        (
            "mesh",
            format!(
                "MeshVersionFormatted 2\nDimension 3\nVertices 4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n\
                 0 0 1 0\nTetrahedra {N}\n1 2 3 4 0\n"
            )
            .into_bytes(),
        ),
        (
            "msh",
            format!(
                "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1\n1 0 0 0\n$EndNodes\n\
                 $Elements\n{N}\n1 4 0 1 1 1 1\n"
            )
            .into_bytes(),
        ),
        (
            "msh",
            format!("$MeshFormat\n2.2 1 8\n\x01\0\0\0\n$EndMeshFormat\n$Nodes\n{N}\n\0\0\0\0")
                .into_bytes(),
        ),
        (
            "vtk",
            format!(
                "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 \
                 double\n0 0 0\nCELLS {N} 5\n4 0 0 0 0\n"
            )
            .into_bytes(),
        ),
        (
            "vtu",
            format!(
                "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"1\" \
                 NumberOfCells=\"{N}\"><Points><DataArray type=\"Float64\" \
                 NumberOfComponents=\"3\" format=\"ascii\">0 0 0</DataArray></Points></Piece>\
                 </UnstructuredGrid></VTKFile>"
            )
            .into_bytes(),
        ),
        ("ele", format!("{N} 4 0\n0 0 1 2 3\n").into_bytes()),
    ];
    // Binary 4.1: numNodes = 2^60 in the $Nodes header.
    let mut b41 = b"$MeshFormat\n4.1 1 8\n\x01\0\0\0\n$EndMeshFormat\n$Nodes\n".to_vec();
    for v in [1u64, 1 << 60, 1, 1 << 60] {
        b41.extend_from_slice(&v.to_le_bytes());
    }
    cases.push(("msh", b41));
    // Binary 4.1 big-endian: an element block of 2^62 tets.
    let m = cube_tets(1);
    let o = gmsh_writer::Opts {
        v41: true,
        big: true,
        size_t: 8,
        extras: false,
    };
    let mut b = gmsh_writer::binary_msh(&m, &o);
    let k = b.windows(10).position(|w| w == b"$Elements\n").unwrap() + 10;
    b[k + 8..k + 16].copy_from_slice(&(1u64 << 62).to_be_bytes());
    cases.push(("msh", b));
    // Binary PLY: 2^31 faces.
    let s = f32_surface(3);
    let p = d.path().join("src.ply");
    io::write_surface(&p, &s).unwrap();
    let ply = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
    let faces = format!("element face {}", s.triangles.len());
    assert!(ply.contains(&faces));
    let mut b = std::fs::read(&p).unwrap();
    let k = b
        .windows(faces.len())
        .position(|w| w == faces.as_bytes())
        .unwrap();
    b.splice(k..k + faces.len(), "element face 2147483647".bytes());
    cases.push(("ply", b));
    // A PLY element without properties takes no bytes whatever its count: a valid file,
    // read without looping over the 10^15 empty records.
    for fmt in ["ascii", "binary_little_endian"] {
        let mut b = format!(
            "ply\nformat {fmt} 1.0\nelement nothing {N}\nelement vertex 3\nproperty float x\n\
             property float y\nproperty float z\nelement face 1\n\
             property list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        if fmt == "ascii" {
            b.extend_from_slice(b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
        } else {
            for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
                b.extend_from_slice(&v.to_le_bytes());
            }
            b.push(3);
            for i in [0i32, 1, 2] {
                b.extend_from_slice(&i.to_le_bytes());
            }
        }
        let p = put(d.path(), &format!("empty-records-{fmt}.ply"), &b);
        let s = io::read_surface(&p).unwrap();
        assert_eq!(
            (s.positions.len(), s.triangles),
            (3, vec![[0, 1, 2]]),
            "{fmt}"
        );
    }
    for (k, (ext, b)) in cases.iter().enumerate() {
        let p = put(d.path(), &format!("huge{k}.{ext}"), b);
        let file = if *ext == "ele" {
            put(
                d.path(),
                &format!("huge{k}.node"),
                b"4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n",
            )
        } else {
            p.clone()
        };
        expect_err(io::read(&file), &p);
    }
}

#[test]
fn directories_and_dev_null_behind_every_extension() {
    let d = tempfile::tempdir().unwrap();
    for ext in [
        "obj", "off", "stl", "ply", "mesh", "msh", "vtk", "vtu", "node", "ele",
    ] {
        let dir = d.path().join(format!("folder-{ext}.{ext}"));
        std::fs::create_dir(&dir).unwrap();
        if ext == "ele" {
            // A valid .node beside the .ele directory: the error is about the .ele.
            for stem in ["folder-ele", "null-ele"] {
                let node = b"4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
                put(d.path(), &format!("{stem}.node"), node);
            }
        }
        let e = expect_err(io::read(&dir), &dir);
        assert!(e.contains("directory"), "{ext}: {e}");
        let null = d.path().join(format!("null-{ext}.{ext}"));
        std::os::unix::fs::symlink("/dev/null", &null).unwrap();
        let e = expect_err(io::read(&null), &null);
        assert!(e.contains("regular file"), "{ext}: {e}");
        for r in [
            io::read_surface(&null).map(|_| ()),
            io::read_tet_mesh(&null).map(|_| ()),
            io::read_surface(&dir).map(|_| ()),
        ] {
            let e = r.unwrap_err().to_string();
            assert!(
                e.contains(".") && (e.contains("regular file") || e.contains("directory")),
                "{e}"
            );
        }
    }
    // /dev/null itself (no mesh extension) is refused by extension, naming it.
    let e = io::read(Path::new("/dev/null")).unwrap_err().to_string();
    assert!(e.contains("/dev/null"), "{e}");
}
