"""Builds the Python package `umbra` (pyproject.toml, docs/python.md).

build_ext runs CMake on this project with the module's target only
(umbra_python: the extension umbra._umbra) and puts the extension into the
package; the pure-Python files come from python/umbra/. Options of the CMake
build: tests, benchmarks and samples off, UMBRA_NATIVE=OFF (no -march=native:
the wheel runs on any x86-64), Release, the interpreter that runs the build.
Environment:
  UMBRA_CMAKE_ARGS            more -D options for CMake (split at spaces)
  CMAKE_BUILD_PARALLEL_LEVEL  compile jobs (CMake's own variable; default: CMake's)
  UMBRA_CMAKE_BUILD_DIR       the CMake build directory (default: under setuptools'
                              build_temp, inside build-pip/ of the source tree)
"""
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def project_version():
    """The version of CMakeLists.txt's project() (umbra.__version__ is the same)."""
    text = (ROOT / "CMakeLists.txt").read_text()
    m = re.search(r"project\(\s*umbra\s+VERSION\s+([0-9][0-9.]*)", text)
    if not m:
        raise RuntimeError("CMakeLists.txt: no project(umbra VERSION x.y.z)")
    return m.group(1)


class CMakeExtension(Extension):
    """An extension CMake builds: no sources of its own here."""

    def __init__(self, name, target):
        super().__init__(name, sources=[])
        self.target = target


class CMakeBuild(build_ext):
    """Configures and builds the CMake tree, then copies the extension into place."""

    def build_extension(self, ext):
        cmake = shutil.which("cmake")
        if cmake is None:
            raise RuntimeError("cmake is not installed (Debian: apt-get install cmake; cmake/debian-packages.txt)")
        build_dir = Path(os.environ.get("UMBRA_CMAKE_BUILD_DIR") or Path(self.build_temp) / "cmake").resolve()
        build_dir.mkdir(parents=True, exist_ok=True)
        args = [
            "-DCMAKE_BUILD_TYPE=Release",
            "-DUMBRA_BUILD_PYTHON=ON",
            "-DUMBRA_BUILD_TESTS=OFF",
            "-DUMBRA_BUILD_BENCH=OFF",
            "-DUMBRA_BUILD_SAMPLES=OFF",
            "-DUMBRA_NATIVE=OFF",
            "-DPython_EXECUTABLE=" + sys.executable,
        ]
        if shutil.which("ninja") and not (build_dir / "CMakeCache.txt").exists():
            args += ["-G", "Ninja"]
        args += shlex.split(os.environ.get("UMBRA_CMAKE_ARGS", ""))
        print("umbra: cmake " + " ".join(args), flush=True)
        subprocess.run([cmake, "-S", str(ROOT), "-B", str(build_dir)] + args, check=True)
        subprocess.run([cmake, "--build", str(build_dir), "--target", ext.target], check=True)
        suffix = Path(self.get_ext_filename(ext.name)).name  # _umbra.cpython-311-x86_64-linux-gnu.so
        built = build_dir / "python" / "umbra" / suffix
        if not built.exists():
            raise RuntimeError(f"CMake did not build {built}")
        dest = Path(self.get_ext_fullpath(ext.name))
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, dest)


setup(
    version=project_version(),
    packages=["umbra"],
    package_dir={"": "python"},
    package_data={"umbra": ["py.typed", "*.pyi"]},
    ext_modules=[CMakeExtension("umbra._umbra", target="umbra_python")],
    cmdclass={"build_ext": CMakeBuild},
    # setuptools' build/ would be inside CMake's usual build/ of the checkout.
    options={"build": {"build_base": "build-pip"}},
    zip_safe=False,
)
