//! Medit `.mesh` tet meshes (ASCII, the INRIA/Gamma format of TetGen, MMG, CGAL, ...).
//!
//! Reader: `MeshVersionFormatted 1|2|3`, `Dimension 3`, `Vertices n` with `x y z ref`,
//! `Tetrahedra n` with `a b c d ref` (1-based; refs become [`TetMesh::labels`]), `End`.
//! Every other section with a known layout is skipped: `Edges`, `Triangles`,
//! `Quadrilaterals`, `Prisms`, `Hexahedra`, `Corners`, `Ridges`, `Required*`, `Normals`,
//! `Tangents`, `NormalAtVertices`, `TangentAtVertices`, ... An unknown keyword is an error (its
//! layout is unknown, so it cannot be skipped safely). Keywords are case-insensitive,
//! whitespace is free-form, `#` starts a comment. Writer: `MeshVersionFormatted 2`,
//! shortest round-trip floats (bit-exact), vertex ref 0, per-tet ref = label (0 if none).
//!
//! Cost: one pass, O(size). Binary `.meshb` is not read.

use super::text::{check_utf8, reserve_cap, Lexer};
use crate::error::Result;
use crate::mesh::TetMesh;
use std::io::Write;
use std::path::Path;

/// Read a Medit tet mesh.
pub fn read(path: &Path) -> Result<TetMesh> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Numbers per entity of the sections that are skipped (`d` = the dimension).
fn skip_width(kw: &str, d: usize) -> Option<usize> {
    Some(match kw {
        "edges" => 3,
        "triangles" => 4,
        "quadrilaterals" => 5,
        "prisms" | "pentahedra" => 7,
        "pyramids" => 6,
        "hexahedra" => 9,
        "corners"
        | "ridges"
        | "requiredvertices"
        | "requirededges"
        | "requiredtriangles"
        | "requiredquadrilaterals"
        | "requiredtetrahedra"
        | "requiredhexahedra" => 1,
        "normals" | "tangents" => d,
        "normalatvertices" | "tangentatvertices" => 2,
        "normalattrianglevertices" | "normalatquadrilateralvertices" | "tangentatedges" => 3,
        "verticesongeometricvertices" => 2,
        "verticesongeometricedges" => 3,
        "verticesongeometrictriangles" => 4,
        "edgesongeometricedges" => 2,
        "trianglesongeometrictriangles" => 2,
        _ => return None,
    })
}

