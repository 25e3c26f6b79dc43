//! The result directory of a run: what `stardec run` (and `guard`, `decompose`, `demo`)
//! writes, and how it is written.
//!
//! | file | content |
//! |---|---|
//! | `result.json` | every number and certificate of the run; deterministic (no timings) |
//! | `timings.json` | seconds per stage (kept apart so `result.json` is byte-identical between runs) |
//! | `parts.mesh` | Medit: every tet of the decomposition mesh, ref = part id + 1, guards among the vertices |
//! | `parts.vtu` | the same with cell data `part` and `parent` (ParaView, meshio) |
//! | `parent.txt` | per tet of `parts.mesh`, in order, the input tet it was cut or split from (0-based; -1 for a cone cell) |
//! | `param/part-K.mesh`, `param/part-K.ball.mesh` | part K in original and in ball coordinates (same connectivity and vertex order) |
//! | `skeleton.obj` | the curve skeleton as OBJ polylines |
//! | `visibility.mtx` | with `--export-visibility`: Matrix Market pattern, rows = tet-mesh vertex ids, columns = candidates |
//! | `report.html`, `preview.png` | the viewer and the picture |
//!
//! **Atomic.** Everything is written into a hidden staging directory next to the target,
//! which is renamed into place only when complete; an existing result directory is replaced
//! only then (and only if it is a stardec result directory or empty). An interrupted run
//! leaves the old result (or nothing) and at most a `.NAME.partial-PID` directory, never a
//! half-written result directory that looks complete.
//!
//! Cost: O(output size).

use crate::error::{Error, Result};
use crate::io::{self, atomic, CellData};
use crate::pipeline::{PartMap, Run, Stage, StageStatus};
use crate::report::{self, Scene, SceneBallMap, UpAxis};
use crate::result::{
    report_value, DecompositionSection, GuardEntry, InputSection, MeshSection, ParamEntry,
    PartEntry, ResultFile, SkeletonSection, StageEntry, StoredParts, VisibilitySection,
};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// What to write besides the always-written files.
#[derive(Clone, Debug)]
pub struct OutputOptions {
    /// Name of the input shown in `result.json` and the report (e.g. the file name).
    pub input_name: String,
    pub export_visibility: bool,
    pub html: bool,
    pub png: bool,
    pub preview: report::PreviewOptions,
    /// Camera up axis for the report and preview.
    pub up: UpAxis,
}

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions {
            input_name: String::new(),
            export_visibility: false,
            html: true,
            png: true,
            preview: report::PreviewOptions::default(),
            up: UpAxis::Y,
        }
    }
}

