#!/usr/bin/env python3
"""Point the ROS 2 wheels' exported CMake files at this interpreter.

The ``share/*/cmake/*__rosidl_generator_pyExport.cmake`` files of the ROS 2 Jazzy
wheels hard-code the wheel builder's paths (``/opt/python/cp3XX-cp3XX/include/...``
and ``.../site-packages/numpy/_core/include``); CMake's generate step then fails with
"includes non-existent path". This rewrites those strings to the running
interpreter's include directory and ``numpy.get_include()``. It is idempotent and
independent of the Python minor version (shared/docs/ros2-from-pypi.md).

Usage: python fix_rosidl_paths.py PREFIX   (PREFIX = the virtual environment)
"""
import re
import sys
import sysconfig
from pathlib import Path

import numpy

PY_INCLUDE = re.compile(r'/opt/python/cp3\d+-cp3\d+/include/python3\.\d+')
NP_INCLUDE = re.compile(
    r'/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include')


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    prefix = Path(argv[0])
    py_inc = sysconfig.get_paths()['include']
    np_inc = numpy.get_include()
    changed = 0
    files = sorted(prefix.glob('share/*/cmake/*__rosidl_generator_pyExport.cmake'))
    if not files:
        print(f'fix_rosidl_paths: no rosidl_generator_py export files under {prefix}/share; '
              'are the ROS 2 wheels installed in this venv?', file=sys.stderr)
        return 1
    for f in files:
        text = f.read_text()
        new = NP_INCLUDE.sub(np_inc, text)
        new = PY_INCLUDE.sub(py_inc, new)
        if new != text:
            f.write_text(new)
            changed += 1
    print(f'fix_rosidl_paths: {changed} of {len(files)} export files rewritten '
          f'(python include {py_inc}, numpy include {np_inc})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
