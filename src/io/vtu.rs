//! VTK XML unstructured grids (`.vtu`): tet meshes with cell data.
//!
//! Reader: `VTKFile type="UnstructuredGrid"` with one or more `Piece`s (concatenated);
//! `DataArray`s in `format="ascii"`, `format="binary"` (base64, header `UInt32` or `UInt64`
//! per `header_type`, header and data encoded together or separately — both occur in the
//! wild) or `format="appended"` (`AppendedData` with `encoding="raw"` or `"base64"`), any
//! numeric type, either byte order, optionally compressed by `vtkZLibDataCompressor`
//! (inflated with `flate2`; LZ4/LZMA are refused with a clear message). This covers what
//! meshio writes by default (inline base64, zlib) and what ParaView writes (appended raw).
//! Cells of type 10 become tets, others are ignored; labels come from an integer
//! single-component `CellData` array (`label`, else `medit:ref`, `gmsh:physical`,
//! `cell_tags`, else the first). XML is parsed by `roxmltree`; raw appended bytes are cut out
//! before parsing so the XML part stays text.
//!
//! Writer: [`write_vtu`] with [`VtuOptions`]: ASCII (shortest round-trip floats) or base64
//! binary (`header_type="UInt64"`, optionally zlib-compressed), Float64 points, Int64
//! connectivity/offsets, UInt8 types, labels as Int32 `label`, plus [`CellData`] arrays.
//!
//! Cost: O(size); base64/zlib decoding is linear.

use super::binary::Scalar;
use super::text::Lexer;
use super::vtk::{assemble, check_cell_data, RawGrid, VTK_TETRA};
use super::{CellData, CellValues};
use crate::error::{Error, Result};
use crate::mesh::TetMesh;
use base64::Engine as _;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

/// How [`write_vtu`] encodes its arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum VtuEncoding {
    /// Human-readable numbers (large; for debugging and diffing).
    Ascii,
    /// Inline base64 (`format="binary"`), what ParaView and meshio read fastest.
    Base64,
}

/// Options of [`write_vtu`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct VtuOptions {
    pub encoding: VtuEncoding,
    /// zlib-compress the base64 arrays (ignored for ASCII).
    pub compress: bool,
}

impl Default for VtuOptions {
    fn default() -> Self {
        VtuOptions {
            encoding: VtuEncoding::Base64,
            compress: false,
        }
    }
}

/// Read a `.vtu` tet mesh.
pub fn read(path: &Path) -> Result<TetMesh> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn rfind(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).rposition(|w| w == needle)
}

/// Settings of the `VTKFile` element.
struct FileInfo {
    big: bool,
    header: Scalar,
    zlib: bool,
}

/// The appended data block (after its `_` marker) and its encoding.
struct Appended<'a> {
    data: &'a [u8],
    base64: bool,
}

/// Parse `.vtu` bytes; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<TetMesh> {
    if bytes.is_empty() {
        return Err(Error::parse(path, "byte 0", "empty file"));
    }
    // Cut out the appended block, which may be raw binary.
    let mut xml: std::borrow::Cow<[u8]> = bytes.into();
    let mut appended: Option<(usize, usize, bool)> = None;
    if let Some(a) = find(bytes, b"<AppendedData") {
        let gt = bytes[a..]
            .iter()
            .position(|&c| c == b'>')
            .map(|k| a + k)
            .ok_or_else(|| {
                Error::parse(path, format!("byte {a}"), "unterminated AppendedData tag")
            })?;
        let tag = String::from_utf8_lossy(&bytes[a..gt]);
        let base64 = !tag.contains("\"raw\"") && !tag.contains("'raw'");
        let us = bytes[gt..]
            .iter()
            .position(|&c| c == b'_')
            .map(|k| gt + k)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    format!("byte {gt}"),
                    "AppendedData without '_' marker",
                )
            })?;
        let end = rfind(&bytes[us..], b"</AppendedData>")
            .map(|k| us + k)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    format!("byte {us}"),
                    "AppendedData is not closed (truncated file?)",
                )
            })?;
        appended = Some((us + 1, end, base64));
        let mut x = bytes[..us + 1].to_vec();
        x.extend_from_slice(&bytes[end..]);
        xml = x.into();
    }
    let text = std::str::from_utf8(&xml).map_err(|e| {
        let at = e.valid_up_to();
        let line = 1 + xml[..at].iter().filter(|&&c| c == b'\n').count();
        Error::parse(
            path,
            format!("line {line} (byte {at})"),
            "not UTF-8 XML text",
        )
    })?;
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| {
        Error::parse(
            path,
            format!("line {}", e.pos().row),
            format!("bad XML: {e}"),
        )
    })?;
    let app = appended.map(|(a, b, base64)| Appended {
        data: &bytes[a..b],
        base64,
    });
    read_doc(path, &doc, app.as_ref())
}