/// The content of `result.json`, typed.
pub fn result_file(run: &Run, opts: &OutputOptions) -> ResultFile {
    let p = &run.prepared;
    let guards = run.guards.as_ref().zip(run.candidates.as_ref());
    ResultFile {
        stardec: env!("CARGO_PKG_VERSION").into(),
        input: InputSection {
            name: opts.input_name.clone(),
            kind: p.kind,
            vertices: p.input_vertices,
        },
        stages: run
            .stages
            .iter()
            .map(|s| StageEntry {
                stage: s.stage,
                status: s.status,
            })
            .collect(),
        warnings: p.warnings.clone(),
        mesh: MeshSection {
            vertices: p.mesh.positions.len(),
            tets: p.mesh.tets.len(),
            boundary_vertices: run.boundary.to_mesh.len(),
            boundary_triangles: run.boundary.surface.triangles.len(),
            volume: p.tet_report.volume,
            genus: p.tet_report.boundary_genus.clone(),
        },
        skeleton: run.skeleton.as_ref().map(|s| SkeletonSection {
            nodes: s.nodes.clone(),
            edges: s.edges.clone(),
            cycles: s.cycle_count(),
            stats: report_value(&s.stats),
        }),
        candidates: run.candidates.as_ref().map(|c| c.points.clone()),
        candidate_provenance: run.candidates.as_ref().map(|c| c.source.clone()),
        candidate_stats: run.candidates.as_ref().map(|c| c.stats.clone()),
        visibility: run.visibility.as_ref().map(|m| VisibilitySection {
            boundary_vertices: m.n_vertices,
            candidates: m.n_candidates,
            visible_pairs: m.nnz(),
            unseen_vertices: m.unseen_vertices().len(),
            repair: run.repair.as_ref().map(report_value),
        }),
        guards: guards.map(|(g, c)| {
            g.guards
                .iter()
                .enumerate()
                .map(|(id, &cand)| GuardEntry {
                    id,
                    candidate: cand,
                    position: c.points[cand as usize],
                })
                .collect()
        }),
        guarding: guards.map(|(g, _)| report_value(g)),
        guarding_alternative: guards
            .and(run.guards_alternative.as_ref())
            .map(report_value),
        column_generation: guards.and(run.column_generation.as_ref()).map(report_value),
        decomposition: run.decomposition.as_ref().map(|d| DecompositionSection {
            vertices: d.mesh.positions.len(),
            tets: d.mesh.tets.len(),
            input_vertices: d.input_vertices,
            input_tets: p.mesh.tets.len(),
            new_vertices: d.mesh.positions.len().saturating_sub(d.input_vertices),
            leftover_rounds: d.leftover_rounds,
            all_certified: d.parts.iter().all(|p| p.certificate.certified),
            stats: report_value(&d.stats),
        }),
        parts: run.decomposition.as_ref().map(part_entries),
        part_graph: run.decomposition.as_ref().map(|d| d.part_graph.clone()),
        param: run.ball_maps.as_deref().map(param_entries),
    }
}

/// The content of `result.json` as a JSON value ([`result_file`]).
pub fn result_json(run: &Run, opts: &OutputOptions) -> Value {
    serde_json::to_value(result_file(run, opts)).unwrap_or(Value::Null)
}

/// The `parts` entries of `result.json`: one per part with its guard, centre, size and
/// exact certificate.
pub fn part_entries(d: &crate::decompose::Decomposition) -> Vec<PartEntry> {
    d.parts
        .iter()
        .map(|part| PartEntry {
            id: part.id,
            guard: part.guard_vertex,
            guard_position: part.guard_position,
            guard_origin: part.origin,
            centre: part.centre,
            centre_source: part.centre_source,
            kernel_radius: part.kernel_radius,
            tets: part.tets,
            volume: part.volume,
            certified: part.certificate.certified,
            strict: part.certificate.strict,
            certificate: part.certificate.clone(),
        })
        .collect()
}

/// [`part_entries`] as a JSON value.
pub fn parts_json(d: &crate::decompose::Decomposition) -> Value {
    serde_json::to_value(part_entries(d)).unwrap_or(Value::Null)
}

/// The `param` entries of `result.json` (one per part, no timings).
pub fn param_entries(maps: &[PartMap]) -> Vec<ParamEntry> {
    maps.iter()
        .map(|m| {
            let b = &m.map;
            ParamEntry {
                part: m.part,
                method: b.method,
                success: b.success,
                tets: b.tets.len(),
                vertices: b.positions.len(),
                guard_vertex: b.mesh_guard_vertex(),
                guard_position: b.guard_position,
                residuals: report_value(&b.residuals),
                initial_inverted: b.initial_inverted,
                initial_flat: b.initial_flat,
                inverted: b.inverted,
                flat: b.flat,
                sphere_error: b.sphere_error,
                max_radius: b.max_radius,
                volume_ratio: report_value(&b.volume_ratio),
                scaled_jacobian: report_value(&b.scaled_jacobian),
                distortion: report_value(&b.distortion),
                construction: b.construction,
                sources: b.sources,
                offset: b.offset,
                fixes: report_value(&b.fixes),
                splits: b.splits.len(),
                file: format!("param/part-{}.mesh", m.part),
                ball_file: format!("param/part-{}.ball.mesh", m.part),
            }
        })
        .collect()
}

/// [`param_entries`] as a JSON value.
pub fn param_json(maps: &[PartMap]) -> Value {
    serde_json::to_value(param_entries(maps)).unwrap_or(Value::Null)
}

