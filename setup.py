"""`pip install .`: builds the extension cradle._cradle with CMake (the module
target alone, libcradle and libcradle_tools linked statically into it) and
installs it with the package src/python/cradle and its type stubs.

Environment: CMAKE_ARGS, extra arguments for the CMake configure step (e.g.
-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); CMAKE_BUILD_PARALLEL_LEVEL, the build's
jobs (default: one per core); CRADLE_SETUP_BUILD_DIR, setuptools' and CMake's
build directory (default: build/setup in the checkout).
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
BUILD_BASE = os.path.abspath(os.environ.get("CRADLE_SETUP_BUILD_DIR")
                             or os.path.join(ROOT, "build", "setup"))


def project_version():
    with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
        match = re.search(r"project\(cradle\s+VERSION\s+([0-9.]+)", f.read())
    if not match:
        raise RuntimeError("CMakeLists.txt: no project(cradle VERSION ...)")
    return match.group(1)


class CMakeExtension(Extension):
    def __init__(self, name, target):
        super().__init__(name, sources=[])
        self.target = target


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        cmake_build = os.path.join(BUILD_BASE, "cmake")
        configure = [
            "cmake", "-S", ROOT, "-B", cmake_build,
            "-DCMAKE_BUILD_TYPE=Release",
            "-DBUILD_SHARED_LIBS=OFF",
            "-DCRADLE_BUILD_PYTHON=ON",
            "-DCRADLE_BUILD_TESTS=OFF",
            "-DCRADLE_BUILD_BENCHMARKS=OFF",
            "-DCRADLE_BUILD_TOOL=OFF",
            "-DCRADLE_INSTALL=OFF",
            "-DPython_EXECUTABLE=" + sys.executable,
        ] + shlex.split(os.environ.get("CMAKE_ARGS", ""))
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        build = ["cmake", "--build", cmake_build, "--target", ext.target, "--parallel", jobs]
        subprocess.run(configure, check=True)
        subprocess.run(build, check=True)
        built_dir = os.path.join(cmake_build, "python", *ext.name.split(".")[:-1])
        suffix = os.path.basename(self.get_ext_filename(ext.name))
        built = os.path.join(built_dir, suffix)
        if not os.path.exists(built):
            raise RuntimeError(f"CMake built no {built}")
        destination = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(destination), exist_ok=True)
        shutil.copyfile(built, destination)
        shutil.copymode(built, destination)


os.makedirs(BUILD_BASE, exist_ok=True)
setup(
    version=project_version(),
    packages=["cradle"],
    package_dir={"": "src/python"},
    package_data={"cradle": ["py.typed", "*.pyi"]},
    ext_modules=[CMakeExtension("cradle._cradle", target="cradle_python")],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": BUILD_BASE}, "egg_info": {"egg_base": BUILD_BASE}},
    zip_safe=False,
)
