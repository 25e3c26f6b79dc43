//! Without the `tetgen` feature, surface input gets a clear error (run with
//! `cargo test --release --no-default-features --test tetrahedralize_nofeature`).
//! With the feature on, this file checks that the same calls succeed instead.

use stardec::tetrahedralize::{delaunay, tetrahedralize, Options};

#[test]
fn tetrahedralize_needs_the_feature() {
    let s = stardec::shapes::cube(1);
    let r = tetrahedralize(&s, &Options::default());
    let d = delaunay(&s.positions);
    if cfg!(feature = "tetgen") {
        assert!(r.is_ok() && d.is_ok());
    } else {
        let e = r.unwrap_err().to_string();
        assert!(
            e.contains("needs TetGen") && e.contains("`tetgen` cargo feature"),
            "{e}"
        );
        assert!(d.unwrap_err().to_string().contains("needs TetGen"));
    }
}
