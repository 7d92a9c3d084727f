"""The model as python-control systems: the paper's H-blocks, the Figure-2 block diagram and the
7-state plant.

The names of :mod:`.hblocks` are also offered here (``ifmdh_tf.blocks.NAME``), as the module
``ifmdh_tf.blocks`` offered them before the layer folders.
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
    names={
        "BLOCK_NAMES": "hblocks",
        "laplace_equations": "hblocks",
        "transfer_functions": "hblocks",
        "transfer_function": "hblocks",
        "numeric": "hblocks",
        "check_paper_form": "hblocks",
        "PUBLIC_SYMBOLS": "hblocks",
    },
)
