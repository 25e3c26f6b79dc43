//! Regression tests for the inputs the fuzz targets (`fuzz/`) found crashing, each with its
//! bytes inline, plus the generator of the fuzz seed corpora: small valid files of every
//! format written by stardec's own writers (and the independent binary Gmsh test writer),
//! each checked to read back as the mesh it was written from.
//!
//! `STARDEC_FUZZ_SEEDS=fuzz/corpus cargo test --release --test fuzz_regressions seeds` writes
//! the seeds to `fuzz/corpus/TARGET/` for `fuzz/run_all.sh`; without the variable they go to
//! a temporary directory (the round-trip checks run either way).

mod gmsh_writer;
use stardec::geometry::predicates::{orient3d, Sign};
use stardec::io::{self, CellData, VtuEncoding, VtuOptions};
use stardec::mesh::validate;
use stardec::{shapes, Surface, TetMesh};
use std::path::{Path, PathBuf};

fn bits(p: &[[f64; 3]]) -> Vec<[u64; 3]> {
    p.iter().map(|q| q.map(f64::to_bits)).collect()
}

fn tetra_surface() -> Surface {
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

/// A 2-tet mesh with labels and awkward coordinates.
fn two_tets() -> TetMesh {
    TetMesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0 / 3.0, 0.7, -0.1],
        ],
        tets: vec![[0, 1, 2, 3], [0, 2, 1, 4]],
        labels: Some(vec![3, -1]),
    }
}

fn bytes_of(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut v = Vec::new();
    f(&mut v).unwrap();
    v
}

struct Seeds {
    root: PathBuf,
    count: usize,
}

impl Seeds {
    fn put(&mut self, target: &str, name: &str, bytes: &[u8]) {
        let d = self.root.join(target);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(name), bytes).unwrap();
        self.count += 1;
    }
}

fn same_surface(a: &Surface, b: &Surface, what: &str) {
    assert_eq!(bits(&a.positions), bits(&b.positions), "{what}");
    assert_eq!(a.triangles, b.triangles, "{what}");
}

fn same_tets(a: &TetMesh, b: &TetMesh, what: &str) {
    assert_eq!(bits(&a.positions), bits(&b.positions), "{what}");
    assert_eq!(a.tets, b.tets, "{what}");
    assert_eq!(a.labels, b.labels, "{what}");
}

/// Grid-surface fuzz input (see `fuzz/src/lib.rs`): head byte, 3 bytes per vertex, 3 per
/// triangle. Only for meshes with 4..=11 vertices and coordinates in 0..=3.
fn grid_input(s: &Surface) -> Vec<u8> {
    let nv = s.positions.len();
    assert!((4..=11).contains(&nv));
    let mut b = vec![(nv - 4) as u8];
    for p in &s.positions {
        b.extend(p.map(|c| c as u8));
    }
    for t in &s.triangles {
        b.extend(t.map(|v| v as u8));
    }
    b
}

