//! VTK legacy `.vtk` unstructured grids (tet meshes), ASCII and BINARY, versions up to 4.2
//! (`CELLS n size` with a count before each cell) and 5.1 (`CELLS` followed by `OFFSETS` and
//! `CONNECTIVITY` arrays).
//!
//! Reader: `POINTS` of any numeric type; cells of type 10 (tetra) become tets, every other
//! cell type is ignored; `CELL_DATA` integer arrays with one component (`SCALARS` or `FIELD`
//! arrays) can give labels: the array named `label`, else `medit:ref`, `gmsh:physical`,
//! `cell_tags`, else the first integer array. `POINT_DATA`, `VECTORS`, `NORMALS`, `TENSORS`,
//! `TEXTURE_COORDINATES`, `COLOR_SCALARS`, `LOOKUP_TABLE`s and `METADATA` blocks are skipped
//! by their declared layout. BINARY files hold big-endian raw arrays after each keyword line;
//! errors in them name byte offsets. Writer: version 4.2 ASCII, `double` points with
//! shortest round-trip floats, labels as `SCALARS label int`, plus any [`CellData`] arrays.
//!
//! Cost: one pass, O(size).

use super::binary::{Cursor, Scalar};
use super::text::{check_utf8, reserve_cap, Lexer};
use super::{CellData, CellValues};
use crate::error::{Error, Result};
use crate::mesh::TetMesh;
use std::io::Write;
use std::path::Path;

/// VTK cell type of a linear tetrahedron.
pub const VTK_TETRA: i64 = 10;

/// Read a legacy VTK tet mesh.
pub fn read(path: &Path) -> Result<TetMesh> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Cells and cell data as read from a VTK file (legacy or XML), before tets are extracted.
#[derive(Default)]
pub(crate) struct RawGrid {
    /// 3 coordinates per point.
    pub points: Vec<f64>,
    /// `offsets[i]..offsets[i + 1]` is cell `i`'s range in `conn`; `offsets[0] == 0`.
    pub offsets: Vec<i64>,
    pub conn: Vec<i64>,
    pub types: Vec<i64>,
    /// Integer cell arrays with one component, in file order.
    pub int_arrays: Vec<(String, Vec<i64>)>,
}

/// Names preferred as labels, in order.
const LABEL_NAMES: [&str; 4] = ["label", "medit:ref", "gmsh:physical", "cell_tags"];

/// Tets (cell type 10) and labels of a [`RawGrid`].
pub(crate) fn assemble(path: &Path, g: RawGrid) -> Result<TetMesh> {
    let cells = g.types.len();
    if g.offsets.len() != cells + 1 {
        return Err(Error::parse(
            path,
            "cells",
            format!(
                "{} cells but {} cell types",
                g.offsets.len().saturating_sub(1),
                cells
            ),
        ));
    }
    if g.points.len() % 3 != 0 {
        return Err(Error::parse(
            path,
            "points",
            "point array length is not a multiple of 3",
        ));
    }
    let nv = g.points.len() / 3;
    if nv >= u32::MAX as usize {
        return Err(Error::parse(path, "points", "too many points"));
    }
    let mut m = TetMesh {
        positions: g
            .points
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        ..TetMesh::default()
    };
    for (i, p) in m.positions.iter().enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(Error::parse(
                path,
                format!("point {i}"),
                format!("non-finite coordinate in {p:?}"),
            ));
        }
    }
    let label_arr = LABEL_NAMES
        .iter()
        .find_map(|n| {
            g.int_arrays
                .iter()
                .find(|(a, v)| a == n && v.len() == cells)
        })
        .or_else(|| g.int_arrays.iter().find(|(_, v)| v.len() == cells));
    let mut labels = Vec::new();
    for i in 0..cells {
        let (a, b) = (g.offsets[i], g.offsets[i + 1]);
        if a < 0 || b < a || b as u64 > g.conn.len() as u64 {
            return Err(Error::parse(
                path,
                format!("cell {i}"),
                format!(
                    "bad offsets {a}..{b} (connectivity has {} entries)",
                    g.conn.len()
                ),
            ));
        }
        if g.types[i] != VTK_TETRA {
            continue;
        }
        if b - a != 4 {
            return Err(Error::parse(
                path,
                format!("cell {i}"),
                format!("tetra cell with {} points (4 expected)", b - a),
            ));
        }
        let mut t = [0u32; 4];
        for k in 0..4 {
            let v = g.conn[a as usize + k];
            t[k] = super::text::index(v, 0, nv).ok_or_else(|| {
                Error::parse(
                    path,
                    format!("cell {i}"),
                    format!("point index {v} out of range (0..{nv})"),
                )
            })?;
        }
        m.tets.push(t);
        if let Some((name, v)) = label_arr {
            labels.push(i32::try_from(v[i]).map_err(|_| {
                Error::parse(
                    path,
                    format!("cell {i}"),
                    format!(
                        "cell data {name:?} value {} does not fit a 32-bit label",
                        v[i]
                    ),
                )
            })?);
        }
    }
    if m.tets.is_empty() {
        return Err(Error::parse(
            path,
            "cells",
            format!("no tetrahedra (cell type {VTK_TETRA}) among {cells} cells"),
        ));
    }
    if label_arr.is_some() {
        m.labels = Some(labels);
    }
    Ok(m)
}

