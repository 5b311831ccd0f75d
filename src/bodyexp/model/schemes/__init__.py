"""Communication schemes: cases A, B, C and any other, each one module (see
:mod:`.base` for what a scheme declares and :mod:`.registry` for adding one)."""

from .base import HEARERS, MESSAGES, Scheme
from .registry import NAMES, SCHEMES, scheme

__all__ = ["HEARERS", "MESSAGES", "NAMES", "SCHEMES", "Scheme", "scheme"]
