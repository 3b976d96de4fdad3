"""``python -m links.mavlink.logdump [mavlogdump options] FILE``: pymavlink's ``mavlogdump.py``
with the project's dialect registered, so that a ``.tlog`` of a flight shows the PARAFOIL_*
messages by name (``--types PARAFOIL_STATUS``, ``--format csv``, ...; see ``--help``)."""

from __future__ import annotations

import runpy
import sys

from links.mavlink.connection import dialect  # registered as pymavlink.dialects.v20.parafoil on import


def main() -> None:
    sys.argv = ["mavlogdump.py", "--dialect", dialect.__name__.rsplit(".", 1)[-1], *sys.argv[1:]]
    runpy.run_module("pymavlink.tools.mavlogdump", run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main()
