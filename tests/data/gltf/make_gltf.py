#!/usr/bin/env python3
"""Writes the glTF test files in this folder (run it from anywhere; the output is committed).

Every file is made here from nothing (no third-party assets), so they are under Coal's own
licence. Standard library only: PNGs are encoded by hand.
"""
import base64, json, os, struct, zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def png(width, height, texel):
    """An RGBA8 PNG whose texel (x, y) is texel(x, y) -> (r, g, b, a)."""
    rows = b"".join(b"\0" + b"".join(bytes(texel(x, y)) for x in range(width)) for y in range(height))
    chunk = lambda kind, data: struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def quadrants(x, y):
    """Red, green / blue, yellow quadrants: the render test looks for each."""
    return [(255, 0, 0, 255), (0, 255, 0, 255), (0, 0, 255, 255), (255, 255, 0, 255)][(y >= 4) * 2 + (x >= 4)]


def cube():
    """A unit cube, 24 vertices (each face its own UVs over the whole texture), CCW outside."""
    faces = [((1, 0, 0), (0, 0, -1)), ((-1, 0, 0), (0, 0, 1)), ((0, 1, 0), (1, 0, 0)),
             ((0, -1, 0), (1, 0, 0)), ((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (-1, 0, 0))]
    pos, nrm, uv, idx = [], [], [], []
    for n, u in faces:
        v = (n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0])
        base = len(pos)
        for su, sv in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
            pos.append(tuple(0.5 * (n[i] + su * u[i] + sv * v[i]) for i in range(3)))
            nrm.append(n)
            uv.append(((su + 1) / 2, (1 - sv) / 2))
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return pos, nrm, uv, idx


class Builder:
    """Accumulates one binary buffer and the views and accessors into it."""

    def __init__(self):
        self.bin, self.views, self.accessors = b"", [], []

    def view(self, data, target=None):
        self.bin += b"\0" * (-len(self.bin) % 4)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            view["target"] = target
        self.views.append(view)
        self.bin += data
        return len(self.views) - 1

    def floats(self, items, kind):
        flat = [c for item in items for c in item]
        view = self.view(struct.pack("<%df" % len(flat), *flat), 34962)
        acc = {"bufferView": view, "componentType": 5126, "count": len(items), "type": kind}
        if kind == "VEC3":
            acc["min"] = [min(i[k] for i in items) for k in range(3)]
            acc["max"] = [max(i[k] for i in items) for k in range(3)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def indices(self, idx):
        view = self.view(struct.pack("<%dH" % len(idx), *idx), 34963)
        self.accessors.append({"bufferView": view, "componentType": 5123, "count": len(idx), "type": "SCALAR"})
        return len(self.accessors) - 1


def cube_doc(builder, normals=True):
    pos, nrm, uv, idx = cube()
    attributes = {"POSITION": builder.floats(pos, "VEC3"), "TEXCOORD_0": builder.floats(uv, "VEC2")}
    if normals:
        attributes["NORMAL"] = builder.floats(nrm, "VEC3")
    return {"primitives": [{"attributes": attributes, "indices": builder.indices(idx), "material": 0}],
            "name": "cube"}


def write_json(name, doc):
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def textured():
    """A cube with a material using every texture slot glTF has, external buffer and images."""
    b = Builder()
    mesh = cube_doc(b)
    with open(os.path.join(HERE, "textured.bin"), "wb") as f:
        f.write(b.bin)
    images = {"base_color.png": png(8, 8, quadrants), "normal.png": png(2, 2, lambda x, y: (128, 128, 255, 255)),
              "orm.png": png(2, 2, lambda x, y: (255, 128, 0, 255)), "emissive.png": png(2, 2, lambda x, y: (0, 0, 0, 255))}
    for name, data in images.items():
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(data)
    write_json("textured.gltf", {
        "asset": {"version": "2.0", "generator": "Coal tests/data/gltf/make_gltf.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "textured cube"}],
        "meshes": [mesh],
        "materials": [{
            "name": "every slot",
            "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "baseColorTexture": {"index": 0},
                                     "metallicFactor": 0.25, "roughnessFactor": 0.75,
                                     "metallicRoughnessTexture": {"index": 2}},
            "normalTexture": {"index": 1}, "occlusionTexture": {"index": 2},
            "emissiveTexture": {"index": 3}, "emissiveFactor": [0, 0, 0.05],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}},
        }],
        "textures": [{"source": i} for i in range(4)],
        "images": [{"uri": n} for n in images],
        "buffers": [{"uri": "textured.bin", "byteLength": len(b.bin)}],
        "bufferViews": b.views, "accessors": b.accessors,
    })


