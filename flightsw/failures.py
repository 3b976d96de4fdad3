"""Failure injection on the flight software's own sensor intake (pure): ``MAV_CMD_INJECT_FAILURE``
as PX4 uses it (param1 FAILURE_UNIT, param2 FAILURE_TYPE, param3 instance, 0 for all), sent
signed on the ground link like every command.

A scenario's ``[faults]`` make the simulator report wrong things (links/scenario.py); an
injected failure makes the flight software lose what arrives, as a failed receiver on board
would, at a time the operator picks during the flight. It acts where PX4's simulator
interface does, between the link and the estimator: an ``OFF`` sample is dropped before its
checks (the flight software sees what it would see with the sensor silent), a ``STUCK`` one
keeps the values of the first sample after the command with its own time stamp (a frozen
receiver that still ticks). ``FAILURE_TYPE_OK`` clears the unit. Nothing of it is stored: a
restarted flight software has no failure injected (as in PX4).

Refused: with ``gnc.failure_injection = 0`` (the default, like PX4's ``SYS_FAILURE_EN``)
every injection is ``MAV_RESULT_DENIED``; units or types not in :data:`SUPPORTED` and other
instances than 0 or 1 are ``MAV_RESULT_UNSUPPORTED``.
"""

from __future__ import annotations

import dataclasses
import math

from links.messages import GpsSample, ImuSample, RadaltSample

# MAVLink common.xml's values (a pure core does not load the MAVLink stack; tests/flightsw/
# test_failures.py checks them against the generated module)
GPS, RADALT, BARO = 4, 7, 3
"""FAILURE_UNIT_SENSOR_GPS, _DISTANCE_SENSOR, _BARO."""
OK, OFF, STUCK = 0, 1, 2
"""FAILURE_TYPE_OK, _OFF, _STUCK."""
ACCEPTED, DENIED, UNSUPPORTED = 0, 2, 3
"""MAV_RESULT_ACCEPTED, _DENIED, _UNSUPPORTED."""

UNIT_NAMES = {GPS: "GPS", RADALT: "radar altimeter", BARO: "barometer"}
TYPE_NAMES = {OK: "ok", OFF: "off", STUCK: "stuck"}
SUPPORTED = {GPS: (OK, OFF, STUCK), RADALT: (OK, OFF, STUCK), BARO: (OK, STUCK)}
"""The failures each unit can be given (the barometer rides in the IMU's sample, which closes
the frame: it can be frozen, not silenced)."""
INSTANCES = (0, 1)
"""param3: 0 (all instances) or 1 (the one there is)."""


class InjectedFailures:
    """The failures in force and what they do to the samples of their unit."""

    def __init__(self) -> None:
        self.active: dict[int, int] = {}
        """FAILURE_UNIT -> FAILURE_TYPE in force."""
        self._stuck: dict[int, object] = {}
        """A STUCK unit's frozen sample (the first after the command)."""
        self.samples_affected = 0
        """Samples dropped or frozen by an injected failure."""

    @property
    def mask(self) -> int:
        """The units with a failure in force, one bit each (bit n: FAILURE_UNIT n), for telemetry."""
        return sum(1 << unit for unit in self.active)

    def command(self, unit: float, kind: float, instance: float, enabled: bool) -> tuple[int, str]:
        """Take a MAV_CMD_INJECT_FAILURE's params: the MAV_RESULT and a line for the operator
        (a STATUSTEXT: at most 50 characters)."""
        if not enabled:
            return DENIED, "injection denied: gnc.failure_injection is 0"
        if not all(math.isfinite(p) and p == int(p) for p in (unit, kind, instance)):
            return DENIED, "injection denied: params 1-3 not integers"
        if any(abs(p) > 255 for p in (unit, kind, instance)):  # no unit, type or instance is that large
            return UNSUPPORTED, "injection unsupported: params 1-3 above 255"
        unit, kind, instance = int(unit), int(kind), int(instance)
        if unit not in SUPPORTED or kind not in SUPPORTED[unit] or instance not in INSTANCES:
            return (UNSUPPORTED,
                    f"injection unsupported: unit {unit} type {kind} inst {instance}")
        self._stuck.pop(unit, None)
        if kind == OK:
            self.active.pop(unit, None)
        else:
            self.active[unit] = kind
        return ACCEPTED, f"failure injected: {UNIT_NAMES[unit]} {TYPE_NAMES[kind]}"

    def _apply(self, unit: int, sample, frozen: tuple[str, ...]):
        kind = self.active.get(unit)
        if kind is None:
            return sample
        self.samples_affected += 1
        if kind == OFF:
            return None
        stuck = self._stuck.setdefault(unit, sample)
        return dataclasses.replace(sample, **{name: getattr(stuck, name) for name in frozen})

    def gps(self, sample: GpsSample) -> GpsSample | None:
        """The GPS fix as the failure in force leaves it (None: dropped)."""
        return self._apply(GPS, sample, ("lat_deg", "lon_deg", "alt_m", "v_ned_mps", "fix_type"))

    def radalt(self, sample: RadaltSample) -> RadaltSample | None:
        return self._apply(RADALT, sample, ("height_agl_m", "valid"))

    def imu(self, sample: ImuSample) -> ImuSample:
        """The IMU sample with the barometer's pressure frozen if it is stuck."""
        return self._apply(BARO, sample, ("pressure_hpa",))
