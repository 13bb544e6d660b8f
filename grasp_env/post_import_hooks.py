"""Import an installer module of ours right after a third-party module is first imported.

Why: the package configures numba (cache location, compile lock) and MuJoCo (warning handler)
for its own use, but ``import grasp_env`` must stay light - it only registers the envs, and the
mechanics' array API does not load MuJoCo or numba. So the configuration waits for the module:
if it is already imported it runs now, otherwise a one-shot ``sys.meta_path`` finder lets the
normal import happen and imports the installer as soon as the module has executed (before any
code of ours can use it, since ours imports it first).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import logging
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType


def run_after_import(module_name: str, installer: str) -> None:
    """Import the module ``installer`` as soon as ``module_name`` is imported (now if it is).

    ``installer`` is the dotted name of a module of ours that imports ``module_name`` and
    configures it when it is imported (so importing it first works too).
    """
    if module_name in sys.modules:
        _import_installer(installer, module_name)
        return
    if not any(isinstance(f, AfterImportFinder) and f.key == (module_name, installer)
               for f in sys.meta_path):
        sys.meta_path.insert(0, AfterImportFinder(module_name, installer))


def _import_installer(installer: str, module_name: str) -> None:
    """Import ``installer``; if that fails (say a numba release renamed what it uses), log one
    line and leave ``module_name`` at its defaults rather than break its import."""
    try:
        importlib.import_module(installer)
    except Exception as exc:  # noqa: BLE001 - any failure: the module still works unconfigured
        logging.getLogger("grasp_env").warning(
            "grasp_env: could not configure %s (%s: %s); its defaults apply", module_name,
            type(exc).__name__, exc)


class AfterImportFinder(importlib.abc.MetaPathFinder):
    """Finds nothing itself: wraps the real loader's ``exec_module`` for one module, once."""

    def __init__(self, module_name: str, installer: str) -> None:
        self.key = (module_name, installer)

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        module_name, installer = self.key
        if fullname != module_name:
            return None
        if self in sys.meta_path:  # one shot: the real finders answer from now on
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        loader = getattr(spec, "loader", None)
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        execute = loader.exec_module

        def exec_then_install(module: ModuleType) -> None:
            try:
                execute(module)
            finally:
                if "exec_module" in vars(loader):  # restore the loader as it was
                    del loader.exec_module
            _import_installer(installer, module_name)

        loader.exec_module = exec_then_install
        return spec
