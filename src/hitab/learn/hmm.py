"""A sequence-aware transition classifier: class-conditional hidden Markov models over the recent features.

::

    >>> import numpy as np
    >>> from hitab.learn.hmm import HMMClassifier, with_history
    >>> # Two ticks ago a light flashed 1 or 2; now, at the junction (x = 9), the
    >>> # same current features call for different next states (0 left, 1 right).
    >>> windows = [[[9, 0], [0, 0], [light, 0]] for light in (1, 2)] * 10
    >>> X = np.array([np.concatenate(w) for w in windows], dtype=float)
    >>> y = np.array([0, 1] * 10)
    >>> clf = HMMClassifier(history=2).fit(X, y, kinds=["continuous", "continuous"] * 3,
    ...                                    periods=[None] * 6, seed=0)
    >>> clf.predict(X[:2]).tolist()
    [0, 1]

A state's transition often depends on what happened since the agent entered
it, not only on what it sees now: a memoryless classifier (C4.5, SVM, k-NN)
cannot tell apart two situations whose current features are the same. This
classifier reads a window: its rows are the current feature vector followed
by the vectors of the ``history`` ticks before it (``with_history`` lays them
out; NaN where the agent had been in the state for fewer ticks). For each
next state it fits a hidden Markov model with ``n_hidden`` states and
diagonal Gaussian emissions over the encoded features (a toroidal column as
its sine and cosine, a categorical one one-hot), by Baum-Welch. A window's
class probabilities are the prior times each model's likelihood of it,
computed by the forward recursion alone: causal, from the oldest tick to the
current one, vectorised over all the windows (all the agents of a state) at
once.

Training uses what a demonstration implies: the ticks before a recorded
change, spent in the same state, were ticks at which the demonstrator chose
to stay, so every prefix of a window is also an example of staying. ``fit``
learns which label means "stay" from its ``stay`` argument (the trainer
passes the state's own label).

This is a small NumPy implementation, not hmmlearn: hmmlearn is in limited
maintenance, learns one unsupervised model per call, needs a compiled
extension, and has no masked, vectorised forward pass over thousands of
short windows, which is what the runtime calls every tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar, Self

import numpy as np

from hitab.errors import LibraryFormatError
from hitab.learn._encode import Encoder
from hitab.learn.classifiers import (
    TransitionClassifier,
    check_fit_args,
    label_names,
    register_classifier,
)
from hitab.learn.stored import as_training_data, refit_from, training_data

__all__ = ["HMMClassifier", "with_history"]

_LOG2PI = math.log(2 * math.pi)


def with_history(current: np.ndarray, past: Sequence[np.ndarray]) -> np.ndarray:
    """A window matrix: the current rows (k, m), then each past block (k, m), most recent first."""
    return np.hstack([np.asarray(current, dtype=np.float64), *[np.asarray(p, dtype=np.float64) for p in past]])


class _GaussianHMM:
    """One HMM: start and transition probabilities, diagonal Gaussian emissions."""

    def __init__(self, pi: np.ndarray, A: np.ndarray, mu: np.ndarray, var: np.ndarray) -> None:
        self.pi, self.A, self.mu, self.var = pi, A, mu, var

    def log_emission(self, obs_w: np.ndarray) -> np.ndarray:
        """(N, L, D) observations -> (N, L, K) log densities."""
        diff = obs_w[:, :, None, :] - self.mu[None, None, :, :]
        return -0.5 * (np.sum(diff * diff / self.var, axis=3) + np.sum(np.log(self.var), axis=1) + obs_w.shape[2] * _LOG2PI)

    def forward(self, logb: np.ndarray, present: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scaled forward recursion over right-aligned windows: (alpha (N, L, K), log-likelihood (N,))."""
        N, L, K = logb.shape
        alpha = np.zeros((N, L, K))
        loglik = np.zeros(N)
        started = np.zeros(N, dtype=bool)
        top = logb.max(axis=2)
        b = np.exp(logb - top[:, :, None])
        prev = np.zeros((N, K))
        for t in range(L):
            pres = present[:, t]
            pred = np.where(started[:, None], prev @ self.A, self.pi[None, :])
            a = pred * b[:, t]
            norm = a.sum(axis=1)
            ok = pres & (norm > 0)
            a = np.where(ok[:, None], a / np.where(norm > 0, norm, 1.0)[:, None], 0.0)
            loglik += np.where(ok, np.log(np.where(norm > 0, norm, 1.0)) + top[:, t], np.where(pres, -np.inf, 0.0))
            alpha[:, t] = a
            prev = np.where(pres[:, None], a, prev)
            started |= pres
        return alpha, loglik

    def to_json(self) -> dict[str, Any]:
        return {"start": self.pi.tolist(), "transitions": self.A.tolist(), "means": self.mu.tolist(),
                "variances": self.var.tolist()}


