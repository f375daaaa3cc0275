"""The results file: JSON lines, a header naming the spec, then one TrialRecord per finished trial.

Records are appended and flushed to disk as trials finish, in completion order. Reading tolerates the one
thing a killed campaign can leave behind, a last line cut short, and drops it (that trial runs again).
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, TextIO

from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.spec import CampaignSpec


class ResultsError(ValueError):
    """A results file that cannot be read or resumed; the message names the file and the line."""


def header(spec: CampaignSpec) -> dict[str, Any]:
    return {"kind": "campaign", "schema_version": spec.schema_version, "name": spec.name, "digest": spec.digest(),
            "spec": spec.model_dump(mode="json")}


def read(path: str | Path, truncate_partial: bool = False) -> tuple[dict[str, Any], list[TrialRecord]]:
    """The header and the records of a results file. A last line without its newline (a killed write) is
    ignored, and with `truncate_partial` cut from the file so that appending continues on a clean line."""
    path = Path(path)
    data = path.read_bytes()
    complete = data[:data.rfind(b"\n") + 1]  # everything up to the last newline
    head, records = None, []
    for number, raw in enumerate(complete.splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            doc = json.loads(raw)
        except json.JSONDecodeError:
            raise ResultsError(f"{path}:{number}: not a JSON line") from None
        if head is None:
            if not isinstance(doc, dict) or doc.get("kind") != "campaign":
                raise ResultsError(f"{path}:{number}: expected the campaign header line first")
            head = doc
            continue
        try:
            records.append(TrialRecord.model_validate(doc))
        except ValueError as exc:
            raise ResultsError(f"{path}:{number}: not a trial record: {exc}") from None
    if head is None:
        raise ResultsError(f"{path}: no campaign header")
    if truncate_partial and len(complete) < len(data):
        with path.open("r+b") as fh:
            fh.truncate(len(complete))
    return head, records


def read_records(path: str | Path) -> list[TrialRecord]:
    return read(path)[1]


class Writer:
    """Appends records, each flushed and synced, so a kill loses at most the line being written."""

    def __init__(self, path: str | Path, spec: CampaignSpec) -> None:
        self.path = Path(path)
        fresh = not self.path.exists() or self.path.stat().st_size == 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: TextIO = self.path.open("a")
        if fresh:
            self._line(header(spec))

    def _line(self, doc: dict[str, Any]) -> None:
        self._fh.write(json.dumps(doc, separators=(",", ":")) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def write(self, record: dict[str, Any]) -> None:
        self._line(record)

    def close(self) -> None:
        self._fh.close()
