"""The codebase's layout and text: the checks a newcomer's reading relies on (docs/design.md, STYLE)."""

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "paperfold"

#: phrases that narrate the project's development instead of describing it (history lives in `git log`)
HISTORY = [
    r"\bissue \d+", r"\(issue", r"\bsessions?\b", r"\bit no longer\b", r"\bpreviously\b",
    r"\bformerly\b", r"\bearlier (?:version|code|machine)", r"\bthe old (?:code|loop|rule|version)", r"\bbefore the "
    r"(?:change|fix|merge|redesign)", r"\bwas \d[\d.,]* ?(?:[a-zA-Z%]+ )?(?:->|, now)", r"\b\d[\d.]* -> \d[\d.]* "
    r"(?:iterations|passes|s\b|min\b)", r"\bat commit\b", r"\bcommit [0-9a-f]{7,}\b", r"`[0-9a-f]{7,10}`",
]


def _texts():
    for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("**/*.md")), *sorted(PKG.rglob("*.py")),
              *sorted((ROOT / "workflow").rglob("*.smk")), *sorted((ROOT / "workflow").rglob("*.py")),
              *sorted((ROOT / "workflow").rglob("*.rst")), ROOT / "config.yaml", ROOT / "Makefile",
              *sorted((ROOT / "benchmarks").glob("*.py"))]:
        if p.is_file():
            yield p


def test_no_text_narrates_development_history():
    pat = re.compile("|".join(HISTORY), re.IGNORECASE)
    hits = []
    for p in _texts():
        for k, line in enumerate(p.read_text().splitlines(), 1):
            m = pat.search(line)
            if m:
                hits.append(f"{p.relative_to(ROOT)}:{k}: {m.group(0)!r} in {line.strip()[:100]}")
    assert not hits, "text that narrates history (describe the project as it is):\n" + "\n".join(hits)


def test_readme_is_a_short_guide_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    assert "make run" in text and "make test" in text
    for link in re.findall(r"\]\((docs/[^)#]+)", text):
        assert (ROOT / link).is_file(), f"README links to {link}, which does not exist"


def test_design_document_is_in_the_repository_and_cited_by_its_path():
    assert (ROOT / "docs" / "design.md").is_file()
    stale = [str(p.relative_to(ROOT)) for p in _texts() if re.search(r"(?<!docs/design\.md)(?<![/\w])DESIGN\.md",
                                                                   p.read_text())]
    assert not stale, f"cite docs/design.md, not DESIGN.md: {stale}"


def test_package_root_holds_only_cross_cutting_modules():
    root_modules = sorted(p.name for p in PKG.glob("*.py") if p.name != "__init__.py")
    assert len(root_modules) <= 8, root_modules


def test_tests_mirror_the_packages():
    packages = {p.name for p in PKG.iterdir() if (p / "__init__.py").is_file()}
    missing = [name for name in packages if not list((ROOT / "tests" / name).rglob("test_*.py"))]
    assert not missing, f"packages without tests/<package>/: {missing}"


def test_every_test_file_has_its_own_basename():
    # the test folders are not packages: pytest imports each file by its basename, and a second file of the same
    # name is an import error of the whole run
    names = [p.name for p in (ROOT / "tests").rglob("test_*.py")]
    assert sorted({n for n in names if names.count(n) > 1}) == []


def test_one_matplotlib_setup():
    uses = [f"{p.relative_to(ROOT)}:{k}" for p in PKG.rglob("*.py")
            for k, line in enumerate(p.read_text().splitlines(), 1) if "matplotlib.use(" in line]
    assert len(uses) == 1 and "figures/__init__.py" in uses[0], uses


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
    return out


def test_units_know_no_config_and_physics_loads_no_config():
    assert not {m for m in _imports(PKG / "defaults.py") if m.startswith("paperfold") or m == "pydantic"}
    assert {m for m in _imports(PKG / "units.py") if m.startswith("paperfold") or m == "pydantic"} <= {
        "paperfold.defaults"}
    code = ("import sys, paperfold.rod, paperfold.rod.sheet, paperfold.manifold.sampling; "
            "print(sorted(m for m in sys.modules if m in ('paperfold.config', 'pydantic')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]", r.stdout


def test_model_constants_are_named_once():
    """The penalty threshold and the table's friction are :mod:`paperfold.defaults` constants, not literals."""
    pat = re.compile(r"(?<![\w.])(0\.958|1\.137)(?![\d])|(?:mu_[sk]|friction)\w*[\"']?\s*[:=,]\s*[^=\n]*?(?<![\w.])"
                     r"0\.12(?![\d])")
    hits = [f"{p.relative_to(ROOT)}:{k}: {line.strip()[:90]}" for p in [*PKG.rglob("*.py"),
            *(ROOT / "workflow").rglob("*.py"), *(ROOT / "workflow").rglob("*.smk")]
            if p.name != "defaults.py" for k, line in enumerate(p.read_text().splitlines(), 1) if pat.search(line)]
    assert not hits, "\n".join(hits)
