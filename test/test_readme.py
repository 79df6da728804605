"""The README is a front door that stays true: short, and every path, package, document,
make target and command it names exists (read from the tree, the Makefile and the command
line's own parser; nothing is run)."""

import contextlib
import io
import os
import re

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
PKG = "shroudfan_sim"
MAX_LINES = 250

# a path-like token of the Layout block: a file with an extension, or a directory (name/)
_FILE = re.compile(r"^\.?[\w-]+(?:[./][\w-]+)*\.[A-Za-z]+$")
_DIR = re.compile(r"^[\w.-]+(?:/[\w.-]+)*/$")
_BARE_ROOT = re.compile(r"^[\w.-]+(?:/[\w.-]+)*$")  # LICENSE, Makefile, .ci/run on the first line


def _readme():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        return f.read()


def layout_block(text):
    """The fenced block under the '## Layout' heading."""
    m = re.search(r"^## Layout\s*\n.*?^```[^\n]*\n(.*?)^```", text, re.M | re.S)
    assert m, "the README has no fenced block under '## Layout'"
    return m.group(1)


def _tokens(line):
    """The words of a Layout line outside parentheses (which hold descriptions), with
    trailing punctuation removed."""
    while True:
        stripped = re.sub(r"\([^()]*\)", " ", line)
        if stripped == line:
            break
        line = stripped
    return [t.rstrip(",;:") for t in line.split()]


def layout_paths(block):
    """Every path the Layout block names, relative to the repository, with whether it is a
    directory.  Rules: a line at column 0 names entries of the repository (its first word,
    when a directory, is where its files are); an indented line whose first word is a
    directory opens a package of shroudfan_sim/ and the deeper-indented lines that follow
    list that package's files and subpackages (a line indented by 4 whose first word is a
    directory opens a subpackage of the package above); words that are not paths are
    descriptions."""
    out = []
    context = package = ""
    in_pkg = False
    first = True
    for raw in block.splitlines():
        if not raw.strip():
            continue
        indent = len(raw) - len(raw.lstrip(" "))
        toks = _tokens(raw)
        if not toks:
            continue
        if indent == 0:
            in_pkg = toks[0] == PKG + "/"
            if first and not toks[0].endswith("/"):
                # the top line: every word is an entry of the repository
                out += [(t, t.endswith("/")) for t in toks if _BARE_ROOT.match(t.rstrip("/"))]
                first = False
                continue
            first = False
            context = toks[0] if toks[0].endswith("/") else ""
            for t in toks:
                if _DIR.match(t) and (t == toks[0] or "/" not in t[:-1]):
                    out.append((t, True))  # a directory of the repository
                elif _FILE.match(t):
                    out.append((t if "/" in t else context + t, False))
            continue
        if not in_pkg:
            continue
        if indent <= 2 and _DIR.match(toks[0]):
            context = package = f"{PKG}/{toks[0]}"
            out.append((context, True))
            toks = toks[1:]
        elif indent <= 4 and _DIR.match(toks[0]):  # a subpackage of the package above
            context = package + toks[0]
            out.append((context, True))
            toks = toks[1:]
        for t in toks:
            if _DIR.match(t):
                out.append((context + t, True))
            elif _FILE.match(t):
                out.append((context + t, False))
    return out


def layout_packages(block):
    return [p for p, is_dir in layout_paths(block) if is_dir and p.startswith(PKG + "/")]


def text_paths(text):
    """shroudfan_sim/... paths anywhere in the README, and backticked paths whose first part
    is a package of shroudfan_sim/ (`sim/engine.py`) or a directory of the repository (not
    the virtual environment, which `make setup` creates)."""
    found = set(re.findall(r"(?<![\w/.-])(shroudfan_sim/[\w./-]*[\w/])", text))
    packages = {p.split("/")[1] for p in layout_packages(layout_block(text))}
    for tok in re.findall(r"`([\w.-]+/[\w./-]*)`", text):
        head = tok.split("/")[0]
        if head in packages:
            found.add(f"{PKG}/{tok}")
        elif head not in (PKG, ".venv") and os.path.isdir(os.path.join(ROOT, head)):
            found.add(tok)
    return sorted(found)


def missing(paths):
    """The (path, is_dir) entries the tree does not have."""
    bad = []
    for p, is_dir in paths:
        full = os.path.join(ROOT, p.rstrip("/"))
        if not (os.path.isdir(full) if is_dir else os.path.exists(full)):
            bad.append(p)
    return bad


def makefile_targets():
    with open(os.path.join(ROOT, "Makefile"), encoding="utf-8") as f:
        src = f.read()
    targets = set(re.findall(r"^([\w.-]+)\s*:(?!=)", src, re.M))
    for phony in re.findall(r"^\.PHONY\s*:(.*)$", src, re.M):
        targets |= set(phony.split())
    return targets - {".PHONY"}


def cli_subcommands():
    """The subcommands listed by `shroudfan-sim --help`, produced in-process."""
    from shroudfan_sim.cli import main as cli_main

    build = getattr(cli_main, "build_parser", None)
    if build is not None:
        text = build().format_help()
    else:  # the entry point prints the help and exits
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
            cli_main.main(["--help"])
        text = buf.getvalue()
    m = re.search(r"^positional arguments:\n(.*?)(?:^\S|\Z)", text, re.M | re.S)
    assert m, text
    return set(re.findall(r"^ {4}([a-z][\w-]*)(?: {2,}|$)", m.group(1), re.M))


