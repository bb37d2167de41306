"""The rotary pitch gust reconstructed from a record (lab.ident.gusts) against JSBSim's own.

One short c172p flight in MIL-F-8785C light turbulence, no input, no instrumentation noise: the
reconstruction q̂_g = F(s)(ẇ_inertial − ẇ_air)/V (accelerometer, attitude, rates and the vane's
air-relative w) is compared with the rotary gust JSBSim applied (``q_gust_rad_s``, recorded as
simulator truth).
"""
import numpy as np
import pytest

from lab.errors import RecordError
from lab.ident.gusts import (ROTARY_PITCH_GUST_CHANNEL, record_span_m, rotary_pitch_gust_estimate,
                             with_rotary_pitch_gust)


@pytest.fixture(scope="module")
def turbulent_record():
    from lab.flight.aircraft import Aircraft
    from lab.flight.fly import Turbulence, fly
    from lab.flight.trim import trim

    from conftest import C172_COND

    from lab.modes.campaign import MODE_SIM_RATE_HZ

    ac = Aircraft.load("c172p")
    ac.set_sim_rate(MODE_SIM_RATE_HZ)        # the campaign's rate (at 120 Hz the correlation is 0.65)
    tr = trim(ac, C172_COND)
    return fly(ac, tr, (), 40.0, rate_hz=10, turbulence=Turbulence.level("light"), seed=3)


def test_reconstruction_follows_jsbsim_rotary_gust(turbulent_record):
    """Measured on this flight (480 Hz, recorded at 10 Hz): correlation +0.87, regression gain
    +0.97. With the turbulence's axes along the heading (lab.flight.fly) JSBSim's q_g has the sign
    of F(s) ẇ_g / V on every aircraft; before, it took the sign of the trim's round-off wind
    (−0.89 on the c172p, +0.89 on the jetstream). Without the gust-gradient lag F(s) the
    correlation is about half. Bands: correlation above 0.8, gain within 20 % of 1, signs
    included."""
    rec = turbulent_record
    b = record_span_m(rec)
    assert b == pytest.approx(10.9, abs=0.1)             # the c172p's span, from the record's geometry
    est = rotary_pitch_gust_estimate(rec, b)
    q_g = np.asarray(rec["q_gust_rad_s"], float)
    assert np.std(q_g) > 0.005                          # the turbulence is on
    k = 20                                              # past the filter's start
    corr = np.corrcoef(est[k:], q_g[k:])[0, 1]
    gain = float(est[k:] @ q_g[k:] / (est[k:] @ est[k:]))
    assert corr > 0.8
    assert 0.8 < gain < 1.2
    rec2 = with_rotary_pitch_gust(rec)
    assert np.allclose(rec2[ROTARY_PITCH_GUST_CHANNEL], est)
    assert with_rotary_pitch_gust(rec2) is rec2


def test_reconstruction_refuses_what_it_cannot_use(turbulent_record):
    rec = turbulent_record
    with pytest.raises(RecordError, match="span"):
        rotary_pitch_gust_estimate(rec, 0.0)
    frame = rec.to_frame().drop(columns=["az_m_s2"])
    no_acc = type(rec)(frame, rec.meta)
    assert with_rotary_pitch_gust(no_acc) is None       # the caller says why
    with pytest.raises(RecordError, match="az_m_s2"):
        rotary_pitch_gust_estimate(no_acc, 10.0)