fn line_of(doc: &roxmltree::Document, n: roxmltree::Node) -> String {
    format!("line {}", doc.text_pos_at(n.range().start).row)
}

fn read_doc(path: &Path, doc: &roxmltree::Document, app: Option<&Appended>) -> Result<TetMesh> {
    let root = doc.root_element();
    let at = |n: roxmltree::Node, msg: String| Error::parse(path, line_of(doc, n), msg);
    if root.tag_name().name() != "VTKFile" {
        return Err(at(
            root,
            format!(
                "root element is <{}>, not <VTKFile>",
                root.tag_name().name()
            ),
        ));
    }
    if root.attribute("type") != Some("UnstructuredGrid") {
        return Err(at(
            root,
            format!(
                "VTKFile type {:?}: only UnstructuredGrid holds a tet mesh",
                root.attribute("type").unwrap_or("")
            ),
        ));
    }
    let big = match root.attribute("byte_order") {
        None | Some("LittleEndian") => false,
        Some("BigEndian") => true,
        Some(o) => return Err(at(root, format!("unknown byte_order {o:?}"))),
    };
    let header = match root.attribute("header_type") {
        None | Some("UInt32") => Scalar::U32,
        Some("UInt64") => Scalar::U64,
        Some(h) => return Err(at(root, format!("unsupported header_type {h:?}"))),
    };
    let zlib = match root.attribute("compressor") {
        None | Some("") => false,
        Some("vtkZLibDataCompressor") => true,
        Some(c) => {
            return Err(at(
                root,
                format!("compressor {c:?} is not supported (only vtkZLibDataCompressor)"),
            ))
        }
    };
    let info = FileInfo { big, header, zlib };
    let grid = root
        .children()
        .find(|n| n.has_tag_name("UnstructuredGrid"))
        .ok_or_else(|| at(root, "no <UnstructuredGrid> element".into()))?;
    let mut g = RawGrid {
        offsets: vec![0],
        ..RawGrid::default()
    };
    let mut pieces = 0;
    let mut arrays: Vec<(String, Vec<i64>)> = Vec::new();
    let mut array_ok = true;
    for piece in grid.children().filter(|n| n.has_tag_name("Piece")) {
        pieces += 1;
        let count = |name: &str| -> Result<usize> {
            piece
                .attribute(name)
                .and_then(|v| v.trim().parse::<usize>().ok())
                .ok_or_else(|| at(piece, format!("Piece needs a non-negative {name}")))
        };
        let np = count("NumberOfPoints")?;
        let nc = count("NumberOfCells")?;
        let base = (g.points.len() / 3) as i64;
        let child = |name: &str| piece.children().find(|n| n.has_tag_name(name));
        let points = child("Points").ok_or_else(|| at(piece, "Piece without <Points>".into()))?;
        let pa = points
            .children()
            .find(|n| n.has_tag_name("DataArray"))
            .ok_or_else(|| at(points, "<Points> without a DataArray".into()))?;
        let ncomp = pa.attribute("NumberOfComponents").unwrap_or("1");
        if ncomp.trim() != "3" {
            return Err(at(
                pa,
                format!("points have {ncomp} components, 3 expected"),
            ));
        }
        let n3 = np
            .checked_mul(3)
            .ok_or_else(|| at(pa, "too many points".into()))?;
        g.points.extend(floats(path, doc, pa, &info, app, n3)?);
        let cells = child("Cells").ok_or_else(|| at(piece, "Piece without <Cells>".into()))?;
        let named = |name: &str| {
            cells
                .children()
                .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == Some(name))
                .ok_or_else(|| at(cells, format!("<Cells> without the {name:?} DataArray")))
        };
        let offsets = ints(path, doc, named("offsets")?, &info, app, nc)?;
        let types = ints(path, doc, named("types")?, &info, app, nc)?;
        let total = offsets.last().copied().unwrap_or(0);
        let total = usize::try_from(total)
            .map_err(|_| at(cells, format!("negative last offset {total}")))?;
        let conn = ints(path, doc, named("connectivity")?, &info, app, total)?;
        let conn_base = g.conn.len() as i64;
        for o in &offsets {
            g.offsets.push(o + conn_base);
        }
        g.conn
            .extend(conn.iter().map(|&v| if v >= 0 { v + base } else { v }));
        g.types.extend_from_slice(&types);
        // Integer one-component cell data.
        let mut names_here: Vec<String> = Vec::new();
        if let Some(cd) = child("CellData") {
            for da in cd.children().filter(|n| n.has_tag_name("DataArray")) {
                let ty = da.attribute("type").and_then(Scalar::from_vtk_xml);
                let comps = da.attribute("NumberOfComponents").unwrap_or("1").trim();
                let Some(ty) = ty else { continue };
                if ty.is_float() || comps != "1" {
                    continue;
                }
                let name = da.attribute("Name").unwrap_or("").to_string();
                let v = ints(path, doc, da, &info, app, nc)?;
                names_here.push(name.clone());
                if pieces == 1 {
                    arrays.push((name, v));
                } else if let Some(a) = arrays.iter_mut().find(|(n, _)| *n == name) {
                    a.1.extend(v);
                }
            }
        }
        if pieces > 1 && names_here.len() != arrays.len() {
            array_ok = false;
        }
    }
    if pieces == 0 {
        return Err(at(grid, "UnstructuredGrid without a <Piece>".into()));
    }
    if array_ok {
        g.int_arrays = arrays;
    }
    assemble(path, g)
}

