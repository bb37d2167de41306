"""Design files of the lab's own aircraft and the analytic results that follow from them.

This package turns a parameter file (TOML, with units and provenance) into JSBSim XML and into the
book's design formulae (neutral points, eq 3.18 and 3.26). It does not import :mod:`jsbsim`: the
flying layer (``lab.flight``) loads the XML it writes.

Names are imported lazily so that ``python -m lab.aircraft_design.jetstream`` runs cleanly.
"""
from __future__ import annotations

__all__ = [
    "DESIGN_PATH",
    "Design",
    "design_neutral_points",
    "generate_files",
    "generate_xml",
    "load_design",
    "write_files",
]


def __getattr__(name: str):
    if name in __all__:
        from . import jetstream
        return getattr(jetstream, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
