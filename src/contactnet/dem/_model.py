"""The contact model of Supplement section 1 and its parameters (Fig. S1)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ValidationError

__all__ = ["ContactModel", "damping_for_restitution"]

#: Particle density that gives a sphere of diameter d_p the mass m_p (d_p = m_p = 1).
DENSITY = 6.0 / math.pi


@dataclass(frozen=True)
class ContactModel:
    """Linear spring-dashpot normal force, tangential spring with history, Coulomb slider.

    Units: d_p = m_p = g = 1 (length d_p, mass m_p of a sphere of diameter
    d_p, time sqrt(d_p/g)). Defaults are the paper's Fig. S1.

    Parameters
    ----------
    kn : float
        Normal stiffness k_n (m_p g / d_p). Default 1.336e5.
    kt : float, optional
        Tangential stiffness k_t; default 2/7 k_n.
    gamma_n : float
        Normal damping gamma_n (sqrt(g/d_p)); the dashpot force is
        ``gamma_n m_eff v_n`` (eq. S5). Default 87.82.
    gamma_t : float, optional
        Tangential damping gamma_t; default gamma_n / 2.
    mu : float
        Coulomb friction coefficient. Default 0.5.

    Notes
    -----
    The overlap obeys ``delta'' + gamma_n delta' + (k_n/m_eff) delta = 0`` during
    a collision, so the contact lasts ``t_c = pi / sqrt(k_n/m_eff - gamma_n^2/4)``
    (eq. S8 with ``m_eff = m/2`` for two equal spheres of mass m) and the normal
    restitution coefficient is ``e = exp(-gamma_n t_c / 2)``. With the paper's
    numbers that is 0.765 for two spheres of mass m_p and 0.684 for a sphere of
    mass m_p against a wall particle (infinite mass); the paper's "0.7" lies
    between. :func:`damping_for_restitution` gives the gamma_n for an exact e.
    """

    kn: float = 1.336e5
    kt: float | None = None
    gamma_n: float = 87.82
    gamma_t: float | None = None
    mu: float = 0.5
    _kt: float = field(init=False, repr=False)
    _gt: float = field(init=False, repr=False)

    def __post_init__(self):
        for name in ("kn", "gamma_n", "mu"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val >= 0) or (name == "kn" and val == 0):
                raise ValidationError(
                    f"The '{name}' parameter of ContactModel must be a finite number >= 0 (> 0 for kn). Got {val!r} instead.",
                    problem=name,
                )
        object.__setattr__(self, "_kt", 2.0 / 7.0 * self.kn if self.kt is None else float(self.kt))
        object.__setattr__(
            self, "_gt", 0.5 * self.gamma_n if self.gamma_t is None else float(self.gamma_t)
        )
        if self._kt <= 0:
            raise ValidationError(
                f"The 'kt' parameter of ContactModel must be > 0. Got {self.kt!r} instead.",
                problem="kt",
            )

    @property
    def k_t(self) -> float:
        """Tangential stiffness actually used (2/7 k_n unless given)."""
        return self._kt

    @property
    def g_t(self) -> float:
        """Tangential damping actually used (gamma_n/2 unless given)."""
        return self._gt

    def collision_time(self, m: float = 1.0) -> float:
        """Contact duration of two equal spheres of mass ``m`` (eq. S8).

        ``t_coll = pi (2 k_n/m - gamma_n^2/4)^(-1/2)``; for a grain against a
        wall particle (infinite mass) pass ``m = 2 m_grain``.
        """
        w2 = 2.0 * self.kn / m - 0.25 * self.gamma_n**2
        if w2 <= 0:
            raise ValidationError(
                f"The normal dashpot is over-damped for m = {m}: no bounce, no collision time.",
                problem="gamma_n",
            )
        return math.pi / math.sqrt(w2)

    def restitution(self, m: float = 1.0) -> float:
        """Normal restitution coefficient of two equal spheres of mass ``m``: exp(-gamma_n t_coll/2)."""
        return math.exp(-0.5 * self.gamma_n * self.collision_time(m))

    def time_step(self, m: float = 1.0) -> float:
        """The paper's time step, t_coll / 50 (units sqrt(d_p/g))."""
        return self.collision_time(m) / 50.0


def damping_for_restitution(e: float, kn: float = 1.336e5, m: float = 1.0) -> float:
    """Normal damping gamma_n giving restitution ``e`` for two equal spheres of mass ``m``.

    Solves ``e = exp(-gamma_n t_c/2)`` with ``t_c = pi (2 k_n/m - gamma_n^2/4)^(-1/2)``:
    ``gamma_n = 2 a sqrt(2 k_n/m) / sqrt(1 + a^2)`` with ``a = -ln(e)/pi``.
    """
    if not 0 < e <= 1:
        raise ValidationError(
            f"The 'e' parameter of damping_for_restitution must be in (0, 1]. Got {e!r} instead.",
            problem="e",
        )
    a = -math.log(e) / math.pi
    return 2.0 * a * math.sqrt(2.0 * kn / m) / math.sqrt(1.0 + a * a)
