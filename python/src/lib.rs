//! `stardec._native`: the Rust side of the Python package — a thin layer over the stardec
//! library. Arrays in and out are numpy; options come as a dict whose missing keys take the
//! library's defaults ([`default_options`]); the work runs with the GIL released; errors
//! become the Python exceptions of [`raise`] with the library's messages.
//!
//! The Python API (`stardec/__init__.py`) wraps these functions with keyword arguments,
//! docstrings and result classes; nothing here computes anything the library does not.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use stardec::batch::{self, BatchOptions, Record, Shard};
use stardec::io::Input;
use stardec::output::{self, OutputOptions};
use stardec::pipeline::{self, GuardMethod, RunOptions, Stage};
use stardec::progress::Progress;
use stardec::report::UpAxis;
use stardec::{decompose, skeleton, tetrahedralize, Error, Point, Surface, TetMesh};
use std::path::{Path, PathBuf};
use std::sync::Arc;

create_exception!(
    stardec,
    StardecError,
    PyException,
    "Base class of every stardec error."
);
create_exception!(
    stardec,
    InvalidInput,
    StardecError,
    "The data parsed but is not a valid solid (open, non-manifold, self-intersecting, ...)."
);
create_exception!(
    stardec,
    ParseError,
    StardecError,
    "A file could not be parsed."
);
create_exception!(
    stardec,
    FormatError,
    StardecError,
    "The file extension or content names no format stardec reads or writes."
);
create_exception!(
    stardec,
    StageError,
    StardecError,
    "A stage could not produce its result (solver or tetrahedralization failure, ...)."
);
create_exception!(
    stardec,
    OptionError,
    StardecError,
    "An option or argument is out of range."
);
create_exception!(
    stardec,
    IoError,
    StardecError,
    "The operating system refused a read or write."
);

/// The library's error as the matching Python exception, with the library's message.
fn raise(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Invalid { .. } => InvalidInput::new_err(msg),
        Error::Parse { .. } => ParseError::new_err(msg),
        Error::Format { .. } => FormatError::new_err(msg),
        Error::Stage { .. } => StageError::new_err(msg),
        Error::Option(_) => OptionError::new_err(msg),
        Error::Io { .. } => IoError::new_err(msg),
    }
}

fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<PyObject> {
    // Through Python's json module: exact, keeps key order, no hand-written converter.
    let text = serde_json::to_string(v).map_err(|e| StageError::new_err(e.to_string()))?;
    let json = py.import("json")?;
    Ok(json.call_method1("loads", (text,))?.unbind())
}

// ---------------------------------------------------------------------------------------
// Arrays.
// ---------------------------------------------------------------------------------------

