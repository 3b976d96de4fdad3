"""Sensor intake: decoded sensor-link messages in, checked newest samples out (pure).

The onboard process (flightsw/app.py) and the in-process flight of a campaign
(simulator/campaign/inprocess.py) both feed every sensor message, datagram by datagram,
through :meth:`SensorIntake.take`. Each sample is decoded with the link codec
(links/mavlink/codec.py), checked (flightsw/nav/sample_check.py) and, if accepted, becomes
the newest of its kind. A HIL_SENSOR closes a frame's batch: ``take`` then returns the
verdict on it and its time (ACCEPT: run the frame at that time; REPEAT: the simulator
re-sent the batch, answer again).
"""

from __future__ import annotations

from dataclasses import dataclass

from flightsw.config import GncConfig
from flightsw.failures import InjectedFailures
from flightsw.nav.sample_check import SampleCheck, Verdict
from links.mavlink import codec
from links.messages import GpsSample, ImuSample, LandingPoint, RadaltSample


@dataclass
class Latest:
    """Newest accepted samples (None until the first)."""

    gps: GpsSample | None = None
    imu: ImuSample | None = None
    attitude: object = None
    """The newest accepted ATTITUDE_QUATERNION message (paired with the next HIL_SENSOR)."""
    radalt: RadaltSample | None = None


class SensorIntake:
    def __init__(self, config: GncConfig) -> None:
        self.check = SampleCheck(config)
        self.latest = Latest()
        self.bad_datagrams = 0
        """Sensor datagrams with bytes that did not parse (truncated, bad CRC, garbage)."""
        self.duplicate_samples = 0
        """Batches the simulator re-sent (lockstep)."""
        self.failures = InjectedFailures()
        """MAV_CMD_INJECT_FAILURE in force: applied to each sample before its checks."""

    def take(self, msg, frame_t_s: float | None, landing_point: LandingPoint | None) -> tuple[Verdict, float] | None:
        """Check and keep one message. ``frame_t_s`` is the last frame's time (None before the
        first frame): samples must not lead it by more than ``sample_lead_max_s``."""
        kind = msg.get_type()
        latest, check, failures = self.latest, self.check, self.failures
        if kind == "BAD_DATA":
            self.bad_datagrams += 1
        elif kind == "HIL_GPS":
            sample = failures.gps(codec.decode_gps(msg))
            if sample is not None and check.gps(sample, frame_t_s) is Verdict.ACCEPT:
                latest.gps = sample
        elif kind == "PARAFOIL_RADALT":
            sample = failures.radalt(codec.decode_radalt(msg))
            if sample is not None and check.radalt(sample, frame_t_s, landing_point) is Verdict.ACCEPT:
                latest.radalt = sample
        elif kind == "ATTITUDE_QUATERNION":
            if check.attitude((msg.q1, msg.q2, msg.q3, msg.q4),
                              (msg.rollspeed, msg.pitchspeed, msg.yawspeed)) is Verdict.ACCEPT:
                latest.attitude = msg
        elif kind == "HIL_SENSOR" and latest.attitude is not None:
            sample = failures.imu(codec.decode_imu(msg, latest.attitude))
            verdict = check.imu(sample, frame_t_s)
            if verdict is Verdict.ACCEPT:
                latest.imu = sample
            elif verdict is Verdict.REPEAT:
                self.duplicate_samples += 1
            return verdict, sample.t_s
        return None
