"""The Python package against the library's known answers and the CLI's own files."""

import importlib
import json
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

import stardec

FAST = dict(html=False, png=False)


def need(module: str, pip: str):
    """Import a test tool, or FAIL (never skip) saying how to install it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        pytest.fail(f"{module} is missing ({e}): python3 -m pip install {pip!r}")


def write_obj(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in V.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in F.tolist()]
    path.write_text("\n".join(lines) + "\n")


# --- known answers -------------------------------------------------------------------------


def test_comb4_has_4_guards_and_4_parts():
    r = stardec.run("builtin:comb-4", **FAST)
    assert len(r.guards) == 4
    assert len(r.parts) == 4
    assert all(p.certified for p in r.parts)
    assert all(p.ball_map is not None and p.ball_map["success"] for p in r.parts)
    assert r.ok
    # One part label per tet of the decomposition mesh, every part present.
    assert r.part.dtype == np.int32 and r.part.shape == (r.tets.shape[0],)
    assert sorted(set(r.part.tolist())) == [0, 1, 2, 3]


def test_cube_has_1_guard_and_1_part(tmp_path):
    calls = []
    r = stardec.run("builtin:cube", progress=lambda s, d, t: calls.append((s, d, t)), **FAST)
    assert (len(r.guards), len(r.parts)) == (1, 1)
    assert r.parts[0].certified and r.parts[0].strict is not None
    # The callback saw the stages, each ending done == total.
    stages = {s for s, _, _ in calls}
    assert {"validate", "tetrahedralize", "param"} <= stages, stages
    last = {}
    for s, d, t in calls:
        assert 0 <= d <= t
        last[s] = (d, t)
    assert all(d == t for d, t in last.values()), last
    # meshio view of the same decomposition.
    need("meshio", "meshio")
    m = r.to_meshio()
    assert m.points.shape == r.vertices.shape
    assert np.array_equal(m.cell_data["part"][0], r.part)


def test_stages_one_by_one_on_the_cube():
    V, F = stardec.read("builtin:cube")
    assert V.shape[1] == 3 and F.shape[1] == 3
    V, T = stardec.tetrahedralize(V, F)
    assert T.shape[1] == 4 and len(T) > 0
    g = stardec.guard(V, T, method="greedy")
    assert g.objective == len(g.guards) == 1 and g.lower_bound == 1
    assert g.candidates.shape[1] == 3 and 0 <= g.candidate_ids[0] < len(g.candidates)
    d = stardec.decompose(V, T, guards=g.guards)
    assert len(d) == 1 and d.parts[0]["certified"]
    assert d.part.shape == (len(d.tets),) and (d.part == 0).all()
    # The input vertices come first, in order.
    assert np.array_equal(d.vertices[: len(V)], V)
    maps = stardec.ball_map(d.vertices, d.tets, d.part, d.guard_vertex)
    assert len(maps) == 1 and maps[0]["success"] and maps[0]["inverted"] == 0
    radii = np.linalg.norm(maps[0]["ball_vertices"], axis=1)
    assert radii.max() <= 1 + 1e-9


# --- arrays round-trip against the CLI's files ------------------------------------------


def test_arrays_round_trip_matches_the_cli(shared, cli, tmp_path):
    meshio = need("meshio", "meshio")
    model = shared / "models" / "spot.obj"
    cli_out = tmp_path / "cli"
    subprocess.run([cli, "--quiet", "run", str(model), "-o", str(cli_out), "--no-html", "--no-png"],
                   check=True)
    V, F = stardec.read(model)
    r = stardec.run((V, F), out=tmp_path / "py", name="spot.obj", **FAST)
    # The part labels: byte-identical to the CLI's parts.vtu.
    cli_part = meshio.read(cli_out / "parts.vtu").cell_data["part"][0]
    assert cli_part.dtype == np.int32
    assert r.part.tobytes() == cli_part.tobytes()
    # And the whole result directory the same, file by file.
    for f in ["result.json", "parts.mesh", "parts.vtu"]:
        assert (tmp_path / "py" / f).read_bytes() == (cli_out / f).read_bytes(), f
    cli_files = sorted(p.relative_to(cli_out).as_posix() for p in cli_out.rglob("*") if p.is_file())
    py_files = sorted(p.relative_to(tmp_path / "py").as_posix()
                      for p in (tmp_path / "py").rglob("*") if p.is_file())
    assert py_files == cli_files
    assert json.loads((cli_out / "result.json").read_text())["parts"] == r.result["parts"]


# --- errors -------------------------------------------------------------------------------


@pytest.mark.parametrize("name,fault", [
    ("open-bunny.obj", "surface is not closed"),
    ("open-alligator.obj", "surface is not closed"),
    ("self-intersecting-cow.obj", "surface intersects itself"),
])
def test_bad_solids_raise_invalid_input(shared, cli, name, fault):
    path = shared / "models" / "bad" / name
    with pytest.raises(stardec.InvalidInput) as e:
        stardec.run(path, **FAST)
    msg = str(e.value)
    assert fault in msg and name in msg, msg
    # The library's message, as the CLI prints it.
    info = subprocess.run([cli, "info", str(path)], capture_output=True, text=True)
    assert info.returncode != 0
    assert msg in info.stdout, (msg, info.stdout)
    # The same fault from arrays (no file name then).
    V, F = stardec.read(path)
    with pytest.raises(stardec.InvalidInput, match=fault):
        stardec.tetrahedralize(V, F)


def test_inside_out_solid_is_flipped_with_a_warning(shared):
    V, F = stardec.read(shared / "models" / "bad" / "inside-out-horse.obj")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        Vt, T = stardec.tetrahedralize(V, F, radius_edge_ratio=None)
    assert any("inside-out" in str(x.message) for x in w), [str(x.message) for x in w]
    a, b, c, d = (Vt[T[:, k]] for k in range(4))
    vol = np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a))
    assert (vol > 0).all()


def test_bad_arrays_and_options_raise(tmp_path):
    V, F = stardec.read("builtin:cube")
    with pytest.raises(stardec.InvalidInput, match="vertex id"):
        stardec.tetrahedralize(V, F + len(V))
    with pytest.raises(stardec.InvalidInput, match=r"\(n, 3\)"):
        stardec.tetrahedralize(V[:, :2], F)
    with pytest.raises(stardec.InvalidInput, match="not closed"):
        stardec.tetrahedralize(V, F[1:])
    with pytest.raises(stardec.OptionError, match="unknown guard method"):
        stardec.guard(V, F, method="magic")
    with pytest.raises(TypeError, match="unknown option"):
        stardec.run("builtin:cube", colour="red")
    with pytest.raises(stardec.FormatError, match="unknown extension"):
        stardec.read(Path(__file__))  # .py: not a mesh
    broken = tmp_path / "broken.obj"
    broken.write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    with pytest.raises(stardec.ParseError, match="broken.obj"):
        stardec.read(broken)
    with pytest.raises(stardec.IoError):
        stardec.read(tmp_path / "missing.obj")


# --- batch on a 2-worker LocalCluster --------------------------------------------------------


def _strip(rec):
    rec = dict(rec)
    rec.pop("seconds")
    rec.pop("resumed")
    if rec.get("summary"):
        rec["summary"] = {k: v for k, v in rec["summary"].items() if k != "stage_seconds"}
    return rec


def test_dask_batch_two_workers(shared, cli, tmp_path):
    distributed = need("distributed", "dask[distributed]")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster

    data = tmp_path / "models"
    data.mkdir()
    for name in ["cube", "l-block"]:
        write_obj(data / f"{name}.obj", *stardec.read(f"builtin:{name}"))
    (data / "open-alligator.obj").write_bytes(
        (shared / "models" / "bad" / "open-alligator.obj").read_bytes())
    out = tmp_path / "out"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        recs = stardec.batch(data, out, client=client, **FAST)
        by = {r["name"]: r for r in recs}
        assert [r["name"] for r in recs] == ["cube_obj", "l-block_obj", "open-alligator_obj"]
        assert by["cube_obj"]["status"] == "ok" and by["l-block_obj"]["status"] == "ok"
        assert by["cube_obj"]["summary"]["parts"] == 1
        bad = by["open-alligator_obj"]
        assert bad["status"] == "error" and "surface is not closed" in bad["error"]
        assert not any(r["resumed"] for r in recs)
        assert (out / "cube_obj" / "result.json").is_file()
        assert not (out / "open-alligator_obj").exists()
        lines = [json.loads(x) for x in (out / "batch-0-of-1.jsonl").read_text().splitlines()]
        assert lines == recs
        # A re-run does nothing new: every record comes back resumed.
        again = stardec.batch(data, out, client=client, **FAST)
        assert all(r["resumed"] for r in again)
        assert [_strip(r) for r in again] == [_strip(r) for r in recs]
    # The same lines as the CLI's batch (but for wall-clock times and the model path).
    cli_out = tmp_path / "cli"
    p = subprocess.run([cli, "--quiet", "batch", str(data), "-o", str(cli_out), "--no-html",
                        "--no-png"], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr  # some failed
    cli_recs = [json.loads(x) for x in (cli_out / "batch-0-of-1.jsonl").read_text().splitlines()]
    assert [_strip(r) for r in cli_recs] == [_strip(r) for r in recs]


def test_batch_without_client_uses_local_processes(shared, tmp_path):
    data = tmp_path / "models"
    data.mkdir()
    write_obj(data / "cube.obj", *stardec.read("builtin:cube"))
    (data / "open-bunny.obj").write_bytes(
        (shared / "models" / "bad" / "open-bunny.obj").read_bytes())
    seen = []
    recs = stardec.batch([data / "open-bunny.obj", data / "cube.obj"], tmp_path / "out",
                         jobs=2, on_record=seen.append, **FAST)
    assert [(r["name"], r["status"]) for r in recs] == [("cube_obj", "ok"),
                                                        ("open-bunny_obj", "error")]
    assert sorted(r["name"] for r in seen) == ["cube_obj", "open-bunny_obj"]


def _kill_worker_running_a_task(client, killed, timeout=180.0):
    """SIGKILL a worker process (not one in `killed`, the pids killed before) that has a task
    processing; waits for one. Adds its pid to `killed`."""
    import os
    import signal
    import time

    deadline = time.time() + timeout
    while time.time() < deadline:
        busy = [w for w, tasks in client.processing().items() if tasks]
        if busy:
            try:
                pids = client.run(os.getpid, workers=busy)
            except Exception:  # a worker that died meanwhile
                pids = {}
            live = [p for p in pids.values() if p not in killed]
            if live:
                time.sleep(1.0)  # let the task start its work
                for pid in live:
                    os.kill(pid, signal.SIGKILL)
                    killed.add(pid)
                return
        time.sleep(0.2)
    pytest.fail("no task started on the cluster")


def test_dask_batch_retries_once_on_a_lost_worker(shared, tmp_path):
    import threading

    distributed = need("distributed", "dask[distributed]")
    model = shared / "models" / "spot.obj"
    out = tmp_path / "out"
    record = out / ".records" / "spot_obj.json"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        def batch_in_background():
            got = {}
            th = threading.Thread(target=lambda: got.setdefault(
                "recs", stardec.batch([model], out, client=client, **FAST)))
            th.start()
            return th, got

        # One loss: the task runs again on the restarted worker and the model finishes.
        killed = set()
        th, got = batch_in_background()
        _kill_worker_running_a_task(client, killed)
        th.join(timeout=900)
        assert got["recs"][0]["status"] == "ok", got
        assert record.is_file()
        # Two losses: recorded as a failure (the batch itself does not fail), with no record
        # file, so that the next batch runs the model again.
        record.unlink()
        th, got = batch_in_background()
        _kill_worker_running_a_task(client, killed)
        _kill_worker_running_a_task(client, killed)
        th.join(timeout=900)
        rec = got["recs"][0]
        assert rec["status"] == "error" and "task failed" in rec["error"], rec
        assert not record.exists()
        lines = (out / "batch-0-of-1.jsonl").read_text().splitlines()
        assert [json.loads(x)["status"] for x in lines] == ["error"]
