"""The speed benchmark runs a pair end to end and reports its stages, memory and accuracy."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ib_addon import Settings

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("search", [[], ["--exhaustive"]])
def test_speed_bench_with_the_intrinsic_map_reports_stages_and_agreement(tmp_path, search):
    command = [sys.executable, "-m", "ib_addon", "bench", "speed", "--sizes", "7000", "--repeats", "1",
               "--no-baseline", "--map", "intrinsic", "--folder", str(tmp_path)] + search
    out = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600, check=True).stdout
    assert "intrinsic map" in out and "solver interior-lanczos" in out
    stages = out.split("seconds: ")[1].split(";")[0]
    for stage in ("spectrum_source", "spectrum_target", "map", "basis", "coefficients", "transfer"):
        assert stage in stages
    agreement = float(out.split("label agreement with the source groups ")[1].split()[0])
    assert 0.6 < agreement <= 1.0



def test_speed_bench_with_the_spatial_map_finds_the_nearby_targets_groups(tmp_path):
    """``--map spatial``: closest points onto the source moved by noise (bench.speed.nearby); the groups land where they were."""
    command = [sys.executable, "-m", "ib_addon", "bench", "speed", "--sizes", "7000", "--repeats", "1",
               "--no-baseline", "--map", "spatial", "--output-rule", "hybrid", "--folder", str(tmp_path)]
    out = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600, check=True).stdout
    assert "spatial map" in out and "map spatial" in out
    agreement = float(out.split("label agreement with the source groups ")[1].split()[0])
    assert agreement > 0.97


def test_known_map_bench_copies_the_groups_and_skips_the_targets_spectrum(tmp_path):
    command = [sys.executable, "-m", "ib_addon", "bench", "known_map", "--sizes", "7000", "--repeats", "1",
               "--folder", str(tmp_path)]
    out = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600, check=True).stdout
    assert "hybrid output equals the source groups: True" in out
    eigenpairs = re.search(r"eigenpairs computed on the target: hybrid (\d+), ib (\d+)", out)
    assert eigenpairs and (int(eigenpairs.group(1)), int(eigenpairs.group(2))) == (0, Settings().target_k)  # one eigensolve against two
