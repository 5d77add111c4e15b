"""File formats of the command line: meshes, groups (.npz), point maps (.npy), reports (.json).

Writers are atomic: data goes to a temporary file beside the destination,
which is renamed into place only when complete, so a failed run never
leaves a partial output.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from io import BytesIO
import zipfile
from pathlib import Path

import numpy as np

from .errors import InputError


def load_mesh(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a mesh file (OBJ, PLY, OFF, STL, GLB, …).

    Loaded without merging or reordering vertices: vertex i of the file is
    row i of the result. A file with several objects is concatenated in
    file order. OBJ files are read by :func:`read_obj` (trimesh copies the
    vertex list once per material), the other formats by trimesh.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"the mesh path is a folder, not a file: {path}")
    if not path.is_file():
        raise InputError(f"mesh file not found: {path}")
    if path.suffix.lower() == ".obj":
        vertices, faces = read_obj(path)
    else:
        import trimesh  # only here: an OBJ file needs none of it (the import takes about half a second)

        try:
            mesh = trimesh.load(str(path), process=False, maintain_order=True, force="mesh")
        except Exception as exc:  # trimesh raises many types for unreadable files
            raise InputError(f"could not read mesh {path} as a {path.suffix or 'mesh'} file ({type(exc).__name__}: {exc})") from None
        vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64)
        faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if vertices.size == 0 or faces.size == 0:
        raise InputError(f"the mesh {path} has no faces")
    return vertices, faces


#: A ``v`` or ``f`` statement (after any indent): the text after its keyword.
VERTEX_LINE = re.compile(r"^[ \t]*v[ \t]([^\n]*)", re.MULTILINE)
FACE_LINE = re.compile(r"^[ \t]*f[ \t]([^\n]*)", re.MULTILINE)


def read_obj(path, *, fan: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (``v`` lines, in file order) and triangles (``f`` lines, fan-triangulated) of a Wavefront OBJ.

    A face corner ``i``, ``i/t``, ``i//n`` or ``i/t/n`` names vertex i
    (1-based; negative: counted back from the last vertex read so far).
    Every other statement (materials, groups, objects, texture
    coordinates, normals, lines) is ignored, so several materials or
    objects neither copy nor reorder vertices. Polygons are triangulated
    as trimesh's OBJ reader does, so a file with one material gives the
    same arrays: a quad ``(0, 1, 2, 3)`` as ``(0, 1, 2)`` and
    ``(2, 3, 0)``, a larger polygon as the fan ``(0, j, j + 1)``; in file
    order, except in a file of quads only, whose first triangles come
    before all the second ones. With ``fan``, every polygon is the fan
    ``(0, j, j + 1)`` in file order, quads too (``(0, 1, 2)``, ``(0, 2, 3)``):
    the triangulation the bundled MakeHuman data was measured with.
    """
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"could not read mesh {path}: {exc}") from None
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    text = text.replace("\\\n", " ")  # line continuations
    if "#" in text:
        text = re.sub(r"#[^\n]*", "", text)  # comments
    # the statements after their keyword, found by one scan each rather than a loop over the lines
    vertex_lines = VERTEX_LINE.findall(text)
    face_lines = FACE_LINE.findall(text)
    try:
        vertices = _vertex_coordinates(vertex_lines)
        face_text = "\n".join(face_lines)
        if "/" in face_text:
            face_text = re.sub(r"/\S*", "", face_text)  # keep the vertex of each corner
        rows = face_text.split("\n") if face_lines else []
        lengths = np.fromiter(map(len, map(str.split, rows)), dtype=np.int64, count=len(rows))
        corners = np.array(face_text.split(), dtype=np.int64)
    except ValueError as exc:
        raise InputError(f"could not read mesh {path}: {exc}") from None
    if np.any(lengths < 3):
        raise InputError(f"could not read mesh {path}: a face needs at least three corners")
    # 1-based indices; negative ones count back from the vertices read before the face
    before = 0
    if np.any(corners < 0):
        starts = [np.fromiter((m.start() for m in pattern.finditer(text)), dtype=np.int64) for pattern in (VERTEX_LINE, FACE_LINE)]
        before = np.repeat(np.searchsorted(starts[0], starts[1]), lengths)
    corners = np.where(corners > 0, corners - 1, np.where(corners < 0, before + corners, -1))
    first = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    per_polygon = lengths - 2
    polygon = np.repeat(np.arange(lengths.size), per_polygon)
    step = np.arange(polygon.size) - np.repeat(np.cumsum(per_polygon) - per_polygon, per_polygon)
    base = first[polygon]
    local = np.stack([np.zeros_like(step), step + 1, step + 2], axis=1)
    if not fan:
        second_of_quad = (lengths[polygon] == 4) & (step == 1)
        local[second_of_quad] = [2, 3, 0]
    faces = corners[base[:, None] + local]
    if not fan and lengths.size and np.all(lengths == 4):  # trimesh stacks a quad-only file's first triangles before the second ones
        faces = np.concatenate([faces[0::2], faces[1::2]])
    if faces.size and (faces.min() < 0 or faces.max() >= vertices.shape[0]):
        raise InputError(f"the mesh {path} has a face corner that names no vertex (OBJ indices start at 1)")
    return vertices, faces


