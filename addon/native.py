"""Locate and import the compiled PolyPipe core (``polypipe_native``).

No bpy here: usable from plain Python and from Blender alike.

Search order:

1. The directory named by the environment variable ``POLYPIPE_NATIVE_DIR`` (development: point it at
   ``build/native/bindings``).  Only in that directory a pure-Python ``polypipe_native.py`` stand-in is
   accepted as well, so tests of the add-on can run against a stub.
2. The add-on's own folder, where ``scripts/package_addon.sh`` copies the ``.so``.

If a ``polypipe_native*`` file is found but was built for another Python (its ABI tag is not one this
interpreter loads), :class:`NativeModuleError` says so, naming both versions.
"""

import importlib.machinery
import importlib.util
import os
import sys
import sysconfig

MODULE_NAME = "polypipe_native"
ENV_VAR = "POLYPIPE_NATIVE_DIR"

_module = None
_failure = None


class NativeModuleError(ImportError):
    """The compiled core could not be found or loaded."""


def _addon_dir():
    return os.path.dirname(os.path.abspath(__file__))


def search_dirs():
    """Directories searched for the compiled module, in order."""
    dirs = []
    env = os.environ.get(ENV_VAR)
    if env:
        dirs.extend(p for p in env.split(os.pathsep) if p)
    dirs.append(_addon_dir())
    return dirs


def _candidates(directory):
    try:
        names = sorted(os.listdir(directory))
    except OSError:
        return []
    return [n for n in names
            if n.startswith(MODULE_NAME + ".") and not n.endswith((".pyc", ".txt"))]


def _python_tag():
    return "CPython %d.%d (%s)" % (sys.version_info[0], sys.version_info[1],
                                   sysconfig.get_config_var("EXT_SUFFIX") or "?")


def find():
    """Return the path of the loadable module file, or raise :class:`NativeModuleError`."""
    suffixes = importlib.machinery.EXTENSION_SUFFIXES
    env_dirs = set(os.path.abspath(p) for p in os.environ.get(ENV_VAR, "").split(os.pathsep) if p)
    foreign = []
    for directory in search_dirs():
        for name in _candidates(directory):
            path = os.path.join(directory, name)
            rest = name[len(MODULE_NAME):]
            if rest in suffixes:
                return path
            if rest == ".py" and os.path.abspath(directory) in env_dirs:
                return path
            if rest.endswith((".so", ".pyd", ".dylib")):
                foreign.append(path)
    if foreign:
        raise NativeModuleError(
            "PolyPipe: found %s but it was built for another Python; Blender runs %s. "
            "Rebuild the native module with -DPython_EXECUTABLE pointing at Blender's Python "
            "(for Debian's Blender: /usr/bin/python3)." % (", ".join(foreign), _python_tag()))
    raise NativeModuleError(
        "PolyPipe: the compiled module '%s' (for %s) was not found in: %s. "
        "Build it (cmake --build build) and package the add-on with scripts/package_addon.sh, "
        "or set %s to the folder that holds it."
        % (MODULE_NAME, _python_tag(), ", ".join(search_dirs()), ENV_VAR))


def load():
    """Import and return the compiled module (cached; a loaded extension cannot be reloaded)."""
    global _module
    if _module is not None:
        return _module
    existing = sys.modules.get(MODULE_NAME)
    if existing is not None:
        _module = existing
        return _module
    global _failure
    try:
        path = find()
    except NativeModuleError as exc:
        _failure = exc
        raise
    spec = importlib.util.spec_from_file_location(MODULE_NAME, path)
    if spec is None or spec.loader is None:
        raise NativeModuleError("PolyPipe: cannot load %s" % path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[MODULE_NAME] = module
    try:
        spec.loader.exec_module(module)
    except ImportError as exc:
        del sys.modules[MODULE_NAME]
        _failure = NativeModuleError(
            "PolyPipe: %s could not be loaded into %s: %s" % (path, _python_tag(), exc))
        raise _failure from exc
    except BaseException:
        del sys.modules[MODULE_NAME]
        raise
    _module = module
    _failure = None
    return _module


def available(retry=False):
    """True if the compiled module can be imported (never raises).

    A failed attempt is remembered (cheap for UI redraws) unless ``retry``; :func:`load` always retries."""
    if _module is not None:
        return True
    if _failure is not None and not retry:
        return False
    try:
        load()
        return True
    except NativeModuleError:
        return False


def status():
    """One line for the UI: where the module was loaded from, or why not."""
    try:
        mod = load()
    except NativeModuleError as exc:
        return str(exc)
    return "polypipe_native loaded from %s" % getattr(mod, "__file__", "?")