/// Numbers read from an array.
enum Values {
    F(Vec<f64>),
    I(Vec<i64>),
    Skipped,
}

struct Reader<'a> {
    lx: Lexer<'a>,
    binary: bool,
}

impl<'a> Reader<'a> {
    fn scalar_type(&self, tok: &[u8]) -> Result<Scalar> {
        let name = String::from_utf8_lossy(tok);
        Scalar::from_vtk_legacy(&name)
            .ok_or_else(|| self.lx.err(format!("unknown VTK data type {name:?}")))
    }

    /// `count` values of type `ty`: as integers if `int`, floats otherwise, or skipped.
    fn array(
        &mut self,
        ty: Scalar,
        count: usize,
        what: &str,
        keep: Option<bool>,
    ) -> Result<Values> {
        if self.binary {
            self.lx.skip_line();
            let mut cur = Cursor::new(self.lx.path(), self.lx.bytes(), self.lx.pos());
            cur.check_fits(count, ty.size(), what)?;
            let out = match keep {
                None => {
                    cur.take(count * ty.size(), what)?;
                    Values::Skipped
                }
                Some(true) => {
                    let mut v = Vec::with_capacity(count);
                    for _ in 0..count {
                        v.push(cur.i64(ty, true, what)?);
                    }
                    Values::I(v)
                }
                Some(false) => {
                    let mut v = Vec::with_capacity(count);
                    for _ in 0..count {
                        v.push(cur.f64(ty, true, what)?);
                    }
                    Values::F(v)
                }
            };
            let line = self.lx.cur_line();
            self.lx.seek(cur.pos, line);
            return Ok(out);
        }
        let lx = &mut self.lx;
        let eof = |lx: &Lexer, i: usize| lx.eof(&format!("{what}: value {} of {count}", i + 1));
        match keep {
            None => {
                for i in 0..count {
                    if lx.next().is_none() {
                        return Err(eof(lx, i));
                    }
                }
                Ok(Values::Skipped)
            }
            Some(true) => {
                let mut v = Vec::with_capacity(reserve_cap(count, lx.remaining(), 2));
                for i in 0..count {
                    let Some(t) = lx.next() else {
                        return Err(eof(lx, i));
                    };
                    v.push(lx.parse_i64(t, what)?);
                }
                Ok(Values::I(v))
            }
            Some(false) => {
                let mut v = Vec::with_capacity(reserve_cap(count, lx.remaining(), 2));
                for i in 0..count {
                    let Some(t) = lx.next() else {
                        return Err(eof(lx, i));
                    };
                    v.push(lx.parse_f64(t, what)?);
                }
                Ok(Values::F(v))
            }
        }
    }

    fn ints(&mut self, ty: Scalar, count: usize, what: &str) -> Result<Vec<i64>> {
        match self.array(ty, count, what, Some(true))? {
            Values::I(v) => Ok(v),
            _ => unreachable!("integers requested"),
        }
    }

    fn count(&mut self, what: &str) -> Result<usize> {
        self.lx.count(what)
    }

    fn word(&mut self, what: &str) -> Result<String> {
        let t = self.lx.token(what)?;
        Ok(String::from_utf8_lossy(t).into_owned())
    }
}

