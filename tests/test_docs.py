"""Every document a docstring or a message cites is a file of the repository."""

from __future__ import annotations

import re

from conftest import ROOT

SOURCE_FOLDERS = ("core", "maps", "planner", "pg", "cli", "wholebody", "benchmarks", "tests")
CITATION = re.compile(r"(?<![\w/.])((?:\.\./)?(?:shared/)?docs/[\w./-]+\.(?:md|png|txt))")


def cited_documents() -> dict[str, list[str]]:
    cited: dict[str, list[str]] = {}
    for folder in SOURCE_FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for match in CITATION.finditer(path.read_text()):
                cited.setdefault(match.group(1), []).append(str(path.relative_to(ROOT)))
    return cited


def test_the_code_cites_the_derivations():
    cited = cited_documents()
    assert {"docs/synthesis.md", "docs/mpc.md", "docs/ompl.md"} <= set(cited)


def test_every_cited_document_is_in_the_repository():
    missing = {name: where for name, where in cited_documents().items()
               if name.startswith(("shared/", "../")) or not (ROOT / name).is_file()}
    assert not missing, missing


def test_the_readme_links_only_files_of_the_repository():
    text = (ROOT / "README.md").read_text()
    for target in re.findall(r"\]\(([^)#:]+)\)", text):
        assert (ROOT / target).exists(), target
    assert "shared/" not in text
