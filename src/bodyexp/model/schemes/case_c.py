"""Case C: no communication."""

from .base import Scheme

SCHEME = Scheme(
    name="C",
    title="no communication",
    message="none",
    speech=False,
    source="case C: without communication",
    colour="tab:green",
    marker="^",
)
