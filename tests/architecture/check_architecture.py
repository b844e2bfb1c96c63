#!/usr/bin/python3
"""docs/architecture.md against CMake: the arrows of the page's diagram (a mermaid flowchart,
`A --> B`: B links A) must be exactly the links between the project's own targets that CMake
has (build/architecture/links.txt, written at configure time by cmake/MssfemArchitecture.cmake),
every target must be in the diagram and in the table of folders, and every folder of the source
tree with a CMakeLists.txt must be in that table.

    check_architecture.py SOURCE_DIR LINKS_FILE

Exits 1 naming every difference."""
import os
import re
import sys

NODE = re.compile(r'([A-Za-z_][A-Za-z0-9_]*)(?:\["([^"]+)"\])?')


def diagram(text):
    """(targets, {(from, to)}) of the first ```mermaid block."""
    m = re.search(r"```mermaid\n(.*?)```", text, re.S)
    if not m:
        raise SystemExit("docs/architecture.md: no ```mermaid diagram")
    labels, edges = {}, set()
    for line in m.group(1).splitlines():
        line = line.split("%%")[0].strip()
        if not line or line.startswith(("flowchart", "graph", "classDef", "class ", "style")):
            continue
        parts = [p.strip() for p in line.split("-->")]
        ids = []
        for p in parts:
            n = NODE.fullmatch(p)
            if not n:
                raise SystemExit(f"docs/architecture.md: cannot read diagram line '{line}'")
            ids.append(n.group(1))
            if n.group(2):
                labels[n.group(1)] = n.group(2)
        for a, b in zip(ids, ids[1:]):
            edges.add((a, b))
    name = lambda i: labels.get(i, i)
    targets = {name(i) for e in edges for i in e} | set(labels.values())
    return targets, {(name(a), name(b)) for a, b in edges}


def cmake_links(path):
    targets, edges = set(), set()
    with open(path, encoding="utf-8") as f:
        for line in f:
            if ": " not in line:
                continue
            t, links = line.split(": ", 1)
            t = t.strip()
            if t.startswith("mssfem") or t == "bench_distributed":
                targets.add(t)
                for l in links.split():
                    edges.add((l, t))
    return targets, edges


def folder_table(text):
    """{folder: cell of targets} of the table whose header starts with | folder |."""
    rows, inside = {}, False
    for line in text.splitlines():
        if line.startswith("| folder |"):
            inside = True
            continue
        if inside:
            if not line.startswith("|"):
                break
            cells = [c.strip() for c in line.strip("|").split("|")]
            if cells and not set(cells[0]) <= set("-: "):
                rows[cells[0].strip("`").rstrip("/")] = cells[1] if len(cells) > 1 else ""
    return rows


def main():
    src, links = sys.argv[1], sys.argv[2]
    with open(os.path.join(src, "docs/architecture.md"), encoding="utf-8") as f:
        text = f.read()
    d_targets, d_edges = diagram(text)
    c_targets, c_edges = cmake_links(links)
    problems = []
    for a, b in sorted(c_edges - d_edges):
        problems.append(f"CMake links {a} into {b}; the diagram has no arrow {a} --> {b}")
    for a, b in sorted(d_edges - c_edges):
        problems.append(f"the diagram's arrow {a} --> {b}: CMake does not link {a} into {b}")
    for t in sorted(c_targets - d_targets):
        problems.append(f"target {t} is not in the diagram")
    folders = folder_table(text)
    listed = " ".join(folders.values())
    for t in sorted(c_targets):
        if f"`{t}`" not in listed:
            problems.append(f"target {t} is in no row of the table of folders")
    for entry in sorted(os.listdir(src)):
        if os.path.isfile(os.path.join(src, entry, "CMakeLists.txt")) and entry not in folders:
            problems.append(f"folder {entry}/ is not in the table of folders")
    for p in problems:
        print("architecture:", p)
    print(f"architecture: {len(c_targets)} targets, {len(c_edges)} links, "
          f"{len(problems)} differences from docs/architecture.md")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
