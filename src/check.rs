//! `stardec check`: re-verify a result directory from its files alone.
//!
//! What: every part of `parts.mesh` is certified star-shaped w.r.t. the guard position in
//! `result.json` (and its centre tested), exactly; every ball map in `param/` is verified
//! bijective (no inverted or flat tet, boundary on the sphere) and, when it was not refined,
//! shown to have the part's own boundary.
//!
//! Guarantee: the verdicts use exact predicates only and depend on nothing but the files; a
//! missing or malformed file is an error naming it, never a panic.
//!
//! Cost: O(tets · log) for the certificates, O(tets of the ball maps) for the maps.

use crate::error::{Error, Result};
use crate::param::VerifyReport;
use crate::result::{ResultFile, StoredParts};
use serde::Serialize;
use std::path::Path;

/// The verdict on one part.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PartCheck {
    pub part: usize,
    pub tets: usize,
    pub faces_checked: usize,
    /// Star-shaped w.r.t. its guard.
    pub certified: bool,
    /// Certified with the guard strictly inside the kernel.
    pub strict: bool,
    /// The centre lies strictly inside the kernel (`None`: not tested).
    pub centre_strict: Option<bool>,
}

/// The verdict on one ball map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BallMapCheck {
    pub part: usize,
    pub report: VerifyReport,
}

/// Everything [`check_dir`] found; serializes to the JSON `stardec check --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Every part certified and every ball map verified.
    pub ok: bool,
    pub parts: Vec<PartCheck>,
    pub ball_maps: Vec<BallMapCheck>,
}

/// Re-verify the result directory `dir` (see the module doc).
///
/// ```
/// use stardec::{check, output, pipeline, progress::Progress};
/// let dir = tempfile::tempdir().unwrap();
/// let (input, name) = pipeline::load_input("builtin:cube").unwrap();
/// let run = pipeline::run(input, &Default::default(), &Progress::hidden()).unwrap();
/// let out = output::OutputOptions { input_name: name, html: false, png: false, ..Default::default() };
/// output::write_run(dir.path(), &run, &out).unwrap();
/// let report = check::check_dir(dir.path()).unwrap();
/// assert!(report.ok);
/// assert_eq!((report.parts.len(), report.ball_maps.len()), (1, 1));
/// ```
pub fn check_dir(dir: &Path) -> Result<Report> {
    let result = ResultFile::read(dir)?;
    let stored = StoredParts::read(dir, &result)?;
    let certs = crate::decompose::certify_with_centres(
        &stored.mesh,
        &stored.part_of_tet,
        &stored.guard_position,
        &stored.centre,
    )?;
    let parts: Vec<PartCheck> = certs
        .iter()
        .enumerate()
        .map(|(k, c)| PartCheck {
            part: k,
            tets: c.tets,
            faces_checked: c.faces_checked,
            certified: c.certified,
            strict: c.strict,
            centre_strict: c.centre_strict,
        })
        .collect();
    let mut ok = parts.iter().all(|p| p.certified);
    let mut ball_maps = Vec::new();
    for p in result.param.iter().flatten() {
        let k = p.part as usize;
        if k >= certs.len() {
            return Err(Error::parse(
                dir.join("result.json"),
                "param",
                "entry without a valid part and guard_vertex",
            ));
        }
        let part = crate::io::read_tet_mesh(&dir.join(format!("param/part-{k}.mesh")))?;
        let ball = crate::io::read_tet_mesh(&dir.join(format!("param/part-{k}.ball.mesh")))?;
        if ball.tets != part.tets {
            return Err(Error::invalid(
                "ball map",
                format!(
                    "param/part-{k}.ball.mesh does not have the connectivity of param/part-{k}.mesh"
                ),
            ));
        }
        let mut rep = crate::param::verify_meshes(&part, &ball.positions, p.guard_vertex);
        // Without refinement the mapped mesh must have the part's own boundary (the cone
        // fallback replaces the part's tets: this is what makes it the same solid).
        if p.splits == 0 {
            let (own, _) = crate::pipeline::part_mesh(&stored.mesh, &stored.part_of_tet, k as u32);
            if let Err(e) = crate::param::same_boundary(&own, &part) {
                rep.ok = false;
                rep.problems
                    .push(format!("param/part-{k}.mesh does not cover part {k}: {e}"));
            }
        }
        ok &= rep.ok;
        ball_maps.push(BallMapCheck {
            part: k,
            report: rep,
        });
    }
    Ok(Report {
        ok,
        parts,
        ball_maps,
    })
}
