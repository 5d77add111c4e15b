"""``bench garments --quick``: the surface transfer on a tight shirt and loose trousers cut from the body."""

from bench import garments


def test_quick_garments_take_the_surface_transfer_and_keep_the_partition(capsys):
    assert garments.main(["--quick", "--no-blender"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if "ours (auto)" in line]
    assert len(rows) == 2
    for row in rows:
        tv, accuracy, partition, deform_mm = float(row[4]), float(row[5]), float(row[6]), float(row[7])
        assert row[-1] == "surface"
        assert partition < 1e-6
        assert tv < 0.03 and accuracy > 0.95 and deform_mm < 1.0


def test_quick_map_choice_takes_the_wanted_map_on_every_kind_of_target(capsys):
    from bench import map_choice

    assert map_choice.main(["--quick", "--no-blender"]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines()[1:-1]]
    families = {row[0] for row in rows}
    assert {"garment", "part", "scan", "posed", "character", "remeshed"} <= families
    assert any(line.startswith("garment") and "skirt looser" in line for line in out.splitlines())
    assert "0 targets where auto takes another map than wanted" in out
    assert all(row[-1] in ("surface", "spatial", "intrinsic") for row in rows)


def test_the_skirt_bridges_the_legs_and_ours_does_not_tear_there_like_data_transfer():
    import numpy as np

    from bench.blender_baseline import data_transfer
    from bench.makehuman import load_body
    from ib_addon import Shape, transfer_groups

    body = load_body()
    case = garments.garment_case(body, "skirt", "loose")
    assert 0.3 < case.on_body.mean() < 0.7  # half on the body, half over the gap between the legs
    bridge = case.vertices[~case.on_body]
    assert np.any(np.abs(bridge[:, 0]) < 0.02)  # the middle, between the legs
    groups = {name: body.bone_weights[:, j] for j, name in enumerate(body.bone_names)}
    result = transfer_groups(Shape(body.vertices, body.faces), Shape(case.vertices, case.faces), groups, map_mode="auto")
    assert result.report["choice"]["mode"] == "surface"
    dt = data_transfer(body.vertices, body.faces, groups, case.vertices, case.faces)
    ours, theirs = (garments.bridge_words(body, case, w)[1] for w in (result.weights, dt))
    assert theirs["seam"] > 0.99 and ours["seam"] < 0.9
    assert ours["stretch"] < 0.8 * theirs["stretch"]
    # against the rigger's blend across the gap: Data Transfer's one-leg halves are far from it
    assert ours["blend_tv"] < 0.7 * theirs["blend_tv"] and ours["blend_mm"] < 0.7 * theirs["blend_mm"]


def test_the_ring_blend_is_linear_by_arc_length_across_each_gap():
    import numpy as np

    from bench.skirt import ANGLES, ring_blend

    angles = np.linspace(0.0, 2 * np.pi, ANGLES, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.zeros(ANGLES), np.sin(angles)])  # one ring, even steps
    on_body = np.zeros(ANGLES, dtype=bool)
    on_body[[0, 10]] = True
    truth = np.zeros((ANGLES, 2))
    truth[0], truth[10] = [1.0, 0.0], [0.0, 1.0]
    blend = ring_blend(ring, truth, on_body)
    assert np.allclose(blend[5], [0.5, 0.5]) and np.allclose(blend[2], [0.8, 0.2])
    # the long way round, from vertex 10 back to vertex 0 (ANGLES - 10 steps)
    far, gap = 10 + (ANGLES - 10) // 4, ANGLES - 10
    share = (far - 10) / gap
    assert np.allclose(blend[far], [share, 1.0 - share])
    assert np.array_equal(blend[on_body], truth[on_body])
