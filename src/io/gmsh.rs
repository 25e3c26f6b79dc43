//! Gmsh `.msh` tet meshes, versions 2.2 and 4.1, ASCII and binary (either byte order).
//!
//! Reader: nodes carry arbitrary positive tags, mapped to 0-based ids in file order; element
//! type 4 (4-node tetrahedron) is read, every other element type is ignored; unknown
//! sections (`$PhysicalNames`, `$NodeData`, ...) are skipped up to their `$End` line.
//! Labels: 2.2 — the first element tag (the physical entity) when elements carry tags;
//! 4.1 — the first physical tag of the element block's volume entity (from `$Entities`), or
//! the entity tag when that volume has no physical tag.
//!
//! Binary files (file type 1): the byte order is the one in which the integer written after
//! the format line reads 1 (Gmsh writes native order; both orders are read). Layouts as
//! written by Gmsh and meshio: 2.2 — `$Nodes` count line, then `int tag, 3 double` per
//! node; `$Elements` count line, then blocks `int type, int count, int ntags` followed by
//! `count` records of `int number, ntags int tags, node ints`. 4.1 — every count and tag is a
//! `size_t` of the header's data size (8 or 4 bytes), entity dims/tags/types and physical
//! tags are `int`, coordinates `double` (with `u, v, w` after them for parametric nodes).
//! Non-tet element blocks are skipped by their node count from Gmsh's element-type table
//! (an unknown type is an error: its records cannot be skipped). Other sections are skipped
//! up to their `$End` line. Errors in binary data name the byte offset.
//!
//! Writer: version 2.2 ASCII, tags `label label` (physical, elementary; 0
//! without labels), shortest round-trip floats.
//!
//! Cost: O(size) plus a hash map from node tag to id when tags are sparse.

use super::text::{check_utf8, reserve_cap, Lexer};
use crate::error::Result;
use crate::mesh::TetMesh;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// Read a Gmsh tet mesh.
pub fn read(path: &Path) -> Result<TetMesh> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Node tag → 0-based id.
#[derive(Default)]
struct NodeIds {
    dense: Vec<u32>,
    sparse: HashMap<u64, u32>,
}

impl NodeIds {
    fn insert(&mut self, tag: u64, id: u32) -> bool {
        // Dense while the table stays within a few times the node count (a lone node tagged
        // 2^26 must not allocate 256 MB); sparse tags go to the hash map.
        if tag < (1 << 16) || (tag as usize) < 4 * (id as usize + 1024) {
            let t = tag as usize;
            if self.dense.len() <= t {
                self.dense.resize(t + 1, u32::MAX);
            }
            if self.dense[t] != u32::MAX || self.sparse.contains_key(&tag) {
                return false;
            }
            self.dense[t] = id;
            true
        } else {
            if (tag as usize) < self.dense.len() && self.dense[tag as usize] != u32::MAX {
                return false;
            }
            self.sparse.insert(tag, id).is_none()
        }
    }

    #[inline]
    fn get(&self, tag: i64) -> Option<u32> {
        if tag < 0 {
            return None;
        }
        match self.dense.get(tag as usize) {
            Some(&id) if id != u32::MAX => Some(id),
            _ => self.sparse.get(&(tag as u64)).copied(),
        }
    }
}

