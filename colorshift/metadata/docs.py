"""The field tables of ``docs/metadata.md``, generated from the dataclasses (a test keeps the
committed page in sync): ``python -m colorshift.metadata --markdown``."""

from __future__ import annotations

import dataclasses

from colorshift.metadata import PairMetadata, sections as S
from colorshift.metadata._fields import Spec, is_required

#: The sections in the order of the page, with the dotted prefix of their fields.
SECTIONS = (("camera", S.Camera), ("water", S.Water), ("sun", S.Sun), ("sky", S.Sky),
            ("illumination", S.Illumination), ("isp", S.Isp), ("images.NAME", S.Image),
            ("ground_truth", S.GroundTruth), ("objects.ID", S.ObjectLegend), ("render", S.Render))

_HEAD = "| field | type | unit | allowed | required | meaning |\n|---|---|---|---|---|---|"
_KIND = {"section": "object", "sections": "map", "strings": "list of strings", "text_map": "map of strings",
         "number_map": "map of numbers", "choice_or_number": "string or number", "object": "object (free)",
         "choice_or_vector": "string or 3 numbers"}


def _kind(s: Spec) -> str:
    if s.kind == "vector":
        return f"{s.size} numbers"
    if s.kind == "matrix":
        return f"{s.size[0]} x {s.size[1]} numbers"
    return _KIND.get(s.kind, s.kind)


def _allowed(s: Spec) -> str:
    out = []
    if s.lo is not None:
        out.append(f"{'>' if s.lo_open else '>='} {s.lo:g}")
    if s.hi is not None:
        out.append(f"<= {s.hi:g}")
    if s.choices:
        out.append(" / ".join(map(str, s.choices)))
    return ", ".join(out)


def _rows(cls, prefix: str) -> list[str]:
    rows = []
    for f in dataclasses.fields(cls):
        if "spec" in f.metadata:
            s = f.metadata["spec"]
            rows.append(f"| `{prefix}{f.name}` | {_kind(s)} | {s.unit} | {_allowed(s)} | "
                        f"{'yes' if is_required(f) else ''} | {s.doc} |")
    return rows


def field_tables() -> str:
    """Markdown: one table of the top-level keys, then one per section."""
    from colorshift.metadata import SCHEMA_VERSION

    top = [f"| `schema_version` | integer |  | 0 to {SCHEMA_VERSION} |  | version of the layout (absent: 0) |",
           *_rows(PairMetadata, "")]
    parts = [_HEAD, *top]
    for name, cls in SECTIONS:
        parts += ["", f"### `{name}`", "", _HEAD, *_rows(cls, f"{name}.")]
    return "\n".join(parts) + "\n"