def glb(name, doc, binary):
    binary += b"\0" * (-len(binary) % 4)
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    data = struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)
    return data


def textured_glb():
    """The textured cube again as one .glb, its image in a buffer view; no normals (flat ones)."""
    b = Builder()
    mesh = cube_doc(b, normals=False)
    image_view = b.view(png(8, 8, quadrants))
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [mesh],
           "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0}}],
           "textures": [{"source": 0}], "images": [{"bufferView": image_view, "mimeType": "image/png"}],
           "buffers": [{"byteLength": len(b.bin) + (-len(b.bin) % 4)}], "bufferViews": b.views, "accessors": b.accessors}
    data = glb("textured.glb", doc, b.bin)
    with open(os.path.join(HERE, "truncated.glb"), "wb") as f:
        f.write(data[: len(data) // 2])


def data_uri_doc(b, **extra):
    doc = {"asset": {"version": "2.0"},
           "buffers": [{"uri": "data:application/octet-stream;base64," + base64.b64encode(b.bin).decode(),
                        "byteLength": len(b.bin)}],
           "bufferViews": b.views, "accessors": b.accessors}
    doc.update(extra)
    return doc


def hierarchy():
    """Three nodes (TRS parent, matrix child, a light and a camera), a data-URI buffer, a strip."""
    b = Builder()
    strip = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]
    mesh = {"name": "strip", "primitives": [{"attributes": {"POSITION": b.floats(strip, "VEC3")}, "mode": 5}]}
    matrix = [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1]
    write_json("hierarchy.gltf", data_uri_doc(
        b, extensionsUsed=["KHR_lights_punctual", "EXT_unknown_optional"],
        extensions={"KHR_lights_punctual": {"lights": [
            {"type": "spot", "color": [1, 0.5, 0.25], "intensity": 40, "range": 12,
             "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
            {"type": "directional", "intensity": 3}]}},
        scene=0, scenes=[{"nodes": [0]}],
        nodes=[{"name": "root", "translation": [0, 1, 0], "rotation": [0, 0.7071068, 0, 0.7071068],
                "scale": [1, 1, 1], "children": [1, 2, 3]},
               {"name": "matrix child", "matrix": matrix, "mesh": 0},
               {"name": "spot", "extensions": {"KHR_lights_punctual": {"light": 0}}, "children": [4]},
               {"name": "eye", "camera": 0, "translation": [0, 0, 5]},
               {"name": "sun", "extensions": {"KHR_lights_punctual": {"light": 1}}}],
        cameras=[{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1}}],
        meshes=[mesh]))


def triangle(b):
    return {"primitives": [{"attributes": {"POSITION": b.floats([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "VEC3")},
                            "indices": b.indices([0, 1, 2])}]}


def refused_and_corrupt():
    b = Builder()
    write_json("draco.gltf", data_uri_doc(
        b, extensionsUsed=["KHR_draco_mesh_compression"], extensionsRequired=["KHR_draco_mesh_compression"],
        meshes=[triangle(b)]))
    b = Builder()
    mesh = triangle(b)
    # Index 7 of 3 vertices.
    b.bin = b.bin[: b.views[1]["byteOffset"]] + struct.pack("<3H", 0, 1, 7)
    write_json("index_out_of_range.gltf", data_uri_doc(b, meshes=[mesh], nodes=[{"mesh": 0}]))
    b = Builder()
    mesh = triangle(b)
    b.accessors[0]["count"] = 1000000
    write_json("accessor_past_end.gltf", data_uri_doc(b, meshes=[mesh], nodes=[{"mesh": 0}]))
    b = Builder()
    mesh = triangle(b)
    write_json("node_cycle.gltf", data_uri_doc(
        b, meshes=[mesh], scene=0, scenes=[{"nodes": [0]}],
        nodes=[{"mesh": 0, "children": [1]}, {"children": [2]}, {"children": [1]}]))
    b = Builder()
    b.floats([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "VEC3")
    b.bin = struct.pack("<9f", 0, 0, 0, float("nan"), 0, 0, 0, 1, 0)
    # min/max stay finite: JSON has no NaN, and glTF requires them on POSITION.
    write_json("nan_position.gltf", data_uri_doc(
        b, meshes=[{"primitives": [{"attributes": {"POSITION": 0}}]}], nodes=[{"mesh": 0}]))


def sphere(rings=16, segments=32):
    """A unit-radius UV sphere: positions (= normals), UVs, CCW outside; tangents left to Coal."""
    import math
    pos, uv, idx = [], [], []
    for r in range(rings + 1):
        theta = math.pi * r / rings
        for s in range(segments + 1):
            phi = 2 * math.pi * s / segments
            pos.append((math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi)))
            uv.append((s / segments, r / rings))
    for r in range(rings):
        for s in range(segments):
            a, b = r * (segments + 1) + s, (r + 1) * (segments + 1) + s
            idx += [a, b, a + 1, a + 1, b, b + 1]
    return pos, uv, idx


def data_png(data):
    return {"uri": "data:image/png;base64," + base64.b64encode(data).decode()}


def pbr_suite():
    """Every material slot and sampler feature in one file (the textured-PBR golden image).

    Left, a sphere: base colour quadrants, a metallic-roughness texture (the top half polished
    metal, the bottom rough plastic) and a normal map of horizontal ridges. Middle, a cube:
    occlusion on UV set 1 (dark borders), an emissive texture (a glowing cross) and vertex
    colours (a red-to-white ramp). Right, a quad: the quadrant texture through
    KHR_texture_transform (offset, rotation, scale) with a nearest, clamping sampler.
    """
    import math
    b = Builder()
    pos, uv, idx = sphere()
    sphere_mesh = {"name": "sphere", "primitives": [{"attributes": {
        "POSITION": b.floats(pos, "VEC3"), "NORMAL": b.floats(pos, "VEC3"), "TEXCOORD_0": b.floats(uv, "VEC2")},
        "indices": b.indices(idx), "material": 0}]}
    cpos, cnrm, cuv, cidx = cube()
    ramp = [(1.0, 0.3 + 0.7 * (p[1] + 0.5), 0.3 + 0.7 * (p[1] + 0.5), 1.0) for p in cpos]
    cube_mesh = {"name": "cube", "primitives": [{"attributes": {
        "POSITION": b.floats(cpos, "VEC3"), "NORMAL": b.floats(cnrm, "VEC3"), "TEXCOORD_0": b.floats(cuv, "VEC2"),
        "TEXCOORD_1": b.floats(cuv, "VEC2"), "COLOR_0": b.floats(ramp, "VEC4")},
        "indices": b.indices(cidx), "material": 1}]}
    qpos = [(-0.5, -0.5, 0), (0.5, -0.5, 0), (0.5, 0.5, 0), (-0.5, 0.5, 0)]
    quad_mesh = {"name": "quad", "primitives": [{"attributes": {
        "POSITION": b.floats(qpos, "VEC3"), "NORMAL": b.floats([(0, 0, 1)] * 4, "VEC3"),
        "TEXCOORD_0": b.floats([(0, 1), (1, 1), (1, 0), (0, 0)], "VEC2")},
        "indices": b.indices([0, 1, 2, 0, 2, 3]), "material": 2}]}
    ridges = lambda x, y: (128, int(128 + 90 * math.sin(y * math.pi / 2)), int(255 - 40 * abs(math.sin(y * math.pi / 2))), 255)
    mr = lambda x, y: (0, 40, 255, 255) if y < 8 else (0, 230, 0, 255)
    border = lambda x, y: (60, 0, 0, 255) if min(x, y, 15 - x, 15 - y) < 3 else (255, 0, 0, 255)
    cross = lambda x, y: (255, 160, 40, 255) if 6 <= x <= 9 or 6 <= y <= 9 else (0, 0, 0, 255)
    images = [png(8, 8, quadrants), png(16, 16, mr), png(16, 16, ridges), png(16, 16, border), png(16, 16, cross)]
    transform = {"offset": [0.25, 0.0], "rotation": 0.392699, "scale": [1.5, 1.5]}
    doc = data_uri_doc(
        b, extensionsUsed=["KHR_texture_transform"],
        scene=0, scenes=[{"nodes": [0, 1, 2]}],
        nodes=[{"mesh": 0, "name": "sphere", "translation": [-2.2, 0, 0]},
               {"mesh": 1, "name": "cube", "rotation": [0.2, 0.3, 0, 0.93]},
               {"mesh": 2, "name": "quad", "translation": [2.2, 0, 0], "scale": [1.6, 1.6, 1.6]}],
        meshes=[sphere_mesh, cube_mesh, quad_mesh],
        materials=[
            {"name": "sphere: base, metallic-roughness, normal",
             "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1}},
             "normalTexture": {"index": 2, "scale": 1.5}},
            {"name": "cube: occlusion on UV 1, emissive, vertex colours",
             "pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0.6},
             "occlusionTexture": {"index": 3, "texCoord": 1, "strength": 1.0},
             "emissiveTexture": {"index": 4}, "emissiveFactor": [1, 1, 1]},
            {"name": "quad: texture transform, nearest clamp sampler",
             "pbrMetallicRoughness": {"baseColorTexture": {"index": 5, "extensions": {"KHR_texture_transform": transform}},
                                      "metallicFactor": 0},
             "doubleSided": True}],
        textures=[{"source": 0}, {"source": 1}, {"source": 2}, {"source": 3}, {"source": 4}, {"source": 0, "sampler": 0}],
        samplers=[{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}],
        images=[data_png(i) for i in images])
    write_json("pbr.gltf", doc)


def masked():
    """Alpha modes (the masked-model golden image): a double-sided fence (MASK, cutoff 0.5) of
    vertical bars, a half-transparent red pane (BLEND) in front of it, a ground quad, and a low
    sun (KHR_lights_punctual) that throws the fence's bars as a shadow across the ground."""
    b = Builder()
    quad = lambda name, material: {"name": name, "primitives": [{"attributes": {
        "POSITION": b.floats([(-0.5, -0.5, 0), (0.5, -0.5, 0), (0.5, 0.5, 0), (-0.5, 0.5, 0)], "VEC3"),
        "NORMAL": b.floats([(0, 0, 1)] * 4, "VEC3"),
        "TEXCOORD_0": b.floats([(0, 1), (1, 1), (1, 0), (0, 0)], "VEC2")},
        "indices": b.indices([0, 1, 2, 0, 2, 3]), "material": material}]}
    # Bars two texels wide with gaps of two: alpha 255 / 0, colour brown.
    bars = lambda x, y: (150, 100, 50, 255 if (x // 2) % 2 == 0 else 0)
    doc = data_uri_doc(
        b, extensionsUsed=["KHR_lights_punctual"],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 3}]}},
        scene=0, scenes=[{"nodes": [0, 1, 2, 3, 4]}],
        nodes=[{"mesh": 0, "name": "fence", "translation": [0, 0.5, 0], "scale": [2, 1, 1]},
               {"mesh": 1, "name": "pane", "translation": [0.6, 0.4, 0.8], "scale": [0.6, 0.6, 0.6]},
               {"mesh": 2, "name": "ground", "rotation": [-0.7071068, 0, 0, 0.7071068], "scale": [4, 4, 4]},
               {"name": "sun", "rotation": [-0.7902393, -0.5028795, 0.0, 0.3501914],
                "extensions": {"KHR_lights_punctual": {"light": 0}}},
               {"name": "eye", "camera": 0, "translation": [0, 1.6, 3.2], "rotation": [-0.2164396, 0, 0, 0.9762960]}],
        cameras=[{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.05}}],
        meshes=[quad("fence", 0), quad("pane", 1), quad("ground", 2)],
        materials=[
            {"name": "fence (MASK)", "alphaMode": "MASK", "alphaCutoff": 0.5, "doubleSided": True,
             "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0, "roughnessFactor": 0.8}},
            {"name": "pane (BLEND)", "alphaMode": "BLEND",
             "pbrMetallicRoughness": {"baseColorFactor": [1, 0.1, 0.1, 0.5], "metallicFactor": 0}},
            {"name": "ground", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1], "metallicFactor": 0}}],
        textures=[{"source": 0}], images=[data_png(png(16, 16, bars))])
    write_json("masked.gltf", doc)