fn points_from(v: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Point>> {
    let a = v.as_array();
    if a.ncols() != 3 {
        return Err(InvalidInput::new_err(format!(
            "invalid vertices: expected an (n, 3) array, got shape {:?}",
            a.shape()
        )));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, r) in a.rows().into_iter().enumerate() {
        let p = [r[0], r[1], r[2]];
        if !p.iter().all(|x| x.is_finite()) {
            return Err(InvalidInput::new_err(format!(
                "invalid vertices: vertex {i} has a non-finite coordinate {p:?}"
            )));
        }
        out.push(p);
    }
    Ok(out)
}

fn cells_from<const K: usize>(
    c: &PyReadonlyArray2<'_, i64>,
    n_vertices: usize,
    what: &str,
) -> PyResult<Vec<[u32; K]>> {
    let a = c.as_array();
    if a.ncols() != K {
        return Err(InvalidInput::new_err(format!(
            "invalid {what}s: expected an (m, {K}) array, got shape {:?}",
            a.shape()
        )));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, r) in a.rows().into_iter().enumerate() {
        let mut cell = [0u32; K];
        for k in 0..K {
            let id = r[k];
            if id < 0 || id as u64 >= n_vertices as u64 {
                return Err(InvalidInput::new_err(format!(
                    "invalid {what}s: {what} {i} has vertex id {id}, not in 0..{n_vertices}"
                )));
            }
            cell[k] = id as u32;
        }
        out.push(cell);
    }
    Ok(out)
}

/// `(V, F)` (F with 3 columns) is a surface, `(V, T)` (4 columns) a tet mesh.
fn input_from(v: &PyReadonlyArray2<'_, f64>, c: &PyReadonlyArray2<'_, i64>) -> PyResult<Input> {
    let positions = points_from(v)?;
    match c.as_array().ncols() {
        3 => Ok(Input::Surface(Surface {
            triangles: cells_from::<3>(c, positions.len(), "triangle")?,
            positions,
        })),
        4 => Ok(Input::Tets(TetMesh {
            tets: cells_from::<4>(c, positions.len(), "tet")?,
            positions,
            labels: None,
        })),
        n => Err(InvalidInput::new_err(format!(
            "invalid cells: expected triangles (m, 3) or tets (m, 4), got {n} columns"
        ))),
    }
}

fn points_to<'py>(py: Python<'py>, p: &[Point]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = p.iter().flat_map(|x| x.iter().copied()).collect();
    Array2::from_shape_vec((p.len(), 3), flat)
        .expect("n×3")
        .into_pyarray(py)
}

fn cells_to<'py, const K: usize>(py: Python<'py>, c: &[[u32; K]]) -> Bound<'py, PyArray2<i64>> {
    let flat: Vec<i64> = c.iter().flat_map(|x| x.iter().map(|&i| i as i64)).collect();
    Array2::from_shape_vec((c.len(), K), flat)
        .expect("m×K")
        .into_pyarray(py)
}

fn labels_to<'py>(py: Python<'py>, l: &[u32]) -> Bound<'py, PyArray1<i32>> {
    l.iter()
        .map(|&p| p as i32)
        .collect::<Vec<i32>>()
        .into_pyarray(py)
}

// ---------------------------------------------------------------------------------------
// Options: a dict of the CLI's option names (underscores); a missing key is the library's
// default.
// ---------------------------------------------------------------------------------------

/// Every option key accepted by [`parse_options`].
const OPTION_KEYS: [&str; 21] = [
    "radius_edge_ratio",
    "max_volume",
    "max_volume_fraction",
    "preserve_boundary",
    "method",
    "time_limit",
    "candidates",
    "candidate_count",
    "recentre_rounds",
    "recentre_later_rounds",
    "unblock",
    "absorb",
    "relabel",
    "seed_candidates",
    "shadow_cut",
    "max_tet_growth",
    "until",
    "export_visibility",
    "html",
    "png",
    "up",
];

fn candidate_source_name(s: skeleton::CandidateSource) -> &'static str {
    match s {
        skeleton::CandidateSource::Skeleton => "skeleton",
        skeleton::CandidateSource::TetVertices => "tet-vertices",
        skeleton::CandidateSource::Both => "both",
    }
}

