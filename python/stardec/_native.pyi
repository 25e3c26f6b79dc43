"""Type stubs of stardec._native, the Rust extension (see stardec/__init__.py for the API)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception):
    """Base class of every stardec error."""

class InvalidInput(Error):
    """The data parsed but is not a valid solid (open, non-manifold, self-intersecting, ...)."""

class ParseError(Error):
    """A file could not be parsed."""

class FormatError(Error):
    """The file extension or content names no format stardec reads or writes."""

class StageError(Error):
    """A stage could not produce its result."""

class OptionError(Error):
    """An option or argument is out of range."""

class IoError(Error):
    """The operating system refused a read or write."""

Progress = Union[None, bool, Callable[[str, int, int], Any]]
F64x3 = npt.NDArray[np.float64]
I64xK = npt.NDArray[np.int64]

class NativeRun:
    def result_json(self) -> Dict[str, Any]: ...
    def timings_json(self) -> Dict[str, Any]: ...
    def summary_rows(self) -> List[Tuple[str, str]]: ...
    def warnings(self) -> List[str]: ...
    def input_name(self) -> str: ...
    def prepared_mesh(self) -> Tuple[F64x3, I64xK]: ...
    def decomposition(self) -> Optional[Tuple[F64x3, I64xK, npt.NDArray[np.int32]]]: ...
    def guard_points(self) -> F64x3: ...
    def candidate_points(self) -> F64x3: ...
    def ball_map_meshes(self) -> List[Tuple[int, F64x3, F64x3, I64xK]]: ...
    def write(self, dir: Union[str, PathLike[str]]) -> List[str]: ...

def default_options() -> Dict[str, Any]: ...
def read(path: str) -> Tuple[str, F64x3, I64xK, Optional[npt.NDArray[np.int32]]]: ...
def tetrahedralize(
    v: F64x3, f: I64xK, opts: Optional[Dict[str, Any]] = None, progress: Progress = None
) -> Tuple[F64x3, I64xK]: ...
def run(
    source: Union[str, PathLike[str], F64x3],
    cells: Optional[I64xK] = None,
    opts: Optional[Dict[str, Any]] = None,
    progress: Progress = None,
    name: Optional[str] = None,
) -> NativeRun: ...
def decompose_with_guards(
    v: F64x3,
    t: I64xK,
    guards: F64x3,
    opts: Optional[Dict[str, Any]] = None,
    progress: Progress = None,
) -> Dict[str, Any]: ...
def ball_map(
    v: F64x3, t: I64xK, part: List[int], guard_vertex: List[int], progress: Progress = None
) -> List[Dict[str, Any]]: ...
def list_models(source: Union[str, PathLike[str]]) -> List[str]: ...
def model_name(path: Union[str, PathLike[str]]) -> str: ...
def batch_model(
    model: Union[str, PathLike[str]],
    out: Union[str, PathLike[str]],
    opts: Optional[Dict[str, Any]] = None,
) -> str: ...
def batch_write_jsonl(
    out: Union[str, PathLike[str]], records: List[str], shard_index: int = 0, shard_count: int = 1
) -> str: ...
def set_threads(n: int) -> None: ...
