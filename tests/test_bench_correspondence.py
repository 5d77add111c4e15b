"""The correspondence benchmark's bar: worst label accuracy per case family and landmark count."""

from ib_addon.bench.correspondence import summary


def row(case, accuracy, landmarks=0, method="ours (intrinsic)"):
    return {"case": case, "method": method, "landmarks": landmarks, "label_accuracy": accuracy}


def test_other_subjects_are_judged_apart_from_the_poses():
    rows = [row("posed star", 0.98), row("variant 1 walking", 0.85), row("variant 2 walking", 0.95),
            row("variant 1 walking", 0.99, method="Blender Data Transfer")]
    lines = summary(rows)
    variant = [line for line in lines if line.startswith("variant") and " 0 landmarks" in line]
    assert len(variant) == 1 and "0.8500 (variant 1 walking)" in variant[0] and variant[0].endswith("below")
    posed = [line for line in lines if line.startswith("posed ") and " 0 landmarks" in line]
    assert len(posed) == 1 and posed[0].endswith("ok")
