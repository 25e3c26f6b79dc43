//! Batch runs over datasets: many models, one result directory each, one JSON line each.
//!
//! - **Input**: a directory (every mesh file in it, by extension, sorted by name; `.ele`
//!   files are skipped since `.node` names the TetGen pair) or a list file (one path per
//!   line, `#` comments; relative paths are relative to the list's directory).
//! - **Sharding**: `--shard i/n` keeps the models whose index in the sorted list is ≡ i
//!   (mod n), so n array jobs of a cluster scheduler (Slurm `--array=0-(n-1)` with
//!   `--shard $SLURM_ARRAY_TASK_ID/n`, Kubernetes indexed jobs with
//!   `$JOB_COMPLETION_INDEX`) split a dataset with no other machinery.
//! - **Resumable**: a model whose record `OUT/.records/NAME.json` exists is skipped (its
//!   record is reported again); records are written atomically after the model's result
//!   directory, so an interrupted batch redoes only unfinished models.
//! - **Isolation**: a model's error (or even a panic) becomes its record's `error` and
//!   never stops the batch.
//! - **Output**: `OUT/NAME/` per model (see [`crate::output`]), and one JSON line per model
//!   in `OUT/batch-I-of-N.jsonl` (the shard's own file, so shards never write the same file).
//!
//! Cost: the sum of the models' runs, `jobs` at a time.

use crate::error::{Error, Result};
use crate::io::{self, Format};
use crate::output::{self, OutputOptions};
use crate::pipeline::{self, RunOptions};
use crate::progress::Progress;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// A shard `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Shard> {
        let bad = || Error::Option(format!("--shard must be I/N with 0 <= I < N, got {s:?}"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

/// The models named by `source` (a directory or a list file), sorted, deduplicated.
pub fn list_models(source: &Path) -> Result<Vec<PathBuf>> {
    let meta = std::fs::metadata(source).map_err(|e| Error::io(source, e))?;
    let mut models = Vec::new();
    if meta.is_dir() {
        let rd = std::fs::read_dir(source).map_err(|e| Error::io(source, e))?;
        for entry in rd {
            let entry = entry.map_err(|e| Error::io(source, e))?;
            let p = entry.path();
            if !p.is_file() {
                continue;
            }
            let ext = p
                .extension()
                .and_then(|e| e.to_str())
                .map(|e| e.to_ascii_lowercase());
            if ext.as_deref() == Some("ele") {
                continue;
            }
            if Format::of_path(&p).is_ok() {
                models.push(p);
            }
        }
    } else {
        let bytes = io::read_bytes(source)?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|_| Error::parse(source, "line 1", "a model list must be UTF-8 text"))?;
        let base = source.parent().unwrap_or(Path::new("."));
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let p = Path::new(line);
            models.push(if p.is_absolute() {
                p.to_path_buf()
            } else {
                base.join(p)
            });
        }
    }
    models.sort();
    models.dedup();
    Ok(models)
}

/// Result-directory name of a model: its file name with `.` replaced by `_` (so
/// `spot.obj` and `spot.off` do not collide).
pub fn model_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().replace(['.', ' ', '/'], "_"))
        .unwrap_or_else(|| "model".into())
}

/// Options of [`run_batch`].
#[derive(Clone, Debug)]
pub struct BatchOptions {
    pub run: RunOptions,
    pub output: OutputOptions,
    pub shard: Shard,
    /// Models run at the same time.
    pub jobs: usize,
}

/// What happened to one model (one JSON line).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Record {
    pub model: String,
    pub name: String,
    /// "ok", "failed-verification" or "error".
    pub status: String,
    pub error: Option<String>,
    /// Counts and verdicts (from `result.json`), when the run got that far.
    pub summary: Option<Value>,
    pub seconds: f64,
    /// The record comes from an earlier (resumed) batch.
    #[serde(default)]
    pub resumed: bool,
}

fn summary(run: &pipeline::Run) -> Value {
    json!({
        "vertices": run.prepared.mesh.positions.len(),
        "tets": run.prepared.mesh.tets.len(),
        "boundary_vertices": run.boundary.to_mesh.len(),
        "candidates": run.candidates.as_ref().map(|c| c.points.len()),
        "guards": run.guards.as_ref().map(|g| g.objective),
        "guard_lower_bound": run.guards.as_ref().map(|g| g.lower_bound),
        "guard_status": run.guards.as_ref().map(|g| g.status),
        "parts": run.decomposition.as_ref().map(|d| d.parts.len()),
        "all_certified": run.decomposition.as_ref().map(|d| d.parts.iter().all(|p| p.certificate.certified)),
        "ball_maps_bijective": run.ball_maps.as_ref().map(|m| m.iter().all(|p| p.map.success)),
        "warnings": run.prepared.warnings,
        "stage_seconds": run.stages.iter().map(|s| (s.stage.name(), s.seconds)).collect::<std::collections::BTreeMap<_, _>>(),
    })
}

