"""The package's shape: layers point one way (import-linter), and every module stays small."""

import shutil
import subprocess
import sys
from pathlib import Path

from conftest import REPO

MAX_LINES = 300


def test_import_contracts_hold():
    lint = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert lint, "import-linter is installed with the dev extra"
    result = subprocess.run([lint], cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:]
    assert "0 broken" in result.stdout


def test_no_module_is_over_300_lines():
    long = {str(p.relative_to(REPO)): n for p in (REPO / "src" / "mts").rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, long
