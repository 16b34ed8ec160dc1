#!/usr/bin/env python3
"""Reruns the examples of the README and docs/ and compares what they print with the text.

A Markdown file marks what is checked with an HTML comment on the line before a block
(invisible when rendered):

  <!-- checked: python -->       the ```python block that follows is run; the next fenced
                                 block (after a line such as "prints") is what it prints
  <!-- checked: shell -->        the fenced block that follows holds commands, run one by one
                                 with bash; the next fenced block is what they print
                                 (stdout and stderr, in order)
  <!-- checked: output of `C` --> the fenced block or Markdown table that follows is what
                                 the command C prints
  <!-- checked: rows of F -->    every line of the Markdown table that follows is a line of
                                 the file F (a benchmark's committed results, which name the
                                 command that wrote them)

Every line must match exactly (so every number, to the digits printed). Each ```cpp block
is compiled (syntax and types, against the public headers) unless the line before it is
<!-- not compiled: WHY -->. Commands run in a scratch directory holding `build` (the build
tree) and `data` (the bundled data), so the text's paths are those of a user at the
repository root after the Quick start; nothing is written into the checkout.

  check_docs.py --source SRC --build BUILD [--cxx CXX -I DIR ...] [FILE.md ...]
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

MARKER = re.compile(r"^<!-- (checked|not compiled): ?(.*?) ?-->\s*$")
# What a marker with a typo still looks like: it must not pass for prose.
MARKER_LIKE = re.compile(r"<!--.*\b(check|compil)", re.IGNORECASE)
FENCE = re.compile(r"^(```+)\s*([A-Za-z0-9_+-]*)\s*$")


class Block:
    def __init__(self, kind, info, lines, line):
        self.kind = kind      # "fence" or "table"
        self.info = info      # the fence's language
        self.lines = lines    # the content, without the fences
        self.line = line      # 1-based line of its first fence or row


def parse(path, failures):
    """The file's blocks in order, each with the marker of the line before it (or None).
    A marker stands on the line directly above its block; one that does not, or that
    only looks like a marker, is a failure."""
    with open(path, encoding="utf-8") as f:
        text = f.read().split("\n")
    blocks, marker, i = [], None, 0
    while i < len(text):
        line = text[i]
        m = MARKER.match(line)
        if m:
            following = text[i + 1] if i + 1 < len(text) else ""
            if not (FENCE.match(following) or following.startswith("|")):
                failures.append(f"{path}:{i + 1}: a marker without its block on the next line")
            else:
                marker = (m.group(1), m.group(2), i + 1)
            i += 1
            continue
        if MARKER_LIKE.search(line):
            failures.append(f"{path}:{i + 1}: not a marker this checker knows: {line.strip()}")
        fence = FENCE.match(line)
        if fence:
            start, ticks = i, fence.group(1)
            i += 1
            body = []
            while i < len(text) and text[i].strip() != ticks:
                body.append(text[i])
                i += 1
            if i == len(text):
                raise SystemExit(f"{path}:{start + 1}: a fenced block that is never closed")
            blocks.append((marker, Block("fence", fence.group(2), body, start + 1)))
            marker = None
            i += 1
            continue
        if line.startswith("|") and marker is not None:
            start, rows = i, []
            while i < len(text) and text[i].startswith("|"):
                rows.append(text[i])
                i += 1
            blocks.append((marker, Block("table", "", rows, start + 1)))
            marker = None
            continue
        i += 1
    return blocks


def scratch_directory(source, build):
    work = tempfile.mkdtemp(prefix="cradle-docs-")
    os.symlink(os.path.abspath(build), os.path.join(work, "build"))
    os.symlink(os.path.join(os.path.abspath(source), "data"), os.path.join(work, "data"))
    return work


def run(command, work, env, stdin=None):
    result = subprocess.run(command, cwd=work, env=env, input=stdin, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    return result.returncode, result.stdout


def compare(where, expected, got, failures):
    expected = [line.rstrip() for line in expected]
    got = [line.rstrip() for line in got.rstrip("\n").split("\n")] if got.strip() else []
    if expected == got:
        return True
    diff = [f"{where}: the text does not show what the example prints"]
    for k in range(max(len(expected), len(got))):
        e = expected[k] if k < len(expected) else "<no line>"
        g = got[k] if k < len(got) else "<no line>"
        if e != g:
            diff.append(f"  line {k + 1}:\n    text:   {e}\n    prints: {g}")
    failures.append("\n".join(diff))
    return False


def check_file(path, args, work, env, failures, counts):
    blocks = parse(path, failures)
    name = os.path.relpath(path, args.source)
    k = 0
    while k < len(blocks):
        marker, block = blocks[k]
        where = f"{name}:{block.line}"
        exempt = marker is not None and marker[0] == "not compiled"
        if block.kind == "fence" and block.info == "cpp" and not exempt:
            compile_snippet(where, block, args, failures)
            counts["cpp"] += 1
        if marker is None or marker[0] != "checked":
            k += 1
            continue
        what = marker[1]
        if what in ("python", "shell"):
            if k + 1 >= len(blocks) or blocks[k + 1][1].kind != "fence":
                failures.append(f"{where}: a checked example without the block it prints")
                k += 1
                continue
            output = blocks[k + 1][1]
            if what == "python":
                code, got = run([sys.executable, "-"], work, env, stdin="\n".join(block.lines))
            else:
                got, code = "", 0
                for command in block.lines:
                    if not command.strip() or command.lstrip().startswith("#"):
                        continue
                    c, out = run(["bash", "-c", command], work, env)
                    got += out
                    code = code or c
            if code != 0:
                failures.append(f"{where}: the example exits with {code}:\n{got}")
            else:
                compare(where, output.lines, got, failures)
            counts[what] += 1
            k += 2
            continue
        rows = re.match(r"rows of (\S+)$", what)
        if rows:
            check_rows(where, block, os.path.join(args.source, rows.group(1)), failures)
            counts["rows"] += 1
            k += 1
            continue
        m = re.match(r"output of `(.*)`$", what)
        if not m:
            failures.append(f"{name}:{marker[2]}: unknown marker '{what}'")
            k += 1
            continue
        code, got = run(["bash", "-c", m.group(1)], work, env)
        if code != 0:
            failures.append(f"{where}: `{m.group(1)}` exits with {code}:\n{got}")
        else:
            compare(where, block.lines, got, failures)
        counts["output"] += 1
        k += 1


def check_rows(where, block, path, failures):
    """The table's rows are rows of the file, in the file's order (a quoted table may
    leave rows out; it may not change, repeat or reorder them)."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = [line.rstrip() for line in f]
    except OSError as error:
        failures.append(f"{where}: {error}")
        return
    position = 0
    for k, row in enumerate(block.lines):
        try:
            position = lines.index(row.rstrip(), position) + 1
        except ValueError:
            what = "is not" if row.rstrip() not in lines else "is out of the order it has"
            failures.append(f"{where}: row {k + 1} {what} in {os.path.basename(path)}:\n"
                            f"  {row}")
            return


