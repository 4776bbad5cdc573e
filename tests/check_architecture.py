#!/usr/bin/python3
"""Checks ARCHITECTURE.md's dependency picture against the CMake link graph.

The picture is the code block after the marker line "<!-- link graph -->" in ARCHITECTURE.md.
Each of its lines reads "LIB <- USER, USER ..." (text after two spaces and "(" is a remark): the
users link LIB directly. The link graph is what tests/CMakeLists.txt writes at configure time
(build/link_graph.txt): one line per target, "STAGE: DEP;DEP;..." with every target's
LINK_LIBRARIES as CMake has them, so the check sees the real graph, not a parse of the
CMakeLists files. Only edges between Obscura stages count (obscura_X or obscura::X is stage X,
the obscura executable is "apps", obscura_python is "python"); a stage that was not configured
(the Python module without pybind11) is left out of the comparison, and said so.

    check_architecture.py [--graph build/link_graph.txt] [--doc ARCHITECTURE.md]
    check_architecture.py --self-test

Exit status 0 when they agree, 1 with the differing edges listed when they do not.
"""
import argparse
import os
import re
import sys

MARKER = "<!-- link graph -->"


def stage_of(name):
    """The stage an Obscura target name stands for, or None for anything else."""
    name = name.strip()
    if name == "obscura":
        return "apps"
    m = re.fullmatch(r"obscura(?:::|_)(\w+)", name)
    if not m or m.group(1) == "flags":
        return None
    return m.group(1)


def parse_graph(text):
    """{stage: set of stages it links} from link_graph.txt."""
    graph = {}
    for line in text.splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        target, _, deps = line.partition(":")
        user = stage_of(target)
        if user is None:
            raise ValueError("link graph: not an Obscura target: %r" % target)
        links = graph.setdefault(user, set())
        # Generator expressions ($<LINK_ONLY:x>, $<$<CONFIG:..>:x>) wrap names; take the names.
        for token in re.findall(r"obscura(?:::|_)\w+|\bobscura\b", deps):
            dep = stage_of(token)
            if dep is not None and dep != user:
                links.add(dep)
    return graph


def parse_picture(text):
    """{user: set of stages it links} from the marked code block of ARCHITECTURE.md."""
    lines = text.splitlines()
    try:
        start = next(i for i, l in enumerate(lines) if l.strip() == MARKER)
    except StopIteration:
        raise ValueError("ARCHITECTURE.md has no %r line before the dependency picture" % MARKER)
    i = start + 1
    while i < len(lines) and not lines[i].startswith("```"):
        i += 1
    if i == len(lines):
        raise ValueError("no code block after %r" % MARKER)
    graph, stages = {}, set()
    for j in range(i + 1, len(lines)):
        line = lines[j]
        if line.startswith("```"):
            return graph, stages
        body = re.split(r"\s{2,}\(", line, maxsplit=1)[0].strip()
        if not body:
            continue
        m = re.fullmatch(r"(\w+)\s*<-\s*(\w+(?:\s*,\s*\w+)*)", body)
        if not m:
            raise ValueError("ARCHITECTURE.md line %d: expected 'LIB <- USER, USER', got %r" % (j + 1, line))
        lib = m.group(1)
        stages.add(lib)
        for user in re.split(r"\s*,\s*", m.group(2)):
            graph.setdefault(user, set()).add(lib)
            stages.add(user)
    raise ValueError("the code block after %r is not closed" % MARKER)


def compare(graph, picture, picture_stages):
    """The differences as lines of text; empty when the picture is the graph."""
    problems, notes = [], []
    for stage in sorted(picture_stages - set(graph)):
        notes.append("note: %s is not configured in this build; its edges are not checked" % stage)
    checked = set(graph)
    for user in sorted(checked):
        have = graph.get(user, set())
        drawn = picture.get(user, set())
        for lib in sorted(have - drawn):
            problems.append("missing from ARCHITECTURE.md: %s <- %s (CMake links %s to %s)" % (lib, user, user, lib))
        for lib in sorted(drawn - have):
            problems.append("not in the CMake link graph: %s <- %s (%s does not link %s)" % (lib, user, user, lib))
    return problems, notes


def self_test():
    doc = "x\n%s\n```\ncore <- scene\nscene <- a, b  (remark)\n```\n" % MARKER
    picture, stages = parse_picture(doc)
    assert picture == {"scene": {"core"}, "a": {"scene"}, "b": {"scene"}}, picture
    graph = parse_graph("obscura_core: obscura::flags\nobscura_scene: obscura::core;TBB::tbb\nobscura_a: obscura_scene;obscura::flags\nobscura_b: $<LINK_ONLY:obscura::scene>\n")
    assert graph == {"core": set(), "scene": {"core"}, "a": {"scene"}, "b": {"scene"}}, graph
    assert compare(graph, picture, stages) == ([], [])
    # An edge CMake has and the picture lacks, and one the picture draws that CMake lacks.
    extra = parse_graph("obscura_core: obscura::flags\nobscura_scene: obscura::core\nobscura_a: obscura::scene;obscura::core\nobscura_b: obscura::scene\n")
    problems, _ = compare(extra, picture, stages)
    assert problems == ["missing from ARCHITECTURE.md: core <- a (CMake links a to core)"], problems
    fewer = parse_graph("obscura_core: obscura::flags\nobscura_scene: obscura::core\nobscura_a: obscura::scene\nobscura_b:\n")
    problems, _ = compare(fewer, picture, stages)
    assert problems == ["not in the CMake link graph: scene <- b (b does not link scene)"], problems
    # A stage absent from this build is noted, not failed.
    partial = parse_graph("obscura_core: obscura::flags\nobscura_scene: obscura::core\nobscura_a: obscura::scene\n")
    problems, notes = compare(partial, picture, stages)
    assert problems == [] and notes == ["note: b is not configured in this build; its edges are not checked"], (problems, notes)
    assert stage_of("obscura") == "apps" and stage_of("obscura_python") == "python" and stage_of("obscura::flags") is None
    for bad in ("%s\n```\ncore <- \n```\n" % MARKER, "```\ncore <- scene\n```\n", "%s\n```\ncore <- scene\n" % MARKER):
        try:
            parse_picture(bad)
        except ValueError:
            continue
        raise AssertionError("accepted a malformed picture: %r" % bad)
    print("check_architecture self-test: ok")
    return 0


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--graph", default=os.path.join(root, "build", "link_graph.txt"))
    ap.add_argument("--doc", default=os.path.join(root, "ARCHITECTURE.md"))
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    try:
        with open(args.graph) as f:
            graph = parse_graph(f.read())
        with open(args.doc) as f:
            picture, stages = parse_picture(f.read())
    except (OSError, ValueError) as e:
        print("check_architecture: %s" % e, file=sys.stderr)
        return 1
    problems, notes = compare(graph, picture, stages)
    for n in notes:
        print(n)
    if problems:
        print("ARCHITECTURE.md's dependency picture differs from the CMake link graph (%s):" % args.graph)
        for p in problems:
            print("  " + p)
        return 1
    edges = sum(len(v) for v in graph.values())
    print("ARCHITECTURE.md's dependency picture is the CMake link graph (%d stages, %d edges)" % (len(graph), edges))
    return 0


if __name__ == "__main__":
    sys.exit(main())
