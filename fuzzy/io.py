"""Reading and writing rule-base files (YAML natively, MATLAB .fis by extension)."""
from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import yaml
from pydantic import ValidationError

from fuzzy.engine import RuleBase
from fuzzy.errors import RuleBaseError
from fuzzy.spec import RuleBaseSpec, Variable

INSERTION_FILE = Path(__file__).with_name("insertion.yaml")


def load_spec(path: str | os.PathLike) -> RuleBaseSpec:
    """Read a rule base (.yaml/.yml, or .fis) into its validated model."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise RuleBaseError(f"cannot read rule base {path}: {exc.strerror}") from None
    if path.suffix.lower() == ".fis":
        from fuzzy.fis import spec_from_fis  # noqa: PLC0415 (fis imports io's helpers)

        return spec_from_fis(text, source=str(path))
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RuleBaseError(f"{path}: not valid YAML: {exc}") from None
    return spec_from_data(data, source=str(path))


def spec_from_data(data: object, source: str = "rule base") -> RuleBaseSpec:
    try:
        return RuleBaseSpec.model_validate(data)
    except ValidationError as exc:
        lines = [f"{'.'.join(map(str, e['loc'])) or '(top)'}: {e['msg']}" for e in exc.errors()]
        raise RuleBaseError(f"{source}: invalid rule base:\n  " + "\n  ".join(lines)) from None


def load_rulebase(path: str | os.PathLike) -> RuleBase:
    """Load and compile a rule-base file."""
    return RuleBase(load_spec(path))


@lru_cache(maxsize=1)
def _insertion_spec() -> RuleBaseSpec:
    return load_spec(INSERTION_FILE)


def insertion_rulebase() -> RuleBase:
    """The packaged peg-in-hole insertion rule base (paper 4): mm in; N and N*m out."""
    return RuleBase(_insertion_spec())


def _num(x: float) -> str:
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _str(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)  # a JSON string is a valid YAML scalar


def _variable_yaml(v: Variable) -> list[str]:
    out = [f"  - name: {v.name}", f"    unit: {_str(v.unit)}",
           f"    universe: [{_num(v.universe[0])}, {_num(v.universe[1])}]"]
    if v.description:
        out.append(f"    description: {_str(v.description)}")
    out.append("    sets:")
    for s in v.sets:
        out.append(f"      - {{name: {s.name}, mf: {s.mf}, params: [{', '.join(map(_num, s.params))}]}}")
    return out


def dump_yaml(spec: RuleBaseSpec) -> str:
    """Readable YAML for a rule base (flow-style sets, one rule per entry)."""
    lines = [f"schema_version: {spec.schema_version}", f"name: {spec.name}"]
    if spec.description:
        lines.append(f"description: {_str(spec.description)}")
    lines += [f"and_method: {spec.and_method}", f"or_method: {spec.or_method}",
              f"implication: {spec.implication}", f"aggregation: {spec.aggregation}",
              f"defuzzification: {spec.defuzzification}", f"resolution: {spec.resolution}", "inputs:"]
    for v in spec.inputs:
        lines += _variable_yaml(v)
    lines.append("outputs:")
    for v in spec.outputs:
        lines += _variable_yaml(v)
    lines.append("rules:")
    for r in spec.rules:
        lines.append(f"  - rule: {_str(r.rule)}")
        if r.weight != 1.0:
            lines.append(f"    weight: {_num(r.weight)}")
        if r.reason:
            lines.append(f"    reason: {_str(r.reason)}")
        if r.source:
            lines.append(f"    source: {_str(r.source)}")
    text = "\n".join(lines) + "\n"
    if spec_from_data(yaml.safe_load(text)) != spec:  # the writer must round-trip exactly
        raise RuleBaseError(f"rule base {spec.name!r}: YAML writer did not round-trip")
    return text


def replace_atomically(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """`write(tmp)` fills a temporary file beside `path`, which then replaces it (os.replace): nothing
    half-written is left behind, and a failed write leaves no temporary file either."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write text to path via a temp file and os.replace: nothing half-written is left behind."""
    return replace_atomically(path, lambda tmp: tmp.write_text(text))


def save_spec(spec: RuleBaseSpec, path: str | os.PathLike) -> Path:
    """Write a rule base as YAML, or as MATLAB .fis when the path ends in .fis."""
    if str(path).lower().endswith(".fis"):
        from fuzzy.fis import spec_to_fis  # noqa: PLC0415

        return write_atomic(path, spec_to_fis(spec))
    return write_atomic(path, dump_yaml(spec))
