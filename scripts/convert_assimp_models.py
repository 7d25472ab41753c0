#!/usr/bin/python3
"""Converts the humanoid test models of Debian's assimp-testmodels into OFF meshes for the skeleton
fixtures (docs/fixtures.md, *Humanoid group*):

- makehuman.off: the `human-base` object of the MakeHuman base body in
  /usr/share/assimp/models/Collada/human.zae (read straight from the COLLADA: its quads, split along
  their first diagonal, in the file's metres and Y-up frame; the separate eyes are left out);
- irrlicht_human.off: Tobias Rittig's HUMAN.blend from the Irrlicht media
  (/usr/share/assimp/models/BLEND/HUMAN.blend: a box model with mirror and subdivision modifiers),
  as assimp-utils exports it (`assimp export ... -tri -jiv`, modifiers applied, Z-up as in the file).

    scripts/convert_assimp_models.py [DEST]        # default data/meshes

Idempotent: a mesh newer than its source and this script is kept.  Exits 1 when a source or the
`assimp` program is missing.
"""
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile

MODELS = "/usr/share/assimp/models"
COLLADA = "{http://www.collada.org/2005/11/COLLADASchema}"


def makehuman(src):
    """(vertices, triangles) of the `human-base` geometry of the MakeHuman .zae."""
    with zipfile.ZipFile(src) as z:
        root = ET.fromstring(z.read("human.dae"))
    geometry = next(g for g in root.iter(COLLADA + "geometry") if g.get("name") == "human-base")
    mesh = geometry.find(COLLADA + "mesh")
    polylist = mesh.find(COLLADA + "polylist")
    inputs = polylist.findall(COLLADA + "input")
    vertex_input = next(i for i in inputs if i.get("semantic") == "VERTEX")
    # VERTEX names the <vertices> element, whose POSITION input names the float source
    vertices = mesh.find(COLLADA + "vertices")
    position = next(i for i in vertices.findall(COLLADA + "input") if i.get("semantic") == "POSITION")
    source = next(s for s in mesh.findall(COLLADA + "source") if "#" + s.get("id") == position.get("source"))
    coords = [float(t) for t in source.find(COLLADA + "float_array").text.split()]
    V = [tuple(coords[k:k + 3]) for k in range(0, len(coords), 3)]
    stride = 1 + max(int(i.get("offset")) for i in inputs)
    p = [int(t) for t in polylist.find(COLLADA + "p").text.split()]
    corners = p[int(vertex_input.get("offset"))::stride]
    F, k = [], 0
    for n in (int(t) for t in polylist.find(COLLADA + "vcount").text.split()):
        poly = corners[k:k + n]
        F += [(poly[0], poly[j], poly[j + 1]) for j in range(1, n - 1)]
        k += n
    return V, F


def assimp_obj(src):
    """(vertices, triangles) of the whole scene of ``src`` as `assimp export` writes it to OBJ."""
    with tempfile.TemporaryDirectory() as tmp:
        obj = os.path.join(tmp, "out.obj")
        subprocess.run(["assimp", "export", src, obj, "-tri", "-jiv"], check=True,
                       stdout=subprocess.DEVNULL)
        V, F = [], []
        with open(obj) as fh:
            for line in fh:
                t = line.split()
                if t and t[0] == "v":
                    V.append(tuple(float(x) for x in t[1:4]))
                elif t and t[0] == "f":
                    F.append(tuple(int(x.split("/")[0]) - 1 for x in t[1:4]))
    return V, F


# output name -> (source, reader)
CONVERSIONS = {
    "makehuman.off": (os.path.join(MODELS, "Collada", "human.zae"), makehuman),
    "irrlicht_human.off": (os.path.join(MODELS, "BLEND", "HUMAN.blend"), assimp_obj),
}


def write_off(path, V, F):
    tmp = "%s.%d.tmp" % (path, os.getpid())  # concurrent test runs may convert into one cache
    with open(tmp, "w") as fh:
        fh.write("OFF\n%d %d 0\n" % (len(V), len(F)))
        fh.writelines("%.6f %.6f %.6f\n" % v for v in V)
        fh.writelines("3 %d %d %d\n" % f for f in F)
    os.replace(tmp, path)


def convert(name, dest):
    """Writes ``dest/name`` (a key of CONVERSIONS) unless it is up to date; returns its path."""
    src, reader = CONVERSIONS[name]
    out = os.path.join(dest, name)
    newest = max(os.path.getmtime(src), os.path.getmtime(os.path.abspath(__file__)))
    if not os.path.isfile(out) or os.path.getmtime(out) < newest:
        write_off(out, *reader(src))
    return out


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    dest = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "data", "meshes")
    os.makedirs(dest, exist_ok=True)
    for name, (src, _) in CONVERSIONS.items():
        if not os.path.isfile(src):
            sys.exit("convert_assimp_models.py: %s is missing: apt-get install assimp-testmodels" % src)
        try:
            convert(name, dest)
        except FileNotFoundError as exc:
            sys.exit("convert_assimp_models.py: %s (assimp: apt-get install assimp-utils)" % exc)
    print("convert_assimp_models.py: %s in %s" % (", ".join(CONVERSIONS), dest))


if __name__ == "__main__":
    main()
