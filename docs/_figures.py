"""Figures of the documentation, drawn with matplotlib when the pages are built.

* :func:`drive_schematic` - the drive chain and its sensors; the chain's parts and the
  channels come from the package (the sections of a parameter file, the data-file channels),
  so a part or sensor the model lacks cannot be drawn.
* :func:`figure2_diagram` - the paper's Figure 2 as :func:`ifmdh_tf.block_diagram` wires it:
  every arrow is a connection of that interconnection (a signal a block reads, from the block
  that writes it), read from the system itself.

The files go to ``docs/_generated/`` as SVG (no timestamps, a fixed hash salt: a build that
changes nothing writes the same bytes).
"""

from __future__ import annotations

from pathlib import Path

#: the chain from the supply to the load: (part, label, parameter-file section or None)
CHAIN = (
    ("inverter", "inverter\n$f_s$, V/f", "inverter"),
    ("e_motor", "induction\nmotor", "motor"),
    ("combiner", "combiner\nbox $i_d$", "drive"),
    ("coupling_pump", "coupling\n$K_p$", "coupling_pump"),
    ("pump", "piston\npump", "pump"),
    ("line", "line $V$, $E_{eff}$\nrelief valve", "line"),
    ("hydraulic_motor", "hydraulic\nmotor", "hydraulic_motor"),
    ("reducer", "reducer\n$r$, $\\eta$", "reducer"),
    ("coupling_load", "coupling\n$K_m$", "coupling_load"),
    ("load", "load\n$T_l$", "load"),
)
#: data-file channel -> the part whose shaft or port it measures
SENSOR_AT = {"n_e_rpm": "e_motor", "T_e_Nm": "e_motor", "T_sh_Nm": "coupling_pump",
             "n_p_rpm": "pump", "q_p_Lmin": "pump", "p_MPa": "line", "q_m_Lmin":
             "hydraulic_motor", "n_m_rpm": "hydraulic_motor", "n_T_rpm": "load"}  # fmt: skip


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.svg")
    fig.savefig(tmp, format="svg", metadata={"Date": None}, bbox_inches="tight")
    plt.close(fig)
    new = tmp.read_bytes()
    if not path.exists() or path.read_bytes() != new:
        tmp.replace(path)
    else:
        tmp.unlink()


def _setup():
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["svg.hashsalt"] = "ifmdh_tf-docs"
    matplotlib.rcParams["font.size"] = 9


def drive_schematic(path: Path) -> None:
    """The drive chain, inverter to load, with every sensor channel of a data file."""
    _setup()
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, FancyBboxPatch

    from ifmdh_tf.parameters import sections
    from ifmdh_tf.physics import names

    known = set(sections.SECTIONS) | set(sections.OPTIONAL_TABLES)
    for _part, _label, section in CHAIN:
        assert section in known, f"schematic: no parameter section {section!r}"
    assert set(SENSOR_AT) == set(names.CHANNELS), "schematic: the channels changed"
    fig, ax = plt.subplots(figsize=(11.5, 3.0))
    w, h, gap = 1.0, 0.8, 0.25
    x = {}
    for i, (part, label, _section) in enumerate(CHAIN):
        x0 = i * (w + gap)
        x[part] = x0 + w / 2
        hydraulic = part in ("pump", "line", "hydraulic_motor")
        face = "#dcebf7" if hydraulic else ("#fbe5d6" if part in ("inverter", "e_motor")
                                            else "#eeeeee")  # fmt: skip
        ax.add_patch(FancyBboxPatch((x0, 0), w, h, boxstyle="round,pad=0.02", fc=face,
                                    ec="black", lw=0.8))  # fmt: skip
        ax.text(x0 + w / 2, h / 2, label, ha="center", va="center", fontsize=8)
        if i:
            style = "-|>" if part in ("line", "hydraulic_motor") else "-"
            lw = 2.5 if part in ("line", "hydraulic_motor") else 1.8
            color = "#2f6fa7" if style == "-|>" else "black"
            ax.annotate("", (x0, h / 2), (x0 - gap, h / 2),
                        arrowprops={"arrowstyle": style, "lw": lw, "color": color})  # fmt: skip
    ax.text(x["e_motor"] - 0.4, -0.55, "electric", fontsize=7, color="#a05a2c")
    ax.text(x["pump"] - 0.4, -0.55, "hydraulic (oil flow)", fontsize=7, color="#2f6fa7")
    ax.text(x["reducer"] - 0.4, -0.55, "mechanical (shafts)", fontsize=7, color="#555555")
    count: dict[str, int] = {}
    for ch, part in SENSOR_AT.items():
        k = count.get(part, 0)
        count[part] = k + 1
        cx, cy = x[part] - 0.25 + 0.5 * (k % 2), h + 0.45
        ax.add_patch(Circle((cx, cy), 0.17, fc="white", ec="#7a1f1f", lw=0.9))
        ax.plot([cx, cx], [cy - 0.17, h + 0.02], color="#7a1f1f", lw=0.6)
        ax.text(cx - 0.05, cy + 0.2, ch, ha="left", va="bottom", fontsize=6.5, rotation=35,
                rotation_mode="anchor", family="monospace")  # fmt: skip
    ax.set_xlim(-0.2, len(CHAIN) * (w + gap))
    ax.set_ylim(-0.7, h + 1.9)
    ax.set_aspect("equal")
    ax.axis("off")
    _save(fig, path)


