#!/usr/bin/env python3
"""Cross-check stardec's mesh files against meshio (an independent implementation).

    meshio_check.py check DIR   read every file stardec wrote into DIR with meshio and compare
                                it with DIR/expected.json (points bit-exact except STL, which
                                holds float32; connectivity; labels and cell data)
    meshio_check.py write DIR   write the expected meshes with meshio's default settings into
                                DIR/meshio/ for stardec to read back

Prints one line per file and exits non-zero on the first mismatch. Needs `pip install meshio`.
"""
import json
import pathlib
import sys

import meshio
import numpy as np


def fail(msg):
    print(f"MISMATCH: {msg}")
    sys.exit(1)


def cells_of(mesh, kind):
    blocks = [c.data for c in mesh.cells if c.type == kind]
    if not blocks:
        return np.zeros((0, 4 if kind == "tetra" else 3), dtype=np.int64), []
    return np.concatenate(blocks), [i for i, c in enumerate(mesh.cells) if c.type == kind]


def cell_array(mesh, name, idx):
    if name not in mesh.cell_data:
        fail(f"cell data {name!r} missing (have {sorted(mesh.cell_data)})")
    return np.concatenate([np.asarray(mesh.cell_data[name][i]).ravel() for i in idx])


def floats(bits):
    """Floats sent as their IEEE-754 bit patterns (JSON numbers are not bit-exact)."""
    return np.array(bits, dtype=np.uint64).view(np.float64)


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64).tolist()


def load(d):
    exp = json.loads((d / "expected.json").read_text())
    tet = exp["tets"]
    surf = exp["surface"]
    return (
        floats(tet["positions_bits"]),
        np.array(tet["tets"], dtype=np.int64).reshape(-1, 4),
        np.array(tet["labels"], dtype=np.int64),
        floats(surf["positions_bits"]),
        np.array(surf["triangles"], dtype=np.int64).reshape(-1, 3),
        np.array(exp["part"], dtype=np.int64),
        floats(exp["quality_bits"]),
    )


def check(d):
    tp, tt, tl, sp, st, part, quality = load(d)
    label_names = {
        "mesh": "medit:ref",
        "msh": "gmsh:physical",
        "vtk": "label",
        "vtu": "label",
        "node": "tetgen:ref",
    }
    for f in sorted(d.iterdir()):
        if f.name == "expected.json" or f.is_dir() or f.suffix == ".ele":
            continue
        m = meshio.read(f)
        ext = f.suffix[1:]
        if ext in ("obj", "off", "stl", "ply"):
            tris, _ = cells_of(m, "triangle")
            want = sp.astype(np.float32).astype(np.float64) if ext == "stl" else sp
            if m.points.shape != want.shape:
                fail(f"{f.name}: points {m.points.shape} != {want.shape}")
            if ext == "stl":
                # meshio's STL reader welds by its own rule; compare triangle corners.
                got = m.points[tris]
                if got.shape != want[st].shape or not np.array_equal(got, want[st]):
                    fail(f"{f.name}: triangle corner coordinates differ")
            else:
                if not np.array_equal(m.points, want):
                    fail(f"{f.name}: points differ")
                if not np.array_equal(tris, st):
                    fail(f"{f.name}: triangles differ")
            print(f"ok {f.name}: {len(m.points)} points, {len(tris)} triangles")
            continue
        tets, idx = cells_of(m, "tetra")
        if m.points.shape != tp.shape or not np.array_equal(m.points, tp):
            fail(f"{f.name}: points differ ({m.points.shape} vs {tp.shape})")
        if not np.array_equal(tets, tt):
            fail(f"{f.name}: tets differ ({tets.shape} vs {tt.shape})")
        labels = cell_array(m, label_names[ext], idx)
        if not np.array_equal(labels.astype(np.int64), tl):
            fail(f"{f.name}: labels differ")
        extra = ""
        if f.stem.endswith("-data"):
            if not np.array_equal(cell_array(m, "part", idx).astype(np.int64), part):
                fail(f"{f.name}: cell data 'part' differs")
            if not np.array_equal(cell_array(m, "quality", idx).astype(np.float64), quality):
                fail(f"{f.name}: cell data 'quality' differs")
            extra = ", cell data part+quality"
        print(f"ok {f.name}: {len(m.points)} points, {len(tets)} tets, labels{extra}")