fn data_array_type(path: &Path, doc: &roxmltree::Document, da: roxmltree::Node) -> Result<Scalar> {
    let t = da.attribute("type").unwrap_or("");
    Scalar::from_vtk_xml(t).ok_or_else(|| {
        Error::parse(
            path,
            line_of(doc, da),
            format!(
                "DataArray {:?}: unknown type {t:?}",
                da.attribute("Name").unwrap_or("")
            ),
        )
    })
}

fn floats(
    path: &Path,
    doc: &roxmltree::Document,
    da: roxmltree::Node,
    info: &FileInfo,
    app: Option<&Appended>,
    count: usize,
) -> Result<Vec<f64>> {
    let ty = data_array_type(path, doc, da)?;
    match array_bytes(path, doc, da, info, app, ty, count)? {
        Data::Bytes(b) => Ok(b
            .chunks_exact(ty.size())
            .map(|c| ty.get_f64(c, info.big))
            .collect()),
        Data::Text(text, line) => {
            let mut lx = Lexer::new(path, text.as_bytes(), None);
            lx.seek(0, line);
            let mut v = Vec::with_capacity(super::text::reserve_cap(count, text.len(), 2));
            for i in 0..count {
                let Some(t) = lx.next() else {
                    return Err(lx.eof(&format!("value {} of {count}", i + 1)));
                };
                v.push(lx.parse_f64(t, "coordinate")?);
            }
            if lx.next().is_some() {
                return Err(lx.err(format!("more than the {count} values expected")));
            }
            Ok(v)
        }
    }
}

