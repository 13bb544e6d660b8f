"""The before / after table of ``bench_env_vs_commit.sh``: medians over its rounds.

Reads the script's output (``== <commit> round <i>`` headers, then ``bench_env.py``'s rows)
and prints, per env and policy of the unwrapped rows (``--wrappers none``), the median over
rounds of env.step ms, physics ms and both ratio columns, the first commit seen as "before"
(the other commit: the script runs it first in every round), the second as "after"::

    bash benchmarks/bench_env_vs_commit.sh 3c4d9af 3 6   # ends by printing this table
    .venv/bin/python -m benchmarks.bench_env_summary LOG  # again, from a saved log
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
from collections import defaultdict

_HEADER = re.compile(r"^== (\S+) round \d+")
#: bench_env.py's numeric columns, in its order, after env, policy, wrappers and steps.
COLUMNS = ("env_ms", "phys_ms", "ratio_mean", "ratio_median")

Rows = dict[tuple[str, str], dict[str, list[tuple[float, ...]]]]


def parse(lines) -> tuple[list[str], Rows]:
    """(commits in order of appearance, {(env, policy): {commit: [row values per round]}})."""
    commits: list[str] = []
    rows: Rows = defaultdict(lambda: defaultdict(list))
    commit = None
    for line in lines:
        m = _HEADER.match(line)
        if m:
            commit = m.group(1)
            if commit not in commits:
                commits.append(commit)
            continue
        parts = line.split()
        if commit is None or len(parts) != 9 or parts[2] != "none" or not parts[3].isdigit():
            continue
        rows[(parts[0], parts[1])][commit].append(tuple(float(x) for x in parts[4:8]))
    return commits, rows


def table(commits: list[str], rows: Rows) -> str:
    """The Markdown table of medians, before = ``commits[0]``, after = ``commits[1]``."""
    if len(commits) != 2:
        raise ValueError(f"expected the rounds of two commits, found {commits}")
    before, after = commits

    def med(env_policy: tuple[str, str], commit: str, col: int) -> float:
        values = rows[env_policy][commit]
        if not values:
            raise ValueError(f"{env_policy} has no row for {commit}")
        return statistics.median(v[col] for v in values)

    out = ["| env | policy | env.step ms before / after | physics ms before / after | "
           "ratio (mean) before | after | ratio (median) before | after |",
           "|---|---|---|---|---|---|---|---|"]
    for key in rows:
        b = [med(key, before, c) for c in range(len(COLUMNS))]
        a = [med(key, after, c) for c in range(len(COLUMNS))]
        out.append(f"| {key[0]} | {key[1]} | {b[0]:.3f} / {a[0]:.3f} | {b[1]:.3f} / {a[1]:.3f} "
                   f"| {b[2]:.3f} | {a[2]:.3f} | {b[3]:.3f} | {a[3]:.3f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", help="saved output of bench_env_vs_commit.sh")
    args = parser.parse_args(argv)
    with open(args.log) as f:
        commits, rows = parse(f)
    try:
        print(f"medians over the rounds; before = {commits[0] if commits else '?'}, "
              f"after = {commits[1] if len(commits) > 1 else '?'}")
        print(table(commits, rows))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
