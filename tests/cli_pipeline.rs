//! The whole pipeline through the `stardec` binary: result directories, re-verification by
//! `check`, known answers on built-in solids, determinism across thread counts and runs,
//! batch runs (resume, shards, failures isolated), and atomic result directories.

mod cli_common;

use cli_common::{shared, stardec, text};
use std::path::Path;

/// `stardec run SPEC -o OUT --no-html --no-png`, which must succeed.
fn run_quick(spec: &str, out: &Path) {
    let o = stardec(&[
        "run",
        spec,
        "-o",
        out.to_str().unwrap(),
        "--no-html",
        "--no-png",
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

fn result(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("result.json")).unwrap()).unwrap()
}

#[test]
fn run_writes_a_complete_result_that_check_reverifies() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cube");
    let o = stardec(&[
        "run",
        "builtin:cube",
        "-o",
        out.to_str().unwrap(),
        "--export-visibility",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "result.json",
        "timings.json",
        "parts.mesh",
        "parts.vtu",
        "report.html",
        "preview.png",
        "skeleton.obj",
        "visibility.mtx",
        "param/part-0.mesh",
        "param/part-0.ball.mesh",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let r = result(&out);
    // A cube needs one guard, proven optimal, and is one star part.
    assert_eq!(r["guards"].as_array().unwrap().len(), 1);
    assert_eq!(r["guarding"]["status"], "optimal");
    assert_eq!(r["guarding"]["lower_bound"], 1);
    assert_eq!(r["parts"].as_array().unwrap().len(), 1);
    assert_eq!(r["parts"][0]["certified"], true);
    assert_eq!(r["param"][0]["inverted"], 0);
    assert_eq!(r["param"][0]["success"], true);
    // The visibility export: rows = tet-mesh vertices, one entry per visible pair.
    let mtx = std::fs::read_to_string(out.join("visibility.mtx")).unwrap();
    let header: Vec<&str> = mtx
        .lines()
        .find(|l| !l.starts_with('%'))
        .unwrap()
        .split_whitespace()
        .collect();
    assert_eq!(
        header[0].parse::<usize>().unwrap(),
        r["mesh"]["vertices"].as_u64().unwrap() as usize
    );
    assert_eq!(
        header[2].parse::<usize>().unwrap(),
        r["visibility"]["visible_pairs"].as_u64().unwrap() as usize
    );
    // check re-verifies from the files alone.
    let c = stardec(&["check", out.to_str().unwrap()]);
    assert!(c.status.success(), "{}", text(&c));
    assert!(text(&c).contains("every check passed"), "{}", text(&c));
    // meshio-independent sanity: parts.mesh labels are part ids + 1.
    let m = stardec::io::read_tet_mesh(&out.join("parts.mesh")).unwrap();
    assert!(m.labels.unwrap().iter().all(|&l| l == 1));
}

#[test]
fn check_detects_a_tampered_result() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("l");
    run_quick("builtin:l-block", &out);
    // Move the guard far outside its part: the certificate must fail.
    let mut r = result(&out);
    r["parts"][0]["guard_position"] = serde_json::json!([100.0, 100.0, 100.0]);
    std::fs::write(out.join("result.json"), serde_json::to_vec(&r).unwrap()).unwrap();
    let c = stardec(&["check", out.to_str().unwrap()]);
    assert!(!c.status.success(), "{}", text(&c));
    assert!(text(&c).contains("NOT star-shaped"), "{}", text(&c));
    // Pull one ball vertex off the sphere: the ball map check must fail.
    run_quick("builtin:l-block", &out);
    let bp = out.join("param/part-0.ball.mesh");
    let mut ball = stardec::io::read_tet_mesh(&bp).unwrap();
    let far = ball.positions.len() - 1;
    ball.positions[far] = [3.0, 0.0, 0.0];
    stardec::io::write_tet_mesh(&bp, &ball).unwrap();
    let c = stardec(&["check", out.to_str().unwrap()]);
    assert!(!c.status.success(), "{}", text(&c));
    assert!(text(&c).contains("FAILED"), "{}", text(&c));
}

#[test]
fn results_are_identical_across_thread_counts_and_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let mut outs = Vec::new();
    for (i, threads) in ["1", "2", "2"].iter().enumerate() {
        let out = tmp.path().join(format!("r{i}"));
        let o = stardec(&[
            "--threads",
            threads,
            "run",
            "builtin:l-block",
            "-o",
            out.to_str().unwrap(),
            "--no-html",
        ]);
        assert!(o.status.success(), "{}", text(&o));
        outs.push(out);
    }
    for f in [
        "result.json",
        "parts.mesh",
        "parts.vtu",
        "skeleton.obj",
        "preview.png",
        "param/part-0.mesh",
        "param/part-0.ball.mesh",
    ] {
        let a = std::fs::read(outs[0].join(f)).unwrap();
        for o in &outs[1..] {
            assert!(
                a == std::fs::read(o.join(f)).unwrap(),
                "{f} differs between runs"
            );
        }
    }
}

