"""Builds granular_client with its gRPC stubs generated from the repository's proto/ folder
(generate_stubs.py); the metadata is in pyproject.toml."""
import pathlib
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import generate_stubs  # noqa: E402


class BuildWithStubs(build_py):
    def run(self):
        generate_stubs.generate()
        # The stubs are packages of their own under granular_client._proto.
        self.packages = sorted(set(self.packages) | {
            ".".join(p.relative_to(HERE).parts)
            for p in (HERE / "granular_client" / "_proto").rglob("__init__.py")
            for p in [p.parent]})
        super().run()


setup(cmdclass={"build_py": BuildWithStubs})
