"""Shared fixtures: the `vtrack` binary of this checkout (for comparisons with the CLI)."""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def vtrack_bin() -> str:
    """The CLI: $VTRACK_BIN, else target/release or target/debug of this checkout."""
    for c in [os.environ.get("VTRACK_BIN"), ROOT / "target/release/vtrack", ROOT / "target/debug/vtrack"]:
        if c and Path(c).exists():
            return str(c)
    found = shutil.which("vtrack")
    if found:
        return found
    pytest.fail("no vtrack binary: build it with cargo build -p vtrack-cli or set VTRACK_BIN")


def cli(bin_: str, *args: str, cwd: Path) -> str:
    out = subprocess.run([bin_, *args], cwd=cwd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout
