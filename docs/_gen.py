"""Generate the documentation's tables from the package (called by conf.py at build time).

Everything written here is computed from ``ifmdh_tf`` itself - the parameter provenance,
the sympy-derived H-blocks, the effect catalogue, the command-line help and the list of
top-level names - so the pages cannot drift from the code.  Files go to
``docs/_generated/`` (not a source directory of its own: pages ``{include}`` them).
"""

from __future__ import annotations

import argparse
import inspect
import os
import re
from pathlib import Path


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _cell(v) -> str:
    if isinstance(v, float):
        if v == 0 or (1e-3 <= abs(v) < 1e5):
            s = f"{v:.6g}"
        else:
            s = f"{v:.6e}".replace("e-0", "e-").replace("e+0", "e+")
        return s
    return str(v).replace("|", "\\|").replace("\n", " ")


def _value_cell(v) -> str:
    """A preset value: a number as a float, a switch's word ("signed") or flag as it is."""
    return _cell(float(v) if isinstance(v, int | float) and not isinstance(v, bool) else v)


def provenance_markdown(name: str = "paper") -> str:
    from ifmdh_tf.parameters import presets

    prov = presets.provenance(name)
    lines = ["| key | value | unit | source | note |", "|---|---|---|---|---|"]
    for key, row in prov.items():
        lines.append(f"| `{key}` | {_value_cell(row['value'])} | {_cell(row['unit'])} | "
                     f"{row['source']} | {_cell(row['note'])} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def provenance_counts_markdown(name: str = "paper") -> str:
    from ifmdh_tf.parameters import presets

    prov = presets.provenance(name)
    counts: dict[str, list[str]] = {}
    for key, row in prov.items():
        counts.setdefault(row["source"], []).append(key)
    lines = ["| source | values | keys |", "|---|---|---|"]
    for src in sorted(counts):
        keys = ", ".join(f"`{k}`" for k in counts[src])
        lines.append(f"| {src} | {len(counts[src])} | {keys} |")
    return "\n".join(lines) + "\n"


def preset_differences_markdown() -> str:
    """Values in which the presets differ from ``paper``."""
    from ifmdh_tf.parameters import presets

    base = presets.provenance("paper")
    lines = ["| preset | key | value | source | note |", "|---|---|---|---|---|"]
    for name in presets.NAMES:
        if name == "paper":
            continue
        for key, row in presets.provenance(name).items():
            ref = base.get(key, {})  # a table the paper's model has not (the relief valve)
            if row["value"] != ref.get("value") or row["note"] != ref.get("note"):
                lines.append(f"| {name} | `{key}` | {_value_cell(row['value'])} | "
                             f"{row['source']} | {_cell(row['note'])} |")  # fmt: skip
    if len(lines) == 2:
        lines.append("| – | – | – | – | the presets equal `paper` |")
    return "\n".join(lines) + "\n"


def table1_markdown() -> str:
    """Table 1 as printed and in the model's loss form (from the ``paper`` preset)."""
    from ifmdh_tf.parameters import presets

    p = presets.provenance("paper")
    rows = [
        ("C_wp", "pump.C_wp", "4.236 × 10⁻⁷ m³/r", "speed term *adds* flow",
         "C_wp = −4.236e-7/(2π)"),
        ("C_pp", "pump.C_pp", "−3.392 × 10⁻¹²", "negative pressure coefficient",
         "C_pp = +3.392e-12"),
        ("C_wm", "hydraulic_motor.C_wm", "3.121 × 10⁻⁶ m³/r", "flow lost",
         "C_wm = +3.121e-6/(2π)"),
        ("C_pm", "hydraulic_motor.C_pm", "8.214 × 10⁻¹³", "flow lost", "C_pm = +8.214e-13"),
    ]  # fmt: skip
    lines = [
        "| coefficient | Table 1 (signed, per rev) | meaning in Table 1 "
        "| loss form (this page) | preset value [SI] |",
        "|---|---|---|---|---|",
    ]
    for sym, key, printed, meaning, loss in rows:
        v = float(p[key]["value"])
        lines.append(f"| `{sym}` | {printed} | {meaning} | {loss} | {_cell(v)} {p[key]['unit']} |")
    return "\n".join(lines) + "\n"


def params_keys_markdown() -> str:
    """Every key of every section of a parameter file (the optional tables included), with
    unit, rule and default."""
    import dataclasses

    from ifmdh_tf.parameters import sections as PS

    lines = ["| section | key | unit | meaning | rule | default |", "|---|---|---|---|---|---|"]
    tables = [(s, PS.section_keys(s)) for s in PS.SECTIONS]
    tables += [
        (s, {f.name: f for f in dataclasses.fields(k)}) for s, k in PS.OPTIONAL_TABLES.items()
    ]
    for section, keys in tables:
        for key, f in keys.items():
            md = f.metadata
            if f.default is dataclasses.MISSING:
                default = "required"
            else:
                default = "not checked" if f.default is None else _cell(f.default)
            unit, doc, rule = (_cell(md.get(k, "")) for k in ("unit", "doc", "rule"))
            lines.append(f"| `[{section}]` | `{key}` | {unit} | {doc} | {rule} | {default} |")
    return "\n".join(lines) + "\n"


def _latex(expr) -> str:
    """LaTeX of a sympy expression with the loss coefficients written C_{ωp} (not ℘)."""
    import sympy as sp

    names = {"C_wp": r"C_{\omega p}", "C_wm": r"C_{\omega m}"}
    sym_names = {x: names[x.name] for x in expr.free_symbols if x.name in names}
    return sp.latex(expr, symbol_names=sym_names)


def _rst_to_md(text: str) -> str:
    """Inline RST of a docstring summary line as Markdown code spans."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"`\1`", text)
    return text.replace("``", "`")


def hblocks_markdown() -> str:
    import sympy as sp

    from ifmdh_tf.blocks import hblocks as blocks

    out = []
    printed = blocks.transfer_functions()
    general = blocks.transfer_functions(general=True)
    out.append("### As printed (i_d = r = η = 1)\n")
    for name, expr in printed.items():
        sym = f"H_{{{name[1:]}}}"
        out.append(f"$$\n{sym} = {_latex(expr)}\n$$\n")
    out.append("### With the combiner-box ratio i_d, reducer ratio r and efficiency η\n")
    for name, expr in general.items():
        if sp.simplify(expr - printed[name]) == 0:
            continue
        sym = f"H_{{{name[1:]}}}"
        out.append(f"$$\n{sym} = {_latex(expr)}\n$$\n")
    return "\n".join(out)


def laplace_markdown() -> str:

    from ifmdh_tf.blocks import hblocks as blocks

    out = []
    for key, eq in blocks.laplace_equations().items():
        out.append(f"$$\n{_latex(eq.lhs)} = {_latex(eq.rhs)} \\tag{{{key}}}\n$$\n")
    return "\n".join(out)


def effects_markdown() -> str:
    from ifmdh_tf.physics.effects import CATALOGUE

    lines = ["| effect | parameters | what it changes |", "|---|---|---|"]
    for name, spec in CATALOGUE.items():
        ps = ", ".join(([f"`{spec.per}`"] if spec.per else [])
                       + [f"`{p.name}` [{p.unit}]" for p in spec.params])  # fmt: skip
        lines.append(f"| `{name}` | {ps} | {_cell(spec.changes)} |")
    return "\n".join(lines) + "\n"


def cli_help_text() -> str:
    from ifmdh_tf.cli import build_parser

    os.environ["COLUMNS"] = "96"
    ap = build_parser()
    out = [ap.format_help()]
    for action in ap._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out.append(f"\n$ ifmdh {name} --help\n{sub.format_help()}")
    return "\n".join(out)


def toplevel_markdown() -> str:
    import ifmdh_tf

    lines = ["| name | what | documented in |", "|---|---|---|"]
    for name in ifmdh_tf.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(ifmdh_tf, name)
        if inspect.ismodule(obj):
            doc = _rst_to_md((obj.__doc__ or "").strip().splitlines()[0])
            lines.append(f"| `ifmdh_tf.{name}` | {_cell(doc)} | {{py:mod}}`{obj.__name__}` |")
            continue
        mod = getattr(obj, "__module__", "ifmdh_tf")
        doc = (inspect.getdoc(obj) or "").strip().splitlines()
        first = _rst_to_md(doc[0]) if doc else ""
        role = "py:class" if inspect.isclass(obj) else "py:func"
        lines.append(f"| `ifmdh_tf.{name}` | {_cell(first)} | {{{role}}}`{mod}.{name}` |")
    return "\n".join(lines) + "\n"


#: the layer folders of the package, bottom up (the API reference has one section each)
LAYERS = tuple(__import__("ifmdh_tf")._SUBPACKAGES)


def api_groups() -> tuple:
    """(title, module names) per layer, read from the package's folders: a module added to a
    layer appears in the reference without a change here; the face (``errors``, ``cli``) first."""
    import importlib

    root = Path(importlib.import_module("ifmdh_tf").__file__).parent
    groups = [("The face: errors and the command line", ("errors", "cli"))]
    for layer in LAYERS:
        mods = sorted(p.stem for p in (root / layer).glob("*.py") if not p.stem.startswith("_"))
        names = (layer,) + tuple(f"{layer}.{m}" for m in mods)
        doc = (importlib.import_module(f"ifmdh_tf.{layer}").__doc__ or layer).strip()
        first = re.split(r"\.\s|:\s|\s\(|\.$", doc.split("\n\n")[0].replace("\n", " "))[0]
        groups.append((f"{layer}/ — {first}", names))
    return tuple(groups)


def layers_markdown() -> str:
    """The layer table of the architecture page: each folder, bottom up, with its modules and
    what its ``__init__`` says it holds (read from the package, so it follows a move)."""
    import importlib

    lines = ["| layer (bottom up) | modules | what it holds |", "|---|---|---|"]
    lines.append("| foundation | `errors`, `_version` | the error classes every module raises; "
                 "the version |")  # fmt: skip
    for _title, names in api_groups()[1:]:
        layer = names[0]
        mods = ", ".join(f"`{n.split('.', 1)[1]}`" for n in names[1:])
        doc = (importlib.import_module(f"ifmdh_tf.{layer}").__doc__ or "").strip()
        what = _cell(_rst_to_md(" ".join(doc.split("\n\n")[0].split())))
        lines.append(f"| `{layer}/` | {mods} | {what} |")
    face = (
        "the top-level names, each imported on first use; the `ifmdh` command; the old "
        "module paths (deprecated)"
    )
    lines.append(f"| the face | `__init__`, `cli`, `_aliases` | {face} |")
    return "\n".join(lines) + "\n"


def api_pages(stub_dir: Path) -> str:
    """One automodule page per public module (``docs/generated/``) and the index tables.

    The stubs are written here rather than by autosummary, so that the page of a module is
    never confused with a top-level function; stubs of modules no longer listed (renamed or
    moved) are removed.
    """
    import importlib
    import importlib.util

    out = []
    listed: set[str] = set()
    for title, mods in api_groups():
        names = [f"ifmdh_tf.{m}" for m in mods if importlib.util.find_spec(f"ifmdh_tf.{m}")]
        out += [f"## {title}", "", "| module | |", "|---|---|"]
        for name in names:
            mod = importlib.import_module(name)
            first = (mod.__doc__ or "").strip().splitlines()
            summary = _cell(_rst_to_md(first[0])) if first else ""
            out.append(f"| {{doc}}`{name} <generated/{name}>` | {summary} |")
            title_line = name.replace("_", "\\_")
            _write(
                stub_dir / f"{name}.rst",
                f"{title_line}\n{'=' * len(title_line)}\n\n.. automodule:: {name}\n",
            )
        out += ["", "```{toctree}", ":hidden:", ""] + [f"generated/{n}" for n in names]
        out += ["```", ""]
        listed.update(names)
    for stale in stub_dir.glob("ifmdh_tf*.rst"):
        if stale.stem not in listed:
            stale.unlink()
    return "\n".join(out)


def _first_figure(nb, cache_dir: Path) -> bytes | None:
    """The first PNG output of ``nb``'s executed copy in the docs' jupyter cache (None if the
    notebook, with its present code, has not been executed yet)."""
    import base64

    try:
        from jupyter_cache import get_cache

        cache = get_cache(str(cache_dir))
        record = cache.match_cache_notebook(nb)
    except Exception:  # noqa: BLE001 - no cache, or not executed with this code
        return None
    executed = cache.get_cache_bundle(record.pk).nb
    for cell in executed.cells:
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if "image/png" in data:
                return base64.b64decode(data["image/png"])
    return None


def gallery_markdown(outdir: Path, notebook_dir: Path, cache_dir: Path) -> str:
    """A card per notebook: its first figure (from the executed outputs), title and summary."""
    import nbformat

    cards = []
    for path in sorted(notebook_dir.glob("[0-9][0-9]_*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        text = next(c.source for c in nb.cells if c.cell_type == "markdown")
        lines = [ln.strip() for ln in text.strip().splitlines()]
        title = lines[0].lstrip("# ").strip()
        body = " ".join(ln for ln in lines[1:] if ln)
        summary = re.split(r"(?<=[a-z0-9)])\.\s+(?=[A-Z])", body)[0].rstrip(".") + "."
        png = _first_figure(nb, cache_dir)
        card = ["::::{container} ifmdh-card", ""]
        if png is not None:
            thumb = outdir / "thumbs" / f"{path.stem}.png"
            thumb.parent.mkdir(parents=True, exist_ok=True)
            if not thumb.exists() or thumb.read_bytes() != png:
                thumb.write_bytes(png)
            card += [f"```{{image}} /_generated/thumbs/{path.stem}.png",
                     f":alt: first figure of {title}",
                     f":target: notebooks/{path.stem}.html", "```", ""]  # fmt: skip
        else:
            card += ["*(the thumbnail is the notebook's first figure; this build has not "
                     "executed the notebook)*", ""]  # fmt: skip
        card += [f"**{{doc}}`{title} <notebooks/{path.stem}>`**", "", _cell(summary), "", "::::"]
        cards.append("\n".join(card))
    return ":::::{container} ifmdh-gallery\n\n" + "\n\n".join(cards) + "\n\n:::::\n"


def generate_all(outdir: Path) -> None:
    from _equations import markdown as equations_markdown
    from _figures import generate as generate_figures

    outdir = Path(outdir)
    generate_figures(outdir)
    for name, text in equations_markdown().items():
        _write(outdir / name, text)
    _write(outdir / "provenance_paper.md", provenance_markdown("paper"))
    _write(outdir / "provenance_counts.md", provenance_counts_markdown("paper"))
    _write(outdir / "preset_differences.md", preset_differences_markdown())
    _write(outdir / "table1.md", table1_markdown())
    _write(outdir / "hblocks.md", hblocks_markdown())
    _write(outdir / "laplace.md", laplace_markdown())
    _write(outdir / "effects.md", effects_markdown())
    _write(outdir / "params_keys.md", params_keys_markdown())
    _write(outdir / "cli_help.txt", cli_help_text())
    _write(outdir / "toplevel.md", toplevel_markdown())
    _write(outdir / "layers.md", layers_markdown())
    docs = outdir.parent
    cache = docs / "_build" / ".jupyter_cache"
    gallery = gallery_markdown(outdir, docs.parent / "notebooks", cache)
    _write(outdir / "gallery.md", gallery)
    _write(outdir / "api_modules.md", api_pages(outdir.parent / "generated"))


if __name__ == "__main__":  # pragma: no cover
    generate_all(Path(__file__).resolve().parent / "_generated")
