"""Auto's choice: around part of the source (surface), coincident (spatial), or another shape (intrinsic).

The three kinds of target, on spheres: a cap pushed out around the source
(a garment), a whole copy with a part moved (a posed body: what is outside
on the target is uncovered on the source), a whole copy inflated or reshaped
(another character at rest: all of the source covered, but not coincident) and a
remeshed copy (coincident).
"""

import numpy as np
import trimesh

from ib_addon import Shape
from ib_addon.correspondence import chosen_estimate
from ib_addon.correspondence.spatial import AUTO_SPATIAL_MEAN_GAP, surfaces_overlap
from ib_addon.map_choice import FACING_SHARE, OUTSIDE_RATIO, UNCOVERED_SHARE, around_figures

from test_surface_transfer import cap, sphere


def bent(vertices, above=0.5, angle=1.2):
    """The part above ``above`` (z) turned about the x axis through (0, 0, above): a limb moved to another pose."""
    out = vertices.copy()
    top = vertices[:, 2] > above
    c, s = np.cos(angle), np.sin(angle)
    local = vertices[top] - [0.0, 0.0, above]
    out[top] = local @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]).T + [0.0, 0.0, above]
    return out


def elongated(subdivisions=4):
    v, f = sphere(subdivisions)
    return v * [0.4, 0.4, 1.6], f


def test_a_cap_around_the_source_lies_around_it():
    v, f = sphere(3)
    shell = cap(*sphere(4, radius=1.06), above=0.2)
    figures = around_figures(Shape(v, f), Shape(*shell))
    assert figures.outside == 0.0 and 0.3 < figures.uncovered < 0.6
    assert figures.lies_around
    assert "covers" in figures.words() and "% of its area" in figures.words()


def test_a_moved_part_is_outside_on_one_side_and_uncovered_on_the_other():
    v, f = elongated()
    figures = around_figures(Shape(v, f), Shape(bent(v), f))
    assert figures.outside > 0.05 and figures.uncovered > 0.05
    assert figures.uncovered < OUTSIDE_RATIO * figures.outside  # alike on both sides: not a garment
    assert not figures.lies_around


def test_an_inflated_whole_copy_covers_all_of_the_source():
    v, f = elongated()
    figures = around_figures(Shape(v, f), Shape(*trimesh.remesh.subdivide(v * 1.03, f)))
    assert figures.uncovered < UNCOVERED_SHARE and not figures.lies_around


def test_auto_takes_intrinsic_for_a_reshaped_copy_and_spatial_for_a_remeshed_one():
    v, f = elongated(3)
    source = Shape(v, f)
    reshaped = v.copy()
    reshaped[:, :2] *= 1.0 + 0.12 * v[:, 2:3] / 1.6  # thicker above, thinner below: other proportions
    other = Shape(*trimesh.remesh.subdivide(reshaped, f))
    overlap, gaps = surfaces_overlap(source, other)
    assert not overlap and gaps.mean_gap > AUTO_SPATIAL_MEAN_GAP and gaps.max_gap < 0.1  # overlaps, not coincident
    assert around_figures(source, other).uncovered < UNCOVERED_SHARE
    assert chosen_estimate(source, other, 20, 20, "auto").choice.mode == "intrinsic"
    fine = trimesh.creation.icosphere(4)
    remeshed = Shape(np.asarray(fine.vertices) * [0.4, 0.4, 1.6], fine.faces)
    estimate = chosen_estimate(source, remeshed, 20, 20, "auto")
    assert estimate.choice.mode == "spatial"


def test_auto_takes_the_surface_transfer_for_a_loose_cap_and_says_how_much_it_covers():
    v, f = sphere(3)
    source = Shape(v, f)
    shell = Shape(*cap(*sphere(4, radius=1.12), above=-0.3))
    estimate = chosen_estimate(source, shell, 20, 20, "auto")
    assert estimate.choice.mode == "surface"
    assert "covers" in estimate.choice.reason and estimate.choice.figures["covered_share"] < 0.9


