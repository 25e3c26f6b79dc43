//! Helpers shared by the CLI tests (`cli_basic`, `cli_pipeline`): run the `stardec` binary,
//! read its output, find the shared test data (a missing file fails the test loudly).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `../shared/REL`, which must exist.
pub fn shared(rel: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(rel);
    assert!(
        p.exists(),
        "shared test data missing: {} (tests need ../shared next to the checkout)",
        p.display()
    );
    p
}

/// Run the `stardec` binary with `args`.
pub fn stardec(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stardec"))
        .args(args)
        .output()
        .expect("run stardec")
}

/// Standard output followed by standard error.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
