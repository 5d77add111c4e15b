"""Orientation of a point map and outward faces (ib_addon.correspondence.orientation)."""

import numpy as np
import trimesh

from ib_addon.alignment import SurfaceIndex
from ib_addon.correspondence.orientation import orientation_score, outward_faces, vertex_normals

from map_shapes import lumpy_sphere


def test_orientation_score_tells_a_mirror_from_the_identity():
    vertices, faces = lumpy_sphere(2, mirror_symmetric=True)
    faces = outward_faces(vertices, faces)
    normals = vertex_normals(vertices, faces)
    areas = trimesh.Trimesh(vertices, faces, process=False).area_faces
    identity = np.arange(len(vertices))
    mirror = SurfaceIndex(vertices, faces).closest(vertices * [-1, 1, 1]).nearest_corner(faces)
    assert orientation_score(vertices, normals, faces, areas, identity) == 1.0
    assert orientation_score(vertices, normals, faces, areas, mirror) < 0.1

def test_outward_faces_repairs_flipped_triangles():
    sphere = trimesh.creation.icosphere(2)
    broken = sphere.faces.copy()
    broken[::3] = broken[::3, ::-1]
    fixed = outward_faces(sphere.vertices, broken[:, ::-1])
    assert np.array_equal(fixed, sphere.faces)

def test_outward_faces_repairs_every_piece_of_a_mesh_in_many_pieces():
    rng = np.random.default_rng(0)
    spheres = [trimesh.creation.icosphere(1) for _ in range(200)]
    mesh = trimesh.util.concatenate([trimesh.Trimesh(s.vertices + 10 * rng.normal(size=3), s.faces) for s in spheres])
    broken = mesh.faces.copy()
    flipped = rng.random(len(broken)) < 0.3
    broken[flipped] = broken[flipped][:, ::-1]
    fixed = outward_faces(mesh.vertices, broken)
    assert np.array_equal(fixed, mesh.faces)  # each piece wound consistently and outward, as built
