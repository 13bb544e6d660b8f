"""``python -m eval.table A/results.json B/results.json ... [--out FILE]``: one Markdown table.

Columns: agent, env, success [95 % CI], episodes, timesteps (of the evaluated model),
wall-clock (of the training run), mean epsilon, mean tension / analytic minimum.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from eval.report import TABLE_COLUMNS, markdown_table, table_row
from run_tools.atomic import atomic_write_text
from run_tools.errors import UsageError, run_cli


def load_results(path: Path) -> dict[str, Any]:
    """Read one results.json (or the results.json inside a folder), with a clear error."""
    path = path / "results.json" if path.is_dir() else path
    if not path.is_file():
        raise UsageError(f"{path} does not exist")
    try:
        data = json.loads(path.read_text())
        data["summary"]["episodes"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise UsageError(f"{path} is not an eval results.json ({exc})") from None
    return data


def results_table(paths: list[Path]) -> str:
    rows = [table_row(load_results(p)) for p in paths]
    return markdown_table(TABLE_COLUMNS, rows)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m eval.table", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="+", type=Path,
                        help="results.json files (or folders holding one)")
    parser.add_argument("--out", type=Path, default=None,
                        help="write the table to this file (default: stdout)")
    args = parser.parse_args(argv)
    table = results_table(args.results)
    if args.out:
        atomic_write_text(args.out, table)
    else:
        sys.stdout.write(table)
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
