//! Reading and writing meshes, one file per format, dispatched by file extension.
//!
//! Readers never panic on bad input: every failure is an [`Error`] naming the file and the
//! line (text formats) or byte offset / element (binary formats) and the fault — truncation,
//! NaN/inf coordinates, out-of-range or negative indices, bad headers, header counts larger
//! than the body (no allocation is sized from a header count before it is checked against
//! the bytes present), non-UTF-8 text. Numbers are parsed correctly rounded and written with
//! shortest round-trip formatting, so coordinates survive a text round trip bit-exactly.
//! Writers go through [`atomic`], so a failed or interrupted write never leaves a
//! half-written file in place.
//!
//! | extension | holds | read | write | module |
//! |---|---|---|---|---|
//! | `.obj` | surface | ✓ | ✓ | [`obj`] |
//! | `.off` | surface | ✓ (`OFF`, `COFF`, `NOFF`, ...) | ✓ | [`off`] |
//! | `.stl` | surface | ✓ ASCII + binary | ✓ binary | [`stl`] |
//! | `.ply` | surface | ✓ ASCII + binary LE/BE | ✓ binary LE | [`ply`] |
//! | `.mesh` | tets | ✓ Medit ASCII | ✓ | [`medit`] |
//! | `.msh` | tets | ✓ Gmsh 2.2 / 4.1, ASCII + binary LE/BE | ✓ 2.2 ASCII | [`gmsh`] |
//! | `.vtk` | tets | ✓ legacy ≤4.2 / 5.1, ASCII + BINARY | ✓ 4.2 ASCII | [`vtk`] |
//! | `.vtu` | tets | ✓ ascii / base64 / appended raw, zlib | ✓ ascii / base64 (+zlib) | [`vtu`] |
//! | `.node` + `.ele` | tets | ✓ TetGen | ✓ | [`tetgen`] |
//!
//! Cost: every reader is one linear pass over the file, O(size).

pub mod atomic;
pub(crate) mod binary;
pub mod gmsh;
pub mod medit;
pub mod mtx;
pub mod obj;
pub mod off;
pub mod ply;
pub mod polyline;
pub mod stl;
pub mod tetgen;
pub(crate) mod text;
pub mod vtk;
pub mod vtu;

pub use vtu::{write_vtu, write_vtu_with, VtuEncoding, VtuOptions};

use crate::error::{Error, Result};
use crate::mesh::{Surface, TetMesh};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a file holds.
#[derive(Clone, Debug)]
pub enum Input {
    Surface(Surface),
    Tets(TetMesh),
}

/// File formats stardec knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Format {
    Obj,
    Off,
    Stl,
    Ply,
    Medit,
    Gmsh,
    Vtk,
    Vtu,
    TetGen,
}

impl Format {
    /// Every format.
    pub const ALL: [Format; 9] = [
        Format::Obj,
        Format::Off,
        Format::Stl,
        Format::Ply,
        Format::Medit,
        Format::Gmsh,
        Format::Vtk,
        Format::Vtu,
        Format::TetGen,
    ];

    /// The format named by `path`'s extension (case-insensitive).
    pub fn of_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .unwrap_or_default();
        Ok(match ext.as_str() {
            "obj" => Format::Obj,
            "off" => Format::Off,
            "stl" => Format::Stl,
            "ply" => Format::Ply,
            "mesh" => Format::Medit,
            "msh" => Format::Gmsh,
            "vtk" => Format::Vtk,
            "vtu" => Format::Vtu,
            "node" | "ele" => Format::TetGen,
            _ => {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    message: format!(
                        "unknown extension {ext:?} (known: obj, off, stl, ply, mesh, msh, vtk, \
                         vtu, node/ele)"
                    ),
                })
            }
        })
    }

    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Off => "off",
            Format::Stl => "stl",
            Format::Ply => "ply",
            Format::Medit => "mesh",
            Format::Gmsh => "msh",
            Format::Vtk => "vtk",
            Format::Vtu => "vtu",
            Format::TetGen => "node",
        }
    }

    /// Whether the format holds tet meshes (else triangle surfaces).
    pub fn holds_tets(self) -> bool {
        !matches!(self, Format::Obj | Format::Off | Format::Stl | Format::Ply)
    }
}

/// One named per-tet array written as cell data (`.vtu`, `.vtk`), e.g. `"part"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellData {
    pub name: String,
    pub values: CellValues,
}

/// The values of a [`CellData`] array, one per tet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum CellValues {
    I32(Vec<i32>),
    F64(Vec<f64>),
}

impl CellData {
    /// An integer array.
    pub fn i32(name: impl Into<String>, values: Vec<i32>) -> Self {
        CellData {
            name: name.into(),
            values: CellValues::I32(values),
        }
    }

