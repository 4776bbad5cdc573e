#!/usr/bin/env python3
"""CI's rule for skipped tests: ctest counts a skip as a pass, and CI allows only the skips a
machine cannot avoid, for lack of hardware or privilege (a CPU without AVX-512, no root).

Usage: check_skips.py CONSOLE_LOG BUILD_DIR. CONSOLE_LOG is ctest's console output, whose summary
lists each skipped test as "<n> - <name> (Skipped)"; BUILD_DIR/Testing/Temporary/LastTest.log holds
every test's full output. A skipped test is allowed when its output has a line starting with the
marker of tests/test_support.h's OBSCURA_SKIP_FOR_LACK_OF, "[obscura: skipped for lack of WHAT]";
the allowed ones are counted in one line per WHAT ("CI: N tests skipped for lack of WHAT: names").
Any other skip (a missing ../shared, Chromium or Python module, a `GTEST_SKIP` without the marker,
a ctest entry that exits 77) is printed and fails: exit status 1. `--self-test` feeds fake logs
with an allowed skip, a disallowed one and none."""
import os
import re
import sys
import tempfile

MARKER = "[obscura: skipped for lack of "
SKIPPED = re.compile(r"^\s*\d+ - (\S+) \(Skipped\)\s*$")
BLOCK = re.compile(r"^\d+/\d+ Testing: (\S+)\s*$")


def skipped_tests(console):
    """The names ctest's summary lists as skipped, in its order."""
    return [m.group(1) for m in map(SKIPPED.match, console.splitlines()) if m]


def outputs_by_test(last_test_log):
    """Each test's output in LastTest.log (between "Output:" and "<end of output>"), by name."""
    out, name, lines, inside = {}, None, [], False
    for line in last_test_log.splitlines():
        m = BLOCK.match(line)
        if m:
            name, lines, inside = m.group(1), [], False
        elif name and line.startswith("Output:"):
            inside = True
        elif name and line.startswith("<end of output>"):
            out[name], inside = "\n".join(lines), False
        elif inside:
            lines.append(line)
    return out


def lacking(output):
    """WHAT of the output's first marker line, or None without one."""
    for line in output.splitlines():
        if line.startswith(MARKER) and "]" in line:
            return line[len(MARKER):line.index("]")]
    return None


def check(console, last_test_log):
    """(lines to print, passed)."""
    outputs = outputs_by_test(last_test_log)
    allowed, refused = {}, []
    for name in skipped_tests(console):
        what = lacking(outputs.get(name, ""))
        if what is None:
            refused.append(name)
        else:
            allowed.setdefault(what, []).append(name)
    lines = [f"CI: {len(names)} test{'s' if len(names) != 1 else ''} skipped for lack of {what}: {', '.join(names)}"
             for what, names in sorted(allowed.items())]
    if refused:
        lines += [f"CI: skipped without a lack of hardware or privilege: {name}" for name in refused]
        lines.append(f"CI: {len(refused)} test(s) skipped for another reason (see above); CI requires them to run")
    return lines, not refused


def self_test():
    def block(name, output):
        return (f"1/3 Testing: {name}\n1/3 Test: {name}\nCommand: x\nOutput:\n"
                "----------------------------------------------------------\n"
                f"{output}\n<end of output>\nTest time =   0.01 sec\n")
    def summary(*names):
        text = "100% tests passed, 0 tests failed out of 3\n"
        if names:
            text += "\nThe following tests did not run:\n" + "".join(f"\t {i + 1} - {n} (Skipped)\n" for i, n in enumerate(names))
        return text
    log = (block("Simd.Wide", f"[ RUN      ] Simd.Wide\nx.cpp:1: Skipped\n{MARKER}AVX-512] this CPU lacks avx512f\n[  SKIPPED ] Simd.Wide")
           + block("Scenes.Duck", "[ RUN      ] Scenes.Duck\nx.cpp:2: Skipped\n../shared is absent\n[  SKIPPED ] Scenes.Duck")
           + block("Fs.Tmpfs", f"[ RUN      ] Fs.Tmpfs\nx.cpp:3: Skipped\n{MARKER}root] cannot mount a small tmpfs\n[  SKIPPED ] Fs.Tmpfs")
           + block("Plain.Runs", "[ RUN      ] Plain.Runs\n[       OK ] Plain.Runs")
           + block("python.module", "skipped: the Python module was not built"))
    cases = [  # (skipped names, passes, lines that must be printed)
        ((), True, []),
        (("Simd.Wide",), True, ["CI: 1 test skipped for lack of AVX-512: Simd.Wide"]),
        (("Simd.Wide", "Fs.Tmpfs"), True, ["CI: 1 test skipped for lack of AVX-512: Simd.Wide", "CI: 1 test skipped for lack of root: Fs.Tmpfs"]),
        (("Scenes.Duck",), False, ["CI: skipped without a lack of hardware or privilege: Scenes.Duck"]),
        (("Simd.Wide", "python.module"), False, ["CI: 1 test skipped for lack of AVX-512: Simd.Wide",
                                                 "CI: skipped without a lack of hardware or privilege: python.module"]),
        (("Missing.FromLog",), False, ["CI: skipped without a lack of hardware or privilege: Missing.FromLog"]),
    ]
    failures = 0
    for names, passes, must_print in cases:
        lines, ok = check(summary(*names), log)
        if ok != passes or any(m not in lines for m in must_print):
            print(f"self-test FAILED for skipped {names}: passed={ok}, printed {lines}")
            failures += 1
    # The files as CI passes them: a console log and a build folder.
    with tempfile.TemporaryDirectory() as d:
        os.makedirs(os.path.join(d, "Testing", "Temporary"))
        with open(os.path.join(d, "Testing", "Temporary", "LastTest.log"), "w") as f:
            f.write(log)
        with open(os.path.join(d, "console.log"), "w") as f:
            f.write(summary("Simd.Wide", "Scenes.Duck"))
        if main([os.path.join(d, "console.log"), d]) != 1:
            print("self-test FAILED: main() passed a disallowed skip")
            failures += 1
    print("check_skips self-test:", "failed" if failures else f"passed ({len(cases) + 1} cases)")
    return 1 if failures else 0


def main(argv):
    if argv == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__)
        return 2
    console_path, build = argv
    log_path = os.path.join(build, "Testing", "Temporary", "LastTest.log")
    with open(console_path, encoding="utf-8", errors="replace") as f:
        console = f.read()
    last = ""
    if os.path.exists(log_path):
        with open(log_path, encoding="utf-8", errors="replace") as f:
            last = f.read()
    lines, ok = check(console, last)
    for line in lines:
        print(line)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
