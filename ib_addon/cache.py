"""An opt-in on-disk cache of spectra, so a second run with other τ, γ or groups skips the eigensolve.

Each entry is one ``.npz`` file (read with ``allow_pickle=False``) named by
a SHA-256 key of the prepared mesh (unit-area vertices and faces, exactly)
and the solver parameters (k, method, shift, format version). On load the
file is validated — stored key, array shapes, finite values, sorted
eigenvalues — and anything unexpected makes it count as missing, so a
corrupt or stale file is recomputed and overwritten. Nothing is cached
unless a folder is given (argument, ``--cache-dir`` on the command line,
or the ``IB_ADDON_CACHE_DIR`` environment variable).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError
from .shape import Shape
from .spectrum import SHIFT, Spectrum, laplacian_spectrum, select_method

#: Environment variable naming the cache folder when no folder is passed.
ENVIRONMENT_VARIABLE = "IB_ADDON_CACHE_DIR"

#: Bumped whenever the stored layout or the solvers' output changes.
FORMAT_VERSION = 2  # 2: small pieces left out of the spectrum


def cache_folder(cache_dir=None) -> Path | None:
    """The folder in use: ``cache_dir`` if given, else ``$IB_ADDON_CACHE_DIR``, else None (no cache)."""
    if cache_dir is None:
        cache_dir = os.environ.get(ENVIRONMENT_VARIABLE) or None
    return None if cache_dir is None else Path(cache_dir)


def check_cache_folder(cache_dir=None) -> None:
    """Fail before any work when the cache folder in use (:func:`cache_folder`) exists but is not a folder."""
    folder = cache_folder(cache_dir)
    if folder is not None and folder.exists() and not folder.is_dir():
        raise InputError(f"the cache folder is not a folder: {folder}")


def spectrum_key(vertices: np.ndarray, faces: np.ndarray, k: int, method: str) -> str:
    """SHA-256 (hex) of the geometry's bytes and the solver parameters."""
    digest = hashlib.sha256()
    digest.update(f"ib_addon-spectrum-v{FORMAT_VERSION};k={int(k)};method={method};shift={SHIFT!r};".encode())
    for array, dtype in ((vertices, np.float64), (faces, np.int64)):
        array = np.ascontiguousarray(array, dtype=dtype)
        digest.update(repr(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def entry_path(folder: Path, key: str) -> Path:
    return Path(folder) / f"spectrum-{key}.npz"


def load_spectrum(path: Path, key: str, vertex_count: int, k: int) -> Spectrum | None:
    """The spectrum stored at ``path``, or None when it is missing, corrupt or not for this key."""
    try:
        with np.load(path, allow_pickle=False) as data:
            stored_key = str(data["key"])
            values = np.array(data["eigenvalues"], dtype=np.float64)
            vectors = np.array(data["eigenvectors"], dtype=np.float64)
    except Exception:  # missing, truncated, not an npz, wrong fields: all mean "not cached"
        return None
    if stored_key != key or values.shape != (k,) or vectors.shape != (vertex_count, k):
        return None
    if not (np.all(np.isfinite(values)) and np.all(np.isfinite(vectors))):
        return None
    if np.any(np.diff(values) < 0) or values[0] < 0:
        return None
    return Spectrum(values, vectors)


def save_spectrum(path: Path, key: str, spectrum: Spectrum) -> None:
    """Write an entry atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".spectrum-", suffix=".npz", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as stream:
            np.savez(
                stream,
                key=np.array(key),
                eigenvalues=spectrum.eigenvalues,
                eigenvectors=spectrum.eigenvectors,
            )
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def cached_spectrum(shape: Shape, k: int, cache_dir=None, method: str = "auto", progress=None) -> tuple[Spectrum, bool]:
    """The first k eigenpairs of ``shape``, from the cache when possible; also set on the shape.

    Returns ``(spectrum, hit)``. Without a cache folder (see
    :func:`cache_folder`) this is ``shape``'s own computation.
    """
    folder = cache_folder(cache_dir)
    if folder is None:
        spectrum = laplacian_spectrum(shape.stiffness, shape.mass, k, method=method, progress=progress, pieces=shape.pieces)
        shape.set_spectrum(spectrum)
        return spectrum, False
    key = spectrum_key(shape.mesh.vertices, shape.mesh.faces, k, select_method(shape.vertex_count, method, k))
    path = entry_path(folder, key)
    spectrum = load_spectrum(path, key, shape.vertex_count, k)
    hit = spectrum is not None
    if not hit:
        spectrum = laplacian_spectrum(shape.stiffness, shape.mass, k, method=method, progress=progress, pieces=shape.pieces)
        try:
            save_spectrum(path, key, spectrum)
        except OSError as exc:
            raise InputError(f"could not write to the cache folder {folder}: {exc.strerror or exc}") from None
    shape.set_spectrum(spectrum)
    return spectrum, hit