fn run_one(model: &Path, dir: &Path, opts: &BatchOptions) -> Record {
    let t = Instant::now();
    let name = model_name(model);
    let mut rec = Record {
        model: model.display().to_string(),
        name: name.clone(),
        status: "error".into(),
        error: None,
        summary: None,
        seconds: 0.0,
        resumed: false,
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<Value> {
        let input = io::read(model)?;
        let run =
            pipeline::run(input, &opts.run, &Progress::hidden()).map_err(|e| e.with_path(model))?;
        let mut out_opts = opts.output.clone();
        out_opts.input_name = model
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        output::write_run(&dir.join(&name), &run, &out_opts)?;
        Ok(summary(&run))
    }));
    match outcome {
        Ok(Ok(s)) => {
            let ok = s["all_certified"].as_bool() != Some(false)
                && s["ball_maps_bijective"].as_bool() != Some(false);
            rec.status = if ok { "ok" } else { "failed-verification" }.into();
            rec.summary = Some(s);
        }
        Ok(Err(e)) => rec.error = Some(e.to_string()),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            rec.error = Some(format!("internal error (panic): {msg}"));
        }
    }
    rec.seconds = t.elapsed().as_secs_f64();
    rec
}

/// Run every model of this shard; returns the records in model order. `on_record` sees
/// each record as soon as it is final (for printing).
pub fn run_batch<F>(
    models: &[PathBuf],
    dir: &Path,
    opts: &BatchOptions,
    on_record: F,
) -> Result<Vec<Record>>
where
    F: Fn(&Record) + Sync,
{
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let records_dir = dir.join(".records");
    std::fs::create_dir_all(&records_dir).map_err(|e| Error::io(&records_dir, e))?;
    let mine: Vec<&PathBuf> = models
        .iter()
        .enumerate()
        .filter(|(i, _)| i % opts.shard.count == opts.shard.index)
        .map(|(_, m)| m)
        .collect();
    let results: Mutex<Vec<Option<Record>>> = Mutex::new(vec![None; mine.len()]);
    let next = AtomicUsize::new(0);
    let worker = || loop {
        let i = next.fetch_add(1, Ordering::SeqCst);
        if i >= mine.len() {
            break;
        }
        let rec = process_model(mine[i], dir, opts);
        on_record(&rec);
        if let Ok(mut r) = results.lock() {
            r[i] = Some(rec);
        }
    };
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1) {
            s.spawn(worker);
        }
    });
    let records: Vec<Record> = results
        .into_inner()
        .map_err(|_| Error::stage("batch", "a worker failed"))?
        .into_iter()
        .flatten()
        .collect();
    write_jsonl(dir, opts.shard, &records)?;
    Ok(records)
}

/// Run one model of a batch into `dir/NAME/`, or take its record from an earlier batch:
/// when `dir/.records/NAME.json` exists the record is read back (`resumed`), otherwise the
/// model is run (errors and panics become the record's `error`) and its record is written
/// atomically after its result directory. Never fails: this is what one batch worker (a
/// thread here, a Dask task in the Python package) does per model.
pub fn process_model(model: &Path, dir: &Path, opts: &BatchOptions) -> Record {
    let records_dir = dir.join(".records");
    let _ = std::fs::create_dir_all(&records_dir);
    let rpath = records_dir.join(format!("{}.json", model_name(model)));
    match std::fs::read(&rpath)
        .ok()
        .and_then(|b| serde_json::from_slice::<Record>(&b).ok())
    {
        Some(mut r) => {
            r.resumed = true;
            r
        }
        None => {
            let r = run_one(model, dir, opts);
            if let Ok(bytes) = serde_json::to_vec(&r) {
                let _ = io::atomic::write_bytes(&rpath, &bytes);
            }
            r
        }
    }
}

/// Path of a shard's JSON-lines file, `dir/batch-I-of-N.jsonl`.
pub fn jsonl_path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(format!("batch-{}-of-{}.jsonl", shard.index, shard.count))
}

/// Write the shard's JSON lines, one record per line in the given (model) order, rewritten
/// whole, atomically. Returns the file's path.
pub fn write_jsonl(dir: &Path, shard: Shard, records: &[Record]) -> Result<PathBuf> {
    let mut text = String::new();
    for r in records {
        if let Ok(line) = serde_json::to_string(r) {
            text.push_str(&line);
            text.push('\n');
        }
    }
    let path = jsonl_path(dir, shard);
    io::atomic::write_bytes(&path, text.as_bytes())?;
    Ok(path)
}