#[test]
fn seeds_of_every_target_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let root = std::env::var_os("STARDEC_FUZZ_SEEDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    let mut seeds = Seeds { root, count: 0 };
    let p = Path::new("seed");

    // Surfaces.
    let cube = shapes::cube(1);
    for (name, s) in [("tetra", tetra_surface()), ("cube", cube.clone())] {
        let obj = bytes_of(|w| io::obj::write_to(w, &s));
        same_surface(&io::obj::parse(p, &obj).unwrap(), &s, "obj");
        seeds.put("obj", name, &obj);
        let off = bytes_of(|w| io::off::write_to(w, &s));
        same_surface(&io::off::parse(p, &off).unwrap(), &s, "off");
        seeds.put("off", name, &off);
        let ply = bytes_of(|w| io::ply::write_to(w, &s));
        same_surface(&io::ply::parse(p, &ply).unwrap(), &s, "ply");
        seeds.put("ply", name, &ply);
        let stl = bytes_of(|w| io::stl::write_to(w, &s));
        let back = io::stl::parse(p, &stl).unwrap();
        assert_eq!(back.triangles.len(), s.triangles.len());
        seeds.put("stl", name, &stl);
        // Text variants of STL and PLY (the writers only write binary).
        let mut a = String::from("solid s\n");
        for t in &s.triangles {
            a += "facet normal 0 0 0\nouter loop\n";
            for &v in t {
                let q = s.positions[v as usize];
                a += &format!("vertex {} {} {}\n", q[0], q[1], q[2]);
            }
            a += "endloop\nendfacet\n";
        }
        a += "endsolid s\n";
        assert_eq!(
            io::stl::parse(p, a.as_bytes()).unwrap().triangles.len(),
            s.triangles.len()
        );
        seeds.put("stl", &format!("{name}-ascii"), a.as_bytes());
        let mut a = format!(
            "ply\nformat ascii 1.0\nelement vertex {}\nproperty double x\nproperty double y\n\
             property double z\nelement face {}\nproperty list uchar int vertex_indices\n\
             end_header\n",
            s.positions.len(),
            s.triangles.len()
        );
        for q in &s.positions {
            a += &format!("{:?} {:?} {:?}\n", q[0], q[1], q[2]);
        }
        for t in &s.triangles {
            a += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        }
        same_surface(&io::ply::parse(p, a.as_bytes()).unwrap(), &s, "ply ascii");
        seeds.put("ply", &format!("{name}-ascii"), a.as_bytes());
        // Validation of parsed text: selector byte 0 = OBJ, 1 = OFF.
        let mut v = vec![0u8];
        v.extend(&obj);
        seeds.put("validate_parsed", &format!("{name}-obj"), &v);
        let mut v = vec![1u8];
        v.extend(&off);
        seeds.put("validate_parsed", &format!("{name}-off"), &v);
        let mut s2 = s.clone();
        validate::surface(&mut s2).unwrap();
    }
    // A solid with a cavity and two disjoint solids, for validation.
    let mut cavity = shapes::cube(1);
    let mut inner = shapes::cube(1);
    for q in &mut inner.positions {
        *q = q.map(|c| 0.25 + 0.5 * c);
    }
    inner.flip();
    let off = cavity.positions.len() as u32;
    cavity.positions.extend(&inner.positions);
    cavity
        .triangles
        .extend(inner.triangles.iter().map(|t| t.map(|v| v + off)));
    let r = validate::surface(&mut cavity.clone()).unwrap();
    assert_eq!(r.cavities, 1);
    let mut v = vec![0u8];
    v.extend(bytes_of(|w| io::obj::write_to(w, &cavity)));
    seeds.put("validate_parsed", "cavity-obj", &v);

    // Grid surfaces (coordinates 0..=3).
    let mut grid_tetra = tetra_surface();
    for q in &mut grid_tetra.positions {
        *q = q.map(|c| 3.0 * c);
    }
    let grid_cube = {
        let mut c = shapes::cube(1);
        for q in &mut c.positions {
            // The shapes cube spans [0, 1] or [-1, 1]: map its corners onto {0, 3}.
            *q = q.map(|x| if x > 0.5 { 3.0 } else { 0.0 });
        }
        c
    };
    for (name, s) in [("tetra", &grid_tetra), ("cube", &grid_cube)] {
        if s.positions.len() > 11 {
            continue;
        }
        let b = grid_input(s);
        validate::surface(&mut s.clone()).unwrap_or_else(|e| panic!("grid {name}: {e}"));
        seeds.put("validate_grid", name, &b);
    }

    // Tet meshes.
    let cube_tets = {
        // The 5-tet split of the unit cube's corners (corner k = (k&1, k>>1&1, k>>2&1)).
        let mut m = TetMesh {
            positions: (0..8)
                .map(|k| [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64])
                .collect(),
            tets: vec![
                [0, 1, 2, 4],
                [1, 3, 2, 7],
                [1, 4, 5, 7],
                [2, 7, 6, 4],
                [1, 2, 4, 7],
            ],
            labels: None,
        };
        for t in &mut m.tets {
            let [a, b, c, d] = t.map(|v| m.positions[v as usize]);
            if orient3d(&a, &b, &c, &d) == Sign::Negative {
                t.swap(0, 1);
            }
        }
        m.labels = Some(vec![1, 2, 2, 3, 4]);
        let mut check = m.clone();
        validate::tet_mesh(&mut check).unwrap();
        assert!(!check.tets.is_empty());
        m
    };
    for (name, m) in [("two", two_tets()), ("cube", cube_tets.clone())] {
        let b = bytes_of(|w| io::medit::write_to(w, &m));
        same_tets(&io::medit::parse(p, &b).unwrap(), &m, "medit");
        seeds.put("medit", name, &b);
        let b = bytes_of(|w| io::gmsh::write_to(w, &m));
        same_tets(&io::gmsh::parse(p, &b).unwrap(), &m, "gmsh");
        seeds.put("gmsh", name, &b);
        for v41 in [false, true] {
            for big in [false, true] {
                let o = gmsh_writer::Opts {
                    v41,
                    big,
                    size_t: 8,
                    extras: big,
                };
                let b = gmsh_writer::binary_msh(&m, &o);
                same_tets(&io::gmsh::parse(p, &b).unwrap(), &m, "gmsh binary");
                seeds.put(
                    "gmsh",
                    &format!("{name}-{}-{}", if v41 { "41" } else { "22" }, big as u8),
                    &b,
                );
            }
        }
        let data = [CellData::i32("part", vec![7; m.tets.len()])];
        let b = bytes_of(|w| io::vtk::write_to(w, &m, &data));
        same_tets(&io::vtk::parse(p, &b).unwrap(), &m, "vtk");
        seeds.put("vtk", name, &b);
        for (enc, compress, tag) in [
            (VtuEncoding::Ascii, false, "ascii"),
            (VtuEncoding::Base64, false, "b64"),
            (VtuEncoding::Base64, true, "zlib"),
        ] {
            let o = VtuOptions {
                encoding: enc,
                compress,
            };
            let b = bytes_of(|w| io::vtu::write_to(w, &m, &data, &o));
            same_tets(&io::vtu::parse(p, &b).unwrap(), &m, "vtu");
            seeds.put("vtu", &format!("{name}-{tag}"), &b);
        }
        let node = bytes_of(|w| io::tetgen::write_node_to(w, &m));
        let ele = bytes_of(|w| io::tetgen::write_ele_to(w, &m));
        same_tets(&io::tetgen::parse(p, &node, p, &ele).unwrap(), &m, "tetgen");
        let mut b = node.clone();
        b.push(0);
        b.extend(&ele);
        seeds.put("tetgen", name, &b);
    }
    // Grid tets (coordinates 0..=2): the 5-tet cube scaled by 2.
    let mut gm = cube_tets;
    for q in &mut gm.positions {
        *q = q.map(|c| 2.0 * c);
    }
    let mut b = vec![(gm.positions.len() - 4) as u8];
    for q in &gm.positions {
        b.extend(q.map(|c| c as u8));
    }
    for t in &gm.tets {
        b.extend(t.map(|v| v as u8));
    }
    gm.labels = None;
    validate::tet_mesh(&mut gm).unwrap();
    seeds.put("validate_tets", "cube", &b);
    assert!(seeds.count >= 40, "{} seeds", seeds.count);
}

