"""The sidebar panels draw without errors (against a recording stand-in for UILayout: background Blender
has no regions) and only use properties/operators that exist."""

import os
import unittest

import numpy as np

import bpy

import helpers


class _Layout:
    """Records UI calls; checks that every prop/operator named exists."""

    def __init__(self, test, log):
        self.test, self.log = test, log
        self.alert = False
        self.scale_y = 1.0
        self.enabled = True

    def _child(self, *_a, **_k):
        return _Layout(self.test, self.log)

    row = column = box = split = _child

    def grid_flow(self, **_k):
        return _Layout(self.test, self.log)

    def label(self, text="", icon='NONE', **_k):
        self.log.append(("label", text))

    def prop(self, data, name, **_k):
        self.test.assertIn(name, data.bl_rna.properties.keys(), "no property %s on %s" % (name, data))
        self.log.append(("prop", name))

    def template_list(self, list_type, _list_id, data, prop, active_data, active_prop, **_k):
        self.test.assertTrue(hasattr(bpy.types, list_type), list_type)
        for d, p in ((data, prop), (active_data, active_prop)):
            self.test.assertIn(p, d.bl_rna.properties.keys(), "no property %s on %s" % (p, d))
        self.log.append(("list", list_type))

    def operator(self, idname, **_k):
        mod, op = idname.split(".")
        self.test.assertTrue(hasattr(getattr(bpy.ops, mod), op), idname)
        self.log.append(("operator", idname))
        return None


def _draw(test, panel_cls, context):
    log = []
    fake = type("P", (), {})()
    fake.layout = _Layout(test, log)
    panel_cls.draw(fake, context)
    return log


class TestPanels(helpers.BlenderTestCase):
    def test_main_panel(self):
        log = _draw(self, bpy.types.POLYPIPE_PT_main, bpy.context)
        ops = [x[1] for x in log if x[0] == "operator"]
        self.assertEqual(ops, ["polypipe.build_polypipe", "polypipe.import_skeleton_json",
                               "polypipe.export_skeleton_json"])
        props = [x[1] for x in log if x[0] == "prop"]
        self.assertEqual(props[:3], ["mesh", "armature", "merge_tolerance"])

    def test_main_panel_shows_counts_after_run(self):
        helpers.require_native(self)
        path, bones, model = helpers.genus0_case(self)
        mesh = helpers.load_off_object(path, name=model)
        arm = helpers.addon_module("bridge").bones_to_armature(bones, name="rig", mesh_obj=mesh)
        s = bpy.context.scene.polypipe
        s.mesh, s.armature = mesh, arm
        bpy.ops.polypipe.build_polypipe()
        result = bpy.data.objects[mesh.name + ".polypipe"]
        labels = [x[1] for x in _draw(self, bpy.types.POLYPIPE_PT_main, bpy.context) if x[0] == "label"]
        self.assertIn(result.name, labels)
        i = labels.index("Quads")
        self.assertEqual(labels[i + 1], str(result["polypipe_quads"]))
        self.assertIn("Genus", labels)
        self.assertIn("Rings", labels)

    def test_corner_turn_reaches_the_build(self):
        # the camel's legs leave its chest and hips far off their box faces' centres, so its box corners turn
        helpers.require_native(self)
        path = helpers.require_mesh(self, "camel.off")
        engine, bridge = helpers.addon_module("engine"), helpers.addon_module("bridge")
        bones = engine.load_skeleton(os.path.join(helpers.SKELETON_DIR, "camel.json"))["bones"]
        mesh = helpers.load_off_object(path, name="camel")
        s = bpy.context.scene.polypipe
        s.mesh = mesh
        s.armature = bridge.bones_to_armature(bones, name="rig", mesh_obj=mesh)
        built = {}
        for turn in (0.0, 1.5):
            s.hinge_corner_turn = turn
            self.assertEqual(bpy.ops.polypipe.build_polypipe(), {'FINISHED'})
            obj = bpy.data.objects[mesh.name + ".polypipe"]
            built[turn] = np.array([v.co for v in obj.data.vertices]), [tuple(f.vertices) for f in obj.data.polygons]
            bpy.data.objects.remove(obj)
        (v0, f0), (v1, f1) = built[0.0], built[1.5]
        self.assertEqual(f0, f1)                       # the same layout, its corners moved
        diagonal = np.linalg.norm(np.ptp(v0, axis=0))
        self.assertGreater(np.abs(v1 - v0).max(), 0.01 * diagonal)
        V, F = engine.read_mesh(path)
        direct = engine.build_polypipe(V, F, bones, model="camel", options={"hinge_corner_turn": 1.5})
        self.assertLess(np.abs(np.asarray(direct["vertices"]) - v1).max(), 1e-5 * diagonal)

    def test_group_panel(self):
        log = _draw(self, bpy.types.POLYPIPE_PT_group, bpy.context)
        self.assertIn(("list", "POLYPIPE_UL_group"), log)
        ops = [x[1] for x in log if x[0] == "operator"]
        self.assertEqual(ops, ["polypipe.group_add", "polypipe.group_remove", "polypipe.group_set_reference",
                               "polypipe.quadrangulate_group"])
        props = [x[1] for x in log if x[0] == "prop"]
        for p in ("adapt_counts", "transfer_vertex_groups", "make_morph", "animate_morph", "morph_frame_start",
                  "morph_frame_end"):
            self.assertIn(p, props)

    def test_bone_axes_panel_in_each_mode(self):
        bridge = helpers.addon_module("bridge")
        arm = bridge.bones_to_armature([helpers.bone("a", (0, 0, 0), (0, 0, 1))], name="rig")
        bpy.context.view_layer.objects.active = arm
        arm.data.bones.active = arm.data.bones["a"]
        panel = bpy.types.POLYPIPE_PT_bone_axes
        for mode in ('OBJECT', 'POSE', 'EDIT'):
            with self.subTest(mode):
                bpy.ops.object.mode_set(mode=mode)
                if mode == 'EDIT':
                    arm.data.edit_bones.active = arm.data.edit_bones["a"]
                ctx = bpy.context.copy()
                self.assertIsNotNone(bpy.context.active_bone, mode)
                self.assertTrue(panel.poll(bpy.context), mode)
                props = [x[1] for x in _draw(self, panel, bpy.context) if x[0] == "prop"]
                self.assertEqual(props, ["polypipe_axis_head", "polypipe_axis_tail"])
                self.assertTrue(ctx)
        bpy.ops.object.mode_set(mode='OBJECT')


if __name__ == "__main__":
    unittest.main()
