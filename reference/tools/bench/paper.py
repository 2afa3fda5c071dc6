"""The PLOC paper's comparison table (Meister and Bittner 2018, the table of SAH cost, build time
and time to image per scene), rebuilt from a bench run's rows.

One table per scene, one row per method in the paper's order: LBVH, HLBVH, ATRBVH, AAC-fast,
AAC-HQ, PLOC at r = 14 and at its best measured r, H-PLOC, and the full-sweep SAH builder as
the quality reference; columns SAH cost, build time and time to image at the low and the high
sample budget (build + trace, image.py), and, beyond the paper's columns, the measured ray cost
per ray (c_T·node visits + c_I·triangle tests on the bench rays: deterministic, where the
trace times of a small image are noisy). Every builder here is numpy on one thread, so the
times compare like with like; adaptive leaves everywhere, as in the paper.
"""

from __future__ import annotations

# (label in the table, predicate on a bench row); PLOC's best r is chosen per scene.
ORDER = (
    ("LBVH", lambda r: r["family"] == "lbvh"),
    ("HLBVH", lambda r: r["family"] == "hlbvh"),
    ("ATRBVH", lambda r: r["family"] == "atrbvh"),
    ("AAC-fast", lambda r: r["family"] == "aac-fast"),
    ("AAC-HQ", lambda r: r["family"] == "aac-hq"),
    ("PLOC r=14", lambda r: r["family"] == "ploc" and r.get("radius") == 14),
    ("PLOC best r", None),
    ("H-PLOC r=8", lambda r: r["family"] == "hploc" and r["method"] == "H-PLOC r=8"),
    ("H-PLOC r=14", lambda r: r["family"] == "hploc" and r["method"] == "H-PLOC r=14"),
    ("Sweep SAH", lambda r: r["family"] == "sweep"),
)


def scene_rows(rows: list[dict]) -> list[tuple[str, dict]]:
    """(label, row) in the paper's order for one scene's rows (adaptive leaves, measured only)."""
    measured = [r for r in rows if r.get("leaves") == "adaptive" and "sah_cost" in r]
    out = []
    for label, pick in ORDER:
        if pick is None:
            plocs = [r for r in measured if r["family"] == "ploc"]
            if plocs:
                best = min(plocs, key=lambda r: (r["sah_cost"], r["radius"]))
                out.append((f"PLOC best r (r={best['radius']})", best))
            continue
        found = [r for r in measured if pick(r)]
        if found:
            out.append((label, found[0]))
    return out


def _ms(seconds) -> str:
    return "" if seconds is None else f"{seconds * 1e3:,.0f}"


def _ray_cost(row: dict) -> str:
    ray = row.get("ray_cost")
    if not ray:
        return ""
    c_t, c_i = row.get("sah_constants", (3.0, 2.0))
    return f"{c_t * ray['node_visits'] + c_i * ray['prim_tests']:.1f}"


def markdown(rows: list[dict]) -> str:
    lines = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        table = scene_rows([r for r in rows if r["scene"] == scene])
        if not table:
            continue
        n = table[0][1]["primitives"]
        lines += [f"**{scene}** ({n:,} triangles)", "",
                  "| method | SAH cost | build ms | image 8 spp ms | image 128 spp ms | ray cost |",
                  "|---|---:|---:|---:|---:|---:|"]
        for label, r in table:
            tti = r.get("time_to_image", {})
            lines.append(f"| {label} | {r['sah_cost']:.2f} | {_ms(r.get('build_seconds'))} | "
                         f"{_ms(tti.get('low', {}).get('total_seconds'))} | "
                         f"{_ms(tti.get('high', {}).get('total_seconds'))} | {_ray_cost(r)} |")
        lines.append("")
    return "\n".join(lines)
