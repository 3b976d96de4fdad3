"""A campaign shot flown through the three real processes (hardware-in-the-loop style, ``--hil``).

:func:`fly_hil` flies shot ``K`` of a campaign folder (simulator/campaign/runner.py) with
``parafoil-gcs launch``: the CAN hub, the flight software and the simulator as separate
processes over loopback, lockstep, the shot's landing point and wind table uplinked (signed)
as the ground would. It is what ``parafoil-mc replay DIR --shot K --hil`` runs (to be wired in
simulator/campaign/cli.py); the in-process shot (shot.py: :func:`fly_shot`) quantises the link
as the wire does, so both land on the same touchdown (tests/e2e/test_hil_shot.py).

How the shot reaches each process:

- the shot is re-drawn from the folder's stored config and seed (``runner.stored_config``,
  ``runner.read_campaign``, then ``dispersions.draw_shot``): nothing but (config, seed, K);
- the launcher and the flight software get the shot's scenario as a TOML file
  (``links.scenario.to_toml``, exact): start, landing point and approach heading, wind truth,
  the uploaded table with its knowledge error, world seed, and the campaign's ``[gnc]`` table
  (the scenario's with the config's over it, :func:`flown_scenario`: what the in-process shot
  flies), which the launcher hands to the flight software as ``--gnc``;
- the simulator gets ``--campaign DIR --shot K`` (forwarded by the launcher as
  ``--sim-campaign DIR --sim-shot K``, uninterpreted) and re-draws the shot itself
  (:func:`load_shot`), for what a scenario file cannot carry: the dispersed vehicle
  parameters, sensor noise and biases and the start perturbation. It refuses a ``--scenario``
  that differs from the shot's (:func:`check_scenario`), so the three processes fly one shot.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from links.scenario import Scenario, to_toml
from simulator.campaign.config import CampaignConfig
from simulator.campaign.dispersions import Shot, draw_shot
from simulator.campaign.runner import Campaign, read_campaign, stored_config

LAUNCH_TIMEOUT_S = 600.0
"""Wall time a HIL flight may take, the processes' start-up included (s)."""
STOP_GRACE_S = 15.0
"""After Ctrl-C (SIGINT) the launcher stops its processes; past this (s) its process group is killed."""


class HilError(RuntimeError):
    """A shot could not be loaded or flown through the three processes; the message names the
    folder, the shot, the option or the launcher's last words."""


class ShotInputError(HilError, ValueError):
    """Bad input: a missing campaign folder, a shot index out of range, a scenario that is not the
    shot's (a ValueError too, so the processes report it as bad input)."""


@dataclass(frozen=True)
class CampaignShot:
    """Shot ``shot.index`` of the campaign in ``campaign_dir``, as the three processes fly it."""

    campaign_dir: Path
    campaign: Campaign
    config: CampaignConfig
    shot: Shot
    scenario: Scenario
    """:func:`flown_scenario` of the shot."""

    def changed_inputs(self) -> list[str]:
        """The input files (``scenario``, ``vehicle``) whose SHA-256 differs from the one the
        campaign stored: the shot then flies today's file and may differ from its row."""
        return sorted(name for name, digest in self.config.input_files().items()
                      if self.campaign.inputs_sha256.get(name) != digest)


def flown_scenario(config: CampaignConfig, shot: Shot) -> Scenario:
    """The shot's scenario with the campaign's ``[gnc]`` table (``config.gnc_table``: the base
    scenario's with the config's over it), so the flight software the launcher starts flies the
    GNC configuration the in-process shot flies (``config.gnc``)."""
    return replace(shot.scenario, gnc=config.gnc_table)


def load_shot(campaign_dir: str | Path, index: int) -> CampaignShot:
    """Re-draw shot ``index`` of the campaign folder ``campaign_dir`` from its stored config and
    seed. ShotInputError for a missing folder or an index out of range;
    ``runner.CampaignError`` for a folder without a (valid) campaign;
    ``config.CampaignConfigError`` for a stored config that no longer loads."""
    folder = Path(campaign_dir)
    if not folder.is_dir():
        raise ShotInputError(f"{folder}: no such campaign folder")
    campaign = read_campaign(folder)
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < campaign.shots:
        raise ShotInputError(f"shot {index!r}: the campaign in {folder} has shots 0 to {campaign.shots - 1}")
    config = stored_config(folder)
    shot = draw_shot(config, campaign.seed, index)
    return CampaignShot(folder, campaign, config, shot, flown_scenario(config, shot))