/// Parse legacy VTK bytes; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<TetMesh> {
    let mut lx = Lexer::new(path, bytes, None);
    if bytes.is_empty() {
        return Err(lx.err("empty file"));
    }
    let head = lx.rest_of_line();
    let head_s = String::from_utf8_lossy(head);
    let version = head_s
        .strip_prefix("# vtk DataFile Version ")
        .ok_or_else(|| {
            lx.err(format!(
                "missing VTK header: expected \"# vtk DataFile Version x.y\", found {:?}",
                head_s.chars().take(60).collect::<String>()
            ))
        })?
        .trim()
        .to_string();
    let major: u32 = version
        .split('.')
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| lx.err(format!("bad VTK version {version:?}")))?;
    if lx.remaining() == 0 {
        return Err(lx.eof("the title line"));
    }
    lx.rest_of_line(); // title
    let enc = lx.token("ASCII or BINARY")?.to_ascii_uppercase();
    let binary = match enc.as_slice() {
        b"ASCII" => {
            check_utf8(path, bytes)?;
            false
        }
        b"BINARY" => true,
        _ => {
            return Err(lx.err(format!(
                "expected ASCII or BINARY, found {:?}",
                String::from_utf8_lossy(&enc)
            )))
        }
    };
    lx.set_byte_locations(binary);
    let mut r = Reader { lx, binary };
    let mut g = RawGrid::default();
    let mut have_dataset = false;
    let mut have_points = false;
    let mut have_cells = false;
    let mut have_types = false;
    // Size of the current attribute section (CELL_DATA / POINT_DATA) and whether it is cells.
    let mut section: Option<(usize, bool)> = None;
    while let Some(tok) = r.lx.next() {
        let kw = String::from_utf8_lossy(tok).to_ascii_uppercase();
        match kw.as_str() {
            "DATASET" => {
                let ds = r.word("dataset type")?.to_ascii_uppercase();
                if ds != "UNSTRUCTURED_GRID" {
                    return Err(r.lx.err(format!(
                        "dataset {ds}: only UNSTRUCTURED_GRID holds a tet mesh"
                    )));
                }
                have_dataset = true;
            }
            "POINTS" => {
                let n = r.count("point count")?;
                let ty = r.lx.token("point data type")?;
                let ty = r.scalar_type(ty)?;
                let n3 = n
                    .checked_mul(3)
                    .ok_or_else(|| r.lx.err("point count too large"))?;
                match r.array(ty, n3, "point coordinates", Some(false))? {
                    Values::F(v) => g.points = v,
                    _ => unreachable!("floats requested"),
                }
                have_points = true;
            }
            "CELLS" => {
                let a = r.count("cell count")?;
                let b = r.count("cell list size")?;
                if major >= 5 {
                    for (name, len) in [("OFFSETS", a), ("CONNECTIVITY", b)] {
                        let w = r.word(name)?;
                        if !w.eq_ignore_ascii_case(name) {
                            return Err(r.lx.err(format!("expected {name}, found {w:?}")));
                        }
                        let ty = r.lx.token("data type")?;
                        let ty = r.scalar_type(ty)?;
                        let v = r.ints(ty, len, name)?;
                        if name == "OFFSETS" {
                            g.offsets = v;
                        } else {
                            g.conn = v;
                        }
                    }
                    if g.offsets.first().is_some_and(|&o| o != 0) {
                        return Err(r.lx.err("OFFSETS must start at 0"));
                    }
                    if g.offsets.is_empty() {
                        g.offsets.push(0);
                    }
                } else {
                    let list = r.ints(Scalar::I32, b, "cell list")?;
                    // Each cell takes at least one list entry: the list length caps the
                    // cell count before anything is sized from the header.
                    let mut offsets = Vec::with_capacity(a.min(list.len()) + 1);
                    let mut conn = Vec::with_capacity(b.saturating_sub(a));
                    offsets.push(0i64);
                    let mut k = 0usize;
                    for i in 0..a {
                        let c = *list.get(k).ok_or_else(|| {
                            r.lx.err(format!("cell list ends before cell {i} of {a}"))
                        })?;
                        if c < 0 || k + 1 + c as usize > list.len() {
                            return Err(r.lx.err(format!(
                                "cell {i}: point count {c} runs past the cell list"
                            )));
                        }
                        conn.extend_from_slice(&list[k + 1..k + 1 + c as usize]);
                        k += 1 + c as usize;
                        offsets.push(conn.len() as i64);
                    }
                    if k != list.len() {
                        return Err(r.lx.err(format!(
                            "cell list has {} entries, {k} used by {a} cells",
                            list.len()
                        )));
                    }
                    g.offsets = offsets;
                    g.conn = conn;
                }
                have_cells = true;
            }
            "CELL_TYPES" => {
                let n = r.count("cell type count")?;
                g.types = r.ints(Scalar::I32, n, "cell types")?;
                have_types = true;
            }
            "CELL_DATA" | "POINT_DATA" => {
                let n = r.count("data count")?;
                section = Some((n, kw == "CELL_DATA"));
            }
            "SCALARS" => {
                let Some((n, cells)) = section else {
                    return Err(r.lx.err("SCALARS outside CELL_DATA/POINT_DATA"));
                };
                let name = r.word("array name")?;
                let ty = r.lx.token("data type")?;
                let ty = r.scalar_type(ty)?;
                let mut ncomp = 1usize;
                if let Some(t) = r.lx.next_in_line() {
                    ncomp = r.lx.parse_count(t, "component count")?;
                }
                let w = r.word("LOOKUP_TABLE")?;
                if !w.eq_ignore_ascii_case("LOOKUP_TABLE") {
                    return Err(r.lx.err(format!("expected LOOKUP_TABLE, found {w:?}")));
                }
                r.word("lookup table name")?;
                let count = n
                    .checked_mul(ncomp)
                    .ok_or_else(|| r.lx.err("array too large"))?;
                let want = cells && ncomp == 1 && !ty.is_float();
                if want {
                    let v = r.ints(ty, count, &name)?;
                    g.int_arrays.push((name, v));
                } else {
                    r.array(ty, count, &name, None)?;
                }
            }
            "FIELD" => {
                r.word("field name")?;
                let k = r.count("array count")?;
                for _ in 0..k {
                    let name = r.word("array name")?;
                    let ncomp = r.count("component count")?;
                    let nt = r.count("tuple count")?;
                    let ty = r.lx.token("data type")?;
                    let ty = r.scalar_type(ty)?;
                    let count = nt
                        .checked_mul(ncomp)
                        .ok_or_else(|| r.lx.err("array too large"))?;
                    let cells = matches!(section, Some((_, true)));
                    if cells && ncomp == 1 && !ty.is_float() {
                        let v = r.ints(ty, count, &name)?;
                        g.int_arrays.push((name, v));
                    } else {
                        r.array(ty, count, &name, None)?;
                    }
                }
            }
            "VECTORS" | "NORMALS" | "TENSORS" | "TEXTURE_COORDINATES" => {
                let Some((n, _)) = section else {
                    return Err(r.lx.err(format!("{kw} outside CELL_DATA/POINT_DATA")));
                };
                let name = r.word("array name")?;
                let mut width = match kw.as_str() {
                    "TENSORS" => 9,
                    _ => 3,
                };
                if kw == "TEXTURE_COORDINATES" {
                    width = r.count("dimension")?;
                }
                let ty = r.lx.token("data type")?;
                let ty = r.scalar_type(ty)?;
                let count = n
                    .checked_mul(width)
                    .ok_or_else(|| r.lx.err("array too large"))?;
                r.array(ty, count, &name, None)?;
            }
            "COLOR_SCALARS" => {
                let Some((n, _)) = section else {
                    return Err(r.lx.err("COLOR_SCALARS outside CELL_DATA/POINT_DATA"));
                };
                let name = r.word("array name")?;
                let k = r.count("component count")?;
                let ty = if binary { Scalar::U8 } else { Scalar::F32 };
                let count = n
                    .checked_mul(k)
                    .ok_or_else(|| r.lx.err("array too large"))?;
                r.array(ty, count, &name, None)?;
            }
            "LOOKUP_TABLE" => {
                let name = r.word("table name")?;
                let n = r.count("table size")?;
                let ty = if binary { Scalar::U8 } else { Scalar::F32 };
                let count = n
                    .checked_mul(4)
                    .ok_or_else(|| r.lx.err("table too large"))?;
                r.array(ty, count, &name, None)?;
            }
            "METADATA" => {
                // Free-form INFORMATION / COMPONENT_NAMES lines, ended by an empty line.
                r.lx.skip_line();
                loop {
                    if r.lx.remaining() == 0 {
                        break;
                    }
                    let line = r.lx.rest_of_line();
                    if line.iter().all(|c| c.is_ascii_whitespace()) {
                        break;
                    }
                }
            }
            _ => {
                return Err(r
                    .lx
                    .err(format!("unknown or unsupported VTK keyword {kw:?}")));
            }
        }
    }
    if !have_dataset || !have_points || !have_cells || !have_types {
        let missing: Vec<&str> = [
            (have_dataset, "DATASET UNSTRUCTURED_GRID"),
            (have_points, "POINTS"),
            (have_cells, "CELLS"),
            (have_types, "CELL_TYPES"),
        ]
        .iter()
        .filter(|(h, _)| !h)
        .map(|(_, n)| *n)
        .collect();
        return Err(r.lx.eof(&missing.join(", ")));
    }
    assemble(path, g)
}

