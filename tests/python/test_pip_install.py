"""ctest's pip_install test: `pip install --no-build-isolation --no-index` of the
checkout into a fresh venv (--system-site-packages, for numpy), then
- estimate_file's batch and online estimates of the bundled sample with that
  venv's python: the tool's files, byte for byte;
- the README's Python example ("### Python", the block starting
  `import numpy as np`) from the repository root: it must print the lines the
  README says it prints, word for word apart from the numbers, and (with
  CRADLE_BUILD_PYTHONPATH) exactly what the build tree's module prints.
The CMake build directory (WORK_DIR/setup) is kept between runs: a rerun
builds incrementally.

    CRADLE_SOURCE_DIR=<checkout> WORK_DIR=<dir> CRADLE_TOOL=<build>/cradle \
        [CRADLE_BUILD_PYTHONPATH=<build>/python] [CMAKE_ARGS=...] python3 test_pip_install.py
"""
import os
import re
import shutil
import subprocess
import sys

SOURCE = os.environ["CRADLE_SOURCE_DIR"]
WORK = os.environ["WORK_DIR"]
TOOL = os.environ["CRADLE_TOOL"]
BUILD_PYTHONPATH = os.environ.get("CRADLE_BUILD_PYTHONPATH")
NUMBER = re.compile(r"[-+]?[0-9]+(\.[0-9]+)?")


def run(command, **kwargs):
    print("+ " + " ".join(command), flush=True)
    return subprocess.run(command, check=True, **kwargs)


def readme_example():
    with open(os.path.join(SOURCE, "README.md")) as f:
        text = f.read()
    section = text[text.index("### Python"):]
    match = re.search(r"```python\n(import numpy as np\n.*?)```\n+prints\n+```\n(.*?)```",
                      section, re.S)
    if not match:
        sys.exit("README.md, ### Python: no ```python block starting `import numpy as np` "
                 "followed by 'prints' and its output")
    return match.group(1), match.group(2)


def main():
    code, expected = readme_example()
    venv = os.path.join(WORK, "venv")
    shutil.rmtree(venv, ignore_errors=True)
    os.makedirs(WORK, exist_ok=True)
    run([sys.executable, "-m", "venv", "--system-site-packages", venv])
    python = os.path.join(venv, "bin", "python")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.setdefault("CMAKE_BUILD_PARALLEL_LEVEL", "2")
    env["CRADLE_SETUP_BUILD_DIR"] = os.path.join(WORK, "setup")
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    run([python, "-m", "pip", "install", "--no-build-isolation", "--no-index", "--no-cache-dir",
         SOURCE], env=env)

    # The installed package, with its stubs, and an extension that stands alone
    # (libcradle and libcradle_tools linked in).
    where = run([python, "-c", "import cradle, cradle._cradle as c; "
                 "print(cradle.__file__); print(c.__file__); print(cradle.__version__)"],
                env=env, cwd=WORK, stdout=subprocess.PIPE, text=True).stdout.split("\n")
    package = os.path.dirname(where[0])
    if not os.path.realpath(package).startswith(os.path.realpath(venv) + os.sep):
        sys.exit(f"cradle imported from {package}, not from the venv {venv}")
    for name in ("py.typed", "__init__.pyi", "_archive.py"):
        if not os.path.exists(os.path.join(package, name)):
            sys.exit(f"not installed: cradle/{name}")
    ldd = run(["ldd", where[1]], stdout=subprocess.PIPE, text=True).stdout
    if "libcradle" in ldd or "not found" in ldd:
        sys.exit("the installed extension needs libraries it does not bring:\n" + ldd)

    # The installed module writes the tool's files.
    model = os.path.join(SOURCE, "data", "sample.yaml")
    log = os.path.join(SOURCE, "data", "sample_log.csv")
    for mode in ("batch", "online"):
        mine, tools = (os.path.join(WORK, f"{who}_{mode}.csv") for who in ("venv", "tool"))
        for path in (mine, tools):
            if os.path.exists(path):
                os.remove(path)
        run([python, "-c", "import sys, cradle\n"
             "cradle.estimate_file(sys.argv[1], sys.argv[2], sys.argv[3], mode=sys.argv[4])",
             model, log, mine, mode], env=env, cwd=WORK)
        run([TOOL, "estimate", "--model", model, "--log", log, "--out", tools, "--mode", mode,
             "--quiet"])
        with open(mine, "rb") as a, open(tools, "rb") as b:
            if a.read() != b.read():
                sys.exit(f"{mode}: the installed module's estimate_file differs from the tool's")

    # The README's example, from the repository root.
    result = subprocess.run([python, "-c", code], cwd=SOURCE, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    sys.stdout.write(result.stdout)
    if result.returncode != 0:
        sys.exit("the README's example failed:\n" + result.stderr)
    got_lines, expected_lines = result.stdout.splitlines(), expected.splitlines()
    if [NUMBER.sub("#", line) for line in got_lines] != \
            [NUMBER.sub("#", line) for line in expected_lines]:
        sys.exit("the README's example printed other lines than the README shows:\n" + expected)
    if got_lines != expected_lines:
        print("note: the README shows other numbers:\n" + expected, flush=True)
    if BUILD_PYTHONPATH:
        build_env = dict(env, PYTHONPATH=BUILD_PYTHONPATH)
        build = subprocess.run([sys.executable, "-c", code], cwd=SOURCE, env=build_env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if build.returncode != 0 or build.stdout != result.stdout:
            sys.exit("the build tree's module prints otherwise:\n" + build.stdout + build.stderr)
    print(f"pip_install: cradle {where[2]} in {package}: the tool's files; the README's "
          "example prints its lines")


if __name__ == "__main__":
    main()