/// The library's defaults of every option, as a dict (the Python signatures use these).
#[pyfunction]
fn default_options(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let o = RunOptions::default();
    let out = OutputOptions::default();
    let d = PyDict::new(py);
    d.set_item("radius_edge_ratio", o.tetrahedralize.radius_edge_ratio)?;
    let (abs, frac) = match o.tetrahedralize.max_volume {
        tetrahedralize::MaxVolume::Unbounded => (None, None),
        tetrahedralize::MaxVolume::Absolute(a) => (Some(a), None),
        tetrahedralize::MaxVolume::FractionOfSolid(f) => (None, Some(f)),
    };
    d.set_item("max_volume", abs)?;
    d.set_item("max_volume_fraction", frac)?;
    d.set_item("preserve_boundary", o.tetrahedralize.preserve_boundary)?;
    d.set_item(
        "method",
        match o.guard_method {
            GuardMethod::Auto => "auto",
            GuardMethod::Greedy => "greedy",
            GuardMethod::Ilp => "ilp",
            GuardMethod::Hilp => "hilp",
        },
    )?;
    d.set_item("time_limit", o.guard.time_limit)?;
    d.set_item(
        "candidates",
        if o.column_generation.is_some() {
            "generated"
        } else {
            candidate_source_name(o.candidates.source)
        },
    )?;
    d.set_item("candidate_count", o.candidates.target_count)?;
    d.set_item("recentre_rounds", o.decompose.recentre_rounds)?;
    d.set_item("recentre_later_rounds", o.decompose.recentre_later_rounds)?;
    d.set_item("unblock", o.decompose.unblock)?;
    d.set_item("absorb", o.decompose.absorb)?;
    d.set_item("relabel", o.decompose.relabel)?;
    d.set_item("seed_candidates", o.decompose.seed_candidates)?;
    d.set_item("shadow_cut", o.decompose.shadow_cut)?;
    d.set_item("max_tet_growth", o.decompose.max_tet_growth)?;
    d.set_item("until", o.until.map(|s| s.name()))?;
    d.set_item("export_visibility", out.export_visibility)?;
    d.set_item("html", out.html)?;
    d.set_item("png", out.png)?;
    d.set_item(
        "up",
        match out.up {
            UpAxis::Y => "y",
            UpAxis::Z => "z",
        },
    )?;
    Ok(d)
}

fn opt<'py, T: FromPyObject<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => v.extract::<T>().map(Some).map_err(|_| {
            PyTypeError::new_err(format!(
                "option {key}: cannot use {} here",
                v.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        }),
    }
}

fn has_key(d: &Bound<'_, PyDict>, key: &str) -> PyResult<bool> {
    Ok(d.get_item(key)?.is_some())
}

