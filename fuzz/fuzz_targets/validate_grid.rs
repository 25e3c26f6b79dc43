//! Fuzz surface validation on tiny surfaces built directly from the bytes: a few vertices
//! on a coarse integer grid, so that coincident vertices, collinear corners, coplanar and
//! touching triangles and non-manifold configurations are common. Runs every check
//! (self-intersection, orientation, nesting). Never a panic; a surface that validates
//! passes an independent edge check.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some(mut s) = stardec_fuzz::grid_surface(data) else {
        return;
    };
    if stardec::mesh::validate::surface(&mut s).is_ok() {
        stardec_fuzz::check_valid_surface(&s);
    }
});
