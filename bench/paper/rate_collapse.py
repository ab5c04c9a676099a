"""Whether the scaled breakage rates of several runs fall on one curve of the system's mean AR
(paper Fig. 19), tested on the event counts themselves.

Each run's kernels.h5 gives, per interval i and parent class k, the breaks n_ik and the exposure
E_ik = ∫ N_k dW. Two Poisson models of n_ik (log link, offset ln E_ik) are fitted by iteratively
reweighted least squares:
  common:   ln S = a_k + b · meanAR_i             (one curve for every run; a_k absorbs exp(−c AR_k))
  separate: ln S = a_rk + b_r · meanAR_i          (a curve per run)
The likelihood ratio 2 (ℓ_separate − ℓ_common) is χ² with (runs − 1)(parents + 1) degrees of
freedom when the runs share one curve and the counts are Poisson; the same test between seeds of
one start says whether bed-to-bed noise is Poisson (otherwise the p-values are too small). The
test is also made with a term c · ln W in both models (the rate may fall with the work as well):
whether the runs share one curve once that is allowed.
"""
import math

import h5py
import numpy as np


def counts(kernels_h5, parents=(6, 8, 10)):
    """Rows (parent index, mean AR, breaks, exposure, ln W at the interval's midpoint) with exposure > 0."""
    with h5py.File(kernels_h5, "r") as f:
        pivot = f["classes/pivot"][...]
        events, exposure = f["rates/events"][...], f["rates/exposure_work"][...]
        mean_ar = f["intervals/mean_ar"][...]
        w_mid = 0.5 * (f["intervals/work_start"][...] + f["intervals/work_end"][...])
    rows = []
    for j, ar in enumerate(parents):
        k = int(np.argmin(np.abs(pivot - ar)))
        for i in range(len(mean_ar)):
            if exposure[i, k] > 0:
                rows.append((j, mean_ar[i], events[i, k], exposure[i, k], math.log(w_mid[i])))
    return np.array(rows, dtype=float).reshape(-1, 5)


def poisson_fit(X, y, offset, iterations=200):
    """Maximum-likelihood β of y ~ Poisson(exp(X β + offset)) by IRLS; returns (β, log-likelihood without the y! term)."""
    beta = np.linalg.lstsq(X, np.log((y + 0.5) / np.exp(offset)), rcond=None)[0]
    for _ in range(iterations):
        eta = X @ beta + offset
        mu = np.exp(eta)
        z = eta - offset + (y - mu) / mu
        new = np.linalg.solve(X.T @ (mu[:, None] * X), X.T @ (mu * z))
        done = np.max(np.abs(new - beta)) < 1e-10
        beta = new
        if done:
            break
    else:
        raise RuntimeError("the Poisson fit did not converge")
    mu = np.exp(X @ beta + offset)
    return beta, float(np.sum(y * np.log(np.where(y > 0, mu, 1.0)) - mu))


def chi2_sf(x, df):
    """P(χ²_df ≥ x), closed form. Even df: exp(−x/2) Σ_{i<df/2} (x/2)^i / i!. Odd df:
    erfc(√(x/2)) + √(2x/π) exp(−x/2) Σ_{i=1}^{(df−1)/2} x^(i−1) / (1·3·…·(2i−1))
    (Abramowitz and Stegun 26.4.4 and 26.4.5)."""
    h = x / 2.0
    if df % 2 == 0:
        term, total = 1.0, 1.0
        for i in range(1, df // 2):
            term *= h / i
            total += term
        return math.exp(-h) * total
    term, total = 1.0, 0.0
    for i in range(1, (df - 1) // 2 + 1):
        term = 1.0 if i == 1 else term * x / (2 * i - 1)
        total += term
    return math.erfc(math.sqrt(h)) + math.sqrt(2 * x / math.pi) * math.exp(-h) * total


def _design(data, separate, parents, with_work=False):
    width = parents + 1 + (1 if with_work else 0)
    rows = []
    for r, d in enumerate(data):
        for j, m, _, _, lnw in d:
            base = np.zeros(width)
            base[int(j)], base[parents] = 1.0, m
            if with_work:
                base[parents + 1] = lnw
            if separate:
                x = np.zeros(len(data) * width)
                x[r * width:(r + 1) * width] = base
                rows.append(x)
            else:
                rows.append(base)
    return np.array(rows)


def collapse(data, parents=3):
    """The likelihood-ratio test of one curve for all runs (data: counts() of each run)."""
    y = np.concatenate([d[:, 2] for d in data])
    offset = np.log(np.concatenate([d[:, 3] for d in data]))
    common, ll_common = poisson_fit(_design(data, False, parents), y, offset)
    separate, ll_separate = poisson_fit(_design(data, True, parents), y, offset)
    with_work, ll_work = poisson_fit(_design(data, False, parents, True), y, offset)
    _, ll_separate_work = poisson_fit(_design(data, True, parents, True), y, offset)
    lr = max(0.0, 2 * (ll_separate - ll_common))
    df = (len(data) - 1) * (parents + 1)
    # The same test with ln W in both models: do the runs share one curve once the rate may also
    # fall with the work? (Each run then has its own ln W coefficient too: one more per run.)
    lr_work, df_work = max(0.0, 2 * (ll_separate_work - ll_work)), (len(data) - 1) * (parents + 2)
    return {"lr": lr, "df": df, "p": chi2_sf(lr, df), "rows": int(len(y)), "common_slope": float(common[parents]),
            "slopes": [float(separate[r * (parents + 1) + parents]) for r in range(len(data))],
            # What ln W added to the common curve gains in likelihood (1 degree of freedom).
            "work_gain": max(0.0, 2 * (ll_work - ll_common)), "work_coefficient": float(with_work[parents + 1]),
            "lr_with_work": lr_work, "df_with_work": df_work, "p_with_work": chi2_sf(lr_work, df_work)}
