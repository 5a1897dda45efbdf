#!/usr/bin/env python3
"""Generates the Python stubs of granular's gRPC API from the repository's proto/ folder.

    python3 clients/python/generate_stubs.py       # into clients/python/granular_client/_proto

Uses the system protoc with grpc_python_plugin (Debian: protobuf-compiler,
protobuf-compiler-grpc; /usr/bin first). Debian's python3-grpc-tools is not used: its bundled
protoc cannot compile proto3 `optional` fields, which the study message has.

Where the generated code goes, and why:
- Inside the package, as granular_client._proto, with the imports rewritten to point there.
  Laid out as protoc writes them (a top-level `granular`, `google.rpc` and `grpc.health`
  package), a folder named `grpc` on the path would shadow the grpcio package, and a second
  `google` folder would fight the protobuf package for the `google` namespace.
- The standard protos the client needs besides the service's own (google/rpc/status.proto,
  google/rpc/error_details.proto, grpc/health/v1/health.proto) are compiled from renamed
  copies: another file of the same name (googleapis-common-protos, grpcio-status and
  grpcio-health-checking ship the full upstream ones) could not join protobuf's descriptor pool
  beside ours, and importing both would fail. The copies get a private file name and package
  (`granular_client_vendor....`); the wire format does not depend on either, so the error
  details are matched by the type name in their Any (errors.py) and the health check is called
  by its method path (client.py). Only messages are generated from them.

Runs again only when the protos, the protoc or this script changed (a hash of them is kept
beside the stubs), or with --force. setup.py runs it when the package is built, the tests
before they start.
"""
from __future__ import annotations

import argparse
import hashlib
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
PROTO_ROOT = HERE.parent.parent / "proto"
OUT = HERE / "granular_client" / "_proto"

# The service's own protos, compiled as they are (messages and gRPC stubs). The WorkerService
# is in service.proto too; the client package does not wrap it.
OWN = ["granular/v1/study.proto", "granular/v1/service.proto"]
# Standard protos compiled from renamed copies: file -> (the copy's file name, its package).
VENDORED = {
    "google/rpc/status.proto": ("vendor/google/rpc/status.proto",
                                "granular_client_vendor.rpc"),
    "google/rpc/error_details.proto": ("vendor/google/rpc/error_details.proto",
                                       "granular_client_vendor.rpc"),
    "grpc/health/v1/health.proto": ("vendor/grpc/health/v1/health.proto",
                                    "granular_client_vendor.health"),
}
# The Python packages of the generated modules, whose imports move under granular_client._proto.
# google.protobuf is not among them: it is the protobuf runtime's own.
PACKAGES = ["granular.v1", "vendor.google.rpc", "vendor.grpc.health.v1"]
STAMP = "_generated_from.txt"


def _tool(name: str) -> str:
    system = pathlib.Path("/usr/bin") / name  # Debian's, which matches its python3-protobuf
    path = str(system) if system.is_file() else shutil.which(name)
    if path is None:
        raise SystemExit(f"generate_stubs: {name} not found (Debian: apt-get install "
                         "protobuf-compiler protobuf-compiler-grpc)")
    return path


def _vendored_text(text: str, package: str) -> str:
    renamed, count = re.subn(r"^package\s+[\w.]+\s*;", f"package {package};", text,
                             flags=re.MULTILINE)
    if count != 1:
        raise SystemExit("generate_stubs: a vendored proto has no single package line")
    # Only messages: a service here would be generated with the renamed package in its path.
    return re.sub(r"^service\s+\w+\s*\{.*?^\}", "", renamed, flags=re.MULTILINE | re.DOTALL)


def _stamp(proto_root: pathlib.Path, protoc: str, plugin: str) -> str:
    digest = hashlib.sha256()
    for rel in [*OWN, *VENDORED]:
        digest.update(rel.encode() + b"\0" + (proto_root / rel).read_bytes() + b"\0")
    digest.update(pathlib.Path(__file__).read_bytes())
    version = subprocess.run([protoc, "--version"], capture_output=True, text=True).stdout
    digest.update(f"{protoc}\0{version}\0{plugin}".encode())
    return f"{digest.hexdigest()}  protos, generator and {version.strip()}\n"


def _rewrite_imports(text: str) -> str:
    pattern = r"^from (" + "|".join(re.escape(p) for p in PACKAGES) + r") import "
    return re.sub(pattern, r"from granular_client._proto.\1 import ", text, flags=re.MULTILINE)


def generate(proto_root: pathlib.Path = PROTO_ROOT, force: bool = False) -> bool:
    """Writes the stubs into granular_client/_proto; False when they were up to date."""
    proto_root = proto_root.resolve()
    missing = [p for p in [*OWN, *VENDORED] if not (proto_root / p).is_file()]
    if missing:
        raise SystemExit(f"generate_stubs: {proto_root} lacks {', '.join(missing)}")
    protoc, plugin = _tool("protoc"), _tool("grpc_python_plugin")
    stamp = _stamp(proto_root, protoc, plugin)
    stamp_file = OUT / STAMP
    if not force and stamp_file.is_file() and stamp_file.read_text() == stamp:
        return False
    with tempfile.TemporaryDirectory() as tmp:
        src, gen = pathlib.Path(tmp) / "src", pathlib.Path(tmp) / "gen"
        for rel in OWN:
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(proto_root / rel, src / rel)
        for rel, (copy, package) in VENDORED.items():
            (src / copy).parent.mkdir(parents=True, exist_ok=True)
            (src / copy).write_text(_vendored_text((proto_root / rel).read_text(), package))
        gen.mkdir()
        common = [protoc, f"-I{src}", f"--python_out={gen}"]
        for cmd in ([*common, f"--grpc_python_out={gen}",
                     f"--plugin=protoc-gen-grpc_python={plugin}", *OWN],
                    [*common, *(copy for copy, _ in VENDORED.values())]):
            result = subprocess.run(cmd, capture_output=True, text=True)
            if result.returncode != 0:
                raise SystemExit(f"generate_stubs: protoc failed ({result.returncode}):\n"
                                 f"{result.stderr}")
        # Assembled in a fresh folder beside the old one, then swapped in: a failed run leaves
        # the old stubs, and two runs at once do not write into the same folder.
        staged = pathlib.Path(tempfile.mkdtemp(prefix="_proto.", dir=OUT.parent))
        for path in sorted(gen.rglob("*.py")):
            dst = staged / path.relative_to(gen)
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.write_text(_rewrite_imports(path.read_text()))
        for folder in [staged, *(p for p in staged.rglob("*") if p.is_dir())]:
            (folder / "__init__.py").touch()
        (staged / STAMP).write_text(stamp)
        old = OUT.parent / f"{staged.name}.old"
        try:
            if OUT.exists():
                OUT.rename(old)
            staged.rename(OUT)
        except OSError:
            # Another run swapped its stubs in meanwhile: keep them if they are these.
            if not ((OUT / STAMP).is_file() and (OUT / STAMP).read_text() == stamp):
                raise
            shutil.rmtree(staged, ignore_errors=True)
        shutil.rmtree(old, ignore_errors=True)
    return True


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--proto-root", type=pathlib.Path, default=PROTO_ROOT,
                        help="folder holding granular/v1/*.proto (default: the repository's)")
    parser.add_argument("--force", action="store_true", help="regenerate even if up to date")
    args = parser.parse_args(argv)
    wrote = generate(args.proto_root, args.force)
    print(f"generate_stubs: {'wrote' if wrote else 'up to date:'} {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
