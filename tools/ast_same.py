"""Check that reflowed Python files parse to the same AST as at a git revision.

Usage: python tools/ast_same.py [REV] [FILE ...]   (REV defaults to the merge base of main and
HEAD; files default to the .py files that differ from REV). Docstrings are compared with their
whitespace normalised, so rewrapping a docstring passes; a multi-line string literal that is
itself Python source (a child program) is compared by its own AST; every other difference (code,
string literals) fails. Exit 1 lists the files that differ.
"""

import ast
import subprocess
import sys


def _normalise_docstrings(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                body[0].value.value = ' '.join(body[0].value.value.split())
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and '\n' in node.value:
            try:
                node.value = 'python source: ' + ast.dump(ast.parse(node.value))
            except SyntaxError:
                pass
    return tree


def dump(src):
    return ast.dump(_normalise_docstrings(ast.parse(src)))


def main(argv):
    rev = argv[0] if argv else subprocess.run(['git', 'merge-base', 'main', 'HEAD'],
                                              capture_output=True, text=True,
                                              check=True).stdout.strip()
    files = argv[1:] or subprocess.run(
        ['git', 'diff', '--name-only', rev, '--', '*.py'], capture_output=True, text=True,
        check=True).stdout.split()
    bad = []
    for path in files:
        old = subprocess.run(['git', 'show', f'{rev}:{path}'], capture_output=True, text=True)
        if old.returncode != 0:
            continue
        with open(path, encoding='utf-8') as f:
            new = f.read()
        if dump(old.stdout) != dump(new):
            bad.append(path)
    print(f'{len(files)} files checked against {rev}; {len(bad)} differ')
    for path in bad:
        print(f'  AST differs: {path}')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
