//! Binary Gmsh `.msh` 2.2 and 4.1: files written by meshio (an independent implementation)
//! and by an independent test writer (both byte orders, 4- and 8-byte `size_t`, sparse node
//! tags, mixed element types, parametric nodes, extra sections) read back identically;
//! truncation at every byte and corrupted bytes give clean errors naming the file and the
//! byte offset. The same content written as ASCII reads the same as its binary version.

mod gmsh_writer;
mod io_common;
use gmsh_writer::{ascii_msh, binary_msh, Opts};
use io_common::*;
use stardec::io;
use stardec::TetMesh;
use std::path::Path;
use std::process::Command;

fn put(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn bits(p: &[[f64; 3]]) -> Vec<[u64; 3]> {
    p.iter().map(|q| q.map(f64::to_bits)).collect()
}

fn assert_same(got: &TetMesh, want: &TetMesh, what: &str) {
    assert_eq!(
        bits(&got.positions),
        bits(&want.positions),
        "{what}: positions"
    );
    assert_eq!(got.tets, want.tets, "{what}: tets");
    assert_eq!(got.labels, want.labels, "{what}: labels");
}

fn all_opts() -> Vec<Opts> {
    let mut v = Vec::new();
    for v41 in [false, true] {
        for big in [false, true] {
            for extras in [false, true] {
                for size_t in [8, 4] {
                    if !v41 && size_t == 4 {
                        continue;
                    }
                    v.push(Opts {
                        v41,
                        big,
                        size_t,
                        extras,
                    });
                }
            }
        }
    }
    v
}

#[test]
fn independent_writer_round_trips_in_both_byte_orders() {
    let d = tempfile::tempdir().unwrap();
    let m = cube_tets(2);
    for o in all_opts() {
        let p = put(d.path(), "b.msh", &binary_msh(&m, &o));
        let got = io::read_tet_mesh(&p).unwrap_or_else(|e| panic!("{o:?}: {e}"));
        assert_same(&got, &m, &format!("{o:?}"));
        // The same bytes through the parse entry point.
        let got = io::gmsh::parse(&p, &std::fs::read(&p).unwrap()).unwrap();
        assert_same(&got, &m, &format!("{o:?} parse"));
    }
    // Byte order really differs: the two files are not equal.
    let le = binary_msh(&m, &all_opts()[0]);
    let be = binary_msh(
        &m,
        &Opts {
            big: true,
            ..all_opts()[0]
        },
    );
    assert_eq!(le.len(), be.len());
    assert_ne!(le, be);
}

#[test]
fn binary_and_ascii_read_the_same_mesh() {
    let d = tempfile::tempdir().unwrap();
    let m = cube_tets(3);
    let ascii = d.path().join("a.msh");
    io::write_tet_mesh(&ascii, &m).unwrap();
    let a = io::read_tet_mesh(&ascii).unwrap();
    for o in all_opts() {
        let p = put(d.path(), "b.msh", &binary_msh(&m, &o));
        assert_same(&io::read_tet_mesh(&p).unwrap(), &a, &format!("{o:?}"));
    }
}

/// Every layout of the independent writer (2.2 and 4.1, with and without extras: sparse
/// tags, skipped sections and element types, entities with several physical tags, node
/// blocks of entity dimensions 3 and 2, parametric nodes with one coordinate per entity
/// dimension) written once as ASCII and once as binary reads identically; a node block of
/// entity dimension 4 is refused by both encodings with the same message.
#[test]
fn ascii_and_binary_of_the_same_content_read_identically() {
    let d = tempfile::tempdir().unwrap();
    let m = cube_tets(2);
    for o in all_opts() {
        let a = put(d.path(), "a.msh", &ascii_msh(&m, &o));
        let b = put(d.path(), "b.msh", &binary_msh(&m, &o));
        let ra = io::read_tet_mesh(&a).unwrap_or_else(|e| panic!("{o:?} ASCII: {e}"));
        let rb = io::read_tet_mesh(&b).unwrap_or_else(|e| panic!("{o:?} binary: {e}"));
        assert_same(&ra, &rb, &format!("{o:?} ASCII against binary"));
        assert_same(&ra, &m, &format!("{o:?} ASCII"));
        if !o.v41 {
            continue;
        }
        // The first node block's entity dimension (3) becomes 4.
        let mut text = ascii_msh(&m, &o);
        let header = find(&text, b"$Nodes\n") + 7;
        let block = header + text[header..].iter().position(|&c| c == b'\n').unwrap() + 1;
        assert_eq!(text[block], b'3', "{o:?}");
        text[block] = b'4';
        let mut bin = binary_msh(&m, &o);
        let k = find(&bin, b"$Nodes\n") + 7 + 4 * o.size_t;
        let dim = if o.big { &mut bin[k + 3] } else { &mut bin[k] };
        assert_eq!(*dim, 3, "{o:?}");
        *dim = 4;
        for (name, bytes) in [("dim4.msh", text), ("dim4b.msh", bin)] {
            let p = put(d.path(), name, &bytes);
            let e = expect_err(io::read(&p), &p);
            assert!(
                e.contains("entity dimension 4 (0 to 3)"),
                "{o:?} {name}: {e}"
            );
        }
    }
}

/// meshio writes binary 2.2 (tets + triangles) and binary 4.1 (tets) from a known mesh and
/// reads them back itself; stardec must read exactly what meshio reads, and the original.
const MESHIO_SCRIPT: &str = r#"
import json, sys, pathlib
import numpy as np, meshio
d = pathlib.Path(sys.argv[1])
e = json.loads((d / "mesh.json").read_text())
pts = np.array(e["bits"], dtype=np.uint64).view(np.float64).reshape(-1, 3)
tets = np.array(e["tets"], dtype=np.int64).reshape(-1, 4)
lab = np.array(e["labels"], dtype=np.int32)
tri = tets[:5, :3]
m22 = meshio.Mesh(pts, [("tetra", tets), ("triangle", tri)],
                  cell_data={"gmsh:physical": [lab, np.full(5, 9, np.int32)],
                             "gmsh:geometrical": [lab, np.full(5, 4, np.int32)]})
meshio.write(d / "m22.msh", m22, file_format="gmsh22", binary=True)
m41 = meshio.Mesh(pts, [("tetra", tets)],
                  cell_data={"gmsh:physical": [lab], "gmsh:geometrical": [lab]})
meshio.write(d / "m41.msh", m41, file_format="gmsh", binary=True)
ref = {}
for name in ["m22.msh", "m41.msh"]:
    r = meshio.read(d / name)
    assert open(d / name, "rb").read().split(b"\n")[1].split()[1] == b"1", "not binary"
    blocks = [i for i, c in enumerate(r.cells) if c.type == "tetra"]
    key = "gmsh:physical" if "gmsh:physical" in r.cell_data else "gmsh:geometrical"
    ref[name] = {
        "bits": np.ascontiguousarray(r.points, dtype=np.float64).view(np.uint64).tolist(),
        "tets": np.concatenate([r.cells[i].data for i in blocks]).tolist(),
        "labels": np.concatenate([np.asarray(r.cell_data[key][i]).ravel() for i in blocks])
                    .astype(np.int64).tolist(),
    }
(d / "ref.json").write_text(json.dumps(ref))
print("meshio", meshio.__version__, "wrote", ", ".join(ref))
"#;

#[test]
fn meshio_binary_files_read_identically() {
    require_meshio();
    let d = tempfile::tempdir().unwrap();
    let m = cube_tets(3);
    let mesh = serde_json::json!({
        "bits": bits(&m.positions),
        "tets": m.tets,
        "labels": m.labels,
    });
    std::fs::write(d.path().join("mesh.json"), mesh.to_string()).unwrap();
    let script = put(d.path(), "w.py", MESHIO_SCRIPT.as_bytes());
    let o = Command::new("python3")
        .arg(&script)
        .arg(d.path())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "meshio script failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    eprint!("{}", String::from_utf8_lossy(&o.stdout));
    let refs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("ref.json")).unwrap()).unwrap();
    for name in ["m22.msh", "m41.msh"] {
        let r = &refs[name];
        let got = io::read_tet_mesh(&d.path().join(name))
            .unwrap_or_else(|e| panic!("stardec cannot read meshio's {name}: {e}"));
        let want_bits: Vec<[u64; 3]> = serde_json::from_value(r["bits"].clone()).unwrap();
        let tets: Vec<[u32; 4]> = serde_json::from_value(r["tets"].clone()).unwrap();
        let labels: Vec<i32> = serde_json::from_value(r["labels"].clone()).unwrap();
        assert_eq!(bits(&got.positions), want_bits, "{name}: as meshio reads");
        assert_eq!(got.tets, tets, "{name}: as meshio reads");
        assert_eq!(
            got.labels.as_ref(),
            Some(&labels),
            "{name}: as meshio reads"
        );
        // Binary doubles: the original mesh, bit for bit.
        assert_eq!(bits(&got.positions), bits(&m.positions), "{name}");
        assert_eq!(got.tets, m.tets, "{name}");
        if name == "m22.msh" {
            assert_eq!(got.labels, m.labels, "{name}");
        }
        eprintln!(
            "stardec reads meshio's binary {name}: {} tets",
            got.tets.len()
        );
    }
}