/// The run and output options of a dict (see [`OPTION_KEYS`]); unknown keys are an error.
fn parse_options(d: Option<&Bound<'_, PyDict>>) -> PyResult<(RunOptions, OutputOptions)> {
    let mut o = RunOptions::default();
    let mut out = OutputOptions::default();
    let Some(d) = d else {
        return Ok((o, out));
    };
    for k in d.keys() {
        let k: String = k.extract()?;
        if !OPTION_KEYS.contains(&k.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "unknown option {k:?} (expected one of: {})",
                OPTION_KEYS.join(", ")
            )));
        }
    }
    let t = &mut o.tetrahedralize;
    if has_key(d, "radius_edge_ratio")? {
        // None or 0 disables quality refinement, as `--radius-edge-ratio 0` does.
        t.radius_edge_ratio = opt::<f64>(d, "radius_edge_ratio")?.filter(|&q| q > 0.0);
    }
    // The fraction has a default (the library's) that the Python signatures pass along: an
    // absolute bound wins over it, but not over a different fraction asked for.
    let default_fraction = match tetrahedralize::Options::default().max_volume {
        tetrahedralize::MaxVolume::FractionOfSolid(f) => Some(f),
        _ => None,
    };
    if let (Some(_), Some(f)) = (
        opt::<f64>(d, "max_volume")?,
        opt::<f64>(d, "max_volume_fraction")?,
    ) {
        if Some(f) != default_fraction {
            return Err(raise(Error::Option(
                "max_volume and max_volume_fraction cannot both be given".into(),
            )));
        }
    }
    if let Some(a) = opt::<f64>(d, "max_volume")? {
        t.max_volume = tetrahedralize::MaxVolume::Absolute(a);
    } else if let Some(f) = opt::<f64>(d, "max_volume_fraction")? {
        t.max_volume = tetrahedralize::MaxVolume::FractionOfSolid(f);
    }
    if let Some(b) = opt::<bool>(d, "preserve_boundary")? {
        t.preserve_boundary = b;
    }
    if let Some(m) = opt::<String>(d, "method")? {
        o.guard_method = m.parse::<GuardMethod>().map_err(raise)?;
    }
    if let Some(tl) = opt::<f64>(d, "time_limit")? {
        if !(tl.is_finite() && tl > 0.0) {
            return Err(raise(Error::Option(format!(
                "time_limit must be a positive number of seconds, got {tl}"
            ))));
        }
        o.guard.time_limit = Some(tl);
    }
    if let Some(c) = opt::<String>(d, "candidates")? {
        o.column_generation = (c == "generated").then(stardec::guard::ColgenOptions::default);
        o.candidates.source = match c.as_str() {
            "generated" | "skeleton" => skeleton::CandidateSource::Skeleton,
            "tet-vertices" | "tet_vertices" => skeleton::CandidateSource::TetVertices,
            "both" => skeleton::CandidateSource::Both,
            other => {
                return Err(raise(Error::Option(format!(
                    "candidates must be generated, skeleton, tet-vertices or both, got {other:?}"
                ))))
            }
        };
    }
    if let Some(n) = opt::<usize>(d, "candidate_count")? {
        o.candidates.target_count = n;
    }
    let dec = &mut o.decompose;
    if let Some(n) = opt::<usize>(d, "recentre_rounds")? {
        dec.recentre_rounds = n;
    }
    if let Some(n) = opt::<usize>(d, "recentre_later_rounds")? {
        dec.recentre_later_rounds = n;
    }
    if let Some(b) = opt::<bool>(d, "unblock")? {
        dec.unblock = b;
    }
    if let Some(b) = opt::<bool>(d, "absorb")? {
        dec.absorb = b;
    }
    if let Some(b) = opt::<bool>(d, "relabel")? {
        dec.relabel = b;
    }
    if let Some(n) = opt::<usize>(d, "seed_candidates")? {
        dec.seed_candidates = n;
    }
    if let Some(b) = opt::<bool>(d, "shadow_cut")? {
        dec.shadow_cut = b;
    }
    if let Some(g) = opt::<f64>(d, "max_tet_growth")? {
        dec.max_tet_growth = g;
    }
    if let Some(s) = opt::<String>(d, "until")? {
        o.until = Some(parse_stage(&s)?);
    }
    if let Some(b) = opt::<bool>(d, "export_visibility")? {
        out.export_visibility = b;
    }
    if let Some(b) = opt::<bool>(d, "html")? {
        out.html = b;
    }
    if let Some(b) = opt::<bool>(d, "png")? {
        out.png = b;
    }
    if let Some(u) = opt::<String>(d, "up")? {
        out.up = match u.as_str() {
            "y" | "Y" => UpAxis::Y,
            "z" | "Z" => UpAxis::Z,
            other => {
                return Err(raise(Error::Option(format!(
                    "up must be y or z, got {other:?}"
                ))))
            }
        };
    }
    Ok((o, out))
}

fn parse_stage(s: &str) -> PyResult<Stage> {
    Stage::ALL
        .iter()
        .copied()
        .find(|st| st.name() == s)
        .ok_or_else(|| {
            raise(Error::Option(format!(
                "unknown stage {s:?} (expected one of: {})",
                Stage::ALL.map(|s| s.name()).join(", ")
            )))
        })
}

// ---------------------------------------------------------------------------------------
// Progress: the library's bars on a terminal, or a Python callable.
// ---------------------------------------------------------------------------------------

fn progress_from(p: Option<&Bound<'_, PyAny>>) -> PyResult<Progress> {
    let Some(p) = p else {
        return Ok(Progress::hidden());
    };
    if p.is_none() {
        return Ok(Progress::hidden());
    }
    if let Ok(b) = p.extract::<bool>() {
        return Ok(if b {
            Progress::for_terminal(false)
        } else {
            Progress::hidden()
        });
    }
    if !p.is_callable() {
        return Err(PyTypeError::new_err(
            "progress must be a bool or a callable (stage, done, total)",
        ));
    }
    let cb: Arc<Py<PyAny>> = Arc::new(p.clone().unbind());
    Ok(Progress::with_callback(move |stage, done, total| {
        Python::with_gil(|py| {
            if let Err(e) = cb.call1(py, (stage, done, total)) {
                // A failing callback must not stop the computation: report and go on.
                e.print(py);
            }
        })
    }))
}

