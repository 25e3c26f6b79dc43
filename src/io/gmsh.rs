//! Gmsh `.msh` tet meshes, ASCII versions 2.2 and 4.1.
//!
//! Reader: nodes carry arbitrary positive tags, mapped to 0-based ids in file order; element
//! type 4 (4-node tetrahedron) is read, every other element type is ignored; unknown
//! sections (`$PhysicalNames`, `$NodeData`, ...) are skipped up to their `$End` line.
//! Labels: 2.2 — the first element tag (the physical entity) when elements carry tags;
//! 4.1 — the first physical tag of the element block's volume entity (from `$Entities`), or
//! the entity tag when that volume has no physical tag. Binary `.msh` files are refused with
//! a clear message. Writer: version 2.2 ASCII, tags `label label` (physical, elementary; 0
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
        if tag < (1 << 26) || (tag as usize) < 4 * (id as usize + 1024) {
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
    let _dsize = lx.token("data size")?;
    if ftype != 0 {
        return Err(lx.err("binary Gmsh files are not supported (save as ASCII)"));
    }
    check_utf8(path, bytes)?;
    let v4 = match ver.as_str() {
        "2.2" | "2.1" | "2" | "2.0" => false,
        "4.1" => true,
        _ => {
            return Err(lx.err(format!(
                "unsupported Gmsh version {ver} (2.2 and 4.1 are read)"
            )))
        }
    };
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

fn push_node(lx: &Lexer, m: &mut TetMesh, ids: &mut NodeIds, tag: i64, p: [f64; 3]) -> Result<()> {
    if tag <= 0 {
        return Err(lx.err(format!("node tag {tag} (tags must be positive)")));
    }
    let id = m.positions.len();
    if id >= u32::MAX as usize - 1 {
        return Err(lx.err("too many nodes"));
    }
    if !ids.insert(tag as u64, id as u32) {
        return Err(lx.err(format!("node tag {tag} appears twice")));
    }
    m.positions.push(p);
    Ok(())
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
