"""flightlab: a JSBSim-backed flight-test laboratory (after M. V. Cook, *Flight Dynamics Principles*).

Layers (the team's style notes): pure physics and data-reduction functions, thin context
objects, campaign pipelines. Only :mod:`lab.flight` imports :mod:`jsbsim`.

BLAS threads: the lab's linear algebra is on small matrices (tens of parameters), where a
multi-threaded BLAS only adds synchronisation; with several worker processes, or a busy machine,
its threads oversubscribe the cores and identification ran 10-20 times slower (measured: a
five-mode test 190 s instead of 14 s on 2 cores). So, unless the user has chosen otherwise, the
lab asks for one BLAS thread per process. This only takes effect if numpy is not yet imported;
set ``OPENBLAS_NUM_THREADS`` yourself to override it.
"""
import os as _os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
del _os, _var

__version__ = "0.1.0"
