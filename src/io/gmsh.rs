//! Gmsh `.msh` tet meshes, versions 2.2 and 4.1, ASCII and binary (either byte order).
//!
//! What: one reader ([`parse`]) over a token source ([`Source`]) with two implementations,
//! ASCII text and binary data, so every section (`$Nodes`, `$Entities`, `$Elements`) is
//! read by one function for both encodings; the sources differ only in how a field is
//! encoded and where records end. Nodes carry arbitrary positive tags, mapped to 0-based ids
//! in file order; element type 4 (4-node tetrahedron) is read, every other type is skipped;
//! unknown sections (`$PhysicalNames`, `$NodeData`, ...) are skipped up to their `$End` line.
//! Labels: 2.2 — the first element tag (the physical entity) when elements carry tags;
//! 4.1 — the first physical tag of the element block's volume entity (from `$Entities`), or
//! the entity tag when that volume has no physical tag.
//!
//! Binary files (file type 1): the byte order is the one in which the integer written after
//! the format line reads 1 (Gmsh writes native order; both orders are read). Layouts as
//! written by Gmsh and meshio: 2.2 — `$Nodes` count line, then `int tag, 3 double` per
//! node; `$Elements` count line, then blocks `int type, int count, int ntags` followed by
//! `count` records of `int number, ntags int tags, node ints` (in ASCII every element line is
//! a block of one). 4.1 — every count and tag is a `size_t` of the header's data size (8 or
//! 4 bytes), entity dims/tags/types and physical tags are `int`, coordinates `double` (with
//! one parametric coordinate per entity dimension after them for parametric nodes).
//! Non-tet binary records are skipped by their node count from Gmsh's element-type table
//! (an unknown type is an error: its records cannot be skipped).
//!
//! Guarantee: a file is read completely or refused with an error naming the file and the
//! line (ASCII) or byte offset (binary) and what was expected there; ASCII records (a node,
//! an element) must sit on one line each.
//!
//! Writer: version 2.2 ASCII, tags `label label` (physical, elementary; 0
//! without labels), shortest round-trip floats.
//!
//! Cost: O(size) plus a hash map from node tag to id when tags are sparse.

use super::text::{check_utf8, reserve_cap, Lexer};
use crate::error::{Error, Result};
use crate::io::binary::{Cursor, Scalar};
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

/// Parse a Gmsh file; `path` is used in error messages only.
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
        0 => {
            check_utf8(path, bytes)?;
            lx.expect("$EndMeshFormat")?;
            sections(Text::new(lx), v4)
        }
        1 => sections(Bin::open(path, bytes, lx.pos(), v4, dsize)?, v4),
        _ => Err(lx.err(format!("file type {ftype} (0 = ASCII, 1 = binary)"))),
    }
}

/// Where the reader is in the file: a line (ASCII) or a byte offset (binary).
type Mark = usize;

