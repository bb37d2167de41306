"""Where the lab's own files live (no simulator import, so data-only modules can use it)."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["lab_models_root"]


def lab_models_root() -> Path:
    """The lab's own JSBSim root (``jsbsim_models/``), searched before the shipped fleet.

    ``FLIGHTLAB_MODELS_ROOT`` overrides it; otherwise the repository's ``jsbsim_models/`` beside the
    package (a source checkout or editable install), else the copy installed with the package
    (``lab/jsbsim_models`` in site-packages).
    """
    env = os.environ.get("FLIGHTLAB_MODELS_ROOT")
    if env:
        return Path(env)
    pkg = Path(__file__).resolve().parent  # .../lab
    for cand in (pkg.parent / "jsbsim_models", pkg / "jsbsim_models"):
        if (cand / "aircraft").is_dir():
            return cand
    return pkg / "jsbsim_models"
