//! The pipeline as one library call per stage group, shared by every CLI command.
//!
//! [`prepare`] turns whatever the user gave (a surface or a tet mesh) into a validated,
//! positively oriented [`TetMesh`] whose boundary vertices keep the input's ids: a surface is
//! validated (an inside-out one is flipped, with a warning) and tetrahedralized with its
//! boundary preserved; a tet mesh is validated (an all-negative one is reoriented, with a
//! warning) and never renumbered.
//!
//! Cost: validation O(n log n); tetrahedralization as TetGen (roughly O(n log n) in the
//! output size).

use crate::error::Result;
use crate::io::Input;
use crate::mesh::validate::{self, SurfaceReport, TetReport};
use crate::mesh::{Surface, TetMesh};
use crate::tetrahedralize;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What the user's file held.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    Surface,
    TetMesh,
}

/// A validated tet mesh ready for the later stages, and what was learnt on the way.
#[derive(Clone, Debug)]
pub struct Prepared {
    pub kind: InputKind,
    /// The input surface (validated, outward) when the input was a surface.
    pub surface: Option<Surface>,
    pub surface_report: Option<SurfaceReport>,
    pub mesh: TetMesh,
    pub tet_report: TetReport,
    /// Number of vertices of the input file (surface or tet mesh); the mesh keeps them as
    /// its first vertices, in order.
    pub input_vertices: usize,
    pub warnings: Vec<String>,
    /// Seconds spent validating and tetrahedralizing.
    pub seconds_validate: f64,
    pub seconds_tetrahedralize: f64,
}

/// Validate the input and, for a surface, tetrahedralize it (see the module doc).
pub fn prepare(input: Input, tet_options: &tetrahedralize::Options) -> Result<Prepared> {
    prepare_with_progress(input, tet_options, &Progress::hidden())
}

/// [`prepare`] with spinners for validation and tetrahedralization on `progress`.
pub fn prepare_with_progress(
    input: Input,
    tet_options: &tetrahedralize::Options,
    progress: &Progress,
) -> Result<Prepared> {
    let t0 = Instant::now();
    match input {
        Input::Surface(mut s) => {
            let report = progress.spin("validate", || validate::surface(&mut s))?;
            let mut warnings = report.warnings.clone();
            let seconds_validate = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let mut mesh = progress.spin("tetrahedralize", || {
                tetrahedralize::tetrahedralize(&s, tet_options)
            })?;
            let seconds_tetrahedralize = t1.elapsed().as_secs_f64();
            let t2 = Instant::now();
            let tet_report = validate::tet_mesh_with(
                &mut mesh,
                &validate::TetOptions {
                    // The boundary is the validated input surface, already checked.
                    boundary_self_intersection: false,
                },
            )?;
            warnings.extend(tet_report.warnings.iter().cloned());
            Ok(Prepared {
                kind: InputKind::Surface,
                input_vertices: s.positions.len(),
                surface: Some(s),
                surface_report: Some(report),
                mesh,
                tet_report,
                warnings,
                seconds_validate: seconds_validate + t2.elapsed().as_secs_f64(),
                seconds_tetrahedralize,
            })
        }
        Input::Tets(mut mesh) => {
            let tet_report = progress.spin("validate", || validate::tet_mesh(&mut mesh))?;
            Ok(Prepared {
                kind: InputKind::TetMesh,
                input_vertices: mesh.positions.len(),
                surface: None,
                surface_report: None,
                warnings: tet_report.warnings.clone(),
                mesh,
                tet_report,
                seconds_validate: t0.elapsed().as_secs_f64(),
                seconds_tetrahedralize: 0.0,
            })
        }
    }
}

// ---------------------------------------------------------------------------------------
// The whole pipeline.
// ---------------------------------------------------------------------------------------

use crate::decompose::{self, Decomposition};
use crate::guard::{self, GuardSet};
use crate::mesh::BoundarySurface;
use crate::param::{self, BallMap};
use crate::progress::Progress;
use crate::skeleton::{self, Candidates, RepairStats, Skeleton};
use crate::visibility::{self, VisibilityMatrix};
use crate::Point;
use rayon::prelude::*;

/// The stages of [`run`], in order.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    Validate,
    Tetrahedralize,
    Skeleton,
    Candidates,
    Visibility,
    Guard,
    Decompose,
    Param,
}

