"""Module paths of release 0.1 keep working for one release, with a DeprecationWarning that names
the new path; the stable names (``ifmdh_tf.presets``, ``ifmdh_tf.synthetic``, the re-exported
functions, ``ifmdh_tf.blocks.transfer_functions``, ``ifmdh_tf.simulation.run``) do not warn."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
import warnings

import pytest

import ifmdh_tf
from ifmdh_tf import _aliases


@pytest.mark.parametrize("old", sorted(_aliases.OLD_PATHS))
def test_every_old_module_path_is_the_new_module(old):
    new = importlib.import_module(f"ifmdh_tf.{_aliases.OLD_PATHS[old]}")
    # an earlier import of the old path (in this process) left it in sys.modules and as an
    # attribute of the package, where no warning is given again: start afresh
    sys.modules.pop(f"ifmdh_tf.{old}", None)
    vars(ifmdh_tf).pop(old, None)
    if old in _aliases.STABLE:  # a stable name: no warning at all
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)
            via_import = importlib.import_module(f"ifmdh_tf.{old}")
            via_attribute = getattr(ifmdh_tf, old)
    else:  # every warning names the new path
        where = f"ifmdh_tf.{_aliases.OLD_PATHS[old]} "
        with pytest.deprecated_call(match=re.escape(where)) as caught:
            via_import = importlib.import_module(f"ifmdh_tf.{old}")
            via_attribute = getattr(ifmdh_tf, old)
        assert all(where in str(w.message) for w in caught if w.category is DeprecationWarning)
    # leave no trace: the next user of the old path is warned again
    sys.modules.pop(f"ifmdh_tf.{old}", None)
    vars(ifmdh_tf).pop(old, None)
    assert via_import is new and via_attribute is new


def test_from_import_of_an_old_path_in_a_fresh_process_warns_and_works():
    code = (
        "import warnings; warnings.simplefilter('error', DeprecationWarning)\n"
        "try:\n    from ifmdh_tf.params_io import load_params\nexcept DeprecationWarning as w:\n"
        "    print('warned:', w)\n"
        "warnings.simplefilter('ignore')\n"
        "from ifmdh_tf.params_io import load_params\n"
        "print(load_params('paper').name)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "warned: ifmdh_tf.params_io is now ifmdh_tf.parameters.files" in out.stdout
    assert out.stdout.strip().endswith("paper")


def test_stable_names_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        assert callable(ifmdh_tf.presets.paper)
        assert callable(ifmdh_tf.synthetic.record)
        assert "H11" in ifmdh_tf.blocks.transfer_functions()
        assert callable(ifmdh_tf.simulation.run) and callable(ifmdh_tf.simulation.simulate)
        for name in ifmdh_tf.__all__:
            getattr(ifmdh_tf, name)


def test_every_layer_folder_offers_its_modules_as_attributes():
    for layer in ifmdh_tf._SUBPACKAGES:
        pkg = getattr(ifmdh_tf, layer)
        for sub in dir(pkg):
            if not sub.startswith("_"):
                getattr(pkg, sub)  # an AttributeError here is a broken lazy table
