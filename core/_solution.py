"""One record of a solution from μ over one period: what every result that holds one keeps.

A shot (:class:`core._shoot.Shot`), a catalogued root (:class:`core._catalog.Solution`), a
point of a continuation (:class:`core._continuation.ContinuationPoint`), the end of a lift
(:class:`core._continuation.LiftEnd`), a solution at a start on the fiber
(:class:`core._optimum.FiberPoint`) and the catalog's n ≥ 4 roots
(:class:`core._catalog_nd.SolutionND`) each hold one :class:`PeriodicSolution` and only what
is theirs besides (a fiber coordinate, a bracket level, the end state …), so E, r, the
velocity mismatch, σ_min and the class are read one way (``record.solution.E``).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ._errors import STATUS_OK, failure_reason

if TYPE_CHECKING:
    from ._homotopy import HomotopyClass

FloatArray = NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class PeriodicSolution:
    """The solution of eq. (10)/(11) over one period from θ(t₀) with θ̇(t₀) = J⁺ẋ(t₀) − Zμ (eq. 17).

    It is a periodic solution (θ(t₁) = θ(t₀), eq. 20) when E is below the tolerance it was
    solved to; a shot from an arbitrary μ is recorded the same way, E saying how far it is.
    """

    mu: FloatArray
    """The null-space parameter μ of eq. (17), shape (n−2,) (shape (1,) for 3 links)."""
    theta0: FloatArray
    """The start θ(t₀), shape (n,)."""
    E: float
    """E = Σᵢ |θᵢ(t₁) − θᵢ(t₀)| (section 4)."""
    r: float
    """Cost r = ∫p dt (eq. 1)."""
    velocity_mismatch: float
    """‖θ̇(t₁) − θ̇(t₀)‖ (the paper closes θ only, so this is not zero in general)."""
    min_singular_value: float
    """Smallest σ_min(J) met along the period."""
    homotopy_class: HomotopyClass | None = None
    """Its homotopy class (:func:`core._homotopy.homotopy_class`), whose ``value`` is None with the ``reason``
    where the class is undefined; None if the class was not computed."""
    status: int = STATUS_OK
    """Integrator status of the period (0 = success; see :mod:`core._errors`)."""

    @property
    def ok(self) -> bool:
        """Whether the integration succeeded."""
        return self.status == STATUS_OK

    @property
    def reason(self) -> str | None:
        """Why the integration failed, ``None`` if it did not."""
        return failure_reason(self.status)
