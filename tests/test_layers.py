"""Layers point one way (STYLE.md, item 1): the physics imports no FMI, viewer or plot code.

Every module of ``cvt_fmu/`` (the models, and subpackages such as ``cvt_fmu.friction``)
is parsed, and its imports, module-level or inside functions, are checked against the
packages the physics must not use. ``cvt_fmu.commands`` and ``cvt_fmu.plots`` are the only
places that may.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cvt_fmu"
FORBIDDEN = {"fmpy", "pythonfmu", "rerun", "matplotlib", "tqdm", "fmu_build", "powertrain_demo"}
NOT_PHYSICS = {"cli.py", "__main__.py"}
NOT_PHYSICS_PACKAGES = {"commands", "plots"}
PHYSICS_MODULES = sorted(
    p for p in PACKAGE.rglob("*.py")
    if p.name not in NOT_PHYSICS
    and not NOT_PHYSICS_PACKAGES & set(p.relative_to(PACKAGE).parts[:-1])
)


def imported_top_level_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_there_are_physics_modules_to_check():
    assert PACKAGE / "chain" / "kernels.py" in PHYSICS_MODULES
    assert PACKAGE / "friction" / "laws.py" in PHYSICS_MODULES


@pytest.mark.parametrize("path", PHYSICS_MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_physics_module_imports_no_fmi_viewer_or_plotting(path):
    bad = imported_top_level_names(path) & FORBIDDEN
    assert not bad, f"{path.name} imports {sorted(bad)}"
