//! Wavefront OBJ surfaces.
//!
//! Reader: `v x y z [w | r g b]` vertices and `f` polygons whose corners are `i`, `i/t`,
//! `i//n` or `i/t/n` (positive 1-based or negative relative indices), fan-triangulated
//! (`a b c d` → `a b c`, `a c d`). Comments (`#`), `\r\n` line ends and every other statement
//! (`vt`, `vn`, `g`, `o`, `s`, `l`, `usemtl`, `mtllib`, ...) are skipped. A face may only name
//! vertices defined before it (as the format requires). Writer: `v` lines with shortest
//! round-trip floats (bit-exact on reading back) and 1-based `f` triangles.
//!
//! Cost: one pass over the bytes, O(size); output O(#vertices + #triangles).

use super::text::{check_utf8, Lexer};
use crate::error::{Error, Result};
use crate::mesh::Surface;
use std::io::Write;
use std::path::Path;

/// Read an OBJ surface.
pub fn read(path: &Path) -> Result<Surface> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Parse OBJ text; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Surface> {
    check_utf8(path, bytes)?;
    let mut lx = Lexer::new(path, bytes, Some(b'#'));
    let mut s = Surface::default();
    let mut poly: Vec<u32> = Vec::new();
    while let Some(kw) = lx.next() {
        match kw {
            b"v" => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    let tok = lx.token_in_line("vertex coordinate")?;
                    *c = lx.parse_f64(tok, "vertex coordinate")?;
                }
                if s.positions.len() >= u32::MAX as usize - 1 {
                    return Err(lx.err("more than 2^32-2 vertices"));
                }
                s.positions.push(p);
            }
            b"f" => {
                poly.clear();
                let n = s.positions.len() as i64;
                while let Some(tok) = lx.next_in_line() {
                    let idx = tok.split(|&c| c == b'/').next().unwrap_or(b"");
                    let i = lx.parse_i64(idx, "face vertex index")?;
                    let v = if i > 0 { i - 1 } else { n.saturating_add(i) };
                    if i == 0 || v < 0 || v >= n {
                        return Err(lx.err(format!(
                            "face vertex index {i} out of range ({n} vertices defined so far)"
                        )));
                    }
                    poly.push(v as u32);
                }
                if poly.len() < 3 {
                    return Err(lx.err(format!(
                        "face with {} vertices (at least 3 needed)",
                        poly.len()
                    )));
                }
                for k in 1..poly.len() - 1 {
                    s.triangles.push([poly[0], poly[k], poly[k + 1]]);
                }
            }
            _ => {}
        }
        lx.skip_line();
    }
    if s.triangles.is_empty() {
        return Err(Error::parse(
            path,
            format!("line {}", lx.cur_line()),
            if bytes.is_empty() {
                "empty file"
            } else {
                "no faces (`f` lines) in the file"
            },
        ));
    }
    Ok(s)
}

/// Write OBJ text to `w`.
pub fn write_to(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    for p in &s.positions {
        writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
    }
    for t in &s.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

/// Write an OBJ surface atomically.
pub fn write(path: &Path, s: &Surface) -> Result<()> {
    super::atomic::write_with(path, |w| write_to(w, s))
}
