"""O(eps) gap study on the paper plant (Theorem 2): how far the learned reduced design is from the ideal one.

For each eps in {0.1, 0.03, 0.01, 0.003, 0.001} and each exploration seed, learn the slow gain from simulated data
(Algorithm 1, no model), then compare with Kbar, the exact-slow-model gain K(eps), the cost of Kbar on the full
plant and, with Q_full = blkdiag(10 I2, I2), the composite controller against the full optimum. Prints the
log-log slopes with 95 % confidence intervals (Theorem 2: about 1; composite control: about 2) and writes the
figure. Then a short sweep over the Q scale (Remark 1 / Theorem 3).

    python examples/gap_study.py [FIGURE.png] [--force]      # 20 seeds on 2 processes (about 10-30 s)
    SPTOOLBOX_QUICK=1 python examples/gap_study.py           # 3 eps values, 2 seeds, serial (a few seconds)
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from sptoolbox.models import load_model
from sptoolbox.report import plot_gap_study
from sptoolbox.study import eps_sweep, open_executor, q_scale_sweep


def main(argv: list[str] | None = None) -> dict[str, float | None]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("figure", nargs="?", default="gap_study.png", help="where to write the figure")
    parser.add_argument("--force", action="store_true", help="overwrite the figure if it exists")
    args = parser.parse_args(argv)
    figure = Path(args.figure)
    if figure.exists() and not args.force:
        parser.error(f"{figure} exists; pass --force to overwrite it")

    quick = os.environ.get("SPTOOLBOX_QUICK") == "1"
    eps_values = [0.1, 0.01, 0.001] if quick else [0.1, 0.03, 0.01, 0.003, 0.001]
    seeds = 2 if quick else 20
    plant = load_model("chow-kokotovic")  # paper Section 7.1; its eps is replaced by each sweep value
    # Worker processes import this file again: the __main__ guard below keeps them from re-running it.
    with open_executor(workers=None if quick else 2) as executor:
        result = eps_sweep(plant, eps_values, seeds=seeds, z_weight=1.0, executor=executor, progress=None)

    print(f"{result.system}: {len(eps_values)} eps values x {seeds} seeds on {result.executor}, "
          f"{result.seconds:.1f} s; exploration band {result.config['band']} rad/s for every eps")
    for entry in result.summary():
        print(f"  eps = {entry['eps']:<6g} ||K_learned - Kbar|| = {entry['K_learned_gap_mean']:.3e} "
              f"(min {entry['K_learned_gap_min']:.2e}, max {entry['K_learned_gap_max']:.2e}, "
              f"{entry['failed']} failed)   ||K(eps) - Kbar|| = {entry['K_exact_slow_gap']:.3e}")
    for key, s in result.slopes.items():
        print(f"  slope {key:<15} {s.slope:6.3f}  [{s.ci_low:.3f}, {s.ci_high:.3f}]  from {s.n} points")
    plot_gap_study(result, figure)
    print(f"  figure: {figure}")

    # Remark 1: a larger Q tolerates learning errors (Theorem 3) but the gain grows more aggressive.
    q_result = q_scale_sweep(plant, [0.3, 1.0, 3.0] if quick else [0.1, 0.3, 1.0, 3.0, 10.0], seeds=1, eps=0.03)
    for row in q_result.rows:
        gap = "failed: " + row["error"] if row["status"] != "ok" else f"{row['K_learned_rel_gap']:.2e}"
        print(f"  q = {row['q']:<5g} ||K_learned - Kbar(q)|| / ||Kbar(q)|| = {gap}")
    return {key: s.slope for key, s in result.slopes.items()}


if __name__ == "__main__":
    main()
