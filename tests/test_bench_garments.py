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
