"""``python -m links.can.hub --port PORT``: the loopback CAN hub every process joins.

A thin start of python-can-remote's own server (``python -m can_remote``) on a virtual
channel, bound to 127.0.0.1 only, with one change: the interpreter's switch interval is
shortened. The server relays each frame through two of its threads, and with Python's
default 5 ms switch interval a thread that holds the GIL keeps a frame waiting; measured on
the 2-core machine, a send-to-receive round trip through the hub takes 130 us at the default
and 60 us at ``HUB_SWITCH_INTERVAL_S``, and lockstep waits for one such hop every frame.
"""

from __future__ import annotations

import argparse
import runpy
import sys

from links.parent import stop_with_parent

HUB_SWITCH_INTERVAL_S = 0.0002
"""Interpreter switch interval of the hub process (s)."""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m links.can.hub",
                                     description="Loopback CAN hub (python-can-remote server, virtual channel).")
    parser.add_argument("--port", type=int, required=True, help="TCP port on 127.0.0.1")
    parser.add_argument("--channel", default="parafoil", help="virtual channel name (default %(default)s)")
    args = parser.parse_args(argv)
    stop_with_parent()
    sys.setswitchinterval(HUB_SWITCH_INTERVAL_S)
    sys.argv = ["can_remote", "--interface=virtual", f"--channel={args.channel}", "-H", "127.0.0.1",
                "-p", str(args.port)]
    runpy.run_module("can_remote", run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