/// Parse Gmsh text; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<TetMesh> {
    let mut lx = Lexer::new(path, bytes, None);
    // The format line decides ASCII vs binary; check UTF-8 only for ASCII files.
    let Some(first) = lx.next() else {
        return Err(lx.err("empty file"));
    };
    if first != b"$MeshFormat" {
        return Err(lx.err(format!(
            "missing Gmsh header: expected $MeshFormat, found {:?}",
            String::from_utf8_lossy(first)
        )));
    }
    let ver = lx.token("format version")?;
    let ver = String::from_utf8_lossy(ver).into_owned();
    let ftype = lx.i64("file type")?;
    let dsize = lx.i64("data size")?;
    let v4 = match ver.as_str() {
        "2.2" | "2.1" | "2" | "2.0" => false,
        "4.1" => true,
        _ => {
            return Err(lx.err(format!(
                "unsupported Gmsh version {ver} (2.2 and 4.1 are read)"
            )))
        }
    };
    match ftype {
        0 => {}
        1 => return bin::parse(path, bytes, lx.pos(), v4, dsize),
        _ => return Err(lx.err(format!("file type {ftype} (0 = ASCII, 1 = binary)"))),
    }
    check_utf8(path, bytes)?;
    lx.expect("$EndMeshFormat")?;
    let mut m = TetMesh::default();
    let mut ids = NodeIds::default();
    let mut labels: Vec<i32> = Vec::new();
    let mut any_label = false;
    let mut have_nodes = false;
    let mut have_elements = false;
    // 4.1: volume entity tag -> label.
    let mut volume_label: HashMap<i64, i32> = HashMap::new();
    while let Some(tok) = lx.next() {
        match tok {
            b"$Nodes" => {
                if have_nodes {
                    return Err(lx.err("second $Nodes section"));
                }
                have_nodes = true;
                if v4 {
                    nodes_v4(&mut lx, &mut m, &mut ids)?;
                } else {
                    nodes_v2(&mut lx, &mut m, &mut ids)?;
                }
                lx.expect("$EndNodes")?;
            }
            b"$Elements" => {
                if !have_nodes {
                    return Err(lx.err("$Elements before $Nodes"));
                }
                have_elements = true;
                if v4 {
                    elements_v4(&mut lx, &mut m, &ids, &volume_label, &mut labels)?;
                    any_label = true;
                } else {
                    any_label |= elements_v2(&mut lx, &mut m, &ids, &mut labels)?;
                }
                lx.expect("$EndElements")?;
            }
            b"$Entities" if v4 => {
                entities_v4(&mut lx, &mut volume_label)?;
                lx.expect("$EndEntities")?;
            }
            t if t.starts_with(b"$") && !t.starts_with(b"$End") => {
                let mut end = b"$End".to_vec();
                end.extend_from_slice(&t[1..]);
                let start = lx.line();
                loop {
                    match lx.next() {
                        Some(x) if x == end.as_slice() => break,
                        Some(_) => {}
                        None => {
                            return Err(lx.err_at(
                                start,
                                format!(
                                    "section {} is not closed by {} (truncated file?)",
                                    String::from_utf8_lossy(t),
                                    String::from_utf8_lossy(&end)
                                ),
                            ))
                        }
                    }
                }
            }
            t => {
                return Err(lx.err(format!(
                    "expected a $Section, found {:?}",
                    String::from_utf8_lossy(t)
                )))
            }
        }
    }
    if !have_elements || m.tets.is_empty() {
        return Err(lx.err("no tetrahedra (element type 4) in the file"));
    }
    m.labels = any_label.then_some(labels);
    Ok(m)
}

/// Append node `tag` at `p`; the error message says why it cannot be.
fn add_node(
    m: &mut TetMesh,
    ids: &mut NodeIds,
    tag: i64,
    p: [f64; 3],
) -> std::result::Result<(), String> {
    if tag <= 0 {
        return Err(format!("node tag {tag} (tags must be positive)"));
    }
    let id = m.positions.len();
    if id >= u32::MAX as usize - 1 {
        return Err("too many nodes".into());
    }
    if !ids.insert(tag as u64, id as u32) {
        return Err(format!("node tag {tag} appears twice"));
    }
    m.positions.push(p);
    Ok(())
}

fn push_node(lx: &Lexer, m: &mut TetMesh, ids: &mut NodeIds, tag: i64, p: [f64; 3]) -> Result<()> {
    add_node(m, ids, tag, p).map_err(|e| lx.err(e))
}

fn xyz(lx: &mut Lexer, i: usize, n: usize) -> Result<[f64; 3]> {
    let mut p = [0.0; 3];
    for c in &mut p {
        let Some(t) = lx.next() else {
            return Err(lx.eof(&format!("coordinates of node {} of {n}", i + 1)));
        };
        *c = lx.parse_f64(t, "node coordinate")?;
    }
    Ok(p)
}

fn nodes_v2(lx: &mut Lexer, m: &mut TetMesh, ids: &mut NodeIds) -> Result<()> {
    let n = lx.count("node count")?;
    m.positions.reserve(reserve_cap(n, lx.remaining(), 8));
    for i in 0..n {
        let Some(t) = lx.next() else {
            return Err(lx.eof(&format!("node {} of {n}", i + 1)));
        };
        let tag = lx.parse_i64(t, "node tag")?;
        let line = lx.line();
        let p = xyz(lx, i, n)?;
        if lx.line() != line {
            return Err(lx.err_at(line, "node line needs a tag and 3 coordinates"));
        }
        push_node(lx, m, ids, tag, p)?;
    }
    Ok(())
}

