"""The documentation's Python, executed: the quickstart prints what docs/guide/python.md shows,
and the page's Python blocks run against the installed package."""

import subprocess
import sys

ROOT = __import__("conftest").ROOT
DOC = ROOT / "docs" / "guide" / "python.md"
MARKER = "<!-- quickstart output: checked by crates/nanoservo-py/tests/test_docs.py -->"

# lines whose text depends on the optional packages installed (python-control, matplotlib)
OPTIONAL = (
    "  python-control:",
    "  IdentifiedModel.to_control() needs python-control",
    "wrote quickstart.png",
    "matplotlib not installed",
)


def fenced_blocks(text, tag):
    """The bodies of the fenced blocks tagged `tag`, in order."""
    blocks, body, inside = [], [], None
    for line in text.splitlines():
        if inside is None and line.startswith("```"):
            inside = line[3:].strip()
            body = []
        elif inside is not None and line.strip() == "```":
            if inside == tag:
                blocks.append("\n".join(body))
            inside = None
        elif inside is not None:
            body.append(line)
    return blocks


def documented_output():
    """The block after the marker on the Python page."""
    text = DOC.read_text(encoding="utf-8")
    assert text.count(MARKER) == 1, f"{DOC}: the marker of the quickstart's output"
    rest = text[text.index(MARKER) + len(MARKER):].lstrip("\n")
    assert rest.startswith("```text\n"), f"{DOC}: a ```text block after the marker"
    body = rest[len("```text\n"):]
    return body[: body.index("\n```")].split("\n")


def kept(lines):
    return [line for line in lines if not line.startswith(OPTIONAL)]


def test_quickstart_prints_what_the_docs_show(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "quickstart.py")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert out.returncode == 0, out.stderr
    printed, shown = kept(out.stdout.splitlines()), kept(documented_output())
    assert printed == shown, (
        "docs/guide/python.md shows another output than examples/python/quickstart.py prints; "
        "it prints:\n" + out.stdout
    )


def test_the_python_page_runs():
    """Every ```python block of the page, in order, in one namespace (a block whose first line
    is `# not run: ...` is skipped): the keywords and attributes it shows exist."""
    blocks = [
        b
        for b in fenced_blocks(DOC.read_text(encoding="utf-8"), "python")
        if not b.lstrip().startswith("# not run")
    ]
    assert blocks, f"{DOC} has no Python block"
    namespace = {}
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), namespace)
