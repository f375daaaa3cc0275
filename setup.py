"""The compiled contact kernel only: every other piece of metadata lives in pyproject.toml.

The C source's sha256 is embedded at build time, so skills.contact.compiled can tell a stale build
(the .c edited since) from a current one and fall back to the pure-Python path.
"""
import hashlib
from pathlib import Path

from setuptools import Extension, setup

SOURCE = "skills/contact/_peg_hole_kernel.c"
SHA256 = hashlib.sha256((Path(__file__).resolve().parent / SOURCE).read_bytes()).hexdigest()

setup(ext_modules=[Extension("skills.contact._peg_hole_kernel", [SOURCE], extra_compile_args=["-O2"],
                             define_macros=[("KERNEL_SOURCE_SHA256", f'"{SHA256}"')])])
