"""ISA troposphere (ICAO standard atmosphere, 0-11 km): density against geometric altitude.

A shared reference model, not a process contract: the simulator's world uses it for the truth
and the flight software for its onboard airspeed and sink scaling (both read this one copy).
"""

from __future__ import annotations

import math

SEA_LEVEL_DENSITY_KGPM3 = 1.225
SEA_LEVEL_TEMPERATURE_K = 288.15
SEA_LEVEL_PRESSURE_PA = 101325.0
LAPSE_RATE_K_PER_M = 0.0065
GAS_CONSTANT_J_PER_KG_K = 287.05287
GRAVITY_MPS2 = 9.80665
_EXPONENT = GRAVITY_MPS2 / (GAS_CONSTANT_J_PER_KG_K * LAPSE_RATE_K_PER_M)


def temperature_k(altitude_m: float) -> float:
    """ISA temperature (K) at an altitude above mean sea level (m), troposphere only."""
    return SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_PER_M * altitude_m


def pressure_pa(altitude_m: float) -> float:
    """ISA static pressure (Pa) at an altitude above mean sea level (m)."""
    return SEA_LEVEL_PRESSURE_PA * (temperature_k(altitude_m) / SEA_LEVEL_TEMPERATURE_K) ** _EXPONENT


def density_kgpm3(altitude_m: float) -> float:
    """ISA air density (kg/m^3) at an altitude above mean sea level (m)."""
    return pressure_pa(altitude_m) / (GAS_CONSTANT_J_PER_KG_K * temperature_k(altitude_m))


def pressure_altitude_m(p_pa: float) -> float:
    """Inverse of :func:`pressure_pa`: the ISA altitude (m) of a static pressure (Pa)."""
    return (SEA_LEVEL_TEMPERATURE_K / LAPSE_RATE_K_PER_M) * (1.0 - (p_pa / SEA_LEVEL_PRESSURE_PA) ** (1.0 / _EXPONENT))


if not math.isclose(density_kgpm3(0.0), SEA_LEVEL_DENSITY_KGPM3, rel_tol=1e-3):  # pragma: no cover
    raise AssertionError("ISA constants are inconsistent")


def density_ratio(altitude_m: float) -> float:
    """sigma = rho(altitude) / rho(sea level), ISA (-)."""
    return density_kgpm3(altitude_m) / SEA_LEVEL_DENSITY_KGPM3