#: where each subsystem of the Figure-2 interconnection is drawn: name -> (x, y, row) with row
#: "main" (signal left to right), "back" (feedback below, right to left) or "top"
LAYOUT = {
    "motor": (1.4, 0.0, "main"), "H12": (2.8, 0.0, "main"), "sum_e": (3.9, 0.0, "main"),
    "H21": (5.1, 0.0, "main"), "sum_p": (6.2, 0.0, "main"), "H5": (7.6, 0.0, "main"),
    "H32": (9.0, 0.0, "main"), "sum_m": (10.1, 0.0, "main"), "H41": (11.3, 0.0, "main"),
    "sum_T": (12.4, 0.0, "main"), "H11": (5.1, -1.55, "back"), "H22": (7.6, -0.95, "back"),
    "H31": (11.3, -1.3, "back"), "H42": (12.4, 1.4, "top"),
}  # fmt: skip
_TEX = {"omega_e": r"$\omega_e$", "omega_p": r"$\omega_p$", "omega_m": r"$\omega_m$",
        "omega_T": r"$\omega_T$", "P": "$P$", "T_e": "$T_e$", "f_s": "$f_s$",
        "T_l": "$T_l$"}  # fmt: skip


def _wires(diagram) -> list[tuple[str, str, str]]:
    """(signal, source subsystem or 'in', target subsystem or 'out') of the interconnection."""
    writes = {}
    for sub in diagram.syslist:
        for lbl in sub.output_labels:
            writes[lbl] = sub.name
    wires = []
    for sub in diagram.syslist:
        for lbl in sub.input_labels:
            wires.append((lbl, writes.get(lbl, "in"), sub.name))
    for lbl in diagram.output_labels[:4]:
        if lbl == "omega_T":
            wires.append((lbl, writes[lbl], "out"))
    return wires


