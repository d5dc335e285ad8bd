"""Every relative link in the README and the docs/ pages names a file that exists (and,
for a Markdown page, a heading it has). The Sphinx build checks the docs pages' own
cross-references too; the README is read on the repository host, not by Sphinx."""

import re
import unicodedata
from pathlib import Path
from urllib.parse import unquote

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)


def _slug(heading: str) -> str:
    """GitHub's (and MyST's myst_heading_anchors) anchor of a heading."""
    text = re.sub(r"`([^`]*)`", r"\1", heading.strip())
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text).lower()
    text = "".join(c for c in text if c in " -_" or unicodedata.category(c)[0] in "LN")
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    found, seen = set(), {}
    for heading in re.findall(r"^#{1,6}\s+(.*?)\s*#*\s*$", text, re.MULTILINE):
        slug = _slug(heading)
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        found.add(slug if n == 0 else f"{slug}-{n}")
    found.update(re.findall(r"^\(([\w-]+)\)=\s*$", text, re.MULTILINE))  # MyST labels
    found.update(re.findall(r"<a (?:name|id)=\"([^\"]+)\"", text))
    return found


def _links(page: Path):
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    text = re.sub(r"`[^`\n]*`", "", text)  # inline code is not a link
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        yield target


def test_the_pages_exist():
    assert (ROOT / "README.md").is_file() and len(PAGES) > 5


def test_every_relative_link_resolves():
    broken = []
    for page in PAGES:
        for target in _links(page):
            path, _, anchor = unquote(target).partition("#")
            file = (page.parent / path).resolve() if path else page
            where = f"{page.relative_to(ROOT)} -> {target}"
            if not file.exists():
                broken.append(f"{where}: no such file")
            elif page.is_relative_to(ROOT / "docs") and not file.is_relative_to(ROOT / "docs"):
                broken.append(f"{where}: a docs page may only link inside docs/")
            elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
                broken.append(f"{where}: no heading #{anchor}")
    assert not broken, "\n".join(broken)


def test_the_slugs_follow_the_host():
    assert (
        _slug("Obstacle avoidance in an unknown forest")
        == "obstacle-avoidance-in-an-unknown-forest"
    )
    assert _slug("`backend`: fused, modular") == "backend-fused-modular"
    assert _slug("Each airframe's own mission") == "each-airframes-own-mission"
    assert _slug("§17 Online planning (receding horizon)") == "17-online-planning-receding-horizon"


def test_the_project_speaks_of_itself_not_of_its_history():
    """No file refers to the tracker that planned the work (its numbered items and their targets)."""
    word = "iss" + "ue"  # spelled apart, so that this file does not match itself
    pattern = re.compile(rf"\b{word}s?\s+#?\d+|\bthe {word}'?s?\b|\b{word} tracker\b", re.I)
    found = []
    for folder in ("quad_drake", "tests", "examples", "benchmarks", "docs"):
        for path in sorted((ROOT / folder).rglob("*")):
            if path.suffix not in {".py", ".md", ".yaml", ".ipynb", ".txt"}:
                continue
            if any(
                part.startswith(("_build", "_autosummary", "__pycache__")) for part in path.parts
            ):
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if pattern.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    for n, line in enumerate((ROOT / "README.md").read_text(encoding="utf-8").splitlines(), 1):
        if pattern.search(line):
            found.append(f"README.md:{n}: {line.strip()}")
    assert not found, "\n".join(found)
