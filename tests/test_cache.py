"""The on-disk spectrum cache: hits, misses, corruption, invalidation, no pickle."""

import numpy as np
import pytest
import trimesh

from ib_addon import cache
from ib_addon.shape import Shape


def sphere(scale=1.0):
    mesh = trimesh.creation.icosphere(subdivisions=3)
    v = mesh.vertices.copy()
    v[:, 0] *= scale
    return Shape(v, mesh.faces)


def test_miss_then_hit_gives_the_same_spectrum(tmp_path):
    first, hit = cache.cached_spectrum(sphere(), 20, tmp_path)
    assert not hit
    assert len(list(tmp_path.glob("spectrum-*.npz"))) == 1
    second, hit = cache.cached_spectrum(sphere(), 20, tmp_path)
    assert hit
    assert np.array_equal(first.eigenvalues, second.eigenvalues)
    assert np.array_equal(first.eigenvectors, second.eigenvectors)


def test_the_cached_spectrum_is_the_one_the_shape_uses(tmp_path):
    shape = sphere()
    spectrum, _ = cache.cached_spectrum(shape, 20, tmp_path)
    assert shape.spectrum_k == 20 and np.shares_memory(shape.spectrum(20).eigenvectors, spectrum.eigenvectors)  # not recomputed
    assert np.array_equal(shape.spectrum(10).eigenvectors, spectrum.eigenvectors[:, :10])


def test_geometry_or_parameters_change_the_key(tmp_path):
    cache.cached_spectrum(sphere(), 20, tmp_path)
    _, hit = cache.cached_spectrum(sphere(scale=1.2), 20, tmp_path)
    assert not hit
    _, hit = cache.cached_spectrum(sphere(), 21, tmp_path)
    assert not hit
    _, hit = cache.cached_spectrum(sphere(), 20, tmp_path, method="block-lanczos")
    assert not hit
    assert len(list(tmp_path.glob("spectrum-*.npz"))) == 4


@pytest.mark.parametrize("damage", ["truncate", "garbage", "wrong_key", "nan", "wrong_shape"])
def test_a_corrupt_entry_is_ignored_and_rebuilt(tmp_path, damage):
    reference, _ = cache.cached_spectrum(sphere(), 20, tmp_path)
    (path,) = tmp_path.glob("spectrum-*.npz")
    with np.load(path) as data:
        stored = {name: data[name] for name in data.files}
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:100])
    elif damage == "garbage":
        path.write_bytes(b"not a zip file at all")
    else:
        if damage == "wrong_key":
            stored["key"] = np.array("0" * 64)
        elif damage == "nan":
            stored["eigenvectors"][3, 2] = np.nan
        else:
            stored["eigenvectors"] = stored["eigenvectors"][:-1]
        np.savez(path, **stored)
    spectrum, hit = cache.cached_spectrum(sphere(), 20, tmp_path)
    assert not hit
    assert np.array_equal(spectrum.eigenvalues, reference.eigenvalues)
    _, hit = cache.cached_spectrum(sphere(), 20, tmp_path)
    assert hit  # the rebuilt entry is valid


def test_entries_hold_no_pickled_objects(tmp_path):
    cache.cached_spectrum(sphere(), 20, tmp_path)
    (path,) = tmp_path.glob("spectrum-*.npz")
    with np.load(path, allow_pickle=False) as data:
        assert sorted(data.files) == ["eigenvalues", "eigenvectors", "key"]
        assert all(data[name].dtype != object for name in data.files)


def test_no_folder_means_no_cache(tmp_path, monkeypatch):
    monkeypatch.delenv(cache.ENVIRONMENT_VARIABLE, raising=False)
    _, hit = cache.cached_spectrum(sphere(), 20, None)
    assert not hit
    monkeypatch.setenv(cache.ENVIRONMENT_VARIABLE, str(tmp_path / "env"))
    cache.cached_spectrum(sphere(), 20, None)
    _, hit = cache.cached_spectrum(sphere(), 20, None)
    assert hit
    assert len(list((tmp_path / "env").glob("spectrum-*.npz"))) == 1