/// Check cell-data arrays: lengths match, names are non-empty, unique, and have no
/// whitespace (legacy VTK separates names by spaces).
pub(crate) fn check_cell_data(path: &Path, m: &TetMesh, data: &[CellData]) -> Result<()> {
    super::check_labels(path, m)?;
    let mut names: Vec<&str> = Vec::new();
    if m.labels.is_some() {
        names.push("label");
    }
    for d in data {
        if d.name.is_empty() || d.name.chars().any(|c| c.is_whitespace() || c == '"') {
            return Err(Error::invalid(
                "cell data",
                format!(
                    "array name {:?} must be non-empty, without spaces or quotes",
                    d.name
                ),
            )
            .with_path(path));
        }
        if names.contains(&d.name.as_str()) {
            return Err(Error::invalid(
                "cell data",
                format!(
                    "two arrays named {:?} (\"label\" holds the mesh labels)",
                    d.name
                ),
            )
            .with_path(path));
        }
        names.push(&d.name);
        if d.values.len() != m.tets.len() {
            return Err(Error::invalid(
                "cell data",
                format!(
                    "array {:?} has {} values for {} tets",
                    d.name,
                    d.values.len(),
                    m.tets.len()
                ),
            )
            .with_path(path));
        }
    }
    Ok(())
}

