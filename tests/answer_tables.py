"""The tables of docs/answer.md, made from the stored confirmation files: the test
compares the page with them, and ``python tests/answer_tables.py`` prints them."""

from __future__ import annotations

import csv
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: Each learners table of the page: its marker and which hypotheses of which study.
LEARNERS = {
    "learners-temperature two robots": ("learners-temperature", lambda h: "robots" not in h),
    "three robots": (None, lambda h: "3 robots" in h and "heard" not in h),
    "hearing": ("hearing", lambda h: True),
    "four robots": ("four-robots-temperature", lambda h: True),
}
VERDICT_READINGS = ("defaults", "both (the paper's acceptance rule)")


def _p(v: float) -> str:
    return f"{v:.2g}" if v < 0.001 else f"{v:.3f}"


def confirmation_rows(study: str) -> list[dict[str, str]]:
    (path,) = (DOCS / study if study != "three-robots-study" else DOCS / "three-robots").glob(
        "*-confirm-confirmation.csv")  # fmt: skip
    with path.open(encoding="utf-8") as f:
        return [{**r, "study": study} for r in csv.DictReader(f)]


def verdict_word(r: dict[str, str]) -> str:
    if r["confirmed"] != "True":
        return "not confirmed"
    return "**confirmed**" if r["robust"] == "True" else "**confirmed**, *weak*"


def learners_table(marker: str) -> list[str]:
    study, keep = LEARNERS[marker]
    studies = [study] if study else ["learners-temperature", "three-robots-study"]
    out = ["| hypothesis | block | runs solving: case, other | difference [95%] | Holm p | "
           "again | verdict |", "|---|---|---|---|---:|---:|---|"]  # fmt: skip
    for s in studies:
        for r in confirmation_rows(s):
            if not keep(r["hypothesis"]):
                continue
            e, lo, hi = (float(r[k]) for k in ("effect", "low", "high"))
            out.append(f"| {r['hypothesis']} | {r['seeds']} | {r['detail_k']} of {r['detail_n']}, "
                       f"{r['detail_k_against']} of {r['detail_n_against']} | "
                       f"{e:+.2f} [{lo:+.2f}, {hi:+.2f}] | {_p(float(r['p_holm']))} | "
                       f"{float(r['again']):.2f} | {verdict_word(r)} |")  # fmt: skip
    return out


def verdict_table() -> list[str]:
    rows = json.loads((DOCS / "verdict" / "verdict-confirm.json").read_text())
    cell = {(r["reading"], r["need"], r["statement"]): r for r in rows if r["set"] == "worded"}
    judged = {(r["detail_statement"], r["detail_reading"]): r
              for r in confirmation_rows("verdict")}  # fmt: skip
    names = list(dict.fromkeys(r["statement"] for r in rows if r["set"] == "worded"))
    out = ["| statement | defaults, 3 of 4 | defaults, 4 of 4 (literal) | both, 3 of 4 | "
           "stated: defaults; both |", "|---|---|---|---|---|"]  # fmt: skip
    for n in names:
        parts = []
        for reading, need in (("defaults", 3), ("defaults", 4), (VERDICT_READINGS[1], 3)):
            r = cell[(reading, need, n)]
            word = f" **{r['verdict']}**" if r["verdict"] else ""
            parts.append(f"{r['probability']:.2f} [{r['lo']:.2f}, {r['hi']:.2f}]{word}")
        stated = []
        for reading in VERDICT_READINGS:
            h = judged.get((n, reading))
            stated.append("–" if h is None else
                          f"{h['detail_expect']}: {verdict_word(h)}")  # fmt: skip
        out.append(f"| {n} | " + " | ".join(parts) + " | " + "; ".join(stated) + " |")
    return out


def tables() -> dict[str, list[str]]:
    return {"verdict": verdict_table(), **{m: learners_table(m) for m in LEARNERS}}


if __name__ == "__main__":
    for marker, lines in tables().items():
        print(f"<!-- table: {marker} -->")
        print("\n".join(lines))
        print()
