//! Object File Format (OFF, Geomview) surfaces.
//!
//! Reader: the header keyword `[ST][C][N]OFF` (so `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, ...;
//! the 4D variants `4OFF`/`nOFF` are refused), optionally followed on the same line by the
//! counts, then `#vertices #faces #edges`, the vertex lines (`x y z` followed by any normal,
//! colour or texture values, which are ignored) and the face lines (`k i1 .. ik` followed by
//! an optional colour), 0-based. Polygons are fan-triangulated. `#` comments and blank lines
//! are skipped anywhere. Writer: `OFF`, counts, shortest round-trip floats, `3 a b c` faces.
//!
//! Cost: one pass, O(size).

use super::text::{check_utf8, reserve_cap, Lexer};
use crate::error::Result;
use crate::mesh::Surface;
use std::io::Write;
use std::path::Path;

/// Read an OFF surface.
pub fn read(path: &Path) -> Result<Surface> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Parse OFF text; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Surface> {
    check_utf8(path, bytes)?;
    let mut lx = Lexer::new(path, bytes, Some(b'#'));
    let Some(head) = lx.next() else {
        return Err(lx.eof("the OFF header keyword (empty file)"));
    };
    let head_s = String::from_utf8_lossy(head);
    let kw = head_s.trim_start_matches("ST");
    let kw = kw.trim_start_matches('C');
    let kw = kw.trim_start_matches('N');
    if kw != "OFF" {
        let msg = if kw.ends_with("OFF") {
            format!("unsupported OFF variant {head_s:?} (only 3D [ST][C][N]OFF)")
        } else {
            format!("missing OFF header: file starts with {head_s:?}")
        };
        return Err(lx.err(msg));
    }
    let nv = lx.count("vertex count")?;
    let nf = lx.count("face count")?;
    let _ne = lx.count("edge count")?;
    lx.skip_line();
    if nv >= u32::MAX as usize {
        return Err(lx.err(format!("vertex count {nv} too large")));
    }
    let mut s = Surface::default();
    // A vertex line takes at least 6 bytes ("0 0 0\n"), a face line at least 8.
    s.positions.reserve(reserve_cap(nv, lx.remaining(), 6));
    for i in 0..nv {
        let mut p = [0.0; 3];
        let what = "vertex coordinate";
        for (k, c) in p.iter_mut().enumerate() {
            let t = if k == 0 {
                match lx.next() {
                    Some(t) => t,
                    None => return Err(lx.eof(&format!("vertex {i} of {nv} (header count)"))),
                }
            } else {
                lx.token_in_line(what)?
            };
            *c = lx.parse_f64(t, what)?;
        }
        lx.skip_line();
        s.positions.push(p);
    }
    s.triangles.reserve(reserve_cap(nf, lx.remaining(), 8));
    let mut poly: Vec<u32> = Vec::new();
    for i in 0..nf {
        let Some(k) = lx.next() else {
            return Err(lx.eof(&format!("face {i} of {nf} (header count)")));
        };
        let k = lx.parse_count(k, "face vertex count")?;
        if k < 3 {
            return Err(lx.err(format!("face {i} has {k} vertices (at least 3 needed)")));
        }
        poly.clear();
        for _ in 0..k {
            let t = lx.token_in_line("face vertex index")?;
            poly.push(lx.parse_index(t, 0, nv, "face vertex index")?);
        }
        lx.skip_line();
        for j in 1..k - 1 {
            s.triangles.push([poly[0], poly[j], poly[j + 1]]);
        }
    }
    if s.triangles.is_empty() {
        return Err(lx.err("no faces"));
    }
    Ok(s)
}

/// Write OFF text to `w`.
pub fn write_to(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    writeln!(w, "OFF")?;
    writeln!(w, "{} {} 0", s.positions.len(), s.triangles.len())?;
    for p in &s.positions {
        writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
    }
    for t in &s.triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    Ok(())
}

/// Write an OFF surface atomically.
pub fn write(path: &Path, s: &Surface) -> Result<()> {
    super::atomic::write_with(path, |w| write_to(w, s))
}
