import re

from bench import pieces


def test_pieces_bench_codes_and_moves_the_base_mesh_with_its_helpers(capsys):
    assert pieces.main(["--quick", "--rules", "ib"]) == 0
    out = capsys.readouterr().out
    whole = re.search(r"whole base mesh: 19158 vertices, (\d+) piece atoms; .* over 19 part groups ([\d.]+)", out)
    assert whole and int(whole.group(1)) == 151
    assert float(whole.group(2)) < 0.1  # all 100 eigenvalues were the pieces' constants: 0.99 before
    labels = [float(x) for x in re.findall(r"rule ib: part labels ([\d.]+)", out)]
    assert len(labels) == 2 and min(labels) > 0.9
