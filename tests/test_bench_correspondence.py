"""The correspondence benchmark's bar: worst label accuracy per case family and landmark count."""

from bench.correspondence import summary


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


def test_the_subdivided_bench_keeps_the_body_vertices_and_their_parts():
    import numpy as np

    from bench import makehuman
    from bench.correspondence import Bench
    from ib_addon.settings import Settings

    bench = Bench(Settings(k=10), use_blender=False, subdivisions=1)
    body = bench.body
    n = body.vertices.shape[0]
    assert bench.source_vertices.shape[0] > 3.5 * n and bench.source.vertex_count == bench.source_vertices.shape[0]
    _, labels, _ = makehuman.body_part_segments(body)
    assert np.array_equal(bench.labels[:n], labels)  # the body's own vertices keep their parts
    # --mixed: the body's own vertices are the first of the subdivision, moved by Loop's rule by less than an edge
    on_source = bench.body_vertices_on_source()
    assert np.array_equal(on_source, np.arange(n))
    assert np.median(np.linalg.norm(bench.source_vertices[on_source] - body.vertices, axis=1)) < 0.005
    assert bench.segments.shape == (bench.source_vertices.shape[0], len(bench.part_names))
    # a posed copy subdivides to the same connectivity
    posed, faces = bench.subdivided(body.vertices + 1.0)
    assert np.array_equal(faces, bench.faces) and np.allclose(posed, bench.source_vertices + 1.0)


def test_the_clustered_bench_merges_every_pose_by_the_rest_bodys_clusters():
    import numpy as np

    from bench import makehuman
    from bench.correspondence import Bench
    from ib_addon.settings import Settings

    bench = Bench(Settings(k=10), use_blender=False, cluster=4000)
    count = bench.source_vertices.shape[0]
    assert 0.9 * 4000 < count < 1.01 * 4000 and bench.faces.max() == count - 1
    assert bench.labels.shape == (count,) and bench.segments.shape == (count, len(bench.part_names))
    moved, faces = bench.subdivided(bench.body.vertices + 1.0)
    assert np.array_equal(faces, bench.faces) and np.allclose(moved, bench.source_vertices + 1.0)
    # --mixed: each body vertex goes to its cluster, whose mean lies near it
    on_source = bench.body_vertices_on_source()
    assert on_source.shape == (bench.body.vertices.shape[0],) and on_source.min() >= 0 and on_source.max() < count
    assert np.median(np.linalg.norm(bench.source_vertices[on_source] - bench.body.vertices, axis=1)) < 0.03
    # each landmark is the vertex nearest to the body's landmark vertex (units: metres, the body 1.7 tall)
    for name, vertex in makehuman.landmarks(bench.body).items():
        assert np.linalg.norm(bench.source_vertices[bench.landmarks[name]] - bench.body.vertices[vertex]) < 0.05
