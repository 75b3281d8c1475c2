"""One typed config loader: YAML files or plain mappings -> nested frozen dataclasses.

Every config of panonav (scene specs, dataset specs, env presets, experiments, training configs,
method parameters) is a frozen dataclass; :func:`from_dict` builds one from parsed data and
:func:`load` from a YAML file. Field types say what is accepted:

- ``int``, ``float`` (ints accepted, stored as float, finite only), ``bool``, ``str``;
- ``Literal["a", "b"]`` choices; ``X | None`` (null allowed); other unions are tried in order;
- ``tuple[X, ...]`` / ``list[X]`` (a YAML list; stored as tuple / list), ``tuple[X, Y]`` fixed length;
- nested dataclasses (a mapping, or a string when the class names a ``config_shorthand`` field);
- ``dict[str, X]``; ``Any`` (passed through as plain data).

Range and form checks are stated once, in the field's metadata (:func:`param`: ``ge``/``gt``/
``le``/``lt``, ``pattern``, ``nonempty``, ``unique``, ``check``); cross-field checks go in the
dataclass's ``__post_init__``, whose ``ValueError`` is reported at the dataclass's key path.
:func:`check_fields` runs the same field checks on a directly constructed instance.

Every problem raises :class:`ConfigError` (a ``ValueError``) reading
``"<file>: <key path>: <what was expected>, got <value>"``, e.g.
``"fleer.yaml: settings[2].variants[0].name: expected a kebab-case name, got 'Day'"``. Unknown keys
list the valid ones; duplicate YAML keys and malformed YAML name the file and line.

Example:
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Grid:
    ...     spacing: float = param(0.1, gt=0)
    ...     nx: int = param(2, ge=1)
    >>> from_dict(Grid, {"nx": 3})
    Grid(spacing=0.1, nx=3)
    >>> from_dict(Grid, {"nx": 0}, source="g.yaml", path="grid")
    Traceback (most recent call last):
    ...
    vpr.data.config.ConfigError: g.yaml: grid.nx: expected a positive integer, got 0
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Literal, TypeVar, Union

import yaml

__all__ = ["ConfigError", "param", "from_dict", "load", "load_yaml", "check_fields", "convert",
           "as_plain", "config_keys", "KEBAB", "KEBAB_DOC"]

T = TypeVar("T")

#: lower-case names of [a-z0-9] parts joined by '-', '+' or '.' (settings, variants, presets)
KEBAB = r"[a-z0-9]+([.+-][a-z0-9]+)*"
KEBAB_DOC = "a lower-case name of [a-z0-9] parts joined by '-', '+' or '.'"


class ConfigError(ValueError):
    """A config problem at ``path`` (``settings[2].grid``) of ``source`` (a file name or None)."""

    def __init__(self, source: str | None, path: str, msg: str) -> None:
        self.source, self.path, self.msg = source, path, msg
        where = path or "<top>"
        super().__init__(f"{source}: {where}: {msg}" if source is not None else f"{where}: {msg}")


def param(default: Any = dataclasses.MISSING, *, default_factory: Any = dataclasses.MISSING,
          ge: float | None = None, gt: float | None = None, le: float | None = None,
          lt: float | None = None, pattern: str | None = None, pattern_doc: str | None = None,
          nonempty: bool = False, unique: bool = False, check: Callable[[Any], None] | None = None,
          internal: bool = False) -> Any:
    """A dataclass field with its checks.

    Args:
        default, default_factory: as in :func:`dataclasses.field`.
        ge, gt, le, lt: bounds of a number, or of every number of a sequence.
        pattern, pattern_doc: a regular expression a string must match in full, and its wording in
            the error message (default: the expression).
        nonempty, unique: a sequence must have items / distinct items.
        check: called with the converted value; a ``ValueError`` it raises is reported at the key.
        internal: not read from configs (e.g. the ``source`` file name): not a valid key.
    """
    meta = {"ge": ge, "gt": gt, "le": le, "lt": lt, "pattern": pattern, "pattern_doc": pattern_doc,
            "nonempty": nonempty, "unique": unique, "check": check, "internal": internal}
    return dataclasses.field(default=default, default_factory=default_factory, metadata={"config": meta})


_NO_META: dict[str, Any] = {"ge": None, "gt": None, "le": None, "lt": None, "pattern": None,
                            "pattern_doc": None, "nonempty": False, "unique": False, "check": None,
                            "internal": False}
_HINTS: dict[type, dict[str, Any]] = {}


def _meta(f: dataclasses.Field) -> dict[str, Any]:
    return f.metadata.get("config", _NO_META)


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _fields(cls: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if f.init and not _meta(f)["internal"]]


def config_keys(cls: type) -> list[str]:
    """The keys a config of dataclass ``cls`` may have, in field order."""
    return [f.name for f in _fields(cls)]


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path and not key.startswith("[") else f"{path}{key}"


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _describe(tp: Any) -> str:
    """How a type reads in messages: ``an integer``, ``a list of 3 numbers``, ``one of a, b``."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is int:
        return "an integer"
    if tp is float:
        return "a number"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    if origin is Literal:
        return "one of " + ", ".join(str(a) for a in args)
    if origin in (Union, types.UnionType):
        return " or ".join(_describe(a) for a in args if a is not type(None))
    if origin in (tuple, list):
        if origin is tuple and args and args[-1] is not Ellipsis:
            if all(a is float for a in args):
                return f"a list of {len(args)} numbers"
            return f"a list of {len(args)} items"
        return "a list"
    if dataclasses.is_dataclass(tp) or origin is dict:
        return "a mapping"
    return getattr(tp, "__name__", str(tp))


