"""The import rule of ../shared/ARCHITECTURE.md, checked on the source tree."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ("links", "flightsw", "simulator", "groundstation")
ALLOWED = {
    "links": {"links"},
    "flightsw": {"links", "flightsw"},
    "simulator": {"links", "simulator"},
    "groundstation": {"links", "groundstation"},
}
CAMPAIGN_EXTRA = {"flightsw"}  # simulator/campaign/ may fly the real GNC in-process
GUIDANCE_TOOL_EXTRA = {"flightsw"}  # groundstation/guidance_tool/ runs the guidance core offline


def imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found & set(PROJECT)


def violations() -> list[str]:
    bad = []
    for package, allowed in ALLOWED.items():
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT)
            in_campaign = package == "simulator" and rel.parts[1] == "campaign"
            in_tool = package == "groundstation" and rel.parts[1] == "guidance_tool"
            extra = CAMPAIGN_EXTRA if in_campaign else GUIDANCE_TOOL_EXTRA if in_tool else set()
            for imported in imported_packages(path) - allowed - extra:
                bad.append(f"{rel} imports {imported}")
    return bad


def test_import_rule_holds():
    assert violations() == []


def test_the_checker_sees_a_violation(tmp_path, monkeypatch):
    fake = tmp_path / "flightsw"
    fake.mkdir()
    (fake / "bad.py").write_text("from simulator.dynamics import protocol\n")
    monkeypatch.setattr(__import__(__name__), "ROOT", tmp_path)
    for package in PROJECT:
        (tmp_path / package).mkdir(exist_ok=True)
    assert violations() == ["flightsw/bad.py imports simulator"]
