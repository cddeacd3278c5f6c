"""Coefficients of the paper's shape equations (appendix of Farutin, Biben & Misbah).

The a_i and c_i are affine in the mean tension ``Z0`` and the scaled bending rigidity
``kappa_bar`` (κ̄ = ε/Ca): ``a_i = a_i_z Z0 + a_i_k κ̄``; the b_i and d_i depend on λ only.
The appendix prints the last coefficient of F4 as "d4"; it is the ``d5`` of F4
(docs/conventions.md §9.3) and is called ``d5`` here.

A :class:`CoefficientSet` holds all of them as plain numbers at one λ, so the reduced model can be
run with the appendix's values (:meth:`CoefficientSet.paper`) or with a set extracted elsewhere.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ._checks import check_lam

__all__ = [
    "AFFINE_NAMES",
    "PLAIN_NAMES",
    "ALL_NAMES",
    "CoefficientSet",
    "paper_parts",
    "a1",
    "a2",
    "a3",
    "a4",
    "b1",
    "b2",
    "b3",
    "b4",
    "b5",
    "b6",
    "c1",
    "c2",
    "c3",
    "c4",
    "d1",
    "d2",
    "d3",
    "d5",
]

AFFINE_NAMES = ("a1", "a2", "a3", "a4", "c1", "c2", "c3", "c4")
PLAIN_NAMES = ("b1", "b2", "b3", "b4", "b5", "b6", "d1", "d2", "d3", "d5")
ALL_NAMES = AFFINE_NAMES + PLAIN_NAMES


def paper_parts(lam: float) -> dict:
    """The appendix's coefficients at viscosity contrast ``lam``.

    Returns
    -------
    dict
        ``name -> (z0_part, kappa_part)`` for the affine a_i, c_i and ``name -> value`` for the
        b_i, d_i.
    """
    l = check_lam(lam)
    p = 23.0 * l + 32.0
    q = 19.0 * l + 20.0
    r = 2.0 * l + 5.0
    out = {
        "a1": (-24.0 / p, -144.0 / p),
        "a2": (24.0 * (49 * l + 136) / p**2, 24.0 * (432 * l + 1008) / p**2),
        "a3": (
            -8.0 / 175 * (2479595 * l**3 + 6703156 * l**2 + 18601472 * l + 16622592) / (p**3 * q),
            -8.0 / 175 * (78181390 * l**3 + 390845256 * l**2 + 713624832 * l + 429094912)
            / (p**3 * q),
        ),
        "a4": (
            4.0 * (18335 * l**2 + 57376 * l + 44224) / (q * p**2),
            4.0 * (318896 * l**2 + 1026064 * l + 809600) / (q * p**2),
        ),
        "c1": (-40.0 / q, -800.0 / q),
        "c2": (16.0 / 3 * (92 - 3 * l) / (q * p), 16.0 / 3 * (1822 * l + 3112) / (q * p)),
        "c3": (
            -4.0 / 63 * (2552583 * l**3 + 1777744 * l**2 - 913584 * l + 315392) / (p**2 * q**2),
            -16.0 / 63 * (32203871 * l**3 + 118114286 * l**2 + 154157080 * l + 69803008)
            / (p**2 * q**2),
        ),
        "c4": (
            2.0 * (21383 * l**2 + 63844 * l + 44928) / (p * q**2),
            2.0 * 48 * (13411 * l**2 + 35444 * l + 23040) / (p * q**2),
        ),
        "b1": 120.0 / p,
        "b2": 2400.0 * (l - 2) / p**2,
        "b3": (78420885 * l**4 + 815632786 * l**3 + 2193572112 * l**2 + 1954954752 * l + 481607680)
        / (70.0 * r * q * p**3),
        "b4": -(490295475 * l**4 + 3878418742 * l**3 + 9801602064 * l**2 + 9403966464 * l
                + 2954997760) / (630.0 * r * q * p**3),
        "b5": (136559745 * l**4 + 385825454 * l**3 + 141580368 * l**2 - 26564352 * l + 98232320)
        / (315.0 * r * q * p**3),
        "b6": -40.0 * (241 * l + 344) / p**2,
        "d1": 20.0 / 3 * (1047 * l + 1072) / (p * q),
        "d2": 10.0 * (257 * l - 32) / (p * q),
        "d3": (-125055 * l**3 + 594716 * l**2 + 1107168 * l + 392320) / (6.0 * r * p * q**2),
        "d5": (41587815 * l**4 + 95846332 * l**3 - 88522016 * l**2 - 295841536 * l - 152842240)
        / (42.0 * r * p**2 * q**2),
    }
    return out


def _affine(name):
    def f(lam, kappa_bar, z0):
        z, k = paper_parts(lam)[name]
        return z * float(z0) + k * float(kappa_bar)

    f.__name__ = name
    f.__doc__ = (f"Appendix coefficient {name}(lam, kappa_bar, z0) = "
                 f"{name}_z*Z0 + {name}_k*kappa_bar.")
    return f


def _plain(name):
    def f(lam, kappa_bar=0.0, z0=0.0):
        return paper_parts(lam)[name]

    f.__name__ = name
    f.__doc__ = f"Appendix coefficient {name}(lam); independent of kappa_bar and z0."
    return f


a1, a2, a3, a4 = (_affine(n) for n in ("a1", "a2", "a3", "a4"))
c1, c2, c3, c4 = (_affine(n) for n in ("c1", "c2", "c3", "c4"))
b1, b2, b3, b4, b5, b6 = (_plain(n) for n in ("b1", "b2", "b3", "b4", "b5", "b6"))
d1, d2, d3, d5 = (_plain(n) for n in ("d1", "d2", "d3", "d5"))


@dataclass(frozen=True)
class CoefficientSet:
    """All coefficients of F2 and F4 at one viscosity contrast, as plain numbers.

    Attributes
    ----------
    lam : float
        Viscosity contrast the set belongs to (informational; the model uses the numbers).
    z0_parts, kappa_parts : tuple of 8 floats
        Parts of ``a1, a2, a3, a4, c1, c2, c3, c4`` (order :data:`AFFINE_NAMES`) multiplying
        ``Z0`` and ``kappa_bar``.
    plain : tuple of 10 floats
        ``b1..b6, d1, d2, d3, d5`` (order :data:`PLAIN_NAMES`).
    source : str
        Where the numbers come from ("paper appendix", "full solver", ...).
    """

    lam: float
    z0_parts: tuple
    kappa_parts: tuple
    plain: tuple
    source: str = "paper appendix"

    def __post_init__(self):
        for name, n in (("z0_parts", 8), ("kappa_parts", 8), ("plain", 10)):
            v = tuple(float(x) for x in getattr(self, name))
            if len(v) != n:
                raise ValueError(f"{name} must hold {n} numbers, got {len(v)}")
            if not all(math.isfinite(x) for x in v):
                raise ValueError(f"{name} holds non-finite values: {v}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "lam", check_lam(self.lam))

    @classmethod
    def paper(cls, lam: float) -> CoefficientSet:
        """The appendix's coefficient set at viscosity contrast ``lam``."""
        parts = paper_parts(lam)
        return cls(
            lam=lam,
            z0_parts=tuple(parts[n][0] for n in AFFINE_NAMES),
            kappa_parts=tuple(parts[n][1] for n in AFFINE_NAMES),
            plain=tuple(parts[n] for n in PLAIN_NAMES),
            source="paper appendix",
        )

    @classmethod
    def from_dict(cls, lam: float, values: dict, source: str = "custom") -> CoefficientSet:
        """Build a set from ``{name: (z0_part, kappa_part)}`` / ``{name: value}`` at ``lam``."""
        missing = [n for n in ALL_NAMES if n not in values]
        if missing:
            raise ValueError(f"missing coefficients: {missing}")
        return cls(
            lam=lam,
            z0_parts=tuple(values[n][0] for n in AFFINE_NAMES),
            kappa_parts=tuple(values[n][1] for n in AFFINE_NAMES),
            plain=tuple(values[n] for n in PLAIN_NAMES),
            source=source,
        )

    def to_dict(self) -> dict:
        """JSON-serialisable form (names as in the appendix, d5 for the printed "d4")."""
        out = {n: {"z0_part": z, "kappa_part": k}
               for n, z, k in zip(AFFINE_NAMES, self.z0_parts, self.kappa_parts, strict=True)}
        out.update({n: v for n, v in zip(PLAIN_NAMES, self.plain, strict=True)})
        return {"lam": self.lam, "source": self.source, "coefficients": out}

    def value(self, name: str, kappa_bar: float = 0.0, z0: float = 0.0) -> float:
        """One coefficient evaluated at ``(kappa_bar, z0)``."""
        if name in AFFINE_NAMES:
            i = AFFINE_NAMES.index(name)
            return self.z0_parts[i] * z0 + self.kappa_parts[i] * kappa_bar
        if name in PLAIN_NAMES:
            return self.plain[PLAIN_NAMES.index(name)]
        raise ValueError(f"unknown coefficient {name!r}; known: {ALL_NAMES}")

    def kernel_arrays(self, kappa_bar: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arrays for the RHS kernel: affine parts at Z0 = 0, their Z0-slopes, plain values."""
        base = np.asarray(self.kappa_parts) * float(kappa_bar)
        return base, np.asarray(self.z0_parts, dtype=float), np.asarray(self.plain, dtype=float)

    def asdict(self) -> dict:
        """Field dictionary (dataclasses.asdict)."""
        return asdict(self)
