"""Every reading the code and the docs cite resolves: each "U<n>" has its section in docs/readings.md."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITED = re.compile(r"\bU(\d{1,2})\b")


def _sources():
    for pattern in ("arc_pin/**/*.py", "docs/*.md", "notebooks/*.ipynb", "tests/**/*.py", "README.md"):
        for path in ROOT.glob(pattern):
            if path.name != "readings.md" and path != Path(__file__).resolve():
                yield path, path.read_text(encoding="utf-8")


def test_every_cited_reading_has_a_section_and_no_citation_points_outside_the_repository():
    sections = set(re.findall(r"^### U(\d+)$", (ROOT / "docs" / "readings.md").read_text(), flags=re.M))
    cited, outside = {}, []
    for path, text in _sources():
        for n in CITED.findall(text):
            cited.setdefault(n, path.relative_to(ROOT))
        if re.search(r"\bDIGEST\b|\bUNCLEAR\b", text):
            outside.append(str(path.relative_to(ROOT)))
    assert cited, "the pattern finds no citation at all"
    missing = {f"U{n}": str(p) for n, p in cited.items() if n not in sections}
    assert not missing, f"readings cited but not in docs/readings.md: {missing}"
    assert not outside, f"citations of the seed's digest (not in the repository) in: {outside}"


def _python_blocks():
    for path in [*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]:
        text = path.read_text(encoding="utf-8")
        for m in re.finditer(r"^```python\n(.*?)^```", text, flags=re.M | re.S):
            yield f"{path.relative_to(ROOT)}:{text[: m.start()].count(chr(10)) + 1}", m.group(1)


def test_the_python_examples_of_the_docs_parse_and_their_imports_exist():
    import ast
    import importlib

    stale = []
    for where, code in _python_blocks():
        tree = ast.parse(code, filename=where)  # a syntax error fails here, naming the block
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("arc_pin"):
                if importlib.util.find_spec(node.module) is None:
                    stale.append(f"{where}: {node.module}")
                    continue
                mod = importlib.import_module(node.module)
                package = hasattr(mod, "__path__")
                for a in node.names:
                    sub = package and importlib.util.find_spec(f"{node.module}.{a.name}") is not None
                    if not (hasattr(mod, a.name) or sub):
                        stale.append(f"{where}: {node.module}.{a.name}")
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("arc_pin") and importlib.util.find_spec(a.name) is None:
                        stale.append(f"{where}: {a.name}")
    assert not stale, "the docs import names that do not exist:\n" + "\n".join(stale)