def scenario_differences(given: Scenario, expected: Scenario) -> list[str]:
    """Names of the Scenario fields (``path`` aside) in which ``given`` differs from ``expected``."""
    return [f.name for f in fields(Scenario) if f.name != "path" and getattr(given, f.name) != getattr(expected, f.name)]


def check_scenario(given: Scenario, shot: CampaignShot) -> None:
    """ShotInputError naming ``given.path`` and the differing fields unless ``given`` is the shot's
    scenario (:func:`flown_scenario`; every field but ``path``)."""
    differ = scenario_differences(given, shot.scenario)
    if differ:
        raise ShotInputError(
            f"{given.path}: is not the scenario of shot {shot.shot.index} of the campaign in {shot.campaign_dir} "
            f"(differs in {', '.join(differ)}); give the shot's own scenario file (simulator/campaign/hil.py: "
            "fly_hil writes it) or none")


def write_scenario(shot: CampaignShot, path: Path) -> Path:
    """The shot's scenario as a TOML file at ``path`` (links.scenario.to_toml); ``path``."""
    Path(path).write_text(to_toml(shot.scenario), encoding="utf-8")
    return Path(path)


def _tail(path: Path, lines: int = 15) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def _stop(proc: subprocess.Popen) -> None:
    """Stop the launcher if it still runs: SIGINT (it stops its processes in its own ``finally``),
    then, if it is still there after STOP_GRACE_S, SIGKILL to its process group (it runs in a
    session of its own: the group is the launcher and the processes it started; signalled while
    the launcher is alive, so the group id is certainly still its own)."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=STOP_GRACE_S)
        return
    except subprocess.TimeoutExpired:
        pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def fly_hil(campaign_dir: str | Path, shot_index: int, work_dir: str | Path, rrd: str | Path | None = None,
            timeout_s: float = LAUNCH_TIMEOUT_S) -> dict[str, Any]:
    """Fly shot ``shot_index`` of the campaign in ``campaign_dir`` through the three processes
    (``parafoil-gcs launch``, lockstep) and return the launcher's summary (its ``touchdown``:
    ``north_m``, ``east_m`` NED from the landing point (m), ``miss_m``, ``heading_deg``,
    ``ground_speed_mps``, ``sink_mps``, ``t_s``; ``landed``; frame and task books).

    ``work_dir`` (an existing folder) receives ``shot<K>.toml`` (the shot's scenario),
    ``shot<K>_summary.json``, ``shot<K>_launch.log`` (the launcher's output) and ``logs/`` (the
    processes' logs, kept whatever happens). ``rrd``: the merged rerun recording of the flight.
    ``timeout_s``: wall seconds before the flight is given up. The launcher is stopped whatever
    happens (an error, a timeout, Ctrl-C), and every process it started with it.

    ShotInputError for a missing folder or a shot out of range; HilError when the launcher ends
    without a summary (its last lines in the message). A flight that ends without a touchdown
    returns its summary, ``landed`` false."""
    shot = load_shot(campaign_dir, shot_index)
    work = Path(work_dir)
    if not work.is_dir():
        raise ShotInputError(f"{work}: no such folder (the HIL flight's work folder)")
    scenario_file = write_scenario(shot, work / f"shot{shot_index}.toml")
    summary_file = work / f"shot{shot_index}_summary.json"
    summary_file.unlink(missing_ok=True)
    log_file = work / f"shot{shot_index}_launch.log"
    argv = [sys.executable, "-m", "groundstation.cli", "launch", "--scenario", str(scenario_file),
            "--sim-campaign", str(Path(campaign_dir)), "--sim-shot", str(shot_index), "--summary", str(summary_file),
            "--keep-logs", str(work / "logs"), "--timeout", str(timeout_s), "--quiet"]
    if rrd is not None:
        argv += ["--rrd", str(rrd)]
    with open(log_file, "w") as log:
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        try:
            code = proc.wait(timeout=timeout_s + 60.0)
        except subprocess.TimeoutExpired:
            code = None
        finally:
            _stop(proc)
    if summary_file.exists():
        return json.loads(summary_file.read_text(encoding="utf-8"))
    why = "did not finish within {:.0f} s".format(timeout_s + 60.0) if code is None else f"exited with code {code}"
    raise HilError(f"HIL flight of shot {shot_index} of {campaign_dir}: parafoil-gcs launch {why} without a summary "
                   f"({log_file}, last lines):\n{_tail(log_file)}")
