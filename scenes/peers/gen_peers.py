#!/usr/bin/env python3
"""Writes the prism side of the peer benchmarks (benches/peers.sh) into scenes/peers/:

    python3 scenes/peers/gen_peers.py [POVRAY_DIR]

POVRAY_DIR (default ../shared/peers/povray from the repo root) holds vase_mesh.inc.

- primitives.toml (+ vase.obj): shared/peers/povray/primitives.pov, camera 0 (pinhole);
- glass.toml / glass_nodisp.toml: shared/peers/povray/glass_dispersion.pov with dispersion
  1.02 (POV-Ray's default 7 bands; prism: 8 wavelengths, exact splitting) and 1.0;
- scene_a.toml: Scene A of shared/peers/PEERS.md (the Mitsuba 3 comparison).

POV-Ray is left-handed and prism right-handed: every z is negated, so the pictures are the
same, not mirrored; a rotation by θ about x or y becomes one by −θ (about z it stays).
Finishes map as in scenes/gen_sphereflake.py: POV `diffuse k` on pigment P is C_d = k·P,
`ambient a` is k_a = a/k (so k_a·C_d = a·P, POV-Ray's default ambient_light 1), `phong p
phong_size s` is specular p with shininess s, `specular p roughness r` is specular p with
shininess 1/r, `reflection r` is reflect r, `max_trace_level L` is max_depth L − 1, and
POV-Ray's default adc_bailout 1/255 is min_weight. Point lights do not fall off in
POV-Ray (falloff "none"). What differs is listed at the top of each file.
"""
import math
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HERE = os.path.join(ROOT, "scenes", "peers")
POV = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "peers", "povray")
BAILOUT = 1.0 / 255.0


def vfov(h_angle_deg, aspect=4.0 / 3.0):
    """POV-Ray's `angle` is horizontal; prism's fov_deg is vertical."""
    return math.degrees(2 * math.atan(math.tan(math.radians(h_angle_deg) / 2) / aspect))


def f(x):
    return repr(round(float(x), 9) + 0.0)


def v(p):
    return "[" + ", ".join(f(c) for c in p) + "]"


def render(max_depth, background, mode="rgb", extra=""):
    return f"""[render]
width = 640
height = 480
spp = 1
mode = "{mode}"
max_depth = {max_depth}
min_weight = {BAILOUT!r}
background = {background}
ambient = 1.0
{extra}"""


def camera(eye, at, fov):
    return f"""
[camera]
type = "pinhole"
eye = {v(eye)}
look_at = {v(at)}
up = [0.0, 1.0, 0.0]
fov_deg = {f(fov)}
"""


def light(pos, i, falloff="none"):
    return f"""
[[light]]
type = "point"
position = {v(pos)}
intensity = {f(i)}
falloff = "{falloff}"
"""


def material(name, pigment=None, ambient=None, diffuse=None, phong=None, size=None, reflect=None, extra=""):
    out = f"\n[materials.{name}]\n"
    if diffuse is not None:
        out += f"diffuse = {v([diffuse * c for c in pigment])}\n"
        out += f"ambient = {f(ambient / diffuse)}\n"
    if phong:
        out += f"specular = {f(phong)}\nshininess = {f(size)}\n"
    if reflect:
        out += f"reflect = {f(reflect)}\n"
    return out + extra


