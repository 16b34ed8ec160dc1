"""ctest's pip_install test: `pip install --no-build-isolation --no-index` of the
checkout into a fresh venv (--system-site-packages, for numpy), then the
README's Python example ("### Python", the block starting `import numpy as np`)
with that venv's python, from the repository root: it must print the lines the
README says it prints.

    CRADLE_SOURCE_DIR=<checkout> WORK_DIR=<dir> [CMAKE_ARGS=...] python3 test_pip_install.py
"""
import os
import re
import shutil
import subprocess
import sys

SOURCE = os.environ["CRADLE_SOURCE_DIR"]
WORK = os.environ["WORK_DIR"]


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
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    venv = os.path.join(WORK, "venv")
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

    # The README's example, from the repository root.
    result = subprocess.run([python, "-c", code], cwd=SOURCE, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    sys.stdout.write(result.stdout)
    if result.returncode != 0:
        sys.exit("the README's example failed:\n" + result.stderr)
    if result.stdout != expected:
        sys.exit("the README's example printed other lines than the README shows:\n"
                 + expected)
    print(f"pip_install: cradle {where[2]} in {package}; the README's example prints its lines")


if __name__ == "__main__":
    main()