def _baum_welch(obs_w: np.ndarray, present: np.ndarray, K: int, n_iter: int, floor: float,
                rng: np.random.Generator) -> _GaussianHMM:
    """Fit one HMM to right-aligned windows (leading absent steps masked out)."""
    N, L, D = obs_w.shape
    obs = obs_w[present]
    pick = rng.choice(obs.shape[0], size=K, replace=obs.shape[0] < K)
    mu = obs[pick] + rng.normal(0.0, 1e-3, (K, D))
    var = np.tile(np.maximum(obs.var(axis=0), floor), (K, 1))
    A = np.full((K, K), 0.4 / max(K - 1, 1)) + np.eye(K) * (0.6 - 0.4 / max(K - 1, 1)) if K > 1 else np.ones((1, 1))
    pi = np.full(K, 1.0 / K)
    first = np.argmax(present, axis=1)
    model = _GaussianHMM(pi, A, mu, var)
    prev_ll = -np.inf
    for _ in range(n_iter):
        logb = model.log_emission(obs_w)
        alpha, loglik = model.forward(logb, present)
        top = logb.max(axis=2)
        b = np.exp(logb - top[:, :, None])
        beta = np.zeros((N, L, K))
        beta[:, L - 1] = 1.0
        for t in range(L - 2, -1, -1):
            nxt = (b[:, t + 1] * beta[:, t + 1]) @ model.A.T
            s = nxt.sum(axis=1, keepdims=True)
            beta[:, t] = np.where(present[:, t : t + 1], nxt / np.where(s > 0, s, 1.0), 0.0)
        gamma = alpha * beta
        gs = gamma.sum(axis=2, keepdims=True)
        gamma = np.where(gs > 0, gamma / np.where(gs > 0, gs, 1.0), 0.0)
        xi_sum = np.zeros((K, K))
        for t in range(L - 1):
            both = present[:, t] & present[:, t + 1]
            if not both.any():
                continue
            x = alpha[both, t][:, :, None] * model.A[None] * (b[both, t + 1] * beta[both, t + 1])[:, None, :]
            xs = x.sum(axis=(1, 2), keepdims=True)
            xi_sum += (x / np.where(xs > 0, xs, 1.0)).sum(axis=0)
        pi = gamma[np.arange(N), first] .sum(axis=0) + 1e-3
        A = xi_sum + 1e-3
        w = gamma[present]  # (steps, K)
        wsum = w.sum(axis=0) + 1e-12
        mu = (w.T @ obs) / wsum[:, None]
        var = np.maximum((w.T @ (obs * obs)) / wsum[:, None] - mu * mu, floor)
        model = _GaussianHMM(pi / pi.sum(), A / A.sum(axis=1, keepdims=True), mu, var)
        ll = float(loglik.sum())
        if ll - prev_ll < 1e-4 * max(1.0, abs(ll)):
            break
        prev_ll = ll
    return model


