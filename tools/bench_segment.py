#!/usr/bin/env python3
"""Side-by-side timing: scikit-learn's BayesianGaussianMixture on the same
window features that swirl's Phase I clusters, with the same truncation.

    cargo run --release -p swirl-segment --example dump_windows -- /tmp/swirl-bench-windows
    /work/venvs/segment/bin/python tools/bench_segment.py /tmp/swirl-bench-windows

Settings mirror swirl's window DP-GMM: 20 components, a Dirichlet-process
weight prior, full covariances, concentration 1, 300 iterations at most,
one k-means initialization. scikit-learn's `tol` is on the absolute change
of the lower bound; swirl stops when the gain per point is below 1e-5, so
both the equivalent tol (1e-5 * n) and scikit-learn's default (1e-3) are timed.
"""
import sys
import time
from pathlib import Path

import numpy as np
import sklearn
from sklearn.mixture import BayesianGaussianMixture


def fit(x, tol):
    m = BayesianGaussianMixture(
        n_components=20,
        weight_concentration_prior_type="dirichlet_process",
        weight_concentration_prior=1.0,
        covariance_type="full",
        max_iter=300,
        tol=tol,
        n_init=1,
        random_state=0,
    )
    t0 = time.perf_counter()
    m.fit(x)
    dt = time.perf_counter() - t0
    labels = m.predict(x)
    return dt, m.n_iter_, len(np.unique(labels))


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/swirl-bench-windows")
    print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}")
    print("| data | windows x dim | tol | median fit (s) | iterations | clusters used |")
    print("|---|---|---|---|---|---|")
    for name in ["5x200x4", "20x1000x6"]:
        x = np.loadtxt(root / f"{name}.csv", delimiter=",")
        for tol in [1e-5 * len(x), 1e-3]:
            runs = [fit(x, tol) for _ in range(3)]
            times = sorted(r[0] for r in runs)
            _, it, used = runs[0]
            print(f"| {name} | {x.shape[0]} x {x.shape[1]} | {tol:.3g} | {times[1]:.3f} | {it} | {used} |")


if __name__ == "__main__":
    main()