# --- the tests ---------------------------------------------------------------------------------


def test_readme_is_short():
    n = len(_readme().splitlines())
    assert n <= MAX_LINES, f"README.md has {n} lines, at most {MAX_LINES}"


def test_layout_names_exist():
    paths = layout_paths(layout_block(_readme()))
    assert len(layout_packages(layout_block(_readme()))) >= 9, paths
    bad = missing(paths)
    assert not bad, f"the README's Layout names what the tree does not have: {bad}"


def test_paths_in_the_text_exist():
    paths = text_paths(_readme())
    assert any(p.startswith(PKG + "/") for p in paths)
    bad = missing([(p, p.endswith("/")) for p in paths])
    assert not bad, f"the README names paths the tree does not have: {bad}"


def test_linked_documents_exist():
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", _readme())
    local = [t for t in links if not re.match(r"^[a-z]+:", t)]
    assert any(re.match(r"^docs/[\w-]+\.md$", t) for t in local)
    bad = [t for t in local if not os.path.exists(os.path.join(ROOT, t))]
    assert not bad, f"the README links files that do not exist: {bad}"


def test_make_targets_exist():
    named = set(re.findall(r"(?:`|^ {4})make ([\w-]+)", _readme(), re.M))
    assert {"run", "test"} <= named, "the README must give `make run` and `make test`"
    bad = sorted(named - makefile_targets())
    assert not bad, f"the README names make targets the Makefile lacks: {bad}"


def test_cli_subcommands_exist():
    named = set(re.findall(r"shroudfan-sim ([a-z][\w-]*)", _readme()))
    assert named, "the README names no shroudfan-sim command"
    bad = sorted(named - cli_subcommands())
    assert not bad, f"the README names shroudfan-sim commands the parser lacks: {bad}"


def test_the_checks_can_fail():
    """The parsers find a name that is not there, and a Layout without the block fails."""
    block = "shroudfan_sim/\n  model/   hull.py no_such_module.py\n  no_such_pkg/  x.py\n"
    bad = missing(layout_paths(block))
    assert bad == [
        "shroudfan_sim/model/no_such_module.py",
        "shroudfan_sim/no_such_pkg/",
        "shroudfan_sim/no_such_pkg/x.py",
    ]
    with pytest.raises(AssertionError):
        layout_block("# no layout here\n")


def package_modules():
    """Every module and subpackage of shroudfan_sim/ (repository-relative paths)."""
    base = os.path.join(ROOT, PKG)
    out = []
    for d, dirs, files in os.walk(base):
        dirs[:] = [x for x in dirs if x != "__pycache__"]
        rel = os.path.relpath(d, ROOT).replace(os.sep, "/")
        if rel != PKG:
            out.append(rel + "/")
        out += [f"{rel}/{f}" for f in files if f.endswith(".py") and f != "__init__.py"]
    return sorted(out)


def test_layout_names_every_module():
    """The Layout is the tree: a module or package it does not name is a stale Layout."""
    named = {p.rstrip("/") for p, _ in layout_paths(layout_block(_readme()))}
    tree = package_modules()
    assert len(tree) > 40
    top = f"{PKG}/__main__.py"
    bad = [p for p in tree if p.rstrip("/") not in named and p != top]
    assert not bad, f"the README's Layout leaves out: {bad}"


def test_ros_md_hover_roots_are_the_models():
    """The hover roots docs/ros.md quotes are the model's (it quoted heave -0.14 where the
    model's is -0.325): each figure within its last printed digit."""
    from shroudfan_sim.model import stability, trim
    from shroudfan_sim.model.vehicle import Vehicle

    with open(os.path.join(ROOT, "docs", "ros.md"), encoding="utf-8") as f:
        text = " ".join(f.read().split())
    m = re.search(
        r"pairs with positive real part, ([\d.]+) \+- ([\d.]+)i and ([\d.]+) \+- ([\d.]+)i 1/s"
        r".*?stable heave \((-[\d.]+)\), pitch/roll subsidence \((-[\d.]+)\) and yaw "
        r"\((-[\d.]+)\) roots",
        text,
    )
    assert m, "the hover roots sentence of docs/ros.md is not found"
    v = Vehicle()
    _, found = stability.modes(v, trim.trim(v, trim.TrimCondition(speed=0.0)))
    modes = {md.name: md.eigenvalue for md in found if md.name != "conical"}
    conical = [md.eigenvalue for md in found if md.name == "conical"]  # sorted: -real
    quoted = [float(g) for g in m.groups()]
    model = [
        conical[0].real, abs(conical[0].imag), conical[1].real, abs(conical[1].imag),
        modes["Hv"].real, modes["P.S."].real, modes["Sp"].real,
    ]  # fmt: skip
    for q, x, g in zip(quoted, model, m.groups()):
        step = 10.0 ** -len(g.split(".")[1])
        assert abs(q - x) <= step, (g, x)