class HMMClassifier(TransitionClassifier):
    """Class-conditional Gaussian HMMs over the last ``history`` + 1 feature vectors (see the module doc)."""

    name: ClassVar[str] = "hmm"
    supports_json: ClassVar[bool] = True

    def __init__(self, *, history: int = 4, n_hidden: int = 3, n_iter: int = 25, var_floor: float = 0.01) -> None:
        for key, v, lo in (("history", history, 1), ("n_hidden", n_hidden, 1), ("n_iter", n_iter, 1)):
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ValueError(f"The {key!r} parameter of hmm must be an int >= {lo}. Got {v!r} instead.")
        if isinstance(var_floor, bool) or not isinstance(var_floor, int | float) or not 0 < var_floor < math.inf:
            raise ValueError(f"The 'var_floor' parameter of hmm must be a positive number. Got {var_floor!r} instead.")
        self.params: dict[str, Any] = {"history": history, "n_hidden": n_hidden, "n_iter": n_iter, "var_floor": var_floor}
        self.history = history
        """Past ticks the classifier reads: ``fit`` and ``predict`` take ``(1 + history)`` blocks of columns."""

    # ------------------------------------------------------------------ windows
    def _windows(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k, (1+h)·m) rows -> encoded, chronological (k, 1+h, D) windows and the mask of present ticks."""
        k = X.shape[0]
        L = self.history + 1
        m = self.m_
        blocks = X.reshape(k, L, m)[:, ::-1, :]  # oldest first, current last
        present = ~np.all(np.isnan(blocks), axis=2)
        present[:, -1] = True  # the current tick is always there (its values may all be missing)
        enc = self.encoder_.transform(blocks.reshape(k * L, m)).reshape(k, L, -1)
        return enc, present

    # ---------------------------------------------------------------- learning
    def fit(
        self,
        X: np.ndarray,
        y: np.ndarray,
        *,
        kinds: Sequence[str],
        periods: Sequence[float | None],
        seed: int = 0,
        stay: int | None = None,
    ) -> Self:
        X, y, kinds, periods = check_fit_args(X, y, kinds, periods)
        L = self.history + 1
        if X.shape[1] % L:
            raise ValueError(
                f"hmm with history={self.history} reads {L} blocks of columns (the current features, then "
                f"{self.history} ticks back); X has {X.shape[1]} columns, not a multiple of {L}."
            )
        m = X.shape[1] // L
        if any(kinds[b * m + j] != kinds[j] or periods[b * m + j] != periods[j] for b in range(L) for j in range(m)):
            raise ValueError("each block of columns must repeat the kinds and periods of the current features")
        self.m_ = m
        self.kinds_ = list(kinds[:m])
        self.periods_ = list(periods[:m])
        self.seed_ = int(seed)
        self.stay_ = None if stay is None else int(stay)
        self._train = (X.copy(), y.copy())
        labels = set(np.unique(y).tolist()) | ({self.stay_} if self.stay_ is not None else set())
        self.classes_ = np.array(sorted(labels), dtype=np.int64)
        rows = X.reshape(X.shape[0] * L, m)
        self.encoder_ = Encoder(self.kinds_, self.periods_, scale=True).fit(rows[~np.all(np.isnan(rows), axis=1)])
        self.models_: list[_GaussianHMM] = []
        self.log_prior_ = np.zeros(self.classes_.size)
        if self.classes_.size == 1:
            return self
        obs_w, present = self._windows(X)
        # Each window's prefixes ended at ticks where the demonstrator stayed.
        seqs: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {int(c): [] for c in self.classes_}
        for i in range(obs_w.shape[0]):
            seqs[int(y[i])].append((obs_w[i], present[i]))
            if self.stay_ is not None:
                for t in np.flatnonzero(present[i, :-1]):
                    pre = np.zeros(L, dtype=bool)
                    pre[L - 1 - t :] = present[i, : t + 1]
                    win = np.zeros_like(obs_w[i])
                    win[L - 1 - t :] = obs_w[i, : t + 1]
                    seqs[self.stay_].append((win, pre))
        rng = np.random.default_rng(self.seed_)
        total = sum(len(v) for v in seqs.values())
        for c_i, c in enumerate(self.classes_):
            got = seqs[int(c)]
            if not got:  # the stay label with no example of staying: a model of the current tick alone
                got = [(obs_w[i], np.eye(1, L, L - 1, dtype=bool)[0]) for i in range(obs_w.shape[0])]
            obs_c = np.stack([g[0] for g in got])
            Pc = np.stack([g[1] for g in got])
            self.models_.append(_baum_welch(obs_c, Pc, int(self.params["n_hidden"]), int(self.params["n_iter"]),
                                            float(self.params["var_floor"]), rng))
            self.log_prior_[c_i] = math.log(max(len(seqs[int(c)]), 0.5) / total)
        return self

    def refit(
        self, X: np.ndarray, y: np.ndarray, *, kinds: Sequence[str], periods: Sequence[float | None], seed: int = 0
    ) -> HMMClassifier:
        """A new HMM classifier fitted on other rows as this one was (the same label for staying)."""
        return type(self)(**self.params).fit(X, y, kinds=kinds, periods=periods, seed=seed, stay=self.stay_)

    # -------------------------------------------------------------- predicting
    def log_likelihoods(self, X: np.ndarray) -> np.ndarray:
        """(k, n_classes) log prior + forward log-likelihood of each window under each class's HMM."""
        self._fitted()
        X = np.asarray(X, dtype=np.float64)
        L = self.history + 1
        if X.ndim != 2 or X.shape[1] != L * self.m_:
            raise ValueError(f"X has shape {X.shape}; this hmm reads {L} blocks of {self.m_} columns")
        if not self.models_ or X.shape[0] == 0:
            return np.zeros((X.shape[0], self.classes_.size))
        obs_w, present = self._windows(X)
        out = np.empty((X.shape[0], self.classes_.size))
        for c, model in enumerate(self.models_):
            out[:, c] = model.forward(model.log_emission(obs_w), present)[1] + self.log_prior_[c]
        return out

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        ll = self.log_likelihoods(X)
        if ll.shape[0] == 0:
            return np.zeros((0, self.classes_.size))
        ll = ll - ll.max(axis=1, keepdims=True)
        p = np.exp(ll)
        return p / p.sum(axis=1, keepdims=True)

    def predict(self, X: np.ndarray) -> np.ndarray:
        p = self.predict_proba(X)
        return self.classes_[np.argmax(p, axis=1)] if p.shape[0] else np.zeros(0, dtype=np.int64)

    def describe(self, feature_names: Sequence[str], class_names: Sequence[str]) -> str:
        self._fitted()
        names = label_names(self.classes_, class_names)
        counts = np.bincount(np.searchsorted(self.classes_, self._train[1]), minlength=self.classes_.size)
        parts = [f"{n} ({int(k)} examples)" for n, k in zip(names, counts, strict=True)]
        return (
            f"hmm: one {self.params['n_hidden']}-state HMM per next state over the last {self.history + 1} ticks of "
            f"{', '.join(feature_names[: self.m_])}: " + ", ".join(parts)
        )

    # -------------------------------------------------------------------- JSON
    def to_json(self) -> dict[str, Any]:
        """The training windows and seed; loading fits again (Baum-Welch is deterministic given both)."""
        self._fitted()
        X, y = self._train
        L = self.history + 1
        return as_training_data(self, self.params, X, y, self.kinds_ * L, self.periods_ * L, self.seed_, stay=self.stay_)

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> HMMClassifier:
        out, model = refit_from(cls, doc, "training windows")
        stay = model.get("stay")
        if stay is not None and (isinstance(stay, bool) or not isinstance(stay, int) or stay < 0):
            raise LibraryFormatError(f"expected a state index or null, got {stay!r}", path="$.model.stay")
        data, ys, kinds, periods, seed = training_data(model)
        try:
            return out.fit(data, ys, kinds=kinds, periods=periods, seed=seed, stay=stay)
        except ValueError as exc:
            raise LibraryFormatError(str(exc), path="$.model.X") from None


register_classifier("hmm", HMMClassifier)
