//! Stanford PLY surfaces: ASCII, binary little-endian and binary big-endian.
//!
//! Reader: the header (`ply`, `format`, `comment`/`obj_info`, `element`, `property`,
//! `end_header`) is parsed in full; the `vertex` element's `x`, `y`, `z` properties may have
//! any numeric type, the `face` element's `vertex_indices` (or `vertex_index`) list any count
//! and index types; every other element and property — scalar or list — is skipped by its
//! declared layout. Polygons are fan-triangulated. Binary sizes are checked against the bytes
//! present before anything is allocated. Writer: binary little-endian, `double` coordinates
//! (bit-exact), `list uchar int vertex_indices` faces.
//!
//! Hand-written: the `ply-rs` crate writes malformed binary lists and does not bound its
//! allocations, and no other maintained crate reads PLY. Cost: O(size).

use super::binary::{float_to_int, Cursor, Scalar};
use super::text::{check_utf8, reserve_cap, Lexer};
use crate::error::{Error, Result};
use crate::mesh::Surface;
use std::io::Write;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Le,
    Be,
}

#[derive(Clone, Debug)]
enum Kind {
    Scalar(Scalar),
    List(Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Prop {
    name: String,
    kind: Kind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
    line: usize,
}

struct Header {
    enc: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body: usize,
    /// Line number of the first body line.
    body_line: usize,
}

/// Read a PLY surface.
pub fn read(path: &Path) -> Result<Surface> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut enc = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        line_no += 1;
        let loc = format!("line {line_no}");
        if pos >= bytes.len() {
            return Err(Error::parse(
                path,
                loc,
                if bytes.is_empty() {
                    "empty file"
                } else {
                    "file ends inside the header (no end_header)"
                },
            ));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&c| c == b'\n')
            .map(|k| pos + k)
            .unwrap_or(bytes.len());
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        let line = std::str::from_utf8(raw)
            .map_err(|_| Error::parse(path, &loc, "header line is not text"))?
            .trim_end_matches('\r');
        let mut it = line.split_ascii_whitespace();
        let kw = it.next().unwrap_or("");
        if line_no == 1 {
            if kw != "ply" {
                return Err(Error::parse(
                    path,
                    loc,
                    "missing PLY header: the file does not start with \"ply\"",
                ));
            }
            continue;
        }
        match kw {
            "format" => {
                let f = it.next().unwrap_or("");
                enc = Some(match f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Le,
                    "binary_big_endian" => Encoding::Be,
                    _ => return Err(Error::parse(path, loc, format!("unknown PLY format {f:?}"))),
                });
            }
            "comment" | "obj_info" | "" => {}
            "element" => {
                let name = it.next().unwrap_or("").to_string();
                let count = it
                    .next()
                    .and_then(|c| c.parse::<usize>().ok())
                    .ok_or_else(|| {
                        Error::parse(path, &loc, "element needs a name and a non-negative count")
                    })?;
                elements.push(Element {
                    name,
                    count,
                    props: Vec::new(),
                    line: line_no,
                });
            }
            "property" => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| Error::parse(path, &loc, "property before any element"))?;
                let ty = |name: Option<&str>| -> Result<Scalar> {
                    let name = name.unwrap_or("");
                    Scalar::from_ply(name).ok_or_else(|| {
                        Error::parse(path, &loc, format!("unknown property type {name:?}"))
                    })
                };
                let t = it.next();
                let kind = if t == Some("list") {
                    let c = ty(it.next())?;
                    if c.is_float() {
                        return Err(Error::parse(path, &loc, "list count type must be integer"));
                    }
                    Kind::List(c, ty(it.next())?)
                } else {
                    Kind::Scalar(ty(t)?)
                };
                let name = it
                    .next()
                    .ok_or_else(|| Error::parse(path, &loc, "property without a name"))?;
                el.props.push(Prop {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => break,
            _ => {
                return Err(Error::parse(
                    path,
                    loc,
                    format!("unknown header keyword {kw:?}"),
                ))
            }
        }
    }
    let enc = enc.ok_or_else(|| Error::parse(path, "line 2", "header has no format line"))?;
    Ok(Header {
        enc,
        elements,
        body: pos,
        body_line: line_no + 1,
    })
}