#[test]
fn batch_isolates_failures_resumes_and_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    std::fs::create_dir(&data).unwrap();
    // Two good solids and two broken files.
    stardec::io::write_surface(&data.join("cube.obj"), &stardec::shapes::cube(2)).unwrap();
    stardec::io::write_surface(&data.join("lblock.off"), &stardec::shapes::l_block(2)).unwrap();
    std::fs::copy(
        shared("models/bad/open-alligator.obj"),
        data.join("open.obj"),
    )
    .unwrap();
    std::fs::write(data.join("garbage.stl"), b"\x00\x01garbage").unwrap();
    let out = tmp.path().join("out");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "batch".to_string(),
            data.to_str().unwrap().to_string(),
            "-o".into(),
            out.to_str().unwrap().into(),
            "--no-html".into(),
            "--no-png".into(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        let refs: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        stardec(&refs)
    };
    let o = run(&["--jobs", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(out.join("batch-0-of-1.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    let status = |name: &str| {
        lines
            .iter()
            .find(|l| l["name"] == name)
            .map(|l| {
                (
                    l["status"].as_str().unwrap().to_string(),
                    l["error"].clone(),
                )
            })
            .unwrap()
    };
    assert_eq!(status("cube_obj").0, "ok");
    assert_eq!(status("lblock_off").0, "ok");
    let (s, e) = status("open_obj");
    assert_eq!(s, "error");
    assert!(e.as_str().unwrap().contains("not closed"), "{e}");
    let (s, e) = status("garbage_stl");
    assert_eq!(s, "error");
    assert!(e.as_str().unwrap().contains("garbage.stl"), "{e}");
    assert!(out.join("cube_obj/result.json").is_file());
    // Resume: nothing is recomputed.
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let again = std::fs::read_to_string(out.join("batch-0-of-1.jsonl")).unwrap();
    assert_eq!(again.lines().count(), 4);
    assert!(
        again.lines().all(|l| l.contains("\"resumed\":true")),
        "{again}"
    );
    // Shards partition the models.
    let out2 = tmp.path().join("sharded");
    let mut seen = Vec::new();
    for shard in ["0/2", "1/2"] {
        let o = stardec(&[
            "batch",
            data.to_str().unwrap(),
            "-o",
            out2.to_str().unwrap(),
            "--shard",
            shard,
            "--no-html",
            "--no-png",
        ]);
        assert!(
            o.status.code() == Some(0) || o.status.code() == Some(2),
            "{}",
            text(&o)
        );
        let f = out2.join(format!("batch-{}-of-2.jsonl", &shard[..1]));
        for l in std::fs::read_to_string(f).unwrap().lines() {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            seen.push(v["name"].as_str().unwrap().to_string());
        }
    }
    seen.sort();
    assert_eq!(seen, ["cube_obj", "garbage_stl", "lblock_off", "open_obj"]);
}

#[test]
fn failed_run_leaves_no_result_directory_and_keeps_an_old_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("res");
    run_quick("builtin:cube", &out);
    let before = std::fs::read(out.join("result.json")).unwrap();
    // A failing run into the same directory leaves the old result untouched.
    let o = stardec(&[
        "run",
        shared("models/bad/open-bunny.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(out.join("result.json")).unwrap(), before);
    // A failing run into a new directory creates nothing.
    let fresh = tmp.path().join("fresh");
    let o = stardec(&[
        "run",
        shared("models/bad/self-intersecting-cow.obj")
            .to_str()
            .unwrap(),
        "-o",
        fresh.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(!fresh.exists());
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        leftovers.iter().all(|n| !n.contains("partial")),
        "{leftovers:?}"
    );
    // A directory that is not a stardec result is never replaced.
    let other = tmp.path().join("mine");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), b"keep me").unwrap();
    let o = stardec(&["run", "builtin:cube", "-o", other.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o).contains("refusing"), "{}", text(&o));
    assert_eq!(std::fs::read(other.join("notes.txt")).unwrap(), b"keep me");
}

/// The README's first command: `stardec demo` (torus-cone, 188k tets) exits 0, which needs
/// every part certified and every ball map bijective; `check` re-verifies the directory from
/// its files. Three of its parts have thin kernels (grazing boundary faces) and needed the
/// refinement portfolio of `param` to map without inverted tets.
#[test]
fn demo_passes_every_check() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let o = stardec(&["demo", "-o", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", text(&o));
    let r = result(&out);
    let parts = r["parts"].as_array().unwrap();
    let maps = r["param"].as_array().unwrap();
    assert!(parts.len() > 1, "the torus-cone needs several parts");
    assert_eq!(maps.len(), parts.len());
    for (p, m) in parts.iter().zip(maps) {
        assert_eq!(p["certified"], true, "part {}", p["id"]);
        assert_eq!(m["success"], true, "ball map of part {}", m["part"]);
        assert_eq!(m["inverted"], 0, "ball map of part {}", m["part"]);
        assert_eq!(m["flat"], 0, "ball map of part {}", m["part"]);
    }
    // Cone cells: the demo's small parts include some that only a cone re-mesh dissolves;
    // their tets have no input tet (-1 in parent.txt) and are certified and mapped above.
    let stats = &r["decomposition"]["stats"];
    let coned = stats["cone_parts"].as_u64().unwrap_or(0);
    assert!(coned >= 1, "no part dissolved by a cone: {stats}");
    let parent = std::fs::read_to_string(out.join("parent.txt")).unwrap();
    let remeshed = parent.lines().filter(|l| l.trim() == "-1").count() as u64;
    assert!(
        remeshed >= 1 && remeshed <= stats["cone_tets"].as_u64().unwrap(),
        "{remeshed} tets without an input tet, stats {stats}"
    );
    let c = stardec(&["check", out.to_str().unwrap()]);
    assert!(c.status.success(), "{}", text(&c));
    assert!(text(&c).contains("every check passed"), "{}", text(&c));
}
