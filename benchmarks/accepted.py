"""Accepted benchmark figures: what each benchmark last measured and a maintainer accepted.

``benchmarks/accepted.json`` keeps, per benchmark script and figure, the accepted value with
the machine, the date and the commit it was measured on, and every earlier accepted value
(the history).  A benchmark prints each new figure beside the accepted one with their ratio
and flags a figure more than ``WORSE`` (1.3) times worse; ``--accept`` on the benchmark's
command line records the new figures as accepted:

    python benchmarks/bench_core.py            # compare with the accepted figures
    python benchmarks/bench_core.py --accept   # ... and accept these figures

Every figure is "lower is better": a time or a time ratio (a benchmark that reports a
speed-up records its inverse).  ``python benchmarks/accepted.py --docs`` rewrites, from the
file, the generated history section of ``docs/benchmarks.md`` and the performance table of
``README.md`` (``tests/test_benchmarks_accepted.py`` checks that both are current).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
FILE = HERE / "accepted.json"
DOCS = HERE.parent / "docs" / "benchmarks.md"
WORSE = 1.3  # a figure this many times its accepted value (or more) is flagged
BEGIN = "<!-- ACCEPTED FIGURES: generated from benchmarks/accepted.json by python benchmarks/accepted.py --docs; do not edit -->"
END = "<!-- END OF ACCEPTED FIGURES -->"
README = HERE.parent / "README.md"
README_BEGIN = "<!-- PERFORMANCE TABLE: generated from benchmarks/accepted.json by python benchmarks/accepted.py --docs; do not edit -->"
README_END = "<!-- END OF PERFORMANCE TABLE -->"


def load(path: Path = FILE) -> dict:
    """The accepted figures: ``{script: {figure: {"value", "unit", "machine", "date", "commit",
    "history": [...]}}}`` (empty when the file does not exist)."""
    if not path.exists():
        return {}
    return json.loads(path.read_text(encoding="utf-8"))


def machine() -> str:
    """A short description of this machine: processor, cores, Python, and the load average
    when the figures were taken (a shared machine's figures depend on it)."""
    import os

    load = f", load {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    return (f"{platform.machine()}, {os.cpu_count()} cores, "
            f"{platform.python_implementation()} {platform.python_version()}{load}")  # fmt: skip


def commit() -> str:
    """The commit of the work tree (``+dirty`` when it has changes), or ``unknown``."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short=10", "HEAD"], cwd=HERE,
                              capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=HERE, capture_output=True, text=True, check=True).stdout  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty.strip() else "")


def compare(script: str, figures: dict, accepted: dict | None = None) -> list[tuple]:
    """Rows ``(figure, new, unit, accepted or None, ratio or None, flagged)`` for ``figures``
    ``{name: (value, unit)}`` of ``script`` against the accepted ones."""
    acc = (load() if accepted is None else accepted).get(script, {})
    rows = []
    for name, (value, unit) in figures.items():
        old = acc.get(name, {}).get("value")
        ratio = value / old if old else None
        rows.append((name, value, unit, old, ratio, ratio is not None and ratio > WORSE))
    return rows


def print_comparison(script: str, figures: dict, accepted: dict | None = None) -> int:
    """Print ``figures`` beside the accepted ones; return how many are flagged as worse."""
    rows = compare(script, figures, accepted)
    print(f"\nAgainst the accepted figures (benchmarks/accepted.json; flagged: > {WORSE}x worse)")
    w = max([58, *(len(r[0]) for r in rows)])
    print(f"   {'figure':{w}s} {'new':>11s} {'accepted':>11s} {'new/acc':>8s}")
    for name, value, unit, old, ratio, flag in rows:
        acc = f"{old:.4g}" if old is not None else "-"
        rat = f"{ratio:.2f}" if ratio is not None else "new"
        mark = "  WORSE" if flag else ""
        print(f"   {name:{w}s} {value:9.4g} {unit:1s} {acc:>11s} {rat:>8s}{mark}")
    bad = sum(r[5] for r in rows)
    if bad:
        print(f"   {bad} figure(s) more than {WORSE}x worse than accepted")
    return bad


def accept(script: str, figures: dict, *, path: Path = FILE, when: str | None = None,
           where: str | None = None, at: str | None = None) -> dict:  # fmt: skip
    """Record ``figures`` ``{name: (value, unit)}`` of ``script`` as accepted (the previous
    accepted value of each goes into its history); returns the whole file's content."""
    data = load(path)
    entry = data.setdefault(script, {})
    when = when or _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    where = where or machine()
    at = at or commit()
    for name, (value, unit) in figures.items():
        old = entry.get(name)
        history = []
        if old is not None:
            history = old.get("history", []) + [{k: old[k] for k in ("value", "date", "commit",
                                                                     "machine")}]  # fmt: skip
        entry[name] = {"value": float(value), "unit": unit, "date": when, "commit": at,
                       "machine": where, "history": history}  # fmt: skip
    path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return data