/// Parse PLY bytes; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Surface> {
    let h = parse_header(path, bytes)?;
    let vi = h
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| Error::parse(path, "header", "no vertex element"))?;
    let fi = h
        .elements
        .iter()
        .position(|e| e.name == "face")
        .ok_or_else(|| Error::parse(path, "header", "no face element"))?;
    let ve = &h.elements[vi];
    let nv = ve.count;
    if nv >= u32::MAX as usize {
        return Err(Error::parse(
            path,
            format!("line {}", ve.line),
            format!("vertex count {nv} too large"),
        ));
    }
    let mut xyz = [usize::MAX; 3];
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        xyz[k] = ve
            .props
            .iter()
            .position(|p| p.name == *name)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    format!("line {}", ve.line),
                    format!("vertex element has no {name} property"),
                )
            })?;
        if matches!(ve.props[xyz[k]].kind, Kind::List(..)) {
            return Err(Error::parse(
                path,
                format!("line {}", ve.line),
                format!("vertex property {name} is a list"),
            ));
        }
    }
    let fe = &h.elements[fi];
    let list = fe
        .props
        .iter()
        .position(|p| {
            (p.name == "vertex_indices" || p.name == "vertex_index")
                && matches!(p.kind, Kind::List(..))
        })
        .ok_or_else(|| {
            Error::parse(
                path,
                format!("line {}", fe.line),
                "face element has no vertex_indices list",
            )
        })?;
    let mut s = Surface::default();
    match h.enc {
        Encoding::Ascii => {
            check_utf8(path, bytes)?;
            let mut lx = Lexer::new(path, bytes, None);
            lx.seek(h.body, h.body_line);
            read_ascii(&mut lx, &h, vi, fi, xyz, list, &mut s)?;
        }
        Encoding::Le | Encoding::Be => {
            let mut cur = Cursor::new(path, bytes, h.body);
            read_binary(
                &mut cur,
                &h,
                vi,
                fi,
                xyz,
                list,
                h.enc == Encoding::Be,
                &mut s,
            )?;
        }
    }
    if s.triangles.is_empty() {
        return Err(Error::parse(path, "header", "no faces"));
    }
    Ok(s)
}