// ---------------------------------------------------------------------------------------
// Functions.
// ---------------------------------------------------------------------------------------

fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    let w = py.import("warnings")?;
    for m in warnings {
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        w.call_method1("warn", (format!("stardec: {m}"), category, 3))?;
    }
    Ok(())
}

/// Read a mesh file (or `builtin:NAME[@RES]`): `("surface", V, F, None)` or
/// `("tet-mesh", V, T, labels-or-None)`.
#[pyfunction]
fn read<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
    let spec = path.to_string();
    let (input, _) = py
        .allow_threads(move || pipeline::load_input(&spec))
        .map_err(raise)?;
    let t = match input {
        Input::Surface(s) => (
            "surface",
            points_to(py, &s.positions).into_any(),
            cells_to(py, &s.triangles).into_any(),
            py.None().into_bound(py),
        ),
        Input::Tets(m) => (
            "tet-mesh",
            points_to(py, &m.positions).into_any(),
            cells_to(py, &m.tets).into_any(),
            match &m.labels {
                Some(l) => l.clone().into_pyarray(py).into_any(),
                None => py.None().into_bound(py),
            },
        ),
    };
    Ok(t.into_pyobject(py)?.into_any())
}

/// A tet mesh as numpy arrays: `(V, T)`.
type MeshArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

/// Validate a surface and tetrahedralize it (boundary preserved): `(V, T)`.
#[pyfunction]
#[pyo3(name = "tetrahedralize", signature = (v, f, opts=None, progress=None))]
fn tetrahedralize_surface<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    f: PyReadonlyArray2<'py, i64>,
    opts: Option<&Bound<'py, PyDict>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<MeshArrays<'py>> {
    let (o, _) = parse_options(opts)?;
    let input = match input_from(&v, &f)? {
        s @ Input::Surface(_) => s,
        Input::Tets(_) => {
            return Err(InvalidInput::new_err(
                "tetrahedralize takes a surface (V, F) with triangles F of shape (m, 3)",
            ))
        }
    };
    let progress = progress_from(progress)?;
    let p = py
        .allow_threads(move || pipeline::prepare_with_progress(input, &o.tetrahedralize, &progress))
        .map_err(raise)?;
    warn_all(py, &p.warnings)?;
    Ok((points_to(py, &p.mesh.positions), cells_to(py, &p.mesh.tets)))
}

/// The pipeline on `(V, cells)` or a path / `builtin:` spec, kept whole (see [`PyRun`]).
#[pyclass(name = "NativeRun", module = "stardec._native", frozen)]
struct PyRun {
    run: pipeline::Run,
    out: OutputOptions,
}

/// The input of [`run`], its display name and, for a file, the spec to name in errors.
fn run_input(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    cells: Option<PyReadonlyArray2<'_, i64>>,
) -> PyResult<(Input, String, Option<String>)> {
    match cells {
        Some(c) => {
            let v: PyReadonlyArray2<'_, f64> = source.extract()?;
            Ok((input_from(&v, &c)?, String::new(), None))
        }
        None => {
            let spec: PathBuf = source.extract()?;
            let spec = spec.to_string_lossy().into_owned();
            let s2 = spec.clone();
            let (input, name) = py
                .allow_threads(move || pipeline::load_input(&s2))
                .map_err(|e| raise(e.with_path(&spec)))?;
            Ok((input, name, Some(spec)))
        }
    }
}

