"""Shared by the scripts run in background Blender (scripts/demo_blender.py, scripts/render_views.py,
blender_tests/run.py): the throw-away user config re-run, installing the packaged add-on, and the
``__main__`` wrapper that turns failures into an exit code.

Importable without ``bpy`` (the Blender modules are imported where they are used).
"""

import os
import shutil
import subprocess
import sys
import tempfile
import traceback


def rerun_in_sandbox(script, argv, tmp_prefix, flag_env, note=None):
    """Run ``script`` again in a fresh background Blender whose ``BLENDER_USER_SCRIPTS``/``_CONFIG``/
    ``_DATAFILES`` lie in a temporary directory (removed afterwards), with ``flag_env=1`` set; ``note``
    (a text with one ``%s``, the directory) is printed first.  Returns the exit code."""
    import bpy
    tmp = tempfile.mkdtemp(prefix=tmp_prefix)
    env = dict(os.environ)
    env.update(BLENDER_USER_SCRIPTS=os.path.join(tmp, "scripts"),
               BLENDER_USER_CONFIG=os.path.join(tmp, "config"),
               BLENDER_USER_DATAFILES=os.path.join(tmp, "datafiles"))
    env[flag_env] = "1"
    if note:
        print(note % tmp, flush=True)
    try:
        return subprocess.call([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1",
                                "--python", os.path.abspath(script), "--"] + argv, env=env)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


class InstallError(RuntimeError):
    """Installing or enabling the add-on failed; ``result`` is what ``addon_install`` returned when that
    step failed (None when enabling failed)."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


def install_and_enable(zip_path, addon):
    """Install the zip into the (sandboxed) user scripts folder and enable ``addon``; return its module.
    Raises InstallError."""
    import addon_utils
    import bpy
    for d in ("BLENDER_USER_SCRIPTS", "BLENDER_USER_CONFIG"):
        os.makedirs(os.environ[d], exist_ok=True)
    os.makedirs(os.path.join(os.environ["BLENDER_USER_SCRIPTS"], "addons"), exist_ok=True)
    res = bpy.ops.preferences.addon_install(filepath=os.path.abspath(zip_path), overwrite=True)
    if 'FINISHED' not in res:
        raise InstallError("addon_install returned %s" % (res,), res)
    errors = []
    mod = addon_utils.enable(addon, default_set=True,
                             handle_error=lambda exc: errors.append("".join(
                                 traceback.format_exception(type(exc), exc, exc.__traceback__))))
    if mod is None:
        raise InstallError("enabling %s failed:\n%s" % (addon, "".join(errors) or "(no details)"))
    return mod


def run_main(main, known_errors, prefix):
    """``sys.exit(main())``; an exception of ``known_errors`` prints ``<prefix>error: <text>``, any other
    its traceback, and the exit code becomes 1."""
    try:
        code = main()
    except known_errors as exc:
        print(prefix + "error: %s" % exc, file=sys.stderr, flush=True)
        code = 1
    except SystemExit:
        raise
    except BaseException:  # noqa: BLE001
        traceback.print_exc()
        print(prefix + "error: unexpected failure (traceback above)", file=sys.stderr, flush=True)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    sys.exit(code)
