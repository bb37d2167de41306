"""The JSBSim boundary: where the simulator is created, silenced, and its imperial properties read.

Everything the lab reads from or writes to JSBSim goes through this module or the other modules of
:mod:`lab.flight`. Property values in JSBSim units are converted to SI here (see :mod:`lab.units`).
"""
from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import tempfile
import threading
from pathlib import Path

import jsbsim

from ..errors import AircraftLoadError
from ..paths import lab_models_root

__all__ = [
    "shipped_root",
    "lab_root",
    "JSBSimMessages",
    "new_exec",
    "set_verbose",
    "is_verbose",
]

_state = threading.local()
_VERBOSE = {"on": bool(os.environ.get("FLIGHTLAB_VERBOSE"))}


def set_verbose(on: bool) -> None:
    """Show JSBSim's own console messages (the banner, load reports, warnings) when ``on``."""
    _VERBOSE["on"] = bool(on)


def is_verbose() -> bool:
    return _VERBOSE["on"]


def shipped_root() -> Path:
    """The JSBSim root of the installed ``jsbsim`` wheel (its ``aircraft/``, ``engine/``, ``systems/``)."""
    return Path(jsbsim.get_default_root_dir())


def lab_root() -> Path:
    """The lab's own JSBSim root: :func:`lab.paths.lab_models_root`."""
    return lab_models_root()


class JSBSimMessages(jsbsim.FGLogger):
    """Collects JSBSim's log records instead of printing them; echoes them when verbose.

    Attributes
    ----------
    records : list of (level, text)
        Every message since the logger was installed (bounded to the last 500).
    """

    def __init__(self):
        super().__init__()
        self.records: list[tuple[int, str]] = []
        self._level = 0
        self._parts: list[str] = []

    def set_level(self, level):
        self._level = int(level)
        self._parts = []

    def file_location(self, filename, line):
        self._parts.append(f"{filename}:{line}: ")

    def message(self, message):
        self._parts.append(message)

    def format(self, format):
        pass

    def flush(self):
        text = "".join(self._parts).strip()
        self._parts = []
        if not text:
            return
        self.records.append((self._level, text))
        del self.records[:-500]
        if is_verbose():
            print(f"[jsbsim] {text}", flush=True)

    def warnings(self) -> list[str]:
        """Messages at WARN level or above."""
        return [t for lvl, t in self.records if lvl >= int(jsbsim.LogLevel.WARN)]


def messages() -> JSBSimMessages:
    """This thread's JSBSim message collector (installed on first use)."""
    logger = getattr(_state, "logger", None)
    if logger is None:
        logger = JSBSimMessages()
        jsbsim.set_logger(logger)
        _state.logger = logger
    return logger


def _output_dir() -> str:
    d = getattr(_state, "outdir", None)
    if d is None:
        d = tempfile.mkdtemp(prefix="flightlab-jsbsim-")
        _state.outdir = d
        # JSBSim writes nothing there unless a model asks for output; remove it when the process ends
        # (one per thread that flew: without this every process left an empty directory in the temp dir)
        atexit.register(shutil.rmtree, d, ignore_errors=True)
        # multiprocessing's workers leave through os._exit, which skips atexit; its own finalizers run
        from multiprocessing import util as _mp_util
        _mp_util.Finalize(None, shutil.rmtree, args=(d,), kwargs={"ignore_errors": True}, exitpriority=0)
    return d


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C-level stdout while JSBSim loads (some messages bypass the logger)."""
    if is_verbose():
        yield
        return
    try:
        fd = os.dup(1)
    except OSError:  # no usable stdout
        yield
        return
    try:
        import sys
        sys.stdout.flush()
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            try:
                yield
            finally:
                os.dup2(fd, 1)
    finally:
        os.close(fd)


def new_exec(root: Path, model: str, *, aircraft_path: Path | None = None,
             dt_s: float | None = None) -> "jsbsim.FGFDMExec":
    """Build an ``FGFDMExec`` on ``root``, silenced, with output redirected to a private temp dir.

    ``dt_s`` sets the time step *before* the model loads: JSBSim's flight-control components
    (filters, actuators, integrators) take the step when they are built, so a step changed after
    loading would leave them timed for the old one.

    Raises
    ------
    AircraftLoadError
        When JSBSim refuses the model; the message carries JSBSim's own complaint.
    """
    log = messages()
    if not is_verbose():
        jsbsim.FGJSBBase().debug_lvl = 0
    n0 = len(log.records)
    with _quiet_stdout():
        fdm = jsbsim.FGFDMExec(str(root))
        if not is_verbose():
            fdm.set_debug_level(0)
        fdm.set_output_path(_output_dir())
        if aircraft_path is not None:
            fdm.set_aircraft_path(str(aircraft_path))
        if dt_s is not None:
            fdm.set_dt(dt_s)
        try:
            ok = fdm.load_model(model)
        except Exception as exc:  # jsbsim raises BaseError subclasses
            ok = False
            err = str(exc)
        else:
            err = ""
    if not ok:
        said = "; ".join(t for _, t in log.records[n0:][-5:])
        raise AircraftLoadError(
            f"JSBSim could not load aircraft {model!r} from {root}: {err or said or 'load_model returned false'}. "
            "Check the XML (run with --verbose to see JSBSim's messages)."
        )
    # aircraft that declare <output> write files: keep them out of the user's way
    try:
        fdm.disable_output()
    except Exception:
        pass
    return fdm
