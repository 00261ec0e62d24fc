"""sin and cos as polynomials, so that they vectorise (backend-neutral: array-API calls only).

XLA's CPU backend lowers float64 ``sin``/``cos`` to one scalar libm call per element: a Kerr
beam trace in Carter's Mino form spent 39 % of its time in ``__sincos_fma``/``__cos_fma``/
``__sin_fma`` (perf, bench_kerr 256x256 on one core), more than in all the RK arithmetic. Here
they are Cody-Waite argument reduction plus Taylor polynomials, element-wise multiply-adds that
XLA fuses and runs as SIMD loops (on a GPU they are as fast as the built-ins).

Reduction (Cody & Waite 1980, *Software Manual for the Elementary Functions*, ch. 8; Muller,
*Elementary Functions*, 3rd ed. 2016, sect. 11.2): k = round(x / (pi/2)), r = x - k pi/2 with
pi/2 = C1 + C2 + C3 split so that k C1 and k C2 are exact for |k| < 2^20; then |r| <= pi/4 and
sin x, cos x are +-sin r or +-cos r by the quadrant k mod 4. The Taylor series are cut after
r^17 / 17! (sin) and r^18 / 18! (cos): the first term left out is below 1e-19 at |r| = pi/4,
so the error is the rounding of the Horner sums, within 2 ulp of the correctly rounded value
for |x| < 1e5 (tested against numpy on 1e6 points, tests/unit/test_sincos.py). Beyond
|x| ~ 1.6e6 (k >= 2^20) the reduction loses digits: the callers' angles (a ray's polar angle,
which grows by about pi per pass over a pole) stay far below that.
"""

from __future__ import annotations

import math
from fractions import Fraction

from ._array import namespace

# pi to 50 digits (enough for the three-part split below)
_PI = Fraction("3.14159265358979323846264338327950288419716939937510")


def _split_half_pi():
    """pi/2 = C1 + C2 + C3: C1 and C2 with 32 significant bits (k C1, k C2 exact for
    |k| < 2^20), C3 the rounded rest."""
    rest = _PI / 2
    parts = []
    for _ in range(2):
        exponent = rest.numerator.bit_length() - rest.denominator.bit_length()
        quantum = Fraction(2) ** (exponent - 31)
        part = Fraction(round(rest / quantum)) * quantum
        parts.append(float(part))
        rest -= part
    parts.append(float(rest))
    return tuple(parts)


_C1, _C2, _C3 = _split_half_pi()
_TWO_OVER_PI = float(2 / _PI)


# Taylor coefficients (-1)^j / (2j+1)! for sin (j = 1..8) and (-1)^j / (2j)! for cos (j = 2..9)
_SIN = tuple((-1) ** j / math.factorial(2 * j + 1) for j in range(1, 9))
_COS = tuple((-1) ** j / math.factorial(2 * j) for j in range(2, 10))


def _horner(coefficients, z):
    acc = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        acc = c + z * acc
    return acc


def sincos(x):
    """(sin x, cos x) of a float64 array x (radians), element-wise, for |x| < 1e5 to within
    2 ulp (see the module docstring); same shape and namespace as x."""
    xp = namespace(x)
    k = xp.round(x * _TWO_OVER_PI)
    r = ((x - k * _C1) - k * _C2) - k * _C3
    z = r * r
    sin_r = r + r * z * _horner(_SIN, z)
    cos_r = (1.0 - 0.5 * z) + z * z * _horner(_COS, z)
    quadrant = k - 4.0 * xp.floor(0.25 * k)  # k mod 4, in {0, 1, 2, 3}
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    sin_x = xp.where(odd, cos_r, sin_r)
    cos_x = xp.where(odd, sin_r, cos_r)
    sin_x = xp.where(quadrant >= 2.0, -sin_x, sin_x)
    cos_x = xp.where((quadrant == 1.0) | (quadrant == 2.0), -cos_x, cos_x)
    return sin_x, cos_x
