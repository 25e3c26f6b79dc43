//! Inserting the pole of a ball map (the point sent to the origin) into a part.
//!
//! What it computes: the exact location of a point `p` in a part — the first tet (in index
//! order) whose closed region contains `p`, classified by the number of its face planes
//! through `p` (exact [`orient3d`]) — and the part with `p` made a vertex: strictly inside a
//! tet, that tet is split 1 → 4; strictly inside a face, both tets on it are split 1 → 3;
//! strictly inside an edge, every tet around the edge is split 1 → 2; at a vertex, nothing
//! changes. The new vertex is appended (id `part.positions.len()`); children keep their
//! parent's other vertices and are checked positively oriented with the exact predicate.
//!
//! Guarantees: deterministic (a pure function of the part and `p`), so
//! [`super::verify()`] replays the insertion and compares the recorded [`PoleSite`]; a point
//! outside the part, or a non-finite one, is an error. A point on the part's boundary is
//! inserted like any other, and rejected afterwards by the part validation (the pole must be
//! strictly inside the kernel).
//!
//! Cost: O(n) exact predicates for `n` tets (a bounding-box test first), O(n) for the split.

use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::mesh::{Point, TetMesh, TET_FACES};
use serde::{Deserialize, Serialize};

/// Where the pole of a ball map sits in the part (ids are the part's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PoleSite {
    /// The pole is vertex `0` of the part; nothing was inserted.
    Vertex(u32),
    /// Inserted strictly inside tet `0` (split 1 → 4).
    Tet(u32),
    /// Inserted strictly inside local face `face` of tet `tet`, an interior face (both tets
    /// on it split 1 → 3).
    Face { tet: u32, face: u8 },
    /// Inserted strictly inside the edge `(a, b)`, `a < b` (every tet around it split 1 → 2).
    Edge { a: u32, b: u32 },
}

/// A part with its pole made a vertex.
#[derive(Clone, Debug)]
pub(crate) struct WithPole {
    pub mesh: TetMesh,
    /// Part tet containing each tet of `mesh`.
    pub parent: Vec<u32>,
    /// Id of the pole in `mesh`.
    pub pole: u32,
    pub site: PoleSite,
}

/// Locate `p` in `part` and make it a vertex (see the module doc).
pub(crate) fn insert_pole(part: &TetMesh, p: &Point) -> Result<WithPole> {
    if p.iter().any(|c| !c.is_finite()) {
        return Err(Error::invalid(
            "pole",
            format!("the pole {p:?} has a non-finite coordinate"),
        ));
    }
    crate::mesh::validate::check_tet_indices(part)?;
    let inside_box = |t: &[u32; 4]| {
        (0..3).all(|k| {
            let lo = t
                .iter()
                .map(|&v| part.positions[v as usize][k])
                .fold(f64::INFINITY, f64::min);
            let hi = t
                .iter()
                .map(|&v| part.positions[v as usize][k])
                .fold(f64::NEG_INFINITY, f64::max);
            lo <= p[k] && p[k] <= hi
        })
    };
    let mut found = None;
    for (t, tet) in part.tets.iter().enumerate() {
        if !inside_box(tet) {
            continue;
        }
        let mut zeros = [false; 4];
        let mut outside = false;
        for i in 0..4 {
            let f = TET_FACES[i];
            let q = |k: usize| &part.positions[tet[f[k]] as usize];
            match orient3d(q(0), q(1), q(2), p) {
                Sign::Positive => {
                    outside = true;
                    break;
                }
                Sign::Zero => zeros[i] = true,
                Sign::Negative => {}
            }
        }
        if !outside {
            found = Some((t, zeros));
            break;
        }
    }
    let Some((t, zeros)) = found else {
        return Err(Error::invalid(
            "pole",
            format!("the pole {p:?} is not inside the part (no tet contains it)"),
        ));
    };
    let tet = part.tets[t];
    let nz = zeros.iter().filter(|&&z| z).count();
    let nv = part.positions.len() as u32;
    let mut mesh = part.clone();
    let mut parent: Vec<u32> = (0..part.tets.len() as u32).collect();
    // Replace, in each listed tet, each listed local vertex by the pole (first child in place).
    let split = |mesh: &mut TetMesh, parent: &mut Vec<u32>, t: usize, locals: &[usize]| {
        let old = mesh.tets[t];
        for (k, &i) in locals.iter().enumerate() {
            let mut c = old;
            c[i] = nv;
            if k == 0 {
                mesh.tets[t] = c;
            } else {
                mesh.tets.push(c);
                parent.push(t as u32);
            }
        }
    };
    let site = match nz {
        0 => {
            mesh.positions.push(*p);
            split(&mut mesh, &mut parent, t, &[0, 1, 2, 3]);
            PoleSite::Tet(t as u32)
        }
        1 => {
            let i = zeros.iter().position(|&z| z).unwrap_or(0);
            let f = part.face(t, i);
            let mut fs = f;
            fs.sort_unstable();
            mesh.positions.push(*p);
            split(&mut mesh, &mut parent, t, &others(i));
            // The tet on the other side, if any (a boundary face leaves the pole on the
            // boundary: rejected by the caller's validation).
            if let Some((n, j)) = part.tets.iter().enumerate().find_map(|(n, _)| {
                if n == t {
                    return None;
                }
                let j = (0..4).find(|&j| {
                    let mut g = part.face(n, j);
                    g.sort_unstable();
                    g == fs
                })?;
                Some((n, j))
            }) {
                split(&mut mesh, &mut parent, n, &others(j));
            }
            PoleSite::Face {
                tet: t as u32,
                face: i as u8,
            }
        }
        2 => {
            // The two planes through p share the edge of the two other vertices.
            let kl: Vec<usize> = (0..4).filter(|&k| !zeros[k]).collect();
            let (a, b) = (tet[kl[0]].min(tet[kl[1]]), tet[kl[0]].max(tet[kl[1]]));
            mesh.positions.push(*p);
            let around: Vec<usize> = part
                .tets
                .iter()
                .enumerate()
                .filter(|(_, o)| o.contains(&a) && o.contains(&b))
                .map(|(n, _)| n)
                .collect();
            for n in around {
                let o = part.tets[n];
                let ka = o.iter().position(|&x| x == a).unwrap_or(0);
                let kb = o.iter().position(|&x| x == b).unwrap_or(0);
                split(&mut mesh, &mut parent, n, &[kb, ka]);
            }
            PoleSite::Edge { a, b }
        }
        _ => {
            // Three face planes through p meet only at their common vertex.
            let k = (0..4).find(|&k| !zeros[k]).unwrap_or(0);
            let v = tet[k];
            return Ok(WithPole {
                mesh,
                parent,
                pole: v,
                site: PoleSite::Vertex(v),
            });
        }
    };
    for (c, tet) in mesh.tets.iter().enumerate() {
        if !tet.contains(&nv) {
            continue;
        }
        let q = |k: usize| &mesh.positions[tet[k] as usize];
        if orient3d(q(0), q(1), q(2), q(3)) != Sign::Positive {
            return Err(Error::invalid(
                "pole",
                format!(
                    "inserting the pole {p:?} ({site:?}) would make tet {c} {tet:?} not positively oriented"
                ),
            ));
        }
    }
    Ok(WithPole {
        mesh,
        parent,
        pole: nv,
        site,
    })
}