impl Stage {
    /// All stages in pipeline order.
    pub const ALL: [Stage; 8] = [
        Stage::Validate,
        Stage::Tetrahedralize,
        Stage::Skeleton,
        Stage::Candidates,
        Stage::Visibility,
        Stage::Guard,
        Stage::Decompose,
        Stage::Param,
    ];

    /// The stage's name as printed and written.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Validate => "validate",
            Stage::Tetrahedralize => "tetrahedralize",
            Stage::Skeleton => "skeleton",
            Stage::Candidates => "candidates",
            Stage::Visibility => "visibility",
            Stage::Guard => "guard",
            Stage::Decompose => "decompose",
            Stage::Param => "param",
        }
    }
}

/// What happened to a stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StageStatus {
    Done,
    /// Not needed for this input (e.g. tetrahedralizing a tet mesh).
    Skipped,
    /// Not run (the run was asked to stop earlier).
    NotRun,
}

/// One stage's record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    pub stage: Stage,
    pub status: StageStatus,
    pub seconds: f64,
    /// Peak resident memory of the process during the stage (bytes; Linux; see
    /// [`crate::memory`]). Validation and tetrahedralization share one measurement.
    #[serde(default)]
    pub peak_rss_bytes: Option<u64>,
}

/// How guards are chosen in [`run`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum GuardMethod {
    /// The best that finishes: the exact ILP within the time limit; if it is not proven
    /// optimal by then, HILP too, keeping the smaller cover and the better bound.
    #[default]
    Auto,
    Greedy,
    Ilp,
    Hilp,
}

impl std::str::FromStr for GuardMethod {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<GuardMethod> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(GuardMethod::Auto),
            "greedy" => Ok(GuardMethod::Greedy),
            "ilp" => Ok(GuardMethod::Ilp),
            "hilp" => Ok(GuardMethod::Hilp),
            other => Err(crate::Error::Option(format!(
                "unknown guard method {other:?} (expected auto, greedy, ilp or hilp)"
            ))),
        }
    }
}

/// Options of every stage of [`run`]; the defaults are every stage's own, with column
/// generation on.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub tetrahedralize: tetrahedralize::Options,
    pub skeleton: skeleton::Options,
    pub candidates: skeleton::CandidateOptions,
    pub repair: skeleton::RepairOptions,
    pub visibility: visibility::Options,
    pub guard_method: GuardMethod,
    /// Options of the guard solver; `method` is set from `guard_method`.
    pub guard: guard::Options,
    /// Column generation after the fixed candidates (new interior candidates priced by the
    /// LP's duals, [`guard::colgen`]; the CLI's `--candidates generated`, the default);
    /// `None`: the fixed candidate set only.
    pub column_generation: Option<guard::ColgenOptions>,
    pub decompose: decompose::Options,
    pub param: param::Options,
    /// Last stage to run (`None`: all).
    pub until: Option<Stage>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            tetrahedralize: Default::default(),
            skeleton: Default::default(),
            candidates: Default::default(),
            repair: Default::default(),
            visibility: Default::default(),
            guard_method: Default::default(),
            guard: Default::default(),
            column_generation: Some(guard::ColgenOptions::default()),
            decompose: Default::default(),
            param: Default::default(),
            until: None,
        }
    }
}

/// The ball map of one part, with the part's own mesh (local vertex order).
#[derive(Clone, Debug)]
pub struct PartMap {
    pub part: u32,
    /// The part's tets over local vertex ids (increasing decomposition-mesh id order).
    pub mesh: TetMesh,
    /// Local vertex id → decomposition-mesh vertex id.
    pub global_vertex: Vec<u32>,
    /// Local id of the guard vertex.
    pub guard_vertex: u32,
    pub map: BallMap,
}

/// Everything [`run`] computed. Stages that were not run are `None`.
#[derive(Clone, Debug)]
pub struct Run {
    pub prepared: Prepared,
    /// The boundary of the prepared tet mesh (compact ids, maps to mesh ids).
    pub boundary: BoundarySurface,
    pub skeleton: Option<Skeleton>,
    pub candidates: Option<Candidates>,
    /// Visibility of boundary vertices (rows) from candidates (columns), after repair.
    pub visibility: Option<VisibilityMatrix>,
    pub repair: Option<RepairStats>,
    pub guards: Option<GuardSet>,
    /// What column generation did (when it ran).
    pub column_generation: Option<guard::ColgenReport>,
    /// For [`GuardMethod::Auto`]: the other cover computed (HILP when ILP was cut short).
    pub guards_alternative: Option<GuardSet>,
    pub decomposition: Option<Decomposition>,
    pub ball_maps: Option<Vec<PartMap>>,
    pub stages: Vec<StageRecord>,
}

