#!/usr/bin/env python3
"""The paper's four stress statements against each reading of particle_stress (one node per
reading, examples/paper/stress_readings.yaml): prints the Markdown table of
examples/paper/README.md, "Stress alignment: which reading".

Usage: /usr/bin/python3 examples/paper/stress_readings.py RESULTS_DIR
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from granpipe import results  # noqa: E402  (the package's pure-Python reader)

# What each node changes against the default (particle_stress's README, "Parameters").
READINGS = {
    "full": "default: full tensors, all four products, solid area / φ, attached particles",
    "deviatoric": "`compare: deviatoric`",
    "symmetric": "`symmetric: true`",
    "independent": "`inner_product: independent`",
    "deviatoric_symmetric_independent": "all three of the above",
    "laguerre": "`area: laguerre` (Laguerre cell)",
    "laguerre_deviatoric": "`area: laguerre`, `compare: deviatoric`",
    "half_branch": "`lever: half_branch` (l/2)",
    "with_contacts": "statistics over particles with a contact (no `coordination`)",
}


def at(series, eps22, column):
    """The value at the frame whose ε22 is nearest the given one, and that ε22."""
    k = (series["strain_yy"] - eps22).abs().idxmin()
    return series.loc[k, column], series.loc[k, "strain_yy"]


def main(path):
    with results.Results(path) as r:
        print("| reading | Mean(σ∘σ̄), ε22 = 0 / −0.0005 / −0.005 / −0.01 | Std(σ∥σ̄), ε22 = 0 / −0.001 / −0.01 "
              "| Std(p∥p̄) | Std(q∥q̄) | q∥q̄ < 0 |")
        print("| --- | --- | --- | --- | --- | --- |")
        print("| the paper | below 0.6, little change during loading | decreases at small strains, then "
              "increases | 0.60 | 1.0 | about 15% |")
        for node, what in READINGS.items():
            if node not in r.nodes:
                continue
            s = r.series(node)
            a = " / ".join(f"{at(s, e, 'align_mean')[0]:.3f}" for e in (0.0, -0.0005, -0.005, -0.01))
            d = " / ".join(f"{at(s, e, 'par_std')[0]:.3f}" for e in (0.0, -0.001, -0.01))
            p, _ = at(s, -0.005, "p_par_std")
            q, _ = at(s, -0.005, "q_par_std")
            neg, e = at(s, -0.005, "q_neg_frac")
            print(f"| `{node}`: {what} | {a} | {d} | {p:.3f} | {q:.3f} | {100 * neg:.1f}% |")
        print(f"\nThe last three at ε22 = {e:.5f}, the frame nearest −0.005.")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
