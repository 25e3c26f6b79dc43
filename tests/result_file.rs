//! `result.json` round-trips through the typed `ResultFile`: every file a run writes (full
//! pipeline, stopped after guarding with column generation, stopped after validation) reads
//! into `ResultFile` and writes back byte for byte; `param_dir` on a result directory
//! rewrites the same `result.json` the run wrote; `check_dir` passes it.

use stardec::pipeline::{self, RunOptions, Stage};
use stardec::progress::Progress;
use stardec::result::ResultFile;
use stardec::{check, output};
use std::path::Path;

fn write(spec: &str, opts: &RunOptions, dir: &Path) -> Vec<u8> {
    let (input, name) = pipeline::load_input(spec).unwrap();
    let run = pipeline::run(input, opts, &Progress::hidden()).unwrap();
    let out = output::OutputOptions {
        input_name: name,
        html: false,
        png: false,
        ..Default::default()
    };
    output::write_run(dir, &run, &out).unwrap();
    std::fs::read(dir.join("result.json")).unwrap()
}

fn round_trip(bytes: &[u8], what: &str) -> ResultFile {
    let r = ResultFile::from_json(bytes, Path::new("result.json"))
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let again = r.to_json().unwrap();
    assert!(
        again == bytes,
        "{what}: result.json does not round-trip:\n{}\n---\n{}",
        String::from_utf8_lossy(bytes),
        String::from_utf8_lossy(&again)
    );
    r
}

#[test]
fn a_full_run_round_trips_and_param_dir_rewrites_it_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("l");
    let bytes = write("builtin:l-block", &RunOptions::default(), &dir);
    let r = round_trip(&bytes, "l-block");
    assert!(r.parts.is_some() && r.param.is_some() && r.skeleton.is_some());
    // Re-running the ball maps from the files gives the very same result.json.
    let rep = output::param_dir(&dir, &Default::default(), &Progress::hidden()).unwrap();
    assert_eq!(rep.bijective, rep.parts);
    assert_eq!(std::fs::read(dir.join("result.json")).unwrap(), bytes);
    assert!(check::check_dir(&dir).unwrap().ok);
}

#[test]
fn partial_runs_round_trip() {
    let tmp = tempfile::tempdir().unwrap();
    let guard = RunOptions {
        until: Some(Stage::Guard),
        column_generation: Some(Default::default()),
        ..Default::default()
    };
    let bytes = write("builtin:comb-2", &guard, &tmp.path().join("g"));
    let r = round_trip(&bytes, "comb-2 until guard");
    assert!(r.guards.is_some() && r.column_generation.is_some() && r.parts.is_none());
    let validate = RunOptions {
        until: Some(Stage::Validate),
        ..Default::default()
    };
    let bytes = write("builtin:cube", &validate, &tmp.path().join("v"));
    let r = round_trip(&bytes, "cube until validate");
    assert!(r.skeleton.is_none() && r.candidates.is_none() && r.visibility.is_none());
    // A result without parts: check and param say so.
    let e = check::check_dir(&tmp.path().join("v"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no \"parts\" array"), "{e}");
}
