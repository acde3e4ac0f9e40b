"""`--video`: a MuJoCo run rendered offscreen (EGL, or OSMesa with MUJOCO_GL=osmesa) to an animated GIF, with the
contact forces drawn as arrows. Where no OpenGL context can be made it says so and skips; the run is unaffected."""
from __future__ import annotations

import os

import numpy as np

FPS = 30
SIZE = (480, 640)        # height, width (pixels)
FORCE_SCALE = 0.02       # contact-force arrow scale (MuJoCo divides it by the mean body mass)


def write(result, out: str, stream) -> str:
    """Renders the QP controller's run of a MujocoResult to out/run.gif; returns the path, or '' when skipped."""
    from . import mujoco as lm

    mj = lm.mj
    if not hasattr(result, "logs") or "controller" not in result.logs or not isinstance(
            result.logs["controller"], lm.MujocoLog):
        stream.write("legstiff: --video needs --engine mujoco; skipped\n")
        return ""
    prep, sc = result.prepared, result.scenario
    scene = lm.Scene(sc.model, prep.stance, result.true_plane, result.options)
    try:
        renderer = mj.Renderer(scene.mj_model, *SIZE)
    except Exception as e:  # no display, no EGL/OSMesa: any failure to make a GL context
        stream.write(f"legstiff: video skipped: no OpenGL context ({type(e).__name__}: {e}); install Debian's "
                     f"libegl-mesa0 (MUJOCO_GL=egl) or libosmesa6 (MUJOCO_GL=osmesa)\n")
        return ""
    log = result.logs["controller"]
    vis = mj.MjvOption()
    vis.flags[mj.mjtVisFlag.mjVIS_CONTACTFORCE] = True
    scene.mj_model.vis.map.force = FORCE_SCALE
    scene.mj_model.vis.scale.forcewidth = 0.02
    cam = mj.MjvCamera()
    planar = sc.model.floating_base.name == "Planar"
    cam.lookat[:] = np.array(prep.r_D0) * 0.5 + np.array(sc.model.frame_position(sc.q0, sc.feet[0])) * 0.5
    cam.distance = 1.2 if planar else 2.2
    cam.azimuth, cam.elevation = (90.0, -89.9) if planar else (150.0, -20.0)
    step_of = np.searchsorted(log.step_t, log.t)
    frames = []
    stride = max(1, int(round(1.0 / (FPS * max(log.t[1] - log.t[0], 1e-9))))) if len(log.t) > 1 else 1
    for k in range(0, len(log.t), stride):
        scene.set_state(log.q[k], np.zeros(sc.model.nv))
        scene.apply_torques(log.tau[k])  # so that the contact forces drawn are the loaded ones
        if scene.plate_joint >= 0:
            j = min(step_of[k], len(log.plate_displacement) - 1)
            scene.mj_data.qpos[scene.mj_model.jnt_qposadr[scene.plate_joint]] = log.plate_displacement[j]
        mj.mj_forward(scene.mj_model, scene.mj_data)
        renderer.update_scene(scene.mj_data, cam, vis)
        frames.append(renderer.render().copy())
    renderer.close()
    from PIL import Image

    path = os.path.join(out, "run.gif")
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / FPS), loop=0)
    stream.write(f"legstiff: video of {len(frames)} frames written to {path}\n")
    return path