impl Run {
    /// Positions of the chosen guards.
    pub fn guard_points(&self) -> Vec<Point> {
        match (&self.guards, &self.candidates) {
            (Some(g), Some(c)) => g.guards.iter().map(|&i| c.points[i as usize]).collect(),
            _ => Vec::new(),
        }
    }

    /// Seconds spent in `stage` (0 when not run).
    pub fn seconds(&self, stage: Stage) -> f64 {
        self.stages
            .iter()
            .find(|r| r.stage == stage)
            .map_or(0.0, |r| r.seconds)
    }
}

/// Run every stage (up to `opts.until`) on `input`. See the crate doc for the pipeline.
///
/// ```
/// use stardec::{pipeline, progress::Progress};
/// let (input, _name) = pipeline::load_input("builtin:l-block").unwrap();
/// let run = pipeline::run(input, &Default::default(), &Progress::hidden()).unwrap();
/// let parts = &run.decomposition.as_ref().unwrap().parts;
/// assert!(parts.iter().all(|p| p.certificate.certified));
/// assert!(run.ball_maps.unwrap().iter().all(|m| m.map.success));
/// ```
pub fn run(input: Input, opts: &RunOptions, progress: &Progress) -> Result<Run> {
    let until = opts.until.unwrap_or(Stage::Param);
    let wants = |s: Stage| s <= until;
    // Validation and tetrahedralization both run in `prepare`: one peak measurement for both.
    crate::memory::reset_peak();
    let prepared = prepare_with_progress(input, &opts.tetrahedralize, progress)?;
    let peak_prepare = crate::memory::peak_rss();
    let surface_input = prepared.kind == InputKind::Surface;
    let mut stages = vec![
        StageRecord {
            stage: Stage::Validate,
            status: StageStatus::Done,
            seconds: prepared.seconds_validate,
            peak_rss_bytes: peak_prepare,
        },
        StageRecord {
            stage: Stage::Tetrahedralize,
            status: if surface_input {
                StageStatus::Done
            } else {
                StageStatus::Skipped
            },
            seconds: prepared.seconds_tetrahedralize,
            peak_rss_bytes: peak_prepare.filter(|_| surface_input),
        },
    ];
    crate::memory::reset_peak();
    // Every later stage: its time and the peak since the previous record.
    let mut record = |stage: Stage, status: StageStatus, seconds: f64| {
        let peak_rss_bytes = if status == StageStatus::Done {
            crate::memory::peak_rss()
        } else {
            None
        };
        stages.push(StageRecord {
            stage,
            status,
            seconds,
            peak_rss_bytes,
        });
        crate::memory::reset_peak();
    };
    let adjacency = prepared.mesh.adjacency()?;
    let boundary = prepared.mesh.boundary(&adjacency);
    let mut out = Run {
        prepared,
        boundary,
        skeleton: None,
        candidates: None,
        visibility: None,
        repair: None,
        guards: None,
        column_generation: None,
        guards_alternative: None,
        decomposition: None,
        ball_maps: None,
        stages: Vec::new(),
    };

    // Skeleton.
    let src = opts.candidates.source;
    let needs_skeleton = !matches!(src, skeleton::CandidateSource::TetVertices);
    if wants(Stage::Skeleton) && needs_skeleton {
        let t = Instant::now();
        out.skeleton = Some(skeleton::skeletonize(
            &out.boundary.surface,
            &opts.skeleton,
            progress,
        )?);
        record(
            Stage::Skeleton,
            StageStatus::Done,
            t.elapsed().as_secs_f64(),
        );
    } else {
        record(
            Stage::Skeleton,
            if wants(Stage::Skeleton) {
                StageStatus::Skipped
            } else {
                StageStatus::NotRun
            },
            0.0,
        );
    }

    // Candidates and visibility (with coverage repair).
    if wants(Stage::Candidates) {
        let t = Instant::now();
        let tets = skeleton::TetInput {
            mesh: &out.prepared.mesh,
            surface_to_mesh: &out.boundary.to_mesh,
        };
        let mut cands = skeleton::candidates(
            &out.boundary.surface,
            out.skeleton.as_ref(),
            Some(&tets),
            &opts.candidates,
            progress,
        )?;
        let t_cand = t.elapsed().as_secs_f64();
        record(Stage::Candidates, StageStatus::Done, t_cand);
        if wants(Stage::Visibility) {
            let t = Instant::now();
            let (matrix, repair) = skeleton::ensure_coverage(
                &out.boundary.surface,
                &mut cands,
                Some(&tets),
                &opts.repair,
                progress,
            )?;
            out.visibility = Some(matrix);
            out.repair = Some(repair);
            record(
                Stage::Visibility,
                StageStatus::Done,
                t.elapsed().as_secs_f64(),
            );
        } else {
            record(Stage::Visibility, StageStatus::NotRun, 0.0);
        }
        out.candidates = Some(cands);
    } else {
        record(Stage::Candidates, StageStatus::NotRun, 0.0);
        record(Stage::Visibility, StageStatus::NotRun, 0.0);
    }

    // Guards (column generation first, when asked: it appends priced candidates and their
    // columns).
    let t_guard = Instant::now();
    if let (true, Some(cg), Some(matrix), Some(cands)) = (
        wants(Stage::Guard),
        &opts.column_generation,
        &mut out.visibility,
        &mut out.candidates,
    ) {
        let scene = visibility::Scene::new(&out.boundary.surface);
        let g = guard::colgen::generate(
            &out.boundary.surface,
            &scene,
            &cands.points,
            matrix,
            cg,
            progress,
        )?;
        let n = g.points.len();
        cands.points.extend(g.points);
        cands
            .source
            .extend(std::iter::repeat(skeleton::Provenance::Priced).take(n));
        cands
            .skeleton_node
            .extend(std::iter::repeat(crate::mesh::NONE).take(n));
        let mut adj: Vec<Vec<u32>> = (0..cands.adjacency.rows())
            .map(|r| cands.adjacency.row(r).to_vec())
            .collect();
        adj.resize(cands.points.len(), Vec::new());
        cands.adjacency = crate::math::Csr::from_rows(adj);
        *matrix = g.matrix;
        out.column_generation = Some(g.report);
    }
    if let (true, Some(matrix), Some(cands)) =
        (wants(Stage::Guard), &out.visibility, &out.candidates)
    {
        let t = t_guard;
        let graph = cands.adjacency.clone();
        let geometry = guard::GuardGeometry {
            surface: &out.boundary.surface,
            candidates: &cands.points,
            candidate_graph: Some(&graph),
        };
        let solve = |method: guard::Method| {
            let o = guard::Options {
                method,
                ..opts.guard.clone()
            };
            guard::guard_with_geometry(matrix, &geometry, &o, progress)
        };
        let (primary, alternative) = match opts.guard_method {
            GuardMethod::Greedy => (solve(guard::Method::Greedy)?, None),
            GuardMethod::Ilp => (solve(guard::Method::Ilp)?, None),
            GuardMethod::Hilp => (solve(guard::Method::Hilp)?, None),
            GuardMethod::Auto => {
                let ilp = solve(guard::Method::Ilp)?;
                if ilp.status == guard::Status::Optimal {
                    (ilp, None)
                } else {
                    let mut hilp = solve(guard::Method::Hilp)?;
                    let bound = ilp.lower_bound.max(hilp.lower_bound);
                    let mut best_ilp = ilp;
                    for g in [&mut best_ilp, &mut hilp] {
                        g.lower_bound = bound;
                        g.gap = if g.objective == 0 {
                            0.0
                        } else {
                            (g.objective - bound.min(g.objective)) as f64 / g.objective as f64
                        };
                    }
                    if hilp.objective < best_ilp.objective {
                        (hilp, Some(best_ilp))
                    } else {
                        (best_ilp, Some(hilp))
                    }
                }
            }
        };
        if let Some(r) = out.column_generation.as_mut() {
            r.ilp_status = Some(primary.status);
            r.priced_guards = primary
                .guards
                .iter()
                .copied()
                .filter(|&g| cands.source.get(g as usize) == Some(&skeleton::Provenance::Priced))
                .collect();
        }
        out.guards = Some(primary);
        out.guards_alternative = alternative;
        record(Stage::Guard, StageStatus::Done, t.elapsed().as_secs_f64());
    } else {
        record(Stage::Guard, StageStatus::NotRun, 0.0);
    }

    // Star decomposition.
    if wants(Stage::Decompose) && out.guards.is_some() {
        let t = Instant::now();
        let guards = out.guard_points();
        out.decomposition = Some(decompose::decompose(
            &out.prepared.mesh,
            &guards,
            &opts.decompose,
            progress,
        )?);
        record(
            Stage::Decompose,
            StageStatus::Done,
            t.elapsed().as_secs_f64(),
        );
    } else {
        record(Stage::Decompose, StageStatus::NotRun, 0.0);
    }

    // Ball maps.
    if let (true, Some(d)) = (wants(Stage::Param), &out.decomposition) {
        let t = Instant::now();
        let guard_vertex: Vec<u32> = d.parts.iter().map(|p| p.guard_vertex).collect();
        out.ball_maps = Some(ball_maps(
            &d.mesh,
            &d.part_of_tet,
            &guard_vertex,
            &opts.param,
            progress,
        )?);
        record(Stage::Param, StageStatus::Done, t.elapsed().as_secs_f64());
    } else {
        record(Stage::Param, StageStatus::NotRun, 0.0);
    }
    out.stages = stages;
    Ok(out)
}

