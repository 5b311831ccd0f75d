"""Two-level factorial designs: every combination, or the smallest regular fraction that
still estimates every main effect and two-way interaction (resolution V)."""

from __future__ import annotations

import itertools

import numpy as np


def design_points(k: int, design: str) -> np.ndarray:
    """0/1 levels of k two-level factors: every combination ("full"), or the smallest
    regular fraction 2^(k-p) of resolution V or more ("fractional": main effects and
    two-way interactions are aliased with nothing of lower than third order). Row 0 is
    all first levels."""
    if design == "full" or k <= 4:
        return np.array(list(itertools.product((0, 1), repeat=k)), dtype=np.int64)
    gens = None
    for p in range(k - 4, 0, -1):  # as few points as possible
        gens = _generators(k - p, p)
        if gens is not None:
            break
    if gens is None:
        return np.array(list(itertools.product((0, 1), repeat=k)), dtype=np.int64)
    base = np.array(list(itertools.product((0, 1), repeat=k - len(gens))), dtype=np.int64)
    extra = [np.bitwise_xor.reduce(base[:, list(g)], axis=1) for g in gens]
    return np.column_stack([base, *extra])


def _generators(b: int, p: int) -> list[tuple[int, ...]] | None:
    """p generator words over b base factors whose defining relation has no word shorter
    than 5, or None (a depth-first search, words of length >= 4 first-largest)."""
    words = [w for n in range(b, 3, -1) for w in itertools.combinations(range(b), n)]
    masks = [sum(1 << i for i in w) for w in words]

    def ok(chosen: list[int]) -> bool:
        for r in range(1, len(chosen) + 1):
            for sub in itertools.combinations(range(len(chosen)), r):
                m = 0
                for s in sub:
                    m ^= masks[chosen[s]]
                if bin(m).count("1") + r < 5:  # base letters plus the r generated ones
                    return False
        return True

    def search(start: int, chosen: list[int]) -> list[int] | None:
        if len(chosen) == p:
            return chosen
        for i in range(start, len(words)):
            if ok([*chosen, i]) and (found := search(i + 1, [*chosen, i])) is not None:
                return found
        return None

    found = search(0, [])
    return None if found is None else [words[i] for i in found]


def resolution(points: np.ndarray) -> bool:
    """Whether main effects and two-way interactions of a 0/1 design are estimable
    independently of each other (their +-1 contrast columns are orthogonal)."""
    x = 2 * points - 1
    k = x.shape[1]
    cols = [x[:, i] for i in range(k)] + [x[:, i] * x[:, j] for i, j in
                                           itertools.combinations(range(k), 2)]  # fmt: skip
    m = np.column_stack([np.ones(len(x)), *cols]) if cols else np.ones((len(x), 1))
    gram = m.T @ m
    return bool(np.allclose(gram, len(x) * np.eye(gram.shape[0])))
