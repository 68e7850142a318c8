"""Documentation stays true: the README's Python tour runs, and the glossary covers every symbol."""

import re
from pathlib import Path

import regensus as rs
from regensus.params import parameter_names

ROOT = Path(__file__).resolve().parents[1]


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), flags=re.S)


def test_readme_python_blocks_run():
    blocks = _python_blocks(ROOT / "README.md")
    assert blocks, "README has a Python tour"
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})


def test_nomenclature_lists_every_symbol():
    text = (ROOT / "docs" / "nomenclature.md").read_text(encoding="utf-8")
    missing = [n for n in [*parameter_names(), *rs.OUTPUTS] if f"`{n}`" not in text]
    assert not missing, f"docs/nomenclature.md lacks {missing}"
