"""The import rule of ../shared/ARCHITECTURE.md, per room, for project packages and third-party modules.

Project packages a room may import (static scan of every import statement, those inside
functions included):

    links          links
    flightsw       links, flightsw
    simulator      links, simulator; simulator/campaign/ also flightsw (it flies the real GNC
                   in-process)
    groundstation  links, groundstation; groundstation/guidance_tool/ (the ``parafoil-guidance``
                   analysis tool) also flightsw's pure cores (``CORE_PACKAGES``: flightsw.nav,
                   .modes, .guidance, .control, flightsw.config), never the executive or the app

Third-party modules a room may import (``THIRD_PARTY``, static scan; anything neither stdlib
nor project is third-party):

    links          numpy, pymavlink, python-can, cantools, rerun, fastcrc (the
                   generated dialect's optional CRC); shapely only in fence.py (polygon validity);
                   can_remote only in can/ (python-can-remote's closed-websocket error)
    flightsw       numpy; rerun only in app.py (the process writes the recording);
                   scipy.linalg only in control/ (the trackers' ZOH discretisation, expm, and
                   Riccati terminal weight, solve_discrete_are: computed once per model, never
                   per frame); osqp and scipy.sparse only in control/mpc.py (the constrained
                   MPC's QP solver and the sparse matrices it takes); shapely only in
                   guidance/zones.py (the no-fly zones' segment checks). No plotting, no optimiser
                   search tools (scipy.optimize): flightsw holds only what would fly
    simulator      numpy, numba, scipy.linalg, scipy.optimize, matplotlib, rerun; dask,
                   pyarrow and tqdm only in campaign/ (Monte Carlo workers, the Parquet table, the progress bar)
    groundstation  numpy, matplotlib; scipy.optimize only in guidance_tool/ (the thesis'
                   Nelder-Mead reference)
    tests          anything

The pure cores (``CORES``: flightsw/nav, modes, guidance, control, and the pure modules beside
them, config.py, intake.py and failures.py) import none of ``FORBIDDEN_IN_CORES`` (sockets, threads and
processes, clocks, the MAVLink stack, CAN, plotting, recording, optimisers), checked twice:

* statically, in each core file's own import statements (a function-level import only shows
  in ``sys.modules`` once the function runs, so only the source shows it);
* transitively: each core module is imported alone in a fresh interpreter and ``sys.modules``
  is checked afterwards. That is how ``modes/submode.py`` once inherited pymavlink and sockets
  from links/mavlink/connection.py. Clocks (``time``, ``datetime``) are checked statically only:
  the interpreter loads ``time`` at start-up and numpy loads ``datetime``. A third-party
  package a core may import can drag forbidden standard modules in at import time
  (``TRANSITIVE_VIA``): scipy (``scipy._lib._testutils`` imports subprocess, hence threading and
  selectors; numpy.testing, which scipy loads, imports concurrent.futures and, through
  importlib.metadata, socket), osqp (``osqp.interface`` imports subprocess for its code
  generator) and shapely (threading, at import). Such a module is excused only when the chain that loaded it passes through that
  package, and only the listed ones; the core's own source is still checked statically, and
  none of them is ever *called* by a core.

flightsw/pgnc.py is checked statically only: it composes the cores with the executive (rate
groups, worker thread, clock), which is impure by design.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.e2e.helpers import ENV

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ("links", "flightsw", "simulator", "groundstation")
ALLOWED = {
    "links": {"links"},
    "flightsw": {"links", "flightsw"},
    "simulator": {"links", "simulator"},
    "groundstation": {"links", "groundstation"},
}
CAMPAIGN_EXTRA = {"flightsw"}  # simulator/campaign/ may fly the real GNC in-process
GUIDANCE_TOOL = "groundstation/guidance_tool/"
CORE_PACKAGES = ("flightsw.nav", "flightsw.modes", "flightsw.guidance", "flightsw.control", "flightsw.config")
"""What the ground-side guidance tool may import of flightsw."""

EVERYWHERE = None
THIRD_PARTY: dict[str, dict[str, tuple[str, ...] | None]] = {
    "links": {"numpy": EVERYWHERE, "pymavlink": EVERYWHERE, "can": EVERYWHERE, "cantools": EVERYWHERE,
              "rerun": EVERYWHERE, "fastcrc": EVERYWHERE, "shapely": ("links/fence.py",),
              "can_remote": ("links/can/",)},
    "flightsw": {"numpy": EVERYWHERE, "rerun": ("flightsw/app.py",),
                 "scipy.linalg": ("flightsw/control/",), "shapely": ("flightsw/guidance/zones.py",),
                 "osqp": ("flightsw/control/mpc.py",), "scipy.sparse": ("flightsw/control/mpc.py",)},
    "simulator": {"numpy": EVERYWHERE, "numba": EVERYWHERE, "scipy.linalg": EVERYWHERE,
                  "scipy.optimize": EVERYWHERE, "matplotlib": EVERYWHERE, "rerun": EVERYWHERE,
                  "dask": ("simulator/campaign/",), "pyarrow": ("simulator/campaign/",),
                  "tqdm": ("simulator/campaign/",)},
    "groundstation": {"numpy": EVERYWHERE, "matplotlib": EVERYWHERE, "scipy.optimize": (GUIDANCE_TOOL,)},
}
"""Third-party module (top-level name; scipy by subpackage) -> the path prefixes that may import it."""

CORES = ("flightsw/nav/", "flightsw/modes/", "flightsw/guidance/", "flightsw/control/",
         "flightsw/config.py", "flightsw/intake.py", "flightsw/failures.py", "flightsw/paramtable.py")
STATIC_ONLY = ("flightsw/pgnc.py",)

FORBIDDEN_IN_CORES = {
    "socket": "sockets", "select": "sockets", "selectors": "sockets", "asyncio": "sockets", "ssl": "sockets",
    "threading": "threads", "multiprocessing": "processes", "concurrent": "threads", "subprocess": "processes",
    "time": "a clock", "datetime": "a clock",
    "pymavlink": "the MAVLink stack", "can": "the CAN bus", "cantools": "the CAN database",
    "matplotlib": "plotting", "rerun": "recording", "scipy.optimize": "an optimiser",
}
CLOCKS = {"time", "datetime"}  # checked statically only (loaded by the interpreter and by numpy)

STATIC_ALLOWANCES = {
    ("flightsw/guidance/solver.py", "time"): {"perf_counter"},
}
"""(core file, forbidden module) -> the only names it may use from it. solver.py reads
``time.perf_counter`` to report ``Plan.solve_ms`` (latency books, never a decision)."""

TRANSITIVE_ALLOWANCES: dict[str, set[str]] = {}
"""Forbidden module -> the modules that may load it under a core (none today)."""

_IMPORT_TIME_STDLIB = frozenset({"subprocess", "threading", "select", "selectors", "concurrent", "socket"})
TRANSITIVE_VIA: dict[str, frozenset[str]] = {"scipy": _IMPORT_TIME_STDLIB, "osqp": _IMPORT_TIME_STDLIB,
                                             "shapely": frozenset({"threading"})}
"""Third-party package a core may import (``THIRD_PARTY``) -> the forbidden modules it may load
at import time (see the module docstring); excused only when the loading chain passes through it."""


# ----------------------------------------------------------------------------------------------
# static scan


def _imports(path: Path) -> list[tuple[str, list[str]]]:
    """(absolute module name, names taken from it) of every import statement of ``path``;
    relative imports are resolved against the file's package."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.extend((alias.name, []) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.append((module, [alias.name for alias in node.names]))
    return found


