"""Human-readable names of methods and criteria, shared by tables, figures and the chapter text (the
methods' from :mod:`stereo_uq.propagation.registry`)."""

from __future__ import annotations

from stereo_uq.propagation.registry import REFERENCE, REGISTRY

__all__ = ["METHOD_LABELS", "METHOD_SHORT", "method_label", "short_label"]

#: method -> its label in tables and captions
METHOD_LABELS = {m.name: m.label for m in (*REGISTRY.values(), REFERENCE)}
#: method -> its short label for figure legends (the captions and tables give the full names)
METHOD_SHORT = {m.name: m.legend for m in (*REGISTRY.values(), REFERENCE)}


def method_label(method: str, variant: str = "default") -> str:
    """The label of a method (and its variant, if not the default)."""
    base = METHOD_LABELS.get(method, method)
    return base if variant in ("default", "", None) else f"{base} [{variant}]"


def short_label(method: str, variant: str = "default") -> str:
    """The figure-legend label of a method."""
    base = METHOD_SHORT.get(method, method)
    return base if variant in ("default", "", None) else f"{base} [{variant}]"