def primitives():
    # vase mesh: read the .inc, negate z, reverse the winding (a mirror flips it)
    tris = re.findall(r"triangle\s*\{\s*<([^>]*)>\s*,\s*<([^>]*)>\s*,\s*<([^>]*)>", open(os.path.join(POV, "vase_mesh.inc")).read())
    verts, index, faces = [], {}, []
    for t in tris:
        ids = []
        for p in t:
            x, y, z = (float(c) for c in p.split(","))
            key = (x, y, -z)
            if key not in index:
                index[key] = len(verts) + 1
                verts.append(key)
            ids.append(index[key])
        faces.append((ids[0], ids[2], ids[1]))
    with open(os.path.join(HERE, "vase.obj"), "w") as o:
        o.write(f"# shared/peers/povray/vase_mesh.inc ({len(faces)} triangles), z negated; written by gen_peers.py\n")
        for p in verts:
            o.write("v %s %s %s\n" % tuple(f(c) for c in p))
        for t in faces:
            o.write("f %d %d %d\n" % t)
    star = []
    for k in range(10):
        r = 0.55 if k % 2 == 0 else 0.22
        star.append((r * math.sin(math.radians(36 * k)), r * math.cos(math.radians(36 * k)), 0.0))
    shiny = dict(ambient=0.1, diffuse=0.7, phong=0.6, size=60, reflect=0.15)
    matte = dict(ambient=0.1, diffuse=0.8, phong=0.3, size=20)
    s = f"""# shared/peers/povray/primitives.pov (Declare=CAM=0) for the POV-Ray comparison in
# benches/peers.sh. Written by scenes/peers/gen_peers.py: do not edit, rerun it.
# Differences: the quadric and the order-2 poly are `quadric` shapes clipped to the same
# boxes (POV-Ray clips with clipped_by); the superellipsoid <0.5, 0.25> is prism's
# superellipsoid with e1 = 0.25 (north-south), e2 = 0.5 (east-west), the same surface
# (x^4 + y^4)^2 + z^8 = 1; `double_illuminate` has no
# counterpart (prism lights both sides of open surfaces anyway); POV-Ray's checker is
# on a 3D grid, prism's on the plane's (x, z) - the same on the floor.
{render(4, "[0.55, 0.7, 0.95]")}{camera((0, 3.2, 7.5), (0, 0.7, -0.4), vfov(50))}{light((-5, 8, 6), 0.9)}{light((6, 6, 3), 0.5)}
[materials.floor]
diffuse = {{ checker = [{v([0.8 * 0.85] * 3)}, {v([0.8 * 0.55] * 3)}], scale = 0.75 }}
ambient = 0.125
reflect = 0.05
{material("red", (0.9, 0.15, 0.1), **shiny)}{material("blue", (0.2, 0.5, 0.9), **matte)}{material("gold", (0.95, 0.75, 0.1), **shiny)}{material("green", (0.3, 0.8, 0.3), **shiny)}{material("pink", (0.8, 0.4, 0.9), **matte)}{material("orange", (0.95, 0.5, 0.2), **matte)}{material("yellow", (1.0, 0.85, 0.2), **matte)}{material("vase", (0.85, 0.85, 0.9), **shiny)}
[[object]]
name = "floor"
shape = "plane"
normal = [0.0, 1.0, 0.0]
offset = 0.0
material = "floor"

[[object]]
name = "sphere"
shape = "sphere"
center = [-2.6, 0.6, -1.4]
radius = 0.6
material = "red"

[[object]]
name = "box"
shape = "box"
min = [-0.45, 0.0, -0.45]
max = [0.45, 0.9, 0.45]
material = "blue"
transform = [{{ rotate = [0, 1, 0, -25] }}, {{ translate = [-1.2, 0.0, -1.9] }}]

[[object]]
name = "torus"
shape = "torus"
major_radius = 0.55
minor_radius = 0.18
# POV-Ray's torus without `sturm` solves its quartic in closed form: so does this one
# (as accurate here on the hard-ray stress test as Sturm, and 1.6 times as fast).
solver = "closed_form"
material = "gold"
transform = [{{ rotate = [1, 0, 0, -60] }}, {{ rotate = [0, 1, 0, 20] }}, {{ translate = [1.1, 0.72, 0.6] }}]

[[object]]
name = "superellipsoid"
shape = "superellipsoid"
radii = [1.0, 1.0, 1.0]
e1 = 0.25
e2 = 0.5
material = "green"
transform = [{{ scale = 0.5 }}, {{ rotate = [0, 1, 0, -30] }}, {{ translate = [2.7, 0.5, -1.4] }}]

[[object]]
name = "hyperboloid"
shape = "quadric"
coefficients = [1.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.09]
clip_min = [-1.0, -0.8, -1.0]
clip_max = [1.0, 0.8, 1.0]
material = "pink"
transform = [{{ translate = [-0.1, 0.8, -0.3] }}]

[[object]]
name = "paraboloid"
shape = "quadric"
coefficients = [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0]
clip_min = [-1.0, 0.0, -1.0]
clip_max = [1.0, 0.8, 1.0]
material = "orange"
transform = [{{ scale = [0.6, 1.0, 0.6] }}, {{ translate = [-2.3, 0.001, 0.7] }}]

[[object]]
name = "star"
shape = "polygon"
vertices = [{", ".join(v(p) for p in star)}]
material = "yellow"
transform = [{{ rotate = [0, 1, 0, 15] }}, {{ translate = [0.1, 0.6, 1.6] }}]

[[object]]
name = "vase"
shape = "mesh"
file = "vase.obj"
material = "vase"
transform = [{{ translate = [1.5, 0.0, -2.2] }}]
"""
    open(os.path.join(HERE, "primitives.toml"), "w").write(s)


