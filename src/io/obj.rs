//! Wavefront OBJ: `v x y z` vertices and `f` polygons (`i`, `i/t`, `i//n`, `i/t/n`, negative
//! relative indices), fan-triangulated. Other statements are ignored. Writer: `v` and `f`.
//!
//! Cost: one pass over the bytes, O(size).

use crate::error::{Error, Result};
use crate::mesh::Surface;
use std::path::Path;

/// Read an OBJ surface.
pub fn read(path: &Path) -> Result<Surface> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Parse OBJ text; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Surface> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| Error::parse(path, format!("byte {}", e.valid_up_to()), "not UTF-8 text"))?;
    let mut s = Surface::default();
    let mut poly: Vec<u32> = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let loc = || format!("line {}", ln + 1);
        let line = line.split('#').next().unwrap_or("");
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    let tok = it
                        .next()
                        .ok_or_else(|| Error::parse(path, loc(), "vertex needs 3 coordinates"))?;
                    *c = tok.parse::<f64>().map_err(|_| {
                        Error::parse(path, loc(), format!("bad coordinate {tok:?}"))
                    })?;
                    if !c.is_finite() {
                        return Err(Error::parse(
                            path,
                            loc(),
                            format!("non-finite coordinate {tok:?}"),
                        ));
                    }
                }
                s.positions.push(p);
            }
            Some("f") => {
                poly.clear();
                for tok in it {
                    let idx = tok.split('/').next().unwrap_or("");
                    let i: i64 = idx
                        .parse()
                        .map_err(|_| Error::parse(path, loc(), format!("bad index {tok:?}")))?;
                    let n = s.positions.len() as i64;
                    let v = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || v < 0 || v >= n {
                        return Err(Error::parse(
                            path,
                            loc(),
                            format!("vertex index {i} out of range (1..={n} defined so far)"),
                        ));
                    }
                    poly.push(v as u32);
                }
                if poly.len() < 3 {
                    return Err(Error::parse(path, loc(), "face with fewer than 3 vertices"));
                }
                for k in 1..poly.len() - 1 {
                    s.triangles.push([poly[0], poly[k], poly[k + 1]]);
                }
            }
            _ => {}
        }
    }
    if s.triangles.is_empty() {
        return Err(Error::parse(path, "end of file", "no faces"));
    }
    Ok(s)
}

/// Write an OBJ surface atomically.
pub fn write(path: &Path, s: &Surface) -> Result<()> {
    super::atomic::write_with(path, |w| {
        for p in &s.positions {
            writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        for t in &s.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })
}
