"""Pieces every task's docstring spec is rendered with: tables and lists from the definitions.

A task's spec (``tasks.hold_doc``, ``tasks.lift_doc``) is a template filled from the code's
own definitions; these helpers render the parts every spec has the same way (the observation
table, the reward list, the argument list) and re-fill the paragraphs the numbers made
uneven. ``tests/test_env_spec.py`` and ``tests/test_lift_env.py`` check the rendered texts
against the spaces.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Mapping

from grasp_env.envs.config import MAX_WEIGHT, Argument
from grasp_env.envs.observation import OBS_CLIP
from grasp_env.shapes import ObjectShape

__all__ = ["argument_list", "clip_text", "layout_table", "refill", "reward_list"]


def clip_text() -> str:
    """The observation bound as the specs print it (``1e6``)."""
    return f"{OBS_CLIP:.0e}".replace("e+0", "e")


def layout_table(layout: Mapping[str, int], docs: Mapping[str, str]) -> str:
    """The observation layout as an rst table: index, name, size, meaning."""
    rule = "    ====  ==============  ====  ======================================"
    lines = [rule, "    idx   name            size  meaning", rule]
    start = 0
    for name, size in layout.items():
        lines.append(f"    {start:<4d}  {name:<14s}  {size:<4d}  {docs[name]}")
        start += size
    lines += [rule, f"    total size {start}"]
    return "\n".join(lines)


def reward_list(names: tuple[str, ...], weights: Mapping[str, float],
                definitions: Mapping[str, str]) -> str:
    """One bullet per reward term: name, default weight, definition."""
    return "\n".join(f"    - ``{t}`` (default weight {weights[t]:g}): {definitions[t]}"
                     for t in names)


def argument_list(shape: ObjectShape, arguments: tuple[Argument, ...], limits: str) -> str:
    """One bullet per argument: the shape's size range first (``limits``: what it must stay
    within), then ``arguments``, then the reward weights."""
    lines = [f"    - ``{shape.size_name}_range`` (default: see Starting State): (low, high) "
             f"object {shape.size_name}, m; outside {limits} raises"]
    for a in arguments:
        default = f": {a.default_doc}" if a.default_doc else f" {a.default!r}"
        lines.append(f"    - ``{a.name}`` (default{default}): {a.doc}")
    lines.append("    - ``<term>_weight`` for every reward term (see Rewards), |w| <= "
                 f"{int(MAX_WEIGHT):,}")
    return "\n".join(lines)


def refill(text: str, width: int = 92) -> str:
    """Re-fill the paragraphs and bullets (inserted text makes lines uneven); the title,
    headings and the observation table stay as they are."""
    out: list[str] = []
    para: list[str] = []
    hang = "    "

    def flush() -> None:
        if para:
            out.append(textwrap.fill(" ".join(para), width, initial_indent="    ",
                                     subsequent_indent=hang, break_on_hyphens=False,
                                     break_long_words=False))
            para.clear()

    for i, line in enumerate(text.split("\n")):
        s = line.strip()
        verbatim = (i == 0 or not s or s.startswith(("## ", "====", "idx ", "total size"))
                    or re.match(r"\d+\s+[a-z_]+\s+\d+\s{2}", s) is not None)
        if verbatim or s.startswith("- "):
            flush()
        if verbatim:
            out.append(line)
            continue
        if s.startswith("- "):
            hang = "      "
        elif not para:
            hang = "    "
        para.append(s)
    flush()
    return "\n".join(out)
