"""The morph half of the PolyPipe demo (run by scripts/demo.sh; background Blender).

    blender -b --factory-startup --python-exit-code 1 --python scripts/demo_group.py -- \
        --out out/demo [--group data/skeletons/humanoid] [--meshes data/meshes] [--reference NAME] \
        [--quads 4000] [--zip build/polypipe_blender.zip]

With the packaged add-on installed and enabled in a throw-away user config (as scripts/demo_blender.py),
through the scripting API (``polypipe_blender.scripting``) on an empty scene:

1. imports every model of the group folder (``<name>.json`` skeleton + ``<name>.off`` mesh) side by
   side, each with its armature, as the scene's group list;
2. gives the reference mesh Blender's automatic skin weights from its armature (as an artist rigging it);
3. runs Quadrangulate Group: per model ``<name>.quads`` (identical faces) and ``<name>.polypipe``, and the
   morph object ``<reference>.morph`` with one shape key per other model, keyframed through the models
   (24 frames apart) and bound to the reference armature;
4. lines the models up at the reference's size and orientation (object transforms only),
   colours the poly-pipes by part and the quad meshes and the morph by patch, hides the reference's mesh
   and quads under the morph object (which its armature binds in place), and saves
   ``OUT/<group>_morph.blend``, printing ``wrote <absolute path>``.

Default group: data/skeletons/humanoid (man, armadillo, homer, makehuman, irrlicht_human; see DEFAULT_GROUP).  Exit code 0 on success, 1 on failure (``demo_group.py: error: ...``).
"""

import argparse
import importlib
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import blender_script  # noqa: E402  (scripts/blender_script.py)
import demo_blender  # noqa: E402  (install, empty scene, part colours)

ROOT = os.path.dirname(HERE)
PREFIX = "demo_group.py: "
# The humanoids by default: the quadrupeds' hanging tails and horns still miss the fidelity bounds
# (docs/fixtures.md, "Quadruped group"); --group data/skeletons/quadruped runs those five.
DEFAULT_GROUP = os.path.join(ROOT, "data", "skeletons", "humanoid")
FRAMES_PER_MODEL = 24
# else the first model; quadrupeds need the triceratops, humanoids the homer: irrlicht_human's surface
# does not fit the man's structure (docs/fixtures.md, "Quadruped group", "Humanoid group")
DEFAULT_REFERENCE = {"humanoid": "homer", "quadruped": "triceratops"}


def _argv():
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def parse_args(argv):
    p = argparse.ArgumentParser(prog="scripts/demo_group.py")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--group", default="", help="folder of skeleton JSON files (default: %s)" % DEFAULT_GROUP)
    p.add_argument("--meshes", default=os.path.join(ROOT, "data", "meshes"), help="folder of the meshes")
    p.add_argument("--reference", default="", help="reference model name (default: homer for the humanoid "
                   "group, else the first)")
    p.add_argument("--quads", type=int, default=4000, help="target quads per model")
    p.add_argument("--zip", default=os.path.join(ROOT, "build", "polypipe_blender.zip"),
                   help="packaged add-on (scripts/package_addon.sh)")
    p.add_argument("--no-install", action="store_true",
                   help="use the add-on already enabled in this Blender (no sandbox, no install)")
    return p.parse_args(argv)


def upright(arm):
    """Rotation that stands a humanoid armature up in Blender's frame (+Z up, its left side towards
    +X, so it faces -Y and the front view sees its face): CGAL's homer and the MakeHuman body are
    stored Y-up.  Identity for an armature without the humanoid template's bones."""
    from mathutils import Matrix
    bones = arm.data.bones
    if not all(b in bones for b in ("spine.0", "head", "hip.L", "hip.R")):
        return Matrix.Identity(4)
    up = (bones["head"].tail_local - bones["spine.0"].head_local).normalized()
    left = bones["hip.L"].tail_local - bones["hip.R"].tail_local
    left = (left - left.dot(up) * up).normalized()
    return Matrix((left, up.cross(left), up)).to_4x4()


