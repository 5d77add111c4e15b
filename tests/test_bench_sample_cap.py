import re

from bench import sample_cap


def test_sample_cap_table_has_one_row_per_count(tmp_path, capsys):
    status = sample_cap.main(["--size", "7000", "--k", "30", "--regions", "6", "--counts", "0", "120",
                              "--folder", str(tmp_path)])
    assert status == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if re.match(r"\| \d", line)]
    assert len(rows) == 2
    assert rows[0].startswith("| 350 (5 %)") and rows[1].startswith("| 120 |")
    errors = [[float(cell) for cell in row.strip("| ").split(" | ")[1:5]] for row in rows]
    (all_approx, all_transfer, all_lstsq, _), (cap_approx, cap_transfer, cap_lstsq, _) = errors
    assert all(0.0 < e < 0.5 for row in errors for e in row), errors
    # the 120 centres are the first 120 of the 350 (farthest-point order): a smaller dictionary approximates worse
    assert all_approx < cap_approx and all_lstsq < cap_lstsq, errors
    # eq. 8 is the least-squares optimum over the same atoms, eq. 9 a sparse choice among them
    assert all_lstsq <= all_approx and cap_lstsq <= cap_approx, errors
