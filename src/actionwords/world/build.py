"""The MuJoCo model of a table layout, built from the scene file with ``mujoco.MjSpec``.

``assets/scene.xml`` is the paper's table, complete (it opens in MuJoCo's
viewer as it is).  ``build_spec(layout)`` reads it, takes out its slot sites,
its object bodies and its keyframe, and adds those of ``layout``
(``world.layout.Layout``): a site ``slot_<name>`` per slot on the table top, a
free body per shape (body, joint and geom all named by the shape's word, of
the scene file's ``object`` class; round shapes with rolling friction), and a
keyframe ``home`` with the objects in the slots in order.  For the paper's
layout the compiled model is the scene file's own, value for value
(``tests/test_layout.py``).

The eye camera follows the slots: where their centre moves, the camera turns
(about its own position) to look at the same point relative to it, and its
field of view widens until every object of every slot is in the picture with
a margin.  For the paper's slots it is the scene file's camera.
"""

from __future__ import annotations

import functools
import math
from importlib import resources

import mujoco
import numpy as np

from actionwords.world.camera import EYE_HEIGHT, EYE_WIDTH
from actionwords.world.layout import DEFAULT_LAYOUT, Layout

#: the objects and slots of the scene file (replaced by those of the layout)
_FILE_SHAPES = ("block", "cylinder", "ball")
_FILE_SLOTS = ("left", "middle", "right")
_PRIMITIVE = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
              "sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
              "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID}
#: the contact of round objects: rolling friction (the scene file's ball)
ROUND_CONDIM, ROUND_FRICTION = 6, (0.5, 0.05, 0.05)
#: a capsule lies along the table's y axis: its geom turned by 90 degrees about x
_LYING = (math.sqrt(0.5), -math.sqrt(0.5), 0.0, 0.0)
#: the picture keeps this share of its half-width free around the objects
VIEW_MARGIN = 0.1


def scene_xml_path() -> str:
    """Path of the packaged scene file (robot included)."""
    return str(resources.files("actionwords") / "assets" / "scene.xml")


def _r(v: float) -> float:
    """A computed coordinate rounded to 1e-9 m, so that 0.55 + 0.025 reads as the file's 0.575."""
    return round(float(v), 9)


@functools.lru_cache(maxsize=1)
def table_extent() -> tuple[float, float, float, float]:
    """The table top's x and y ranges (x_low, x_high, y_low, y_high) in the world frame."""
    spec = mujoco.MjSpec.from_file(scene_xml_path())
    body, geom = spec.body("table"), spec.geom("table_top")
    cx, cy = body.pos[0] + geom.pos[0], body.pos[1] + geom.pos[1]
    return cx - geom.size[0], cx + geom.size[0], cy - geom.size[1], cy + geom.size[1]


def check_on_table(layout: Layout) -> None:
    """``ValueError`` naming a slot whose objects would not stand wholly on the table top."""
    lo_x, hi_x, lo_y, hi_y = table_extent()
    hx = max(s.half_extent[0] for s in layout.shapes)
    hy = max(s.half_extent[1] for s in layout.shapes)
    for s in layout.slots:
        if not (lo_x + hx <= s.x <= hi_x - hx and lo_y + hy <= s.y <= hi_y - hy):
            raise ValueError(f"world.slots: slot {s.name!r} at ({s.x:.3f}, {s.y:.3f}) is off the table top: its "
                             f"objects need x in {lo_x + hx:.3f}..{hi_x - hx:.3f}, y in {lo_y + hy:.3f}..{hi_y - hy:.3f}")


