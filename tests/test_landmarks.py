"""Landmark pairs from files, vertex groups and arrays (ib_addon.correspondence.landmarks)."""

import numpy as np
import pytest

from ib_addon.correspondence.landmarks import landmarks_from_groups, load_landmarks, parse_landmarks
from ib_addon.errors import InputError


def test_landmark_file_parsing(tmp_path):
    text = "# source target\n0 5\n\n3\t2  # a comment\n7,1\n"
    assert parse_landmarks(text, 10, 10).tolist() == [[0, 5], [3, 2], [7, 1]]
    path = tmp_path / "lm.txt"
    path.write_text(text)
    assert load_landmarks(path, 10, 10).shape == (3, 2)

@pytest.mark.parametrize(
    "text, message",
    [("0 1 2\n", "line 1"), ("a b\n", "integers"), ("0 1\n3 12\n", "line 2: target index 12 out of range"),
     ("-1 0\n", "out of range"), ("0 1\n2 1\n", "more than one landmark")],
)
def test_bad_landmark_lines_are_input_errors(text, message):
    with pytest.raises(InputError, match=message):
        parse_landmarks(text, 10, 10)

def test_missing_landmark_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_landmarks(tmp_path / "none.txt")

def test_landmarks_from_vertex_groups_match_by_name():
    source = {"landmark_head": np.array([0, 0, 1.0]), "landmark_hand": np.array([1.0, 0, 0]), "arm": np.ones(3)}
    target = {"landmark_hand": np.array([0, 0.5, 0.2]), "landmark_head": np.array([0.9, 0, 0])}
    assert landmarks_from_groups(source, target).tolist() == [[0, 1], [2, 0]]

@pytest.mark.parametrize("side", ["source", "target"])
def test_two_landmark_groups_on_one_vertex_are_refused(side):
    one, other = {"landmark_a": np.array([0, 1.0, 0]), "landmark_b": np.array([0, 0.9, 0.1])}, {
        "landmark_a": np.array([1.0, 0, 0]),
        "landmark_b": np.array([0, 0, 1.0]),
    }
    source, target = (one, other) if side == "source" else (other, one)
    with pytest.raises(InputError, match=f"'landmark_a' and 'landmark_b' mark the same {side} vertex 1"):
        landmarks_from_groups(source, target)

def test_landmark_array_with_a_target_vertex_twice_is_refused():
    from ib_addon.correspondence.landmarks import validate_landmarks

    assert validate_landmarks([[0, 1], [0, 2]], 3, 3).tolist() == [[0, 1], [0, 2]]
    with pytest.raises(InputError, match="target vertex 2 has more than one landmark"):
        validate_landmarks([[0, 2], [1, 2]], 3, 3)