def convert(value: Any, tp: Any, path: str = "", source: str | None = None,
            meta: Mapping[str, Any] | None = None) -> Any:
    """``value`` checked against type ``tp`` (and the :func:`param` checks in ``meta``), converted
    (lists -> tuples, ints -> floats, mappings -> dataclasses). Raises :class:`ConfigError`."""
    meta = meta or _NO_META
    try:
        out = _convert(value, tp, path, source)
    except ConfigError as err:  # a bounded number: say the bounds, not only the type
        scalar = [a for a in typing.get_args(tp) if a is not type(None)] or [tp]
        if err.path == path and len(scalar) == 1 and scalar[0] in (int, float) and any(
                meta[k] is not None for k in ("ge", "gt", "le", "lt")):
            raise _fail(source, path, _bound_text(meta, scalar[0] is int), value) from None
        raise
    _check_meta(out, meta, path, source)
    return out


def _same_kind(value: Any, tp: Any) -> bool:
    """Whether raw ``value`` is of the kind that type ``tp`` reads (mapping, list, string, ...)."""
    origin = typing.get_origin(tp)
    if origin is Literal:
        return any(type(a) is type(value) for a in typing.get_args(tp))
    if isinstance(value, Mapping):
        return origin is dict or dataclasses.is_dataclass(tp)
    if isinstance(value, list | tuple):
        return origin in (tuple, list)
    if isinstance(value, bool):
        return tp is bool
    if isinstance(value, str):
        return tp is str or (dataclasses.is_dataclass(tp) and bool(getattr(tp, "config_shorthand", None)))
    if _is_number(value):
        return tp in (int, float)
    return tp is Any


def _fail(source: str | None, path: str, expected: str, value: Any) -> ConfigError:
    return ConfigError(source, path, f"expected {expected}, got {value!r}")


