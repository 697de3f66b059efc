"""OpenSim Storage files (.mot, .sto): header lines ``<name>``, ``version=1``, ``nRows=N``,
``nColumns=M``, ``inDegrees=yes|no``, free comment lines, ``endheader``; then one
tab-separated row of column labels, ``time`` first, and N rows of numbers."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_mot(path: str | Path, name: str, labels: list[str], data: np.ndarray, in_degrees: bool,
              comments: tuple[str, ...] = ()) -> Path:
    """Write an OpenSim Storage file: data (N, len(labels)), first column time (s)."""
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[1] != len(labels) or labels[0] != "time":
        raise ValueError("write_mot: data must be (N, len(labels)) with 'time' the first label")
    lines = [name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}",
             f"inDegrees={'yes' if in_degrees else 'no'}", *comments, "endheader", "\t".join(labels)]
    lines += ["\t".join(f"{v:.15g}" for v in row) for row in data]
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def read_mot(path: str | Path) -> tuple[dict, list[str], np.ndarray]:
    """Read an OpenSim Storage file: (header {key: value, 'name', 'comments'}, labels, data (N, M)).

    Checks nRows and nColumns against the table.
    """
    lines = Path(path).read_text().splitlines()
    try:
        end = next(i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    except StopIteration:
        raise ValueError(f"{path}: no 'endheader' line; not an OpenSim .mot/.sto file") from None
    header: dict = {"name": lines[0].strip(), "comments": []}
    for ln in lines[1:end]:
        if "=" in ln and " " not in ln.split("=", 1)[0]:
            k, v = ln.split("=", 1)
            header[k.strip()] = v.strip()
        else:
            header["comments"].append(ln)
    labels = lines[end + 1].split("\t")
    rows = [ln for ln in lines[end + 2:] if ln.strip()]
    data = np.array([[float(x) for x in ln.split("\t")] for ln in rows]).reshape(len(rows), len(labels))
    if int(header.get("nRows", len(rows))) != len(rows) or int(header.get("nColumns", len(labels))) != len(labels):
        raise ValueError(f"{path}: header says {header.get('nRows')} x {header.get('nColumns')}, "
                         f"table is {len(rows)} x {len(labels)}")
    return header, labels, data
