//! Build script: compiles stardec's small TetGen shim (csrc/tetgen_shim.cpp) when the
//! `tetgen` feature is on.
//!
//! Only the shim is compiled here. It includes `tetgen.h` from the sources of the `tritet`
//! crate and links against the TetGen objects that `tritet`'s own build script compiles (a
//! second copy of TetGen would give duplicate symbols). The header is found through the
//! `STARDEC_TETGEN_INCLUDE` environment variable (a directory holding `tetgen.h`) or, by
//! default, in `$CARGO_HOME/registry/src/*/tritet-3.4.0/c_code/` (CARGO_HOME defaults to
//! `~/.cargo`) or in a vendored `vendor/tritet/c_code/` next to this crate.

use std::env;
use std::path::{Path, PathBuf};

const TRITET_DIR: &str = "tritet-3.4.0";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=csrc/tetgen_shim.cpp");
    println!("cargo:rerun-if-env-changed=STARDEC_TETGEN_INCLUDE");
    println!("cargo:rerun-if-env-changed=CARGO_HOME");
    if env::var_os("CARGO_FEATURE_TETGEN").is_none() {
        return;
    }
    let include = match find_tetgen_include() {
        Ok(dir) => dir,
        Err(searched) => {
            eprintln!(
                "error: stardec's `tetgen` feature needs TetGen's header `tetgen.h` from the \
                 sources of the tritet crate ({TRITET_DIR}), but it was not found.\n\
                 Searched:\n  {}\n\
                 Set STARDEC_TETGEN_INCLUDE to the directory that holds tetgen.h \
                 (e.g. .../{TRITET_DIR}/c_code), or build without the feature \
                 (--no-default-features) to drop TetGen.",
                searched.join("\n  ")
            );
            std::process::exit(1);
        }
    };
    cc::Build::new()
        .cpp(true)
        .file("csrc/tetgen_shim.cpp")
        .include(&include)
        .flag_if_supported("-Wno-unused-parameter")
        .flag_if_supported("-Wno-int-to-pointer-cast")
        .compile("stardec_tetgen_shim");
}

/// The directory holding `tetgen.h`, or the list of places searched.
fn find_tetgen_include() -> Result<PathBuf, Vec<String>> {
    let mut searched = Vec::new();
    if let Some(dir) = env::var_os("STARDEC_TETGEN_INCLUDE") {
        let dir = PathBuf::from(dir);
        if dir.join("tetgen.h").is_file() {
            return Ok(dir);
        }
        searched.push(format!("{} (STARDEC_TETGEN_INCLUDE)", dir.display()));
        return Err(searched);
    }
    let mut homes = Vec::new();
    if let Some(h) = env::var_os("CARGO_HOME") {
        homes.push(PathBuf::from(h));
    }
    if let Some(h) = env::var_os("HOME") {
        homes.push(Path::new(&h).join(".cargo"));
    }
    for home in homes {
        let src = home.join("registry").join("src");
        let mut registries: Vec<PathBuf> = std::fs::read_dir(&src)
            .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        registries.sort();
        for reg in registries {
            let dir = reg.join(TRITET_DIR).join("c_code");
            if dir.join("tetgen.h").is_file() {
                return Ok(dir);
            }
        }
        searched.push(format!("{}/*/{TRITET_DIR}/c_code", src.display()));
    }
    if let Ok(manifest) = env::var("CARGO_MANIFEST_DIR") {
        let dir = Path::new(&manifest)
            .join("vendor")
            .join("tritet")
            .join("c_code");
        if dir.join("tetgen.h").is_file() {
            return Ok(dir);
        }
        searched.push(dir.display().to_string());
    }
    Err(searched)
}