/// Run the pipeline (up to `until`): a NativeRun.
#[pyfunction]
#[pyo3(signature = (source, cells=None, opts=None, progress=None, name=None))]
fn run<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    cells: Option<PyReadonlyArray2<'py, i64>>,
    opts: Option<&Bound<'py, PyDict>>,
    progress: Option<&Bound<'py, PyAny>>,
    name: Option<String>,
) -> PyResult<PyRun> {
    let (o, mut out) = parse_options(opts)?;
    let (input, input_name, spec) = run_input(py, source, cells)?;
    out.input_name = name.unwrap_or(input_name);
    let progress = progress_from(progress)?;
    // As the CLI: an invalid solid's error names the file it came from.
    let run = py
        .allow_threads(move || {
            pipeline::run(input, &o, &progress).map_err(|e| match &spec {
                Some(s) => e.with_path(s),
                None => e,
            })
        })
        .map_err(raise)?;
    warn_all(py, &run.prepared.warnings)?;
    Ok(PyRun { run, out })
}

#[pymethods]
impl PyRun {
    /// The content of `result.json` (a dict).
    fn result_json(&self, py: Python<'_>) -> PyResult<PyObject> {
        json_to_py(py, &output::result_json(&self.run, &self.out))
    }
    /// The content of `timings.json` (a dict).
    fn timings_json(&self, py: Python<'_>) -> PyResult<PyObject> {
        json_to_py(py, &output::timings_json(&self.run))
    }
    /// The summary rows the CLI prints.
    fn summary_rows(&self) -> Vec<(String, String)> {
        output::summary_rows(&self.run)
    }
    fn warnings(&self) -> Vec<String> {
        self.run.prepared.warnings.clone()
    }
    fn input_name(&self) -> String {
        self.out.input_name.clone()
    }
    /// The prepared (validated, tetrahedralized) mesh: `(V, T)`.
    fn prepared_mesh<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>) {
        let m = &self.run.prepared.mesh;
        (points_to(py, &m.positions), cells_to(py, &m.tets))
    }
    /// The decomposition mesh and part of every tet: `(V, T, part)`, or None.
    #[allow(clippy::type_complexity)]
    fn decomposition<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<i64>>,
        Bound<'py, PyArray1<i32>>,
    )> {
        self.run.decomposition.as_ref().map(|d| {
            (
                points_to(py, &d.mesh.positions),
                cells_to(py, &d.mesh.tets),
                labels_to(py, &d.part_of_tet),
            )
        })
    }
    /// Guard positions, `(k, 3)`.
    fn guard_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_to(py, &self.run.guard_points())
    }
    /// Candidate positions, `(c, 3)` (empty when not computed).
    fn candidate_points<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = self.run.candidates.as_ref().map(|c| &c.points[..]);
        points_to(py, c.unwrap_or(&[]))
    }
    /// Per part: `(part, V_original, V_ball, T)` of its ball map.
    #[allow(clippy::type_complexity)]
    fn ball_map_meshes<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(
        u32,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<i64>>,
    )> {
        self.run
            .ball_maps
            .iter()
            .flatten()
            .map(|m| {
                (
                    m.part,
                    points_to(py, &output::refined_positions(m)),
                    points_to(py, &m.map.positions),
                    cells_to(py, &m.map.tets),
                )
            })
            .collect()
    }
    /// Write the result directory (the CLI's files, atomically); returns the files written.
    fn write(&self, py: Python<'_>, dir: PathBuf) -> PyResult<Vec<String>> {
        let files = py
            .allow_threads(|| output::write_run(&dir, &self.run, &self.out))
            .map_err(raise)?;
        Ok(files
            .into_iter()
            .map(|f| f.to_string_lossy().into_owned())
            .collect())
    }
}

