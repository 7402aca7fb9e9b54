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