def report(script: str, figures: dict, accept_new: bool) -> int:
    """What a benchmark calls at its end: compare, and with ``accept_new`` record."""
    bad = print_comparison(script, figures)
    if accept_new:
        accept(script, figures)
        print(f"   accepted: written to {FILE.relative_to(HERE.parent)} (run python "
              "benchmarks/accepted.py --docs to update docs/benchmarks.md and README.md)")  # fmt: skip
    return bad


def docs_section(data: dict) -> str:
    """The generated Markdown section of docs/benchmarks.md: the accepted figures and their
    history, per benchmark."""
    lines = [BEGIN, "", "## Accepted figures and their history", "",
             "Generated from `benchmarks/accepted.json` (`python benchmarks/accepted.py "
             "--docs`).  A benchmark prints each new figure beside the accepted one and flags "
             f"it when it is more than {WORSE}x worse; `--accept` records the new figures.  "
             "All figures are lower-is-better: seconds, or a time ratio against the baseline "
             "measured in the same process.", ""]  # fmt: skip
    for script in sorted(data):
        lines += [f"### `{script}`", "",
                  "| figure | accepted | unit | date | commit | machine | earlier |",
                  "| --- | ---: | --- | --- | --- | --- | --- |"]  # fmt: skip
        for name, e in data[script].items():
            earlier = "; ".join(f"{h['value']:.4g} ({h['date'][:10]}, {h['commit']})"
                                for h in reversed(e.get("history", [])))  # fmt: skip
            lines.append(f"| {name} | {e['value']:.4g} | {e['unit']} | {e['date']} | "
                         f"{e['commit']} | {e['machine']} | {earlier or '-'} |")  # fmt: skip
        lines.append("")
    lines.append(END)
    return "\n".join(lines) + "\n"


def with_docs_section(text: str, data: dict) -> str:
    """``text`` (docs/benchmarks.md) with its generated section replaced (or appended)."""
    section = docs_section(data)
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1].lstrip("\n")
        return head + section + (("\n" + tail) if tail else "")
    return text.rstrip("\n") + "\n\n" + section


def readme_table(data: dict) -> str:
    """The generated performance table of README.md: every accepted figure (no history),
    with where and when it was measured."""
    lines = [README_BEGIN, "",
             "| benchmark | figure | accepted | unit | measured (date, commit, machine) |",
             "| --- | --- | ---: | --- | --- |"]  # fmt: skip
    for script in sorted(data):
        for name, e in data[script].items():
            lines.append(f"| `{script}` | {name} | {e['value']:.4g} | {e['unit']} | "
                         f"{e['date'][:10]}, {e['commit']}, {e['machine']} |")  # fmt: skip
    lines += ["", README_END]
    return "\n".join(lines) + "\n"


def with_readme_table(text: str, data: dict) -> str:
    """``text`` (README.md) with its generated performance table replaced; the markers must
    be there (the table has its place in the README's prose)."""
    if README_BEGIN not in text or README_END not in text:
        raise ValueError(f"README.md has no generated performance table (markers {README_BEGIN!r}"
                         f" ... {README_END!r})")  # fmt: skip
    head, rest = text.split(README_BEGIN, 1)
    tail = rest.split(README_END, 1)[1].lstrip("\n")
    return head + readme_table(data) + (("\n" + tail) if tail else "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--docs", action="store_true",
                    help="rewrite the section of docs/benchmarks.md and the table of README.md")  # fmt: skip
    a = ap.parse_args(argv)
    data = load()
    if a.docs:
        DOCS.write_text(with_docs_section(DOCS.read_text(encoding="utf-8"), data), encoding="utf-8")
        README.write_text(with_readme_table(README.read_text(encoding="utf-8"), data),
                          encoding="utf-8")  # fmt: skip
        print(f"wrote {DOCS} and {README}")
    else:
        print(docs_section(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())