/// The content of `timings.json`.
pub fn timings_json(run: &Run) -> Value {
    let mut stages = serde_json::Map::new();
    let mut peaks = serde_json::Map::new();
    for s in &run.stages {
        if s.status == StageStatus::Done {
            stages.insert(s.stage.name().into(), s.seconds.into());
            if let Some(b) = s.peak_rss_bytes {
                peaks.insert(s.stage.name().into(), b.into());
            }
        }
    }
    json!({
        "stages": stages,
        "peak_rss_bytes": peaks,
        "total": run.stages.iter().map(|s| s.seconds).sum::<f64>(),
        "guarding": run.guards.as_ref().map(|g| json!({"timings": g.timings, "seconds": g.seconds})),
        "decompose": run.decomposition.as_ref().map(|d| serde_json::to_value(&d.timings).unwrap_or(Value::Null)),
        "param": run.ball_maps.as_ref().map(|m| m.iter().map(|p| p.map.seconds).collect::<Vec<_>>()),
    })
}

/// The report scene of a run.
pub fn scene(run: &Run, opts: &OutputOptions) -> Result<Scene> {
    let title = if opts.input_name.is_empty() {
        "stardec".to_string()
    } else {
        opts.input_name.clone()
    };
    let mut s = match &run.decomposition {
        Some(d) => Scene::from_tet_mesh(title, &d.mesh)?.with_parts(d.part_of_tet.clone())?,
        None => Scene::from_tet_mesh(title, &run.prepared.mesh)?,
    };
    s.view.up = opts.up;
    if let Some(d) = &run.decomposition {
        let notes = d
            .parts
            .iter()
            .map(|p| {
                format!(
                    "{} tets, {}",
                    p.tets,
                    if p.certificate.strict {
                        "certified (strict)"
                    } else if p.certificate.certified {
                        "certified"
                    } else {
                        "NOT certified"
                    }
                )
            })
            .collect();
        s = s.with_part_notes(notes)?;
        let pts: Vec<_> = d.parts.iter().map(|p| p.guard_position).collect();
        let ids: Vec<u32> = d.parts.iter().map(|p| p.id).collect();
        s = s.with_guard_points(&pts, &ids)?;
    } else if run.guards.is_some() {
        s = s.with_guards(
            run.guard_points()
                .into_iter()
                .map(|position| report::SceneGuard {
                    position,
                    part: None,
                })
                .collect(),
        )?;
    }
    if let Some(sk) = &run.skeleton {
        s = s.with_skeleton(sk.nodes.clone(), sk.edges.clone())?;
    }
    if let Some(c) = &run.candidates {
        s = s.with_candidates(c.points.clone())?;
    }
    if let Some(maps) = &run.ball_maps {
        let mut v = Vec::new();
        for m in maps {
            v.push(SceneBallMap::from_part(
                m.part,
                &refined_mesh(m),
                m.map.positions.clone(),
            )?);
        }
        s = s.with_ball_maps(v)?;
    }
    for (k, v) in summary_rows(run) {
        s = s.row(k, v);
    }
    Ok(s)
}

/// The part's (possibly refined) mesh that its ball map is defined on: [`refined_positions`]
/// with the map's tets.
fn refined_mesh(m: &crate::pipeline::PartMap) -> crate::mesh::TetMesh {
    crate::mesh::TetMesh {
        positions: refined_positions(m),
        tets: m.map.tets.clone(),
        labels: None,
    }
}

/// Original-space positions of a part's (possibly refined) ball-map mesh: the part's
/// vertices, the moved guard, then the midpoints of the recorded edge splits (or the
/// remeshed part's own positions, [`crate::param::BallMap::mesh_positions`]).
pub fn refined_positions(m: &crate::pipeline::PartMap) -> Vec<crate::Point> {
    if !m.map.mesh_positions.is_empty() {
        // A remeshed part (the cone fallback) carries its own positions.
        return m.map.mesh_positions.clone();
    }
    let mut pos = m.mesh.positions.clone();
    pos[m.guard_vertex as usize] = m.map.guard_position;
    for s in &m.map.splits {
        let (a, b) = (pos[s[0] as usize], pos[s[1] as usize]);
        pos.push([
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ]);
    }
    pos
}

