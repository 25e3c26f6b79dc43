//! STL surfaces, ASCII and binary.
//!
//! Detection: a file whose size is exactly `84 + 50·n`, with `n` the little-endian u32 at
//! byte 80, is binary — even when its 80-byte header starts with `solid`, as many exporters
//! write. Otherwise a file starting with `solid` is ASCII (`facet normal`, `outer loop`,
//! `vertex x y z`, `endloop`, `endfacet`, several `solid` blocks allowed; loops with more
//! than three vertices are fan-triangulated), and anything else is refused.
//!
//! STL stores triangle soup; corners with bit-identical coordinates are welded into one
//! vertex, numbered in order of first appearance (deterministic). `-0.0` and `0.0` are the
//! same point and are welded (the first appearance's bits are kept). Nothing else is merged:
//! no tolerances. Binary STL stores `f32`: the writer rounds each coordinate to the nearest
//! `f32` (exact for coordinates that already are), and writes per-facet unit normals.
//!
//! Cost: O(#triangles) expected (one hash lookup per corner).

use super::binary::Cursor;
use super::text::{check_utf8, Lexer};
use crate::error::{Error, Result};
use crate::math::{tri_normal, Point};
use crate::mesh::Surface;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// Read an STL surface (ASCII or binary).
pub fn read(path: &Path) -> Result<Surface> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Whether `bytes` are a binary STL (size matches the triangle count at byte 80).
pub fn is_binary(bytes: &[u8]) -> bool {
    if bytes.len() < 84 {
        return false;
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    bytes.len() as u64 == 84 + 50 * n
}

/// Parse STL bytes (ASCII or binary); `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Surface> {
    if bytes.is_empty() {
        return Err(Error::parse(path, "byte 0", "empty file"));
    }
    if is_binary(bytes) {
        return parse_binary(path, bytes);
    }
    let start = bytes
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    if bytes[start..].starts_with(b"solid") {
        return parse_ascii(path, bytes);
    }
    let msg = if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        format!(
            "neither ASCII STL (does not start with \"solid\") nor binary STL (header announces \
             {n} triangles = {} bytes, file has {} bytes: truncated or not STL)",
            84 + 50 * n,
            bytes.len()
        )
    } else {
        format!(
            "neither ASCII STL (does not start with \"solid\") nor binary STL ({} bytes, \
             shorter than the 84-byte header)",
            bytes.len()
        )
    };
    Err(Error::parse(path, "byte 0", msg))
}

/// Welds corners with identical coordinates (`-0.0` ≡ `0.0`), in order of first appearance.
struct Welder {
    map: HashMap<[u64; 3], u32>,
    s: Surface,
}

impl Welder {
    fn new(tris: usize) -> Self {
        Welder {
            map: HashMap::with_capacity(tris / 2 + 1),
            s: Surface {
                positions: Vec::with_capacity(tris / 2 + 1),
                triangles: Vec::with_capacity(tris),
            },
        }
    }

    fn vertex(&mut self, p: Point) -> u32 {
        // `x + 0.0` turns -0.0 into +0.0 and leaves every other finite value unchanged.
        let key = [
            (p[0] + 0.0).to_bits(),
            (p[1] + 0.0).to_bits(),
            (p[2] + 0.0).to_bits(),
        ];
        let next = self.s.positions.len() as u32;
        let id = *self.map.entry(key).or_insert(next);
        if id == next {
            self.s.positions.push(p);
        }
        id
    }
}

fn parse_binary(path: &Path, bytes: &[u8]) -> Result<Surface> {
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let mut cur = Cursor::new(path, bytes, 84);
    cur.check_fits(n, 50, "triangles")?;
    let mut w = Welder::new(n);
    for t in 0..n {
        let rec = cur.take(50, "triangle")?;
        let mut ids = [0u32; 3];
        for k in 0..3 {
            let mut p = [0.0; 3];
            for c in 0..3 {
                let o = 12 + 12 * k + 4 * c;
                let v = f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]);
                if !v.is_finite() {
                    return Err(Error::parse(
                        path,
                        format!("triangle {t} (byte {})", 84 + 50 * t + o),
                        format!("non-finite coordinate {v}"),
                    ));
                }
                p[c] = v as f64;
            }
            ids[k] = w.vertex(p);
        }
        w.s.triangles.push(ids);
    }
    if n == 0 {
        return Err(Error::parse(path, "byte 80", "binary STL with 0 triangles"));
    }
    Ok(w.s)
}

