"""The numbers of docs/answer.md and the README's results are the stored confirmations':
every table cell by cell, every effect with its interval, every replication probability,
every "again"; a number of the exploration only where the sentence says so."""

from __future__ import annotations

import json
import re

import pytest

from answer_tables import DOCS, ROOT, confirmation_rows, tables

STUDIES = ("learners-temperature", "hearing", "four-robots-temperature", "three-robots-study")
SIGNED = re.compile(r"([+-]\d\.\d\d) \[([+-]\d\.\d\d), ([+-]\d\.\d\d)\]")
PLAIN = re.compile(r"(?<![+\-\d.])(\d\.\d\d) \[(\d\.\d\d), (\d\.\d\d)\]")


def _answer() -> str:
    return (DOCS / "answer.md").read_text()


def _results() -> str:
    text = (ROOT / "README.md").read_text()
    return text.split("<!-- results:", 1)[1].split("<!-- /results -->", 1)[0]


def _rows():
    return [r for s in STUDIES for r in confirmation_rows(s)]


@pytest.mark.parametrize("marker", list(tables()))
def test_each_table_of_the_answer_is_the_stored_confirmation(marker):
    lines = _answer().split(f"<!-- table: {marker} -->\n", 1)[1].split("\n\n", 1)[0]
    assert lines.strip().splitlines() == tables()[marker]


def test_every_effect_quoted_is_a_confirmed_hypothesis_of_a_stored_confirmation():
    stored = {}
    for r in _rows():
        e, lo, hi = (float(r[k]) for k in ("effect", "low", "high"))
        stored[(f"{e:+.2f}", f"{lo:+.2f}", f"{hi:+.2f}")] = r
    found = 0
    for text in (_answer(), _results()):
        for m in SIGNED.finditer(text):
            assert m.groups() in stored, m.group(0)
            found += 1
    assert found >= 8


def test_every_probability_quoted_is_the_verdicts_on_the_seeds_the_sentence_names():
    def triples(name):
        rows = json.loads((DOCS / "verdict" / f"{name}.json").read_text())
        return {(f"{r['probability']:.2f}", f"{r['lo']:.2f}", f"{r['hi']:.2f}") for r in rows}

    confirm, explore = triples("verdict-confirm"), triples("verdict")
    found = 0
    for text in (_answer(), _results()):
        for m in PLAIN.finditer(text):
            before = text[max(0, m.start() - 90) : m.start()]
            where = explore if "exploration" in before else confirm
            assert m.groups() in where, m.group(0)
            found += 1
    assert found >= 10


def test_every_again_quoted_is_a_stored_one():
    rows = [*_rows(), *confirmation_rows("verdict")]
    stored = {f"{float(r['again']):.2f}" for r in rows if r["again"]}
    quoted = re.findall(r"again (\d\.\d\d)(?: and (\d\.\d\d))?", _answer())
    assert quoted
    for pair in quoted:
        for v in filter(None, pair):
            assert v in stored, v


def test_the_pooled_three_robot_count_is_the_sum_of_the_three_blocks():
    hyps = [r for r in _rows() if r["hypothesis"].startswith("A > C: straightway 1200, 3 robots")
            and ("T = 0.2" in r["hypothesis"] or "10,000 trials" in r["hypothesis"]
                 or "within 1000 mm" in r["hypothesis"])]  # fmt: skip
    assert len(hyps) == 3
    k = sum(int(r["detail_k"]) for r in hyps)
    n = sum(int(r["detail_n"]) for r in hyps)
    kc = sum(int(r["detail_k_against"]) for r in hyps)
    assert f"{k} of {n} runs against C's {kc} of {n}" in _answer()
