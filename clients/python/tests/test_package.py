"""The package installs with pip from the repository and works from the installed copy."""
from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap

from conftest import REPO


def test_pip_installs_the_package_with_its_stubs(tmp_path, service):
    # A copy of the repository's client and protos, without generated stubs, so the install
    # must generate them itself (and the source tree is left as it was).
    source = tmp_path / "repo"
    shutil.copytree(REPO / "proto", source / "proto")
    shutil.copytree(REPO / "clients" / "python", source / "clients" / "python",
                    ignore=shutil.ignore_patterns("_proto", "build", "*.egg-info", "__pycache__",
                                                  ".pytest_cache"))
    venv = tmp_path / "venv"
    # Debian's grpcio and protobuf come from the system; nothing is downloaded.
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                   check=True)
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--no-index",
                          "--no-build-isolation", "--no-deps", "--quiet",
                          str(source / "clients" / "python")], capture_output=True, text=True)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    script = textwrap.dedent(f"""
        import granular_client as gc
        assert "site-packages" in gc.__file__, gc.__file__
        with gc.Client({service!r}) as c:
            print(c.health(), gc.__version__)
    """)
    run = subprocess.run([str(venv / "bin" / "python"), "-c", script], capture_output=True,
                         text=True, cwd=tmp_path, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["SERVING", "0.1.0"]


def test_missing_stubs_are_explained(tmp_path):
    package = tmp_path / "granular_client"
    shutil.copytree(REPO / "clients" / "python" / "granular_client", package,
                    ignore=shutil.ignore_patterns("_proto", "__pycache__"))
    run = subprocess.run([sys.executable, "-c", "import granular_client"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert run.returncode != 0
    assert "generate_stubs.py" in run.stderr


_OTHER_PROTOS = """
from google.protobuf import descriptor_pb2, descriptor_pool

# The standard files as another library ships them (googleapis-common-protos,
# grpcio-health-checking): same names, other contents than the client's.
for name, package, message in [("google/rpc/status.proto", "google.rpc", "Status"),
                               ("google/rpc/error_details.proto", "google.rpc", "BadRequest"),
                               ("grpc/health/v1/health.proto", "grpc.health.v1",
                                "HealthCheckRequest")]:
    f = descriptor_pb2.FileDescriptorProto(name=name, package=package, syntax="proto3")
    f.options.go_package = "example.org/other"
    m = f.message_type.add(name=message)
    m.field.add(name="code", number=1, type=descriptor_pb2.FieldDescriptorProto.TYPE_INT32,
                label=descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL)
    descriptor_pool.Default().AddSerializedFile(f.SerializeToString())
"""


def test_the_client_lives_beside_the_standard_protos_of_other_libraries(service):
    # Both orders: the other library first, and the client first.
    use = f"import granular_client as gc\nassert gc.Client({service!r}).health() == 'SERVING'\n"
    for script in (_OTHER_PROTOS + use, use + _OTHER_PROTOS):
        run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                             cwd=REPO / "clients" / "python", timeout=60)
        assert run.returncode == 0, run.stderr
