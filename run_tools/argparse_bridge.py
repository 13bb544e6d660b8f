"""Dataclass -> argparse (one option per field, help from field metadata), KEY=VALUE options."""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from collections.abc import Iterable, Sequence
from typing import Any

import yaml

from run_tools.errors import UsageError


def parse_key_values(items: Iterable[str], arg: str) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` strings; values are YAML scalars/collections (never evaluated)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"{arg} expects KEY=VALUE, got {item!r}")
        try:
            out[key] = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError as exc:
            msg = str(exc).replace("\n", " ")
            raise UsageError(f"{arg} {item!r}: value is not valid YAML ({msg})") from None
    return out


def field_help(text: str, **extra: Any) -> dict[str, Any]:
    """A dataclass field's metadata for :func:`dataclass_parser`: its ``--help`` text and,
    optionally, ``metavar`` and ``choices``."""
    return {"help": text, **extra}


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def dataclass_parser(cls: type, prog: str, description: str) -> argparse.ArgumentParser:
    """An argparse parser with one option per dataclass field (help from field metadata).

    Supported field types: ``int``, ``float``, ``str``, ``bool`` (``--x/--no-x``), their
    ``| None`` forms and ``list[str]`` (repeatable option). ``metadata["choices"]`` restricts
    values; a field without a default is a required option.
    """
    parser = argparse.ArgumentParser(
        prog=prog,
        description=description,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        allow_abbrev=False,  # so "given on the command line" detection is exact
    )
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        tp = hints[field.name]
        kwargs: dict[str, Any] = {"help": field.metadata.get("help", ""), "dest": field.name}
        if field.metadata.get("metavar"):
            kwargs["metavar"] = field.metadata["metavar"]
        if "choices" in field.metadata:
            kwargs["choices"] = field.metadata["choices"]
        args = typing.get_args(tp)
        origin = typing.get_origin(tp)
        if origin in (typing.Union, types.UnionType) and type(None) in args:
            tp = next(a for a in args if a is not type(None))
            origin = typing.get_origin(tp)
        if field.default is not dataclasses.MISSING:
            kwargs["default"] = field.default
        elif field.default_factory is not dataclasses.MISSING:
            kwargs["default"] = field.default_factory()
        else:
            kwargs["required"] = True
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif origin is list:
            kwargs["action"] = "append"
            kwargs["type"] = typing.get_args(tp)[0]
            kwargs["default"] = None  # argparse appends to a given default list
        elif tp in (int, float, str):
            kwargs["type"] = tp
        else:  # pragma: no cover - programming error
            raise TypeError(f"unsupported field type {tp} for {field.name}")
        parser.add_argument(_flag(field.name), **kwargs)
    return parser


def parse_dataclass(
    cls: type, argv: Sequence[str], prog: str, description: str
) -> tuple[Any, set[str]]:
    """Parse ``argv`` into ``cls``; also return the names of fields given on the command line."""
    parser = dataclass_parser(cls, prog, description)
    ns = parser.parse_args(list(argv))
    flags = {a.split("=", 1)[0] for a in argv if a.startswith("--")}
    given = {
        f.name
        for f in dataclasses.fields(cls)
        if _flag(f.name) in flags or "--no-" + f.name.replace("_", "-") in flags
    }
    values = vars(ns)
    for f in dataclasses.fields(cls):
        if values[f.name] is None and f.default_factory is not dataclasses.MISSING:
            values[f.name] = f.default_factory()
    return cls(**values), given
