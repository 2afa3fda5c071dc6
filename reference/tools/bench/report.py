"""The bench's outputs besides the plots: the terminal table and the JSON file.

JSON (format "ploc-bench", version 1): {format, version, created_by, machine, settings,
unavailable, results: [row, ...]}. A row is one (scene, method) pair: build_seconds (median of
build_times, the repeats), sah_cost with sah_constants, ray_cost (mean node visits and primitive
tests per ray, rays, hit_rays), embree_agreement (metrics/agreement.py), window_error (PLOC rows:
overall rate and per iteration), time_to_image (per budget: spp, rays, trace_seconds,
total_seconds; which traversal), valid, digest, nodes, leaf_count, depth; or skipped (why).
"""

from __future__ import annotations

import json
from pathlib import Path

from rich.table import Table

from ploc.reference.io.files import atomic_path
from ploc.reference.tools.bench.machine import caption

FORMAT, VERSION = "ploc-bench", 1


def read_json(path) -> dict:
    """A bench.json written by write_json (for re-rendering tables and plots without re-running)."""
    from ploc.reference.spec.errors import TraceError

    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise TraceError(f"{path}: cannot read a bench JSON file ({e})") from None
    if doc.get("format") != FORMAT or not isinstance(doc.get("version"), int) or doc["version"] > VERSION:
        raise TraceError(f"{path}: not a {FORMAT} version {VERSION} file")
    return doc


def write_json(path, machine: dict, settings: dict, rows: list[dict], unavailable: dict) -> Path:
    from ploc.reference.spec import __version__

    doc = {"format": FORMAT, "version": VERSION, "created_by": f"ploc-lab {__version__}", "machine": machine,
           "settings": settings, "unavailable": unavailable, "results": rows}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, sort_keys=True, default=_plain) + "\n")
    return Path(path)


def _plain(value):
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _ms(seconds) -> str:
    return "" if seconds is None else f"{seconds * 1e3:.1f}"


def tables(rows: list[dict], machine: dict) -> list[Table]:
    out = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        scene_rows = [r for r in rows if r["scene"] == scene]
        n = scene_rows[0]["primitives"]
        t = Table(title=f"{scene} ({n} primitives)", caption=caption(machine), caption_justify="left")
        for col in ("method", "leaves", "build ms", "SAH", "visits/ray", "tests/ray", "window err",
                    "image 8spp ms", "image 128spp ms", "checks"):
            t.add_column(col, justify="left" if col in ("method", "leaves", "checks") else "right",
                         no_wrap=col in ("method", "leaves"))
        for r in scene_rows:
            if "skipped" in r:
                continue
            if "error" in r:
                t.add_row(r["method"], r["leaves"] or "embree", *[""] * 7, checks(r)[:60])
                continue
            ray = r.get("ray_cost", {})
            tti = r.get("time_to_image", {})
            win = r.get("window_error")
            t.add_row(r["method"], r["leaves"] or "embree", _ms(r.get("build_seconds")),
                      f"{r['sah_cost']:.2f}" if "sah_cost" in r else "—",
                      f"{ray['node_visits']:.2f}" if ray else "—", f"{ray['prim_tests']:.2f}" if ray else "—",
                      f"{100 * win['overall']:.1f}%" if win else "",
                      _ms(tti.get("low", {}).get("total_seconds")), _ms(tti.get("high", {}).get("total_seconds")),
                      checks(r))
        out.append(t)
    return out


def checks(row: dict) -> str:
    """'ok' when the tree is valid, deterministic, the same as the reference's where it must be,
    and its hits agree with Embree's; otherwise what failed."""
    if "error" in row:
        return f"ERROR {row['error']}"
    if "valid" not in row:
        return row.get("tree", "")[:20] and "build time only"
    problems = []
    if not row["valid"]:
        problems.append("INVALID")
    if not row.get("deterministic", True):
        problems.append("NONDETERMINISTIC")
    if row.get("same_tree_as_reference") is False:
        problems.append("DIFFERS FROM REFERENCE")
    agree = row.get("embree_agreement")
    if agree is not None and not agree["agree"]:
        problems.append(f"EMBREE DISAGREES ({agree['hit_miss']}/{agree['distance']}/{agree['primitive']})")
    return ", ".join(problems) or "ok"


def failures(rows: list[dict]) -> list[str]:
    return [f"{r['scene']}: {r['key']}: {checks(r)}" for r in rows
            if ("valid" in r or "error" in r) and checks(r) != "ok"]


def _md_row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def markdown(rows: list[dict], machine: dict, families=None) -> str:
    """Markdown tables for the docs: one per scene, every measured row of the chosen families
    (default: all), the same columns as the terminal table."""
    from ploc.reference.tools.bench import paper

    lines = [f"Measured on {caption(machine)}.", "", "The paper's comparison (bench/paper.py):", "",
             paper.markdown(rows), "All rows:", ""]
    header = ["method", "leaves", "build ms", "SAH", "visits/ray", "tests/ray", "window err",
              "image 8 spp ms", "image 128 spp ms"]
    for scene in dict.fromkeys(r["scene"] for r in rows):
        scene_rows = [r for r in rows if r["scene"] == scene and "build_seconds" in r and "error" not in r]
        if families is not None:
            scene_rows = [r for r in scene_rows if r["family"] in families]
        if not scene_rows:
            continue
        lines += [f"**{scene}** ({scene_rows[0]['primitives']} primitives)", "", _md_row(header),
                  _md_row(["---"] * 2 + ["---:"] * (len(header) - 2))]
        for r in scene_rows:
            ray, tti, win = r.get("ray_cost", {}), r.get("time_to_image", {}), r.get("window_error")
            lines.append(_md_row([
                r["method"], r["leaves"] or "Embree's", _ms(r.get("build_seconds")),
                f"{r['sah_cost']:.2f}" if "sah_cost" in r else "n/a",
                f"{ray['node_visits']:.2f}" if ray else "", f"{ray['prim_tests']:.2f}" if ray else "",
                f"{100 * win['overall']:.1f}%" if win else "",
                _ms(tti.get("low", {}).get("total_seconds")), _ms(tti.get("high", {}).get("total_seconds"))]))
        lines.append("")
    return "\n".join(lines)