fn ints(
    path: &Path,
    doc: &roxmltree::Document,
    da: roxmltree::Node,
    info: &FileInfo,
    app: Option<&Appended>,
    count: usize,
) -> Result<Vec<i64>> {
    let ty = data_array_type(path, doc, da)?;
    let name = da.attribute("Name").unwrap_or("").to_string();
    match array_bytes(path, doc, da, info, app, ty, count)? {
        Data::Bytes(b) => b
            .chunks_exact(ty.size())
            .enumerate()
            .map(|(i, c)| {
                ty.get_i64(c, info.big).ok_or_else(|| {
                    Error::parse(
                        path,
                        line_of(doc, da),
                        format!("DataArray {name:?} value {i} is not an integer"),
                    )
                })
            })
            .collect(),
        Data::Text(text, line) => {
            let mut lx = Lexer::new(path, text.as_bytes(), None);
            lx.seek(0, line);
            let mut v = Vec::with_capacity(super::text::reserve_cap(count, text.len(), 2));
            for i in 0..count {
                let Some(t) = lx.next() else {
                    return Err(lx.eof(&format!("{name:?} value {} of {count}", i + 1)));
                };
                v.push(if ty.is_float() {
                    let x = lx.parse_f64(t, &name)?;
                    super::binary::float_to_int(x)
                        .ok_or_else(|| lx.err(format!("{name:?}: {x} is not an integer")))?
                } else {
                    lx.parse_i64(t, &name)?
                });
            }
            if lx.next().is_some() {
                return Err(lx.err(format!("{name:?}: more than the {count} values expected")));
            }
            Ok(v)
        }
    }
}

enum Data<'a> {
    Bytes(Vec<u8>),
    /// ASCII text and its first line number.
    Text(&'a str, usize),
}

/// The decoded bytes (or ASCII text) of a DataArray holding `count` values of `ty`.
fn array_bytes<'a>(
    path: &Path,
    doc: &'a roxmltree::Document,
    da: roxmltree::Node<'a, 'a>,
    info: &FileInfo,
    app: Option<&Appended>,
    ty: Scalar,
    count: usize,
) -> Result<Data<'a>> {
    let name = da.attribute("Name").unwrap_or("");
    let err =
        |msg: String| Error::parse(path, line_of(doc, da), format!("DataArray {name:?}: {msg}"));
    let format = da.attribute("format").unwrap_or("ascii");
    let bytes = match format {
        "ascii" => {
            let text = da.text().unwrap_or("");
            let line = da
                .first_child()
                .map(|c| doc.text_pos_at(c.range().start).row as usize)
                .unwrap_or(1);
            return Ok(Data::Text(text, line));
        }
        "binary" => {
            let s: Vec<u8> = da
                .text()
                .unwrap_or("")
                .bytes()
                .filter(|c| !c.is_ascii_whitespace())
                .collect();
            decode_base64_array(&s, info).map_err(err)?.0
        }
        "appended" => {
            let app = app.ok_or_else(|| err("format=\"appended\" but no <AppendedData>".into()))?;
            let off: usize = da
                .attribute("offset")
                .and_then(|o| o.trim().parse().ok())
                .ok_or_else(|| err("appended DataArray needs an offset".into()))?;
            if app.base64 {
                let s: Vec<u8> = app
                    .data
                    .iter()
                    .copied()
                    .filter(|c| !c.is_ascii_whitespace())
                    .collect();
                let s = s
                    .get(off..)
                    .ok_or_else(|| err(format!("offset {off} beyond the appended data")))?;
                decode_base64_array(s, info).map_err(err)?.0
            } else {
                let s = app
                    .data
                    .get(off..)
                    .ok_or_else(|| err(format!("offset {off} beyond the appended data")))?;
                decode_raw_array(s, info).map_err(err)?
            }
        }
        f => return Err(err(format!("unknown format {f:?}"))),
    };
    let want = (count as u128) * (ty.size() as u128);
    if bytes.len() as u128 != want {
        return Err(err(format!(
            "holds {} bytes, {count} values of {} bytes expected",
            bytes.len(),
            ty.size()
        )));
    }
    Ok(Data::Bytes(bytes))
}

fn header_value(b: &[u8], info: &FileInfo) -> u64 {
    // The header is unsigned; get_f64 is exact below 2^53 and larger values fail later
    // length checks anyway.
    match info.header {
        Scalar::U32 => info.header.get_i64(b, info.big).unwrap_or(0) as u64,
        _ => {
            let a: [u8; 8] = b[..8].try_into().expect("8 header bytes");
            if info.big {
                u64::from_be_bytes(a)
            } else {
                u64::from_le_bytes(a)
            }
        }
    }
}