/// A VTU inline-binary array whose UInt64 header claims 2^64 − 3 bytes, encoded jointly
/// with its data: `header + size` wrapped around and sliced backwards (a panic in release
/// builds, an overflow in the fuzz build). Now: an error naming the file and the array.
#[test]
fn vtu_base64_header_near_u64_max() {
    use base64::Engine as _;
    let e = base64::engine::general_purpose::STANDARD;
    let mut raw = (u64::MAX - 2).to_le_bytes().to_vec();
    raw.extend_from_slice(&[1, 2, 3, 4]);
    let joint = e.encode(&raw);
    let separate = format!(
        "{}{}",
        e.encode((u64::MAX - 2).to_le_bytes()),
        e.encode([1u8; 4])
    );
    for (zlib, data) in [(false, &joint), (false, &separate), (true, &joint)] {
        let comp = if zlib {
            " compressor=\"vtkZLibDataCompressor\""
        } else {
            ""
        };
        let xml = format!(
            "<VTKFile type=\"UnstructuredGrid\" header_type=\"UInt64\"{comp}><UnstructuredGrid>\
             <Piece NumberOfPoints=\"4\" NumberOfCells=\"1\"><Points><DataArray type=\"Float64\" \
             NumberOfComponents=\"3\" format=\"binary\">{data}</DataArray></Points>\
             </Piece></UnstructuredGrid></VTKFile>"
        );
        let r = io::vtu::parse(Path::new("wrap.vtu"), xml.as_bytes());
        let msg = r.expect_err("a lying header is refused").to_string();
        assert!(msg.starts_with("wrap.vtu: "), "{msg}");
        assert!(msg.contains("header") || msg.contains("base64"), "{msg}");
    }
}

const FUZZ_DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzz");

/// The input with which `fuzz/fuzz_targets/vtu.rs` found the overflow above (a zlib VTU
/// whose connectivity block-size header the fuzzer mutated): the base64 size arithmetic
/// overflowed (`b64_chars`, "attempt to multiply with overflow"). Now a clean error.
#[test]
fn fuzz_vtu_b64_size_overflow() {
    let p = Path::new(FUZZ_DATA).join("vtu-b64-size-overflow.vtu");
    let b = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let e = io::vtu::parse(&p, &b).expect_err("refused").to_string();
    assert!(e.contains("vtu-b64-size-overflow.vtu: "), "{e}");
    // (In release builds the old arithmetic wrapped silently; the error must come from the
    // size check, before any arithmetic on the lying sizes.)
    assert!(
        e.contains("line 11") && e.contains("compressed block sizes add up to"),
        "{e}"
    );
    let e2 = io::read(&p).expect_err("refused").to_string();
    assert_eq!(e, e2);
}
