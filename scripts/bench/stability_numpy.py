#!/usr/bin/env python3
"""Numpy peer of `cargo bench -p stability --bench rightmost`.

Builds the full d(N+1) pseudospectral generator (Breda-Maset-Vermiglio 2005, as in
DDE-BIFTOOL/TRACE-DDE) of the LuGre linearisation x' = L x + R x(t - t1) at the paper's
parameters (kc1 = 2, t1 in {0.75, 4}) and calls numpy.linalg.eigvals with one BLAS thread.
"Equal accuracy": N is the smallest value at which the rightmost eigenvalue agrees with the
Newton-refined root of the closed-form characteristic function (eq. 12) to 1e-10. (Only the
rightmost: the full generator has spurious eigenvalues, from the histories of the non-delayed
components, that sit right of the true second root at t1 = 0.75 for every N tried.)

Usage:  OPENBLAS_NUM_THREADS=1 .venv/bin/python scripts/bench/stability_numpy.py
"""
import os

for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(v, "1")

import statistics
import time

import numpy as np
from threadpoolctl import threadpool_limits


def paper(kc1, t1):
    mu_s, mu_k, vs, xi, n0, s0, s1, s2, vb = 0.3, 0.1, 0.1, 0.05, 1.0, 100.0, 10.0, 0.0, 0.18
    e = np.exp(-(vb / vs) ** 2)
    g = mu_k + (mu_s - mu_k) * e
    dg = -2.0 * vb / vs**2 * (mu_s - mu_k) * e
    b0 = g + s2 * vb
    a0 = s0 * vb / g
    c = vb * dg / g
    L = np.array([[0.0, 1.0, 0.0],
                  [-1.0 - kc1 * b0, -2.0 * xi - n0 * (s1 * c + s2), n0 * (s0 - s1 * a0)],
                  [0.0, -c, -a0]])
    R = np.zeros((3, 3))
    R[1, 0] = kc1 * b0
    alpha1 = 1.0 + 2.0 * xi * a0 + a0 * n0 * (s2 + dg)
    alpha2 = 2.0 * xi + a0 + n0 * (s2 + s1 * c)
    K = b0 * kc1

    def delta(s):
        return s**3 + alpha2 * s**2 + alpha1 * s + a0 + K * (s + a0) * (1 - np.exp(-s * t1))

    def ddelta(s):
        e = np.exp(-s * t1)
        return 3 * s**2 + 2 * alpha2 * s + alpha1 + K * ((1 - e) + (s + a0) * t1 * e)

    return L, R, delta, ddelta


def cheb(n):
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    X = np.tile(x, (n + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    return D


def generator(L, R, tau, n):
    d = L.shape[0]
    D = cheb(n) * (2.0 / tau)
    M = np.kron(D, np.eye(d))
    M[:d, :] = 0.0
    M[:d, :d] = L
    M[:d, n * d:] += R  # tau_k = tau_max: the last node
    return M


def rightmost(M, k=1):
    ev = np.linalg.eigvals(M)
    ev = ev[ev.imag >= 0]
    return ev[np.argsort(-ev.real)][:k]


def refine(s, f, df):
    for _ in range(60):
        step = f(s) / df(s)
        s -= step
        if abs(step) <= 1e-15 * max(1.0, abs(s)):
            break
    return s


def main():
    with threadpool_limits(limits=1):
        for t1 in (0.75, 4.0):
            L, R, f, df = paper(2.0, t1)
            ref = np.array([refine(s, f, df) for s in rightmost(generator(L, R, t1, 60))])
            n_eq = None
            for n in range(4, 80):
                got = rightmost(generator(L, R, t1, n))
                if len(got) == len(ref) and np.all(np.abs(got - ref) <= 1e-10):
                    n_eq = n
                    break
            reps = 300
            ts = []
            for _ in range(reps):
                t = time.perf_counter()
                rightmost(generator(L, R, t1, n_eq))
                ts.append(time.perf_counter() - t)
            ts_eig = []
            M = generator(L, R, t1, n_eq)
            for _ in range(reps):
                t = time.perf_counter()
                np.linalg.eigvals(M)
                ts_eig.append(time.perf_counter() - t)
            print(f"t1 = {t1}: equal-accuracy N = {n_eq} (dim {3 * (n_eq + 1)}), "
                  f"rightmost {ref[0]:.12f}; median per point (build + eigvals) "
                  f"{statistics.median(ts) * 1e6:.1f} us, eigvals alone "
                  f"{statistics.median(ts_eig) * 1e6:.1f} us")


if __name__ == "__main__":
    main()
