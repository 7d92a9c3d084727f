"""The accepted benchmark figures (benchmarks/accepted.py): comparison, flagging, acceptance
with its history, and the generated section of docs/benchmarks.md."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def accepted():
    spec = importlib.util.spec_from_file_location("accepted", ROOT / "benchmarks" / "accepted.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_figures_more_than_1_3_times_worse_are_flagged(accepted):
    acc = {"bench.py": {"a": {"value": 1.0}, "b": {"value": 1.0}, "c": {"value": 2.0}}}
    rows = accepted.compare("bench.py", {"a": (1.29, "s"), "b": (1.31, "s"), "c": (1.0, "x"),
                                         "d": (5.0, "s")}, acc)  # fmt: skip
    by = {r[0]: r for r in rows}
    assert [by[k][5] for k in "abcd"] == [False, True, False, False]
    assert by["c"][4] == pytest.approx(0.5) and by["d"][3] is None and by["d"][4] is None
    assert accepted.print_comparison("bench.py", {"b": (1.31, "s")}, acc) == 1


def test_accept_keeps_the_earlier_value_in_the_history(accepted, tmp_path):
    path = tmp_path / "acc.json"
    accepted.accept("bench.py", {"t": (2.0, "s")}, path=path, when="d1", where="m1", at="c1")
    data = accepted.accept("bench.py", {"t": (1.5, "s"), "u": (0.1, "x")}, path=path,
                           when="d2", where="m2", at="c2")  # fmt: skip
    assert data == accepted.load(path)
    t = data["bench.py"]["t"]
    assert (t["value"], t["date"], t["machine"], t["commit"]) == (1.5, "d2", "m2", "c2")
    assert t["history"] == [{"value": 2.0, "date": "d1", "commit": "c1", "machine": "m1"}]
    assert data["bench.py"]["u"]["history"] == []
    md = accepted.docs_section(data)
    assert "| t | 1.5 | s | d2 | c2 | m2 | 2 (d1, c1) |" in md


def test_docs_section_is_replaced_not_duplicated(accepted):
    data = {"b.py": {"t": {"value": 1.0, "unit": "s", "date": "d", "commit": "c",
                           "machine": "m", "history": []}}}  # fmt: skip
    once = accepted.with_docs_section("# Benchmarks\n\ntext\n", data)
    data["b.py"]["t"]["value"] = 3.0
    twice = accepted.with_docs_section(once, data)
    assert twice.count(accepted.BEGIN) == 1 and "| t | 3 | s |" in twice
    assert twice.startswith("# Benchmarks\n\ntext\n")


def test_docs_show_the_accepted_figures(accepted):
    # regenerate with: python benchmarks/accepted.py --docs
    text = (ROOT / "docs" / "benchmarks.md").read_text(encoding="utf-8")
    data = accepted.load()
    assert data, "benchmarks/accepted.json holds no accepted figures"
    assert accepted.with_docs_section(text, data) == text


def test_readme_table_is_replaced_between_its_markers(accepted):
    data = {"b.py": {"t": {"value": 1.0, "unit": "s", "date": "2026-01-02 03:04 UTC",
                           "commit": "c", "machine": "m", "history": []}}}  # fmt: skip
    text = f"# P\n\nprose\n\n{accepted.README_BEGIN}\nold\n{accepted.README_END}\n\n## Next\n"
    once = accepted.with_readme_table(text, data)
    assert "| `b.py` | t | 1 | s | 2026-01-02, c, m |" in once and "old" not in once
    data["b.py"]["t"]["value"] = 3.0
    twice = accepted.with_readme_table(once, data)
    assert twice.count(accepted.README_BEGIN) == 1 and "| `b.py` | t | 3 | s |" in twice
    assert twice.startswith("# P\n\nprose\n\n") and twice.endswith("\n\n## Next\n")
    with pytest.raises(ValueError, match="no generated performance table"):
        accepted.with_readme_table("# P\n", data)


def test_readme_shows_the_accepted_figures(accepted):
    # the README's performance table and docs/benchmarks.md come from the same file;
    # regenerate both with: python benchmarks/accepted.py --docs
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert accepted.with_readme_table(text, accepted.load()) == text
