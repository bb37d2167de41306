"""Test points, flown one by one or many at a time in worker processes.

A :class:`TestPoint` is data (aircraft, loading, condition, trim mode, inputs, record length), so it
pickles to a worker. :func:`fly_point` loads the aircraft, sets the loading, trims and flies it;
:func:`run_batch` maps any such function over many points in worker processes. JSBSim is
deterministic, so the results are identical to a serial run; a point that raises (or whose worker
process dies) is reported in its :class:`PointOutcome` and the batch goes on.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from ..errors import FlightLabError
from .aircraft import Aircraft
from .fly import fly
from .trim import FlightCondition, trim

__all__ = ["TestPoint", "PointResult", "PointOutcome", "fly_point", "run_batch"]


@dataclass(frozen=True)
class TestPoint:
    """One flight-test point: loading, condition, trim and what to fly.

    ``inputs`` are :class:`lab.flight.fly.Input` objects; ``duration_s = 0`` trims only.
    """

    __test__ = False  # not a pytest test class

    aircraft: str
    condition: FlightCondition
    mode: str = "level"
    throttle: float | None = None
    load_factor: float = 1.0
    cg_h: float | None = None
    weight_kg: float | None = None
    tab: float | str | None = None
    elevator: str = "fixed"
    inputs: tuple = ()
    duration_s: float = 0.0
    rate_hz: float | None = None
    seed: int = 0
    label: str = ""
    fly_options: dict = field(default_factory=dict)


@dataclass
class PointResult:
    """What a flown point gives: the trim (a TrimResult) and, if flown, the record."""

    point: TestPoint
    trim: Any
    record: Any = None


@dataclass
class PointOutcome:
    """The outcome of one point in a batch: ``ok`` and ``value``, or the error it raised."""

    index: int
    ok: bool
    value: Any = None
    error_type: str | None = None
    error: str | None = None

    def unwrap(self):
        if not self.ok:
            raise FlightLabError(f"point {self.index} failed: {self.error_type}: {self.error}")
        return self.value


def fly_point(point: TestPoint, *, aircraft: Aircraft | None = None) -> PointResult:
    """Load (fresh), load up, trim and fly one test point.

    A fresh simulator per point keeps points independent, so serial and parallel runs agree.
    """
    ac = aircraft or Aircraft.load(point.aircraft)
    if point.weight_kg is not None or point.cg_h is not None:
        ac.set_loading(weight_kg=point.weight_kg, cg_h=point.cg_h)
    tr = trim(ac, point.condition, mode=point.mode, throttle=point.throttle, load_factor=point.load_factor,
              tab=point.tab, elevator=point.elevator)
    rec = None
    if point.duration_s > 0:
        rec = fly(ac, tr, list(point.inputs), point.duration_s, rate_hz=point.rate_hz, seed=point.seed,
                  **point.fly_options)
    return PointResult(point, tr, rec)


def _call(fn, index, item) -> PointOutcome:
    try:
        return PointOutcome(index, True, fn(item))
    except Exception as exc:  # reported per point, never fatal to the batch
        return PointOutcome(index, False, error_type=type(exc).__name__,
                            error=str(exc) or traceback.format_exc(limit=3))


def run_batch(items: Sequence, fn: Callable = fly_point, *, workers: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[PointOutcome]:
    """Apply ``fn`` to every item in worker processes; outcomes in the items' order.

    Parameters
    ----------
    items : sequence
        Picklable work items (e.g. :class:`TestPoint`).
    fn : callable
        A module-level (picklable) function of one item.
    workers : int, optional
        Worker processes (default: CPU count; 1 or 0 runs serially in this process).
    progress : callable(done, total), optional

    Returns
    -------
    list of PointOutcome
        A point that raised, or whose worker process died, has ``ok = False`` and its error.
    """
    items = list(items)
    n = len(items)
    workers = (os.cpu_count() or 1) if workers is None else workers
    out: list[PointOutcome | None] = [None] * n
    if workers <= 1 or n <= 1:
        for i, it in enumerate(items):
            out[i] = _call(fn, i, it)
            if progress:
                progress(i + 1, n)
        return out  # type: ignore[return-value]
    pending = list(range(n))
    done = 0
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context("spawn")
    while pending:
        with cf.ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=ctx) as pool:
            futs = {pool.submit(_call, fn, i, items[i]): i for i in pending}
            broken: list[int] = []
            for fut in cf.as_completed(futs):
                i = futs[fut]
                try:
                    out[i] = fut.result()
                except cf.process.BrokenProcessPool:
                    broken.append(i)
                    continue
                done += 1
                if progress:
                    progress(done, n)
        if not broken:
            break
        # a worker died (e.g. a model that crashes the interpreter): retry those points one per
        # process so the culprit is identified and the others still run
        pending = []
        for i in sorted(broken):
            with cf.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
                try:
                    out[i] = pool.submit(_call, fn, i, items[i]).result()
                except cf.process.BrokenProcessPool:
                    out[i] = PointOutcome(i, False, error_type="WorkerCrashed",
                                          error="the worker process died while flying this point (the "
                                                "simulator crashed the interpreter); the other points ran")
            done += 1
            if progress:
                progress(done, n)
    return out  # type: ignore[return-value]