/// Star-decompose a tet mesh with the given guard positions (validated first): a dict.
#[pyfunction]
#[pyo3(signature = (v, t, guards, opts=None, progress=None))]
fn decompose_with_guards<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    t: PyReadonlyArray2<'py, i64>,
    guards: PyReadonlyArray2<'py, f64>,
    opts: Option<&Bound<'py, PyDict>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (o, _) = parse_options(opts)?;
    let input = input_from(&v, &t)?;
    let guards = points_from(&guards)?;
    let progress = progress_from(progress)?;
    let (warnings, d) = py
        .allow_threads(move || -> stardec::Result<_> {
            let p = pipeline::prepare_with_progress(input, &o.tetrahedralize, &progress)?;
            let d = decompose::decompose(&p.mesh, &guards, &o.decompose, &progress)?;
            Ok((p.warnings, d))
        })
        .map_err(raise)?;
    warn_all(py, &warnings)?;
    let out = PyDict::new(py);
    out.set_item("vertices", points_to(py, &d.mesh.positions))?;
    out.set_item("tets", cells_to(py, &d.mesh.tets))?;
    out.set_item("part", labels_to(py, &d.part_of_tet))?;
    out.set_item("parts", json_to_py(py, &output::parts_json(&d))?)?;
    out.set_item(
        "part_graph",
        json_to_py(py, &serde_json::to_value(&d.part_graph).unwrap_or_default())?,
    )?;
    out.set_item(
        "stats",
        json_to_py(py, &serde_json::to_value(&d.stats).unwrap_or_default())?,
    )?;
    Ok(out)
}

/// Ball maps of every part of `(V, T, part)` with part `k` guarded by vertex
/// `guard_vertex[k]`: a list of dicts (the `param` records of result.json plus arrays).
#[pyfunction]
#[pyo3(signature = (v, t, part, guard_vertex, progress=None))]
fn ball_map<'py>(
    py: Python<'py>,
    v: PyReadonlyArray2<'py, f64>,
    t: PyReadonlyArray2<'py, i64>,
    part: Vec<i64>,
    guard_vertex: Vec<i64>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let mesh = match input_from(&v, &t)? {
        Input::Tets(m) => m,
        Input::Surface(_) => {
            return Err(InvalidInput::new_err(
                "ball_map takes a tet mesh (V, T) with tets T of shape (m, 4)",
            ))
        }
    };
    if part.len() != mesh.tets.len() {
        return Err(InvalidInput::new_err(format!(
            "invalid part labels: {} labels for {} tets",
            part.len(),
            mesh.tets.len()
        )));
    }
    let n_parts = guard_vertex.len();
    let mut part_of_tet = Vec::with_capacity(part.len());
    for (i, &p) in part.iter().enumerate() {
        if p < 0 || p as u64 >= n_parts as u64 {
            return Err(InvalidInput::new_err(format!(
                "invalid part labels: tet {i} has part {p}, not in 0..{n_parts} (one guard vertex per part)"
            )));
        }
        part_of_tet.push(p as u32);
    }
    let mut guards = Vec::with_capacity(n_parts);
    for (k, &g) in guard_vertex.iter().enumerate() {
        if g < 0 || g as u64 >= mesh.positions.len() as u64 {
            return Err(InvalidInput::new_err(format!(
                "invalid guard vertex: part {k} has guard vertex {g}, not in 0..{}",
                mesh.positions.len()
            )));
        }
        guards.push(g as u32);
    }
    let progress = progress_from(progress)?;
    let maps = py
        .allow_threads(move || -> stardec::Result<_> {
            let mut m = mesh;
            stardec::mesh::validate::tet_mesh(&mut m)?;
            pipeline::ball_maps(
                &m,
                &part_of_tet,
                &guards,
                &stardec::param::Options::default(),
                &progress,
            )
        })
        .map_err(raise)?;
    let records = output::param_json(&maps);
    let list = PyList::empty(py);
    for (m, rec) in maps.iter().zip(records.as_array().into_iter().flatten()) {
        let d = json_to_py(py, rec)?.into_bound(py);
        let d = d.downcast::<PyDict>()?;
        d.set_item(
            "mesh_vertices",
            points_to(py, &output::refined_positions(m)),
        )?;
        d.set_item("ball_vertices", points_to(py, &m.map.positions))?;
        d.set_item("tets", cells_to(py, &m.map.tets))?;
        list.append(d)?;
    }
    Ok(list)
}

