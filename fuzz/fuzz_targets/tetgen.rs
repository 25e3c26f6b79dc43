//! Fuzz `stardec::io::tetgen::parse`: the input is split at its first 0x00 byte into the
//! `.node` and the `.ele` text (no 0x00: all `.node`, empty `.ele`). Any bytes give a mesh
//! or an `Err`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let (node, ele) = match data.iter().position(|&b| b == 0) {
        Some(k) => (&data[..k], &data[k + 1..]),
        None => (data, &[][..]),
    };
    if let Ok(m) =
        stardec::io::tetgen::parse(Path::new("fuzz.node"), node, Path::new("fuzz.ele"), ele)
    {
        stardec_fuzz::check_tets(&m);
    }
});
