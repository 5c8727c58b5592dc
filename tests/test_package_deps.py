"""Every suite package a package's modules import is declared in its package.xml (exec_depend).

Read from the source: each ``import bearing_x`` / ``from bearing_x ...`` anywhere in a package's
modules (tests excluded), at the top or inside a function, is a dependency colcon and rosdep must
know of; an undeclared one works in this workspace only because everything is built together.
"""
import ast
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent.name for p in ROOT.glob('bearing_*/package.xml'))
PYTHON_PACKAGES = [p for p in PACKAGES if (ROOT / p / p).is_dir()]


def imported_suite_packages(pkg: str) -> dict:
    """``{imported package: first 'file:line' importing it}`` over the package's modules."""
    found = {}
    for f in sorted((ROOT / pkg / pkg).rglob('*.py')):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module]
                     if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module
                     else [])
            for n in names:
                top = n.split('.')[0]
                if top in PACKAGES and top != pkg:
                    found.setdefault(top, f'{f.relative_to(ROOT)}:{node.lineno}')
    return found


def declared(pkg: str) -> set:
    root = ET.parse(ROOT / pkg / 'package.xml').getroot()
    return {e.text.strip() for tag in ('depend', 'exec_depend', 'build_export_depend')
            for e in root.iter(tag)}


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_every_imported_suite_package_is_declared(pkg):
    missing = {k: v for k, v in imported_suite_packages(pkg).items() if k not in declared(pkg)}
    assert not missing, f'{pkg}/package.xml lacks <exec_depend> for: {missing}'


def test_the_check_sees_a_real_import():
    # bearing_diag.batch reads bags with bearing_bag: the scan must find that import
    assert 'bearing_bag' in imported_suite_packages('bearing_diag')
