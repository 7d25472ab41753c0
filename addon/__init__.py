"""PolyPipe for Blender: sketch an armature inside a mesh and inflate it into a quad poly-pipe
(Yao et al., "Compatible quadrangulation by sketching", 2009).

Scripting API: ``polypipe_blender.engine`` (checked calls into the native core; also importable from
plain Python, where only ``engine`` and ``native`` are loaded), ``polypipe_blender.bridge`` (Blender
objects <-> arrays and bone dicts) and ``polypipe_blender.scripting`` (import models, quadrangulate a
group into a morph object, for background scripts).
"""

bl_info = {
    "name": "PolyPipe",
    "author": "PolyPipe developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > PolyPipe",
    "description": "Build quad poly-pipes from an armature sketched inside a mesh",
    "category": "Mesh",
}

from . import native, engine  # noqa: E402,F401

try:
    import bpy  # noqa: F401
except ImportError:  # plain Python: no UI, engine only
    _modules = ()
else:
    from . import bridge, properties, operators, group_operators, panels  # noqa: F401
    _modules = (properties, operators, group_operators, panels)


def register():
    for mod in _modules:
        mod.register()


def unregister():
    for mod in reversed(_modules):
        mod.unregister()
