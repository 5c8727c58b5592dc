"""One shape for every module of the packages: a module's ``__all__`` is its first statement
after the imports, and loggers are called with ``warning`` (``warn`` is a deprecated alias)."""
import ast
import re

import pytest

from rigtest import ROOT

MODULES = sorted(p for p in ROOT.glob('bearing_*/bearing_*/**/*.py'))


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_all_is_the_first_statement_after_the_imports(path):
    body = ast.parse(path.read_text()).body
    at = [i for i, n in enumerate(body) if isinstance(n, ast.Assign)
          and any(isinstance(t, ast.Name) and t.id == '__all__' for t in n.targets)]
    if not at:
        return
    imports = [i for i, n in enumerate(body) if isinstance(n, (ast.Import, ast.ImportFrom))]
    first = max(imports) + 1 if imports else (1 if isinstance(body[0], ast.Expr) else 0)
    assert at[0] == first, \
        f'{path}: __all__ at line {body[at[0]].lineno}, not right after the imports'


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_loggers_warn_with_warning(path):
    bad = [i + 1 for i,
           ln in enumerate(path.read_text().splitlines()) if re.search(r'\.warn\(', ln)]
    assert not bad, f'{path}: .warn( at line(s) {bad}; use .warning('
