#!/usr/bin/env python3
"""One SIMD vocabulary: x86 intrinsics appear only in core/simd*.h (and bench/, tests/).

Every stage writes its lane loops in core/simd.h's named operations (and core/simd_wide.h's), whose
header states why each keeps the bits; an intrinsic called elsewhere escapes those rules. Reads the
C++ files git tracks (or, outside a git checkout, every file but the build trees) and reports each
line outside the allowed places that calls an intrinsic (_mm_*, _mm256_*, _mm512_*, the BMI
bit operations), names an intrinsic vector type (__m128, __m256i, __mmask16, ...) or includes an
intrinsics header (<immintrin.h>, <x86intrin.h>, ...). Comments and string literals are not read.
Exits 1 if there is one. `--self-test` checks that each kind is found and the allowed places are not.
"""
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_file_sizes import run_check, tracked_files  # noqa: E402

SUFFIXES = (".cpp", ".h", ".hpp", ".cc", ".inl")
ALLOWED_PREFIXES = ("bench/", "tests/")
ALLOWED_FILE = re.compile(r"^core/simd[^/]*\.h$")
INTRINSIC = re.compile(
    r"\b(_mm\d*_\w+"                                       # SSE/AVX/AVX-512 operations
    r"|_(?:pdep|pext|bzhi|bextr|blsr|blsi|tzcnt|lzcnt|popcnt)_u(?:32|64)"  # BMI/ABM
    r"|__m(?:64|128|256|512)[dhi]?|__mmask\d+"               # vector and mask types
    r"|\w*intrin\.h)\b")


def strip_comments_and_strings(text):
    """The text with comments and string/char literals blanked (line breaks kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def violations(root):
    out = []
    for f in tracked_files(root):
        if not f.endswith(SUFFIXES) or f.startswith(ALLOWED_PREFIXES) or ALLOWED_FILE.match(f):
            continue
        path = os.path.join(root, f)
        if not os.path.isfile(path):
            continue
        with open(path, encoding="utf-8", errors="replace") as fh:
            text = fh.read()
        # Include lines keep their <...> or "..." name: the header itself is what is looked for.
        includes = {k + 1 for k, line in enumerate(text.split("\n")) if line.lstrip().startswith("#include")}
        code = strip_comments_and_strings(text).split("\n")
        raw = text.split("\n")
        for k, line in enumerate(code):
            m = INTRINSIC.search(raw[k] if (k + 1) in includes else line)
            if m:
                out.append((f, k + 1, m.group(1)))
    return out


def self_test():
    cases = {
        "gbuffer/a.cpp": "int f() { return _mm256_movemask_ps(x); }\n",          # a call
        "shading/b.h": "// a comment about _mm_sfence is fine\n__m256i v;\n",     # a type, line 2
        "rasterizer/c.h": "#include <immintrin.h>\n",                              # a header
        "scene/d.cpp": "uint64_t m = _pdep_u64(b, k);\n",                          # BMI2
        "core/e.cpp": 'const char* s = "_mm_add_ps"; /* _mm_add_ps */ int x;\n',   # strings, comments
        "core/simd.h": "#include <immintrin.h>\n_mm256_sqrt_ps(x);\n",            # allowed
        "core/simd_wide.h": "__m512 v;\n",                                         # allowed
        "bench/f.cpp": "_mm256_fmadd_ps(a, b, c);\n",                              # allowed
        "tests/g.cpp": "_mm_sfence();\n",                                          # allowed
    }
    with tempfile.TemporaryDirectory() as d:
        subprocess.run(["git", "init", "-q", d], check=True)
        for name, text in cases.items():
            os.makedirs(os.path.join(d, os.path.dirname(name)), exist_ok=True)
            with open(os.path.join(d, name), "w") as fh:
                fh.write(text)
        subprocess.run(["git", "-C", d, "add", "."], check=True)
        found = sorted(violations(d))
    expected = [("gbuffer/a.cpp", 1, "_mm256_movemask_ps"), ("rasterizer/c.h", 1, "immintrin.h"),
                ("scene/d.cpp", 1, "_pdep_u64"), ("shading/b.h", 2, "__m256i")]
    if found != expected:
        print("self-test failed: found", found, "expected", expected)
        return 1
    print("self-test passed")
    return 0


def main():
    return run_check(self_test, violations, lambda item: "%s:%d: %s outside core/simd*.h: name the operation in core/simd.h's "
                                                         "vocabulary" % item)


if __name__ == "__main__":
    sys.exit(main())