def write(d):
    pts, tt, lab, sp, st, part, _ = load(d)
    out = d / "meshio"
    out.mkdir(exist_ok=True)
    cells = [("tetra", tt)]
    lab = lab.astype(np.int32)
    part = part.astype(np.int32)
    per_format = {
        "m.mesh": {"medit:ref": [lab]},
        "m.msh": {"gmsh:physical": [lab], "gmsh:geometrical": [lab]},
        "m.vtk": {"label": [lab], "part": [part]},
        "m.vtu": {"label": [lab], "part": [part]},
        "m.node": {"tetgen:ref": [lab]},
    }
    for name, cd in per_format.items():
        # (".msh" alone would pick meshio's ANSYS writer.)
        # meshio's Gmsh default is binary 4.1, which stardec refuses; ask for ASCII.
        kw = {"file_format": "gmsh", "binary": False} if name.endswith(".msh") else {}
        meshio.write(out / name, meshio.Mesh(pts, cells, cell_data=cd), **kw)
        print(f"wrote {name}")
    meshio.write(out / "m22.msh", meshio.Mesh(pts, cells, cell_data=per_format["m.msh"]),
                 file_format="gmsh22", binary=False)
    meshio.write(out / "m42.vtk", meshio.Mesh(pts, cells, cell_data=per_format["m.vtk"]),
                 file_format="vtk42")
    meshio.write(out / "ascii.vtu", meshio.Mesh(pts, cells, cell_data=per_format["m.vtu"]),
                 binary=False)
    meshio.write(out / "raw.vtu", meshio.Mesh(pts, cells, cell_data=per_format["m.vtu"]),
                 compression=None)
    meshio.write(out / "ascii.vtk", meshio.Mesh(pts, cells, cell_data=per_format["m.vtk"]),
                 binary=False)
    st = [("triangle", st)]
    for name in ["s.obj", "s.off", "s.ply", "s.stl"]:
        meshio.write(out / name, meshio.Mesh(sp, st))
    meshio.write(out / "ascii.ply", meshio.Mesh(sp, st), binary=False)
    meshio.write(out / "binary.stl", meshio.Mesh(sp, st), binary=True)
    print("wrote surfaces")
    # What meshio itself reads back from each file it wrote: the reference for stardec's
    # readers (meshio's writers do not always print round-trip floats, so compare readers).
    # (meshio's Gmsh 4.1 writer has no $Entities, so it reads back no physical tags and the
    # entity tag, "gmsh:geometrical", is the label; stardec does the same.)
    label_keys = ["medit:ref", "gmsh:physical", "label", "tetgen:ref", "gmsh:geometrical"]
    ref = {}
    for f in sorted(out.iterdir()):
        if f.suffix == ".ele" or f.name == "reference.json":
            continue
        m = meshio.read(f)
        entry = {"points_bits": bits(m.points)}
        if f.suffix in (".obj", ".off", ".ply", ".stl"):
            tris, _ = cells_of(m, "triangle")
            entry["triangles"] = tris.tolist()
        else:
            tets, idx = cells_of(m, "tetra")
            entry["tets"] = tets.tolist()
            key = next(k for k in label_keys if k in m.cell_data)
            entry["labels"] = cell_array(m, key, idx).astype(np.int64).tolist()
        ref[f.name] = entry
    (out / "reference.json").write_text(json.dumps(ref))
    print(f"reference for {len(ref)} files")


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in ("check", "write"):
        print(__doc__)
        sys.exit(2)
    {"check": check, "write": write}[sys.argv[1]](pathlib.Path(sys.argv[2]))