def many_textures(out_dir, count=100, side=2048):
    """A grid of `count` cubes, each with a material and base colour texture of its own (a
    `side` x `side` PNG checker in two colours of its own): the large model the editor's texture
    streaming is measured with. Written to `out_dir`, not committed (about 60 KB per texture)."""
    os.makedirs(out_dir, exist_ok=True)
    b = Builder()
    mesh = cube_doc(b)
    cell = max(side // 32, 1)
    images = []
    for k in range(count):
        a = bytes(((k * 37) % 256, (k * 91) % 256, (k * 53 + 128) % 256, 255))
        c = bytes((255 - a[0], 255 - a[1], 255 - a[2], 255))
        rows = [b"\0" + (a * cell + c * cell) * (side // (2 * cell)), b"\0" + (c * cell + a * cell) * (side // (2 * cell))]
        raw = b"".join(rows[(y // cell) % 2] for y in range(side))
        chunk = lambda kind, data: struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        header = struct.pack(">IIBBBBB", side, side, 8, 6, 0, 0, 0)
        name = "texture_%03d.png" % k
        with open(os.path.join(out_dir, name), "wb") as f:
            f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
        images.append(name)
    with open(os.path.join(out_dir, "many_textures.bin"), "wb") as f:
        f.write(b.bin)
    columns = max(int(count ** 0.5), 1)
    nodes = [{"mesh": k, "name": "cube %d" % k, "translation": [1.5 * (k % columns), 0, -1.5 * (k // columns)]}
             for k in range(count)]
    meshes = [dict(mesh, primitives=[dict(mesh["primitives"][0], material=k)]) for k in range(count)]
    with open(os.path.join(out_dir, "many_textures.gltf"), "w") as f:
        json.dump({
            "asset": {"version": "2.0", "generator": "Coal tests/data/gltf/make_gltf.py --many-textures"},
            "scene": 0, "scenes": [{"nodes": list(range(count))}], "nodes": nodes, "meshes": meshes,
            "materials": [{"name": "material %d" % k, "pbrMetallicRoughness": {"baseColorTexture": {"index": k},
                                                                              "metallicFactor": 0}}
                          for k in range(count)],
            "textures": [{"source": k} for k in range(count)],
            "images": [{"uri": n} for n in images],
            "buffers": [{"uri": "many_textures.bin", "byteLength": len(b.bin)}],
            "bufferViews": b.views, "accessors": b.accessors,
        }, f)


if __name__ == "__main__":
    import sys
    if sys.argv[1:2] == ["--many-textures"]:
        # make_gltf.py --many-textures DIR [COUNT] [SIDE]
        args = sys.argv[2:]
        many_textures(args[0], *(int(a) for a in args[1:3]))
        sys.exit(0)
    textured()
    textured_glb()
    hierarchy()
    refused_and_corrupt()
    pbr_suite()
    masked()
