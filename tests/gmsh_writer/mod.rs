//! An independent writer of Gmsh `.msh` 2.2 and 4.1 files, binary in either byte order or
//! ASCII with the same content, for testing the reader (stardec itself writes ASCII 2.2
//! only). Written from the Gmsh file format documentation, sharing no code with
//! `stardec::io::gmsh`.
#![allow(dead_code)]

use stardec::TetMesh;

/// What to put in the file.
#[derive(Clone, Copy, Debug)]
pub struct Opts {
    /// 4.1 (else 2.2).
    pub v41: bool,
    /// Big-endian (else little-endian).
    pub big: bool,
    /// 4.1 only: size of `size_t` (4 or 8).
    pub size_t: usize,
    /// Sparse node tags, extra sections (`$PhysicalNames`, `$NodeData`), extra element
    /// types (points, triangles, 10-node tets) and several node/element blocks, parametric
    /// nodes (4.1), a volume with two physical tags (4.1).
    pub extras: bool,
}

struct W {
    b: Vec<u8>,
    big: bool,
    size_t: usize,
    /// Numbers as text, one record per line (else binary).
    ascii: bool,
}

impl W {
    fn s(&mut self, t: &str) {
        self.b.extend_from_slice(t.as_bytes());
    }
    /// A number as an ASCII field.
    fn word(&mut self, t: String) {
        if !matches!(self.b.last(), None | Some(b'\n')) {
            self.b.push(b' ');
        }
        self.s(&t);
    }
    /// End of a record: a line end in ASCII, nothing in binary.
    fn nl(&mut self) {
        if self.ascii {
            self.b.push(b'\n');
        }
    }
    fn int(&mut self, v: i32) {
        if self.ascii {
            return self.word(v.to_string());
        }
        let a = if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.b.extend_from_slice(&a);
    }
    fn size(&mut self, v: u64) {
        if self.ascii {
            return self.word(v.to_string());
        }
        if self.size_t == 8 {
            let a = if self.big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            self.b.extend_from_slice(&a);
        } else {
            let v = u32::try_from(v).expect("fits size_t 4");
            let a = if self.big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            self.b.extend_from_slice(&a);
        }
    }
    fn f(&mut self, v: f64) {
        if self.ascii {
            return self.word(format!("{v:?}"));
        }
        let a = if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.b.extend_from_slice(&a);
    }
}

/// Node tag of vertex `i`.
pub fn node_tag(i: usize, o: &Opts) -> u64 {
    if o.extras {
        10 * i as u64 + 7
    } else {
        i as u64 + 1
    }
}

/// Runs of consecutive tets with the same label: (label, first tet, count).
fn runs(m: &TetMesh) -> Vec<(i32, usize, usize)> {
    let labels = m.labels.clone().unwrap_or_else(|| vec![1; m.tets.len()]);
    let mut out: Vec<(i32, usize, usize)> = Vec::new();
    for (t, &l) in labels.iter().enumerate() {
        match out.last_mut() {
            Some(r) if r.0 == l => r.2 += 1,
            _ => out.push((l, t, 1)),
        }
    }
    out
}

/// The binary `.msh` bytes of `m`. The mesh read back must equal `m` (positions bit for
/// bit, tets in order, labels; without labels 2.2 gives none, 4.1 gives the entity tag 1).
pub fn binary_msh(m: &TetMesh, o: &Opts) -> Vec<u8> {
    msh(m, o, false)
}

/// The ASCII `.msh` text of `m` with the same sections, entities, blocks and records as
/// [`binary_msh`] (`big` and `size_t` do not apply); it must read back the same.
pub fn ascii_msh(m: &TetMesh, o: &Opts) -> Vec<u8> {
    msh(m, o, true)
}

