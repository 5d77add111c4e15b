"""How each parameter moves the result: a one-at-a-time sweep around the defaults.

On the bundled body and posed copies with the identity map (so only the
basis and the coefficients vary), each run transfers the body-part segments
and reports the label accuracy, the mean transfer error (eq. 15) and the
seconds of the basis and coefficient stages. Run with
``python -m bench.parameters [--poses walking sitting] [--out FILE.json]``.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np

from ib_addon import Settings, Shape, label_accuracy, relative_error, transfer_groups
from . import makehuman

#: Values tried for each parameter, the others at their defaults.
SWEEP = {
    "k": [30, 50, 100, 150],
    "sample_ratio": [0.02, 0.05, 0.1],
    "gamma": [0.5, 0.75, 0.9],
    "taus": [(0.001,), (0.01,), (0.001, 0.005, 0.01), (0.0005, 0.001, 0.005, 0.01, 0.02)],
    "coefficients": ["sparse", "lstsq"],
    "rho": [0.25, 0.75, 2.0],
}


def run_sweep(poses: list[str], sweep: dict = SWEEP) -> list[dict]:
    """Every (parameter, value) of ``sweep`` on every pose; one row per pair of them."""
    body = makehuman.load_body()
    names, labels, indicator = makehuman.body_part_segments(body)
    groups = {name: indicator[:, j] for j, name in enumerate(names)}
    source = Shape(body.vertices, body.faces)
    targets = {pose: Shape(dict(makehuman.posed_collection(body))[pose], body.faces) for pose in poses}
    rows = []
    for parameter, values in sweep.items():
        for value in values:
            settings = replace(Settings(output_rule="ib"), **{parameter: value})  # the basis alone: the identity would copy
            accuracy, error, seconds = [], [], []
            for pose, target in targets.items():
                result = transfer_groups(source, target, groups, settings, map_mode="identity")
                stages = result.report["seconds"]
                accuracy.append(label_accuracy(result.weights, labels, target.input_mass))
                error.append(float(np.mean(relative_error(indicator, result.weights, target.input_mass))))
                seconds.append(stages["basis"] + stages["coefficients"] + stages["transfer"])
            rows.append(
                {
                    "parameter": parameter,
                    "value": list(value) if isinstance(value, tuple) else value,
                    "label_accuracy": float(np.mean(accuracy)),
                    "transfer_error": float(np.mean(error)),
                    "basis_and_coding_seconds": float(np.median(seconds)),
                    "basis_size": result.report["basis_size"],
                }
            )
            print(
                f"{parameter:>13} = {str(rows[-1]['value']):<32} accuracy {rows[-1]['label_accuracy']:.4f}  "
                f"eq.15 {rows[-1]['transfer_error']:.4f}  basis {rows[-1]['basis_size']:>5}  "
                f"{rows[-1]['basis_and_coding_seconds']:.2f} s",
                flush=True,
            )
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench parameters", description=__doc__)
    parser.add_argument("--poses", nargs="+", default=["walking", "sitting"])
    parser.add_argument("--out", help="write the rows as JSON")
    args = parser.parse_args(argv)
    rows = run_sweep(args.poses)
    if args.out:
        with open(args.out, "w") as stream:
            json.dump(rows, stream, indent=2)


if __name__ == "__main__":
    main()