def _convert(value: Any, tp: Any, path: str, source: str | None) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any or tp is object:
        return _copy(value)
    if origin in (Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        if value is None:
            if len(options) < len(args):
                return None
            raise _fail(source, path, _describe(tp), value)
        for a in options:  # an instance of a plain class (e.g. a PanoramaFormat) as it is
            if isinstance(a, type) and a not in (int, float, bool, str) and isinstance(value, a):
                return value
        fitting = [a for a in options if _same_kind(value, a)]
        if len(fitting) == 1:  # the only option of the value's kind: its own errors are the clearest
            return _convert(value, fitting[0], path, source)
        for a in fitting:
            try:
                return _convert(value, a, path, source)
            except ConfigError:
                continue
        raise _fail(source, path, _describe(tp), value)
    if origin is Literal:
        if isinstance(value, bool) or value not in args:
            raise _fail(source, path, _describe(tp), value)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise _fail(source, path, "true or false", value)
        return value
    if tp is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise _fail(source, path, "an integer", value)
        return value
    if tp is float:
        if not _is_number(value) or not math.isfinite(value):
            raise _fail(source, path, "a finite number" if _is_number(value) else "a number", value)
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise _fail(source, path, "a string", value)
        return value
    if origin in (tuple, list):
        return _sequence(value, tp, origin, args, path, source)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise _fail(source, path, "a mapping", value)
        key_tp, val_tp = args or (str, Any)
        out = {}
        for k, v in value.items():
            if key_tp is str and not isinstance(k, str):
                raise ConfigError(source, _join(path, str(k)), f"expected a string key, got {k!r}")
            out[k] = _convert(v, val_tp, _join(path, str(k)), source)
        return out
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return from_dict(tp, value, source=source, path=path)
    if isinstance(tp, type):
        if not isinstance(value, tp):
            raise _fail(source, path, f"a {tp.__name__}", value)
        return value
    raise TypeError(f"vpr.data.config: unsupported field type {tp!r} at {path or '<top>'}")


def _sequence(value: Any, tp: Any, origin: Any, args: tuple, path: str, source: str | None) -> Any:
    fixed = origin is tuple and bool(args) and args[-1] is not Ellipsis
    if not isinstance(value, list | tuple) or (fixed and len(value) != len(args)):
        raise _fail(source, path, _describe(tp), value)
    if fixed and all(a is float for a in args):  # a vector: one message for the whole list
        if not all(_is_number(v) and math.isfinite(v) for v in value):
            raise _fail(source, path, _describe(tp), value)
        return tuple(float(v) for v in value)
    item_types = args if fixed else (args[0] if args else Any,) * len(value)
    items = [_convert(v, t, f"{path}[{i}]", source) for i, (v, t) in enumerate(zip(value, item_types,
                                                                                   strict=True))]
    return tuple(items) if origin is tuple else items


def _bound_text(meta: Mapping[str, Any], integer: bool) -> str:
    ge, gt, le, lt = meta["ge"], meta["gt"], meta["le"], meta["lt"]
    kind = "an integer" if integer else "a number"
    if le is None and lt is None:
        if (integer and ge == 1) or (not integer and gt == 0):
            return f"a positive {kind.split()[-1]}"
        if ge == 0:
            return f"a non-negative {kind.split()[-1]}"
    if ge is not None and le is not None:
        return f"{kind} in [{ge:g}, {le:g}]"
    parts = [f"{op} {b:g}" for op, b in ((">=", ge), (">", gt), ("<=", le), ("<", lt)) if b is not None]
    return f"{kind} {' and '.join(parts)}"


def _check_bounds(v: Any, meta: Mapping[str, Any], path: str, source: str | None) -> None:
    if isinstance(v, list | tuple):
        for i, x in enumerate(v):
            _check_bounds(x, meta, f"{path}[{i}]", source)
        return
    if not _is_number(v):
        return
    ge, gt, le, lt = meta["ge"], meta["gt"], meta["le"], meta["lt"]
    if ((ge is not None and v < ge) or (gt is not None and v <= gt) or (le is not None and v > le)
            or (lt is not None and v >= lt)):
        raise _fail(source, path, _bound_text(meta, isinstance(v, int)), v)


def _check_meta(v: Any, meta: Mapping[str, Any], path: str, source: str | None) -> None:
    if v is None:
        return
    if any(meta[k] is not None for k in ("ge", "gt", "le", "lt")):
        _check_bounds(v, meta, path, source)
    if meta["pattern"] is not None:
        for i, s in enumerate(v if isinstance(v, list | tuple) else [v]):
            if isinstance(s, str) and not re.fullmatch(meta["pattern"], s):
                where = f"{path}[{i}]" if isinstance(v, list | tuple) else path
                raise _fail(source, where, meta["pattern_doc"] or f"a string matching {meta['pattern']}", s)
    if isinstance(v, list | tuple | dict):
        if meta["nonempty"] and not v:
            raise _fail(source, path, "a non-empty " + ("mapping" if isinstance(v, dict) else "list"), v)
        if meta["unique"] and len(set(v)) != len(v):
            dup = next(x for i, x in enumerate(v) if x in list(v)[:i])
            raise ConfigError(source, path, f"expected distinct items, got {dup!r} twice in {list(v)}")
    if meta["check"] is not None:
        try:
            meta["check"](v)
        except ConfigError:
            raise
        except ValueError as err:
            raise ConfigError(source, path, str(err)) from None


def from_dict(cls: type[T], data: Any, source: str | None = "<dict>", path: str = "") -> T:
    """Build the frozen dataclass ``cls`` from a mapping (parsed YAML, JSON or keyword values).

    Missing keys take the field defaults; a string stands for ``{cls.config_shorthand: string}``
    when the class names such a field.

    Raises:
        ConfigError: ``"<source>: <path>.<key>: ..."``: not a mapping, an unknown key (the valid
            ones listed), a missing required key, a bad value, or a failed ``__post_init__`` check.
    """
    shorthand = getattr(cls, "config_shorthand", None)
    if isinstance(data, str) and shorthand:
        data = {shorthand: data}
    if not isinstance(data, Mapping):
        expected = f"a {shorthand} or a mapping" if shorthand else "a mapping"
        raise _fail(source, path, expected, data)
    fields = _fields(cls)
    names = [f.name for f in fields]
    unknown = [k for k in data if k not in names]
    if unknown:
        msg = f"unknown key; valid keys: {', '.join(names)}"
        raise ConfigError(source, _join(path, str(unknown[0])), msg)
    hints = _hints(cls)
    values: dict[str, Any] = {}
    for f in fields:
        key_path = _join(path, f.name)
        if f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(source, key_path, "missing required key")
            continue
        values[f.name] = convert(data[f.name], hints[f.name], key_path, source, _meta(f))
    return _construct(cls, values, source, path)


def _construct(cls: type[T], values: dict[str, Any], source: str | None, path: str) -> T:
    try:
        return cls(**values)
    except ConfigError as err:  # from check_fields in __post_init__: re-anchor the key path
        raise ConfigError(source, _join(path, err.path) if err.path else path, err.msg) from None
    except (ValueError, TypeError) as err:
        raise ConfigError(source, path, str(err)) from None


def check_fields(obj: Any) -> None:
    """Check (and convert in place) every field of a directly constructed frozen dataclass, as
    :func:`from_dict` does; call it first in ``__post_init__``. Raises :class:`ConfigError`."""
    hints = _hints(type(obj))
    for f in _fields(type(obj)):
        value = convert(getattr(obj, f.name), hints[f.name], f.name, None, _meta(f))
        object.__setattr__(obj, f.name, value)


class _UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader that rejects a key given twice in one mapping."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (first on line {seen[key] + 1})", key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def load_yaml(path: str | Path, text: str | None = None) -> Any:
    """Parse a YAML file (or ``text`` read from it) with duplicate keys rejected.

    This is the one YAML loader of panonav: every YAML file (configs, specs, poses, presets) is
    read through it.

    Raises:
        ValueError: ``"<path>: cannot read ..."``, ``"<path>: not a YAML text file ..."`` (binary or
            not UTF-8), ``"<path>: malformed YAML (line N): ..."`` (a duplicate key included).
    """
    if text is None:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as err:
            raise ValueError(f"{path}: cannot read config file: {err.strerror or err}") from None
        except UnicodeDecodeError as err:
            raise ValueError(f"{path}: not a YAML text file (not UTF-8 at byte {err.start})") from None
    if "\x00" in text:
        raise ValueError(f"{path}: not a YAML text file (binary data)")
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506  (a SafeLoader subclass)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f" (line {mark.line + 1})" if mark is not None else ""
        raise ValueError(f"{path}: malformed YAML{line}: {getattr(err, 'problem', None) or err}") from None


def load(cls: type[T], path: str | Path) -> T:
    """:func:`from_dict` of the YAML file ``path`` (errors name the file)."""
    return from_dict(cls, load_yaml(path), source=str(path))


def _copy(v: Any) -> Any:
    if isinstance(v, list | tuple):
        return [_copy(x) for x in v]
    if isinstance(v, dict):
        return {k: _copy(x) for k, x in v.items()}
    return v


def as_plain(obj: Any) -> Any:
    """Dataclasses -> dicts (internal fields left out), tuples -> lists, recursively: YAML/JSON data
    that :func:`from_dict` reads back into an equal object."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: as_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not _meta(f)["internal"]}
    if isinstance(obj, list | tuple):
        return [as_plain(x) for x in obj]
    if isinstance(obj, dict):
        return {k: as_plain(v) for k, v in obj.items()}
    return obj