/// A 2.2 element run of type `ty` with `ntags` tags: binary, a block header then the
/// records; ASCII, one line `number type ntags tags nodes` per element.
fn v2_elements(w: &mut W, ty: i32, ntags: i32, records: &[(i32, Vec<i32>, Vec<i32>)]) {
    if !w.ascii {
        w.int(ty);
        w.int(records.len() as i32);
        w.int(ntags);
    }
    for (number, tags, nodes) in records {
        w.int(*number);
        if w.ascii {
            w.int(ty);
            w.int(ntags);
        }
        for &t in tags.iter().chain(nodes) {
            w.int(t);
        }
        w.nl();
    }
}

fn msh(m: &TetMesh, o: &Opts, ascii: bool) -> Vec<u8> {
    let mut w = W {
        b: Vec::new(),
        big: o.big,
        size_t: if o.v41 { o.size_t } else { 8 },
        ascii,
    };
    w.s("$MeshFormat\n");
    let ftype = if ascii { 0 } else { 1 };
    if o.v41 {
        w.s(&format!(
            "4.1 {ftype} {}\n",
            if ascii { 8 } else { o.size_t }
        ));
    } else {
        w.s(&format!("2.2 {ftype} 8\n"));
    }
    if !ascii {
        w.int(1);
        w.s("\n");
    }
    w.s("$EndMeshFormat\n");
    if o.extras {
        w.s("$PhysicalNames\n2\n3 1 \"inside\"\n2 9 \"skin $EndNodes\"\n$EndPhysicalNames\n");
    }
    let n = m.positions.len();
    let runs = runs(m);
    if o.v41 {
        write_v41(&mut w, m, o, &runs);
    } else {
        w.s(&format!("$Nodes\n{n}\n"));
        for (i, p) in m.positions.iter().enumerate() {
            w.int(node_tag(i, o) as i32);
            for &c in p {
                w.f(c);
            }
            w.nl();
        }
        w.s("\n$EndNodes\n");
        let ntri = m.tets.len().min(3);
        let extra = if o.extras { ntri + 2 } else { 0 };
        w.s(&format!("$Elements\n{}\n", m.tets.len() + extra));
        let mut number = 1;
        let tag = |v: u32| node_tag(v as usize, o) as i32;
        let mut next = || {
            number += 1;
            number - 1
        };
        if o.extras {
            // Two points (type 15), no tags.
            let recs: Vec<_> = [0u32, 1].map(|v| (next(), vec![], vec![tag(v)])).into();
            v2_elements(&mut w, 15, 0, &recs);
        }
        for &(label, first, count) in &runs {
            let recs: Vec<_> = m.tets[first..first + count]
                .iter()
                .map(|t| (next(), vec![label, label + 100], t.map(tag).to_vec()))
                .collect();
            v2_elements(&mut w, 4, 2, &recs);
        }
        if o.extras {
            // Up to three triangles with 3 tags, then nothing else.
            let recs: Vec<_> = m.tets[..ntri]
                .iter()
                .map(|t| {
                    (
                        next(),
                        vec![9, 9, 0],
                        t[..3].iter().map(|&v| tag(v)).collect(),
                    )
                })
                .collect();
            v2_elements(&mut w, 2, 3, &recs);
        }
        w.s("\n$EndElements\n");
    }
    if o.extras {
        // Binary node data: one double per node.
        w.s("$NodeData\n1\n\"value\"\n1\n0.0\n3\n0\n1\n");
        w.s(&format!("{n}\n"));
        for i in 0..n {
            w.int(node_tag(i, o) as i32);
            w.f(i as f64 * 0.5);
            w.nl();
        }
        w.s("\n$EndNodeData\n");
    }
    w.b
}

