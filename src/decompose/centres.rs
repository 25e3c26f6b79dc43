//! Step 11 of [`decompose`](super::decompose()): the centre of every part, the final audit,
//! and the [`Decomposition`].
//!
//! What: the guards with tets become parts `0..`, in guard order. Each part's centre is the
//! Chebyshev centre of its kernel (LP, HiGHS) when the exact test accepts it (strictly inside
//! every boundary face and inside the part), otherwise the guard when it is strict, otherwise
//! the centre a step verified earlier; the ball map needs such a point. Then every part is
//! audited again, exactly, with its centre.
//!
//! Guarantee: a part without a verified centre, or failing the audit, is an error (never
//! expected), not a silently wrong result.
//!
//! Cost: one small LP per part, O(tets) exact tests for the audit, O(tets) for the part
//! graph.

use super::certify::{self, Certificate};
use super::merge;
use super::run::Run;
use super::{CentreSource, Decomposition, Part, PartEdge};
use crate::error::{Error, Result};
use crate::kernel;
use crate::mesh::{pairwise_sum, tet_volume, triangle_area, Point, NONE};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

/// The parts: the guards with tets, in guard order.
struct Numbering {
    /// Guard → its part, or `NONE` (no tets).
    part_of_guard: Vec<u32>,
    /// Part → its guard.
    guard_of_part: Vec<usize>,
    /// Part of each tet.
    part_of_tet: Vec<u32>,
}

