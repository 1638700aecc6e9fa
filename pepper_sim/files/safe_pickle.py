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

import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.files.bounded_read import read_bounded

# numpy's own rebuilding functions, taken from how it pickles an array (private module paths differ by version).
_RECONSTRUCT = np.zeros(1).__reduce__()[0]
_FROMBUFFER = np.zeros(1).__reduce_ex__(5)[0]  # protocol 5: bytes + dtype + shape (no object dtypes)


def _latin1_bytes(text: object, encoding: object = "latin1") -> bytes:
    """Protocols 0-2 spell an array's raw bytes as ``_codecs.encode(str, 'latin1')``; only that form is honoured."""
    if not isinstance(text, str) or encoding not in ("latin1", "latin-1"):
        raise PickleError(f"refused _codecs.encode({type(text).__name__}, {encoding!r}): only latin1 text is allowed")
    return text.encode("latin1")


# (module, name) -> object: the only globals a pickled ndarray needs (numpy 1.x and 2.x spellings, protocols 0-5).
ALLOWED_GLOBALS: dict[tuple[str, str], object] = {
    ("_codecs", "encode"): _latin1_bytes,
    ("numpy.core.multiarray", "_reconstruct"): _RECONSTRUCT,
    ("numpy._core.multiarray", "_reconstruct"): _RECONSTRUCT,
    ("numpy.core.numeric", "_frombuffer"): _FROMBUFFER,
    ("numpy._core.numeric", "_frombuffer"): _FROMBUFFER,
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
}
MAX_PICKLE_BYTES = 16 * 1024 * 1024  # a (1000, 8) float64 array is 64 kB; refuse anything far larger


class PickleError(PepperSimError):
    """A pickle file is unreadable, truncated, names a global outside ``ALLOWED_GLOBALS`` (nothing was executed)
    or does not hold a numpy array; names the file (``loads_array`` tells it from the unpickler's own failures)."""


class _ArrayUnpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, source: str) -> None:
        super().__init__(file)
        self._source = source

    def find_class(self, module: str, name: str) -> object:
        try:
            return ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            raise PickleError(
                f"{self._source}: refused global '{module}.{name}' (only numpy array-rebuilding globals are allowed)"
            ) from None

    def persistent_load(self, pid: object) -> object:
        raise PickleError(f"{self._source}: refused persistent id {pid!r}")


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
    """Read one pickled numpy array from regular file ``path`` (size capped) through the restricted unpickler."""
    return loads_array(read_bounded(path, MAX_PICKLE_BYTES, "pickle file"), str(path))
