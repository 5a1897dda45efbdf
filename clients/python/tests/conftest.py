"""Fixtures: a real granular-server and granular-worker on 127.0.0.1 with free ports and
temporary folders, from the build tree ($GRANULAR_BUILD_DIR, set by ctest; default build/)."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "clients" / "python"))  # the package straight from the source

import generate_stubs  # noqa: E402

generate_stubs.generate()  # the stubs of this tree's protos, regenerated if a .proto changed

import granular_client as gc  # noqa: E402

# The tests choose their own servers, tokens and CAs: settings of the caller's shell (as
# docs/service.md has users export them) must not reach the clients or the worker.
for _name in ("GRANULAR_SERVER", "GRANULAR_TOKEN", "GRANULAR_TOKEN_FILE", "GRANULAR_TLS_CA"):
    os.environ.pop(_name, None)


def build_dir() -> pathlib.Path:
    return pathlib.Path(os.environ.get("GRANULAR_BUILD_DIR", REPO / "build"))


def program(name: str) -> pathlib.Path:
    paths = {"server": "server/granular-server", "worker": "worker/granular-worker",
             "cli": "client/granular"}
    path = build_dir() / paths[name]
    if not path.is_file():
        pytest.fail(f"{path} is not built (cmake --build {build_dir()})")
    return path


class Process:
    """A program of the build tree, its log in a file, stopped with SIGTERM at the end."""

    def __init__(self, args: list[str], log: pathlib.Path):
        self.log = log
        self._log_file = open(log, "wb")
        self.proc = subprocess.Popen(args, stdout=self._log_file, stderr=subprocess.STDOUT)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log_file.close()


def wait_for_file(path: pathlib.Path, proc: Process, what: str, seconds: float = 20) -> str:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if path.exists() and path.read_text().strip():
            return path.read_text().strip()
        if proc.proc.poll() is not None:
            break
        time.sleep(0.05)
    raise RuntimeError(f"{what} did not start: {proc.log.read_text(errors='replace')[-2000:]}")


def start_server(folder: pathlib.Path, *extra: str) -> tuple[Process, str]:
    folder.mkdir(parents=True, exist_ok=True)
    port_file = folder / "port"
    server = Process([str(program("server")), "--listen", "127.0.0.1:0", "--port-file",
                      str(port_file), "--data", str(folder), *extra], folder / "server.log")
    port = wait_for_file(port_file, server, "granular-server")
    return server, f"127.0.0.1:{port}"


@pytest.fixture(scope="session")
def service(tmp_path_factory):
    """A server and one worker with two slots; yields the server's address."""
    folder = tmp_path_factory.mktemp("service")
    server, address = start_server(folder / "server")
    worker = Process([str(program("worker")), "serve", "--server", address, "--slots", "2",
                      "--work", str(folder / "worker"), "--id", "pytest-worker"],
                     folder / "worker.log")
    yield address
    worker.stop()
    server.stop()


@pytest.fixture(scope="session")
def client(service):
    with gc.Client(service, timeout=30) as c:
        yield c


def tiny_study(name: str, **overrides) -> dict:
    """A study of two runs (S = 0 and 0.5) of 60 grains: a few seconds each."""
    study = {"name": name, "case": "A", "sizeSpans": [0, 0.5], "lambdaMin": 1, "lambdaMax": 2,
             "particles": 60, "inertialNumber": 0.02, "targetStrain": 0.06, "seeds": [1],
             "output": {"outputEveryStrain": 0.005, "checkpointEveryStrain": 0.03}}
    study.update(overrides)
    return study


@pytest.fixture(scope="session")
def finished_study(client):
    """A tiny study run to its end; yields (study id, the progress events seen)."""
    submitted = client.submit(tiny_study("python client"))
    events: list[dict] = []
    final = client.watch(submitted["study"]["id"], progress=events.append, timeout=300)
    assert final["state"] == "SUCCEEDED", final
    return submitted["study"]["id"], events


def cli(service: str, *args: str) -> str:
    result = subprocess.run([str(program("cli")), "--server", service, *args],
                            capture_output=True, text=True, timeout=60)
    if result.returncode != 0:
        raise AssertionError(f"granular {' '.join(args)} exited {result.returncode}: "
                             f"{result.stderr}")
    return result.stdout
