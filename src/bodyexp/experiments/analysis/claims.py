"""The paper's claims (Sec. 5.2), each checked against a sweep's points.

A claim's verdict is "holds", "partly" or "does not hold", with the numbers behind it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...model.schemes.registry import PAPER_CASES
from .points import MIN_CONVERGED_SHARE, Point

HOLDS, PARTLY, NOT = "holds", "partly", "does not hold"
#: Widths counted as "wide" for claim 1, as a share of the widest road of the sweep.
WIDE_SHARE = 2 / 3


@dataclass
class Claim:
    number: int
    text: str
    verdict: str
    evidence: str


def _by_case(points: list[Point]) -> dict[str, dict[float, Point]]:
    out: dict[str, dict[float, Point]] = {}
    for p in points:
        out.setdefault(p.case, {})[p.width] = p
    return out


def _fmt(p: Point | None, attr: str = "trials") -> str:
    if p is None:
        return "–"
    v = getattr(p, attr)
    ci = getattr(p, f"{attr}_ci")
    base = f"{p.converged}/{p.runs} conv."
    if not p.drawn:  # why it is not drawn, beside the count that says so
        return f"not drawn ({base}, fewer than {MIN_CONVERGED_SHARE:.0%})"
    if v is None:
        return base
    text = f"{v:.0f}" if attr == "trials" else f"{v:.1f}"
    if ci is not None:
        text += (
            f" [{ci[0]:.0f}, {ci[1]:.0f}]" if attr == "trials" else f" [{ci[0]:.1f}, {ci[1]:.1f}]"
        )
    return f"{text} ({base})"


def _fewest(drawn: dict[str, Point], attr: str) -> str | None:
    """The case with the least ``attr`` among ``drawn``; None in a tie (a tie counts for
    no case: whole-number measures tie often, and the order of the cases must not
    decide)."""
    best = min(getattr(p, attr) for p in drawn.values())
    winners = [c for c, p in drawn.items() if getattr(p, attr) == best]
    return winners[0] if len(winners) == 1 else None


def _share_verdict(k: int, n: int) -> str:
    if n == 0:
        return NOT
    return HOLDS if k / n >= 0.75 else PARTLY if k / n >= 0.4 else NOT


def claim_c_fastest_when_wide(points: list[Point]) -> Claim:
    cases = _by_case(points)
    widths = sorted({p.width for p in points})
    wide = [w for w in widths if w >= WIDE_SHARE * widths[-1]]
    wins, n, rows = 0, 0, []
    for w in wide:
        drawn = {c: cases[c][w] for c in cases if w in cases[c] and cases[c][w].drawn}
        if "C" not in drawn or len(drawn) < 2:
            rows.append(f"{w:g}: C not comparable")
            continue
        n += 1
        best = _fewest(drawn, "trials")
        wins += best == "C"
        rows.append(f"{w:g}: fastest {best or 'none (a tie)'} (" + ", ".join(
            f"{c} {drawn[c].trials:.0f}" for c in sorted(drawn)) + ")")  # fmt: skip
    return Claim(1, "C converges fastest when the road is wide", _share_verdict(wins, n),
                 f"C fastest at {wins} of {n} wide widths (x >= {WIDE_SHARE * widths[-1]:.0f}): "
                 + "; ".join(rows))  # fmt: skip


def claim_b_fails_narrow(points: list[Point]) -> Claim:
    b = _by_case(points).get("B", {})
    narrow = [w for w in (800.0, 900.0) if w in b]
    failed = [w for w in narrow if not b[w].drawn]
    verdict = HOLDS if narrow and len(failed) == len(narrow) else PARTLY if failed else NOT
    ev = "; ".join(f"B at {w:g}: {_fmt(b[w])}" for w in narrow) or "no B points at 800, 900"
    drawn = sorted((w, p.trials) for w, p in b.items() if p.drawn and p.trials is not None)
    if len(drawn) >= 3:
        import numpy as np

        t = np.array([v for _, v in drawn])
        ev += (f"; oscillation of B's trials over widths: mean absolute change between "
               f"neighbouring widths {np.mean(np.abs(np.diff(t))):.0f}, "
               f"mean {t.mean():.0f}")  # fmt: skip
    return Claim(2, "B oscillates and does not converge at 800 and 900 (Sim. 1)", verdict, ev)


def claim_c_fails_800(points: list[Point]) -> Claim:
    c = _by_case(points).get("C", {})
    if 800.0 not in c:
        return Claim(3, "C does not converge at 800 (Sim. 1)", NOT, "no C point at 800")
    p = c[800.0]
    return Claim(3, "C does not converge at 800 (Sim. 1)", HOLDS if not p.drawn else NOT,
                 f"C at 800: {_fmt(p)}")  # fmt: skip


def claim_a_where_others_fail(points: list[Point]) -> Claim:
    cases = _by_case(points)
    drawn = {c: {w for w, p in cases.get(c, {}).items() if p.drawn} for c in PAPER_CASES}
    others = drawn["B"] | drawn["C"]
    only_a = sorted(drawn["A"] - others)
    a_missing = sorted(others - drawn["A"])
    if only_a and not a_missing:
        verdict = HOLDS
    elif only_a:
        verdict = PARTLY
    else:
        verdict = NOT
    narrow = min(p.width for p in points)
    rates = ", ".join(f"{c} {cases[c][narrow].converged}/{cases[c][narrow].runs}"
                      for c in PAPER_CASES if narrow in cases.get(c, {}))  # fmt: skip
    ev = (f"A drawn at {len(drawn['A'])} widths, B at {len(drawn['B'])}, C at {len(drawn['C'])}; "
          f"only A at {[f'{w:g}' for w in only_a] or 'none'}; others but not A at "
          f"{[f'{w:g}' for w in a_missing] or 'none'}; converged at the narrowest road "
          f"({narrow:g}): {rates}")  # fmt: skip
    return Claim(4, "A converges where the others do not", verdict, ev)


def claim_a_fewest_steps(points: list[Point]) -> Claim:
    cases = _by_case(points)
    wins, n, rows = 0, 0, []
    for w in sorted({p.width for p in points}):
        drawn = {c: cases[c][w] for c in cases if w in cases[c] and cases[c][w].drawn}
        if "A" not in drawn or len(drawn) < 2:
            continue
        n += 1
        best = _fewest(drawn, "steps")
        wins += best == "A"
        rows.append(f"{w:g}: {best or 'a tie'}")
    return Claim(5, "A finds the fewest steps", _share_verdict(wins, n),
                 f"A has the fewest steps at {wins} of {n} widths where A and another case "
                 f"are drawn (fewest per width: {', '.join(rows) or 'none'})")  # fmt: skip


def check_claims(sim1: list[Point] | None, sim2: list[Point] | None) -> list[Claim]:
    """Claims 1, 4, 5 over both simulations' points; 2 and 3 on Simulation 1."""
    both = [p for pts in (sim1, sim2) if pts for p in pts]
    claims = []
    for fn in (claim_c_fastest_when_wide, claim_b_fails_narrow, claim_c_fails_800,
               claim_a_where_others_fail, claim_a_fewest_steps):  # fmt: skip
        if fn in (claim_b_fails_narrow, claim_c_fails_800):
            if sim1:
                claims.append(fn(sim1))
            continue
        parts = []
        verdicts = []
        for name, pts in (("Sim. 1", sim1), ("Sim. 2", sim2)):
            if pts:
                c = fn(pts)
                parts.append(f"{name}: {c.verdict}; {c.evidence}")
                verdicts.append(c.verdict)
        if not both:
            continue
        verdict = (HOLDS if all(v == HOLDS for v in verdicts) else
                   NOT if all(v == NOT for v in verdicts) else PARTLY)  # fmt: skip
        claims.append(Claim(fn(both).number, fn(both).text, verdict, " || ".join(parts)))
    return sorted(claims, key=lambda c: c.number)