def cap_with_pendant():
    """A cap around the sphere and a pendant hanging far above it: a garment with a part beyond the distance
    threshold (uncovered / outside about 7.8, between bodies' 4.6 and garments' 19.9)."""
    v, f = cap(*sphere(4, radius=1.06), above=0.2)
    bead = trimesh.creation.icosphere(2, radius=0.18)
    vertices = np.vstack([v, np.asarray(bead.vertices) + [0.0, 0.0, 1.8]])
    return vertices, np.vstack([f, np.asarray(bead.faces) + len(v)])


def test_a_garment_partly_beyond_the_threshold_is_in_doubt_not_a_posed_body():
    source = Shape(*sphere(3))
    figures = around_figures(source, Shape(*cap_with_pendant()))
    assert not figures.lies_around and figures.looks_worn
    v, f = elongated()
    assert not around_figures(Shape(v, f), Shape(bent(v), f)).looks_worn  # a moved part: outside ≈ uncovered


def test_auto_warns_when_it_takes_a_loose_garment_for_another_body():
    source = Shape(*sphere(3))
    estimate = chosen_estimate(source, Shape(*cap_with_pendant()), 20, 20, "auto")
    assert estimate.choice.mode == "intrinsic"
    assert "taken for another body" in estimate.choice.doubt and "--map surface" in estimate.choice.doubt
    v, f = elongated(3)
    posed = chosen_estimate(Shape(v, f), Shape(*trimesh.remesh.subdivide(bent(v), f)), 20, 20, "auto")
    assert posed.choice.mode == "intrinsic" and posed.choice.doubt == ""


def test_a_child_standing_inside_the_body_is_another_body_not_a_garment():
    """A thin girl with her arms up, placed where the bundled body stands: near the body on 98 % of her area
    and leaving a quarter of it uncovered, as a garment would (the shares alone took her for one, and the
    surface transfer put her head on the body's chest), but only about a fifth of her faces as the body does
    where she is near it. A shirt cut from the body faces as it does almost everywhere."""
    from bench import body_pairs, garments, makehuman

    body = makehuman.load_body()
    source = Shape(body.vertices, body.faces)
    girl = around_figures(source, Shape(body_pairs.posed("girl_thin", "arms_up"), body.faces))
    assert girl.uncovered >= UNCOVERED_SHARE and girl.uncovered >= OUTSIDE_RATIO * girl.outside
    assert girl.facing < FACING_SHARE and not girl.lies_around and not girl.looks_worn
    shirt = garments.garment_case(body, "shirt", "loose")
    worn = around_figures(source, Shape(shirt.vertices, shirt.faces))
    assert worn.facing > 0.9 and worn.lies_around


def test_a_sample_of_each_side_tells_a_moved_part_apart_but_never_a_garment():
    """Auto's first look (``correspondence.surface.sampled_apart``), on 1000 vertices a side: a whole copy with a
    part moved has as much of its area outside as it leaves of the source uncovered, which rules out both the
    surface transfer and the doubt, so the closest points of every vertex are skipped; a garment, even one
    partly beyond the threshold (in doubt), goes on to the whole figures."""
    from ib_addon.correspondence.surface import sampled_apart
    from ib_addon.surface_transfer import SurfaceOptions

    v, f = elongated()
    source, moved = Shape(v, f), Shape(bent(v), f)
    quick, whole = sampled_apart(source, moved, SurfaceOptions()), around_figures(source, moved)
    assert quick is not None and abs(quick.outside - whole.outside) < 0.03 and abs(quick.uncovered - whole.uncovered) < 0.03
    assert not quick.lies_around and not quick.looks_worn and not whole.looks_worn
    ball = Shape(*sphere(4))
    shell = cap(*sphere(5, radius=1.06), above=0.2)
    bead = trimesh.creation.icosphere(3, radius=0.18)
    pendant = (np.vstack([shell[0], np.asarray(bead.vertices) + [0.0, 0.0, 1.8]]),
               np.vstack([shell[1], np.asarray(bead.faces) + len(shell[0])]))
    for garment, worn in ((shell, False), (pendant, True)):
        target = Shape(*garment)
        assert target.vertex_count > 2000 and around_figures(ball, target).looks_worn == worn
        assert sampled_apart(ball, target, SurfaceOptions()) is None
