//! `result.json`, typed: [`ResultFile`] is what [`crate::output`] writes and what
//! [`crate::check`] and [`crate::output::param_dir`] read back.
//!
//! What: one struct per section of the file, fields in file order. The sections this crate
//! defines (input, stages, mesh, guards, decomposition summary, parts, ball maps) are typed
//! field by field; the reports a stage keeps for itself (skeleton and decomposition
//! statistics, the guard solver's report, coverage repair, column generation) are kept as
//! JSON values, with their wall-clock keys removed.
//!
//! Guarantee: for a file written by this version, [`ResultFile::from_json`] followed by
//! [`ResultFile::to_json`] gives the same bytes. Reading never panics: a malformed file is an
//! [`Error::Parse`] naming the file and line.
//!
//! Cost: O(file size).

use crate::decompose::{CentreSource, Certificate, GuardOrigin, PartEdge};
use crate::error::{Error, Result};
use crate::param::{Construction, Method};
use crate::pipeline::{InputKind, Stage, StageStatus};
use crate::skeleton::candidates::{CandidateStats, Provenance};
use crate::Point;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// The content of `result.json` (see the module doc).
///
/// ```
/// use stardec::result::ResultFile;
/// let text = br#"{"stardec": "0.1.0",
///   "input": {"name": "builtin:cube", "kind": "surface", "vertices": 8},
///   "stages": [{"stage": "validate", "status": "done"}],
///   "warnings": [],
///   "mesh": {"vertices": 8, "tets": 5, "boundary_vertices": 8, "boundary_triangles": 12,
///            "volume": 1.0, "genus": [0]}}"#;
/// let r = ResultFile::from_json(text, "result.json".as_ref()).unwrap();
/// assert_eq!(r.mesh.tets, 5);
/// assert!(r.parts.is_none());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResultFile {
    /// Version of stardec that wrote the file.
    pub stardec: String,
    pub input: InputSection,
    /// Every stage in order, with what happened to it.
    pub stages: Vec<StageEntry>,
    pub warnings: Vec<String>,
    /// The tet mesh the stages ran on.
    pub mesh: MeshSection,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skeleton: Option<SkeletonSection>,
    /// Guard candidate positions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidates: Option<Vec<Point>>,
    /// How each candidate was made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidate_provenance: Option<Vec<Provenance>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidate_stats: Option<CandidateStats>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visibility: Option<VisibilitySection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guards: Option<Vec<GuardEntry>>,
    /// The guard solver's report (`GuardSet` of [`crate::guard`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guarding: Option<Value>,
    /// The other solver's report when `auto` ran both.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guarding_alternative: Option<Value>,
    /// The column generation's report, when it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column_generation: Option<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<DecompositionSection>,
    /// One entry per part, in part id order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts: Option<Vec<PartEntry>>,
    /// Face-adjacent parts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part_graph: Option<Vec<PartEdge>>,
    /// One ball map per part, in part id order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub param: Option<Vec<ParamEntry>>,
}

/// `input`: what the run was given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputSection {
    /// File name or `builtin:NAME`.
    pub name: String,
    pub kind: InputKind,
    pub vertices: usize,
}

/// One entry of `stages`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageEntry {
    pub stage: Stage,
    pub status: StageStatus,
}

/// `mesh`: the tet mesh of the run (the input's, or the tetrahedralized surface).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshSection {
    pub vertices: usize,
    pub tets: usize,
    pub boundary_vertices: usize,
    pub boundary_triangles: usize,
    pub volume: f64,
    /// Genus of each boundary shell.
    pub genus: Vec<u32>,
}

/// `skeleton`: the curve skeleton.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkeletonSection {
    pub nodes: Vec<Point>,
    pub edges: Vec<[u32; 2]>,
    /// Independent cycles (edges − nodes + components).
    pub cycles: i64,
    /// The skeleton stage's counters (`SkeletonStats` of [`crate::skeleton`]).
    pub stats: Value,
}

/// `visibility`: size of the exact visibility matrix.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VisibilitySection {
    pub boundary_vertices: usize,
    pub candidates: usize,
    pub visible_pairs: usize,
    pub unseen_vertices: usize,
    /// Coverage repair's counters (`null` when it did not run).
    pub repair: Option<Value>,
}

/// One entry of `guards`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuardEntry {
    pub id: usize,
    /// Index into `candidates`.
    pub candidate: u32,
    pub position: Point,
}

/// `decomposition`: the summary of the star decomposition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecompositionSection {
    /// Vertices and tets of `parts.mesh`.
    pub vertices: usize,
    pub tets: usize,
    pub input_vertices: usize,
    pub input_tets: usize,
    pub new_vertices: usize,
    pub leftover_rounds: usize,
    pub all_certified: bool,
    /// The decomposition's counters ([`crate::decompose::Stats`]).
    pub stats: Value,
}

/// One entry of `parts`: a part's guard, centre, size and exact certificate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartEntry {
    pub id: u32,
    /// Vertex id of the guard in `parts.mesh`.
    pub guard: u32,
    pub guard_position: Point,
    pub guard_origin: GuardOrigin,
    pub centre: Point,
    pub centre_source: CentreSource,
    pub kernel_radius: f64,
    pub tets: usize,
    pub volume: f64,
    pub certified: bool,
    pub strict: bool,
    pub certificate: Certificate,
}

