"""Shared fixtures: the `wfiris` CLI the bindings are checked against, and the CASIA-IrisV1 images.

The CLI is `$WFIRIS_BIN`, else the workspace's target/debug/wfiris (which `cargo test` builds), else built with
`cargo build --bin wfiris`. The eye images are ../shared/data/casia-iris-v1 beside the repository: tests that need
them skip with a reason outside CI and fail in CI (which sets CI=true), as the Rust tests do.
"""
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
CASIA = REPO.parent / "shared" / "data" / "casia-iris-v1"


@pytest.fixture(scope="session")
def cli():
    """A function running the wfiris CLI with arguments and returning its stdout."""
    exe = os.environ.get("WFIRIS_BIN")
    if not exe:
        exe = REPO / "target" / "debug" / "wfiris"
        if not exe.exists():
            subprocess.run(["cargo", "build", "--quiet", "--bin", "wfiris"], cwd=REPO, check=True)
    exe = str(exe)

    def run(*args):
        done = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run


@pytest.fixture(scope="session")
def casia():
    """The CASIA-IrisV1 folder (60 eyes × 7 images)."""
    if not CASIA.is_dir():
        if os.environ.get("CI") == "true":
            pytest.fail(f"{CASIA} is missing; CI needs ../shared beside the repository")
        pytest.skip(f"{CASIA} is not here: the real-eye tests need ../shared beside the repository")
    return CASIA
