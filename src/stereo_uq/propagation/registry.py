"""The method registry: one row per method of the pipeline, read by every stage, figure, table, script
and the command line (no other module lists method names or labels).

Each :class:`MethodInfo` gives a method's name, its labels (tables and captions; figure legends; narrow
table columns; the chapter's LaTeX macro), its representation (``cartesian``: a Gaussian of (X, Y, Z);
``inverse_depth``: of (X/Z, Y/Z, 1/Z)), whether it is a sigma-point method (it fails where a sigma point
has d <= 0), its place in the cost order that ``triangulate_with_uncertainty(method="auto")`` walks
(cheapest first; None for a method auto never picks), and its figure style (Okabe & Ito 2008 colours,
with line styles and markers that differ in greyscale too). ``monte_carlo`` is the reference, not a
propagator: it has labels and a style, and no cost rank.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["MethodInfo", "REGISTRY", "REFERENCE", "METHODS", "COST_ORDER", "SIGMA_POINT_METHODS", "method_info"]


@dataclass(frozen=True)
class MethodInfo:
    """One method of the registry (see the module docstring)."""

    name: str
    label: str
    legend: str
    abbrev: str
    macro: str
    representation: str
    sigma_points: bool
    cost_rank: int | None
    colour: str
    linestyle: object
    marker: str


REGISTRY: dict[str, MethodInfo] = {m.name: m for m in (
    MethodInfo("linearised", "Linearisation (EKF)", "linearised (EKF)", "Lin.", "Lin", "cartesian", False, 0,
               "#D55E00", "-", "o"),
    MethodInfo("unscented", "Unscented (UKF)", "unscented (UKF)", "UT", "UT", "cartesian", True, 1,
               "#0072B2", "--", "s"),
    MethodInfo("second_order", "Second-order Taylor", "2nd-order Taylor", "2nd", "SecondOrder", "cartesian",
               False, 3, "#009E73", "-.", "^"),
    MethodInfo("cubature", "Cubature (CKF)", "cubature (CKF)", "CKF", "Cubature", "cartesian", True, 2,
               "#CC79A7", ":", "D"),
    MethodInfo("gauss_hermite", "Gauss-Hermite", "Gauss-Hermite", "GH", "GaussHermite", "cartesian", True, 4,
               "#E69F00", (0, (5, 1, 1, 1)), "v"),
    MethodInfo("inverse_depth", "Inverse depth (linearised)", "inverse depth", "Inv.", "InverseDepth",
               "inverse_depth", False, None, "#56B4E9", (0, (1, 1)), "P"),
)}
#: The Monte Carlo reference, labelled and styled like a method (real-data tables and figures).
REFERENCE = MethodInfo("monte_carlo", "Monte Carlo", "Monte Carlo", "MC", "MonteCarlo", "cartesian", False, None,
                       "0.2", "-", "x")

#: The pipeline's methods, in the registry's order.
METHODS: tuple[str, ...] = tuple(REGISTRY)
#: The Cartesian propagators, cheapest first: the order in which ``method="auto"`` tries them.
COST_ORDER: tuple[str, ...] = tuple(m.name for m in sorted((m for m in REGISTRY.values() if m.cost_rank is not None),
                                                           key=lambda m: m.cost_rank))
#: The methods that evaluate the triangulation at sigma points (undefined where one has d <= 0).
SIGMA_POINT_METHODS: tuple[str, ...] = tuple(m.name for m in REGISTRY.values() if m.sigma_points)


def method_info(name: str) -> MethodInfo:
    """The registry row of ``name`` (a method of :data:`METHODS` or ``monte_carlo``); ValueError naming it."""
    if name == REFERENCE.name:
        return REFERENCE
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; known: {sorted(REGISTRY)}") from None
