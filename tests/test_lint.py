"""The code is lint-clean (ruff, configured in pyproject.toml), so the README's one test command covers it."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_code_is_ruff_formatted():
    # the compiled kernels keep their hand layout ([tool.ruff.format] exclude in pyproject.toml)
    result = subprocess.run(
        [sys.executable, "-m", "ruff", "format", "--check", "stickslip_ctrl", "tests", "benchmarks"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_ruff_finds_nothing():
    result = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "stickslip_ctrl", "tests", "benchmarks"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_no_simulator_function_is_longer_than_80_lines():
    # the simulator's pieces stay readable at once (the kernel's step is split into its parts)
    import ast

    long = []
    for path in sorted((ROOT / "stickslip_ctrl" / "simulate").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 80:
                long.append(f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not long, long