def prism_planes():
    """The glass prism of glass_dispersion.pov: the intersection of its 5 half-spaces
    n.p <= d (POV-Ray's `plane { n, d }` has its inside opposite n), an equilateral
    triangle of side 1.2 (apex at y = 0.6*sqrt(3)) along x from -0.9 to 0.9. Negating z
    swaps the two slanted faces, so the set is the same."""
    s3 = math.sqrt(3) / 2
    return [(0, -1, 0, 0), (0, 0.5, -s3, 0.6 * s3), (0, 0.5, s3, 0.6 * s3), (1, 0, 0, 0.9), (-1, 0, 0, 0.9)]


def glass(dispersion):
    # POV-Ray 3.7: band lambda in 380..730 nm has n = ior * D^(-(lambda - 555)/350)
    # (Trace::ComputeRefraction); the same law tabulated over prism's 360-830 nm.
    if dispersion == 1.0:
        ior = "1.5168"
    else:
        rows = [(l, 1.5168 * dispersion ** (-(l - 555) / 350)) for l in range(360, 831, 10)]
        ior = "{ table = [" + ", ".join(f"[{l}, {n:.6f}]" for l, n in rows) + "] }"
    absorb = [math.exp(-(1 - c)) for c in (0.3, 0.8, 0.6)]
    stripes = ""
    for i in range(-6, 7):
        stripes += f"""
[[object]]
shape = "box"
min = [{f(i * 0.6 - 0.06)}, 0.0, -4.0]
max = [{f(i * 0.6 + 0.06)}, 2.6, -3.95]
material = "emit"
"""
    mode = "rgb" if dispersion == 1.0 else "spectral"
    name = "glass_nodisp" if dispersion == 1.0 else "glass"
    spectral_keys = "wavelengths = 8\nsplit_tolerance = 0.0\n" if mode == "spectral" else ""
    s = f"""# shared/peers/povray/glass_dispersion.pov (dispersion {dispersion}) for the POV-Ray comparison
# in benches/peers.sh. Written by scenes/peers/gen_peers.py: do not edit, rerun it.
# Differences: the prism is POV-Ray's intersection of 5 half-spaces, as a polyhedron;
# POV-Ray splits a dispersive refraction into 7 RGB-weighted bands, prism traces 8
# wavelengths and splits them exactly at every dispersive refraction; Beer-Lambert
# fade_power 1001 (exp(-(1 - fade_color) d / fade_distance)) is the transmittance
# exp(-(1 - fade_color)) after 1.5 units; POV-Ray's specular with `roughness 0.002` is a
# Phong lobe of exponent 500 here; `conserve_energy` is what prism's exact Fresnel does.
{render(9, "[0.85, 0.9, 1.0]", mode, spectral_keys)}{camera((0, 1.7, 6.0), (0, 0.9, 0), vfov(55))}{light((-4, 7, 5), 0.9)}{light((5, 5, 3), 0.6)}
[materials.floor]
diffuse = {{ checker = [{v([0.8 * 0.95] * 3)}, {v([0.8 * 0.05] * 3)}], scale = 0.5 }}
ambient = 0.0625

[materials.wall]
diffuse = 0.048
ambient = {f(0.05 / 0.6)}

[materials.emit]
diffuse = 0.0
ambient = 0.0
emission = 1.5

[materials.glass]
transmit = 1.0
ior = {ior}
fresnel = "exact"
specular = 0.8
shininess = 500.0

[materials.tinted_glass]
transmit = 1.0
ior = {ior}
fresnel = "exact"
specular = 0.8
shininess = 500.0
absorption = {{ color = {v(absorb)}, distance = 1.5 }}

[[object]]
name = "floor"
shape = "plane"
normal = [0.0, 1.0, 0.0]
offset = 0.0
material = "floor"

[[object]]
name = "wall"
shape = "box"
min = [-20.0, 0.0, -4.2]
max = [20.0, 2.6, -4.0]
material = "wall"
{stripes}
[[object]]
shape = "box"
min = [-20.0, 1.55, -3.95]
max = [20.0, 1.65, -3.94]
material = "emit"

[[object]]
name = "prism"
shape = "polyhedron"
planes = [{", ".join("[" + ", ".join(f(c) for c in pl) + "]" for pl in prism_planes())}]
material = "glass"
transform = [{{ rotate = [0, 1, 0, -8] }}, {{ translate = [0.0, 1.0, 2.0] }}]

[[object]]
name = "sphere"
shape = "sphere"
center = [-2.3, 0.75, -0.3]
radius = 0.75
material = "glass"

[[object]]
name = "box"
shape = "box"
min = [-0.6, 0.0, -0.6]
max = [0.6, 1.3, 0.6]
material = "tinted_glass"
transform = [{{ rotate = [0, 1, 0, -35] }}, {{ translate = [2.3, 0.0, -0.3] }}]
"""
    open(os.path.join(HERE, name + ".toml"), "w").write(s)


