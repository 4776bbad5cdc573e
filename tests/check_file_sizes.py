#!/usr/bin/env python3
"""No source file outside tests/ over 800 lines: rooms of a size a reader can hold.

Reads the files git tracks (or, outside a git checkout, every file but the build trees) (C++, Python, shell, CMake) below the repository root, skipping
tests/ (test files may list many cases) and third-party text. Prints every file over the limit
and exits 1 if there is one. `--self-test` checks that the counting finds an oversized file."""
import os
import subprocess
import sys
import tempfile

LIMIT = 800
SUFFIXES = (".cpp", ".h", ".py", ".sh", ".cmake", "CMakeLists.txt")


def tracked_files(root):
    """The files git tracks below root (relative paths); outside a git checkout (or where git refuses
    it), every file below root but the build trees."""
    listed = subprocess.run(["git", "-C", root, "ls-files"], capture_output=True, text=True)
    if listed.returncode == 0:
        return listed.stdout.split()
    files = []
    for d, subdirs, names in os.walk(root):
        rel = os.path.relpath(d, root)
        subdirs[:] = [s for s in subdirs if not (rel == "." and (s.startswith("build") or s.startswith(".")))]
        files += [os.path.normpath(os.path.join(rel, n)) for n in names]
    return files


def oversized(root):
    out = []
    for f in tracked_files(root):
        if f.startswith("tests/") or not f.endswith(SUFFIXES):
            continue
        path = os.path.join(root, f)
        if not os.path.isfile(path):
            continue
        with open(path, encoding="utf-8", errors="replace") as fh:
            n = sum(1 for _ in fh)
        if n > LIMIT:
            out.append((f, n))
    return out


def self_test():
    with tempfile.TemporaryDirectory() as d:
        subprocess.run(["git", "init", "-q", d], check=True)
        with open(os.path.join(d, "big.cpp"), "w") as fh:
            fh.write("x\n" * (LIMIT + 1))
        with open(os.path.join(d, "small.cpp"), "w") as fh:
            fh.write("x\n" * LIMIT)
        os.makedirs(os.path.join(d, "tests"))
        with open(os.path.join(d, "tests", "long_test.cpp"), "w") as fh:
            fh.write("x\n" * (LIMIT * 2))
        subprocess.run(["git", "-C", d, "add", "."], check=True)
        found = oversized(d)
        if found != [("big.cpp", LIMIT + 1)]:
            print("self-test failed: found", found)
            return 1
    print("self-test passed")
    return 0


def run_check(self_test, find, describe):
    """A source check's command line: --self-test, else find(root) (root: the first argument, or
    the repository this script is in) with one printed line per finding; exit status 1 if any."""
    if "--self-test" in sys.argv:
        return self_test()
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    found = find(root)
    for item in found:
        print(describe(item))
    return 1 if found else 0


def main():
    return run_check(self_test, oversized, lambda item: "%s: %d lines (the limit outside tests/ is %d)" % (item[0], item[1], LIMIT))


if __name__ == "__main__":
    sys.exit(main())
