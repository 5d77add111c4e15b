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
