"""Generate links/mavlink/parafoil.py from parafoil.xml with pymavlink's mavgen.

Run ``python -m links.mavlink.generate`` after editing the XML. The generated module is
committed so that installing the project needs no build step; the pinned pymavlink version
(pyproject.toml) makes the output reproducible, and tests/test_mavlink_dialect.py checks the
committed file against a fresh generation.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import pymavlink
from pymavlink.generator import mavgen

HERE = Path(__file__).resolve().parent
XML = HERE / "parafoil.xml"
OUTPUT = HERE / "parafoil.py"
_INCLUDES = ("common.xml", "standard.xml", "minimal.xml")


def generate(output: Path) -> None:
    """Write the Python MAVLink 2 module for the dialect to ``output``."""
    shipped = Path(pymavlink.__file__).resolve().parent / "dialects" / "v20"
    with tempfile.TemporaryDirectory() as tmp:
        tmpdir = Path(tmp)
        for name in _INCLUDES:
            shutil.copy(shipped / name, tmpdir / name)
        shutil.copy(XML, tmpdir / XML.name)
        opts = mavgen.Opts(str(tmpdir / "parafoil"), wire_protocol="2.0", language="Python3", validate=True)
        if not mavgen.mavgen(opts, [str(tmpdir / XML.name)]):
            raise RuntimeError(f"mavgen failed on {XML}")
        shutil.copy(tmpdir / "parafoil.py", output)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m links.mavlink.generate", description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=OUTPUT, help="where to write the module (default: %(default)s)")
    args = parser.parse_args(argv)
    generate(args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
