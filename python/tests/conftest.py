"""Shared fixtures: the repository's demo cloud and the built CLI binary to compare against."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DEMO = ROOT / "assets" / "demo" / "006_mustard_bottle.ply"


def cli_binary() -> pathlib.Path:
    """`$RCVGRASP_BIN`, else the release binary in `$CARGO_TARGET_DIR` or `target/`."""
    if "RCVGRASP_BIN" in os.environ:
        return pathlib.Path(os.environ["RCVGRASP_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "rcvgrasp"


@pytest.fixture(scope="session")
def cli():
    """Runs `rcvgrasp ARGS…`; fails (never skips) when the binary is not built."""
    exe = cli_binary()
    assert exe.is_file(), f"{exe} is missing: run `cargo build --release -p rcvgrasp` first"

    def run(*args):
        subprocess.run([str(exe), *map(str, args)], check=True, capture_output=True)

    return run


@pytest.fixture(scope="session")
def demo():
    import rcvgrasp

    return rcvgrasp.load(DEMO)