/// Summary rows (name, value) of a run, shown in the report panel and by the CLI.
pub fn summary_rows(run: &Run) -> Vec<(String, String)> {
    let mut rows = Vec::new();
    let p = &run.prepared;
    rows.push((
        "tet mesh".into(),
        format!(
            "{} vertices, {} tets, {} boundary vertices",
            p.mesh.positions.len(),
            p.mesh.tets.len(),
            run.boundary.to_mesh.len()
        ),
    ));
    let not_run = |s: Stage| -> bool {
        run.stages
            .iter()
            .any(|r| r.stage == s && r.status == StageStatus::NotRun)
    };
    match &run.skeleton {
        Some(s) => rows.push((
            "skeleton".into(),
            format!(
                "{} nodes, {} edges, {} cycles",
                s.nodes.len(),
                s.edges.len(),
                s.cycle_count()
            ),
        )),
        None if not_run(Stage::Skeleton) => rows.push(("skeleton".into(), "not run".into())),
        None => {}
    }
    match (&run.candidates, &run.repair) {
        (Some(c), repair) => rows.push((
            "candidates".into(),
            format!(
                "{} ({} added by coverage repair)",
                c.points.len(),
                repair.as_ref().map_or(0, |r| r.added)
            ),
        )),
        (None, _) => rows.push(("candidates".into(), "not run".into())),
    }
    match &run.guards {
        Some(g) => rows.push((
            "guards".into(),
            format!(
                "{} by {:?} ({:?}); lower bound {}, gap {:.1}%",
                g.objective,
                g.method,
                g.status,
                g.lower_bound,
                100.0 * g.gap
            ),
        )),
        None => rows.push(("guards".into(), "not run".into())),
    }
    match &run.decomposition {
        Some(d) => {
            let cert = d.parts.iter().filter(|p| p.certificate.certified).count();
            let strict = d.parts.iter().filter(|p| p.certificate.strict).count();
            rows.push((
                "parts".into(),
                format!(
                    "{} ({} certified, {} strict), {} leftover rounds",
                    d.parts.len(),
                    cert,
                    strict,
                    d.leftover_rounds
                ),
            ))
        }
        None => rows.push(("parts".into(), "not run".into())),
    }
    match &run.ball_maps {
        Some(m) => {
            let ok = m.iter().filter(|x| x.map.success).count();
            let inv: usize = m.iter().map(|x| x.map.inverted + x.map.flat).sum();
            rows.push((
                "ball maps".into(),
                format!(
                    "{} of {} bijective; {} inverted or flat tets",
                    ok,
                    m.len(),
                    inv
                ),
            ))
        }
        None => rows.push(("ball maps".into(), "not run".into())),
    }
    for s in &run.stages {
        if s.status == StageStatus::Done {
            rows.push((
                format!("time: {}", s.stage.name()),
                match s.peak_rss_bytes {
                    Some(b) => format!(
                        "{:.2} s  (peak memory {:.0} MiB)",
                        s.seconds,
                        b as f64 / 1048576.0
                    ),
                    None => format!("{:.2} s", s.seconds),
                },
            ));
        }
    }
    rows
}

fn write_json(path: &Path, v: &Value) -> Result<()> {
    let mut bytes = serde_json::to_vec_pretty(v).map_err(|e| {
        Error::stage(
            "output",
            format!("cannot serialize {}: {e}", path.display()),
        )
    })?;
    bytes.push(b'\n');
    atomic::write_bytes(path, &bytes)
}

