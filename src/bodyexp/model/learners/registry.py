"""The learners there are: each a module of this package with a ``LEARNER``.

A new learner is a module beside these (what it does), its declaration in
:mod:`bodyexp.model.registered` (its name, module, extra, capabilities and settings
section) and that declaration's line of :data:`bodyexp.model.registered.DECLARED`; its
name is then a value of ``learning.learner``. A baseline that does not learn, as ORCA, is
chosen by the case its declaration names (``case.name = "ORCA"``), the way it is stored
and drawn beside the cases. A learner's module is imported when a run needs it (its
dependencies may be an extra's).
"""

from __future__ import annotations

import importlib

from ..errors import SettingsError
from ..registered import BASELINES, EXTRAS, NAMES
from ..registered import LEARNERS as REGISTERED
from .base import Learner

__all__ = ["BASELINES", "EXTRAS", "NAMES", "REGISTERED", "learner", "learner_of"]


def learner(name: str) -> Learner:
    """The learner called ``name`` (KeyError for another name; SettingsError naming the
    install command when its extra is missing)."""
    try:
        found = importlib.import_module(f"{__package__}.{REGISTERED[name]}").LEARNER
    except ImportError as e:
        if name not in EXTRAS:
            raise
        raise SettingsError(f"the learner {name!r} needs the extra: pip install "
                            f"'bodyexp[{EXTRAS[name]}]' ({e})") from None  # fmt: skip
    if found.name != name or found.declared.module != REGISTERED[name]:
        raise ImportError(
            f"learner module {REGISTERED[name]} declares {found.name!r} (module "
            f"{found.declared.module!r}), registered as {name!r}"
        )
    return found


def learner_of(case: str, name: str) -> Learner:
    """The learner of a run of case ``case`` with ``learning.learner = name``."""
    return learner(BASELINES.get(case, name))
