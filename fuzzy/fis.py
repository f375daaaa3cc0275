"""MATLAB .fis files (the text format Fuzzy Logic Designer writes): import and export.

Rules are written `1 2 0, 3 0 (1) : 1`: one set index per input (0 = not used, negative = NOT),
a comma, one per output, the weight in parentheses, and the connective (1 = AND, 2 = OR).
A .fis has no units, comments or rule reasons: export drops them, import leaves them empty.
"""
from __future__ import annotations

import re

from fuzzy.errors import RuleBaseError
from fuzzy.membership import MF_ARITY
from fuzzy.rules import Clause, ParsedRule, format_rule
from fuzzy.spec import RuleBaseSpec, Variable, slug

_FIXED = {"Type": "mamdani", "AndMethod": "min", "OrMethod": "max", "ImpMethod": "min",
          "AggMethod": "max", "DefuzzMethod": "centroid"}


def _num(x: float) -> str:
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _variable_section(title: str, v: Variable) -> list[str]:
    lines = [f"[{title}]", f"Name='{v.name}'", f"Range=[{_num(v.universe[0])} {_num(v.universe[1])}]",
             f"NumMFs={len(v.sets)}"]
    for i, s in enumerate(v.sets, start=1):
        lines.append(f"MF{i}='{s.name}':'{s.mf}',[{' '.join(map(_num, s.params))}]")
    return lines + [""]


def spec_to_fis(spec: RuleBaseSpec) -> str:
    """The rule base as MATLAB .fis text."""
    lines = ["[System]", f"Name='{spec.name}'", "Type='mamdani'", "Version=2.0",
             f"NumInputs={len(spec.inputs)}", f"NumOutputs={len(spec.outputs)}", f"NumRules={len(spec.rules)}",
             "AndMethod='min'", "OrMethod='max'", "ImpMethod='min'", "AggMethod='max'", "DefuzzMethod='centroid'", ""]
    for i, v in enumerate(spec.inputs, start=1):
        lines += _variable_section(f"Input{i}", v)
    for i, v in enumerate(spec.outputs, start=1):
        lines += _variable_section(f"Output{i}", v)
    lines.append("[Rules]")
    for rule in spec.rules:
        p = spec.parse(rule)

        def index(vars_: list[Variable], clauses: tuple[Clause, ...]) -> list[str]:
            out = []
            for v in vars_:
                c = next((c for c in clauses if c.variable == v.name), None)
                out.append("0" if c is None else str((-1 if c.negated else 1) * (v.set_names.index(c.set) + 1)))
            return out

        lines.append(f"{' '.join(index(spec.inputs, p.antecedents))}, {' '.join(index(spec.outputs, p.consequents))} "
                     f"({_num(rule.weight)}) : {1 if p.connective == 'and' else 2}")
    return "\n".join(lines) + "\n"


