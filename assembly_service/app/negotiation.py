"""Choosing a graph format from `?format=` or the Accept header."""
from __future__ import annotations

import math
from enum import Enum

from assembly_service.app.problems import ProblemError


class GraphFormat(str, Enum):
    json = "json"
    graphml = "graphml"
    dot = "dot"


MEDIA_TYPES = {GraphFormat.json: "application/json", GraphFormat.graphml: "application/graphml+xml",
               GraphFormat.dot: "text/vnd.graphviz"}
_ALIASES = {"application/json": GraphFormat.json, "application/graphml+xml": GraphFormat.graphml,
            "application/xml": GraphFormat.graphml, "text/xml": GraphFormat.graphml,
            "text/vnd.graphviz": GraphFormat.dot, "text/plain": GraphFormat.dot}


def choose(explicit: GraphFormat | None, accept: str | None) -> GraphFormat:
    """`?format=` wins; else the Accept entry with the highest q we can serve; JSON when anything goes."""
    if explicit is not None:
        return explicit
    if not accept:
        return GraphFormat.json
    offers: list[tuple[float, int, GraphFormat]] = []
    for order, item in enumerate(accept.split(",")):
        media, _, params = item.strip().partition(";")
        media = media.strip().lower()
        q = 1.0
        for p in params.split(";"):
            key, _, value = p.strip().partition("=")
            if key == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 0.0
                q = q if math.isfinite(q) else 0.0
        if q <= 0:
            continue
        if media in _ALIASES:
            offers.append((q, -order, _ALIASES[media]))
        elif media in ("*/*", "application/*", "text/*"):
            offers.append((q, -order, GraphFormat.json if media != "text/*" else GraphFormat.dot))
    if not offers:
        raise ProblemError(406, "not-acceptable", "Not acceptable",
                           f"cannot answer with '{accept}'; this graph comes as "
                           f"{', '.join(MEDIA_TYPES.values())} (or pass ?format=json|graphml|dot)")
    return max(offers)[2]