def imported_packages(path: Path) -> set[str]:
    return {module.split(".")[0] for module, _ in _imports(path)} & set(PROJECT)


def _third_party_key(module: str) -> str | None:
    """The THIRD_PARTY key of ``module``, or None for stdlib and project modules."""
    top = module.split(".")[0]
    if not top or top in PROJECT or top in sys.stdlib_module_names or top == "__future__":
        return None
    return ".".join(module.split(".")[:2]) if top == "scipy" else top


def _matches(module: str, forbidden: str) -> bool:
    return module == forbidden or module.startswith(forbidden + ".")


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def violations() -> list[str]:
    """Project packages a room may not import."""
    bad = []
    for package, allowed in ALLOWED.items():
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = _rel(path)
            in_campaign = package == "simulator" and rel.startswith("simulator/campaign/")
            in_tool = rel.startswith(GUIDANCE_TOOL)
            extra = CAMPAIGN_EXTRA if in_campaign else {"flightsw"} if in_tool else set()
            for imported in sorted(imported_packages(path) - allowed - extra):
                bad.append(f"{rel} imports {imported}")
            if in_tool:
                for module, names in _imports(path):
                    full = [f"flightsw.{n}" for n in names] if module == "flightsw" and names else [module]
                    for m in full:
                        if m.split(".")[0] == "flightsw" and not any(_matches(m, c) for c in CORE_PACKAGES):
                            bad.append(f"{rel} imports {m} (the guidance tool may import only flightsw's pure cores)")
    return bad


def third_party_violations() -> list[str]:
    """Third-party modules a room (or a file of it) may not import."""
    bad = []
    for room, allowed in THIRD_PARTY.items():
        for path in sorted((ROOT / room).rglob("*.py")):
            rel = _rel(path)
            for module, _ in _imports(path):
                key = _third_party_key(module)
                if key is None:
                    continue
                if key not in allowed:
                    bad.append(f"{rel} imports {module} (third-party, not allowed in {room}/)")
                elif allowed[key] is not EVERYWHERE and not rel.startswith(allowed[key]):
                    bad.append(f"{rel} imports {module} (allowed in {room}/ only in {', '.join(allowed[key])})")
    return bad