/// Parse Medit text; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<TetMesh> {
    check_utf8(path, bytes)?;
    let mut lx = Lexer::new(path, bytes, Some(b'#'));
    let mut m = TetMesh::default();
    let mut labels: Vec<i32> = Vec::new();
    let mut version = false;
    let mut dim: Option<usize> = None;
    let mut have_vertices = false;
    let mut have_tets = false;
    let mut tet_line = 0;
    loop {
        let Some(tok) = lx.next() else {
            if bytes.is_empty() {
                return Err(lx.err("empty file"));
            }
            break; // `End` is optional in practice
        };
        let kw = String::from_utf8_lossy(tok).to_ascii_lowercase();
        if !version && kw != "meshversionformatted" {
            return Err(lx.err(format!(
                "missing Medit header: expected MeshVersionFormatted, found {:?}",
                String::from_utf8_lossy(tok)
            )));
        }
        match kw.as_str() {
            "meshversionformatted" => {
                let v = lx.i64("mesh version")?;
                if !(1..=3).contains(&v) {
                    return Err(lx.err(format!("unsupported MeshVersionFormatted {v}")));
                }
                version = true;
            }
            "dimension" => {
                let d = lx.i64("dimension")?;
                if d != 3 {
                    return Err(lx.err(format!("Dimension {d}: only 3D meshes are supported")));
                }
                dim = Some(3);
            }
            "end" => break,
            "vertices" => {
                if dim.is_none() {
                    return Err(lx.err("Vertices before Dimension"));
                }
                if have_vertices {
                    return Err(lx.err("second Vertices section"));
                }
                have_vertices = true;
                let n = lx.count("vertex count")?;
                if n >= u32::MAX as usize {
                    return Err(lx.err(format!("vertex count {n} too large")));
                }
                // "0 0 0 0\n" is the shortest vertex record.
                m.positions.reserve(reserve_cap(n, lx.remaining(), 8));
                for i in 0..n {
                    let mut p = [0.0; 3];
                    for c in &mut p {
                        let Some(t) = lx.next() else {
                            return Err(lx.eof(&format!("vertex {} of {n}", i + 1)));
                        };
                        *c = lx.parse_f64(t, "vertex coordinate")?;
                    }
                    let Some(t) = lx.next() else {
                        return Err(lx.eof(&format!("ref of vertex {} of {n}", i + 1)));
                    };
                    lx.parse_i64(t, "vertex ref")?;
                    m.positions.push(p);
                }
            }
            "tetrahedra" => {
                if !have_vertices {
                    return Err(lx.err("Tetrahedra before Vertices"));
                }
                if have_tets {
                    return Err(lx.err("second Tetrahedra section"));
                }
                have_tets = true;
                tet_line = lx.line();
                let n = lx.count("tet count")?;
                let nv = m.positions.len();
                m.tets.reserve(reserve_cap(n, lx.remaining(), 10));
                labels.reserve(reserve_cap(n, lx.remaining(), 10));
                for i in 0..n {
                    let mut t = [0u32; 4];
                    for c in &mut t {
                        let Some(tok) = lx.next() else {
                            return Err(lx.eof(&format!("tetrahedron {} of {n}", i + 1)));
                        };
                        *c = lx.parse_index(tok, 1, nv, "tet vertex index")?;
                    }
                    let Some(tok) = lx.next() else {
                        return Err(lx.eof(&format!("ref of tetrahedron {} of {n}", i + 1)));
                    };
                    labels.push(lx.parse_i32(tok, "tet ref")?);
                    m.tets.push(t);
                }
            }
            _ => {
                let d = dim.unwrap_or(3);
                let Some(w) = skip_width(&kw, d) else {
                    return Err(lx.err(format!(
                        "unknown Medit keyword {:?} (cannot skip a section of unknown layout)",
                        String::from_utf8_lossy(tok)
                    )));
                };
                let n = lx.count("entity count")?;
                for i in 0..n {
                    for _ in 0..w {
                        if lx.next().is_none() {
                            return Err(lx.eof(&format!(
                                "{} entry {} of {n}",
                                String::from_utf8_lossy(tok),
                                i + 1
                            )));
                        }
                    }
                }
            }
        }
    }
    if dim.is_none() {
        return Err(lx.err("no Dimension line"));
    }
    if m.tets.is_empty() {
        return Err(lx.err_at(
            if tet_line > 0 {
                tet_line
            } else {
                lx.cur_line()
            },
            "no tetrahedra",
        ));
    }
    m.labels = Some(labels);
    Ok(m)
}

/// Write Medit text to `w`.
pub fn write_to(w: &mut dyn Write, m: &TetMesh) -> std::io::Result<()> {
    writeln!(w, "MeshVersionFormatted 2\nDimension 3\n")?;
    writeln!(w, "Vertices\n{}", m.positions.len())?;
    for p in &m.positions {
        writeln!(w, "{:?} {:?} {:?} 0", p[0], p[1], p[2])?;
    }
    writeln!(w, "\nTetrahedra\n{}", m.tets.len())?;
    for (i, t) in m.tets.iter().enumerate() {
        let l = m.labels.as_ref().map_or(0, |l| l[i]);
        writeln!(w, "{} {} {} {} {l}", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1)?;
    }
    writeln!(w, "\nEnd")
}

/// Write a Medit tet mesh atomically.
pub fn write(path: &Path, m: &TetMesh) -> Result<()> {
    super::check_labels(path, m)?;
    super::atomic::write_with(path, |w| write_to(w, m))
}