/// Write `DIR/param/part-K.mesh` and `DIR/param/part-K.ball.mesh` for every map; returns
/// the files written, relative to `dir`.
fn write_ball_maps(dir: &Path, maps: &[PartMap]) -> Result<Vec<PathBuf>> {
    let pdir = dir.join("param");
    std::fs::create_dir_all(&pdir).map_err(|e| Error::io(&pdir, e))?;
    let mut files = Vec::new();
    for m in maps {
        let orig = refined_mesh(m);
        let ball = crate::mesh::TetMesh {
            positions: m.map.positions.clone(),
            tets: m.map.tets.clone(),
            labels: None,
        };
        for (name, mesh) in [
            (format!("param/part-{}.mesh", m.part), &orig),
            (format!("param/part-{}.ball.mesh", m.part), &ball),
        ] {
            io::write_tet_mesh(&dir.join(&name), mesh)?;
            files.push(PathBuf::from(name));
        }
    }
    Ok(files)
}

/// What [`param_dir`] did.
#[derive(Clone, Debug)]
pub struct ParamDirReport {
    /// Parts mapped.
    pub parts: usize,
    /// Parts whose ball map is bijective (verified).
    pub bijective: usize,
    /// Wall-clock seconds of the ball maps.
    pub seconds: f64,
    /// The ball maps, in part order.
    pub maps: Vec<PartMap>,
}

/// `stardec param DIR`: map every part of the result directory `dir` (written by a run
/// with the decomposition) onto the unit ball, write `DIR/param/` and add the `param`
/// entries to `DIR/result.json` (replacing earlier ones).
///
/// Guarantee: reads only `result.json` and `parts.mesh`; a malformed directory is an error
/// naming the file, never a panic. Cost: that of [`crate::pipeline::ball_maps`].
///
/// ```
/// use stardec::{output, pipeline, progress::Progress};
/// let dir = tempfile::tempdir().unwrap();
/// let (input, name) = pipeline::load_input("builtin:cube").unwrap();
/// let opts = pipeline::RunOptions {
///     until: Some(pipeline::Stage::Decompose),
///     ..Default::default()
/// };
/// let run = pipeline::run(input, &opts, &Progress::hidden()).unwrap();
/// let out = output::OutputOptions { input_name: name, html: false, png: false, ..Default::default() };
/// output::write_run(dir.path(), &run, &out).unwrap();
/// let rep = output::param_dir(dir.path(), &Default::default(), &Progress::hidden()).unwrap();
/// assert_eq!((rep.parts, rep.bijective), (1, 1));
/// assert!(dir.path().join("param/part-0.ball.mesh").is_file());
/// ```
pub fn param_dir(
    dir: &Path,
    opts: &crate::param::Options,
    progress: &crate::progress::Progress,
) -> Result<ParamDirReport> {
    let mut result = ResultFile::read(dir)?;
    let stored = StoredParts::read(dir, &result)?;
    let t = std::time::Instant::now();
    let maps = crate::pipeline::ball_maps(
        &stored.mesh,
        &stored.part_of_tet,
        &stored.guard_vertex,
        opts,
        progress,
    )?;
    let seconds = t.elapsed().as_secs_f64();
    write_ball_maps(dir, &maps)?;
    result.param = Some(param_entries(&maps));
    result.write(dir)?;
    Ok(ParamDirReport {
        parts: maps.len(),
        bijective: maps.iter().filter(|m| m.map.success).count(),
        seconds,
        maps,
    })
}

/// Is `dir` safe to replace: a stardec result directory (has `result.json`) or empty?
fn replaceable(dir: &Path) -> Result<bool> {
    if dir.join("result.json").is_file() {
        return Ok(true);
    }
    let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    Ok(entries.next().is_none())
}