/// End of the last `$EndElements` word: every shorter prefix lacks part of the mesh.
fn required_len(b: &[u8]) -> usize {
    let key = b"$EndElements";
    let k = b
        .windows(key.len())
        .rposition(|w| w == key)
        .expect("has $EndElements");
    k + key.len()
}

#[test]
fn truncation_at_every_byte_is_a_clean_error() {
    let d = tempfile::tempdir().unwrap();
    let m = cube_tets(1);
    let mut cuts = 0;
    for o in all_opts() {
        let b = binary_msh(&m, &o);
        let need = required_len(&b);
        for k in 0..b.len() {
            let p = put(d.path(), "cut.msh", &b[..k]);
            let r = io::read_tet_mesh(&p);
            if k < need {
                let e = expect_err(r, &p);
                assert!(
                    k == 0 || e.contains("byte ") || e.contains("line "),
                    "{o:?} cut {k}: {e}"
                );
                cuts += 1;
            } else if let Ok(got) = r {
                // Only an unfinished trailing section can be cut here: the mesh is whole.
                assert_same(&got, &m, &format!("{o:?} cut {k}"));
            }
        }
    }
    eprintln!("{cuts} truncated binary files refused");
}

#[test]
fn corrupted_bytes_never_panic() {
    let m = cube_tets(1);
    let p = Path::new("flip.msh");
    let mut errors = 0;
    for o in all_opts() {
        let b = binary_msh(&m, &o);
        for k in 0..b.len() {
            for x in [0xFFu8, 0x80, 0x01] {
                let mut c = b.clone();
                c[k] ^= x;
                match io::gmsh::parse(p, &c) {
                    Ok(got) => {
                        // Whatever was read is a well-formed mesh.
                        let n = got.positions.len();
                        assert!(got.positions.iter().flatten().all(|c| c.is_finite()));
                        assert!(got.tets.iter().flatten().all(|&v| (v as usize) < n));
                        assert!(!got.tets.is_empty());
                        if let Some(l) = &got.labels {
                            assert_eq!(l.len(), got.tets.len());
                        }
                    }
                    Err(e) => {
                        let e = e.to_string();
                        assert!(e.starts_with("flip.msh: "), "{e}");
                        errors += 1;
                    }
                }
            }
        }
    }
    assert!(errors > 0);
}