// ---------------------------------------------------------------------------------------
// Batch: the CLI's per-model work and JSON lines, for the Python scheduler (Dask or local
// processes).
// ---------------------------------------------------------------------------------------

/// The models of a directory or list file, sorted (the CLI's `batch` list).
#[pyfunction]
fn list_models(source: PathBuf) -> PyResult<Vec<String>> {
    Ok(batch::list_models(&source)
        .map_err(raise)?
        .into_iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect())
}

/// The result-directory name of a model (`spot.obj` → `spot_obj`).
#[pyfunction]
fn model_name(path: PathBuf) -> String {
    batch::model_name(&path)
}

/// Run (or resume) one model of a batch into `out`: its record as JSON text. Never raises
/// for a model's failure: it is the record's `error`.
#[pyfunction]
#[pyo3(signature = (model, out, opts=None))]
fn batch_model(
    py: Python<'_>,
    model: PathBuf,
    out: PathBuf,
    opts: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let (run, output) = parse_options(opts)?;
    let bo = BatchOptions {
        run,
        output,
        shard: Shard::default(),
        jobs: 1,
    };
    let rec = py.allow_threads(move || batch::process_model(&model, &out, &bo));
    serde_json::to_string(&rec).map_err(|e| StageError::new_err(e.to_string()))
}

/// Write `out/batch-I-of-N.jsonl` from records given as JSON text (in model order).
#[pyfunction]
#[pyo3(signature = (out, records, shard_index=0, shard_count=1))]
fn batch_write_jsonl(
    out: PathBuf,
    records: Vec<String>,
    shard_index: usize,
    shard_count: usize,
) -> PyResult<String> {
    if shard_count == 0 || shard_index >= shard_count {
        return Err(raise(Error::Option(format!(
            "shard must be I/N with 0 <= I < N, got {shard_index}/{shard_count}"
        ))));
    }
    let mut recs = Vec::with_capacity(records.len());
    for (i, r) in records.iter().enumerate() {
        recs.push(serde_json::from_str::<Record>(r).map_err(|e| {
            raise(Error::Option(format!(
                "record {i} is not a batch record: {e}"
            )))
        })?);
    }
    let shard = Shard {
        index: shard_index,
        count: shard_count,
    };
    batch::write_jsonl(Path::new(&out), shard, &recs)
        .map(|p| p.to_string_lossy().into_owned())
        .map_err(raise)
}

/// Worker threads of this process's pool (the CLI's `--threads`); once, before any work.
#[pyfunction]
fn set_threads(n: usize) -> PyResult<()> {
    if n == 0 {
        return Err(raise(Error::Option("threads must be at least 1".into())));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| {
            raise(Error::Option(format!(
                "cannot set up {n} threads (the pool is already running): {e}"
            )))
        })
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", py.get_type::<StardecError>())?;
    m.add("InvalidInput", py.get_type::<InvalidInput>())?;
    m.add("ParseError", py.get_type::<ParseError>())?;
    m.add("FormatError", py.get_type::<FormatError>())?;
    m.add("StageError", py.get_type::<StageError>())?;
    m.add("OptionError", py.get_type::<OptionError>())?;
    m.add("IoError", py.get_type::<IoError>())?;
    m.add_class::<PyRun>()?;
    m.add_function(wrap_pyfunction!(default_options, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(tetrahedralize_surface, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(decompose_with_guards, m)?)?;
    m.add_function(wrap_pyfunction!(ball_map, m)?)?;
    m.add_function(wrap_pyfunction!(list_models, m)?)?;
    m.add_function(wrap_pyfunction!(model_name, m)?)?;
    m.add_function(wrap_pyfunction!(batch_model, m)?)?;
    m.add_function(wrap_pyfunction!(batch_write_jsonl, m)?)?;
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    Ok(())
}