/// The three local vertices other than `i`.
#[inline]
fn others(i: usize) -> [usize; 3] {
    match i {
        0 => [1, 2, 3],
        1 => [0, 2, 3],
        2 => [0, 1, 3],
        _ => [0, 1, 2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_tets() -> TetMesh {
        // Two tets sharing face (1, 2, 3).
        TetMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
            tets: vec![[0, 1, 2, 3], [1, 2, 3, 4]],
            labels: None,
        }
    }

    fn volume(m: &TetMesh) -> f64 {
        m.volume()
    }

    #[test]
    fn sites_are_classified_exactly_and_children_fill_the_parent() {
        let m = two_tets();
        let v0 = volume(&m);
        let w = insert_pole(&m, &[0.1, 0.1, 0.1]).unwrap();
        assert_eq!(w.site, PoleSite::Tet(0));
        assert_eq!(w.mesh.tets.len(), 5);
        assert_eq!(w.pole, 5);
        assert!((volume(&w.mesh) - v0).abs() < 1e-15);
        // On the shared face (x + y + z = 1).
        let w = insert_pole(&m, &[0.25, 0.25, 0.5]).unwrap();
        assert!(
            matches!(w.site, PoleSite::Face { tet: 0, .. }),
            "{:?}",
            w.site
        );
        assert_eq!(w.mesh.tets.len(), 6);
        assert_eq!(w.parent, vec![0, 1, 0, 0, 1, 1]);
        assert!((volume(&w.mesh) - v0).abs() < 1e-15);
        // On the shared edge (1, 2).
        let w = insert_pole(&m, &[0.5, 0.5, 0.0]).unwrap();
        assert_eq!(w.site, PoleSite::Edge { a: 1, b: 2 });
        assert_eq!(w.mesh.tets.len(), 4);
        assert!((volume(&w.mesh) - v0).abs() < 1e-15);
        // At a vertex.
        let w = insert_pole(&m, &[0.0, 0.0, 1.0]).unwrap();
        assert_eq!(w.site, PoleSite::Vertex(3));
        assert_eq!(w.mesh.tets, m.tets);
        // Outside.
        let e = insert_pole(&m, &[2.0, 0.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("not inside the part"), "{e}");
        let e = insert_pole(&m, &[f64::NAN, 0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
        // Every child is conforming: the refined mesh has a valid adjacency with the same
        // boundary area.
        let w = insert_pole(&m, &[0.25, 0.25, 0.5]).unwrap();
        let adj = w.mesh.adjacency().unwrap();
        assert_eq!(adj.boundary_faces.len(), 6);
    }
}
