"""The communication schemes there are: each a module of this package with a ``SCHEME``.

A new scheme is a module beside these and its name in :data:`REGISTERED`; its name is
then a value of ``case.name`` everywhere a case is taken (run, sweeps, the results
database, the env, figures). The order is the order of the cases in tables and figures.
"""

from __future__ import annotations

import importlib

from .base import Scheme

REGISTERED = ("case_a", "case_b", "case_c", "case_d", "case_e", "case_f")

SCHEMES: tuple[Scheme, ...] = tuple(
    importlib.import_module(f"{__package__}.{m}").SCHEME for m in REGISTERED
)
_BY_NAME = {s.name: s for s in SCHEMES}
if len(_BY_NAME) != len(SCHEMES):
    raise ImportError("two registered communication schemes have one name")
#: The names of the schemes, the learning cases.
NAMES: tuple[str, ...] = tuple(_BY_NAME)
#: The cases the paper compares (requests, own moves broadcast, no communication): the
#: default of every sweep and study of the paper's kind, and the cases its claims name.
PAPER_CASES: tuple[str, ...] = ("A", "B", "C")


def scheme(name: str) -> Scheme:
    """The scheme of case ``name`` (KeyError for a name that is not a scheme's)."""
    return _BY_NAME[name]