fn nodes_v4(lx: &mut Lexer, m: &mut TetMesh, ids: &mut NodeIds) -> Result<()> {
    let blocks = lx.count("entity block count")?;
    let n = lx.count("node count")?;
    let _min = lx.i64("min node tag")?;
    let _max = lx.i64("max node tag")?;
    m.positions.reserve(reserve_cap(n, lx.remaining(), 8));
    let mut tags: Vec<i64> = Vec::new();
    let mut seen = 0usize;
    for _ in 0..blocks {
        let _dim = lx.i64("entity dimension")?;
        let _tag = lx.i64("entity tag")?;
        let parametric = lx.i64("parametric flag")?;
        let k = lx.count("nodes in block")?;
        if k > n - seen.min(n) {
            return Err(lx.err(format!(
                "node blocks hold more than the {n} nodes announced"
            )));
        }
        tags.clear();
        tags.reserve(reserve_cap(k, lx.remaining(), 2));
        for _ in 0..k {
            tags.push(lx.i64("node tag")?);
        }
        for (j, &tag) in tags.iter().enumerate() {
            let p = xyz(lx, seen + j, n)?;
            if parametric != 0 {
                // u, v, w as far as the entity dimension goes: skip to the end of the line.
                while lx.next_in_line().is_some() {}
            }
            push_node(lx, m, ids, tag, p)?;
        }
        seen += k;
    }
    if seen != n {
        return Err(lx.err(format!("node blocks hold {seen} nodes, header says {n}")));
    }
    Ok(())
}

fn entities_v4(lx: &mut Lexer, volume_label: &mut HashMap<i64, i32>) -> Result<()> {
    let np = lx.count("point entity count")?;
    let nc = lx.count("curve entity count")?;
    let ns = lx.count("surface entity count")?;
    let nv = lx.count("volume entity count")?;
    for _ in 0..np {
        lx.i64("point tag")?;
        for _ in 0..3 {
            lx.f64("point coordinate")?;
        }
        let k = lx.count("physical tag count")?;
        for _ in 0..k {
            lx.i64("physical tag")?;
        }
    }
    for dim in 1..=3 {
        let count = [nc, ns, nv][dim - 1];
        for _ in 0..count {
            let tag = lx.i64("entity tag")?;
            for _ in 0..6 {
                lx.f64("bounding box")?;
            }
            let k = lx.count("physical tag count")?;
            let mut first = None;
            for _ in 0..k {
                let p = lx.i32("physical tag")?;
                first.get_or_insert(p);
            }
            let b = lx.count("bounding entity count")?;
            for _ in 0..b {
                lx.i64("bounding entity tag")?;
            }
            if dim == 3 {
                let l = match first {
                    Some(p) => p,
                    None => i32::try_from(tag)
                        .map_err(|_| lx.err(format!("volume tag {tag} out of label range")))?,
                };
                volume_label.insert(tag, l);
            }
        }
    }
    Ok(())
}

fn tet_nodes(lx: &mut Lexer, ids: &NodeIds) -> Result<[u32; 4]> {
    let mut t = [0u32; 4];
    for c in &mut t {
        let tok = lx.token_in_line("tet node tag")?;
        let tag = lx.parse_i64(tok, "tet node tag")?;
        *c = ids.get(tag).ok_or_else(|| {
            lx.err(format!(
                "tet references node tag {tag}, which is not defined"
            ))
        })?;
    }
    Ok(t)
}

/// Returns whether the elements carry tags (labels).
fn elements_v2(
    lx: &mut Lexer,
    m: &mut TetMesh,
    ids: &NodeIds,
    labels: &mut Vec<i32>,
) -> Result<bool> {
    let n = lx.count("element count")?;
    m.tets.reserve(reserve_cap(n, lx.remaining(), 14));
    let mut tagged = true;
    for i in 0..n {
        let Some(t) = lx.next() else {
            return Err(lx.eof(&format!("element {} of {n}", i + 1)));
        };
        lx.parse_i64(t, "element number")?;
        let ty = lx.token_in_line("element type")?;
        let ty = lx.parse_i64(ty, "element type")?;
        if ty != 4 {
            lx.skip_line();
            continue;
        }
        let nt = lx.token_in_line("number of tags")?;
        let nt = lx.parse_count(nt, "number of tags")?;
        let mut label = None;
        for _ in 0..nt {
            let tok = lx.token_in_line("element tag")?;
            let v = lx.parse_i32(tok, "element tag")?;
            label.get_or_insert(v);
        }
        tagged &= label.is_some();
        m.tets.push(tet_nodes(lx, ids)?);
        labels.push(label.unwrap_or(0));
        if !lx.at_eol() {
            return Err(lx.err("a tetrahedron (type 4) has exactly 4 nodes"));
        }
    }
    Ok(tagged)
}

