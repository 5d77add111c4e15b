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
    assert all(0.0 < e < 1.0 for row in errors for e in row)
