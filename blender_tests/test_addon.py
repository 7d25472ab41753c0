"""The packaged add-on installs, enables, registers its UI and loads the compiled core."""

import os
import sys
import tomllib
import unittest

import addon_utils
import bpy

import helpers


class TestAddon(helpers.BlenderTestCase):
    def test_enabled_from_sandbox(self):
        default, loaded = addon_utils.check(helpers.ADDON)
        self.assertTrue(default and loaded, "add-on not enabled")
        mod = helpers.addon_module()
        user_scripts = os.environ.get("BLENDER_USER_SCRIPTS", "")
        self.assertTrue(user_scripts and os.path.abspath(mod.__file__).startswith(os.path.abspath(user_scripts)),
                        "add-on loaded from %s, not from the sandbox %s" % (mod.__file__, user_scripts))
        self.assertEqual(mod.bl_info["name"], "PolyPipe")
        self.assertEqual(mod.bl_info["category"], "Mesh")
        self.assertEqual(tuple(mod.bl_info["blender"]), (3, 4, 0))

    def test_manifest_matches_bl_info(self):
        mod = helpers.addon_module()
        path = os.path.join(os.path.dirname(mod.__file__), "blender_manifest.toml")
        with open(path, "rb") as fh:
            manifest = tomllib.load(fh)
        self.assertEqual(manifest["id"], helpers.ADDON)
        self.assertEqual(manifest["type"], "add-on")
        self.assertEqual(manifest["name"], mod.bl_info["name"])
        self.assertEqual(tuple(int(x) for x in manifest["version"].split(".")), tuple(mod.bl_info["version"]))
        self.assertGreaterEqual(tuple(int(x) for x in manifest["blender_version_min"].split(".")), (4, 2, 0))

    def test_native_module_loads(self):
        native = helpers.addon_module("native")
        self.assertTrue(native.available(retry=True), native.status())
        mod = native.load()
        for fn in ("read_mesh", "skeleton_from_json", "skeleton_to_json", "build_polypipe",
                   "build_compatible_polypipes"):
            self.assertTrue(callable(getattr(mod, fn, None)), "polypipe_native.%s missing" % fn)
        self.assertTrue(issubclass(mod.PolyPipeError, Exception))
        for name in ("MeshError", "SkeletonError", "CompatibilityError", "CancelledError"):
            self.assertTrue(issubclass(getattr(mod, name), mod.PolyPipeError), name)
        engine = helpers.addon_module("engine")
        self.assertIs(engine.SkeletonError, mod.SkeletonError)
        if not os.environ.get("POLYPIPE_NATIVE_DIR"):
            # the packaged copy, not a development build
            self.assertEqual(os.path.dirname(os.path.abspath(mod.__file__)),
                             os.path.dirname(os.path.abspath(helpers.addon_module().__file__)))

    def test_native_wrong_python_is_explained(self):
        import tempfile
        native = helpers.addon_module("native")
        tag = "%d.%d" % sys.version_info[:2]
        saved_env, saved_dir = os.environ.get(native.ENV_VAR), native._addon_dir
        with tempfile.TemporaryDirectory() as tmp:
            try:
                os.environ.pop(native.ENV_VAR, None)
                native._addon_dir = lambda: tmp
                with self.assertRaises(native.NativeModuleError) as cm:
                    native.find()
                self.assertIn("not found", str(cm.exception))
                self.assertIn(tag, str(cm.exception))
                foreign = os.path.join(tmp, "polypipe_native.cpython-39-x86_64-linux-gnu.so")
                open(foreign, "wb").close()
                with self.assertRaises(native.NativeModuleError) as cm:
                    native.find()
                self.assertIn("another Python", str(cm.exception))
                self.assertIn(tag, str(cm.exception))
            finally:
                native._addon_dir = saved_dir
                if saved_env is not None:
                    os.environ[native.ENV_VAR] = saved_env

    def test_registered_ui(self):
        for op in ("build_polypipe", "export_skeleton_json", "import_skeleton_json"):
            self.assertTrue(hasattr(bpy.ops.polypipe, op), op)
        self.assertEqual(bpy.types.POLYPIPE_OT_build_polypipe.bl_options, {'REGISTER', 'UNDO'})
        self.assertTrue(hasattr(bpy.types, "POLYPIPE_PT_main"))
        self.assertTrue(hasattr(bpy.types, "POLYPIPE_PT_bone_axes"))
        scene = bpy.context.scene
        self.assertAlmostEqual(scene.polypipe.merge_tolerance, 0.005, places=6)
        arm = bpy.data.armatures.new("A")
        obj = bpy.data.objects.new("A", arm)
        bpy.context.scene.collection.objects.link(obj)
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.mode_set(mode='EDIT')
        eb = arm.edit_bones.new("b")
        eb.tail = (0, 0, 1)
        eb.polypipe_axis_tail = True
        bpy.ops.object.mode_set(mode='OBJECT')
        self.assertTrue(arm.bones["b"].polypipe_axis_tail)     # edit bone -> bone
        self.assertFalse(arm.bones["b"].polypipe_axis_head)
        arm.bones["b"].polypipe_axis_head = True
        bpy.ops.object.mode_set(mode='EDIT')
        self.assertTrue(arm.edit_bones["b"].polypipe_axis_head)  # bone -> edit bone
        bpy.ops.object.mode_set(mode='OBJECT')
        scene.polypipe.armature = obj
        self.assertIs(scene.polypipe.armature, obj)

    def test_panel_draws(self):
        # drawing needs a region; in background we at least check the poll of the bone sub-panel
        self.assertFalse(bpy.types.POLYPIPE_PT_bone_axes.poll(bpy.context))


if __name__ == "__main__":
    unittest.main()
