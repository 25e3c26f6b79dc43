//! Graphs as OBJ polylines: `v x y z` vertices and `l i j ...` lines (1-based, negative
//! relative indices accepted on reading; a line of k indices is k − 1 edges). Used for
//! curve skeletons and candidate graphs; any OBJ viewer shows them.
//!
//! Writing is atomic ([`super::atomic`]); reading never panics and names the file and line of
//! any fault. Cost: O(size).

use crate::error::{Error, Result};
use crate::math::Point;
use std::path::Path;

/// Write `points` and `edges` (0-based) as an OBJ polyline file, atomically.
pub fn write(path: &Path, points: &[Point], edges: &[[u32; 2]]) -> Result<()> {
    for (i, e) in edges.iter().enumerate() {
        if e.iter().any(|&v| v as usize >= points.len()) {
            return Err(Error::invalid(
                "polyline",
                format!(
                    "edge {i} {e:?} references a vertex beyond the {} points",
                    points.len()
                ),
            )
            .with_path(path));
        }
    }
    super::atomic::write_with(path, |w| {
        writeln!(
            w,
            "# stardec graph: {} vertices, {} edges",
            points.len(),
            edges.len()
        )?;
        for p in points {
            writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        for e in edges {
            writeln!(w, "l {} {}", e[0] + 1, e[1] + 1)?;
        }
        Ok(())
    })
}

/// Write a skeleton (nodes and edges).
pub fn write_skeleton(path: &Path, skeleton: &crate::skeleton::Skeleton) -> Result<()> {
    write(path, &skeleton.nodes, &skeleton.edges)
}

/// Read an OBJ polyline file: its vertices and its edges (0-based, in file order).
pub fn read(path: &Path) -> Result<(Vec<Point>, Vec<[u32; 2]>)> {
    let bytes = super::read_bytes(path)?;
    parse(path, &bytes)
}

/// Parse OBJ polyline text; `path` is used in error messages only.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<(Vec<Point>, Vec<[u32; 2]>)> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| Error::parse(path, format!("byte {}", e.valid_up_to()), "not UTF-8 text"))?;
    let mut pts: Vec<Point> = Vec::new();
    let mut edges: Vec<[u32; 2]> = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let loc = || format!("line {}", ln + 1);
        let line = line.split('#').next().unwrap_or("");
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for c in &mut p {
                    let tok = it
                        .next()
                        .ok_or_else(|| Error::parse(path, loc(), "vertex needs 3 coordinates"))?;
                    *c = tok
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            Error::parse(path, loc(), format!("bad coordinate {tok:?}"))
                        })?;
                }
                pts.push(p);
            }
            Some("l") => {
                let mut idx = Vec::new();
                for tok in it {
                    let s = tok.split('/').next().unwrap_or("");
                    let i: i64 = s
                        .parse()
                        .map_err(|_| Error::parse(path, loc(), format!("bad index {tok:?}")))?;
                    let n = pts.len() as i64;
                    let v = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || v < 0 || v >= n {
                        return Err(Error::parse(
                            path,
                            loc(),
                            format!("vertex index {i} out of range (1..={n} defined so far)"),
                        ));
                    }
                    idx.push(v as u32);
                }
                if idx.len() < 2 {
                    return Err(Error::parse(path, loc(), "line with fewer than 2 vertices"));
                }
                for w in idx.windows(2) {
                    edges.push([w[0], w[1]]);
                }
            }
            _ => {}
        }
    }
    Ok((pts, edges))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("g.obj");
        let pts = vec![[0.0, 0.0, 0.0], [1.0, 0.1, -2.5], [0.1 + 0.2, 1e-300, 3.0]];
        let edges = vec![[0, 1], [1, 2]];
        write(&p, &pts, &edges).unwrap();
        let (q, e) = read(&p).unwrap();
        assert_eq!(q, pts);
        assert_eq!(e, edges);
        let (_, e) = parse(&p, b"v 0 0 0\nv 1 0 0\nv 2 0 0\nl 1 2 -1\n").unwrap();
        assert_eq!(e, vec![[0, 1], [1, 2]]);
        let err = parse(&p, b"v 0 0 0\nl 1 5\n").unwrap_err().to_string();
        assert!(
            err.contains("line 2") && err.contains("out of range"),
            "{err}"
        );
        let err = parse(&p, b"v 0 nan 0\n").unwrap_err().to_string();
        assert!(err.contains("line 1"), "{err}");
        assert!(write(&p, &pts, &[[0, 3]]).is_err());
    }
}
