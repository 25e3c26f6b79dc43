//! Fuzz surface validation behind the text readers: byte 0 chooses OBJ (even) or OFF (odd),
//! the rest is parsed and, when it parses, validated (`stardec::mesh::validate::surface`,
//! self-intersection included). Never a panic; a surface that validates passes an
//! independent edge check.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stardec::io;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let parsed = if sel % 2 == 0 {
        io::obj::parse(Path::new("fuzz.obj"), rest)
    } else {
        io::off::parse(Path::new("fuzz.off"), rest)
    };
    let Ok(mut s) = parsed else {
        return;
    };
    // Keep each run cheap: validation is O(n log n) but the fuzzer wants many runs.
    if s.triangles.len() > 2000 {
        return;
    }
    if stardec::mesh::validate::surface(&mut s).is_ok() {
        stardec_fuzz::check_valid_surface(&s);
    }
});