/// Write the result directory `out` for `run` (see the module doc). Returns the files
/// written, relative to `out`.
///
/// ```
/// use stardec::{output, pipeline, progress::Progress, result::ResultFile};
/// let dir = tempfile::tempdir().unwrap();
/// let (input, name) = pipeline::load_input("builtin:cube").unwrap();
/// let run = pipeline::run(input, &Default::default(), &Progress::hidden()).unwrap();
/// let opts = output::OutputOptions { input_name: name, png: false, ..Default::default() };
/// let files = output::write_run(dir.path(), &run, &opts).unwrap();
/// assert!(files.iter().any(|f| f.ends_with("report.html")));
/// let result = ResultFile::read(dir.path()).unwrap();
/// assert_eq!(result.parts.unwrap().len(), 1);
/// ```
pub fn write_run(out: &Path, run: &Run, opts: &OutputOptions) -> Result<Vec<PathBuf>> {
    if out.exists() {
        if !out.is_dir() {
            return Err(Error::Option(format!(
                "{} exists and is not a directory",
                out.display()
            )));
        }
        if !replaceable(out)? {
            return Err(Error::Option(format!(
                "{} exists, is not empty and is not a stardec result directory; refusing to replace it",
                out.display()
            )));
        }
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
    }
    std::fs::create_dir_all(&staging).map_err(|e| Error::io(&staging, e))?;
    let result = write_files(&staging, run, opts);
    let files = match result {
        Ok(f) => f,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            return Err(e);
        }
    };
    // Swap into place.
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    if out.exists() {
        std::fs::rename(out, &old).map_err(|e| Error::io(out, e))?;
    }
    if let Err(e) = std::fs::rename(&staging, out) {
        if old.exists() {
            let _ = std::fs::rename(&old, out);
        }
        let _ = std::fs::remove_dir_all(&staging);
        return Err(Error::io(out, e));
    }
    if old.exists() {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(files)
}

fn write_files(dir: &Path, run: &Run, opts: &OutputOptions) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut add = |p: &str| files.push(PathBuf::from(p));
    if let Some(d) = &run.decomposition {
        let mut mesh = d.mesh.clone();
        mesh.labels = Some(d.part_of_tet.iter().map(|&p| p as i32 + 1).collect());
        io::write_tet_mesh(&dir.join("parts.mesh"), &mesh)?;
        add("parts.mesh");
        mesh.labels = None;
        let part: Vec<i32> = d.part_of_tet.iter().map(|&p| p as i32).collect();
        // `NONE` (a cone cell, no single input tet) becomes -1.
        let parent: Vec<i32> = d.parent.iter().map(|&p| p as i32).collect();
        io::write_vtu(
            &dir.join("parts.vtu"),
            &mesh,
            &[
                CellData::i32("part", part),
                CellData::i32("parent", parent.clone()),
            ],
        )?;
        add("parts.vtu");
        let mut text = String::with_capacity(8 * d.parent.len());
        for &p in &parent {
            text.push_str(&p.to_string());
            text.push('\n');
        }
        let path = dir.join("parent.txt");
        std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
        add("parent.txt");
    } else {
        io::write_tet_mesh(&dir.join("mesh.mesh"), &run.prepared.mesh)?;
        add("mesh.mesh");
    }
    if let Some(maps) = &run.ball_maps {
        files.extend(write_ball_maps(dir, maps)?);
    }
    if let Some(s) = &run.skeleton {
        io::polyline::write(&dir.join("skeleton.obj"), &s.nodes, &s.edges)?;
        files.push(PathBuf::from("skeleton.obj"));
    }
    if opts.export_visibility {
        if let Some(m) = &run.visibility {
            io::mtx::write_visibility(
                &dir.join("visibility.mtx"),
                m,
                &run.boundary.to_mesh,
                run.prepared.mesh.positions.len(),
            )?;
            files.push(PathBuf::from("visibility.mtx"));
        }
    }
    if opts.html || opts.png {
        let scene = scene(run, opts)?;
        if opts.html {
            atomic::write_bytes(&dir.join("report.html"), report::html(&scene)?.as_bytes())?;
            files.push(PathBuf::from("report.html"));
        }
        if opts.png {
            atomic::write_bytes(
                &dir.join("preview.png"),
                &report::preview_png(&scene, &opts.preview)?,
            )?;
            files.push(PathBuf::from("preview.png"));
        }
    }
    write_json(&dir.join("timings.json"), &timings_json(run))?;
    files.push(PathBuf::from("timings.json"));
    // result.json last: its presence marks a complete directory.
    result_file(run, opts).write(dir)?;
    files.push(PathBuf::from("result.json"));
    Ok(files)
}
