//! Fuzz `stardec::io::obj::parse`: any bytes give a mesh or an `Err`, never a panic, an
//! abort or an allocation sized by a lying header; an accepted mesh has indices in range.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = stardec::io::obj::parse(Path::new("fuzz.obj"), data) {
        stardec_fuzz::check_surface(&m);
    }
});