def _vertex_coordinates(lines: list[str]) -> np.ndarray:
    """The first three numbers of each ``v`` statement's text (n × 3); ValueError for a line with fewer."""
    if not lines:
        return np.zeros((0, 3))
    fields = np.fromiter(map(len, map(str.split, lines)), dtype=np.int64, count=len(lines))
    if fields.min() < 3:
        raise ValueError("a vertex needs three coordinates")
    if np.all(fields == 3):  # the common case: one parse of all the numbers
        return np.array(" ".join(lines).split(), dtype=np.float64).reshape(-1, 3)
    return np.array([line.split()[:3] for line in lines], dtype=np.float64)


def load_groups(path) -> dict[str, np.ndarray]:
    """Named groups from an ``.npz``: one float array per group, one weight per vertex."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"the groups path is a folder, not a file: {path}")
    if not path.is_file():
        raise InputError(f"groups file not found: {path}")
    try:
        data = np.load(str(path), allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"could not read groups {path}: {exc}") from None
    if isinstance(data, np.ndarray):
        raise InputError(f"the groups file {path} holds a single array: save the groups with numpy.savez, one named array per group")
    try:
        with data:
            groups = {name: np.asarray(data[name]) for name in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"could not read groups {path}: {exc}") from None
    for name, values in groups.items():
        if values.ndim != 1 or not (np.issubdtype(values.dtype, np.floating) or np.issubdtype(values.dtype, np.integer) or values.dtype == bool):
            raise InputError(f"group {name!r} in {path} must be a 1-D numeric array, got {values.dtype} {values.shape}")
    if not groups:
        raise InputError(f"the groups file {path} holds no arrays")
    return {name: values.astype(np.float64) for name, values in groups.items()}


def load_p2p(path) -> np.ndarray:
    """A point map ``.npy``: for each target vertex, its source vertex."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"the point map path is a folder, not a file: {path}")
    if not path.is_file():
        raise InputError(f"point map file not found: {path}")
    try:
        data = np.load(str(path), allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"could not read point map {path}: not a .npy array ({exc})") from None
    if not isinstance(data, np.ndarray):  # an .npz archive
        data.close()
        raise InputError(f"the point map {path} is an .npz archive: save it with numpy.save as one integer array")
    return data


def check_output_path(path) -> None:
    """An output needs an existing folder, and must not be a folder or a special file (a device, a pipe)
    that the atomic rename would replace."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise InputError(f"output folder does not exist: {directory}")
    if path.is_dir():
        raise InputError(f"the output path is a folder: {path}")
    if path.exists() and not path.is_file():
        raise InputError(f"the output path exists and is not a regular file: {path}")


def _atomic_write(path, write) -> None:
    path = Path(path)
    check_output_path(path)
    directory = path.parent if str(path.parent) else Path(".")
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".part")
    try:
        with os.fdopen(handle, "wb") as stream:
            write(stream)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def save_groups(path, groups: dict[str, np.ndarray]) -> None:
    """Write named groups as an ``.npz`` (float32 weights), atomically.

    The archive is built in memory and written in one go: a write that fails
    partway (a full disk) then leaves no half-closed zip file behind, whose
    clean-up would print a traceback when the process ends.
    """
    archive = BytesIO()
    np.savez(archive, **{k: np.asarray(v, dtype=np.float32) for k, v in groups.items()})
    _atomic_write(path, lambda s: s.write(archive.getbuffer()))


def save_array(path, array: np.ndarray) -> None:
    """Write one array as ``.npy``, atomically."""
    _atomic_write(path, lambda s: np.save(s, np.asarray(array), allow_pickle=False))


def save_json(path, data: dict) -> None:
    """Write a JSON report, atomically."""
    _atomic_write(path, lambda s: s.write((json.dumps(data, indent=2, sort_keys=True) + "\n").encode()))
