"""Background-Blender test harness for the PolyPipe add-on.

    blender -b --factory-startup --python-exit-code 1 --python blender_tests/run.py -- \
        --zip build/polypipe_blender.zip [-k PATTERN] [-v]

Installs the packaged add-on with ``bpy.ops.preferences.addon_install`` into a throw-away user scripts
directory, enables it, discovers ``blender_tests/test_*.py`` (unittest), runs them and ends with the line
``N passed, N failed[, N skipped]``; the exit code is 1 if anything failed.

The developer's Blender configuration is never touched: ``scripts/run_blender_tests.sh`` sets
``BLENDER_USER_SCRIPTS``/``BLENDER_USER_CONFIG`` to a temporary directory (and ``POLYPIPE_TEST_SANDBOX=1``).
Started without that sandbox, this script re-runs itself in a fresh Blender with such a directory.
"""

import argparse
import os
import sys
import time
import traceback
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ADDON = "polypipe_blender"

sys.path.append(os.path.join(ROOT, "scripts"))
import blender_script  # noqa: E402  (scripts/blender_script.py; shared with the demo scripts)


def _args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_tests/run.py")
    p.add_argument("--zip", default=os.path.join(ROOT, "build", "polypipe_blender.zip"),
                   help="packaged add-on (scripts/package_addon.sh)")
    p.add_argument("-k", "--pattern", action="append", default=[],
                   help="only run tests whose id contains this text (repeatable)")
    p.add_argument("-v", "--verbose", action="store_true")
    return argv, p.parse_args(argv)


def _sandboxed():
    return os.environ.get("POLYPIPE_TEST_SANDBOX") == "1" and os.environ.get("BLENDER_USER_SCRIPTS")


def _rerun_in_sandbox(argv):
    return blender_script.rerun_in_sandbox(
        __file__, argv, "polypipe-blender-tests-", "POLYPIPE_TEST_SANDBOX",
        note="run.py: no test sandbox set; re-running Blender with user dirs in %s")


def _install(zip_path):
    """Install and enable the add-on; return an error text or None."""
    if not os.path.isfile(zip_path):
        return "add-on zip %s not found (run scripts/package_addon.sh)" % zip_path
    try:
        blender_script.install_and_enable(zip_path, ADDON)
    except blender_script.InstallError as exc:
        return str(exc)
    return None


class _Result(unittest.TextTestResult):
    def startTest(self, test):
        self._t0 = time.time()
        super().startTest(test)

    def stopTest(self, test):
        super().stopTest(test)
        if self.showAll:
            self.stream.writeln("    (%.2f s)" % (time.time() - self._t0))


def _filter(suite, patterns):
    out = unittest.TestSuite()
    for t in suite:
        if isinstance(t, unittest.TestSuite):
            out.addTests(_filter(t, patterns))
        elif not patterns or any(p in t.id() for p in patterns):
            out.addTest(t)
    return out


def main():
    argv, args = _args()
    if not _sandboxed():
        return _rerun_in_sandbox(argv)

    sys.path.insert(0, HERE)
    import helpers  # noqa: E402  (blender_tests/helpers.py; shared with the tests)

    helpers.ZIP_PATH = os.path.abspath(args.zip)
    helpers.INSTALL_ERROR = _install(args.zip)
    if helpers.INSTALL_ERROR:
        print("run.py: " + helpers.INSTALL_ERROR, flush=True)

    loader = unittest.TestLoader()
    suite = loader.discover(HERE, pattern="test_*.py", top_level_dir=HERE)
    suite = _filter(suite, args.pattern)
    runner = unittest.TextTestRunner(stream=sys.stdout, verbosity=2 if args.verbose else 1,
                                     resultclass=_Result)
    t0 = time.time()
    result = runner.run(suite)
    failed = len(result.failures) + len(result.errors) + len(result.unexpectedSuccesses)
    skipped = len(result.skipped)
    passed = result.testsRun - failed - skipped - len(result.expectedFailures)
    if result.testsRun == 0:
        failed += 1
        print("run.py: no tests ran")
    if helpers.INSTALL_ERROR and failed == 0:
        failed = 1
    sys.stdout.flush()
    print("native module: %s" % helpers.native_status())
    print("blender %s, %.1f s" % (".".join(map(str, __import__("bpy").app.version)), time.time() - t0))
    line = "%d passed, %d failed" % (passed, failed)
    if skipped:
        line += ", %d skipped" % skipped
    print(line, flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    try:
        code = main()
    except SystemExit:
        raise
    except BaseException:
        traceback.print_exc()
        print("0 passed, 1 failed", flush=True)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    sys.exit(code)
