//! Fuzz `stardec::io::stl::parse`: any bytes give a mesh or an `Err`, never a panic, an
//! abort or an allocation sized by a lying header; an accepted mesh has indices in range.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = stardec::io::stl::parse(Path::new("fuzz.stl"), data) {
        stardec_fuzz::check_surface(&m);
    }
});