def _sections(text: str, source: str) -> list[tuple[str, list[tuple[int, str]]]]:
    sections: list[tuple[str, list[tuple[int, str]]]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("%") or line.startswith("#"):
            continue
        m = re.fullmatch(r"\[(\w+)\]", line)
        if m:
            sections.append((m[1], []))
        elif not sections:
            raise RuleBaseError(f"{source}:{lineno}: text before the first [Section]")
        else:
            sections[-1][1].append((lineno, line))
    return sections


def _unquote(v: str) -> str:
    return v.strip().strip("'").strip('"')


def _numbers(v: str, where: str) -> list[float]:
    body = v.strip()
    if not (body.startswith("[") and body.endswith("]")):
        raise RuleBaseError(f"{where}: expected [numbers], got {v!r}")
    try:
        return [float(t) for t in body[1:-1].replace(",", " ").split()]
    except ValueError:
        raise RuleBaseError(f"{where}: not numbers: {v!r}") from None


def _variable(name: str, lines: list[tuple[int, str]], source: str) -> dict:
    kv, mfs = {}, {}
    for lineno, line in lines:
        key, _, value = line.partition("=")
        where = f"{source}:{lineno} [{name}]"
        m = re.fullmatch(r"MF(\d+)", key.strip())
        if m:
            mm = re.fullmatch(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*(\[.*\])", value.strip())
            if not mm:
                raise RuleBaseError(f"{where}: cannot read membership function {value!r}")
            mf = mm[2]
            if mf not in MF_ARITY:
                raise RuleBaseError(f"{where}: membership function type {mf!r} is not supported "
                                    f"(supported: {', '.join(MF_ARITY)})")
            mfs[int(m[1])] = {"name": slug(mm[1]), "mf": mf, "params": _numbers(mm[3], where)}
        else:
            kv[key.strip()] = (lineno, value.strip())
    for key in ("Name", "Range", "NumMFs"):
        if key not in kv:
            raise RuleBaseError(f"{source} [{name}]: missing {key}")
    n = int(kv["NumMFs"][1])
    if sorted(mfs) != list(range(1, n + 1)):
        raise RuleBaseError(f"{source} [{name}]: NumMFs={n} but membership functions {sorted(mfs)} are given")
    lo, hi = _numbers(kv["Range"][1], f"{source}:{kv['Range'][0]} [{name}] Range")
    return {"name": slug(_unquote(kv["Name"][1])), "unit": "", "universe": [lo, hi], "sets": [mfs[i] for i in range(1, n + 1)]}


_RULE = re.compile(r"^(?P<ins>[-\d\s]+),(?P<outs>[-\d\s]+)\((?P<w>[^)]*)\)\s*:\s*(?P<conn>[12])$")


def spec_from_fis(text: str, source: str = ".fis") -> RuleBaseSpec:
    """Parse .fis text into a rule base (Mamdani, MATLAB default operators only)."""
    sections = _sections(text, source)
    by_name = {}
    for name, lines in sections:
        by_name.setdefault(name, []).append(lines)
    if "System" not in by_name:
        raise RuleBaseError(f"{source}: no [System] section")
    system = {k.strip(): v.strip() for _, line in by_name["System"][0] for k, _, v in [line.partition("=")]}
    for key, want in _FIXED.items():
        got = _unquote(system.get(key, f"'{want}'")).lower()
        if got != want:
            raise RuleBaseError(f"{source} [System]: {key}={got!r} is not supported (only {want!r})")
    inputs = [_variable(f"Input{i}", by_name[f"Input{i}"][0], source)
              for i in range(1, int(system.get("NumInputs", 0)) + 1) if f"Input{i}" in by_name]
    outputs = [_variable(f"Output{i}", by_name[f"Output{i}"][0], source)
               for i in range(1, int(system.get("NumOutputs", 0)) + 1) if f"Output{i}" in by_name]
    if len(inputs) != int(system.get("NumInputs", -1)) or len(outputs) != int(system.get("NumOutputs", -1)):
        raise RuleBaseError(f"{source}: NumInputs/NumOutputs do not match the [InputN]/[OutputN] sections")
    rules = []
    for lineno, line in (by_name.get("Rules") or [[]])[0]:
        m = _RULE.match(line)
        if not m:
            raise RuleBaseError(f"{source}:{lineno}: cannot read rule {line!r}; expected 'i1 i2 ..., o1 ... (w) : 1|2'")
        ins, outs = [int(t) for t in m["ins"].split()], [int(t) for t in m["outs"].split()]
        if len(ins) != len(inputs) or len(outs) != len(outputs):
            raise RuleBaseError(f"{source}:{lineno}: rule has {len(ins)} input and {len(outs)} output indices; "
                                f"expected {len(inputs)} and {len(outputs)}")

        def clauses(idx: list[int], vars_: list[dict]) -> tuple[Clause, ...]:
            out = []
            for k, v in zip(idx, vars_):
                if k == 0:
                    continue
                if abs(k) > len(v["sets"]):
                    raise RuleBaseError(f"{source}:{lineno}: {v['name']!r} has no membership function {abs(k)}")
                out.append(Clause(v["name"], v["sets"][abs(k) - 1]["name"], k < 0))
            return tuple(out)

        ante, cons = clauses(ins, inputs), clauses(outs, outputs)
        if not ante or not cons:
            raise RuleBaseError(f"{source}:{lineno}: a rule needs at least one input and one output")
        text_rule = format_rule(ParsedRule(ante, "and" if m["conn"] == "1" else "or", cons))
        rules.append({"rule": text_rule, "weight": float(m["w"])})
    from fuzzy.io import spec_from_data  # noqa: PLC0415 (io imports this module lazily too)

    return spec_from_data({"name": slug(_unquote(system.get("Name", "'fis'"))), "inputs": inputs,
                           "outputs": outputs, "rules": rules}, source)