def compile_snippet(where, block, args, failures):
    if not args.cxx:
        return
    with tempfile.NamedTemporaryFile("w", suffix=".cc", delete=False) as f:
        f.write("\n".join(block.lines) + "\n")
        snippet = f.name
    try:
        command = [args.cxx, "-std=c++17", "-fsyntax-only", "-Wall", "-Werror"]
        command += [f"-I{d}" for d in args.include] + [snippet]
        result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True)
        if result.returncode != 0:
            text = result.stdout.replace(snippet, where.split(":")[0] + " (snippet)")
            failures.append(f"{where}: the C++ snippet does not compile:\n{text}")
    finally:
        os.unlink(snippet)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--source", required=True, help="the repository's root")
    parser.add_argument("--build", required=True, help="the build tree")
    parser.add_argument("--cxx", help="the C++ compiler for the ```cpp blocks")
    parser.add_argument("-I", dest="include", action="append", default=[],
                        help="an include directory of the public headers and Eigen")
    parser.add_argument("files", nargs="*", help="default: README.md and docs/*.md")
    args = parser.parse_args()
    files = args.files or [os.path.join(args.source, "README.md")] + sorted(
        os.path.join(args.source, "docs", f) for f in os.listdir(os.path.join(args.source, "docs"))
        if f.endswith(".md"))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(os.path.abspath(args.build), "python")
    env["LC_ALL"] = "C.UTF-8"
    work = scratch_directory(args.source, args.build)
    failures = []
    counts = {"python": 0, "shell": 0, "output": 0, "rows": 0, "cpp": 0}
    try:
        for path in files:
            check_file(path, args, work, env, failures, counts)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for failure in failures:
        print(failure, file=sys.stderr)
    total = sum(counts.values())
    print(f"checked {counts['python']} Python examples, {counts['shell']} shell examples, "
          f"{counts['output']} printed outputs, {counts['rows']} tables of results, "
          f"{counts['cpp']} C++ snippets in "
          f"{len(files)} files")
    if total == 0:
        print("nothing was checked: no marker found", file=sys.stderr)
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