fn write_v41(w: &mut W, m: &TetMesh, o: &Opts, runs: &[(i32, usize, usize)]) {
    let n = m.positions.len();
    // Volumes: one per distinct label, tag = 1 + index of first appearance.
    let mut labels: Vec<i32> = Vec::new();
    for r in runs {
        if !labels.contains(&r.0) {
            labels.push(r.0);
        }
    }
    let vol_tag = |l: i32| 1 + labels.iter().position(|&x| x == l).expect("label") as i32;
    w.s("$Entities\n");
    w.size(1); // points
    w.size(0); // curves
    w.size(1); // surfaces
    w.size(labels.len() as u64);
    w.nl();
    // Point 1 at the origin with one physical tag.
    w.int(1);
    for _ in 0..3 {
        w.f(0.0);
    }
    w.size(1);
    w.int(77);
    w.nl();
    // Surface 1: no physical tag, two bounding curves.
    w.int(1);
    for _ in 0..6 {
        w.f(0.5);
    }
    w.size(0);
    w.size(2);
    w.int(1);
    w.int(-2);
    w.nl();
    for &l in &labels {
        w.int(vol_tag(l));
        for _ in 0..6 {
            w.f(-1.0);
        }
        if o.extras && l == labels[0] {
            w.size(2);
            w.int(l);
            w.int(12345);
        } else {
            w.size(1);
            w.int(l);
        }
        w.size(1);
        w.int(1);
        w.nl();
    }
    w.s("\n$EndEntities\n");
    // Nodes: one block, or (extras) a volume block and a parametric surface block.
    w.s("$Nodes\n");
    let split = if o.extras { n / 2 } else { n };
    let blocks: Vec<(i32, i32, i32, std::ops::Range<usize>)> = if o.extras {
        vec![(3, 1, 0, 0..split), (2, 1, 1, split..n)]
    } else {
        vec![(3, 1, 0, 0..n)]
    };
    w.size(blocks.len() as u64);
    w.size(n as u64);
    w.size(node_tag(0, o));
    w.size(node_tag(n - 1, o));
    w.nl();
    for (dim, tag, param, r) in blocks {
        w.int(dim);
        w.int(tag);
        w.int(param);
        w.size(r.len() as u64);
        w.nl();
        for i in r.clone() {
            w.size(node_tag(i, o));
            w.nl();
        }
        for i in r {
            for &c in &m.positions[i] {
                w.f(c);
            }
            if param != 0 {
                for k in 0..dim {
                    w.f(k as f64 + 0.25);
                }
            }
            w.nl();
        }
    }
    w.s("\n$EndNodes\n");
    w.s("$Elements\n");
    let extra_blocks = if o.extras { 2 } else { 0 };
    let ntri = m.tets.len().min(2);
    let extra_elems = if o.extras { ntri + 1 } else { 0 };
    w.size((runs.len() + extra_blocks) as u64);
    w.size((m.tets.len() + extra_elems) as u64);
    w.size(1);
    w.size((m.tets.len() + extra_elems) as u64);
    w.nl();
    let mut number = 1u64;
    if o.extras {
        // Two triangles on surface 1.
        w.int(2);
        w.int(1);
        w.int(2);
        w.size(ntri as u64);
        w.nl();
        for t in &m.tets[..ntri] {
            w.size(number);
            number += 1;
            for &v in &t[..3] {
                w.size(node_tag(v as usize, o));
            }
            w.nl();
        }
    }
    for &(label, first, count) in runs {
        w.int(3);
        w.int(if m.labels.is_some() {
            vol_tag(label)
        } else {
            1
        });
        w.int(4);
        w.size(count as u64);
        w.nl();
        for t in &m.tets[first..first + count] {
            w.size(number);
            number += 1;
            for &v in t {
                w.size(node_tag(v as usize, o));
            }
            w.nl();
        }
    }
    if o.extras {
        // One 10-node tet (type 11), which is skipped.
        w.int(3);
        w.int(1);
        w.int(11);
        w.size(1);
        w.nl();
        w.size(number);
        for k in 0..10 {
            w.size(node_tag(k % n, o));
        }
        w.nl();
    }
    w.s("\n$EndElements\n");
}
