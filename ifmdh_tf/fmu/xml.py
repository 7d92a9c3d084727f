"""``modelDescription.xml`` of an exported FMU (FMI 2.0, Model Exchange).

Variables, in value-reference order (the layout ``fmi2_ifmdh.c`` implements): every
parameter of the model (tunable, unit and description from the parameter metadata), the
states, their derivatives, the inputs ``f_s`` and ``T_l`` and the data-file outputs (SI,
with display units rpm, MPa, L/min).  The ``ModelStructure`` dependencies are read off
the free symbols of the symbolic expressions; the initial unknowns (states, derivatives
and outputs, all calculated from the steady state of the start inputs) depend on the
inputs and on the parameters the steady-state equations contain.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.fmu import ccode, xml
>>> gen = ccode.generate(ifmdh_tf.presets.paper())
>>> text = xml.model_description(gen, "ifmdh_paper", "{0}", "paper")
>>> '<ModelExchange modelIdentifier="ifmdh_paper"' in text
True
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from .._version import __version__
from ..parameters.params import field_info
from ..physics import model
from .compose import FED_OUTPUT
from .errors import ExportError

__all__ = ["model_description", "output_variable_names", "fmi_unit"]

#: data-file unit suffix -> (SI unit, display unit or None)
_CHANNEL_UNITS = {
    "rpm": ("rad/s", "rpm"),
    "MPa": ("Pa", "MPa"),
    "Lmin": ("m3/s", "L/min"),
    "Nm": ("N.m", None),
}
_STATE_UNITS = {"omega": ("rad/s", "rad/s2"), "theta": ("rad", "rad/s"), "P": ("Pa", "Pa/s"),
                "f_r": ("Hz", "Hz/s")}  # fmt: skip
_INPUT_UNITS = {"f_s": ("Hz", "supply frequency of the inverter (with an [inverter] section: "
                              "the command, which the inverter clamps and rate-limits)"),
                "T_l": ("N.m", "load torque at the output shaft")}  # fmt: skip
_SUPER = str.maketrans({"²": "2", "³": "3", "⁶": "6", "·": ".", "√": "sqrt_"})


def fmi_unit(unit: str) -> str:
    """ASCII unit name for the FMU from a parameter unit.

    Examples
    --------
    >>> fmi_unit("kg·m²"), fmi_unit("m³/(s·Pa)"), fmi_unit("-"), fmi_unit("ohm")
    ('kg.m2', 'm3/(s.Pa)', '1', 'Ohm')
    """
    if unit in ("-", ""):
        return "1"
    if unit == "ohm":
        return "Ohm"
    return unit.translate(_SUPER)


def output_variable_names() -> dict:
    """Data-file channel -> FMU output name (the channel without its unit suffix).

    Examples
    --------
    >>> output_variable_names()["p_MPa"]
    'p'
    """
    return {ch: ch.rsplit("_", 1)[0] for ch in model.CHANNELS}


def _state_unit(name: str):
    for prefix, units in _STATE_UNITS.items():
        if name.startswith(prefix):
            return units
    return (None, None)


def _variables(gen) -> list:
    """(name, vr, attrs dict, type-attrs dict, description) of every variable, in order."""
    sym = gen.symbolic
    out = []
    for i, (key, val) in enumerate(zip(gen.param_keys, gen.param_values, strict=True)):
        info = field_info(key)
        attrs = {"causality": "parameter", "variability": "tunable"}
        out.append((key, i, attrs, {"start": val, "unit": fmi_unit(info["unit"])}, info["doc"]))
    vr = len(gen.param_keys)
    nom = gen.x_nominal
    for k, s in enumerate(sym.states):
        unit = _state_unit(s.name)[0]
        out.append((s.name, vr + k, {"causality": "local", "variability": "continuous",
                                     "initial": "calculated"},
                    {"unit": unit, "nominal": nom[k]}, f"state {s.name}"))  # fmt: skip
    vr += gen.nx
    for k, s in enumerate(sym.states):
        unit = _state_unit(s.name)[1]
        out.append((f"der({s.name})", vr + k, {"causality": "local", "variability": "continuous",
                                               "initial": "calculated"},
                    {"unit": unit, "derivative": len(gen.param_keys) + k + 1},
                    f"time derivative of {s.name}"))  # fmt: skip
    vr += gen.nx
    for k, s in enumerate(sym.inputs):
        unit, doc = _INPUT_UNITS.get(s.name, (None, s.name))
        start = gen.start[k]
        out.append((s.name, vr + k, {"causality": "input", "variability": "continuous"},
                    {"start": start, "unit": unit}, doc))  # fmt: skip
    vr += gen.nu
    names = output_variable_names()
    for k, (ch, (si, _f)) in enumerate(model.CHANNELS.items()):
        suffix = ch.rsplit("_", 1)[1]
        if suffix not in _CHANNEL_UNITS:
            raise ExportError(f"no FMI unit known for the output channel '{ch}'")
        unit, disp = _CHANNEL_UNITS[suffix]
        ta = {"unit": unit}
        if disp:
            ta["displayUnit"] = disp
        out.append((names[ch], vr + k, {"causality": "output", "variability": "continuous",
                                        "initial": "calculated"}, ta,
                    f"{si} (SI); data-file column {ch}"))  # fmt: skip
    if FED_OUTPUT[0] in gen.output_names:
        name, unit, doc = FED_OUTPUT
        out.append(
            (
                name,
                vr + len(model.CHANNELS),
                {"causality": "output", "variability": "continuous", "initial": "calculated"},
                {"unit": unit},
                doc,
            )
        )
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else "0.0"
    return str(v)


def _scalar(name, vr, attrs, ta, desc) -> str:
    a = " ".join(f"{k}={quoteattr(str(v))}" for k, v in attrs.items())
    t = " ".join(f"{k}={quoteattr(_fmt(v))}" for k, v in ta.items() if v is not None)
    return (
        f'    <ScalarVariable name={quoteattr(name)} valueReference="{vr}" {a} '
        f"description={quoteattr(desc)}>\n      <Real {t}/>\n    </ScalarVariable>"
    )


def _unit_definitions(variables) -> str:
    units = sorted({ta["unit"] for *_, ta, _d in variables if ta.get("unit")})
    display = {}
    for ch, (_si, factor) in model.CHANNELS.items():
        unit, disp = _CHANNEL_UNITS[ch.rsplit("_", 1)[1]]
        if disp:
            display[unit] = (disp, factor)
    lines = ["  <UnitDefinitions>"]
    for u in units:
        if u in display:
            d, f = display[u]
            lines.append(f"    <Unit name={quoteattr(u)}><DisplayUnit name={quoteattr(d)} "
                         f'factor="{f!r}"/></Unit>')  # fmt: skip
        else:
            lines.append(f"    <Unit name={quoteattr(u)}/>")
    lines.append("  </UnitDefinitions>")
    return "\n".join(lines)


def _structure(gen, variables) -> str:
    """Outputs, Derivatives and InitialUnknowns with dependencies from the free symbols."""
    sym = gen.symbolic
    index = {v[0]: i + 1 for i, v in enumerate(variables)}
    idx_of = {s: index[s.name] for s in list(sym.states) + list(sym.inputs)}
    pidx = {model.symbol(k): index[k] for k in gen.param_keys}
    unknowns, residual, back = sym.steady
    steady_syms = set().union(*(e.free_symbols for e in residual))
    init_state = {}
    for s in sym.states:
        free = back[s].free_symbols  # the steady system enters through its unknowns only
        if free & set(unknowns):
            free = free | steady_syms
        free = free - set(unknowns) - set(sym.states)
        init_state[s] = {x for x in free if x in pidx or x in sym.inputs}

    def ct(expr):  # continuous-time dependencies: states and inputs
        return sorted(idx_of[x] for x in expr.free_symbols if x in idx_of)

    def init(expr):  # initial dependencies: inputs and parameters
        deps = {x for x in expr.free_symbols if x in pidx or x in sym.inputs}
        for s in sym.states:
            if s in expr.free_symbols:
                deps |= init_state[s]
        return sorted(pidx[x] if x in pidx else idx_of[x] for x in deps)

    def unknown(i, deps):
        return f'      <Unknown index="{i}" dependencies="{" ".join(map(str, deps))}"/>'

    outs = [sym.outputs[n] for n in gen.output_names]
    onames = list(output_variable_names().values()) + list(gen.output_names[len(model.CHANNELS) :])
    lines = ["  <ModelStructure>", "    <Outputs>"]
    lines += [unknown(index[n], ct(e)) for n, e in zip(onames, outs, strict=True)]
    lines += ["    </Outputs>", "    <Derivatives>"]
    lines += [unknown(index[f"der({s.name})"], ct(f)) for s, f in zip(sym.states, sym.rhs,
                                                                       strict=True)]  # fmt: skip
    lines += ["    </Derivatives>", "    <InitialUnknowns>"]
    rows = [(index[n], init(e)) for n, e in zip(onames, outs, strict=True)]
    rows += [(index[s.name], init(s)) for s in sym.states]
    rows += [
        (index[f"der({s.name})"], init(f.subs(sym.t, 0)))
        for s, f in zip(sym.states, sym.rhs, strict=True)
    ]
    lines += [unknown(i, d) for i, d in sorted(rows)]
    lines += ["    </InitialUnknowns>", "  </ModelStructure>"]
    return "\n".join(lines)


def model_description(gen, identifier: str, guid: str, name: str, *,
                      sources: tuple = ()) -> str:  # fmt: skip
    """The ``modelDescription.xml`` text of the generated model ``gen``."""
    variables = _variables(gen)
    src = ""
    if sources:
        files = "".join(f'<File name="{f}"/>' for f in sources)
        src = f"\n    <SourceFiles>{files}</SourceFiles>\n  "
    head = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(name)} '
        f'guid="{guid}" description={quoteattr(_description(gen))} '
        f'generationTool="ifmdh_tf {__version__}" variableNamingConvention="structured" '
        f'numberOfEventIndicators="0">\n'
        f'  <ModelExchange modelIdentifier="{identifier}" canGetAndSetFMUstate="true" '
        f'canSerializeFMUstate="true" providesDirectionalDerivative="true" '
        f'canNotUseMemoryManagementFunctions="false">{src}</ModelExchange>'
    )
    body = "\n".join(_scalar(*v) for v in variables)
    return "\n".join([head, _unit_definitions(variables), "  <LogCategories>",
                      '    <Category name="logStatusError"/>', '    <Category name="logAll"/>',
                      "  </LogCategories>", "  <ModelVariables>", body, "  </ModelVariables>",
                      _structure(gen, variables), "</fmiModelDescription>", ""])  # fmt: skip


def _description(gen) -> str:
    eff = ", ".join(gen.symbolic.effects) or "none"
    maps = [n for n, on in zip(("pump", "motor"), gen.symbolic.maps, strict=True) if on]
    return (
        "IFMDH drive (Geng et al., Lubricants 2024): induction motor, pump, line, hydraulic "
        f"motor, reducer, load; effects: {eff}; correction maps: {', '.join(maps) or 'none'}"
    )
