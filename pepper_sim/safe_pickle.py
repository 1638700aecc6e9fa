"""Load numpy arrays from pickles without executing foreign code.

The ICDL 2022 dataset ships its demonstrations as pickled numpy arrays. A plain ``pickle.load``
would run whatever callable a crafted file names (``os.system`` ...). Here the unpickler resolves
only numpy's array-rebuilding globals, from a fixed table (nothing is imported by name), and
refuses every other global before anything is called.
"""

from __future__ import annotations

import io
import os
import pickle
from pathlib import Path

import numpy as np

# numpy's own rebuilding functions, taken from how it pickles an array (private module paths differ by version).
_RECONSTRUCT = np.zeros(1).__reduce__()[0]
_FROMBUFFER = np.zeros(1).__reduce_ex__(5)[0]  # protocol 5: bytes + dtype + shape (no object dtypes)
# (module, name) -> object: the only globals a pickled ndarray needs (numpy 1.x and 2.x spellings).
ALLOWED_GLOBALS: dict[tuple[str, str], object] = {
    ("numpy.core.multiarray", "_reconstruct"): _RECONSTRUCT,
    ("numpy._core.multiarray", "_reconstruct"): _RECONSTRUCT,
    ("numpy.core.numeric", "_frombuffer"): _FROMBUFFER,
    ("numpy._core.numeric", "_frombuffer"): _FROMBUFFER,
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
}
MAX_PICKLE_BYTES = 16 * 1024 * 1024  # a (1000, 8) float64 array is 64 kB; refuse anything far larger


class PickleError(ValueError):
    """A pickle file is unreadable, truncated or does not hold a numpy array; names the file."""


class RefusedGlobalError(PickleError):
    """A pickle names a global outside ``ALLOWED_GLOBALS``; nothing was executed."""


class _ArrayUnpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, source: str) -> None:
        super().__init__(file)
        self._source = source

    def find_class(self, module: str, name: str) -> object:
        try:
            return ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            raise RefusedGlobalError(
                f"{self._source}: refused global '{module}.{name}' (only numpy array-rebuilding globals are allowed)"
            ) from None

    def persistent_load(self, pid: object) -> object:
        raise RefusedGlobalError(f"{self._source}: refused persistent id {pid!r}")


def loads_array(data: bytes, source: str = "<bytes>") -> np.ndarray:
    """Unpickle ``data`` with the restricted unpickler; the result must be a numpy array."""
    try:
        obj = _ArrayUnpickler(io.BytesIO(data), source).load()
    except PickleError:
        raise
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, IndexError, KeyError,
            AttributeError, MemoryError, OverflowError, RecursionError, UnicodeDecodeError) as exc:
        raise PickleError(f"{source}: truncated or corrupt pickle ({type(exc).__name__}: {exc})") from None
    if not isinstance(obj, np.ndarray):
        raise PickleError(f"{source}: pickle holds {type(obj).__name__}, expected a numpy array")
    if obj.dtype.hasobject:
        raise PickleError(f"{source}: field 'dtype': object arrays are refused (dtype {obj.dtype})")
    return obj


def load_array_pickle(path: str | os.PathLike[str]) -> np.ndarray:
    """Read one pickled numpy array from ``path`` through the restricted unpickler."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: pickle file not found")
    size = path.stat().st_size
    if size > MAX_PICKLE_BYTES:
        raise PickleError(f"{path}: file is {size} bytes, more than the {MAX_PICKLE_BYTES} allowed for a pose array")
    return loads_array(path.read_bytes(), str(path))
