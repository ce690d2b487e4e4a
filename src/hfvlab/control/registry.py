"""Names of the controllers shipped with hfvlab, and loading of user controllers.

A user controller is a Python file with a subclass of
:class:`hfvlab.control.base.AbstractController`, named as ``path/to/file.py:ClassName``.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import zlib
from pathlib import Path

from hfvlab.control.base import AbstractController, ControllerError

BUILTIN = {
    "cicc": "hfvlab.control.cicc:CICC",
    "ciuc": "hfvlab.control.ciuc:CIUC",
    "lqdob": "hfvlab.control.lqdob:LQDOB",
    "lqr": "hfvlab.control.lqr:LQR",
    "pfcc": "hfvlab.control.pfcc:PFCC",
}


def _load_module_class(mod_name: str, cls_name: str):
    mod = importlib.import_module(mod_name)
    return getattr(mod, cls_name)


#: user modules loaded, by resolved path: a file is executed once per process, so that the
#: classes it defines (its params pytree among them) are the same objects in every run built
#: from it, and runs of one batch can be stacked
_USER_MODULES: dict = {}


def _load_user_module(p: Path, given: str):
    key = str(p.resolve())
    stamp = p.stat().st_mtime_ns
    hit = _USER_MODULES.get(key)
    if hit is not None and hit[0] == stamp:
        return hit[1]
    # a stable, unique module name per file (two files may share a stem)
    name = f"hfvlab_user_{p.stem}_{zlib.crc32(key.encode()):08x}"
    modspec = importlib.util.spec_from_file_location(name, p)
    module = importlib.util.module_from_spec(modspec)
    sys.modules[name] = module  # dataclasses and pickling look the module up by name
    try:
        modspec.loader.exec_module(module)
    except Exception as e:  # a user file may fail in any way; say which
        sys.modules.pop(name, None)
        raise ControllerError(
            f"controller file {given!r} failed to import: {type(e).__name__}: {e}"
        ) from None
    _USER_MODULES[key] = (stamp, module)
    return module


def get_controller(spec: str) -> AbstractController:
    """The controller called ``spec``: a built-in name or ``file.py:ClassName``."""
    if spec in BUILTIN:
        mod, cls = BUILTIN[spec].split(":")
        return _load_module_class(mod, cls)()
    if ":" in spec:
        path, cls_name = spec.rsplit(":", 1)
        p = Path(path)
        if not p.is_file():
            raise ControllerError(f"controller file {path!r} does not exist")
        module = _load_user_module(p, path)
        cls = getattr(module, cls_name, None)
        if cls is None:
            raise ControllerError(f"controller file {path!r} has no class {cls_name!r}")
        if not (isinstance(cls, type) and issubclass(cls, AbstractController)):
            raise ControllerError(
                f"{path}:{cls_name} is not a subclass of hfvlab.control.base.AbstractController"
            )
        ctrl = cls()
        if not getattr(ctrl, "name", None) or ctrl.name == "abstract":
            ctrl.name = cls_name.lower()
        return ctrl
    raise ControllerError(
        f"unknown controller {spec!r}; built-in: {', '.join(BUILTIN)}, or path/to/file.py:Class"
    )