    /// A floating-point array.
    pub fn f64(name: impl Into<String>, values: Vec<f64>) -> Self {
        CellData {
            name: name.into(),
            values: CellValues::F64(values),
        }
    }
}

impl CellValues {
    pub fn len(&self) -> usize {
        match self {
            CellValues::I32(v) => v.len(),
            CellValues::F64(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Read a surface or a tet mesh, by extension.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("tet.obj");
/// let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
/// std::fs::write(&path, obj).unwrap();
/// let stardec::io::Input::Surface(s) = stardec::io::read(&path).unwrap() else {
///     panic!("an OBJ file holds a surface")
/// };
/// assert_eq!((s.positions.len(), s.triangles.len()), (4, 4));
/// ```
pub fn read(path: &Path) -> Result<Input> {
    Ok(match Format::of_path(path)? {
        Format::Obj => Input::Surface(obj::read(path)?),
        Format::Off => Input::Surface(off::read(path)?),
        Format::Stl => Input::Surface(stl::read(path)?),
        Format::Ply => Input::Surface(ply::read(path)?),
        Format::Medit => Input::Tets(medit::read(path)?),
        Format::Gmsh => Input::Tets(gmsh::read(path)?),
        Format::Vtk => Input::Tets(vtk::read(path)?),
        Format::Vtu => Input::Tets(vtu::read(path)?),
        Format::TetGen => Input::Tets(tetgen::read(path)?),
    })
}

/// Read a file that must hold a surface.
pub fn read_surface(path: &Path) -> Result<Surface> {
    match read(path)? {
        Input::Surface(s) => Ok(s),
        Input::Tets(_) => Err(Error::Format {
            path: path.to_path_buf(),
            message: "expected a triangle surface, found a tet mesh".into(),
        }),
    }
}

/// Read a file that must hold a tet mesh.
pub fn read_tet_mesh(path: &Path) -> Result<TetMesh> {
    match read(path)? {
        Input::Tets(t) => Ok(t),
        Input::Surface(_) => Err(Error::Format {
            path: path.to_path_buf(),
            message: "expected a tet mesh, found a triangle surface".into(),
        }),
    }
}

/// Write a surface, by extension (`.obj`, `.off`, `.stl` binary, `.ply` binary LE).
pub fn write_surface(path: &Path, surface: &Surface) -> Result<()> {
    let f = Format::of_path(path)?;
    match f {
        Format::Obj => obj::write(path, surface),
        Format::Off => off::write(path, surface),
        Format::Stl => stl::write(path, surface),
        Format::Ply => ply::write(path, surface),
        _ => Err(Error::Format {
            path: path.to_path_buf(),
            message: format!(
                ".{} holds tet meshes; write surfaces as .obj, .off, .stl or .ply",
                f.extension()
            ),
        }),
    }
}

/// Write a tet mesh (with its labels), by extension (`.mesh`, `.msh` 2.2, `.vtk` 4.2,
/// `.vtu` base64, `.node`/`.ele`).
pub fn write_tet_mesh(path: &Path, mesh: &TetMesh) -> Result<()> {
    let f = Format::of_path(path)?;
    match f {
        Format::Medit => medit::write(path, mesh),
        Format::Gmsh => gmsh::write(path, mesh),
        Format::Vtk => vtk::write(path, mesh, &[]),
        Format::Vtu => vtu::write_vtu(path, mesh, &[]),
        Format::TetGen => tetgen::write(path, mesh),
        _ => Err(Error::Format {
            path: path.to_path_buf(),
            message: format!(
                ".{} holds surfaces; write tet meshes as .mesh, .msh, .vtk, .vtu or .node",
                f.extension()
            ),
        }),
    }
}

/// Labels, when present, have one entry per tet.
pub(crate) fn check_labels(path: &Path, m: &TetMesh) -> Result<()> {
    if let Some(l) = &m.labels {
        if l.len() != m.tets.len() {
            return Err(Error::invalid(
                "tet mesh",
                format!("{} labels for {} tets", l.len(), m.tets.len()),
            )
            .with_path(path));
        }
    }
    Ok(())
}

/// Read a whole file, mapping failures to an [`Error::Io`] that names it. Directories,
/// devices (`/dev/null`), FIFOs and other non-regular files are refused with a clear message,
/// and so is an empty file.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::Format {
            path: path.to_path_buf(),
            message: "is a directory, not a mesh file".into(),
        });
    }
    if !meta.is_file() {
        return Err(Error::Format {
            path: path.to_path_buf(),
            message: "is not a regular file (device, FIFO or socket), not a mesh file".into(),
        });
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    if bytes.is_empty() {
        return Err(Error::parse(path, "byte 0", "empty file"));
    }
    Ok(bytes)
}
