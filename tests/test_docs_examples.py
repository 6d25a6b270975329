"""The README's Python blocks and the docstring examples of the package run as written."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import forcehet

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks(text: str) -> list:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_has_python_blocks():
    assert len(_python_blocks(README.read_text())) >= 1


@pytest.mark.parametrize("index", range(len(_python_blocks(README.read_text()))))
def test_readme_python_block_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = _python_blocks(README.read_text())[index]
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "__readme__"})
    assert capsys.readouterr().out.strip(), "a README example that prints nothing shows nothing"


def _modules_with_examples() -> list:
    names = []
    for info in pkgutil.walk_packages(forcehet.__path__, "forcehet."):
        if info.name.startswith("forcehet._core"):
            continue
        source = importlib.util.find_spec(info.name).origin or ""
        if source.endswith(".py") and ">>> " in Path(source).read_text():
            names.append(info.name)
    return names


@pytest.mark.parametrize("name", _modules_with_examples())
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
