//! `benches/RESULTS.md`: each bench replaces its own section (between its markers) with the
//! figures of its latest run, with the command, commit and machine they were measured on.

/// Replace section `name` of `benches/RESULTS.md` with `title` and `body`.
pub fn write_section(name: &str, title: &str, body: &str) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/RESULTS.md");
    let (begin, end) = (
        format!("<!-- {name}:begin -->"),
        format!("<!-- {name}:end -->"),
    );
    let old = std::fs::read_to_string(path).unwrap_or_default();
    let section = format!("{begin}\n## {title}\n\n{}{body}{end}", provenance());
    let new = match (old.find(&begin), old.find(&end)) {
        (Some(a), Some(b)) if a < b => format!("{}{section}{}", &old[..a], &old[b + end.len()..]),
        _ if old.is_empty() => {
            format!("# Benchmark results (written by the benches)\n\n{section}\n")
        }
        _ => format!("{}\n\n{section}\n", old.trim_end()),
    };
    if let Err(e) = std::fs::write(path, new) {
        eprintln!("could not write {path}: {e}");
    }
}

/// "Commit …, N threads, CPU …" for the section header (best effort).
fn provenance() -> String {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!(
        "Measured at commit {commit}, {} threads, {cpu}.\n\n",
        rayon::current_num_threads()
    )
}
