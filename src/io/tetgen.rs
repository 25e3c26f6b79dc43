//! TetGen `.node` + `.ele` tet meshes.
//!
//! Reader: given either file, the sibling with the same stem is read too. `.node`:
//! `#points 3 #attributes #markers`, then `id x y z [attributes] [marker]`; `.ele`:
//! `#tets 4|10 #attributes`, then `id n1 .. nk [attributes]` (for 10-node tets the four
//! corners are taken). Numbering starts at 0 or 1, detected from the first point id (the
//! `.ele` uses the same base); ids must be consecutive. Point attributes and boundary markers
//! are skipped; the first tet attribute (TetGen's region attribute, an integer-valued number)
//! becomes the label. `#` comments are skipped. Writer: both files, 1-based, one region
//! attribute when the mesh has labels, shortest round-trip floats.
//!
//! Cost: one pass over each file, O(size).

use super::text::{check_utf8, reserve_cap, Lexer};
use crate::error::{Error, Result};
use crate::mesh::TetMesh;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The `.node` and `.ele` paths for `path` (which ends in either).
pub fn sibling_paths(path: &Path) -> (PathBuf, PathBuf) {
    (path.with_extension("node"), path.with_extension("ele"))
}

/// Read a TetGen tet mesh from `path` (`.node` or `.ele`) and its sibling.
pub fn read(path: &Path) -> Result<TetMesh> {
    let (node, ele) = sibling_paths(path);
    let nb = super::read_bytes(&node)?;
    let eb = super::read_bytes(&ele)?;
    parse(&node, &nb, &ele, &eb)
}

/// Parse `.node` and `.ele` bytes; the paths are used in error messages only.
pub fn parse(node_path: &Path, node: &[u8], ele_path: &Path, ele: &[u8]) -> Result<TetMesh> {
    check_utf8(node_path, node)?;
    check_utf8(ele_path, ele)?;
    let mut m = TetMesh::default();
    let base = parse_node(node_path, node, &mut m)?;
    parse_ele(ele_path, ele, base, &mut m)?;
    Ok(m)
}

fn parse_node(path: &Path, bytes: &[u8], m: &mut TetMesh) -> Result<i64> {
    let mut lx = Lexer::new(path, bytes, Some(b'#'));
    if lx.at_end() {
        return Err(lx.err("empty file (no header line)"));
    }
    let n = lx.count("point count")?;
    let dim = lx.i64("dimension")?;
    let na = lx.count("attribute count")?;
    let nm = lx.count("boundary marker flag")?;
    if dim != 3 {
        return Err(lx.err(format!("dimension {dim}: only 3D meshes are supported")));
    }
    if n == 0 {
        return Err(lx.err("no points (points in a .poly file are not supported)"));
    }
    if n >= u32::MAX as usize {
        return Err(lx.err(format!("point count {n} too large")));
    }
    if nm > 1 {
        return Err(lx.err(format!("boundary marker flag {nm} (0 or 1 expected)")));
    }
    lx.skip_line();
    m.positions.reserve(reserve_cap(n, lx.remaining(), 8));
    let mut base = 0;
    for i in 0..n {
        let Some(t) = lx.next() else {
            return Err(lx.eof(&format!("point {} of {n}", i + 1)));
        };
        let id = lx.parse_i64(t, "point number")?;
        if i == 0 {
            if id != 0 && id != 1 {
                return Err(lx.err(format!("first point number {id} (0 or 1 expected)")));
            }
            base = id;
        } else if id != base + i as i64 {
            return Err(lx.err(format!(
                "point number {id}, expected {} (numbers must be consecutive)",
                base + i as i64
            )));
        }
        let mut p = [0.0; 3];
        for c in &mut p {
            let t = lx.token_in_line("point coordinate")?;
            *c = lx.parse_f64(t, "point coordinate")?;
        }
        for _ in 0..na + nm {
            lx.token_in_line("point attribute or marker")?;
        }
        lx.skip_line();
        m.positions.push(p);
    }
    Ok(base)
}

fn parse_ele(path: &Path, bytes: &[u8], base: i64, m: &mut TetMesh) -> Result<()> {
    let mut lx = Lexer::new(path, bytes, Some(b'#'));
    if lx.at_end() {
        return Err(lx.err("empty file (no header line)"));
    }
    let n = lx.count("tet count")?;
    let k = lx.count("nodes per tet")?;
    let na = lx.count("attribute count")?;
    if k != 4 && k != 10 {
        return Err(lx.err(format!("{k} nodes per tet (4 or 10 expected)")));
    }
    lx.skip_line();
    let nv = m.positions.len();
    m.tets.reserve(reserve_cap(n, lx.remaining(), 10));
    let mut labels = Vec::new();
    for i in 0..n {
        let Some(t) = lx.next() else {
            return Err(lx.eof(&format!("tet {} of {n}", i + 1)));
        };
        let id = lx.parse_i64(t, "tet number")?;
        if id != base + i as i64 {
            return Err(lx.err(format!(
                "tet number {id}, expected {} (numbering starts at {base} as in the .node file)",
                base + i as i64
            )));
        }
        let mut tet = [0u32; 4];
        for j in 0..k {
            let t = lx.token_in_line("tet node")?;
            let v = lx.parse_index(t, base, nv, "tet node")?;
            if j < 4 {
                tet[j] = v;
            }
        }
        if na > 0 {
            let t = lx.token_in_line("region attribute")?;
            let x = lx.parse_f64(t, "region attribute")?;
            let l = super::binary::float_to_int(x)
                .and_then(|v| i32::try_from(v).ok())
                .ok_or_else(|| lx.err(format!("region attribute {x} is not a 32-bit integer")))?;
            labels.push(l);
            for _ in 1..na {
                lx.token_in_line("tet attribute")?;
            }
        }
        lx.skip_line();
        m.tets.push(tet);
    }
    if m.tets.is_empty() {
        return Err(lx.err("no tets"));
    }
    if na > 0 {
        m.labels = Some(labels);
    }
    Ok(())
}

/// Write the `.node` text to `w`.
pub fn write_node_to(w: &mut dyn Write, m: &TetMesh) -> std::io::Result<()> {
    writeln!(w, "# written by stardec\n{} 3 0 0", m.positions.len())?;
    for (i, p) in m.positions.iter().enumerate() {
        writeln!(w, "{} {:?} {:?} {:?}", i + 1, p[0], p[1], p[2])?;
    }
    Ok(())
}

/// Write the `.ele` text to `w`.
pub fn write_ele_to(w: &mut dyn Write, m: &TetMesh) -> std::io::Result<()> {
    let na = usize::from(m.labels.is_some());
    writeln!(w, "# written by stardec\n{} 4 {na}", m.tets.len())?;
    for (i, t) in m.tets.iter().enumerate() {
        write!(
            w,
            "{} {} {} {} {}",
            i + 1,
            t[0] + 1,
            t[1] + 1,
            t[2] + 1,
            t[3] + 1
        )?;
        if let Some(l) = &m.labels {
            write!(w, " {}", l[i])?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// Write `path`'s `.node` and `.ele` files (each atomically).
pub fn write(path: &Path, m: &TetMesh) -> Result<()> {
    super::check_labels(path, m)?;
    if m.positions.is_empty() {
        return Err(Error::invalid("tet mesh", "no points to write").with_path(path));
    }
    let (node, ele) = sibling_paths(path);
    super::atomic::write_with(&node, |w| write_node_to(w, m))?;
    super::atomic::write_with(&ele, |w| write_ele_to(w, m))
}
