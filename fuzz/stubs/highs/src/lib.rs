//! Empty stand-in for `highs` in the fuzz workspace: stardec's I/O and validation code (all
//! that the fuzz targets reach) does not use HiGHS. If stardec starts to call `highs` from
//! code the fuzz targets link, delete the `[patch.crates-io]` entry in `fuzz/Cargo.toml`.
