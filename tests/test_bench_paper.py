"""The Section 5 protocol on small meshes: determinism, exact cases, inputs and reports."""

import json

import numpy as np
import pytest
import trimesh

from ib_addon import InputError
from bench import paper
from ib_addon.cli import main as cli_main

SMALL = paper.Protocol(
    dims=(4, 6),
    pairs=2,
    regions=5,
    figure_source_k=4,
    figure_target_ks=(4, 8),
    radius_range=(0.15, 0.35),
)


@pytest.fixture(scope="module")
def meshes(bumpy):
    vertices, faces = bumpy
    squashed = vertices * np.array([1.0, 1.0, 0.8])
    bent = vertices + 0.1 * np.sin(2 * vertices[:, [1, 2, 0]])
    return {"a": (vertices, faces), "b": (squashed, faces), "c": (bent, faces)}


def numbers(results):
    return {key: results[key] for key in ("table1", "table2", "figure7", "figure7_approximation")}


@pytest.fixture(scope="module")
def results(meshes):
    return paper.run(meshes, paper.random_pairs(sorted(meshes), SMALL.pairs, SMALL.seed), SMALL)


def test_every_method_is_measured(results):
    assert set(results["table1"]) == set(paper.APPROXIMATING)
    assert set(results["table2"]) == set(paper.METHODS)
    assert set(results["table3"]) == set(paper.TIMED)
    assert set(results["figure7"]) == set(paper.FIGURE_METHODS)
    for table in ("table1", "table2"):
        for method, by_dim in results[table].items():
            assert set(by_dim) == {"4", "6"}
            assert all(np.isfinite(v["mean"]) and v["mean"] >= 0 for v in by_dim.values()), method
    assert set(results["figure7"]["ours"]) == {"4", "8"}
    assert len(results["pairs"]) == 2
    json.dumps(results)


def test_the_protocol_is_seeded(meshes, results):
    again = paper.run(meshes, paper.random_pairs(sorted(meshes), SMALL.pairs, SMALL.seed), SMALL)
    assert numbers(again) == numbers(results)


def test_identical_shapes_transfer_as_they_approximate(meshes):
    twins = {"a": meshes["a"], "a again": meshes["a"]}
    protocol = paper.Protocol(dims=(6,), pairs=1, regions=4, figure=False, radius_range=(0.15, 0.35))
    out = paper.run(twins, [paper.PairSpec("a", "a again")], protocol)
    for method in ("std", "std2", "ours", "ours (8)", "prod"):
        assert np.isclose(out["table2"][method]["6"]["mean"], out["table1"][method]["6"]["mean"]), method
    assert out["table2"]["p2p"]["6"]["mean"] == 0.0


def test_a_given_point_map_matches_the_identity_on_a_reordered_copy(meshes):
    vertices, faces = meshes["b"]
    order = np.random.default_rng(5).permutation(len(vertices))  # new vertex i = old vertex order[i]
    reordered = (vertices[order], np.argsort(order)[faces])
    protocol = paper.Protocol(dims=(6,), pairs=1, regions=4, figure=False, radius_range=(0.15, 0.35))
    plain = paper.run({"a": meshes["a"], "b": meshes["b"]}, [paper.PairSpec("a", "b")], protocol)
    mapped = paper.run({"a": meshes["a"], "b": reordered}, [paper.PairSpec("a", "b", p2p=order)], protocol)
    for method in ("std", "std2", "prod", "ours", "ours (8)", "geod", "heat"):
        assert np.isclose(mapped["table2"][method]["6"]["mean"], plain["table2"][method]["6"]["mean"], rtol=1e-5), method


def test_random_pairs_are_distinct_ordered_pairs():
    names = ["a", "b", "c", "d"]
    pairs = paper.random_pairs(names, 7, seed=2)
    keys = [(p.source, p.target) for p in pairs]
    assert len(set(keys)) == 7 and all(s != t for s, t in keys)
    assert keys == [(p.source, p.target) for p in paper.random_pairs(names, 7, seed=2)]
    assert len(paper.random_pairs(names, 100, seed=0)) == 12
    assert [(p.source, p.target) for p in paper.random_pairs(names, 3, seed=2)] == keys[:3]


def test_folders_must_share_a_vertex_count(tmp_path, bumpy):
    vertices, faces = bumpy
    trimesh.Trimesh(vertices, faces, process=False).export(tmp_path / "one.obj")
    trimesh.creation.icosphere(subdivisions=2).export(tmp_path / "two.obj")
    with pytest.raises(InputError, match="vertex count"):
        paper.folder_collection(tmp_path)


def test_pairs_file_lists_meshes_and_point_maps(tmp_path, bumpy):
    vertices, faces = bumpy
    trimesh.Trimesh(vertices, faces, process=False).export(tmp_path / "m.obj")
    trimesh.Trimesh(vertices[::-1], (len(vertices) - 1 - faces), process=False).export(tmp_path / "n.obj")
    np.save(tmp_path / "n_to_m.npy", np.arange(len(vertices))[::-1].copy())
    (tmp_path / "pairs.txt").write_text("# source target map\nm.obj n.obj n_to_m.npy\n\nn.obj m.obj\n")
    meshes, pairs = paper.pairs_file_collection(tmp_path / "pairs.txt")
    assert len(meshes) == 2 and len(pairs) == 2
    assert np.array_equal(pairs[0].p2p, np.arange(len(vertices))[::-1]) and pairs[1].p2p is None
    (tmp_path / "bad.txt").write_text("m.obj\n")
    with pytest.raises(InputError, match="bad.txt:1"):
        paper.pairs_file_collection(tmp_path / "bad.txt")


def test_markdown_sets_our_numbers_beside_the_paper(results):
    text = paper.markdown(results)
    for title in ("Table 1", "Table 2", "Table 3", "Figure 7"):
        assert title in text
    assert "0.70 ± 0.20" in text  # the paper's std at k = 10
    assert "30.72" in text  # the paper's geod timing
    ours = results["table1"]["ours"]["4"]
    assert f"{ours['mean']:.2f} ± {ours['std']:.2f}" in text


def test_command_writes_markdown_json_and_figure(tmp_path, meshes, capsys):
    folder = tmp_path / "shapes"
    folder.mkdir()
    for name, (vertices, faces) in meshes.items():
        trimesh.Trimesh(vertices, faces, process=False).export(folder / f"{name}.ply")
    out = tmp_path / "out"
    argv = ["bench", "paper", "--folder", str(folder), "--pairs", "1", "--regions", "3", "--dims", "4",
            "--figure-k-source", "4", "--figure-k-target", "4", "6", "--out", str(out)]
    assert cli_main(argv) == 0
    assert "Table 2" in capsys.readouterr().out
    assert (out / "paper.md").read_text().startswith("Pairs: 1")
    assert json.loads((out / "paper.json").read_text())["protocol"]["dims"] == [4]
    assert (out / "figure7.png").read_bytes()[:4] == b"\x89PNG"


def test_unknown_benchmarks_are_input_errors(capsys):
    assert cli_main(["bench", "no_such_benchmark"]) == 2
    assert capsys.readouterr().err.strip().count("\n") == 0
    assert cli_main(["bench"]) == 2
