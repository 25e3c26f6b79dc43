//! Fixtures shared by the io_* tests.
#![allow(dead_code)]

use stardec::{Surface, TetMesh};

/// Awkward but finite coordinates: values without short decimal forms, -0.0, subnormals,
/// huge and tiny magnitudes.
pub fn awkward(i: usize) -> f64 {
    const SPECIAL: [f64; 10] = [
        -0.0,
        5e-324,
        1.7976931348623157e308,
        1e-300,
        0.1,
        -2.5e-8,
        123456789.12345679,
        2.2250738585072014e-308,
        -1.0 / 3.0,
        std::f64::consts::PI,
    ];
    if i % 7 == 3 {
        SPECIAL[(i / 7) % SPECIAL.len()]
    } else {
        (i as f64) * 0.1 + 1.0 / 3.0 - (i % 5) as f64 * 1e-9
    }
}

/// A grid surface of `n × n` vertices with awkward coordinates (not closed: I/O does not
/// care), vertices numbered in order of first appearance in the triangle list.
pub fn grid_surface(n: usize) -> Surface {
    let mut s = Surface::default();
    for j in 0..n {
        for i in 0..n {
            let k = j * n + i;
            s.positions
                .push([i as f64 + awkward(k) * 1e-3, j as f64 - 0.5, awkward(k + 1)]);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let b = a + 1;
            let c = a + n as u32;
            let d = c + 1;
            s.triangles.push([a, b, d]);
            s.triangles.push([a, d, c]);
        }
    }
    s
}

/// The same grid with every coordinate rounded to f32 (what binary STL can hold), and
/// triangles ordered so that vertices appear in id order.
pub fn f32_surface(n: usize) -> Surface {
    let mut s = grid_surface(n);
    for p in &mut s.positions {
        for c in p.iter_mut() {
            *c = (*c as f32) as f64;
            if !c.is_finite() {
                *c = 1.5;
            }
        }
    }
    // Keep positions distinct after rounding (the welder merges equal ones).
    for (k, p) in s.positions.iter_mut().enumerate() {
        p[1] = k as f64 * 0.25;
    }
    // Renumber in order of first appearance.
    let mut new_id = vec![u32::MAX; s.positions.len()];
    let mut positions = Vec::new();
    for t in &mut s.triangles {
        for v in t.iter_mut() {
            if new_id[*v as usize] == u32::MAX {
                new_id[*v as usize] = positions.len() as u32;
                positions.push(s.positions[*v as usize]);
            }
            *v = new_id[*v as usize];
        }
    }
    s.positions = positions;
    s
}

/// A `k × k × k` grid of cubes, each split into 6 tets (Kuhn), awkward coordinates, labels
/// from -3 to 3.
pub fn cube_tets(k: usize) -> TetMesh {
    let n = k + 1;
    let id = |i: usize, j: usize, l: usize| (l * n * n + j * n + i) as u32;
    let mut m = TetMesh::default();
    for l in 0..n {
        for j in 0..n {
            for i in 0..n {
                let q = id(i, j, l) as usize;
                m.positions.push([
                    i as f64 + awkward(q) * 1e-6,
                    j as f64 + awkward(q + 3) * 1e-7,
                    l as f64 - awkward(q + 5) * 1e-8,
                ]);
            }
        }
    }
    let mut labels = Vec::new();
    for l in 0..k {
        for j in 0..k {
            for i in 0..k {
                let c = [
                    id(i, j, l),
                    id(i + 1, j, l),
                    id(i + 1, j + 1, l),
                    id(i, j + 1, l),
                    id(i, j, l + 1),
                    id(i + 1, j, l + 1),
                    id(i + 1, j + 1, l + 1),
                    id(i, j + 1, l + 1),
                ];
                for t in [
                    [0, 1, 2, 6],
                    [0, 2, 3, 6],
                    [0, 3, 7, 6],
                    [0, 7, 4, 6],
                    [0, 4, 5, 6],
                    [0, 5, 1, 6],
                ] {
                    m.tets.push([c[t[0]], c[t[1]], c[t[2]], c[t[3]]]);
                    labels.push(((i + 2 * j + 3 * l) % 7) as i32 - 3);
                }
            }
        }
    }
    m.labels = Some(labels);
    m
}

/// Positions equal bit for bit.
pub fn same_bits(a: &[[f64; 3]], b: &[[f64; 3]]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(p, q)| (0..3).all(|k| p[k].to_bits() == q[k].to_bits()))
}

/// Asserts that `r` is an error whose message names `file` and a location, and returns it.
pub fn expect_err<T: std::fmt::Debug>(r: stardec::Result<T>, file: &std::path::Path) -> String {
    let e = match r {
        Ok(v) => panic!("{}: expected an error, got {v:?}", file.display()),
        Err(e) => e.to_string(),
    };
    let name = file.file_name().unwrap().to_string_lossy();
    assert!(
        e.contains(&*name),
        "error does not name the file {name}: {e}"
    );
    assert!(
        [
            "line ",
            "byte ",
            "cell ",
            "point ",
            "header",
            "cells",
            "points",
            "triangle "
        ]
        .iter()
        .any(|w| e.contains(w))
            || e.contains("directory")
            || e.contains("regular file"),
        "error has no location: {e}"
    );
    e
}

/// The meshio cross-checks need `python3` with meshio and numpy: where either is missing the
/// calling test fails, naming the missing tool and how to install it (`.ci/run` does).
pub fn require_meshio() {
    let why = match std::process::Command::new("python3")
        .args(["-c", "import meshio, numpy"])
        .output()
    {
        Err(e) => format!("python3 cannot be run ({e}); install it with `apt-get install -y python3 python3-pip`"),
        Ok(o) if !o.status.success() => format!(
            "python3 cannot import meshio/numpy ({}); install them with `python3 -m pip install meshio` \
             (add `--break-system-packages` on Debian 12+), or `apt-get install -y python3-meshio`",
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Ok(_) => return,
    };
    panic!("the meshio cross-check needs python3 with meshio: {why}");
}
