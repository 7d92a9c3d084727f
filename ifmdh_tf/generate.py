"""Regenerate ``ifmdh_tf/_generated.py`` and ``ifmdh_tf/_generated_loop.py`` from the model:
``python -m ifmdh_tf.generate``."""

from pathlib import Path

from .codegen import generate_module
from .loopgen import generated_module


def main() -> list[Path]:
    here = Path(__file__).parent
    written = []
    for name, text in (
        ("_generated.py", generate_module()),
        ("_generated_loop.py", generated_module()),
    ):
        target = here / name
        target.write_text(text, encoding="utf-8")
        written.append(target)
    return written


if __name__ == "__main__":  # pragma: no cover
    print("wrote", ", ".join(str(p) for p in main()))