def line_up(pairs, out, names, reference, group_module):
    """Show every model at the reference's size and orientation (the similarity its shape key used),
    stood up (``upright``) and side by side: the objects' transforms change, their data (in the files'
    frames) does not."""
    from mathutils import Matrix
    r = names.index(reference)
    ref_mesh, ref_arm = pairs[r]
    stand = upright(ref_arm)
    base = stand @ ref_mesh.matrix_world
    width = 1.3 * max(ref_mesh.dimensions)
    alignments = group_module.morph_alignments(out["morph"])
    for i, ((mesh, arm), pipe, quads) in enumerate(zip(pairs, out["polypipes"], out["quads"])):
        align = Matrix.Identity(4) if i == r else Matrix(alignments[names[i]].tolist())
        world = Matrix.Translation(((i - r) * width, 0.0, 0.0)) @ base @ align
        for obj in (mesh, arm, pipe, quads):
            if obj.parent is None:   # the reference's mesh is parented to its armature (automatic weights)
                obj.matrix_world = world
    out["morph"].matrix_world = stand @ out["morph"].matrix_world


def build_morph_demo(args):
    import bpy
    scripting = importlib.import_module(demo_blender.ADDON + ".scripting")
    folder = os.path.abspath(args.group or DEFAULT_GROUP)
    rows = scripting.find_models(folder, args.meshes)
    if len(rows) < 2:
        raise demo_blender.DemoError("the group %s has %d model(s) with meshes in %s; at least 2 needed"
                                     % (folder, len(rows), args.meshes))
    demo_blender.empty_scene()
    pairs = scripting.import_models(rows)
    names = [m.name for m, _ in pairs]
    reference = args.reference or DEFAULT_REFERENCE.get(os.path.basename(folder), names[0])
    if reference not in names:
        raise demo_blender.DemoError("no model '%s' in %s (%s)" % (reference, folder, ", ".join(names)))
    unweighted = scripting.automatic_weights(*pairs[names.index(reference)])
    if unweighted:
        print(PREFIX + "warning: automatic weights left %d vertices of '%s' without weight" % (unweighted, reference))
    frames = (1, 1 + FRAMES_PER_MODEL * (len(names) - 1))
    try:
        out = scripting.quadrangulate_group(reference=reference, frames=frames, target_quads=args.quads)
    except scripting.ScriptError as exc:
        raise demo_blender.DemoError(str(exc)) from None
    line_up(pairs, out, names, reference, importlib.import_module(demo_blender.ADDON + ".group"))
    for pipe in out["polypipes"]:
        demo_blender.color_parts(pipe)
        pipe.display_type = 'WIRE'
        pipe.show_in_front = True
    for obj in out["quads"] + [out["morph"]]:
        demo_blender.color_parts(obj, attribute="polypipe_patch")
    for mesh, _ in pairs:
        demo_blender.surface_material(mesh)
    morph = out["morph"]
    # the morph sits on the reference (its armature binds it there): show it instead of the reference
    ref_mesh = pairs[names.index(reference)][0]
    for obj in (ref_mesh, out["quads"][names.index(reference)]):
        obj.hide_set(True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = frames
    os.makedirs(args.out, exist_ok=True)
    blend = os.path.join(os.path.abspath(args.out), os.path.basename(folder) + "_morph.blend")
    res = bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False, compress=True)
    if 'FINISHED' not in res or not os.path.isfile(blend):
        raise demo_blender.DemoError("saving %s failed" % blend)
    quads = out["quads"][0]
    print(PREFIX + "group %s: %s; reference '%s'" % (os.path.basename(folder), ", ".join(names), reference))
    print(PREFIX + "%d quads per model (identical faces); '%s': %d shape keys, frames %d-%d, bound to '%s'"
          % (len(quads.data.polygons), morph.name, len(morph.data.shape_keys.key_blocks) - 1, frames[0],
             frames[1], pairs[names.index(reference)][1].name))
    for obj in out["quads"]:
        if "polypipe_hausdorff" in obj:
            print(PREFIX + "%s: Hausdorff %.2f%%, RMS %.3f%%, %d inverted quads"
                  % (obj.name, 100 * obj["polypipe_hausdorff"], 100 * obj["polypipe_rms"],
                     obj["polypipe_inverted_quads"]))
    return blend


def main():
    argv = _argv()
    args = parse_args(argv)
    code = demo_blender.rerun_unless_ready(__file__, argv, args)
    if code is not None:
        return code
    print("wrote %s" % build_morph_demo(args), flush=True)
    return 0


if __name__ == "__main__":
    blender_script.run_main(main, demo_blender.DemoError, PREFIX)
