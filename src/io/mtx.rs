//! Matrix Market output of a [`VisibilityMatrix`]: `%%MatrixMarket matrix coordinate pattern
//! general`, row `i` = tet-mesh vertex id `i` (1-based, `n_mesh_vertices` rows), column `j` =
//! candidate `j` (1-based), one entry per visible pair; entries sorted by row, then column.
//! Boundary vertex `b` of the matrix is tet-mesh vertex `to_mesh[b]`.
//!
//! The write is atomic ([`crate::io::atomic`]). [`read_pattern`] reads such a file back (for
//! tests and tools), with errors that name the file and line.
//!
//! Cost: O(nnz) time, O(1) extra memory for the writer (rows are streamed in mesh-vertex
//! order through a permutation of the boundary vertices).

use crate::error::{Error, Result};
use crate::visibility::VisibilityMatrix;
use std::path::Path;

/// Write `m` as a Matrix Market pattern matrix; see the module doc. Fails (without writing)
/// if `to_mesh` does not have one entry per matrix vertex or maps outside
/// `0..n_mesh_vertices`.
pub fn write_visibility(
    path: &Path,
    m: &VisibilityMatrix,
    to_mesh: &[u32],
    n_mesh_vertices: usize,
) -> Result<()> {
    if to_mesh.len() != m.n_vertices {
        return Err(Error::invalid(
            "visibility matrix",
            format!(
                "to_mesh has {} entries but the matrix has {} vertices",
                to_mesh.len(),
                m.n_vertices
            ),
        )
        .with_path(path));
    }
    if let Some((b, &v)) = to_mesh
        .iter()
        .enumerate()
        .find(|(_, &v)| v as usize >= n_mesh_vertices)
    {
        return Err(Error::invalid(
            "visibility matrix",
            format!("boundary vertex {b} maps to mesh vertex {v}, but the mesh has {n_mesh_vertices} vertices"),
        )
        .with_path(path));
    }
    // Boundary vertices in increasing mesh id (rows are written in order).
    let mut order: Vec<u32> = (0..m.n_vertices as u32).collect();
    order.sort_unstable_by_key(|&b| (to_mesh[b as usize], b));
    crate::io::atomic::write_with(path, |w| {
        writeln!(w, "%%MatrixMarket matrix coordinate pattern general")?;
        writeln!(
            w,
            "% stardec visibility: row = tet-mesh vertex (1-based), column = candidate (1-based)"
        )?;
        writeln!(w, "{} {} {}", n_mesh_vertices, m.n_candidates, m.nnz())?;
        for &b in &order {
            let row = to_mesh[b as usize] as u64 + 1;
            for &c in m.seers_of(b as usize) {
                writeln!(w, "{} {}", row, c as u64 + 1)?;
            }
        }
        Ok(())
    })
}

/// A pattern matrix read back from Matrix Market: dimensions and 0-based `(row, column)`
/// entries in file order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pattern {
    pub rows: usize,
    pub cols: usize,
    pub entries: Vec<(u32, u32)>,
}

/// Read a `coordinate pattern general` Matrix Market file.
pub fn read_pattern(path: &Path) -> Result<Pattern> {
    let bytes = crate::io::read_bytes(path)?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| Error::parse(path, format!("byte {}", e.valid_up_to()), "not UTF-8 text"))?;
    let mut lines = text.lines().enumerate();
    let (_, header) = lines
        .next()
        .ok_or_else(|| Error::parse(path, "line 1", "empty file"))?;
    let h: Vec<String> = header
        .split_ascii_whitespace()
        .map(|t| t.to_ascii_lowercase())
        .collect();
    if h != [
        "%%matrixmarket",
        "matrix",
        "coordinate",
        "pattern",
        "general",
    ] {
        return Err(Error::parse(
            path,
            "line 1",
            format!(
                "expected \"%%MatrixMarket matrix coordinate pattern general\", found {header:?}"
            ),
        ));
    }
    let mut size: Option<(usize, usize, usize)> = None;
    let mut entries = Vec::new();
    for (ln, line) in lines {
        let loc = || format!("line {}", ln + 1);
        let line = line.trim();
        if line.is_empty() || line.starts_with('%') {
            continue;
        }
        let nums: Vec<&str> = line.split_ascii_whitespace().collect();
        let parse = |t: &str| -> Result<u64> {
            t.parse::<u64>()
                .map_err(|_| Error::parse(path, loc(), format!("bad integer {t:?}")))
        };
        match size {
            None => {
                if nums.len() != 3 {
                    return Err(Error::parse(path, loc(), "size line needs rows cols nnz"));
                }
                size = Some((
                    parse(nums[0])? as usize,
                    parse(nums[1])? as usize,
                    parse(nums[2])? as usize,
                ));
            }
            Some((r, c, _)) => {
                if nums.len() != 2 {
                    return Err(Error::parse(path, loc(), "entry needs row and column"));
                }
                let (i, j) = (parse(nums[0])?, parse(nums[1])?);
                if i == 0 || j == 0 || i as usize > r || j as usize > c {
                    return Err(Error::parse(
                        path,
                        loc(),
                        format!("entry ({i}, {j}) outside the {r} x {c} matrix (1-based)"),
                    ));
                }
                entries.push(((i - 1) as u32, (j - 1) as u32));
            }
        }
    }
    let (rows, cols, nnz) = size.ok_or_else(|| Error::parse(path, "end", "missing size line"))?;
    if entries.len() != nnz {
        return Err(Error::parse(
            path,
            "end",
            format!("size line announces {nnz} entries, found {}", entries.len()),
        ));
    }
    Ok(Pattern {
        rows,
        cols,
        entries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_mesh_ids() {
        // 3 boundary vertices (mesh ids 5, 1, 3 of 6), 2 candidates.
        let m = VisibilityMatrix::from_candidate_rows(3, &[vec![0u32, 2], vec![1, 2]]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("vis.mtx");
        write_visibility(&p, &m, &[5, 1, 3], 6).unwrap();
        let back = read_pattern(&p).unwrap();
        assert_eq!(back.rows, 6);
        assert_eq!(back.cols, 2);
        // Sorted by mesh row: mesh 1 (b1) seen by c1; mesh 3 (b2) by c0, c1; mesh 5 (b0) by c0.
        assert_eq!(back.entries, vec![(1, 1), (3, 0), (3, 1), (5, 0)]);
        assert!(write_visibility(&p, &m, &[5, 1], 6).is_err());
        assert!(write_visibility(&p, &m, &[5, 1, 9], 6).is_err());
    }

    #[test]
    fn reader_rejects_bad_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.mtx");
        std::fs::write(&p, "%%MatrixMarket matrix coordinate real general\n1 1 0\n").unwrap();
        assert!(read_pattern(&p).is_err());
        std::fs::write(
            &p,
            "%%MatrixMarket matrix coordinate pattern general\n2 2 1\n3 1\n",
        )
        .unwrap();
        let e = read_pattern(&p).unwrap_err().to_string();
        assert!(e.contains("line 3"), "{e}");
        std::fs::write(
            &p,
            "%%MatrixMarket matrix coordinate pattern general\n2 2 2\n1 1\n",
        )
        .unwrap();
        assert!(read_pattern(&p).is_err());
    }
}
