"""The method registry: one row per method of the pipeline, read by every stage, figure, table, script
and the command line (no other module lists method names or labels).

Each :class:`MethodInfo` gives a method's name, its labels (tables and captions; running text; figure legends; narrow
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
    prose: str
    legend: str
    abbrev: str
    macro: str
    representation: str
    sigma_points: bool
    cost_rank: int | None
    colour: str
    linestyle: object
    marker: str
    #: whether the config's ``methods.<name>`` section holds the method's parameters (the UT's alpha, beta, kappa;
    #: Gauss-Hermite's order), which the workflow passes to it
    configurable: bool = False


_M = MethodInfo
REGISTRY: dict[str, MethodInfo] = {m.name: m for m in (
    _M("linearised", label="Linearisation (EKF)", prose="linearisation", legend="linearised (EKF)", abbrev="Lin.",
       macro="Lin", representation="cartesian", sigma_points=False, cost_rank=0, colour="#D55E00", linestyle="-",
       marker="o"),
    _M("unscented", label="Unscented (UKF)", prose="the unscented transform", legend="unscented (UKF)", abbrev="UT",
       macro="UT", representation="cartesian", sigma_points=True, cost_rank=1, colour="#0072B2", linestyle="--",
       marker="s", configurable=True),
    _M("second_order", label="Second-order Taylor", prose="second order", legend="2nd-order Taylor", abbrev="2nd",
       macro="SecondOrder", representation="cartesian", sigma_points=False, cost_rank=3, colour="#009E73",
       linestyle="-.", marker="^"),
    _M("cubature", label="Cubature (CKF)", prose="cubature", legend="cubature (CKF)", abbrev="CKF", macro="Cubature",
       representation="cartesian", sigma_points=True, cost_rank=2, colour="#CC79A7", linestyle=":", marker="D"),
    _M("gauss_hermite", label="Gauss-Hermite", prose="Gauss-Hermite", legend="Gauss-Hermite", abbrev="GH",
       macro="GaussHermite", representation="cartesian", sigma_points=True, cost_rank=4, colour="#E69F00",
       linestyle=(0, (5, 1, 1, 1)), marker="v", configurable=True),
    _M("inverse_depth", label="Inverse depth (linearised)", prose="the inverse-depth Gaussian", legend="inverse depth",
       abbrev="Inv.", macro="InverseDepth", representation="inverse_depth", sigma_points=False, cost_rank=None,
       colour="#56B4E9", linestyle=(0, (1, 1)), marker="P"),
)}
#: The Monte Carlo reference, labelled and styled like a method (real-data tables and figures).
REFERENCE = _M("monte_carlo", label="Monte Carlo", prose="Monte Carlo", legend="Monte Carlo", abbrev="MC",
               macro="MonteCarlo", representation="cartesian", sigma_points=False, cost_rank=None, colour="0.2",
               linestyle="-", marker="x")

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