fn parse_ascii(path: &Path, bytes: &[u8]) -> Result<Surface> {
    check_utf8(path, bytes)?;
    let mut lx = Lexer::new(path, bytes, None);
    // A facet takes well over 100 bytes of text.
    let mut w = Welder::new(bytes.len() / 128);
    let mut poly: Vec<u32> = Vec::new();
    let mut solids = 0usize;
    while let Some(tok) = lx.next() {
        if tok != b"solid" {
            return Err(lx.err(format!(
                "expected \"solid\", found {:?}",
                String::from_utf8_lossy(tok)
            )));
        }
        solids += 1;
        lx.rest_of_line(); // the solid's name
        loop {
            let tok = lx.token("\"facet\" or \"endsolid\"")?;
            match tok {
                b"endsolid" => {
                    lx.rest_of_line();
                    break;
                }
                b"facet" => {}
                _ => {
                    return Err(lx.err(format!(
                        "expected \"facet\" or \"endsolid\", found {:?}",
                        String::from_utf8_lossy(tok)
                    )))
                }
            }
            lx.expect("normal")?;
            for _ in 0..3 {
                lx.f64("facet normal component")?;
            }
            lx.expect("outer")?;
            lx.expect("loop")?;
            poly.clear();
            loop {
                let tok = lx.token("\"vertex\" or \"endloop\"")?;
                match tok {
                    b"endloop" => break,
                    b"vertex" => {
                        let mut p = [0.0; 3];
                        for c in &mut p {
                            *c = lx.f64("vertex coordinate")?;
                        }
                        poly.push(w.vertex(p));
                    }
                    _ => {
                        return Err(lx.err(format!(
                            "expected \"vertex\" or \"endloop\", found {:?}",
                            String::from_utf8_lossy(tok)
                        )))
                    }
                }
            }
            if poly.len() < 3 {
                return Err(lx.err(format!(
                    "facet with {} vertices (at least 3 needed)",
                    poly.len()
                )));
            }
            lx.expect("endfacet")?;
            for k in 1..poly.len() - 1 {
                w.s.triangles.push([poly[0], poly[k], poly[k + 1]]);
            }
        }
    }
    if solids == 0 || w.s.triangles.is_empty() {
        return Err(lx.err("no facets"));
    }
    Ok(w.s)
}

/// Write binary STL bytes to `w` (coordinates rounded to `f32`).
pub fn write_to(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    let n = u32::try_from(s.triangles.len())
        .map_err(|_| std::io::Error::other("too many triangles for binary STL"))?;
    let mut header = [b' '; 80];
    let tag = b"binary STL written by stardec";
    header[..tag.len()].copy_from_slice(tag);
    w.write_all(&header)?;
    w.write_all(&n.to_le_bytes())?;
    let mut rec = [0u8; 50];
    for t in &s.triangles {
        let p = |i: u32| {
            s.positions.get(i as usize).copied().ok_or_else(|| {
                std::io::Error::other(format!("triangle references missing vertex {i}"))
            })
        };
        let (a, b, c) = (p(t[0])?, p(t[1])?, p(t[2])?);
        for q in [a, b, c] {
            if q.iter().any(|&x| x.is_finite() && !(x as f32).is_finite()) {
                return Err(std::io::Error::other(format!(
                    "coordinate of {q:?} is beyond the f32 range of binary STL"
                )));
            }
        }
        let nrm = tri_normal(&a, &b, &c);
        let len = (nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]).sqrt();
        let nrm = if len > 0.0 {
            [nrm[0] / len, nrm[1] / len, nrm[2] / len]
        } else {
            [0.0; 3]
        };
        for (k, v) in [nrm, a, b, c].iter().enumerate() {
            for j in 0..3 {
                let o = 12 * k + 4 * j;
                rec[o..o + 4].copy_from_slice(&(v[j] as f32).to_le_bytes());
            }
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

/// Write a binary STL surface atomically.
pub fn write(path: &Path, s: &Surface) -> Result<()> {
    super::atomic::write_with(path, |w| write_to(w, s))
}
