//! Fuzz tet-mesh validation on tiny meshes built directly from the bytes (a few vertices on
//! a 0..=2 integer grid, so zero-volume tets, repeated faces and non-conforming pairs are
//! common). Never a panic; a mesh that validates has positively oriented tets (checked
//! with the exact predicate) and a boundary that passes the independent edge check.
#![no_main]

use libfuzzer_sys::fuzz_target;
use stardec::geometry::predicates::{orient3d, Sign};

fuzz_target!(|data: &[u8]| {
    let Some(mut m) = stardec_fuzz::grid_tets(data) else {
        return;
    };
    if stardec::mesh::validate::tet_mesh(&mut m).is_ok() {
        for t in &m.tets {
            let [a, b, c, d] = t.map(|v| m.positions[v as usize]);
            assert_eq!(orient3d(&a, &b, &c, &d), Sign::Positive, "{t:?}");
        }
        let adj = m.adjacency().expect("validated mesh has adjacency");
        stardec_fuzz::check_valid_surface(&m.boundary(&adj).surface);
    }
});