impl Run<'_> {
    /// Step 11 and the result (see the module doc).
    pub(super) fn finish(mut self) -> Result<Decomposition> {
        let t = Instant::now();
        let num = self.numbering();
        let np = num.guard_of_part.len();
        let positions: Vec<Point> = num
            .guard_of_part
            .iter()
            .map(|&k| self.metas[k].position)
            .collect();
        let tets_of = merge::part_tets(&num.part_of_tet, np);
        let centre_list = self.centres(&num, &positions, &tets_of);
        let mut centres = Vec::with_capacity(np);
        for (p, c) in centre_list.iter().enumerate() {
            match c {
                Some((x, _, _)) => centres.push(*x),
                None => {
                    return Err(Error::stage(
                        "decompose",
                        format!(
                            "internal: part {p} has no verified point strictly inside its kernel"
                        ),
                    ))
                }
            }
        }
        let certs = certify::audit(
            &self.ed.mesh,
            &self.ed.neighbors,
            &num.part_of_tet,
            &positions,
            Some(&centres),
        );
        self.timings.centres = t.elapsed().as_secs_f64();
        if let Some(c) = certs
            .iter()
            .find(|c| !c.certified || c.centre_strict != Some(true))
        {
            return Err(Error::stage(
                "decompose",
                format!("internal: final audit failed for part {}: {c:?}", c.part),
            ));
        }
        let parts = self.parts(&num, &positions, &tets_of, &centre_list, certs);
        let part_graph = self.part_graph(&num.part_of_tet);
        let guard_part = self.guard_parts(&num.part_of_guard);
        self.timings.total = self.start.elapsed().as_secs_f64();
        let parent = (0..self.ed.mesh.tets.len() as u32)
            .map(|t| self.ed.origin(t))
            .collect();
        Ok(Decomposition {
            input_vertices: self.ed.input_vertices(),
            parent,
            mesh: self.ed.mesh,
            part_of_tet: num.part_of_tet,
            parts,
            part_graph,
            guard_part,
            leftover_rounds: self.stats.global_rounds + self.stats.local_rounds,
            stats: self.stats,
            timings: self.timings,
        })
    }

    /// The guards with tets become parts `0..`, in guard order.
    fn numbering(&self) -> Numbering {
        let sizes = self.part_sizes();
        let mut part_of_guard = vec![NONE; self.metas.len()];
        let mut guard_of_part: Vec<usize> = Vec::new();
        for k in 0..self.metas.len() {
            if sizes[k] > 0 {
                part_of_guard[k] = guard_of_part.len() as u32;
                guard_of_part.push(k);
            }
        }
        let part_of_tet = self
            .colour
            .iter()
            .map(|&c| part_of_guard[c as usize])
            .collect();
        Numbering {
            part_of_guard,
            guard_of_part,
            part_of_tet,
        }
    }

    /// The centre of every part (point, source, LP radius), `None` when none is verified
    /// (see the module doc); `positions` are the parts' guards, `tets_of` their tets.
    fn centres(
        &self,
        num: &Numbering,
        positions: &[Point],
        tets_of: &[Vec<u32>],
    ) -> Vec<Option<(Point, CentreSource, f64)>> {
        let (ed, part_of_tet) = (&self.ed, &num.part_of_tet);
        let pre = certify::audit(&ed.mesh, &ed.neighbors, part_of_tet, positions, None);
        (0..num.guard_of_part.len())
            .into_par_iter()
            .map(|p| {
                let faces = certify::boundary_faces(&ed.mesh, &ed.neighbors, &tets_of[p], |tt| {
                    part_of_tet[tt as usize] == p as u32
                });
                let lp = if self.opts.chebyshev {
                    kernel::verified_centre(&ed.mesh, &faces, &tets_of[p])
                } else {
                    None
                };
                match lp {
                    Some((x, r)) => Some((x, CentreSource::Chebyshev, r)),
                    None if pre[p].strict => Some((positions[p], CentreSource::Guard, 0.0)),
                    None => self.metas[num.guard_of_part[p]].centre,
                }
            })
            .collect()
    }

    /// The parts with their guards, centres, sizes and certificates.
    fn parts(
        &self,
        num: &Numbering,
        positions: &[Point],
        tets_of: &[Vec<u32>],
        centres: &[Option<(Point, CentreSource, f64)>],
        certs: Vec<Certificate>,
    ) -> Vec<Part> {
        num.guard_of_part
            .iter()
            .zip(certs)
            .enumerate()
            .map(|(p, (&k, certificate))| {
                let vols: Vec<f64> = tets_of[p]
                    .iter()
                    .map(|&tt| {
                        let c = self.ed.mesh.corners(tt as usize);
                        tet_volume(c[0], c[1], c[2], c[3])
                    })
                    .collect();
                let (centre, source, radius) =
                    centres[p].unwrap_or((positions[p], CentreSource::Guard, 0.0));
                let m = &self.metas[k];
                Part {
                    id: p as u32,
                    guard_vertex: m.vertex,
                    guard_position: m.position,
                    origin: m.origin,
                    centre,
                    centre_source: source,
                    kernel_radius: radius,
                    tets: tets_of[p].len(),
                    volume: pairwise_sum(&vols),
                    certificate,
                }
            })
            .collect()
    }

    /// Adjacent parts (`a < b`, ascending) with their shared faces and area.
    fn part_graph(&self, part_of_tet: &[u32]) -> Vec<PartEdge> {
        let mesh = &self.ed.mesh;
        let mut graph: BTreeMap<(u32, u32), (usize, f64)> = BTreeMap::new();
        for (tt, nb) in self.ed.neighbors.iter().enumerate() {
            let a = part_of_tet[tt];
            for i in 0..4 {
                let n = nb[i];
                if n == NONE || (n as usize) < tt {
                    continue;
                }
                let b = part_of_tet[n as usize];
                if a != b {
                    let f = mesh.face(tt, i);
                    let area = triangle_area([
                        &mesh.positions[f[0] as usize],
                        &mesh.positions[f[1] as usize],
                        &mesh.positions[f[2] as usize],
                    ]);
                    let e = graph.entry((a.min(b), a.max(b))).or_insert((0, 0.0));
                    e.0 += 1;
                    e.1 += area;
                }
            }
        }
        graph
            .into_iter()
            .map(|((a, b), (faces, area))| PartEdge { a, b, faces, area })
            .collect()
    }

    /// For each input guard, the part it ended in (following merges), or `None`.
    fn guard_parts(&self, part_of_guard: &[u32]) -> Vec<Option<u32>> {
        self.input_meta
            .iter()
            .map(|m| {
                let mut k = (*m)? as usize;
                let mut hops = 0;
                while let Some(j) = self.metas[k].merged_into {
                    k = j as usize;
                    hops += 1;
                    if hops > self.metas.len() {
                        return None;
                    }
                }
                let id = part_of_guard[k];
                (id != NONE).then_some(id)
            })
            .collect()
    }
}