/// Patch the little-endian 2.2 file of `cube_tets(1)` and expect an error containing `needle`.
fn patched(name: &str, o: Opts, f: impl Fn(&mut Vec<u8>), needle: &str) {
    let d = tempfile::tempdir().unwrap();
    let mut b = binary_msh(&cube_tets(1), &o);
    f(&mut b);
    let p = put(d.path(), name, &b);
    let e = expect_err(io::read(&p), &p);
    assert!(e.contains(needle), "{name}: {e}");
}

fn find(b: &[u8], w: &[u8]) -> usize {
    b.windows(w.len()).position(|x| x == w).unwrap()
}

#[test]
fn specific_corruptions_are_named() {
    let v22 = Opts {
        v41: false,
        big: false,
        size_t: 8,
        extras: false,
    };
    let v41 = Opts { v41: true, ..v22 };
    // Endianness check integer.
    patched(
        "endian.msh",
        v22,
        |b| {
            let k = find(b, b"2.2 1 8\n") + 8;
            b[k..k + 4].copy_from_slice(&[2, 0, 0, 0]);
        },
        "endianness",
    );
    // Data size 4 is not a double.
    patched(
        "dsize.msh",
        v22,
        |b| {
            let k = find(b, b"2.2 1 8") + 6;
            b[k] = b'4';
        },
        "data size 4",
    );
    // A node count far beyond the body (no allocation from it).
    patched(
        "huge.msh",
        v22,
        |b| {
            let k = find(b, b"$Nodes\n") + 7;
            let e = k + b[k..].iter().position(|&c| c == b'\n').unwrap();
            b.splice(k..e, b"1000000000000000".iter().copied());
        },
        "header announces",
    );
    // Unknown element type in the first element block header.
    patched(
        "type.msh",
        v22,
        |b| {
            let k = find(b, b"$Elements\n") + 10;
            let k = k + b[k..].iter().position(|&c| c == b'\n').unwrap() + 1;
            b[k..k + 4].copy_from_slice(&999i32.to_le_bytes());
        },
        "unknown element type 999",
    );
    // A tet node tag that no node has: the first tet's first node (after number, 2 tags).
    patched(
        "undef.msh",
        v22,
        |b| {
            let k = find(b, b"$Elements\n") + 10;
            let k = k + b[k..].iter().position(|&c| c == b'\n').unwrap() + 1 + 12 + 12;
            b[k..k + 4].copy_from_slice(&4242i32.to_le_bytes());
        },
        "node tag 4242",
    );
    // A NaN coordinate (node 1's x).
    patched(
        "nan.msh",
        v22,
        |b| {
            let k = find(b, b"$Nodes\n") + 7;
            let k = k + b[k..].iter().position(|&c| c == b'\n').unwrap() + 1 + 4;
            b[k..k + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        },
        "non-finite",
    );
    // 4.1: numNodes of 2^60 in the $Nodes header.
    patched(
        "huge41.msh",
        v41,
        |b| {
            let k = find(b, b"$Nodes\n") + 7 + 8;
            b[k..k + 8].copy_from_slice(&(1u64 << 60).to_le_bytes());
        },
        "header announces",
    );
    // 4.1: an element block claiming more elements than announced.
    patched(
        "blocks41.msh",
        v41,
        |b| {
            let k = find(b, b"$Elements\n") + 10 + 32 + 12;
            b[k..k + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
        },
        "more than",
    );
    // Missing end of a skipped section.
    patched(
        "open.msh",
        Opts {
            extras: true,
            ..v22
        },
        |b| {
            let k = find(b, b"$EndPhysicalNames");
            b.truncate(k);
        },
        "not closed",
    );
}
