#!/usr/bin/env python3
"""Checks the repository's Markdown docs against the repository itself.

Every relative link of README.md, docs/*.md, models/README.md and textures/README.md must name a file or
folder that exists and, with a #fragment, a heading of that file (GitHub's anchors); every repository path
written in backticks (`src/render/psf.h`, `tools/perf_table.py`, `src/render/psf.{h,cc}`) must exist.
Every page the code cites (docs/rendering.md#culling, never by a section number, in a comment of src/, tests/, python/, tools/,
scenes/, examples/ or cmake/) must exist, with that heading.
Prints one line per problem (file:line: what) and exits 1 when there is any, 0 otherwise.

Usage: tools/check_docs.py [REPO_ROOT]
"""

import pathlib
import re
import sys

DOCS = ["README.md", "docs/*.md", "models/README.md", "textures/README.md"]
# Folders whose paths the docs cite in backticks; a path under any other name is not checked.
PATH_ROOTS = ("src", "tools", "scenes", "tests", "python", "examples", "models", "textures", "docs",
              "cmake", ".ci")
LINK = re.compile(r"(?<!\!)\[[^\]]*\]\(([^)\s]+)\)|\!\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
PATH = re.compile(r"^(?:\./)?((?:%s)/[A-Za-z0-9_.{},/+-]*[A-Za-z0-9_}])$" % "|".join(
    re.escape(root) for root in PATH_ROOTS))
# A path that stands for many (a placeholder, a glob or an output file the docs name) is not checked.
PLACEHOLDER = re.compile(r"[<>*]|\.\.\.|…")


def github_anchor(heading):
    """The fragment GitHub gives a Markdown heading: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text, flags=re.UNICODE).replace(" ", "-")


def anchors_of(path, cache={}):
    if path not in cache:
        found, counts, in_fence = set(), {}, False
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.lstrip().startswith("```"):
                in_fence = not in_fence
            if in_fence or not line.startswith("#"):
                continue
            anchor = github_anchor(line.lstrip("#"))
            n = counts.get(anchor, 0)
            counts[anchor] = n + 1
            found.add(anchor if n == 0 else f"{anchor}-{n}")
        cache[path] = found
    return cache[path]


def expand_braces(path):
    match = re.search(r"\{([^{}]*)\}", path)
    if not match:
        return [path]
    return [expanded for option in match.group(1).split(",")
            for expanded in expand_braces(path[:match.start()] + option + path[match.end():])]


def check_link(root, doc, target):
    if re.match(r"^[a-z]+:", target):
        return None  # https:, mailto:: not checked here
    file_part, _, fragment = target.partition("#")
    linked = (doc.parent / file_part).resolve() if file_part else doc
    if not linked.exists():
        return f"link to {target}: no such file"
    if fragment and linked.suffix == ".md" and fragment not in anchors_of(linked):
        return f"link to {target}: {linked.relative_to(root)} has no heading #{fragment}"
    return None


def check_file(root, doc):
    problems, in_fence = [], False
    for number, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), start=1):
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
            continue
        if in_fence:
            continue
        for match in LINK.finditer(line):
            problem = check_link(root, doc, match.group(1) or match.group(2))
            if problem:
                problems.append(f"{doc.relative_to(root)}:{number}: {problem}")
        for span in CODE_SPAN.findall(line):
            path = PATH.match(span.strip())
            if not path or PLACEHOLDER.search(span):
                continue
            for expanded in expand_braces(path.group(1)):
                if not (root / expanded).exists():
                    problems.append(f"{doc.relative_to(root)}:{number}: {expanded}: no such path")
    return problems


CODE_DIRS = ("src", "tests", "python", "tools", "scenes", "examples", "cmake", ".ci")
CODE_SUFFIXES = {".md", ".h", ".cc", ".py", ".sh", ".yaml", ".xml", ".cmake", ".txt", ".in", ".sbatch", ""}
CITATION = re.compile(r"\bdocs/([\w.-]+\.md)(?:#([\w-]+))?( ?§ ?[0-9]+)?")


def cited_pages(root, path):
    """Problems with the docs/ pages one file cites by path, one line each."""
    relative = path.relative_to(root)
    try:
        text = path.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError):
        return []  # a binary file
    problems = []
    for number, line in enumerate(text.splitlines(), start=1):
        for match in CITATION.finditer(line):
            if line[:match.start()].endswith("]("):
                continue  # a Markdown link: check_file checks it
            page, fragment, section = match.groups(default="")
            cited = root / "docs" / page
            where = f"{relative}:{number}"
            if section:
                problems.append(f"{where}: cites docs/{page}{section}: cite a heading (#anchor)")
            elif not cited.exists():
                problems.append(f"{where}: cites docs/{page}: no such file")
            elif fragment and fragment not in anchors_of(cited):
                problems.append(f"{where}: cites docs/{page}#{fragment}: no such heading")
    return problems


def check_citations(root):
    """The docs/ pages cited by path from the docs and the code (test fixtures left out)."""
    files = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    files += [path for folder in CODE_DIRS for path in sorted((root / folder).rglob("*"))
              if path.is_file() and path.suffix in CODE_SUFFIXES
              and path.relative_to(root).parts[:2] != ("tests", "data")]
    return [problem for path in files if path.exists() for problem in cited_pages(root, path)]


def main(argv):
    root = pathlib.Path(argv[1] if len(argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
    root = root.resolve()
    docs = sorted({path for pattern in DOCS for path in root.glob(pattern)})
    if not docs:
        print(f"{root}: no docs found", file=sys.stderr)
        return 2
    problems = [problem for doc in docs for problem in check_file(root, doc)]
    problems += check_citations(root)
    for problem in problems:
        print(problem)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