/// The tets of part `part` as a mesh over local vertex ids (increasing global id), with the
/// local → global map.
pub fn part_mesh(mesh: &TetMesh, part_of_tet: &[u32], part: u32) -> (TetMesh, Vec<u32>) {
    let mut global: Vec<u32> = mesh
        .tets
        .iter()
        .zip(part_of_tet)
        .filter(|(_, &p)| p == part)
        .flat_map(|(t, _)| t.iter().copied())
        .collect();
    global.sort_unstable();
    global.dedup();
    let mut local = vec![crate::mesh::NONE; mesh.positions.len()];
    for (i, &g) in global.iter().enumerate() {
        local[g as usize] = i as u32;
    }
    let tets = mesh
        .tets
        .iter()
        .zip(part_of_tet)
        .filter(|(_, &p)| p == part)
        .map(|(t, _)| t.map(|v| local[v as usize]))
        .collect();
    let positions = global.iter().map(|&g| mesh.positions[g as usize]).collect();
    (
        TetMesh {
            positions,
            tets,
            labels: None,
        },
        global,
    )
}

/// Ball maps of every part (part `k` guarded by mesh vertex `guard_vertex[k]`), in part
/// order; parallel over parts, deterministic.
pub fn ball_maps(
    mesh: &TetMesh,
    part_of_tet: &[u32],
    guard_vertex: &[u32],
    opts: &param::Options,
    progress: &Progress,
) -> Result<Vec<PartMap>> {
    let bar = progress.stage("param", guard_vertex.len() as u64);
    let maps: Vec<Result<PartMap>> = (0..guard_vertex.len() as u32)
        .into_par_iter()
        .map(|part| {
            let (pm, global) = part_mesh(mesh, part_of_tet, part);
            let g = guard_vertex[part as usize];
            let local = global.binary_search(&g).map_err(|_| {
                crate::Error::stage(
                    "param",
                    format!("guard vertex {g} is not a vertex of part {part}"),
                )
            })? as u32;
            let map = param::ball_map(&pm, local, opts)?;
            bar.inc(1);
            Ok(PartMap {
                part,
                mesh: pm,
                global_vertex: global,
                guard_vertex: local,
                map,
            })
        })
        .collect();
    bar.finish();
    maps.into_iter().collect()
}

/// The input named by `spec`: a mesh file path, or `builtin:NAME[@RESOLUTION]` (a solid of
/// [`crate::shapes::by_name`]; resolution 40 for `torus-cone`, 4 otherwise). Returns the
/// input and its display name (the file name, or `builtin:NAME@RES`), as `result.json`
/// records it. Used by the CLI and the Python binding alike.
pub fn load_input(spec: &str) -> Result<(Input, String)> {
    if let Some(rest) = spec.strip_prefix("builtin:") {
        let (name, res) = match rest.split_once('@') {
            Some((n, r)) => (
                n,
                r.parse::<u32>()
                    .map_err(|_| crate::Error::Option(format!("bad resolution in {spec:?}")))?,
            ),
            None => (rest, if rest == "torus-cone" { 40 } else { 4 }),
        };
        let shape = crate::shapes::by_name(name, res)?;
        return Ok((
            Input::Surface(shape.surface),
            format!("builtin:{name}@{res}"),
        ));
    }
    let path = std::path::Path::new(spec);
    let input = crate::io::read(path)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| spec.to_string());
    Ok((input, name))
}