/// One entry of `param`: a part's ball map and its quality.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamEntry {
    pub part: u32,
    pub method: Method,
    pub success: bool,
    pub tets: usize,
    pub vertices: usize,
    /// Vertex id of the guard in `file` (the ball's centre).
    pub guard_vertex: u32,
    pub guard_position: Point,
    pub residuals: Value,
    pub initial_inverted: usize,
    pub initial_flat: usize,
    pub inverted: usize,
    pub flat: usize,
    pub sphere_error: f64,
    pub max_radius: f64,
    pub volume_ratio: Value,
    pub scaled_jacobian: Value,
    pub distortion: Value,
    pub construction: Construction,
    pub sources: usize,
    pub offset: f64,
    pub fixes: Value,
    /// Edges split to reach a bijective map (0: the part's own tets).
    pub splits: usize,
    /// The part in original coordinates, relative to the result directory.
    pub file: String,
    /// The part in ball coordinates (same connectivity and vertex order as `file`).
    pub ball_file: String,
}

/// Keys holding wall-clock measurements; removed from `result.json` (they go to
/// `timings.json`) so that the same input and options give byte-identical results.
const TIMING_KEYS: [&str; 7] = [
    "seconds",
    "step_seconds",
    "timings",
    "time",
    "total_seconds",
    "elapsed",
    "peak_rss_bytes",
];

fn strip_timings(v: &mut Value) {
    match v {
        Value::Object(m) => {
            for k in TIMING_KEYS {
                m.remove(k);
            }
            for (_, x) in m.iter_mut() {
                strip_timings(x);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(strip_timings),
        _ => {}
    }
}

/// `x` as JSON without its wall-clock keys (at any depth): how a stage's own report enters
/// [`ResultFile`].
pub fn report_value<T: Serialize>(x: &T) -> Value {
    let mut v = serde_json::to_value(x).unwrap_or(Value::Null);
    strip_timings(&mut v);
    v
}

impl ResultFile {
    /// Parse the bytes of a `result.json`; `path` only names the file in errors.
    pub fn from_json(bytes: &[u8], path: &Path) -> Result<ResultFile> {
        serde_json::from_slice(bytes).map_err(|e| {
            Error::parse(
                path,
                format!("line {}", e.line()),
                format!("not a stardec result: {e}"),
            )
        })
    }

    /// Read `DIR/result.json`.
    pub fn read(dir: &Path) -> Result<ResultFile> {
        let path = dir.join("result.json");
        ResultFile::from_json(&crate::io::read_bytes(&path)?, &path)
    }

    /// The bytes of `result.json`: pretty-printed, one trailing newline.
    pub fn to_json(&self) -> Result<Vec<u8>> {
        let mut bytes = serde_json::to_vec_pretty(self)
            .map_err(|e| Error::stage("output", format!("cannot serialize result.json: {e}")))?;
        bytes.push(b'\n');
        Ok(bytes)
    }

    /// Write `DIR/result.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        crate::io::atomic::write_bytes(&dir.join("result.json"), &self.to_json()?)
    }
}

/// The decomposition stored in a result directory: `parts.mesh`, the part of every tet, and
/// per part its guard vertex, guard position and centre (from `result.json`).
#[derive(Clone, Debug)]
pub struct StoredParts {
    pub mesh: crate::TetMesh,
    pub part_of_tet: Vec<u32>,
    pub guard_vertex: Vec<u32>,
    pub guard_position: Vec<Point>,
    pub centre: Vec<Point>,
}

impl StoredParts {
    /// Read `DIR/parts.mesh` and check it against the parts of `result` (`DIR/result.json`):
    /// every tet labelled with a part, every guard a vertex of the mesh.
    pub fn read(dir: &Path, result: &ResultFile) -> Result<StoredParts> {
        let rpath = dir.join("result.json");
        let bad = |m: String| Error::parse(&rpath, "parts", m);
        let parts = result
            .parts
            .as_ref()
            .ok_or_else(|| bad("no \"parts\" array (was the decomposition run?)".into()))?;
        let mesh_path = dir.join("parts.mesh");
        let mesh = crate::io::read_tet_mesh(&mesh_path)?;
        let labels = mesh
            .labels
            .as_ref()
            .ok_or_else(|| Error::parse(&mesh_path, "Tetrahedra", "tets carry no part labels"))?;
        let n = parts.len();
        let mut part_of_tet = Vec::with_capacity(labels.len());
        for (t, &l) in labels.iter().enumerate() {
            if l < 1 || l as usize > n {
                return Err(Error::parse(
                    &mesh_path,
                    format!("tet {t}"),
                    format!("part label {l} is not in 1..={n}"),
                ));
            }
            part_of_tet.push(l as u32 - 1);
        }
        let mut guard_vertex = Vec::with_capacity(n);
        for (k, p) in parts.iter().enumerate() {
            if p.guard as usize >= mesh.positions.len() {
                return Err(bad(format!("part {k}: no valid \"guard\" vertex id")));
            }
            guard_vertex.push(p.guard);
        }
        Ok(StoredParts {
            part_of_tet,
            guard_vertex,
            guard_position: parts.iter().map(|p| p.guard_position).collect(),
            centre: parts.iter().map(|p| p.centre).collect(),
            mesh,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timings_are_stripped_at_every_depth() {
        // The guard report's blocks carry `step_seconds` (wall clock): result.json must not.
        let mut v = serde_json::json!({
            "guarding": {"objective": 6, "blocks": [{"objective": 6, "step_seconds": [1.6, 0.0]}]},
            "seconds": 2.0,
            "parts": [{"id": 0, "timings": {"grow": 0.1}}]
        });
        strip_timings(&mut v);
        assert_eq!(
            v,
            serde_json::json!({
                "guarding": {"objective": 6, "blocks": [{"objective": 6}]},
                "parts": [{"id": 0}]
            })
        );
    }
}
