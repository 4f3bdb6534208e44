"""Builds the smlc Python package with this project's CMake (pyproject.toml has the metadata).

The extension smlc._smlc is the CMake target smlc_python (cmake/SmlcPython.cmake), configured
in Release with tests, benchmarks and examples off and built for the interpreter running pip.
Environment:
  SMLC_SETUPTOOLS_BUILD_DIR  where setuptools and CMake build (default: build/setuptools), so
                             that an install writes nothing else into the source tree
  SMLC_BUILD_JOBS            parallel compile jobs (default: the number of cores)
  CMAKE_ARGS                 extra CMake arguments (space separated)
ccache is used as the compiler launcher when it is on PATH.
"""
import glob
import os
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
BUILD_BASE = os.path.abspath(os.environ.get("SMLC_SETUPTOOLS_BUILD_DIR",
                                            os.path.join(ROOT, "build", "setuptools")))
os.makedirs(BUILD_BASE, exist_ok=True)  # egg_info's egg_base must exist


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        cmake = shutil.which("cmake")
        if not cmake:
            raise RuntimeError("smlc: cmake not found (apt-get install cmake, or run "
                               "scripts/setup.sh)")
        build_dir = os.path.join(BUILD_BASE, "cmake")
        args = [cmake, "-S", ROOT, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release",
                "-DSMLC_BUILD_PYTHON=ON", "-DSMLC_BUILD_TESTS=OFF", "-DSMLC_BUILD_BENCH=OFF",
                "-DSMLC_BUILD_EXAMPLES=OFF", f"-DPython_EXECUTABLE={sys.executable}"]
        if shutil.which("ccache") and "CMAKE_CXX_COMPILER_LAUNCHER" not in os.environ:
            args.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        args += shlex.split(os.environ.get("CMAKE_ARGS", ""))
        jobs = os.environ.get("SMLC_BUILD_JOBS", str(os.cpu_count() or 1))
        subprocess.check_call(args)
        subprocess.check_call([cmake, "--build", build_dir, "--target", "smlc_python",
                               "-j", jobs])
        built = glob.glob(os.path.join(build_dir, "python", "smlc", "_smlc*.so"))
        if len(built) != 1:
            raise RuntimeError(f"smlc: expected one _smlc*.so in {build_dir}/python/smlc, "
                               f"found {built}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    packages=["smlc"],
    package_dir={"smlc": "python/smlc"},
    ext_modules=[CMakeExtension("smlc._smlc")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
    options={"build": {"build_base": BUILD_BASE}, "egg_info": {"egg_base": BUILD_BASE}},
)
