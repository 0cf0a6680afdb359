"""Shared fixtures: the CLI built from the same workspace (the reference for the figures)."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli_path():
    """`target/release/nanoservo` (or `$NANOSERVO_BIN`), built if missing."""
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    path = pathlib.Path(os.environ.get("NANOSERVO_BIN", target / "release" / "nanoservo"))
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "nanoservo"], cwd=ROOT, check=True)
    return path


@pytest.fixture(scope="session")
def cli(cli_path):
    """Run the CLI; with `--json`, its parsed document."""

    def run(*args):
        out = subprocess.run([str(cli_path), *map(str, args)], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout) if "--json" in args else out.stdout

    return run


@pytest.fixture(scope="session")
def records(tmp_path_factory, cli):
    """A chirp and a hysteresis record of the reference stage, written by the CLI."""
    d = tmp_path_factory.mktemp("records")
    cli("experiment", "chirp", "--out", d / "chirp.csv", "--duration", 4)
    cli("experiment", "hysteresis", "--out", d / "hyst.csv")
    return d