fn b64(s: &[u8]) -> std::result::Result<Vec<u8>, String> {
    base64::engine::general_purpose::STANDARD
        .decode(s)
        .map_err(|e| format!("bad base64 data: {e}"))
}

fn b64_chars(bytes: u64) -> u64 {
    bytes.div_ceil(3) * 4
}

/// Decode one base64 array starting at `s[0]` (whitespace removed). Returns the bytes and
/// the number of characters used.
fn decode_base64_array(s: &[u8], info: &FileInfo) -> std::result::Result<(Vec<u8>, usize), String> {
    let h = info.header.size() as u64;
    let hc = b64_chars(h) as usize;
    let slice = |a: u64, b: u64| -> std::result::Result<&[u8], String> {
        s.get(a as usize..b as usize).ok_or_else(|| {
            format!(
                "base64 data ends after {} characters, {b} needed (truncated?)",
                s.len()
            )
        })
    };
    let first = b64(slice(0, hc as u64)?)?;
    let v0 = header_value(&first, info);
    // Separate encoding iff the header's own base64 ends in padding (h is 4 or 8, never a
    // multiple of 3).
    // Every data byte takes more than one base64 character: a header value beyond the
    // characters present is a lie, refused before any size arithmetic can overflow.
    if v0 > s.len() as u64 {
        return Err(format!(
            "header announces {v0} (bytes or blocks) but only {} base64 characters follow",
            s.len()
        ));
    }
    if !info.zlib {
        let n = v0;
        if s[hc - 1] == b'=' {
            let dc = b64_chars(n);
            let data = b64(slice(hc as u64, hc as u64 + dc)?)?;
            Ok((data, hc + dc as usize))
        } else {
            let tc = b64_chars(h + n);
            let all = b64(slice(0, tc)?)?;
            let end = (h + n) as usize;
            if all.len() < end {
                return Err("base64 data shorter than its header says".into());
            }
            Ok((all[h as usize..end].to_vec(), tc as usize))
        }
    } else {
        let nb = v0;
        if nb > s.len() as u64 {
            return Err(format!(
                "header announces {nb} compressed blocks, more than the data holds"
            ));
        }
        let hb = (3 + nb) * h;
        let hbc = b64_chars(hb);
        let sep = hb % 3 == 0 || s.get(hbc as usize - 1) == Some(&b'=');
        let hdr = b64(slice(0, hbc)?)?;
        if (hdr.len() as u64) < hb {
            return Err("compression header is cut short".into());
        }
        let vals: Vec<u64> = hdr[..hb as usize]
            .chunks_exact(h as usize)
            .map(|c| header_value(c, info))
            .collect();
        let csum: u64 = vals[3..].iter().fold(0u64, |a, &b| a.saturating_add(b));
        if csum > s.len() as u64 {
            return Err(format!(
                "compressed block sizes add up to {csum} bytes but only {} base64 characters \
                 follow",
                s.len()
            ));
        }
        let (payload, used) = if sep {
            let dc = b64_chars(csum);
            (b64(slice(hbc, hbc + dc)?)?, hbc + dc)
        } else {
            let tc = b64_chars(hb + csum);
            let all = b64(slice(0, tc)?)?;
            (all[hb as usize..].to_vec(), tc)
        };
        Ok((inflate_blocks(&vals, &payload)?, used as usize))
    }
}

