"""How one JSON value of the pair metadata is checked, converted and described.

A :class:`Spec` rides on each dataclass field (``field(metadata={"spec": ...})``) so that the
checks of :func:`parse` and the JSON Schema of :func:`schema_of` come from the same place and
cannot drift apart.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from numbers import Integral, Real

from colorshift.errors import InputError, suggest

# Kinds of value: the JSON type and what it becomes in Python.
#   number    finite float                   integer   int (not bool)
#   string    str (choices: an enum)         boolean   bool
#   vector    tuple of `size` floats         matrix    tuple of `size[0]` rows of `size[1]` floats
#   strings   tuple of str                   object    free-form JSON object (dict), checked only for JSON-ness
#   section   a nested section dataclass     sections  dict str -> section dataclass
#   text_map  dict str -> str                number_map dict str -> float
#   choice_or_number  one of `choices` or a number
#   choice_or_vector  one of `choices` or a vector of `size` positive numbers
KINDS = ("number", "integer", "string", "boolean", "vector", "matrix", "strings", "object", "section",
         "sections", "text_map", "number_map", "choice_or_number", "choice_or_vector")


@dataclass(frozen=True)
class Spec:
    kind: str
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False           # lo itself not allowed
    choices: tuple | None = None
    size: int | tuple | None = None
    section: type | None = None
    non_empty: bool = False


def spec_field(kind: str, doc: str, *, required: bool = False, **kw):
    """A dataclass field carrying its :class:`Spec`; optional fields default to None (unknown)."""
    assert kind in KINDS, kind
    meta = {"spec": Spec(kind, doc, **kw)}
    return field(metadata=meta) if required else field(default=None, metadata=meta)


def is_required(f: dataclasses.Field) -> bool:
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _what(spec: Spec) -> str:
    return f" ({spec.doc}{', ' + spec.unit if spec.unit else ''})"


def _number(value, spec: Spec, where: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InputError(f"{source}: {where} = {_short(value)} is not a number{_what(spec)}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"{source}: {where} = {_short(value)} is not a finite number{_what(spec)}")
    _check_range(x, spec, where, source)
    return x


def _integer(value, spec: Spec, where: str, source: str) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise InputError(f"{source}: {where} = {_short(value)} is not a whole number{_what(spec)}")
    n = int(value)
    _check_range(n, spec, where, source)
    if spec.choices is not None and n not in spec.choices:
        raise InputError(f"{source}: {where} = {n!r} is not one of {', '.join(map(str, spec.choices))}")
    return n


def _check_range(x, spec: Spec, where: str, source: str) -> None:
    lo, hi, unit = spec.lo, spec.hi, f" {spec.unit}" if spec.unit else ""
    below = lo is not None and (x <= lo if spec.lo_open else x < lo)
    above = hi is not None and x > hi
    if below or above:
        if lo is not None and hi is not None:
            allowed = f"{'above' if spec.lo_open else 'from'} {lo:g} to {hi:g}{unit}"
        elif lo is not None:
            allowed = f"{'>' if spec.lo_open else '>='} {lo:g}{unit}"
        else:
            allowed = f"<= {hi:g}{unit}"
        raise InputError(f"{source}: {where} = {x!r} is out of range; allowed: {allowed}")


def _string(value, spec: Spec, where: str, source: str) -> str:
    if not isinstance(value, str):
        raise InputError(f"{source}: {where} = {_short(value)} is not a string{_what(spec)}")
    if spec.choices is not None and value not in spec.choices:
        raise InputError(f"{source}: {where} = {value!r} is not one of {', '.join(spec.choices)}"
                         f"{suggest(value, spec.choices)}")
    return value


def _list(value, where: str, source: str, spec: Spec) -> list:
    if not isinstance(value, (list, tuple)):
        raise InputError(f"{source}: {where} = {_short(value)} is not a list{_what(spec)}")
    return list(value)


def _vector(value, spec: Spec, where: str, source: str, size=None) -> tuple:
    items = _list(value, where, source, spec)
    size = spec.size if size is None else size
    if size is not None and len(items) != size:
        raise InputError(f"{source}: {where} has {len(items)} numbers, not {size}{_what(spec)}")
    return tuple(_number(v, Spec("number", spec.doc, spec.unit, spec.lo, spec.hi, spec.lo_open),
                         f"{where}[{i}]", source) for i, v in enumerate(items))


def _dict(value, spec: Spec, where: str, source: str) -> dict:
    if not isinstance(value, dict):
        raise InputError(f"{source}: {where} = {_short(value)} is not an object (a JSON {{...}} table)"
                         f"{_what(spec)}")
    bad = next((k for k in value if not isinstance(k, str)), None)
    if bad is not None:
        raise InputError(f"{source}: {where} has a key {bad!r} that is not a string")
    return value


def _free_object(value, spec: Spec, where: str, source: str) -> dict:
    _dict(value, spec, where, source)
    try:  # a deep, JSON-clean copy: the metadata never shares a caller's mutable dict
        return json.loads(json.dumps(value, allow_nan=False, default=_plain))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{source}: {where} is not plain JSON ({exc})") from None


def _plain(x):
    """numpy scalars and arrays to plain Python (the writers hand over describe() dicts)."""
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"{type(x).__name__} is not JSON")


def parse(spec: Spec, value, where: str, source: str):
    """``value`` (from JSON or a writer) checked against ``spec``, converted to its Python form."""
    k = spec.kind
    if k == "number":
        return _number(value, spec, where, source)
    if k == "integer":
        return _integer(value, spec, where, source)
    if k == "string":
        return _string(value, spec, where, source)
    if k == "boolean":
        if not isinstance(value, bool):
            raise InputError(f"{source}: {where} = {_short(value)} is not true or false{_what(spec)}")
        return value
    if k == "vector":
        return _vector(value, spec, where, source)
    if k == "matrix":
        rows, cols = spec.size
        items = _list(value, where, source, spec)
        if len(items) != rows:
            raise InputError(f"{source}: {where} has {len(items)} rows, not {rows}{_what(spec)}")
        return tuple(_vector(r, spec, f"{where}[{i}]", source, size=cols) for i, r in enumerate(items))
    if k == "strings":
        items = _list(value, where, source, spec)
        if spec.non_empty and not items:
            raise InputError(f"{source}: {where} is an empty list; it needs at least one{_what(spec)}")
        return tuple(_string(v, Spec("string", spec.doc), f"{where}[{i}]", source) for i, v in enumerate(items))
    if k == "object":
        return _free_object(value, spec, where, source)
    if k == "section":
        return parse_section(spec.section, value, where, source)
    if k == "sections":
        d = _dict(value, spec, where, source)
        return {key: parse_section(spec.section, v, f"{where}.{key}", source) for key, v in d.items()}
    if k == "text_map":
        d = _dict(value, spec, where, source)
        return {key: _string(v, Spec("string", spec.doc), f"{where}.{key}", source) for key, v in d.items()}
    if k == "number_map":
        d = _dict(value, spec, where, source)
        return {key: _number(v, Spec("number", spec.doc, spec.unit, spec.lo), f"{where}.{key}", source)
                for key, v in d.items()}
    if k in ("choice_or_number", "choice_or_vector"):
        if isinstance(value, str):
            return _string(value, spec, where, source)
        if k == "choice_or_number":
            if isinstance(value, bool) or not isinstance(value, Real):
                raise InputError(f"{source}: {where} = {_short(value)} is neither one of "
                                 f"{', '.join(spec.choices)} nor a number{_what(spec)}")
            return _number(value, spec, where, source)
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{source}: {where} = {_short(value)} is neither one of "
                             f"{', '.join(spec.choices)} nor a list of {spec.size} numbers{_what(spec)}")
        return _vector(value, spec, where, source)
    raise AssertionError(k)


def parse_section(cls, value, where: str, source: str):
    """A section dataclass from a JSON object: unknown keys refused (a hand edit's typo), required
    keys demanded, null read as unknown (None) for optional keys."""
    label = where or "the metadata"
    if not isinstance(value, dict):
        raise InputError(f"{source}: {label} = {_short(value)} is not an object (a JSON {{...}} table)")
    fields = {f.name: f for f in dataclasses.fields(cls) if "spec" in f.metadata}
    prefix = f"{where}." if where else ""
    for key in value:
        if key not in fields:
            raise InputError(f"{source}: {prefix}{key} is not a field of {label}{suggest(key, fields)}; "
                             f"fields: {', '.join(fields)}")
    kwargs = {}
    for name, f in fields.items():
        spec = f.metadata["spec"]
        v = value.get(name)
        if v is None:
            if is_required(f):
                state = "is missing" if name not in value else "is null"
                raise InputError(f"{source}: {prefix}{name} {state}; it is required{_what(spec)}")
            continue
        kwargs[name] = parse(spec, v, prefix + name, source)
    return cls(**kwargs)


def dump(value):
    """A parsed value back to JSON (tuples to lists, sections to dicts without unknowns)."""
    if dataclasses.is_dataclass(value):
        return dump_section(value)
    if isinstance(value, tuple):
        return [dump(v) for v in value]
    if isinstance(value, dict):
        return {k: dump(v) for k, v in value.items()}
    return value


def dump_section(obj) -> dict:
    out = {}
    for f in dataclasses.fields(obj):
        if "spec" not in f.metadata:
            continue
        v = getattr(obj, f.name)
        if v is not None:  # None is "unknown": left out, as the writers always did for absent keys
            out[f.name] = dump(v)
    return out


# --- JSON Schema (draft 2020-12) ----------------------------------------------------------------

def _describe(spec: Spec) -> str:
    return spec.doc + (f" [{spec.unit}]" if spec.unit else "")


def _number_schema(spec: Spec, type_: str = "number") -> dict:
    s: dict = {"type": type_}
    if spec.lo is not None:
        s["exclusiveMinimum" if spec.lo_open else "minimum"] = spec.lo
    if spec.hi is not None:
        s["maximum"] = spec.hi
    return s


def schema_of(spec: Spec, defs: dict) -> dict:
    k = spec.kind
    if k == "number":
        s = _number_schema(spec)
    elif k == "integer":
        s = _number_schema(spec, "integer")
        if spec.choices is not None:
            s["enum"] = list(spec.choices)
    elif k == "string":
        s = {"type": "string"} if spec.choices is None else {"type": "string", "enum": list(spec.choices)}
    elif k == "boolean":
        s = {"type": "boolean"}
    elif k == "vector":
        s = {"type": "array", "items": _number_schema(spec), "minItems": spec.size, "maxItems": spec.size}
    elif k == "matrix":
        rows, cols = spec.size
        row = {"type": "array", "items": {"type": "number"}, "minItems": cols, "maxItems": cols}
        s = {"type": "array", "items": row, "minItems": rows, "maxItems": rows}
    elif k == "strings":
        s = {"type": "array", "items": {"type": "string"}}
        if spec.non_empty:
            s["minItems"] = 1
    elif k == "object":
        s = {"type": "object"}
    elif k == "section":
        s = {"$ref": f"#/$defs/{section_schema(spec.section, defs)}"}
    elif k == "sections":
        s = {"type": "object", "additionalProperties": {"$ref": f"#/$defs/{section_schema(spec.section, defs)}"}}
    elif k == "text_map":
        s = {"type": "object", "additionalProperties": {"type": "string"}}
    elif k == "number_map":
        s = {"type": "object", "additionalProperties": _number_schema(spec)}
    elif k == "choice_or_number":
        s = {"oneOf": [{"type": "string", "enum": list(spec.choices)}, _number_schema(spec)]}
    else:  # choice_or_vector
        s = {"oneOf": [{"type": "string", "enum": list(spec.choices)},
                       {"type": "array", "items": _number_schema(spec), "minItems": spec.size,
                        "maxItems": spec.size}]}
    return {"description": _describe(spec), **s}


def section_schema(cls, defs: dict) -> str:
    """Put the schema of section ``cls`` in ``defs`` (once); returns its name there."""
    name = cls.__name__
    if name in defs:
        return name
    defs[name] = {}  # reserve first: sections may refer to each other
    props, required = {}, []
    for f in dataclasses.fields(cls):
        if "spec" not in f.metadata:
            continue
        s = schema_of(f.metadata["spec"], defs)
        if is_required(f):
            required.append(f.name)
        else:  # null is read as "unknown", as older files wrote it
            s = {"description": s.pop("description"), "anyOf": [s, {"type": "null"}]}
        props[f.name] = s
    doc = (cls.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
    defs[name] = {"type": "object", "description": doc, "properties": props, "required": required,
                  "additionalProperties": False}
    return name
