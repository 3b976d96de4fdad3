"""PGNC submode numbers, the dialect's ``PARAFOIL_SUBMODE`` enum, for code that must not load
the MAVLink stack.

The numbers travel as HEARTBEAT ``custom_mode``, ``PARAFOIL_STATUS.submode`` and
``PARAFOIL_SUBMODE_CHANGE`` (links/mavlink/parafoil.xml). The flight software's cores
(flightsw/modes/submode.py and everything that takes a submode) use them without importing
links/mavlink/connection.py, which sets MAVLINK20 and registers the dialect with pymavlink.
Pure: no import beyond the standard library. tests/test_submode_numbers.py checks that these
are the dialect's entries, name for name and number for number, in the XML and in the
generated module, so the two cannot drift.
"""

from __future__ import annotations

from enum import IntEnum

DIALECT_ENUM = "PARAFOIL_SUBMODE"
"""The dialect enum these numbers are; its entries are ``PARAFOIL_SUBMODE_<NAME>``."""


class Submode(IntEnum):
    """PGNC submodes (thesis section 2.1), numbered as ``PARAFOIL_SUBMODE`` in the dialect (the
    submodes of the mission's first part, DEPLOY, WPACQ and LOITER, came last: their numbers
    follow the older ones, which keep theirs)."""

    STANDBY = 0
    HOMING = 1
    ENEMNG = 2
    TERGUID = 3
    FINAL = 4
    FLARE = 5
    LANDED = 6
    DEPLOY = 7
    WPACQ = 8
    LOITER = 9