def build_spec(layout: Layout = DEFAULT_LAYOUT) -> mujoco.MjSpec:
    """The scene file's spec with the slots, objects, keyframe and eye camera of ``layout``."""
    spec = mujoco.MjSpec.from_file(scene_xml_path())
    template = spec.site(f"slot_{_FILE_SLOTS[0]}")
    table_z = float(template.pos[2])
    site_size, site_group = list(template.size), int(template.group)
    home = spec.key("home")
    arm_home, ctrl_home = list(home.qpos)[:len(home.ctrl)], list(home.ctrl)
    file_centre = np.mean([spec.site(f"slot_{s}").pos[:2] for s in _FILE_SLOTS], axis=0)
    spec.delete(home)
    for s in _FILE_SLOTS:
        spec.delete(spec.site(f"slot_{s}"))
    for s in _FILE_SHAPES:
        spec.delete(spec.body(s))
    taken = {b.name for b in spec.bodies} | {g.name for g in spec.geoms} | {j.name for j in spec.joints}
    for shape in layout.shapes:
        if shape.name in taken:
            raise ValueError(f"world.shapes: {shape.name!r} is already the name of a part of the robot or the room; "
                             "choose another word")
    world = spec.worldbody
    for slot in layout.slots:
        world.add_site(name=f"slot_{slot.name}", pos=[slot.x, slot.y, table_z], size=site_size, group=site_group)
    obj = spec.find_default("object")
    qpos = list(arm_home)
    for i, shape in enumerate(layout.shapes):
        slot = layout.slots[i % len(layout.slots)]
        pos = [slot.x, slot.y, _r(table_z + shape.half_height)]
        body = world.add_body(name=shape.name, pos=pos)
        body.add_freejoint(name=shape.name)
        geom = body.add_geom(obj, name=shape.name, type=_PRIMITIVE[shape.type], size=list(shape.size),
                             rgba=list(layout.colors[i % len(layout.colors)].rgba))
        if shape.rolls:
            geom.condim, geom.friction = ROUND_CONDIM, list(ROUND_FRICTION)
        if shape.type == "capsule":
            geom.quat = list(_LYING)
        qpos += pos + [1.0, 0.0, 0.0, 0.0]
    spec.add_key(name="home", qpos=qpos, ctrl=ctrl_home)
    shift = np.asarray(layout.centre) - file_centre
    if float(np.hypot(*shift)) > 1e-3:
        _aim_eye(spec, layout, shift, table_z)
    return spec


def _aim_eye(spec: mujoco.MjSpec, layout: Layout, shift: np.ndarray, table_z: float) -> None:
    """Turn the eye camera to the point it looks at moved by ``shift``; widen its view to hold every object."""
    cam = spec.camera("eye")
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_camlight(model, data)
    c = model.camera("eye").id
    pos, R = data.cam_xpos[c].copy(), data.cam_xmat[c].reshape(3, 3).copy()
    fwd = -R[:, 2]
    seen = pos + (table_z - pos[2]) / fwd[2] * fwd  # where the eye's axis meets the table
    new = seen + np.array([shift[0], shift[1], 0.0]) - pos
    new /= np.linalg.norm(new)
    axis = np.cross(fwd, new)
    angle = math.atan2(float(np.linalg.norm(axis)), float(fwd @ new))
    turn = _rotation(axis, angle)
    x_axis, y_axis = turn @ R[:, 0], turn @ R[:, 1]
    # the view: every object's bounding box of every slot, in camera coordinates
    R2 = np.column_stack([x_axis, y_axis, np.cross(x_axis, y_axis)])
    hx = max(s.half_extent[0] for s in layout.shapes)
    hy = max(s.half_extent[1] for s in layout.shapes)
    h = 2.0 * max(s.half_height for s in layout.shapes)
    aspect = EYE_WIDTH / EYE_HEIGHT
    need = 0.0
    for slot in layout.slots:
        for dx in (-hx, hx):
            for dy in (-hy, hy):
                for dz in (0.0, h):
                    p = R2.T @ (np.array([slot.x + dx, slot.y + dy, table_z + dz]) - pos)
                    depth = -p[2]
                    need = max(need, abs(p[1]) / depth, abs(p[0]) / depth / aspect)
    fovy = max(float(cam.fovy), math.degrees(2.0 * math.atan(need * (1.0 + VIEW_MARGIN))))
    cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    cam.alt.xyaxes = [*x_axis, *y_axis]
    cam.fovy = fovy


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    n = float(np.linalg.norm(axis))
    if n < 1e-12:
        return np.eye(3)
    k = axis / n
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K