fn elements_v4(
    lx: &mut Lexer,
    m: &mut TetMesh,
    ids: &NodeIds,
    volume_label: &HashMap<i64, i32>,
    labels: &mut Vec<i32>,
) -> Result<()> {
    let blocks = lx.count("entity block count")?;
    let n = lx.count("element count")?;
    let _min = lx.i64("min element tag")?;
    let _max = lx.i64("max element tag")?;
    m.tets.reserve(reserve_cap(n, lx.remaining(), 10));
    for _ in 0..blocks {
        let dim = lx.i64("entity dimension")?;
        let etag = lx.i64("entity tag")?;
        let ty = lx.i64("element type")?;
        let k = lx.count("elements in block")?;
        lx.skip_line();
        if ty != 4 {
            for _ in 0..k {
                if lx.at_end() {
                    return Err(lx.eof("element line"));
                }
                lx.skip_line();
            }
            continue;
        }
        let label = match volume_label.get(&etag) {
            Some(&l) if dim == 3 => l,
            _ => i32::try_from(etag).map_err(|_| lx.err("entity tag out of label range"))?,
        };
        for i in 0..k {
            let Some(t) = lx.next() else {
                return Err(lx.eof(&format!("element {} of block", i + 1)));
            };
            lx.parse_i64(t, "element tag")?;
            m.tets.push(tet_nodes(lx, ids)?);
            labels.push(label);
            if !lx.at_eol() {
                return Err(lx.err("a tetrahedron (type 4) has exactly 4 nodes"));
            }
        }
    }
    Ok(())
}

/// Write Gmsh 2.2 ASCII text to `w`.
pub fn write_to(w: &mut dyn Write, m: &TetMesh) -> std::io::Result<()> {
    writeln!(w, "$MeshFormat\n2.2 0 8\n$EndMeshFormat")?;
    writeln!(w, "$Nodes\n{}", m.positions.len())?;
    for (i, p) in m.positions.iter().enumerate() {
        writeln!(w, "{} {:?} {:?} {:?}", i + 1, p[0], p[1], p[2])?;
    }
    writeln!(w, "$EndNodes\n$Elements\n{}", m.tets.len())?;
    for (i, t) in m.tets.iter().enumerate() {
        let l = m.labels.as_ref().map_or(0, |l| l[i]);
        writeln!(
            w,
            "{} 4 2 {l} {l} {} {} {} {}",
            i + 1,
            t[0] + 1,
            t[1] + 1,
            t[2] + 1,
            t[3] + 1
        )?;
    }
    writeln!(w, "$EndElements")
}

/// Write a Gmsh 2.2 tet mesh atomically.
pub fn write(path: &Path, m: &TetMesh) -> Result<()> {
    super::check_labels(path, m)?;
    super::atomic::write_with(path, |w| write_to(w, m))
}

/// Node count of each Gmsh element type (Gmsh's `GmshDefines.h`; the count is in each type's
/// name, e.g. `MSH_TET_10`), needed to skip non-tet records in binary files. `None` for
/// unknown types and the variable-size polygons/polyhedra (34, 35, 67–70, 133–136).
pub fn nodes_of_element_type(ty: i64) -> Option<usize> {
    Some(match ty {
        1 => 2,
        2 => 3,
        3 | 4 => 4,
        5 => 8,
        6 => 6,
        7 => 5,
        8 => 3,
        9 => 6,
        10 => 9,
        11 => 10,
        12 => 27,
        13 => 18,
        14 => 14,
        15 => 1,
        16 => 8,
        17 => 20,
        18 => 15,
        19 => 13,
        20 => 9,
        21 => 10,
        22 => 12,
        23 | 24 => 15,
        25 => 21,
        26 => 4,
        27 => 5,
        28 => 6,
        29 => 20,
        30 => 35,
        31 => 56,
        32 => 22,
        33 => 28,
        36 => 16,
        37 => 25,
        38 => 36,
        39 => 12,
        40 => 16,
        41 => 20,
        42 => 28,
        43 => 36,
        44 => 45,
        45 => 55,
        46 => 66,
        47 => 49,
        48 => 64,
        49 => 81,
        50 => 100,
        51 => 121,
        52 => 18,
        53 => 21,
        54 => 24,
        55 => 27,
        56 => 30,
        57 => 24,
        58 => 28,
        59 => 32,
        60 => 36,
        61 => 40,
        62..=66 => (ty - 55) as usize,
        71 => 84,
        72 => 120,
        73 => 165,
        74 => 220,
        75 => 286,
        79 => 34,
        80 => 40,
        81 => 46,
        82 => 52,
        83 => 58,
        84..=89 => 1,
        90 => 40,
        91 => 75,
        92 => 64,
        93 => 125,
        94 => 216,
        95 => 343,
        96 => 512,
        97 => 729,
        98 => 1000,
        99 => 56,
        100 => 98,
        101 => 152,
        102 => 222,
        103 => 296,
        104 => 386,
        105 => 488,
        106 => 126,
        107 => 196,
        108 => 288,
        109 => 405,
        110 => 550,
        111 => 24,
        112 => 33,
        113 => 42,
        114 => 51,
        115 => 60,
        116 => 69,
        117 => 78,
        118 => 30,
        119 => 55,
        120 => 91,
        121 => 140,
        122 => 204,
        123 => 285,
        124 => 385,
        125 => 21,
        126 => 29,
        127 => 37,
        128 => 45,
        129 => 53,
        130 => 61,
        131 => 69,
        132 => 1,
        137 => 16,
        138 => 4,
        139 => 5,
        140 => 4,
        _ => return None,
    })
}