/// The fields of a Gmsh file after its format line, as one encoding spells them: ASCII
/// tokens ([`Text`]) or binary data ([`Bin`]). The section readers below are written once
/// against this trait.
trait Source<'a> {
    /// "ASCII" or "binary", for messages.
    const ENCODING: &'static str;
    /// An error where the reader is.
    fn err(&self, msg: String) -> Error;
    /// Where the next field starts (for an error reported after reading further).
    fn mark(&mut self) -> Mark;
    /// An error at `at`.
    fn err_at(&self, at: Mark, msg: String) -> Error;
    /// The next whitespace-delimited word (a section name), `None` at the end of the input.
    fn word(&mut self) -> Option<&'a [u8]>;
    /// The next word, which must be `word`.
    fn expect(&mut self, word: &str) -> Result<()>;
    /// Skip the body of section `name` (opened at `at`) up to its `$End...` word.
    fn skip_section(&mut self, name: &[u8], at: Mark) -> Result<()>;
    /// End of a section's header line, after which binary data starts (4.1; ASCII: nothing).
    fn data_starts(&mut self, after: &str) -> Result<()>;
    /// A count written as text on its own line (the 2.2 section headers, text in both).
    fn text_count(&mut self, what: &str) -> Result<usize>;
    /// A Gmsh `int` (binary: 4 bytes).
    fn int(&mut self, what: &str) -> Result<i64>;
    /// A Gmsh `int` that must fit a 32-bit label.
    fn label(&mut self, what: &str) -> Result<i32>;
    /// A 4.1 `size_t` count (binary: the header's data size).
    fn count(&mut self, what: &str) -> Result<usize>;
    /// A 4.1 `size_t` tag (tags beyond `i64::MAX` are refused).
    fn tag(&mut self, what: &str) -> Result<i64>;
    /// A finite `double`.
    fn f64(&mut self, what: &str) -> Result<f64>;
    /// A `double` that is not used (a bounding box).
    fn skip_f64(&mut self, what: &str) -> Result<()>;
    /// Start a record (a node or element): ASCII records sit on one line.
    fn begin_record(&mut self);
    /// End a record; ASCII: the line must end here (`msg` says why otherwise).
    fn end_record(&mut self, msg: &str) -> Result<()>;
    /// Room for `n` records: binary: an error unless `n` records of `bin_bytes` each fit the
    /// rest of the file, else `n`; ASCII: a capacity bounded by the text left, at
    /// `text_bytes` per record.
    fn room(&self, n: usize, text_bytes: usize, bin_bytes: usize, what: &str) -> Result<usize>;
    /// Bytes of a `size_t` (binary; 1 for ASCII, where sizes are not used).
    fn size_t(&self) -> usize;
    /// Bytes of one record of element type `ty` (binary: `fixed` + `per_node` × its node
    /// count from Gmsh's table, an error for an unknown type at `at`; ASCII: 0).
    fn record_bytes(&self, ty: i64, fixed: usize, per_node: usize, at: Mark) -> Result<usize>;
    /// Skip `count` element records of `bytes` each (ASCII: `count` lines).
    fn skip_records(&mut self, count: usize, bytes: usize) -> Result<()>;
    /// 2.2 `$Elements`: the header of the next run of elements of one type, at most `left`
    /// long (binary: a block `type count ntags`; ASCII: one line's `number type ntags`).
    fn v2_run(&mut self, left: usize) -> Result<V2Run>;
    /// 2.2: the element number that opens each binary record (ASCII: read by `v2_run`).
    fn v2_number(&mut self) -> Result<()>;
}

/// The `$End...` word that closes section `name`.
fn end_word(name: &[u8]) -> Vec<u8> {
    let mut end = b"$End".to_vec();
    end.extend_from_slice(&name[1..]);
    end
}

/// The message for a section `name` that its `end` word never closes.
fn unclosed(name: &[u8], end: &[u8]) -> String {
    format!(
        "section {} is not closed by {} (truncated file?)",
        String::from_utf8_lossy(name),
        String::from_utf8_lossy(end)
    )
}

/// A run of 2.2 elements of one type.
struct V2Run {
    ty: i64,
    count: usize,
    ntags: usize,
    /// Bytes per record (binary).
    bytes: usize,
}