/// Decode one raw appended array starting at `s[0]`.
fn decode_raw_array(s: &[u8], info: &FileInfo) -> std::result::Result<Vec<u8>, String> {
    let h = info.header.size();
    let trunc = || "appended data truncated".to_string();
    let v0 = header_value(s.get(..h).ok_or_else(trunc)?, info);
    if v0 > s.len() as u64 {
        return Err(format!(
            "header announces {v0} (bytes or blocks) but only {} bytes follow",
            s.len()
        ));
    }
    if !info.zlib {
        let end = (h as u64).checked_add(v0).ok_or_else(trunc)?;
        return Ok(s.get(h..end as usize).ok_or_else(trunc)?.to_vec());
    }
    let hb = (3u64.saturating_add(v0)).saturating_mul(h as u64);
    let hdr = s
        .get(..usize::try_from(hb).map_err(|_| trunc())?)
        .ok_or_else(trunc)?;
    let vals: Vec<u64> = hdr.chunks_exact(h).map(|c| header_value(c, info)).collect();
    let csum: u64 = vals[3..].iter().fold(0u64, |a, &b| a.saturating_add(b));
    let payload = s
        .get(hb as usize..(hb.saturating_add(csum)) as usize)
        .ok_or_else(trunc)?;
    inflate_blocks(&vals, payload)
}

