"""stardec: exact guarding, certified star decomposition and bijective ball maps of 3D solids.

A thin Python layer over the Rust library (the same code as the ``stardec`` command line):
numpy arrays in and out, keyword options with the library's defaults, the library's error
messages as exceptions, the GIL released while the work runs.

Stages::

    V, F = stardec.read("spot.obj")               # a Surface (or a TetMesh for tet files)
    V, T = stardec.tetrahedralize(V, F)
    g = stardec.guard(V, T)                        # guards, candidates, lower bound, status
    d = stardec.decompose(V, T)                    # part per tet, certificates, part graph
    maps = stardec.ball_map(d.vertices, d.tets, d.part, d.guard_vertex)

or all at once, writing the CLI's result directory::

    r = stardec.run("spot.obj", out="spot-out")
    print(len(r.guards), "guards,", len(r.parts), "parts")

and many solids, one task each, on a Dask cluster or local processes: :func:`batch`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Tuple, Union

import numpy as np

from . import _native
from ._native import (
    Error,
    FormatError,
    InvalidInput,
    IoError,
    OptionError,
    ParseError,
    StageError,
)

__version__ = _native.__version__

__all__ = [
    "Error",
    "InvalidInput",
    "ParseError",
    "FormatError",
    "StageError",
    "OptionError",
    "IoError",
    "Surface",
    "TetMesh",
    "GuardResult",
    "Decomposition",
    "Guard",
    "Part",
    "Result",
    "DEFAULTS",
    "read",
    "tetrahedralize",
    "guard",
    "decompose",
    "ball_map",
    "run",
    "batch",
    "list_models",
    "model_name",
    "set_threads",
]

#: The library's default of every option (``stardec run --help`` shows the same values).
DEFAULTS: Dict[str, Any] = dict(_native.default_options())

Progress = Union[None, bool, str, Callable[[str, int, int], Any]]


class Surface(NamedTuple):
    """A triangle surface: ``vertices`` (n, 3) float64, ``triangles`` (m, 3) int64."""

    vertices: np.ndarray
    triangles: np.ndarray


class TetMesh(NamedTuple):
    """A tet mesh: ``vertices`` (n, 3) float64, ``tets`` (m, 4) int64 (positively oriented
    after :func:`tetrahedralize`)."""

    vertices: np.ndarray
    tets: np.ndarray


def _arrays(V: Any, C: Any) -> Tuple[np.ndarray, np.ndarray]:
    V = np.ascontiguousarray(V, dtype=np.float64)
    C = np.asarray(C)
    if C.dtype.kind not in "iu":
        raise InvalidInput(
            f"invalid cells: vertex ids must be integers, got an array of {C.dtype}"
        )
    C = np.ascontiguousarray(C, dtype=np.int64)
    if V.ndim != 2 or C.ndim != 2:
        raise InvalidInput(
            f"invalid arrays: expected V (n, 3) and cells (m, 3 or 4), got shapes {V.shape} and {C.shape}"
        )
    return V, C


class _Tqdm:
    """A progress callback drawing one tqdm bar per stage."""

    def __init__(self) -> None:
        from tqdm.auto import tqdm  # noqa: F401  (fails early when tqdm is missing)

        self._tqdm = tqdm
        self._bar = None
        self._stage = None

    def __call__(self, stage: str, done: int, total: int) -> None:
        if stage != self._stage:
            self.close()
            self._stage = stage
            self._bar = self._tqdm(total=total, desc=stage, leave=False)
        if self._bar is not None:
            self._bar.total = total
            self._bar.n = done
            self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _progress(progress: Progress) -> Any:
    """``None``/``False``: silent; ``True``: the library's bars on a terminal; ``"tqdm"``:
    tqdm bars; a callable: ``progress(stage, done, total)``."""
    if isinstance(progress, str):
        if progress != "tqdm":
            raise OptionError(f'invalid option: progress must be True, "tqdm" or a callable, got {progress!r}')
        return _Tqdm()
    return progress


def _call(f: Callable[..., Any], *args: Any, progress: Progress = None, **kw: Any) -> Any:
    p = _progress(progress)
    try:
        return f(*args, progress=p, **kw)
    finally:
        if isinstance(p, _Tqdm):
            p.close()


def _opts(opts: Dict[str, Any]) -> Dict[str, Any]:
    unknown = sorted(set(opts) - set(DEFAULTS))
    if unknown:
        raise TypeError(
            f"unknown option(s) {', '.join(unknown)}; the options are: {', '.join(DEFAULTS)}"
        )
    return opts


def read(path: Union[str, os.PathLike]) -> Union[Surface, TetMesh]:
    """Read a mesh file, or ``"builtin:NAME[@RES]"`` (e.g. ``builtin:comb-4``).

    Surfaces (OBJ, OFF, STL, PLY) give a :class:`Surface`, tet meshes (``.mesh``, ``.msh``,
    ``.vtk``, ``.vtu``, ``.node``) a :class:`TetMesh`; both unpack as ``V, cells = ...``.
    Raises :class:`ParseError`, :class:`FormatError` or :class:`IoError` with the file and
    line at fault. The mesh is not validated here (the later stages do that).
    """
    kind, V, C, _labels = _native.read(os.fspath(path))
    return Surface(V, C) if kind == "surface" else TetMesh(V, C)


def tetrahedralize(
    V: Any,
    F: Any,
    *,
    radius_edge_ratio: Optional[float] = DEFAULTS["radius_edge_ratio"],
    max_volume: Optional[float] = DEFAULTS["max_volume"],
    max_volume_fraction: Optional[float] = DEFAULTS["max_volume_fraction"],
    preserve_boundary: bool = DEFAULTS["preserve_boundary"],
    progress: Progress = None,
) -> TetMesh:
    """Validate the closed surface ``(V, F)`` and tetrahedralize it with TetGen.

    ``radius_edge_ratio``: TetGen's quality bound (``None`` or 0: none);
    ``max_volume`` / ``max_volume_fraction``: a tet volume bound in absolute units or as a
    fraction of the solid; ``preserve_boundary``: keep the input triangles exactly (the
    input vertices are then the first vertices of the result, in order).
    An inside-out surface is flipped with a warning; an invalid one raises
    :class:`InvalidInput` naming the fault.
    """
    V, F = _arrays(V, F)
    opts = dict(
        radius_edge_ratio=radius_edge_ratio,
        max_volume=max_volume,
        max_volume_fraction=max_volume_fraction,
        preserve_boundary=preserve_boundary,
    )
    Vt, T = _call(_native.tetrahedralize, V, F, _opts(opts), progress=progress)
    return TetMesh(Vt, T)


@dataclass
class Guard:
    """One guard: ``id``, ``position`` (x, y, z) and the ``candidate`` it was chosen from."""

    id: int
    position: Tuple[float, float, float]
    candidate: int


@dataclass
class GuardResult:
    """What :func:`guard` computed.

    ``guards`` (k, 3) positions; ``candidate_ids`` (k,) the chosen candidates;
    ``candidates`` (c, 3) all candidate positions; ``objective`` (= k), ``lower_bound`` (a
    proven lower bound on the fewest guards from these candidates), ``status``
    ("optimal", "time-limit", ...), ``method``; ``report`` the full guarding record of
    result.json; ``mesh`` the validated tet mesh the guards see.
    """

    guards: np.ndarray
    candidate_ids: np.ndarray
    candidates: np.ndarray
    objective: int
    lower_bound: int
    status: str
    method: str
    report: Dict[str, Any]
    mesh: TetMesh

    def __len__(self) -> int:
        return self.objective


def guard(
    V: Any,
    T_or_F: Any,
    method: str = DEFAULTS["method"],
    *,
    time_limit: float = DEFAULTS["time_limit"],
    candidates: str = DEFAULTS["candidates"],
    candidate_count: int = DEFAULTS["candidate_count"],
    progress: Progress = None,
    **tet_opts: Any,
) -> GuardResult:
    """Guard a solid: curve skeleton, candidates, exact visibility and the fewest guards.

    ``T_or_F``: tets (m, 4) or, for a surface, triangles (m, 3) (tetrahedralized first with
    ``tet_opts``, see :func:`tetrahedralize`). ``method``: ``"auto"`` (the exact ILP within
    ``time_limit`` seconds; HILP too when it is not proven optimal), ``"greedy"``,
    ``"ilp"`` or ``"hilp"``. ``candidates``: ``"generated"`` (the default: skeleton + column generation), or a fixed set: ``"skeleton"``, ``"tet-vertices"`` or
    ``"both"``; ``candidate_count``: wanted number of skeleton candidates.
    """
    V, C = _arrays(V, T_or_F)
    opts = dict(tet_opts, method=method, time_limit=time_limit, candidates=candidates,
                candidate_count=candidate_count, until="guard")
    r = _call(_native.run, V, C, _opts(opts), progress=progress)
    res = r.result_json()
    g = res.get("guarding", {})
    return GuardResult(
        guards=r.guard_points(),
        candidate_ids=np.array([x["candidate"] for x in res.get("guards", [])], dtype=np.int64),
        candidates=r.candidate_points(),
        objective=int(g.get("objective", 0)),
        lower_bound=int(g.get("lower_bound", 0)),
        status=str(g.get("status", "")),
        method=str(g.get("method", "")),
        report=g,
        mesh=TetMesh(*r.prepared_mesh()),
    )


@dataclass
class Decomposition:
    """A star decomposition.

    ``vertices`` (n, 3), ``tets`` (m, 4): the decomposition mesh (the input's vertices
    first, in order; guards inserted as vertices, the tets holding them split);
    ``part`` (m,) int32: the part of every tet; ``parts``: one record per part (guard vertex
    and position, centre, tets, volume, ``certified``/``strict`` and the exact
    ``certificate``), as in result.json; ``part_graph``: adjacent parts ``{a, b, faces,
    area}``; ``guard_vertex`` (k,): each part's guard vertex, for :func:`ball_map`.
    """

    vertices: np.ndarray
    tets: np.ndarray
    part: np.ndarray
    parts: List[Dict[str, Any]]
    part_graph: List[Dict[str, Any]]
    stats: Dict[str, Any] = field(default_factory=dict)

    @property
    def guard_vertex(self) -> np.ndarray:
        return np.array([p["guard"] for p in self.parts], dtype=np.int64)

    def __len__(self) -> int:
        return len(self.parts)


def decompose(
    V: Any,
    T: Any,
    guards: Optional[Any] = None,
    *,
    recentre_rounds: int = DEFAULTS["recentre_rounds"],
    recentre_later_rounds: int = DEFAULTS["recentre_later_rounds"],
    unblock: bool = DEFAULTS["unblock"],
    absorb: bool = DEFAULTS["absorb"],
    relabel: bool = DEFAULTS["relabel"],
    seed_candidates: int = DEFAULTS["seed_candidates"],
    progress: Progress = None,
    **opts: Any,
) -> Decomposition:
    """Star-decompose the tet mesh ``(V, T)`` into face-connected parts, each certified
    star-shaped (exactly) with respect to its guard.

    ``guards``: guard positions (k, 3); ``None`` computes them first as :func:`guard` does
    (its options are accepted here too). A surface ``(V, F)`` is tetrahedralized first.
    The decomposition options are those of ``stardec decompose --help``.
    """
    V, C = _arrays(V, T)
    o = dict(opts, recentre_rounds=recentre_rounds, recentre_later_rounds=recentre_later_rounds,
             unblock=unblock, absorb=absorb, relabel=relabel, seed_candidates=seed_candidates)
    if guards is None:
        o["until"] = "decompose"
        r = _call(_native.run, V, C, _opts(o), progress=progress)
        res = r.result_json()
        Vd, Td, part = r.decomposition()
        return Decomposition(Vd, Td, part, res["parts"], res["part_graph"],
                             res["decomposition"].get("stats", {}))
    G = np.ascontiguousarray(guards, dtype=np.float64).reshape(-1, 3)
    d = _call(_native.decompose_with_guards, V, C, G, _opts(o), progress=progress)
    return Decomposition(d["vertices"], d["tets"], d["part"], d["parts"], d["part_graph"],
                         d["stats"])


def ball_map(
    V: Any,
    T: Any,
    part: Any,
    guard_vertex: Any,
    *,
    progress: Progress = None,
) -> List[Dict[str, Any]]:
    """Map every part of the tet mesh ``(V, T)`` bijectively onto the unit ball (harmonic
    map, verified tet by tet with exact ``orient3d``).

    ``part`` (m,): the part of every tet (0-based); ``guard_vertex`` (k,): the vertex each
    part is star-shaped from (:attr:`Decomposition.guard_vertex`). Returns one dict per
    part: the result.json ``param`` record (``success``, ``inverted``, ``flat``,
    ``sphere_error``, ...) plus ``mesh_vertices`` (the part's, possibly refined, vertices),
    ``ball_vertices`` (their images) and ``tets``.
    """
    V, C = _arrays(V, T)
    part = [int(x) for x in np.asarray(part).ravel()]
    gv = [int(x) for x in np.asarray(guard_vertex).ravel()]
    return list(_call(_native.ball_map, V, C, part, gv, progress=progress))


@dataclass
class Part:
    """One part: ``id``, ``guard`` (its guard vertex in the decomposition mesh),
    ``guard_position``, ``centre``, ``tets``, ``volume``, ``certified``, ``strict``, the exact
    ``certificate`` and its ``ball_map`` record (or ``None`` when not run)."""

    id: int
    guard: int
    guard_position: Tuple[float, float, float]
    centre: Tuple[float, float, float]
    tets: int
    volume: float
    certified: bool
    strict: bool
    certificate: Dict[str, Any]
    ball_map: Optional[Dict[str, Any]] = None


class Result:
    """The outcome of :func:`run`.

    ``guards`` and ``parts`` (one entry per guard / part), ``vertices``/``tets``/``part``
    (the decomposition mesh and the part of every tet, int32), ``result`` (result.json as a
    dict), ``timings``, ``warnings``; :meth:`write` writes the CLI's result directory,
    :meth:`to_meshio` and :meth:`to_pyvista` give the parts as a mesh object.
    """

    def __init__(self, native: Any, out: Optional[str] = None) -> None:
        self._native = native
        self._result: Optional[Dict[str, Any]] = None
        self.out = out
        dec = native.decomposition()
        if dec is None:
            V, T = native.prepared_mesh()
            part = None
        else:
            V, T, part = dec
        self.vertices: np.ndarray = V
        self.tets: np.ndarray = T
        self.part: Optional[np.ndarray] = part

    @property
    def result(self) -> Dict[str, Any]:
        """result.json's content (computed once)."""
        if self._result is None:
            self._result = self._native.result_json()
        return self._result

    @property
    def timings(self) -> Dict[str, Any]:
        return self._native.timings_json()

    @property
    def warnings(self) -> List[str]:
        return list(self._native.warnings())

    @property
    def guards(self) -> List[Guard]:
        return [Guard(g["id"], tuple(g["position"]), g["candidate"])
                for g in self.result.get("guards", [])]

    @property
    def parts(self) -> List[Part]:
        maps = {m["part"]: m for m in self.result.get("param", [])}
        return [Part(p["id"], p["guard"], tuple(p["guard_position"]), tuple(p["centre"]),
                     p["tets"], p["volume"], p["certified"], p["strict"], p["certificate"],
                     maps.get(p["id"]))
                for p in self.result.get("parts", [])]

    @property
    def part_graph(self) -> List[Dict[str, Any]]:
        return list(self.result.get("part_graph", []))

    @property
    def ok(self) -> bool:
        """Every part certified and every ball map bijective (what the CLI's exit status
        says)."""
        return all(p.certified for p in self.parts) and all(
            m["success"] for m in self.result.get("param", []))

    def ball_maps(self) -> List[Tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
        """Per part: ``(part, vertices, ball_vertices, tets)`` of its ball map."""
        return list(self._native.ball_map_meshes())

    def summary(self) -> str:
        rows = self._native.summary_rows()
        w = max((len(k) for k, _ in rows), default=0)
        return "\n".join(f"{k:>{w}}  {v}" for k, v in rows)

    def write(self, dir: Union[str, os.PathLike]) -> List[str]:
        """Write the result directory (result.json, timings.json, parts.mesh, parts.vtu,
        param/, report.html, preview.png: the files ``stardec run`` writes, atomically).
        Returns the files written, relative to ``dir``."""
        return list(self._native.write(os.fspath(dir)))

    def to_meshio(self) -> Any:
        """The decomposition as a ``meshio.Mesh`` (tetra cells, cell data ``part``)."""
        try:
            import meshio
        except ImportError as e:
            raise ImportError("Result.to_meshio needs meshio: python3 -m pip install meshio") from e
        cell_data = {} if self.part is None else {"part": [self.part]}
        return meshio.Mesh(self.vertices, [("tetra", self.tets)], cell_data=cell_data)

    def to_pyvista(self) -> Any:
        """The decomposition as a ``pyvista.UnstructuredGrid`` (cell data ``part``)."""
        try:
            import pyvista
        except ImportError as e:
            raise ImportError("Result.to_pyvista needs pyvista: python3 -m pip install pyvista") from e
        grid = pyvista.UnstructuredGrid({pyvista.CellType.TETRA: self.tets}, self.vertices)
        if self.part is not None:
            grid.cell_data["part"] = self.part
        return grid

    def __repr__(self) -> str:
        return (f"<stardec.Result {self._native.input_name() or 'arrays'}: "
                f"{len(self.guards)} guards, {len(self.parts)} parts>")


Source = Union[str, os.PathLike, Tuple[Any, Any]]


def run(
    source: Source,
    out: Optional[Union[str, os.PathLike]] = None,
    *,
    progress: Progress = None,
    name: Optional[str] = None,
    **opts: Any,
) -> Result:
    """Run every stage (validate, tetrahedralize, skeleton, candidates, visibility, guards,
    decomposition, ball maps) on ``source``: a mesh file path, ``"builtin:NAME[@RES]"``, or
    arrays ``(V, F)`` (a surface) / ``(V, T)`` (a tet mesh).

    With ``out`` the CLI's result directory is written there (as :meth:`Result.write`).
    Options (keyword, the library's defaults in :data:`DEFAULTS`): those of
    :func:`tetrahedralize`, :func:`guard` (``method``, ...) and :func:`decompose`, plus
    ``until`` (last stage), ``html``, ``png``, ``export_visibility``, ``up`` (for the
    files). ``progress``: ``True`` (bars on a terminal), ``"tqdm"`` or a callable
    ``(stage, done, total)``. ``name``: the input name recorded in result.json (default:
    the file name).

    Equivalent to ``stardec run SOURCE -o OUT``; the same input and options give the same
    (byte-identical) result.json and parts.
    """
    _opts(opts)
    if isinstance(source, tuple):
        if len(source) != 2:
            raise InvalidInput("invalid source: a tuple source must be (V, F) or (V, T)")
        V, C = _arrays(*source)
        native = _call(_native.run, V, C, opts, progress=progress, name=name)
    else:
        native = _call(_native.run, os.fspath(source), None, opts, progress=progress, name=name)
    res = Result(native, None if out is None else os.fspath(out))
    if out is not None:
        res.write(out)
    return res


def list_models(source: Union[str, os.PathLike]) -> List[str]:
    """The models of a directory (every mesh file, sorted) or list file (one path per line),
    as ``stardec batch`` lists them."""
    return list(_native.list_models(os.fspath(source)))


def model_name(path: Union[str, os.PathLike]) -> str:
    """A model's result-directory name in a batch (``spot.obj`` → ``spot_obj``)."""
    return _native.model_name(os.fspath(path))


def set_threads(n: int) -> None:
    """Use ``n`` worker threads in this process (the CLI's ``--threads``); call before any
    work (the pool cannot be resized once running). Results do not depend on it."""
    _native.set_threads(int(n))


from ._batch import batch  # noqa: E402  (uses the names above)
