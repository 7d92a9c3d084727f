"""Regenerate ``ifmdh_tf/_generated.py`` from the model: ``python -m ifmdh_tf.generate``."""

from pathlib import Path

from .codegen import generate_module
from .loopgen import generated_section


def main() -> Path:
    target = Path(__file__).with_name("_generated.py")
    target.write_text(generate_module([generated_section()]), encoding="utf-8")
    return target


if __name__ == "__main__":  # pragma: no cover
    print(f"wrote {main()}")
