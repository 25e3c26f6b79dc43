//! Reading and writing meshes, one file per format, dispatched by file extension.
//!
//! Readers never panic on bad input: every failure is an [`Error`] naming the file and the
//! line (text formats) or byte offset / element (binary formats). Writers go through
//! [`atomic`], so a failed or interrupted write never leaves a half-written file in place.
//!
//! | extension | kind | module |
//! |---|---|---|
//! | `.obj` | surface | [`obj`] |

pub mod atomic;
pub mod mtx;
pub mod obj;
pub mod polyline;

use crate::error::{Error, Result};
use crate::mesh::{Surface, TetMesh};
use std::path::Path;

/// What a file holds.
#[derive(Clone, Debug)]
pub enum Input {
    Surface(Surface),
    Tets(TetMesh),
}

/// File formats stardec knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Obj,
}

impl Format {
    /// The format named by `path`'s extension.
    pub fn of_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "obj" => Ok(Format::Obj),
            _ => Err(Error::Format {
                path: path.to_path_buf(),
                message: format!("unknown extension {ext:?}"),
            }),
        }
    }
}

/// Read a surface or a tet mesh, by extension.
pub fn read(path: &Path) -> Result<Input> {
    match Format::of_path(path)? {
        Format::Obj => Ok(Input::Surface(obj::read(path)?)),
    }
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

/// Write a surface, by extension.
pub fn write_surface(path: &Path, surface: &Surface) -> Result<()> {
    match Format::of_path(path)? {
        Format::Obj => obj::write(path, surface),
    }
}

/// Read a whole file, mapping failures to an [`Error::Io`] that names it. Directories and
/// other non-regular files are refused with a clear message.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::Format {
            path: path.to_path_buf(),
            message: "is a directory, not a mesh file".into(),
        });
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}