def figure2_diagram(path: Path) -> None:
    """The Figure-2 block diagram as the package's interconnection wires it."""
    _setup()
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    import ifmdh_tf

    diagram = ifmdh_tf.block_diagram(ifmdh_tf.presets.paper())
    names = [s.name for s in diagram.syslist]
    assert sorted(names) == sorted(LAYOUT), f"Figure 2: the diagram's blocks changed: {names}"
    fig, ax = plt.subplots(figsize=(12.0, 3.8))
    bw, bh, r = 0.8, 0.55, 0.17

    def box(name):
        x, y, row = LAYOUT[name]
        if name.startswith("sum"):
            return x - r, x + r, y - r, y + r
        wide = 1.0 if name in ("motor", "H5") else bw
        return x - wide / 2, x + wide / 2, y - bh / 2, y + bh / 2

    for name in names:
        x, y, row = LAYOUT[name]
        x0, x1, y0, y1 = box(name)
        if name.startswith("sum"):
            ax.add_patch(Circle((x, y), r, fc="white", ec="black", lw=0.9))
            ax.text(x, y, "+", ha="center", va="center", fontsize=10)
            continue
        nonlinear = name in ("motor", "H5")
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc="#fbe5d6" if nonlinear
                               else "#dcebf7", ec="black", lw=0.9))  # fmt: skip
        label = {"motor": "motor\nEq. (1)", "H5": "$H_5$ (nonlin.)\nEq. (19)"}.get(
            name, f"$H_{{{name[1:]}}}$"
        )
        ax.text(x, y, label, ha="center", va="center", fontsize=8)

    arrow = {"arrowstyle": "-|>", "lw": 0.9, "color": "black", "shrinkA": 0, "shrinkB": 0}
    fanout: dict[str, int] = {}
    wires = _wires(diagram)
    for _sig, src, _dst in wires:
        fanout[src] = fanout.get(src, 0) + 1
    for sig, src, dst in wires:
        pts = _route(sig, src, dst, box)
        ax.plot([p[0] for p in pts[:-1]], [p[1] for p in pts[:-1]], color="black", lw=0.9)
        ax.annotate("", pts[-1], pts[-2], arrowprops=arrow)
        if src not in ("in",) and fanout[src] > 1:
            ax.plot(*pts[1], "o", color="black", ms=2.5)
        lx, ly = pts[-2] if len(pts) > 2 else pts[0]
        if src == "in" or (dst != "out" and not dst.startswith("sum")):
            (ax_, ay), (bx_, by) = pts[-2], pts[-1]
            if abs(ax_ - bx_) < 1e-9:  # a vertical last leg: the name beside it
                ax.text(ax_ + 0.06, (ay + by) / 2, _TEX.get(sig, ""), ha="left", va="center",
                        fontsize=8, color="#333333")  # fmt: skip
            else:
                ax.text((ax_ + bx_) / 2, ay + 0.06, _TEX.get(sig, ""), ha="center",
                        va="bottom", fontsize=8, color="#333333")  # fmt: skip
        elif dst == "out":
            ax.text(pts[-1][0] + 0.05, pts[-1][1], _TEX[sig], va="center", fontsize=9)
    ax.set_xlim(0.2, 13.6)
    ax.set_ylim(-2.0, 2.0)
    ax.set_aspect("equal")
    ax.axis("off")
    _save(fig, path)


def _route(sig, src, dst, box):
    """The polyline of one wire: leave a block to the right, enter a main-row block from the left
    (or from above when the signal runs backwards), a feedback block from the right."""
    lane, step = 0.85, 0.22
    if src == "in":
        x0, x1, y0, y1 = box(dst)
        if dst == "motor":
            y = (y0 + y1) / 2 - 0.12
            return [(x0 - 0.8, y), (x0 - 0.8, y), (x0, y)]
        return [(x0 - 0.8, (y0 + y1) / 2), (x0 - 0.8, (y0 + y1) / 2), (x0, (y0 + y1) / 2)]
    sx0, sx1, sy0, sy1 = box(src)
    s_row = LAYOUT[src][2]
    sy = (sy0 + sy1) / 2
    if s_row == "back":  # feedback blocks run right to left, into the sum above them
        tx = LAYOUT[dst][0]
        return [(sx0, sy), (tx, sy), (tx, box(dst)[2])]
    if s_row == "top":
        tx = LAYOUT[dst][0]
        return [((sx0 + sx1) / 2, sy0), ((sx0 + sx1) / 2, sy0), (tx, box(dst)[3])]
    bx = sx1 + step
    if dst == "out":
        return [(sx1, sy), (bx, sy), (bx + 0.7, sy)]
    tx0, tx1, ty0, ty1 = box(dst)
    t_row = LAYOUT[dst][2]
    ty = (ty0 + ty1) / 2
    if t_row == "back":
        return [(sx1, sy), (bx, sy), (bx, ty), (tx1, ty)]
    if tx0 > sx1:  # forward along the main row
        y = ty + (0.12 if dst in ("motor", "H5") else 0.0)
        return [(sx1, sy), (bx, sy), (bx, y), (tx0, y)]
    tx = (tx0 + tx1) / 2 + 0.25  # backwards: over the top, into the block from above
    return [(sx1, sy), (bx, sy), (bx, lane), (tx, lane), (tx, ty1)]


def generate(outdir: Path) -> None:
    drive_schematic(Path(outdir) / "drive_schematic.svg")
    figure2_diagram(Path(outdir) / "figure2.svg")