def _core_files() -> list[Path]:
    files = []
    for entry in CORES:
        target = ROOT / entry
        files.extend(sorted(target.rglob("*.py")) if entry.endswith("/") else [target])
    return files


def _attribute_uses(path: Path, module: str) -> set[str]:
    """Names used as ``module.NAME`` in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {node.attr for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == module}


def core_static_violations(files: list[Path] | None = None) -> list[str]:
    """Forbidden modules named by a core file's own import statements."""
    bad = []
    for path in files if files is not None else _core_files() + [ROOT / p for p in STATIC_ONLY]:
        rel = _rel(path)
        for module, names in _imports(path):
            for forbidden, why in FORBIDDEN_IN_CORES.items():
                taken = [module] + [f"{module}.{n}" for n in names]  # from scipy import optimize
                if not any(_matches(m, forbidden) for m in taken):
                    continue
                allowance = STATIC_ALLOWANCES.get((rel, forbidden))
                used = set(names) if names else _attribute_uses(path, forbidden)
                if allowance is not None and used and used <= allowance:  # `import time as t`: unproven
                    continue
                bad.append(f"{rel} imports {module} ({why})")
    return bad


# ----------------------------------------------------------------------------------------------
# transitive check: a fresh interpreter per core module

PROBE = r"""
import importlib, json, sys
forbidden = json.loads(sys.argv[2])
def wanted(name):
    return any(name == f or name.startswith(f + ".") for f in forbidden)
before = sorted(n for n in sys.modules if wanted(n))
chains = {}
class Watch:
    '''Records, for each forbidden module, the modules executing when it was first looked for.'''
    @staticmethod
    def find_spec(name, path=None, target=None):
        if wanted(name) and name not in chains:
            chain, frame = [], sys._getframe(1)
            while frame is not None:
                mod = frame.f_globals.get("__name__")
                if frame.f_code.co_name == "<module>" and mod != "__main__" and mod not in chain:
                    chain.append(mod)
                frame = frame.f_back
            chains[name] = chain
        return None
sys.meta_path.insert(0, Watch)
importlib.import_module(sys.argv[1])
loaded = {n: chains.get(n, []) for n in sorted(sys.modules) if wanted(n)}
print(json.dumps({"before": before, "loaded": loaded}))
"""


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def transitive_violations(module: str, root: Path = ROOT) -> list[str]:
    """Forbidden modules present in ``sys.modules`` after importing ``module`` alone in a fresh
    interpreter, each with the chain of modules that loaded it (nearest first)."""
    forbidden = sorted(set(FORBIDDEN_IN_CORES) - CLOCKS)
    result = subprocess.run([sys.executable, "-c", PROBE, module, json.dumps(forbidden)], cwd=root,
                            capture_output=True, text=True, timeout=120, env=ENV)  # ENV: the session's bytecode
    assert result.returncode == 0, f"importing {module} failed:\n{result.stderr}"
    report = json.loads(result.stdout.splitlines()[-1])
    assert report["before"] == [], f"the interpreter loaded {report['before']} before {module}: the probe means nothing"
    bad = []
    for name, chain in report["loaded"].items():
        top = next(f for f in forbidden if _matches(name, f))
        if chain and chain[0] in TRANSITIVE_ALLOWANCES.get(top, ()):
            continue
        if any(m and top in TRANSITIVE_VIA.get(m.split(".")[0], ()) for m in chain):
            continue  # loaded at import time by a third-party package this core may import
        if name != top and top in report["loaded"]:
            continue  # name a package once, not each of its submodules
        if any(any(_matches(m, f) for f in forbidden) for m in chain):
            continue  # loaded by a forbidden module already named: name the outermost only
        bad.append(f"{module} loads {name} ({FORBIDDEN_IN_CORES[top]}) via {' <- '.join(chain) or '?'}")
    return bad


CORE_MODULES = [_module_name(p) for p in _core_files()]


# ----------------------------------------------------------------------------------------------
# the rule holds


def test_import_rule_holds():
    assert violations() == []


def test_third_party_modules_per_room():
    assert third_party_violations() == []


def test_cores_import_no_io_clock_or_tools_in_their_source():
    assert core_static_violations() == []


@pytest.mark.parametrize("module", CORE_MODULES)
def test_a_core_module_loads_no_io_clock_or_tools(module):
    assert transitive_violations(module) == []


# ----------------------------------------------------------------------------------------------
# the checkers can fail