/// Binary `.msh` 2.2 and 4.1 (see the module doc).
mod bin {
    use super::{add_node, nodes_of_element_type, NodeIds};
    use crate::error::{Error, Result};
    use crate::io::binary::{Cursor, Scalar};
    use crate::mesh::TetMesh;
    use std::collections::HashMap;
    use std::path::Path;

    struct Bin<'a> {
        cur: Cursor<'a>,
        big: bool,
        /// Size of a `size_t` (4.1: the header's data size).
        size_t: usize,
    }

    impl<'a> Bin<'a> {
        fn err(&self, msg: impl Into<String>) -> Error {
            self.cur.err(msg)
        }

        fn err_at(&self, at: usize, msg: impl Into<String>) -> Error {
            Error::parse(self.cur.path, format!("byte {at}"), msg)
        }

        fn int(&mut self, what: &str) -> Result<i64> {
            self.cur.i64(Scalar::I32, self.big, what)
        }

        /// A `size_t` (4.1).
        fn size(&mut self, what: &str) -> Result<u64> {
            let b = self.cur.take(self.size_t, what)?;
            let v = if self.size_t == 8 {
                let a: [u8; 8] = b.try_into().expect("8 bytes taken");
                if self.big {
                    u64::from_be_bytes(a)
                } else {
                    u64::from_le_bytes(a)
                }
            } else {
                let a: [u8; 4] = b.try_into().expect("4 bytes taken");
                (if self.big {
                    u32::from_be_bytes(a)
                } else {
                    u32::from_le_bytes(a)
                }) as u64
            };
            Ok(v)
        }

        /// A `size_t` count that fits `usize`.
        fn count(&mut self, what: &str) -> Result<usize> {
            let at = self.cur.pos;
            let v = self.size(what)?;
            usize::try_from(v).map_err(|_| self.err_at(at, format!("{what}: {v} is too large")))
        }

        /// A `size_t` tag as i64 (tags beyond `i64::MAX` are refused).
        fn tag(&mut self, what: &str) -> Result<i64> {
            let at = self.cur.pos;
            let v = self.size(what)?;
            i64::try_from(v).map_err(|_| self.err_at(at, format!("{what}: {v} is too large")))
        }

        fn f64(&mut self, what: &str) -> Result<f64> {
            let at = self.cur.pos;
            let v = self.cur.f64(Scalar::F64, self.big, what)?;
            if !v.is_finite() {
                return Err(self.err_at(at, format!("{what}: non-finite number {v}")));
            }
            Ok(v)
        }

        fn xyz(&mut self, node: usize) -> Result<[f64; 3]> {
            let what = format!("coordinate of node {}", node + 1);
            Ok([self.f64(&what)?, self.f64(&what)?, self.f64(&what)?])
        }

        /// The next whitespace-delimited ASCII word (section name or count), or `None` at the
        /// end of the input.
        fn word(&mut self) -> Option<&'a [u8]> {
            let b = self.cur.b;
            let mut p = self.cur.pos;
            while p < b.len() && b[p].is_ascii_whitespace() {
                p += 1;
            }
            if p >= b.len() {
                self.cur.pos = p;
                return None;
            }
            let start = p;
            while p < b.len() && !b[p].is_ascii_whitespace() {
                p += 1;
            }
            self.cur.pos = p;
            Some(&b[start..p])
        }

        fn expect(&mut self, word: &str) -> Result<()> {
            let at = self.cur.pos;
            match self.word() {
                Some(w) if w == word.as_bytes() => Ok(()),
                Some(w) => Err(self.err_at(
                    at,
                    format!(
                        "expected {word}, found {:?}",
                        String::from_utf8_lossy(&w[..w.len().min(40)])
                    ),
                )),
                None => Err(self.err(format!(
                    "unexpected end of file: expected {word} (truncated file?)"
                ))),
            }
        }

        /// Consume the end of the current text line (spaces, `\r`, then exactly one `\n`):
        /// binary data starts right after it, and may itself start with whitespace bytes.
        fn end_line(&mut self, after: &str) -> Result<()> {
            let b = self.cur.b;
            while self.cur.pos < b.len() && matches!(b[self.cur.pos], b' ' | b'\t' | b'\r') {
                self.cur.pos += 1;
            }
            match b.get(self.cur.pos) {
                Some(b'\n') => {
                    self.cur.pos += 1;
                    Ok(())
                }
                Some(_) => Err(self.err(format!("expected a line end after {after}"))),
                None => Err(self.err(format!(
                    "unexpected end of file after {after} (truncated file?)"
                ))),
            }
        }

        /// An ASCII count on its own line (2.2 `$Nodes` / `$Elements`).
        fn count_line(&mut self, what: &str) -> Result<usize> {
            let at = self.cur.pos;
            let Some(w) = self.word() else {
                return Err(self.err(format!(
                    "unexpected end of file: expected {what} (truncated file?)"
                )));
            };
            let v = crate::io::text::parse_i64(w).ok_or_else(|| {
                self.err_at(
                    at,
                    format!(
                        "{what}: expected an integer, found {:?}",
                        String::from_utf8_lossy(&w[..w.len().min(40)])
                    ),
                )
            })?;
            let v = usize::try_from(v)
                .map_err(|_| self.err_at(at, format!("{what}: negative value {v}")))?;
            self.end_line(what)?;
            Ok(v)
        }

        /// Skip an unknown section up to its `$End...` word.
        fn skip_section(&mut self, name: &[u8], at: usize) -> Result<()> {
            let mut end = b"$End".to_vec();
            end.extend_from_slice(&name[1..]);
            let b = self.cur.b;
            let from = self.cur.pos;
            let found = b[from..]
                .windows(end.len())
                .position(|w| w == end.as_slice());
            match found {
                Some(k) => {
                    self.cur.pos = from + k + end.len();
                    Ok(())
                }
                None => Err(self.err_at(
                    at,
                    format!(
                        "section {} is not closed by {} (truncated file?)",
                        String::from_utf8_lossy(name),
                        String::from_utf8_lossy(&end)
                    ),
                )),
            }
        }
    }

    /// Parse a binary `.msh` whose format line has been read up to the data size (`pos`).
    pub(super) fn parse(
        path: &Path,
        bytes: &[u8],
        pos: usize,
        v4: bool,
        dsize: i64,
    ) -> Result<TetMesh> {
        let mut b = Bin {
            cur: Cursor::new(path, bytes, pos),
            big: false,
            size_t: 8,
        };
        if v4 {
            b.size_t = match dsize {
                8 => 8,
                4 => 4,
                _ => {
                    return Err(b.err(format!(
                        "data size {dsize}: a binary 4.1 file needs 4 or 8 (the size of size_t)"
                    )))
                }
            };
        } else if dsize != 8 {
            return Err(b.err(format!(
                "data size {dsize}: a binary 2.2 file needs 8 (the size of a double)"
            )));
        }
        b.end_line("the format line")?;
        let at = b.cur.pos;
        let one = b.cur.take(4, "endianness check integer")?;
        let one: [u8; 4] = one.try_into().expect("4 bytes taken");
        b.big = if u32::from_le_bytes(one) == 1 {
            false
        } else if u32::from_be_bytes(one) == 1 {
            true
        } else {
            return Err(b.err_at(
                at,
                format!(
                    "endianness check integer is {} (expected 1 in either byte order): \
                     corrupt binary header",
                    u32::from_le_bytes(one)
                ),
            ));
        };
        b.expect("$EndMeshFormat")?;

        let mut m = TetMesh::default();
        let mut ids = NodeIds::default();
        let mut labels: Vec<i32> = Vec::new();
        let mut any_label = false;
        let mut have_nodes = false;
        let mut have_elements = false;
        let mut volume_label: HashMap<i64, i32> = HashMap::new();
        loop {
            let at = b.cur.pos;
            let Some(tok) = b.word() else { break };
            match tok {
                b"$Nodes" => {
                    if have_nodes {
                        return Err(b.err_at(at, "second $Nodes section"));
                    }
                    have_nodes = true;
                    if v4 {
                        b.end_line("$Nodes")?;
                        nodes_v4(&mut b, &mut m, &mut ids)?;
                    } else {
                        nodes_v2(&mut b, &mut m, &mut ids)?;
                    }
                    b.expect("$EndNodes")?;
                }
                b"$Elements" => {
                    if !have_nodes {
                        return Err(b.err_at(at, "$Elements before $Nodes"));
                    }
                    if have_elements {
                        return Err(b.err_at(at, "second $Elements section"));
                    }
                    have_elements = true;
                    if v4 {
                        b.end_line("$Elements")?;
                        elements_v4(&mut b, &mut m, &ids, &volume_label, &mut labels)?;
                        any_label = true;
                    } else {
                        any_label = elements_v2(&mut b, &mut m, &ids, &mut labels)?;
                    }
                    b.expect("$EndElements")?;
                }
                b"$Entities" if v4 => {
                    b.end_line("$Entities")?;
                    entities_v4(&mut b, &mut volume_label)?;
                    b.expect("$EndEntities")?;
                }
                t if t.starts_with(b"$") && t.len() > 1 && !t.starts_with(b"$End") => {
                    b.skip_section(t, at)?;
                }
                t => {
                    return Err(b.err_at(
                        at,
                        format!(
                            "expected a $Section, found {:?}",
                            String::from_utf8_lossy(&t[..t.len().min(40)])
                        ),
                    ))
                }
            }
        }
        if !have_elements || m.tets.is_empty() {
            return Err(b.err("no tetrahedra (element type 4) in the binary file"));
        }
        m.labels = any_label.then_some(labels);
        Ok(m)
    }

    fn nodes_v2(b: &mut Bin, m: &mut TetMesh, ids: &mut NodeIds) -> Result<()> {
        let n = b.count_line("node count")?;
        b.cur.check_fits(n, 4 + 24, "nodes")?;
        m.positions.reserve(n);
        for i in 0..n {
            let at = b.cur.pos;
            let tag = b.int("node tag")?;
            let p = b.xyz(i)?;
            add_node(m, ids, tag, p).map_err(|e| b.err_at(at, e))?;
        }
        Ok(())
    }

    /// Returns whether every tet carries a tag (label).
    fn elements_v2(
        b: &mut Bin,
        m: &mut TetMesh,
        ids: &NodeIds,
        labels: &mut Vec<i32>,
    ) -> Result<bool> {
        let n = b.count_line("element count")?;
        // The smallest record is a 1-node element without tags: 2 ints.
        b.cur.check_fits(n, 8, "elements")?;
        let mut read = 0usize;
        let mut tagged = true;
        while read < n {
            let at = b.cur.pos;
            let ty = b.int("element type")?;
            let count = b.int("elements in block")?;
            let ntags = b.int("number of tags")?;
            let (Ok(count), Ok(ntags)) = (usize::try_from(count), usize::try_from(ntags)) else {
                return Err(b.err_at(
                    at,
                    format!("element block header with {count} elements and {ntags} tags"),
                ));
            };
            if count > n - read {
                return Err(b.err_at(
                    at,
                    format!(
                        "element block of {count} elements exceeds the {n} announced \
                         ({read} read)"
                    ),
                ));
            }
            let Some(nn) = nodes_of_element_type(ty) else {
                return Err(b.err_at(
                    at,
                    format!("unknown element type {ty}: its binary records cannot be skipped"),
                ));
            };
            let record = 4 * (1 + ntags as u128 + nn as u128);
            let Ok(record) = usize::try_from(record) else {
                return Err(b.err_at(at, format!("{ntags} tags per element")));
            };
            b.cur.check_fits(count, record, "element records")?;
            if ty != 4 {
                b.cur.pos += count * record;
                read += count;
                continue;
            }
            m.tets.reserve(count);
            labels.reserve(count);
            for _ in 0..count {
                b.int("element number")?;
                let mut label = None;
                for _ in 0..ntags {
                    let at = b.cur.pos;
                    let v = b.int("element tag")?;
                    label.get_or_insert(
                        i32::try_from(v).map_err(|_| b.err_at(at, "element tag out of range"))?,
                    );
                }
                tagged &= label.is_some();
                let mut t = [0u32; 4];
                for c in &mut t {
                    let at = b.cur.pos;
                    let tag = b.int("tet node tag")?;
                    *c = ids.get(tag).ok_or_else(|| {
                        b.err_at(
                            at,
                            format!("tet references node tag {tag}, which is not defined"),
                        )
                    })?;
                }
                m.tets.push(t);
                labels.push(label.unwrap_or(0));
            }
            read += count;
        }
        Ok(tagged)
    }

    fn entities_v4(b: &mut Bin, volume_label: &mut HashMap<i64, i32>) -> Result<()> {
        let counts = [
            b.count("point entity count")?,
            b.count("curve entity count")?,
            b.count("surface entity count")?,
            b.count("volume entity count")?,
        ];
        for (dim, &count) in counts.iter().enumerate() {
            // Smallest entity record: a point, int + 3 double + size_t.
            b.cur.check_fits(count, 4 + 24 + b.size_t, "entities")?;
            for _ in 0..count {
                let tag = b.int("entity tag")?;
                let nbox = if dim == 0 { 3 } else { 6 };
                for _ in 0..nbox {
                    b.cur.take(8, "entity bounding box")?;
                }
                let k = b.count("physical tag count")?;
                b.cur.check_fits(k, 4, "physical tags")?;
                let mut first = None;
                for _ in 0..k {
                    let at = b.cur.pos;
                    let p = b.int("physical tag")?;
                    first.get_or_insert(
                        i32::try_from(p).map_err(|_| b.err_at(at, "physical tag out of range"))?,
                    );
                }
                if dim > 0 {
                    let nb = b.count("bounding entity count")?;
                    b.cur.check_fits(nb, 4, "bounding entity tags")?;
                    b.cur.pos += 4 * nb;
                }
                if dim == 3 {
                    let l = match first {
                        Some(p) => p,
                        None => i32::try_from(tag)
                            .map_err(|_| b.err(format!("volume tag {tag} out of label range")))?,
                    };
                    volume_label.insert(tag, l);
                }
            }
        }
        Ok(())
    }

    fn nodes_v4(b: &mut Bin, m: &mut TetMesh, ids: &mut NodeIds) -> Result<()> {
        let blocks = b.count("entity block count")?;
        let n = b.count("node count")?;
        b.size("min node tag")?;
        b.size("max node tag")?;
        b.cur.check_fits(n, b.size_t + 24, "nodes")?;
        // Smallest block: 3 ints and a size_t.
        b.cur.check_fits(blocks, 12 + b.size_t, "node blocks")?;
        m.positions.reserve(n);
        let mut tags: Vec<i64> = Vec::new();
        let mut seen = 0usize;
        for _ in 0..blocks {
            let at = b.cur.pos;
            let dim = b.int("entity dimension")?;
            b.int("entity tag")?;
            let parametric = b.int("parametric flag")?;
            let k = b.count("nodes in block")?;
            if !(0..=3).contains(&dim) {
                return Err(b.err_at(at, format!("entity dimension {dim}")));
            }
            if k > n - seen {
                return Err(b.err_at(
                    at,
                    format!("node blocks hold more than the {n} nodes announced"),
                ));
            }
            let extra = if parametric != 0 { dim as usize } else { 0 };
            b.cur
                .check_fits(k, b.size_t + 8 * (3 + extra), "nodes in block")?;
            tags.clear();
            tags.reserve(k);
            for _ in 0..k {
                tags.push(b.tag("node tag")?);
            }
            for (j, &tag) in tags.iter().enumerate() {
                let at = b.cur.pos;
                let p = b.xyz(seen + j)?;
                for _ in 0..extra {
                    b.f64("parametric coordinate")?;
                }
                add_node(m, ids, tag, p).map_err(|e| b.err_at(at, e))?;
            }
            seen += k;
        }
        if seen != n {
            return Err(b.err(format!("node blocks hold {seen} nodes, header says {n}")));
        }
        Ok(())
    }

    fn elements_v4(
        b: &mut Bin,
        m: &mut TetMesh,
        ids: &NodeIds,
        volume_label: &HashMap<i64, i32>,
        labels: &mut Vec<i32>,
    ) -> Result<()> {
        let blocks = b.count("entity block count")?;
        let n = b.count("element count")?;
        b.size("min element tag")?;
        b.size("max element tag")?;
        b.cur.check_fits(blocks, 12 + b.size_t, "element blocks")?;
        // Smallest element record: a point, 2 size_t.
        b.cur.check_fits(n, 2 * b.size_t, "elements")?;
        let mut seen = 0usize;
        for _ in 0..blocks {
            let at = b.cur.pos;
            let dim = b.int("entity dimension")?;
            let etag = b.int("entity tag")?;
            let ty = b.int("element type")?;
            let k = b.count("elements in block")?;
            if k > n - seen {
                return Err(b.err_at(
                    at,
                    format!("element blocks hold more than the {n} elements announced"),
                ));
            }
            let Some(nn) = nodes_of_element_type(ty) else {
                return Err(b.err_at(
                    at,
                    format!("unknown element type {ty}: its binary records cannot be skipped"),
                ));
            };
            let record = b.size_t * (1 + nn);
            b.cur.check_fits(k, record, "element records")?;
            seen += k;
            if ty != 4 {
                b.cur.pos += k * record;
                continue;
            }
            let label = match volume_label.get(&etag) {
                Some(&l) if dim == 3 => l,
                _ => i32::try_from(etag)
                    .map_err(|_| b.err_at(at, "entity tag out of label range"))?,
            };
            m.tets.reserve(k);
            labels.reserve(k);
            for _ in 0..k {
                b.size("element tag")?;
                let mut t = [0u32; 4];
                for c in &mut t {
                    let at = b.cur.pos;
                    let tag = b.size("tet node tag")?;
                    *c = i64::try_from(tag)
                        .ok()
                        .and_then(|tag| ids.get(tag))
                        .ok_or_else(|| {
                            b.err_at(
                                at,
                                format!("tet references node tag {tag}, which is not defined"),
                            )
                        })?;
                }
                m.tets.push(t);
                labels.push(label);
            }
        }
        if seen != n {
            return Err(b.err(format!(
                "element blocks hold {seen} elements, header says {n}"
            )));
        }
        Ok(())
    }
}
