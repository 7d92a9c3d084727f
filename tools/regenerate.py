"""Regenerate the pre-generated modules from the symbolic model (a development tool):
``ifmdh_tf/numeric/_generated.py`` and ``ifmdh_tf/closed_loop/_generated_loop.py``.

    python tools/regenerate.py

``tests/test_codegen.py`` fails when either differs from a fresh generation.
"""

from pathlib import Path

from ifmdh_tf.closed_loop.loopgen import generated_module
from ifmdh_tf.numeric.codegen import generate_module

PKG = Path(__file__).resolve().parents[1] / "ifmdh_tf"


def main() -> list[Path]:
    written = []
    for target, text in (
        (PKG / "numeric" / "_generated.py", generate_module()),
        (PKG / "closed_loop" / "_generated_loop.py", generated_module()),
    ):
        target.write_text(text, encoding="utf-8")
        written.append(target)
    return written


if __name__ == "__main__":
    print("wrote", ", ".join(str(p) for p in main()))