@pytest.fixture
def fake_root(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    for package in PROJECT:
        (tmp_path / package).mkdir(exist_ok=True)
    return tmp_path


def test_the_checker_sees_a_violation(fake_root):
    (fake_root / "flightsw" / "bad.py").write_text("from simulator.dynamics import protocol\n")
    assert violations() == ["flightsw/bad.py imports simulator"]


def test_the_guidance_tool_may_import_only_the_pure_cores(fake_root):
    tool = fake_root / "groundstation" / "guidance_tool"
    tool.mkdir()
    (tool / "cli.py").write_text("from flightsw.guidance.solver import solve\nfrom flightsw import executive\n"
                                 "import flightsw.app\n")
    (fake_root / "groundstation" / "other.py").write_text("import flightsw.guidance\n")
    assert violations() == [
        "groundstation/guidance_tool/cli.py imports flightsw.executive (the guidance tool may import only flightsw's pure cores)",
        "groundstation/guidance_tool/cli.py imports flightsw.app (the guidance tool may import only flightsw's pure cores)",
        "groundstation/other.py imports flightsw",
    ]


def test_the_checker_sees_a_third_party_module_out_of_its_room(fake_root):
    (fake_root / "flightsw" / "plot.py").write_text("def draw():\n    import matplotlib.pyplot as plt\n")
    (fake_root / "flightsw" / "executive.py").write_text("import rerun\n")
    (fake_root / "groundstation" / "fit.py").write_text("from scipy.optimize import minimize\n")
    assert third_party_violations() == [
        "flightsw/executive.py imports rerun (allowed in flightsw/ only in flightsw/app.py)",
        "flightsw/plot.py imports matplotlib.pyplot (third-party, not allowed in flightsw/)",
        "groundstation/fit.py imports scipy.optimize (allowed in groundstation/ only in groundstation/guidance_tool/)",
    ]


def test_the_checker_sees_a_clock_or_a_socket_in_a_core_source(fake_root):
    core = fake_root / "flightsw" / "guidance"
    core.mkdir()
    (core / "lazy.py").write_text("def f():\n    from scipy.optimize import minimize\n    import socket\n")
    (core / "solver.py").write_text("import time\nt = time.monotonic()\n")
    (core / "clock.py").write_text("from time import sleep\n")
    assert core_static_violations(sorted(core.glob("*.py"))) == [
        "flightsw/guidance/clock.py imports time (a clock)",
        "flightsw/guidance/lazy.py imports scipy.optimize (an optimiser)",
        "flightsw/guidance/lazy.py imports socket (sockets)",
        "flightsw/guidance/solver.py imports time (a clock)",  # only perf_counter is allowed there
    ]


@pytest.mark.parametrize("source, allowed", [
    ("import time\nstarted = time.perf_counter()\n", True),
    ("from time import perf_counter\n", True),
    ("import time as clock\nstarted = clock.perf_counter()\n", False),  # what it uses is not shown
    ("from time import perf_counter, sleep\n", False),
])
def test_the_solver_may_read_only_perf_counter(fake_root, source, allowed):
    core = fake_root / "flightsw" / "guidance"
    core.mkdir()
    (core / "solver.py").write_text(source)
    expected = [] if allowed else ["flightsw/guidance/solver.py imports time (a clock)"]
    assert core_static_violations([core / "solver.py"]) == expected


def test_a_third_party_package_excuses_only_its_own_listed_imports(tmp_path):
    (tmp_path / "fakecore").mkdir()
    (tmp_path / "fakecore" / "__init__.py").write_text("")
    (tmp_path / "fakecore" / "solver.py").write_text("import scipy.linalg\nimport osqp\n")
    (tmp_path / "fakecore" / "sock.py").write_text("import fakelink\nimport scipy.linalg\n")
    (tmp_path / "fakecore" / "plot.py").write_text("import scipy.linalg\nimport matplotlib\n")
    (tmp_path / "fakelink.py").write_text("import socket\n")
    assert transitive_violations("fakecore.solver", tmp_path) == []  # what scipy and osqp drag in
    assert transitive_violations("fakecore.sock", tmp_path) == [  # socket came first from elsewhere
        "fakecore.sock loads socket (sockets) via fakelink <- fakecore.sock"]
    assert [v.split(" via ")[0] for v in transitive_violations("fakecore.plot", tmp_path)] == [
        "fakecore.plot loads matplotlib (plotting)"]  # never excused


def test_the_probe_sees_a_transitive_import(tmp_path):
    (tmp_path / "fakecore").mkdir()
    (tmp_path / "fakecore" / "__init__.py").write_text("")
    (tmp_path / "fakecore" / "mode.py").write_text("import fakelink\n")
    (tmp_path / "fakelink.py").write_text("import socket\n")
    assert transitive_violations("fakecore.mode", tmp_path) == [
        "fakecore.mode loads socket (sockets) via fakelink <- fakecore.mode"]
