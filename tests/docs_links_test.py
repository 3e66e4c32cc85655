#!/usr/bin/env python3
"""Every relative link in the project's Markdown, and every repository path
it names in backticks, exists (issue 40): a doc that points at a file that
moved is wrong, however true the rest of it is.

Usage: docs_links_test.py SOURCE_DIR
"""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1]).resolve()
# The project's own top directories: a backticked word under one of them is
# a path the reader is meant to find.
tops = ("src", "include", "tests", "scripts", "docs", "worlds", "bench", "config", "systemd", "drivers",
        "toolchains", "packaging", "man", "completions", "fuzz", ".ci")
link = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
code = re.compile(r"`([^`\s]+)`")
path_like = re.compile(r"^(?:\./)?(?:%s)/[\w./+-]*$" % "|".join(re.escape(t) for t in tops))

docs = sorted(p for p in root.rglob("*.md")
              if not any(part in ("build", "node_modules", ".git") for part in p.relative_to(root).parts))
failures = []
checked = 0
for doc in docs:
    text = doc.read_text(encoding="utf-8")
    fenced = False
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        where = f"{doc.relative_to(root)}:{number}"
        for target in link.findall(line):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue
            target = target.split("#", 1)[0]
            checked += 1
            if not (doc.parent / target).exists():
                failures.append(f"{where}: link to {target}, which does not exist")
        if fenced:
            continue
        for word in code.findall(line):
            word = re.sub(r":\d+(-\d+)?$", "", word.rstrip(".,;:"))
            if not path_like.match(word) or any(c in word for c in "*<>{}$"):
                continue
            checked += 1
            # Named from the repository's root, or (a doc's own neighbours)
            # from the doc's directory.
            if not (root / word).exists() and not (doc.parent / word).exists():
                failures.append(f"{where}: names {word}, which does not exist")

print(f"{len(docs)} Markdown files, {checked} links and paths checked")
for f in failures:
    print(f)
sys.exit(1 if failures else 0)
