//! Cross-check with meshio (an independent implementation of every format): files stardec
//! writes must read in meshio with the same points (bit-exact), cells, labels and cell data,
//! and files meshio writes (its defaults: zlib base64 VTU, binary VTK 5.1, Gmsh 4.1, binary
//! PLY, ...) must read in stardec exactly as meshio reads them.
//!
//! Needs `python3` with meshio (`python3 -m pip install meshio`; `.ci/run` installs it); where
//! either is missing the test fails, naming what is missing and how to install it.

mod io_common;
use io_common::*;
use stardec::io::{self, CellData, VtuEncoding, VtuOptions};
use std::path::Path;
use std::process::Command;

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/meshio_check.py");

fn bits(p: &[[f64; 3]]) -> Vec<[u64; 3]> {
    p.iter().map(|q| q.map(f64::to_bits)).collect()
}

fn run(mode: &str, dir: &Path) -> String {
    let o = Command::new("python3")
        .args([SCRIPT, mode])
        .arg(dir)
        .output()
        .expect("python3 runs");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "meshio_check.py {mode} failed:\n{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

#[test]
fn meshio_agrees_with_stardec_both_ways() {
    require_meshio();
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let m = cube_tets(2);
    let mut s = grid_surface(6);
    for p in &mut s.positions {
        for c in p.iter_mut() {
            // Keep the surface within f32 range so that binary STL can hold it.
            *c = c.clamp(-1e30, 1e30);
        }
    }
    let nt = m.tets.len();
    let part: Vec<i32> = (0..nt as i32).map(|i| i % 4).collect();
    let quality: Vec<f64> = (0..nt).map(|i| awkward(i + 11)).collect();
    let data = [
        CellData::i32("part", part.clone()),
        CellData::f64("quality", quality.clone()),
    ];
    let expected = serde_json::json!({
        "tets": {
            "positions_bits": bits(&m.positions),
            "tets": m.tets,
            "labels": m.labels,
        },
        "surface": { "positions_bits": bits(&s.positions), "triangles": s.triangles },
        "part": part,
        "quality_bits": quality.iter().map(|q| q.to_bits()).collect::<Vec<_>>(),
    });
    std::fs::write(dir.join("expected.json"), expected.to_string()).unwrap();
    for ext in ["obj", "off", "stl", "ply"] {
        io::write_surface(&dir.join(format!("s.{ext}")), &s).unwrap();
    }
    for ext in ["mesh", "msh", "vtk", "vtu", "node"] {
        io::write_tet_mesh(&dir.join(format!("m.{ext}")), &m).unwrap();
    }
    let ascii = VtuOptions {
        encoding: VtuEncoding::Ascii,
        compress: false,
    };
    let zlib = VtuOptions {
        encoding: VtuEncoding::Base64,
        compress: true,
    };
    io::write_vtu_with(&dir.join("m-ascii.vtu"), &m, &[], &ascii).unwrap();
    io::write_vtu_with(&dir.join("m-zlib.vtu"), &m, &[], &zlib).unwrap();
    io::write_vtu_with(&dir.join("m-zlib-data.vtu"), &m, &data, &zlib).unwrap();
    io::write_vtu(&dir.join("m-data.vtu"), &m, &data).unwrap();
    io::vtk::write(&dir.join("m-data.vtk"), &m, &data).unwrap();
    let out = run("check", dir);
    eprint!("{out}");
    assert_eq!(
        out.lines().filter(|l| l.starts_with("ok ")).count(),
        14,
        "{out}"
    );

    // The other way: meshio writes, stardec reads what meshio reads.
    let out = run("write", dir);
    eprint!("{out}");
    let refs: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("meshio/reference.json")).unwrap())
            .unwrap();
    let refs = refs.as_object().unwrap();
    assert!(refs.len() >= 15, "{out}");
    for (name, r) in refs {
        let p = dir.join("meshio").join(name);
        let want_bits: Vec<[u64; 3]> = serde_json::from_value(r["points_bits"].clone()).unwrap();
        match io::read(&p).unwrap_or_else(|e| panic!("stardec cannot read meshio's {name}: {e}")) {
            io::Input::Surface(got) => {
                let tris: Vec<[u32; 3]> = serde_json::from_value(r["triangles"].clone()).unwrap();
                // Compare triangle corners (STL readers weld in different orders).
                assert_eq!(got.triangles.len(), tris.len(), "{name}");
                for (a, b) in got.triangles.iter().zip(&tris) {
                    for k in 0..3 {
                        let pa = got.positions[a[k] as usize].map(f64::to_bits);
                        assert_eq!(pa, want_bits[b[k] as usize], "{name}: corner coordinates");
                    }
                }
                if !name.ends_with(".stl") {
                    assert_eq!(bits(&got.positions), want_bits, "{name}: points");
                    assert_eq!(got.triangles, tris, "{name}: triangles");
                }
                eprintln!(
                    "stardec reads meshio's {name}: {} triangles",
                    got.triangles.len()
                );
            }
            io::Input::Tets(got) => {
                let tets: Vec<[u32; 4]> = serde_json::from_value(r["tets"].clone()).unwrap();
                let labels: Vec<i32> = serde_json::from_value(r["labels"].clone()).unwrap();
                assert_eq!(bits(&got.positions), want_bits, "{name}: points");
                assert_eq!(got.tets, tets, "{name}: tets");
                assert_eq!(got.labels.as_ref(), Some(&labels), "{name}: labels");
                // And meshio's writers kept the original mesh (up to their float printing).
                assert_eq!(got.tets, m.tets, "{name}");
                // (meshio's Gmsh 4.1 writer puts every tet in one entity block tagged by
                // the first label, losing the others; stardec agrees with meshio's reading.)
                if name != "m.msh" {
                    assert_eq!(got.labels, m.labels, "{name}");
                }
                eprintln!(
                    "stardec reads meshio's {name}: {} tets, labels",
                    got.tets.len()
                );
            }
        }
    }
}