/// Read the sections after `$EndMeshFormat`.
fn sections<'a, S: Source<'a>>(mut s: S, v4: bool) -> Result<TetMesh> {
    let mut m = TetMesh::default();
    let mut ids = NodeIds::default();
    let mut labels: Vec<i32> = Vec::new();
    let mut any_label = false;
    let mut have_nodes = false;
    let mut have_elements = false;
    // 4.1: volume entity tag -> label.
    let mut volume_label: HashMap<i64, i32> = HashMap::new();
    loop {
        let at = s.mark();
        let Some(tok) = s.word() else { break };
        match tok {
            b"$Nodes" => {
                if have_nodes {
                    return Err(s.err_at(at, "second $Nodes section".into()));
                }
                have_nodes = true;
                if v4 {
                    s.data_starts("$Nodes")?;
                    nodes_v4(&mut s, &mut m, &mut ids)?;
                } else {
                    nodes_v2(&mut s, &mut m, &mut ids)?;
                }
                s.expect("$EndNodes")?;
            }
            b"$Elements" => {
                if !have_nodes {
                    return Err(s.err_at(at, "$Elements before $Nodes".into()));
                }
                if have_elements {
                    return Err(s.err_at(at, "second $Elements section".into()));
                }
                have_elements = true;
                if v4 {
                    s.data_starts("$Elements")?;
                    elements_v4(&mut s, &mut m, &ids, &volume_label, &mut labels)?;
                    any_label = true;
                } else {
                    any_label = elements_v2(&mut s, &mut m, &ids, &mut labels)?;
                }
                s.expect("$EndElements")?;
            }
            b"$Entities" if v4 => {
                s.data_starts("$Entities")?;
                entities_v4(&mut s, &mut volume_label)?;
                s.expect("$EndEntities")?;
            }
            t if t.starts_with(b"$") && t.len() > 1 && !t.starts_with(b"$End") => {
                s.skip_section(t, at)?;
            }
            t => {
                return Err(s.err_at(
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
        return Err(s.err(format!(
            "no tetrahedra (element type 4) in the {} file",
            S::ENCODING
        )));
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

fn xyz<'a, S: Source<'a>>(s: &mut S, node: usize) -> Result<[f64; 3]> {
    let what = format!("coordinate of node {}", node + 1);
    Ok([s.f64(&what)?, s.f64(&what)?, s.f64(&what)?])
}

fn nodes_v2<'a, S: Source<'a>>(s: &mut S, m: &mut TetMesh, ids: &mut NodeIds) -> Result<()> {
    let n = s.text_count("node count")?;
    m.positions.reserve(s.room(n, 8, 4 + 24, "nodes")?);
    for i in 0..n {
        let at = s.mark();
        s.begin_record();
        let tag = s.int("node tag")?;
        let p = xyz(s, i)?;
        s.end_record("a node line holds a tag and 3 coordinates")?;
        add_node(m, ids, tag, p).map_err(|e| s.err_at(at, e))?;
    }
    Ok(())
}

fn nodes_v4<'a, S: Source<'a>>(s: &mut S, m: &mut TetMesh, ids: &mut NodeIds) -> Result<()> {
    let blocks = s.count("entity block count")?;
    let n = s.count("node count")?;
    s.tag("min node tag")?;
    s.tag("max node tag")?;
    let size_t = s.size_t();
    m.positions.reserve(s.room(n, 8, size_t + 24, "nodes")?);
    // Smallest block: 3 ints and a size_t.
    s.room(blocks, 1, 12 + size_t, "node blocks")?;
    let mut tags: Vec<i64> = Vec::new();
    let mut seen = 0usize;
    for _ in 0..blocks {
        let at = s.mark();
        let dim = s.int("entity dimension")?;
        s.int("entity tag")?;
        let parametric = s.int("parametric flag")?;
        let k = s.count("nodes in block")?;
        if !(0..=3).contains(&dim) {
            return Err(s.err_at(at, format!("entity dimension {dim} (0 to 3)")));
        }
        if k > n - seen {
            return Err(s.err_at(
                at,
                format!("node blocks hold more than the {n} nodes announced"),
            ));
        }
        // u, v, w as far as the entity dimension goes.
        let extra = if parametric != 0 { dim as usize } else { 0 };
        tags.clear();
        tags.reserve(s.room(k, 2, size_t + 8 * (3 + extra), "nodes in block")?);
        for _ in 0..k {
            tags.push(s.tag("node tag")?);
        }
        for (j, &tag) in tags.iter().enumerate() {
            let at = s.mark();
            s.begin_record();
            let p = xyz(s, seen + j)?;
            for _ in 0..extra {
                s.f64("parametric coordinate")?;
            }
            s.end_record("a node line holds 3 coordinates and its parametric ones")?;
            add_node(m, ids, tag, p).map_err(|e| s.err_at(at, e))?;
        }
        seen += k;
    }
    if seen != n {
        return Err(s.err(format!("node blocks hold {seen} nodes, header says {n}")));
    }
    Ok(())
}

fn entities_v4<'a, S: Source<'a>>(s: &mut S, volume_label: &mut HashMap<i64, i32>) -> Result<()> {
    let counts = [
        s.count("point entity count")?,
        s.count("curve entity count")?,
        s.count("surface entity count")?,
        s.count("volume entity count")?,
    ];
    let size_t = s.size_t();
    for (dim, &count) in counts.iter().enumerate() {
        // Smallest entity record: a point, int + 3 double + size_t.
        s.room(count, 1, 4 + 24 + size_t, "entities")?;
        for _ in 0..count {
            let tag = s.int("entity tag")?;
            let nbox = if dim == 0 { 3 } else { 6 };
            for _ in 0..nbox {
                s.skip_f64("entity bounding box")?;
            }
            let k = s.count("physical tag count")?;
            s.room(k, 1, 4, "physical tags")?;
            let mut first = None;
            for _ in 0..k {
                let p = s.label("physical tag")?;
                first.get_or_insert(p);
            }
            if dim > 0 {
                let nb = s.count("bounding entity count")?;
                s.room(nb, 1, 4, "bounding entity tags")?;
                for _ in 0..nb {
                    s.int("bounding entity tag")?;
                }
            }
            if dim == 3 {
                let l = match first {
                    Some(p) => p,
                    None => i32::try_from(tag)
                        .map_err(|_| s.err(format!("volume tag {tag} out of label range")))?,
                };
                volume_label.insert(tag, l);
            }
        }
    }
    Ok(())
}

/// The 4 node ids of a tet record whose node tags are read by `next`.
fn tet_nodes<'a, S: Source<'a>>(
    s: &mut S,
    ids: &NodeIds,
    mut next: impl FnMut(&mut S) -> Result<i64>,
) -> Result<[u32; 4]> {
    let mut t = [0u32; 4];
    for c in &mut t {
        let at = s.mark();
        let tag = next(s)?;
        *c = ids.get(tag).ok_or_else(|| {
            s.err_at(
                at,
                format!("tet references node tag {tag}, which is not defined"),
            )
        })?;
    }
    Ok(t)
}

/// Returns whether every tet carries a tag (label).
fn elements_v2<'a, S: Source<'a>>(
    s: &mut S,
    m: &mut TetMesh,
    ids: &NodeIds,
    labels: &mut Vec<i32>,
) -> Result<bool> {
    let n = s.text_count("element count")?;
    // The smallest binary record is a 1-node element without tags: 2 ints.
    m.tets.reserve(s.room(n, 14, 8, "elements")?);
    let mut read = 0usize;
    let mut tagged = true;
    while read < n {
        let run = s.v2_run(n - read)?;
        read += run.count;
        if run.ty != 4 {
            s.skip_records(run.count, run.bytes)?;
            continue;
        }
        labels.reserve(run.count);
        for _ in 0..run.count {
            s.v2_number()?;
            let mut label = None;
            for _ in 0..run.ntags {
                let v = s.label("element tag")?;
                label.get_or_insert(v);
            }
            tagged &= label.is_some();
            m.tets
                .push(tet_nodes(s, ids, |s: &mut S| s.int("tet node tag"))?);
            labels.push(label.unwrap_or(0));
            s.end_record("a tetrahedron (type 4) has exactly 4 nodes")?;
        }
    }
    Ok(tagged)
}

fn elements_v4<'a, S: Source<'a>>(
    s: &mut S,
    m: &mut TetMesh,
    ids: &NodeIds,
    volume_label: &HashMap<i64, i32>,
    labels: &mut Vec<i32>,
) -> Result<()> {
    let blocks = s.count("entity block count")?;
    let n = s.count("element count")?;
    s.tag("min element tag")?;
    s.tag("max element tag")?;
    let size_t = s.size_t();
    s.room(blocks, 1, 12 + size_t, "element blocks")?;
    // Smallest element record: a point, 2 size_t.
    m.tets.reserve(s.room(n, 10, 2 * size_t, "elements")?);
    let mut seen = 0usize;
    for _ in 0..blocks {
        let at = s.mark();
        s.begin_record();
        let dim = s.int("entity dimension")?;
        let etag = s.int("entity tag")?;
        let ty = s.int("element type")?;
        let k = s.count("elements in block")?;
        s.end_record("an element block header holds 4 numbers")?;
        if k > n - seen {
            return Err(s.err_at(
                at,
                format!("element blocks hold more than the {n} elements announced"),
            ));
        }
        let bytes = s.record_bytes(ty, size_t, size_t, at)?;
        s.room(k, 1, bytes, "element records")?;
        seen += k;
        if ty != 4 {
            s.skip_records(k, bytes)?;
            continue;
        }
        let label = match volume_label.get(&etag) {
            Some(&l) if dim == 3 => l,
            _ => i32::try_from(etag)
                .map_err(|_| s.err_at(at, "entity tag out of label range".into()))?,
        };
        labels.reserve(k);
        for _ in 0..k {
            s.begin_record();
            s.tag("element tag")?;
            m.tets
                .push(tet_nodes(s, ids, |s: &mut S| s.tag("tet node tag"))?);
            labels.push(label);
            s.end_record("a tetrahedron (type 4) has exactly 4 nodes")?;
        }
    }
    // The blocks may hold fewer elements than the header's total (never more): the
    // ASCII reader has always accepted that, and nothing is sized by the total alone.
    Ok(())
}

/// ASCII `.msh`: whitespace-separated tokens; a record (node, element, block header) sits on
/// one line.
struct Text<'a> {
    lx: Lexer<'a>,
    /// Inside a record: fields after its first stay on the first one's line.
    in_record: bool,
    started: bool,
}

impl<'a> Text<'a> {
    fn new(lx: Lexer<'a>) -> Self {
        Text {
            lx,
            in_record: false,
            started: false,
        }
    }

    fn field(&mut self, what: &str) -> Result<&'a [u8]> {
        let t = if self.in_record && self.started {
            self.lx.token_in_line(what)?
        } else {
            self.lx.token(what)?
        };
        self.started = true;
        Ok(t)
    }
}

impl<'a> Source<'a> for Text<'a> {
    const ENCODING: &'static str = "ASCII";

    fn err(&self, msg: String) -> Error {
        self.lx.err(msg)
    }

    fn mark(&mut self) -> Mark {
        if !(self.in_record && self.started) {
            self.lx.skip_ws();
        }
        self.lx.cur_line()
    }

    fn err_at(&self, at: Mark, msg: String) -> Error {
        self.lx.err_at(at, msg)
    }

    fn word(&mut self) -> Option<&'a [u8]> {
        self.lx.next()
    }

    fn expect(&mut self, word: &str) -> Result<()> {
        self.lx.expect(word)
    }

    fn skip_section(&mut self, name: &[u8], at: Mark) -> Result<()> {
        let end = end_word(name);
        loop {
            match self.lx.next() {
                Some(x) if x == end.as_slice() => return Ok(()),
                Some(_) => {}
                None => return Err(self.lx.err_at(at, unclosed(name, &end))),
            }
        }
    }

    fn data_starts(&mut self, _after: &str) -> Result<()> {
        Ok(())
    }

    fn text_count(&mut self, what: &str) -> Result<usize> {
        self.lx.count(what)
    }

    fn int(&mut self, what: &str) -> Result<i64> {
        let t = self.field(what)?;
        self.lx.parse_i64(t, what)
    }

    fn label(&mut self, what: &str) -> Result<i32> {
        let t = self.field(what)?;
        self.lx.parse_i32(t, what)
    }

    fn count(&mut self, what: &str) -> Result<usize> {
        let t = self.field(what)?;
        self.lx.parse_count(t, what)
    }

    fn tag(&mut self, what: &str) -> Result<i64> {
        self.int(what)
    }

    fn f64(&mut self, what: &str) -> Result<f64> {
        let t = self.field(what)?;
        self.lx.parse_f64(t, what)
    }

    fn skip_f64(&mut self, what: &str) -> Result<()> {
        self.f64(what).map(|_| ())
    }

    fn begin_record(&mut self) {
        self.in_record = true;
        self.started = false;
    }

    fn end_record(&mut self, msg: &str) -> Result<()> {
        self.in_record = false;
        if !self.lx.at_eol() {
            return Err(self.lx.err(msg));
        }
        Ok(())
    }

    fn room(&self, n: usize, text_bytes: usize, _bin: usize, _what: &str) -> Result<usize> {
        Ok(reserve_cap(n, self.lx.remaining(), text_bytes))
    }

    fn size_t(&self) -> usize {
        1
    }

    fn record_bytes(&self, _ty: i64, _fixed: usize, _per_node: usize, _at: Mark) -> Result<usize> {
        Ok(0)
    }

    fn skip_records(&mut self, count: usize, _bytes: usize) -> Result<()> {
        if self.in_record {
            // A 2.2 element line whose number and type have been read.
            self.in_record = false;
            self.lx.skip_line();
            return Ok(());
        }
        for _ in 0..count {
            if self.lx.at_end() {
                return Err(self.lx.eof("element line"));
            }
            self.lx.skip_line();
        }
        Ok(())
    }

    fn v2_run(&mut self, _left: usize) -> Result<V2Run> {
        self.begin_record();
        self.int("element number")?;
        let ty = self.int("element type")?;
        // Non-tet lines are skipped whole, whatever their tags.
        let ntags = if ty == 4 {
            self.count("number of tags")?
        } else {
            0
        };
        Ok(V2Run {
            ty,
            count: 1,
            ntags,
            bytes: 0,
        })
    }

    fn v2_number(&mut self) -> Result<()> {
        Ok(())
    }
}

/// Binary `.msh` (file type 1): text section names and 2.2 counts, binary data in between.
struct Bin<'a> {
    cur: Cursor<'a>,
    big: bool,
    /// Size of a `size_t` (4.1: the header's data size).
    size_t: usize,
}

impl<'a> Bin<'a> {
    /// The data after a binary format line read up to its data size `dsize` (at `pos`):
    /// checks the data size and reads the byte-order integer and `$EndMeshFormat`.
    fn open(path: &'a Path, bytes: &'a [u8], pos: usize, v4: bool, dsize: i64) -> Result<Self> {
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
                    return Err(b.cur.err(format!(
                        "data size {dsize}: a binary 4.1 file needs 4 or 8 (the size of size_t)"
                    )))
                }
            };
        } else if dsize != 8 {
            return Err(b.cur.err(format!(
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
        Ok(b)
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
            Some(_) => Err(self.cur.err(format!("expected a line end after {after}"))),
            None => Err(self.cur.err(format!(
                "unexpected end of file after {after} (truncated file?)"
            ))),
        }
    }
}

impl<'a> Source<'a> for Bin<'a> {
    const ENCODING: &'static str = "binary";

    fn err(&self, msg: String) -> Error {
        self.cur.err(msg)
    }

    fn mark(&mut self) -> Mark {
        self.cur.pos
    }

    fn err_at(&self, at: Mark, msg: String) -> Error {
        Error::parse(self.cur.path, format!("byte {at}"), msg)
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
            None => Err(self.cur.err(format!(
                "unexpected end of file: expected {word} (truncated file?)"
            ))),
        }
    }

    fn skip_section(&mut self, name: &[u8], at: Mark) -> Result<()> {
        let end = end_word(name);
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
            None => Err(self.err_at(at, unclosed(name, &end))),
        }
    }

    fn data_starts(&mut self, after: &str) -> Result<()> {
        self.end_line(after)
    }

    /// An ASCII count on its own line (2.2 `$Nodes` / `$Elements`).
    fn text_count(&mut self, what: &str) -> Result<usize> {
        let at = self.cur.pos;
        let Some(w) = self.word() else {
            return Err(self.cur.err(format!(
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

    fn int(&mut self, what: &str) -> Result<i64> {
        self.cur.i64(Scalar::I32, self.big, what)
    }

    fn label(&mut self, what: &str) -> Result<i32> {
        let at = self.cur.pos;
        let v = self.int(what)?;
        i32::try_from(v).map_err(|_| self.err_at(at, format!("{what} out of range")))
    }

    /// A `size_t` count that fits `usize`.
    fn count(&mut self, what: &str) -> Result<usize> {
        let at = self.cur.pos;
        let v = self.size(what)?;
        usize::try_from(v).map_err(|_| self.err_at(at, format!("{what}: {v} is too large")))
    }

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

    fn skip_f64(&mut self, what: &str) -> Result<()> {
        self.cur.take(8, what).map(|_| ())
    }

    fn begin_record(&mut self) {}

    fn end_record(&mut self, _msg: &str) -> Result<()> {
        Ok(())
    }

    fn room(&self, n: usize, _text: usize, bin_bytes: usize, what: &str) -> Result<usize> {
        self.cur.check_fits(n, bin_bytes, what)?;
        Ok(n)
    }

    fn size_t(&self) -> usize {
        self.size_t
    }

    fn record_bytes(&self, ty: i64, fixed: usize, per_node: usize, at: Mark) -> Result<usize> {
        let Some(nn) = nodes_of_element_type(ty) else {
            return Err(self.err_at(
                at,
                format!("unknown element type {ty}: its binary records cannot be skipped"),
            ));
        };
        Ok(fixed + per_node * nn)
    }

    fn skip_records(&mut self, count: usize, bytes: usize) -> Result<()> {
        // `room` has checked that they fit.
        self.cur.take(count * bytes, "element records").map(|_| ())
    }

    fn v2_run(&mut self, left: usize) -> Result<V2Run> {
        let at = self.cur.pos;
        let ty = self.int("element type")?;
        let count = self.int("elements in block")?;
        let ntags = self.int("number of tags")?;
        let (Ok(count), Ok(ntags)) = (usize::try_from(count), usize::try_from(ntags)) else {
            return Err(self.err_at(
                at,
                format!("element block header with {count} elements and {ntags} tags"),
            ));
        };
        if count > left {
            return Err(self.err_at(
                at,
                format!("element block of {count} elements exceeds the {left} left to read"),
            ));
        }
        // number, tags, nodes: 4 bytes each.
        let Ok(fixed) = usize::try_from(4 * (1 + ntags as u128)) else {
            return Err(self.err_at(at, format!("{ntags} tags per element")));
        };
        let bytes = self.record_bytes(ty, fixed, 4, at)?;
        self.room(count, 1, bytes, "element records")?;
        Ok(V2Run {
            ty,
            count,
            ntags,
            bytes,
        })
    }

    fn v2_number(&mut self) -> Result<()> {
        self.int("element number").map(|_| ())
    }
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
fn nodes_of_element_type(ty: i64) -> Option<usize> {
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
