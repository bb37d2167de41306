"""flightlab: a JSBSim-backed flight-test laboratory (after M. V. Cook, *Flight Dynamics Principles*).

Layers (see ``../shared/docs/style.md``): pure physics and data-reduction functions, thin context
objects, campaign pipelines. Only :mod:`lab.flight` imports :mod:`jsbsim`.
"""
__version__ = "0.1.0"
