#!/usr/bin/env python3
"""Lists the longest function definitions in C++ sources, signature line to closing brace.

Usage: tools/function_lengths.py [--top N] [--max LINES] [PATH ...]   (default: src/)
With --max, exits 1 when a function is longer than LINES lines. A heuristic scanner (comments,
strings and preprocessor lines are blanked, then braces are matched); it counts a function's lines
from the first line of its signature to its closing brace, lambdas inside it included.
"""

import argparse
import pathlib
import re
import sys

CONTROL = re.compile(r"\b(if|for|while|switch|catch|do|else|return)\b")
SCOPE = re.compile(r"\b(namespace|class|struct|union|enum)\b")


def blank(text):
    """The text with comments, string and character literals and preprocessor lines as spaces."""
    out = []
    i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i) or (c == "#" and (i == 0 or text[i - 1] == "\n")):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(" " * (j + 1 - i))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    """(name, first line, line count) of each function definition at namespace or class scope."""
    text = blank(path.read_text())
    found = []
    stack = []  # one entry per open brace: "scope", "function" or "other"
    head_start = 0  # offset where the current declaration's text began
    for i, c in enumerate(text):
        if c in ";}":
            if c == "}" and stack:
                kind, name, start = stack.pop()
                if kind == "function":
                    first = text.count("\n", 0, start) + 1
                    last = text.count("\n", 0, i) + 1
                    found.append((name, first, last - first + 1))
            head_start = i + 1
        elif c == "{":
            head = text[head_start:i]
            in_function = any(kind != "scope" for kind, _, _ in stack)
            stripped = head.strip()
            kind = "other"
            name = ""
            if not in_function:
                if SCOPE.search(stripped.split("(")[0]) and "(" not in stripped.split(":")[0]:
                    kind = "scope"
                elif "(" in stripped and not CONTROL.match(stripped) and not stripped.endswith("="):
                    m = re.search(r"([\w:~<>=!+\-*/\[\]]+)\s*\(", stripped)
                    if m:
                        kind = "function"
                        name = m.group(1)
                elif stripped.startswith("extern"):
                    kind = "scope"
            start = head_start + (len(head) - len(head.lstrip()))
            stack.append((kind, name, start))
            head_start = i + 1
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", default=["src"])
    parser.add_argument("--top", type=int, default=10)
    parser.add_argument("--max", type=int, default=0)
    args = parser.parse_args()
    rows = []
    for root in args.paths:
        root = pathlib.Path(root)
        files = [root] if root.is_file() else sorted(
            p for p in root.rglob("*") if p.suffix in (".cc", ".h"))
        for path in files:
            rows += [(lines, f"{path}:{first}", name) for name, first, lines in functions(path)]
    rows.sort(reverse=True)
    for lines, where, name in rows[: args.top]:
        print(f"{lines:5d}  {where}  {name}")
    if args.max and rows and rows[0][0] > args.max:
        over = sum(1 for row in rows if row[0] > args.max)
        print(f"{over} function(s) longer than {args.max} lines", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
