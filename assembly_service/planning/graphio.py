"""GraphML and DOT text for the liaison and precedence graphs."""
from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from typing import Any

import networkx as nx


def _scalar(v: Any) -> str | int | float | bool:
    if isinstance(v, (str, int, float, bool)):
        return v
    return json.dumps(v)


def to_graphml(nodes: Iterable[tuple[str, Mapping[str, Any]]], edges: Iterable[tuple[str, str, Mapping[str, Any]]],
               *, directed: bool, graph: Mapping[str, Any]) -> str:
    g = nx.MultiDiGraph() if directed else nx.MultiGraph()
    g.graph.update({k: _scalar(v) for k, v in graph.items() if v is not None})
    for n, attrs in nodes:
        g.add_node(n, **{k: _scalar(v) for k, v in attrs.items() if v is not None})
    for a, b, attrs in edges:
        g.add_edge(a, b, **{k: _scalar(v) for k, v in attrs.items() if v is not None})
    return "\n".join(nx.generate_graphml(g)) + "\n"


def _quote(s: Any) -> str:
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(name: str, nodes: Iterable[tuple[str, Mapping[str, Any]]],
           edges: Iterable[tuple[str, str, Mapping[str, Any]]], *, directed: bool) -> str:
    arrow = "->" if directed else "--"
    lines = [f"{'digraph' if directed else 'graph'} {_quote(name)} {{"]
    for n, attrs in nodes:
        lines.append(f"  {_quote(n)}{_attrs(attrs)};")
    for a, b, attrs in edges:
        lines.append(f"  {_quote(a)} {arrow} {_quote(b)}{_attrs(attrs)};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _attrs(attrs: Mapping[str, Any]) -> str:
    items = [f"{k}={_quote(_scalar(v))}" for k, v in attrs.items() if v is not None]
    return f" [{', '.join(items)}]" if items else ""