fn read_ascii(
    lx: &mut Lexer,
    h: &Header,
    vi: usize,
    fi: usize,
    xyz: [usize; 3],
    list: usize,
    s: &mut Surface,
) -> Result<()> {
    let nv = h.elements[vi].count;
    let mut poly: Vec<u32> = Vec::new();
    for (ei, el) in h.elements.iter().enumerate() {
        let what = |i: usize| format!("{} {i} of {}", el.name, el.count);
        if el.props.is_empty() {
            // Records without properties take no bytes: nothing to read, whatever the count
            // (looping over a header count of 10^15 would never end).
            continue;
        }
        if ei == vi {
            s.positions
                .reserve(reserve_cap(el.count, lx.remaining(), 6));
        } else if ei == fi {
            s.triangles
                .reserve(reserve_cap(el.count, lx.remaining(), 8));
        }
        for i in 0..el.count {
            let mut p = [0.0; 3];
            for (pi, prop) in el.props.iter().enumerate() {
                match prop.kind {
                    Kind::Scalar(_) => {
                        let Some(t) = lx.next() else {
                            return Err(lx.eof(&what(i)));
                        };
                        if ei == vi {
                            if let Some(k) = xyz.iter().position(|&x| x == pi) {
                                p[k] = lx.parse_f64(t, "vertex coordinate")?;
                            }
                        }
                    }
                    Kind::List(_, item) => {
                        let Some(t) = lx.next() else {
                            return Err(lx.eof(&what(i)));
                        };
                        let k = lx.parse_count(t, "list length")?;
                        let is_faces = ei == fi && pi == list;
                        if is_faces {
                            if k < 3 {
                                return Err(lx.err(format!(
                                    "face {i} has {k} vertices (at least 3 needed)"
                                )));
                            }
                            poly.clear();
                        }
                        for _ in 0..k {
                            let Some(t) = lx.next() else {
                                return Err(lx.eof(&what(i)));
                            };
                            if is_faces {
                                let v = if item.is_float() {
                                    float_to_int(lx.parse_f64(t, "face vertex index")?)
                                        .ok_or_else(|| lx.err("face vertex index not integer"))?
                                } else {
                                    lx.parse_i64(t, "face vertex index")?
                                };
                                let id = super::text::index(v, 0, nv).ok_or_else(|| {
                                    lx.err(format!(
                                        "face {i}: vertex index {v} out of range (0..{nv})"
                                    ))
                                })?;
                                poly.push(id);
                            }
                        }
                        if is_faces {
                            for j in 1..k - 1 {
                                s.triangles.push([poly[0], poly[j], poly[j + 1]]);
                            }
                        }
                    }
                }
            }
            if ei == vi {
                s.positions.push(p);
            }
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn read_binary(
    cur: &mut Cursor,
    h: &Header,
    vi: usize,
    fi: usize,
    xyz: [usize; 3],
    list: usize,
    big: bool,
    s: &mut Surface,
) -> Result<()> {
    let nv = h.elements[vi].count;
    let mut poly: Vec<u32> = Vec::new();
    for (ei, el) in h.elements.iter().enumerate() {
        // Smallest possible record: scalars plus empty lists.
        let min: usize = el
            .props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(t) => t.size(),
                Kind::List(c, _) => c.size(),
            })
            .sum();
        cur.check_fits(el.count, min, &format!("{} records", el.name))?;
        let fixed = el.props.iter().all(|p| matches!(p.kind, Kind::Scalar(_)));
        if ei != vi && ei != fi && fixed {
            cur.take(el.count * min, &el.name)?;
            continue;
        }
        if ei == vi {
            s.positions.reserve(el.count);
        } else if ei == fi {
            s.triangles.reserve(el.count);
        }
        for i in 0..el.count {
            let mut p = [0.0; 3];
            let rec_at = cur.pos;
            for (pi, prop) in el.props.iter().enumerate() {
                match prop.kind {
                    Kind::Scalar(t) => {
                        if ei == vi {
                            if let Some(k) = xyz.iter().position(|&x| x == pi) {
                                let at = cur.pos;
                                p[k] = cur.f64(t, big, "vertex coordinate")?;
                                if !p[k].is_finite() {
                                    return Err(Error::parse(
                                        cur.path,
                                        format!("vertex {i} (byte {at})"),
                                        format!("non-finite coordinate {}", p[k]),
                                    ));
                                }
                                continue;
                            }
                        }
                        cur.take(t.size(), &prop.name)?;
                    }
                    Kind::List(c, item) => {
                        let at = cur.pos;
                        let k = cur.i64(c, big, "list length")?;
                        if k < 0 {
                            return Err(Error::parse(
                                cur.path,
                                format!("{} {i} (byte {at})", el.name),
                                format!("negative list length {k}"),
                            ));
                        }
                        let k = k as usize;
                        cur.check_fits(k, item.size(), "list items")?;
                        if ei == fi && pi == list {
                            if k < 3 {
                                return Err(Error::parse(
                                    cur.path,
                                    format!("face {i} (byte {rec_at})"),
                                    format!("face with {k} vertices (at least 3 needed)"),
                                ));
                            }
                            poly.clear();
                            for _ in 0..k {
                                let at = cur.pos;
                                let v = cur.i64(item, big, "face vertex index")?;
                                let id = super::text::index(v, 0, nv).ok_or_else(|| {
                                    Error::parse(
                                        cur.path,
                                        format!("face {i} (byte {at})"),
                                        format!("vertex index {v} out of range (0..{nv})"),
                                    )
                                })?;
                                poly.push(id);
                            }
                            for j in 1..k - 1 {
                                s.triangles.push([poly[0], poly[j], poly[j + 1]]);
                            }
                        } else {
                            cur.take(k * item.size(), &prop.name)?;
                        }
                    }
                }
            }
            if ei == vi {
                s.positions.push(p);
            }
        }
    }
    Ok(())
}

/// Write binary little-endian PLY bytes to `w`.
pub fn write_to(w: &mut dyn Write, s: &Surface) -> std::io::Result<()> {
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment written by stardec\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        s.positions.len(),
        s.triangles.len()
    )?;
    let mut buf = Vec::with_capacity(24 * s.positions.len().min(1 << 16));
    for chunk in s.positions.chunks(1 << 16) {
        buf.clear();
        for p in chunk {
            for c in p {
                buf.extend_from_slice(&c.to_le_bytes());
            }
        }
        w.write_all(&buf)?;
    }
    for chunk in s.triangles.chunks(1 << 16) {
        buf.clear();
        for t in chunk {
            buf.push(3);
            for &v in t {
                let v = i32::try_from(v)
                    .map_err(|_| std::io::Error::other("vertex id beyond PLY int range"))?;
                buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Write a binary little-endian PLY surface atomically.
pub fn write(path: &Path, s: &Surface) -> Result<()> {
    super::atomic::write_with(path, |w| write_to(w, s))
}