/// Write legacy VTK 4.2 ASCII text to `w`.
pub fn write_to(w: &mut dyn Write, m: &TetMesh, data: &[CellData]) -> std::io::Result<()> {
    writeln!(
        w,
        "# vtk DataFile Version 4.2\nstardec tet mesh\nASCII\nDATASET UNSTRUCTURED_GRID"
    )?;
    writeln!(w, "POINTS {} double", m.positions.len())?;
    for p in &m.positions {
        writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
    }
    writeln!(w, "CELLS {} {}", m.tets.len(), 5 * m.tets.len())?;
    for t in &m.tets {
        writeln!(w, "4 {} {} {} {}", t[0], t[1], t[2], t[3])?;
    }
    writeln!(w, "CELL_TYPES {}", m.tets.len())?;
    for _ in &m.tets {
        writeln!(w, "{VTK_TETRA}")?;
    }
    if m.labels.is_none() && data.is_empty() {
        return Ok(());
    }
    writeln!(w, "CELL_DATA {}", m.tets.len())?;
    if let Some(l) = &m.labels {
        writeln!(w, "SCALARS label int 1\nLOOKUP_TABLE default")?;
        for v in l {
            writeln!(w, "{v}")?;
        }
    }
    for d in data {
        match &d.values {
            CellValues::I32(v) => {
                writeln!(w, "SCALARS {} int 1\nLOOKUP_TABLE default", d.name)?;
                for x in v {
                    writeln!(w, "{x}")?;
                }
            }
            CellValues::F64(v) => {
                writeln!(w, "SCALARS {} double 1\nLOOKUP_TABLE default", d.name)?;
                for x in v {
                    writeln!(w, "{x:?}")?;
                }
            }
        }
    }
    Ok(())
}

/// Write a legacy VTK tet mesh (labels and `data` as cell data) atomically.
pub fn write(path: &Path, m: &TetMesh, data: &[CellData]) -> Result<()> {
    check_cell_data(path, m, data)?;
    super::atomic::write_with(path, |w| write_to(w, m, data))
}