/// Inflate the zlib blocks described by the header `[nblocks, blocksize, lastsize, csizes..]`.
fn inflate_blocks(vals: &[u64], payload: &[u8]) -> std::result::Result<Vec<u8>, String> {
    let nb = vals[0] as usize;
    let bs = vals[1];
    let last = if vals[2] == 0 { bs } else { vals[2] };
    let mut out = Vec::with_capacity(payload.len().saturating_mul(4).min(1 << 28));
    let mut pos = 0usize;
    for k in 0..nb {
        let c = vals[3 + k] as usize;
        let block = payload
            .get(pos..pos.saturating_add(c))
            .ok_or("compressed block runs past the data (truncated?)")?;
        pos += c;
        let want = if k + 1 == nb { last } else { bs };
        let before = out.len();
        flate2::read::ZlibDecoder::new(block)
            .take(want.saturating_add(1))
            .read_to_end(&mut out)
            .map_err(|e| format!("zlib block {k}: {e}"))?;
        if (out.len() - before) as u64 != want {
            return Err(format!(
                "zlib block {k} inflates to {} bytes, header says {want}",
                out.len() - before
            ));
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------- writer

fn encode_base64(w: &mut dyn Write, raw: &[u8], compress: bool) -> std::io::Result<()> {
    let e = base64::engine::general_purpose::STANDARD;
    if !compress {
        let mut buf = (raw.len() as u64).to_le_bytes().to_vec();
        buf.extend_from_slice(raw);
        return w.write_all(e.encode(&buf).as_bytes());
    }
    const BS: usize = 1 << 15;
    let blocks: Vec<Vec<u8>> = raw
        .chunks(BS)
        .map(|c| {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(c)?;
            z.finish()
        })
        .collect::<std::io::Result<_>>()?;
    let last = if raw.is_empty() {
        0
    } else {
        raw.len() - (blocks.len() - 1) * BS
    };
    let mut hdr: Vec<u8> = Vec::new();
    for v in [blocks.len(), BS, last]
        .into_iter()
        .chain(blocks.iter().map(|b| b.len()))
    {
        hdr.extend_from_slice(&(v as u64).to_le_bytes());
    }
    w.write_all(e.encode(&hdr).as_bytes())?;
    w.write_all(e.encode(blocks.concat()).as_bytes())
}

enum Arr<'a> {
    F64(&'a [f64]),
    I64(Vec<i64>),
    I32(&'a [i32]),
    U8(Vec<u8>),
}

fn write_array(
    w: &mut dyn Write,
    name: &str,
    comps: usize,
    a: &Arr,
    opts: &VtuOptions,
) -> std::io::Result<()> {
    let ty = match a {
        Arr::F64(_) => "Float64",
        Arr::I64(_) => "Int64",
        Arr::I32(_) => "Int32",
        Arr::U8(_) => "UInt8",
    };
    let fmt = match opts.encoding {
        VtuEncoding::Ascii => "ascii",
        VtuEncoding::Base64 => "binary",
    };
    write!(w, "        <DataArray type=\"{ty}\" Name=\"{name}\"")?;
    if comps != 1 {
        write!(w, " NumberOfComponents=\"{comps}\"")?;
    }
    write!(w, " format=\"{fmt}\">\n          ")?;
    match opts.encoding {
        VtuEncoding::Ascii => {
            let mut col = 0;
            let mut sep = |w: &mut dyn Write| -> std::io::Result<()> {
                col += 1;
                if col % 12 == 0 {
                    w.write_all(b"\n          ")
                } else {
                    w.write_all(b" ")
                }
            };
            // Floats in Rust's shortest round-trip form, integers as they are.
            let items: Box<dyn Iterator<Item = String> + '_> = match a {
                Arr::F64(v) => Box::new(v.iter().map(|x| format!("{x:?}"))),
                Arr::I64(v) => Box::new(v.iter().map(i64::to_string)),
                Arr::I32(v) => Box::new(v.iter().map(i32::to_string)),
                Arr::U8(v) => Box::new(v.iter().map(u8::to_string)),
            };
            for x in items {
                w.write_all(x.as_bytes())?;
                sep(w)?;
            }
        }
        VtuEncoding::Base64 => {
            let raw: Vec<u8> = match a {
                Arr::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                Arr::I64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                Arr::I32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                Arr::U8(v) => v.clone(),
            };
            encode_base64(w, &raw, opts.compress)?;
        }
    }
    writeln!(w, "\n        </DataArray>")
}

/// Write `.vtu` XML to `w` (see [`write_vtu_with`]).
pub fn write_to(
    w: &mut dyn Write,
    m: &TetMesh,
    data: &[CellData],
    opts: &VtuOptions,
) -> std::io::Result<()> {
    let compressed = opts.compress && opts.encoding == VtuEncoding::Base64;
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    write!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\""
    )?;
    if compressed {
        write!(w, " compressor=\"vtkZLibDataCompressor\"")?;
    }
    writeln!(w, ">\n  <UnstructuredGrid>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        m.positions.len(),
        m.tets.len()
    )?;
    writeln!(w, "      <Points>")?;
    let flat: &[f64] = m.positions.as_flattened();
    write_array(w, "Points", 3, &Arr::F64(flat), opts)?;
    writeln!(w, "      </Points>\n      <Cells>")?;
    let conn: Vec<i64> = m.tets.iter().flatten().map(|&v| v as i64).collect();
    write_array(w, "connectivity", 1, &Arr::I64(conn), opts)?;
    let offs: Vec<i64> = (1..=m.tets.len() as i64).map(|i| 4 * i).collect();
    write_array(w, "offsets", 1, &Arr::I64(offs), opts)?;
    write_array(
        w,
        "types",
        1,
        &Arr::U8(vec![VTK_TETRA as u8; m.tets.len()]),
        opts,
    )?;
    writeln!(w, "      </Cells>")?;
    if m.labels.is_some() || !data.is_empty() {
        writeln!(w, "      <CellData>")?;
        if let Some(l) = &m.labels {
            write_array(w, "label", 1, &Arr::I32(l), opts)?;
        }
        for d in data {
            match &d.values {
                CellValues::I32(v) => write_array(w, &d.name, 1, &Arr::I32(v), opts)?,
                CellValues::F64(v) => write_array(w, &d.name, 1, &Arr::F64(v), opts)?,
            }
        }
        writeln!(w, "      </CellData>")?;
    }
    writeln!(w, "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>")
}

/// Write a `.vtu` tet mesh with its labels (as `label`) and the cell-data arrays `data`,
/// atomically, with default [`VtuOptions`] (base64, uncompressed).
pub fn write_vtu(path: &Path, m: &TetMesh, data: &[CellData]) -> Result<()> {
    write_vtu_with(path, m, data, &VtuOptions::default())
}

/// [`write_vtu`] with explicit options.
pub fn write_vtu_with(
    path: &Path,
    m: &TetMesh,
    data: &[CellData],
    opts: &VtuOptions,
) -> Result<()> {
    check_cell_data(path, m, data)?;
    for d in data {
        if d.name.contains(['<', '>', '&']) {
            return Err(Error::invalid(
                "cell data",
                format!("array name {:?} contains XML markup characters", d.name),
            )
            .with_path(path));
        }
    }
    super::atomic::write_with(path, |w| write_to(w, m, data, opts))
}
