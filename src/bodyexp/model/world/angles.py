"""Cosine and sine of exact angles in degrees, correctly rounded: exactly 0, 1 and 1/2
where the true value is, and cos 45 = sin 45, so that mirror-image directions are
mirror images in floating point too."""

from __future__ import annotations

from decimal import Decimal, localcontext
from fractions import Fraction

_PI = Decimal("3.14159265358979323846264338327950288419716939937510582097494")


def cos_sin(degrees: Fraction) -> tuple[Decimal, Decimal]:
    """cos and sin of an exact angle in degrees, to about 45 significant digits (exact
    at multiples of 90)."""
    if (degrees / 90).denominator == 1:
        c, s = OCTANTS[int(degrees / 45) % 8]
        return Decimal(c), Decimal(s)
    with localcontext() as ctx:
        ctx.prec = 50
        deg = degrees % 360
        if deg > 180:
            deg -= 360
        x = Decimal(deg.numerator) / Decimal(deg.denominator) * _PI / 180
        c, s, term, k = Decimal(0), Decimal(0), Decimal(1), 0
        while True:  # Taylor series of exp(ix): term k is (ix)^k / k!
            part = term if k % 4 < 2 else -term
            if k % 2 == 0:
                c += part
            else:
                s += part
            k += 1
            term = term * x / k
            if abs(term) < Decimal("1e-48"):
                return c, s


#: The eight directions at multiples of 45 degrees, with components in {-1, 0, 1}.
OCTANTS = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))


def cos_sin_float(degrees: float) -> tuple[float, float]:
    """cos and sin of ``degrees`` (a float, taken as its exact value), correctly rounded."""
    c, s = cos_sin(Fraction(degrees))
    return float(c), float(s)