def scene_a():
    s = f"""# Scene A of shared/peers/PEERS.md (glass sphere and box over a checkerboard, two point
# lights, depth 10), the Mitsuba 3 comparison in benches/peers.sh. Written by
# scenes/peers/gen_peers.py: do not edit, rerun it.
# Differences: Mitsuba path-traces (diffuse interreflection, Russian roulette from depth 5);
# prism is a Whitted tracer (Phong direct light, mirror and refraction branches, no
# ambient here). The floor is the infinite plane y = 0 (Mitsuba's is 20 x 20). Lights fall
# off as 1/d^2 in both. Shadow feelers stop at the glass, as Mitsuba's shadow rays do (a
# path tracer cannot carry a point light through a dielectric: PEERS.md, "the shadows of
# the glass objects are black in every peer"), so the shadows are black in both.
[render]
width = 640
height = 480
spp = 16
mode = "rgb"
max_depth = 10
background = 0.0
ambient = 0.0
opaque_shadows = true
{camera((0, 3, 8), (0, 0.8, 0), 40.0)}{light((-4, 6, 4), 60.0, "inverse_square")}{light((5, 4, -3), 30.0, "inverse_square")}
[materials.checker]
diffuse = {{ checker = [[0.1, 0.1, 0.1], [0.8, 0.8, 0.8]], scale = 1.0 }}
ambient = 0.0

[materials.glass]
transmit = 1.0
ior = 1.5168
fresnel = "exact"

[[object]]
name = "floor"
shape = "plane"
normal = [0.0, 1.0, 0.0]
offset = 0.0
material = "checker"

[[object]]
name = "sphere"
shape = "sphere"
center = [-1.1, 1.0, 0.0]
radius = 1.0
material = "glass"

[[object]]
name = "box"
shape = "box"
min = [-0.75, -0.75, -0.75]
max = [0.75, 0.75, 0.75]
material = "glass"
transform = [{{ rotate = [0, 1, 0, 30] }}, {{ translate = [1.3, 0.75, -0.6] }}]
"""
    open(os.path.join(HERE, "scene_a.toml"), "w").write(s)


if __name__ == "__main__":
    primitives()
    glass(1.02)
    glass(1.0)
    scene_a()
    print("wrote", ", ".join(sorted(os.listdir(HERE))))
