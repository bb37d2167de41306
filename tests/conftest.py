"""Shared fixtures: real JSBSim aircraft, trimmed at reference conditions (flights kept short)."""

import pytest

from lab import units as U
from lab.flight.aircraft import Aircraft
from lab.flight.trim import FlightCondition, trim

C172_COND = FlightCondition(4000 * U.FT_TO_M, V_cas_m_s=100 * U.KT_TO_M_S)
B737_COND = FlightCondition(30000 * U.FT_TO_M, mach=0.76)


@pytest.fixture
def c172p():
    return Aircraft.load("c172p")


@pytest.fixture
def b737():
    return Aircraft.load("737")


@pytest.fixture
def c172p_trimmed(c172p):
    return c172p, trim(c172p, C172_COND)
