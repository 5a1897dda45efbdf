#!/usr/bin/env python3
"""Generates the Python stubs of granular's gRPC API from the repository's proto/ folder.

    python3 clients/python/generate_stubs.py          # into clients/python/granular_client/_proto

Uses the system protoc with grpc_python_plugin (Debian: protobuf-compiler,
protobuf-compiler-grpc). Debian's python3-grpc-tools is not used: its bundled protoc cannot
compile proto3 `optional` fields, which the study message has.

The generated modules live inside the package (granular_client._proto) and their imports are
rewritten to point there. Generated as protoc lays them out (a top-level `granular`, `google.rpc`
and `grpc.health` package), a folder named `grpc` on the path would shadow the grpcio package,
and a second `google` folder would fight the protobuf package for the `google` namespace.

Runs again only when a .proto file is newer than the stubs (or with --force); setup.py calls it
when the package is built, the test command before the tests.
"""
from __future__ import annotations

import argparse
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
DEFAULT_PROTO_ROOT = HERE.parent.parent / "proto"
DEFAULT_OUT = HERE / "granular_client" / "_proto"

# The .proto files the client needs, relative to the proto root. The WorkerService is in
# service.proto too; the client package does not wrap it.
PROTOS = [
    "granular/v1/study.proto",
    "granular/v1/service.proto",
    "google/rpc/status.proto",
    "google/rpc/error_details.proto",
    "grpc/health/v1/health.proto",
]
# The generated packages whose imports are moved under granular_client._proto. google.protobuf
# is not among them: it is the protobuf runtime's own.
PACKAGES = ["granular.v1", "google.rpc", "grpc.health.v1"]
STAMP = "_generated_from.txt"


def _rewrite_imports(text: str) -> str:
    pattern = r"^from (" + "|".join(re.escape(p) for p in PACKAGES) + r") import "
    return re.sub(pattern, r"from granular_client._proto.\1 import ", text, flags=re.MULTILINE)


def _is_fresh(proto_root: pathlib.Path, out: pathlib.Path) -> bool:
    stamp = out / STAMP
    if not stamp.exists():
        return False
    if stamp.read_text() != _stamp_text(proto_root):
        return False
    newest = max((proto_root / p).stat().st_mtime for p in PROTOS)
    return stamp.stat().st_mtime >= newest


def _stamp_text(proto_root: pathlib.Path) -> str:
    return "\n".join(PROTOS) + "\n"


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise SystemExit(
            f"generate_stubs: {name} not found on PATH (Debian: apt-get install "
            "protobuf-compiler protobuf-compiler-grpc)"
        )
    return path


def generate(proto_root: pathlib.Path = DEFAULT_PROTO_ROOT, out: pathlib.Path = DEFAULT_OUT,
             force: bool = False) -> bool:
    """Writes the stubs into `out`; returns False when they were already up to date."""
    proto_root = proto_root.resolve()
    missing = [p for p in PROTOS if not (proto_root / p).is_file()]
    if missing:
        raise SystemExit(f"generate_stubs: {proto_root} lacks {', '.join(missing)}")
    if not force and _is_fresh(proto_root, out):
        return False
    protoc = _tool("protoc")
    plugin = _tool("grpc_python_plugin")
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = pathlib.Path(tmp)
        cmd = [protoc, f"-I{proto_root}", f"--python_out={tmp}", f"--grpc_python_out={tmp}",
               f"--plugin=protoc-gen-grpc_python={plugin}", *PROTOS]
        result = subprocess.run(cmd, capture_output=True, text=True)
        if result.returncode != 0:
            raise SystemExit(f"generate_stubs: protoc failed ({result.returncode}):\n"
                             f"{result.stderr}")
        # Written into a fresh folder then moved in, so a failed run leaves the old stubs.
        staged = out.parent / (out.name + ".new")
        shutil.rmtree(staged, ignore_errors=True)
        staged.mkdir(parents=True)
        for src in sorted(tmp_path.rglob("*.py")):
            rel = src.relative_to(tmp_path)
            dst = staged / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            dst.write_text(_rewrite_imports(src.read_text()))
        for folder in [staged, *(p for p in staged.rglob("*") if p.is_dir())]:
            (folder / "__init__.py").touch()
        (staged / STAMP).write_text(_stamp_text(proto_root))
        shutil.rmtree(out, ignore_errors=True)
        staged.rename(out)
    return True


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--proto-root", type=pathlib.Path, default=DEFAULT_PROTO_ROOT,
                        help="folder holding granular/v1/*.proto (default: the repository's)")
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT,
                        help="package folder to write (default: granular_client/_proto)")
    parser.add_argument("--force", action="store_true", help="regenerate even if up to date")
    args = parser.parse_args(argv)
    wrote = generate(args.proto_root, args.out, args.force)
    print(f"generate_stubs: {'wrote' if wrote else 'up to date:'} {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
