"""umbra's PEP 517 build backend: setuptools.build_meta, usable offline.

pip (Debian 12's 23.0.1) builds a project with a pyproject.toml in an
isolated environment: it installs the build requirements there from the
package index and hides the interpreter's own site-packages. With no
network, `requires = ["setuptools"]` fails, and no setting in the project can
turn the isolation off. So pyproject.toml declares no requirements and names
this in-tree backend (backend-path): it takes setuptools (and wheel, which
setuptools' bdist_wheel needs) from the interpreter's own site directories
when the isolated environment lacks them -- for Debian's /usr/bin/python3
and venvs made from it, /usr/lib/python3/dist-packages (python3-setuptools,
python3-wheel) -- and then is setuptools.build_meta, except that it asks for
no further requirements (setuptools' get_requires_for_build_wheel would ask
for "wheel" from the index). Where setuptools is importable already (pip
--no-build-isolation, python3 -m build --no-isolation, an environment that
has it) nothing is added to sys.path.
"""
import importlib.util
import os
import site
import sys


def _borrow_base_site_packages():
    if importlib.util.find_spec("setuptools") is not None and importlib.util.find_spec("wheel") is not None:
        return
    # Appended, not prepended: whatever the build environment has wins.
    for d in site.getsitepackages([sys.base_prefix]):
        if os.path.isdir(d) and d not in sys.path:
            sys.path.append(d)


_borrow_base_site_packages()

from setuptools import build_meta as _orig  # noqa: E402
from setuptools.build_meta import *  # noqa: E402,F401,F403


def get_requires_for_build_wheel(config_settings=None):
    """None: setuptools and wheel come from the interpreter (see the module's docstring)."""
    return []


def get_requires_for_build_sdist(config_settings=None):
    """None, as for wheels."""
    return []


def get_requires_for_build_editable(config_settings=None):
    """None, as for wheels."""
    return []


__all__ = list(_orig.__all__)
