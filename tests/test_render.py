"""The renderer: frames, fixed camera, colours by mode, l0 ring, trails, human mode, videos."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hunting_env.core.config import HuntingConfig
from hunting_env.core.rollout import Snapshot, run_scripted, snapshot
from hunting_env.core.sim import HuntingSim
from hunting_env.core.state import MODE_NAMES
from hunting_env.render import (
    MODE_COLOURS,
    MODE_LABELS,
    OBSTACLE_COLOUR,
    PREY_COLOUR,
    RING_COLOUR,
    TRAIL_COLOUR,
    Renderer,
    camera_bounds,
    render_trajectory,
    save_video,
)

BOUNDS = (-10.0, -10.0, 10.0, 10.0)  # m: 35 px/m at 700 px


def make_snap(**changes) -> Snapshot:
    """A small scene: 3 robots left of the prey, one obstacle at the bottom right."""
    base = dict(
        robot_pos=np.array([[-6.0, 0.0], [-6.0, 4.0], [-6.0, -4.0]]),
        robot_heading=np.zeros(3), mode=np.zeros(3, dtype=np.int8),
        prey_pos=np.array([2.0, 0.0]), prey_heading=0.0,
        obstacle_pos=np.array([[5.0, -6.0]]), obstacle_radius=np.array([1.5]),
        robot_radius=0.3, prey_radius=0.3, formation_radius=2.0, time=3.0)
    base.update(changes)
    return Snapshot(**base)


def pixel(r: Renderer, xy) -> tuple[int, int]:
    """(row, column) of the pixel containing world point ``xy``."""
    u, v = r.world_to_pixel(xy)
    return int(math.floor(v)), int(math.floor(u))


def differs_near(a: np.ndarray, b: np.ndarray, rc: tuple[int, int], half: int = 4) -> bool:
    (i, j) = rc
    return bool((a[i - half:i + half + 1, j - half:j + half + 1]
                 != b[i - half:i + half + 1, j - half:j + half + 1]).any())


@pytest.fixture(scope="module")
def paper_traj():
    return run_scripted(HuntingConfig(scenario="paper"))


def test_frame_shape_dtype_and_new_array():
    r = Renderer(320, 240, bounds=BOUNDS)
    s = make_snap()
    a, b = r.render(s), r.render(s)
    assert a.shape == (240, 320, 3) and a.dtype == np.uint8
    assert a is not b and np.array_equal(a, b)
    a[:] = 0  # a caller scribbling on a frame must not touch the cached background
    assert np.array_equal(r.render(s), b)


def test_moving_a_robot_changes_pixels_at_old_and_new_position():
    r = Renderer(bounds=BOUNDS)
    s0 = make_snap()
    moved = s0.robot_pos.copy()
    moved[0] = [-2.0, -7.0]
    s1 = make_snap(robot_pos=moved)
    f0, f1 = r.render(s0), r.render(s1)
    assert differs_near(f0, f1, pixel(r, s0.robot_pos[0]))
    assert differs_near(f0, f1, pixel(r, moved[0]))
    # Far from both positions nothing changed.
    assert not differs_near(f0, f1, pixel(r, [6.0, 6.0]), half=20)


def test_camera_is_fixed_obstacle_pixels_identical_across_frames():
    r = Renderer(bounds=BOUNDS)
    s0 = make_snap()
    s1 = make_snap(robot_pos=s0.robot_pos + [3.0, 1.0], prey_pos=np.array([-1.0, 3.0]))
    f0, f1 = r.render(s0), r.render(s1)
    i, j = pixel(r, s0.obstacle_pos[0])
    half = int(1.5 * r.scale) + 2
    assert np.array_equal(f0[i - half:i + half, j - half:j + half],
                          f1[i - half:i + half, j - half:j + half])
    assert tuple(f0[i, j]) == OBSTACLE_COLOUR
    # The obstacle is drawn at its true radius: 1.4 m from its centre inside, 1.6 m outside.
    assert tuple(f0[pixel(r, s0.obstacle_pos[0] + [0.0, 1.4])]) != (255, 255, 255)
    assert tuple(f0[pixel(r, s0.obstacle_pos[0] + [1.6, 0.0])]) not in (
        OBSTACLE_COLOUR, (115, 115, 115))


@pytest.mark.parametrize("mode", sorted(MODE_COLOURS))
def test_robot_centre_pixel_has_its_mode_colour(mode):
    r = Renderer(bounds=BOUNDS)
    modes = np.array([mode, (mode + 2) % 4, (mode + 3) % 4], dtype=np.int8)
    f = r.render(make_snap(mode=modes, robot_heading=np.array([0.3, 2.0, -2.5])))
    for k in range(3):
        assert tuple(f[pixel(r, make_snap().robot_pos[k])]) == MODE_COLOURS[int(modes[k])]


def test_palette_is_distinct_and_labelled():
    colours = list(MODE_COLOURS.values()) + [PREY_COLOUR, OBSTACLE_COLOUR]
    assert len(set(colours)) == len(colours)
    assert {MODE_LABELS[m] for m in range(len(MODE_NAMES))} == set(MODE_NAMES)
    assert MODE_LABELS[-1] == "external"


def test_prey_centre_pixel_and_heading_mark():
    r = Renderer(bounds=BOUNDS)
    f = r.render(make_snap(prey_heading=math.pi / 2))
    assert tuple(f[pixel(r, [2.0, 0.0])]) == PREY_COLOUR
    # Heading mark: dark pixels just beyond the disc along +y, none along −y.
    above = f[pixel(r, [2.0, 0.3 + 3 / r.scale])]
    below = f[pixel(r, [2.0, -0.3 - 3 / r.scale])]
    assert above.max() < 60 and below.min() > 200


def test_l0_ring_at_the_right_pixel_radius():
    r = Renderer(bounds=BOUNDS)
    s = make_snap(formation_radius=3.0)
    f = r.render(s)
    i, j = pixel(r, s.prey_pos)
    expect = 3.0 * r.scale  # px
    ring = np.array(RING_COLOUR, dtype=float)
    for di, dj in ((0, 1), (0, -1), (1, 0), (-1, 0)):  # along the four axes from the centre
        k0 = int(0.3 * r.scale) + 4  # beyond the prey's disc and its edge
        line = np.array([f[i + di * k, j + dj * k] for k in range(k0, 200)], dtype=float)
        off = np.abs(line - ring).sum(axis=1)  # 0 = the ring's colour
        k = k0 + int(np.argmin(off))
        # coverage ≥ 0.6 at the ring (L1 distance of the background to the ring colour: 330)
        assert abs(k - expect) <= 1.5 and off.min() < 130, (di, dj, k, expect, off.min())
        # anti-aliased, but only at the ring: nothing reddish further than 2.5 px from it
        reddish = np.flatnonzero(line[:, 0] - line[:, 2] > 30) + k0
        assert all(abs(q - expect) <= 2.5 for q in reddish), (di, dj, reddish, expect)


def test_trails_change_the_frame_and_lie_on_the_path():
    r = Renderer(bounds=BOUNDS)
    s = make_snap()
    t = np.linspace(0, 1, 20)[:, None]
    robot_trail = s.robot_pos[None] + t[..., None] * np.array([0.0, -4.0])  # straight down
    robot_trail = robot_trail[::-1]  # ends at the current position
    prey_trail = s.prey_pos + (1 - t) * np.array([-5.0, 5.0])
    plain = r.render(s)
    trailed = r.render(make_snap(robot_trail=robot_trail, prey_trail=prey_trail))
    assert not np.array_equal(plain, trailed)
    mid = pixel(r, robot_trail[10, 0])  # on robot 0's trail, away from its disc
    assert tuple(plain[mid]) != tuple(trailed[mid])
    off = pixel(r, robot_trail[10, 0] + [1.5, 0.0])  # 1.5 m beside the trail: untouched
    assert tuple(plain[off]) == tuple(trailed[off])


def test_min_disc_size_when_zoomed_out():
    r = Renderer(bounds=(-500.0, -500.0, 500.0, 500.0), legend=False, show_time=False)
    f = r.render(make_snap(obstacle_pos=np.zeros((0, 2)), obstacle_radius=np.zeros(0)))
    i, j = pixel(r, make_snap().robot_pos[0])
    assert (f[i - 2:i + 3, j - 2:j + 3] == MODE_COLOURS[0]).all(axis=-1).sum() >= 9


def test_letterbox_keeps_discs_round():
    r = Renderer(700, 350, bounds=(-10.0, -10.0, 10.0, 10.0), legend=False, show_time=False)
    assert r.scale == pytest.approx(17.5)
    f = r.render(make_snap(robot_pos=np.array([[0.0, 5.0], [-5.0, 5.0], [5.0, 5.0]]),
                           robot_heading=np.full(3, math.pi / 4),  # mark off the row and column
                           formation_radius=0.01, prey_pos=np.array([-9.0, -9.0])))
    i, j = pixel(r, [0.0, 5.0])
    row = (f[i, j - 10:j + 11] == MODE_COLOURS[0]).all(-1).sum()
    col = (f[i - 10:i + 11, j] == MODE_COLOURS[0]).all(-1).sum()
    assert row >= 7 and abs(int(row) - int(col)) <= 1  # 0.3 m × 17.5 px/m: ~10 px across


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="bounds is required"):
        Renderer()
    with pytest.raises(ValueError, match="x_max > x_min"):
        Renderer(bounds=(0.0, 0.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="width"):
        Renderer(width=3, bounds=BOUNDS)
    r = Renderer(bounds=BOUNDS)
    with pytest.raises(ValueError, match="mode"):
        r.render(make_snap(mode=np.array([0, 9, 1])))
    with pytest.raises(ValueError, match="robot_trail"):
        r.render(make_snap(robot_trail=np.zeros((5, 2, 2))))
    with pytest.raises(ValueError, match="non-finite"):
        r.render(make_snap(prey_pos=np.array([np.nan, 0.0])))


def test_far_away_obstacles_and_offscreen_jumps():
    r = Renderer(bounds=BOUNDS, legend=False, show_time=False)
    none = dict(obstacle_pos=np.zeros((0, 2)), obstacle_radius=np.zeros(0))
    base = r.render(make_snap(**none))
    far = r.render(make_snap(obstacle_pos=np.array([[1e6, 1e6]]), obstacle_radius=[0.5]))
    assert np.array_equal(far, base)
    # A trail segment to 100 km away is still drawn where it crosses the frame.
    jump = np.array([[[-6.0, -8.0]] * 3, [[1e5, -8.0]] * 3])
    f = r.render(make_snap(robot_trail=jump, **none))
    assert tuple(f[pixel(r, [0.0, -8.0])]) == TRAIL_COLOUR
    assert tuple(f[pixel(r, [0.0, -7.0])]) == tuple(base[pixel(r, [0.0, -7.0])])


def test_show_without_display_raises_runtime_error(monkeypatch):
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(var, raising=False)
    r = Renderer(bounds=BOUNDS)
    with pytest.raises(RuntimeError, match="display.*rgb_array"):
        r.show(r.render(make_snap()))
    r.close()  # nothing open: a no-op


def test_show_in_a_headless_window_puts_the_frame_on_screen():
    pytest.importorskip("pygame")
    code = (
        "import numpy as np, pygame\n"
        "from hunting_env.render import Renderer\n"
        "from tests.test_render import make_snap, BOUNDS\n"
        "r = Renderer(200, 150, bounds=BOUNDS)\n"
        "f = r.render(make_snap())\n"
        "r.show(f)\n"
        "shown = pygame.surfarray.array3d(pygame.display.get_surface()).swapaxes(0, 1)\n"
        "assert np.array_equal(shown, f)\n"
        "r.close()\n"
        "assert pygame.display.get_surface() is None\n"
        "print('ok')\n")
    env = {"SDL_VIDEODRIVER": "dummy", "PYGAME_HIDE_SUPPORT_PROMPT": "1",
           "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=str(Path(__file__).parents[1]), timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_show_with_an_unusable_display_raises_instead_of_an_invisible_window():
    pytest.importorskip("pygame")
    code = (
        "import numpy as np\n"
        "from hunting_env.render import Renderer\n"
        "r = Renderer(64, 64, bounds=(0, 0, 1, 1))\n"
        "try:\n"
        "    r.show(np.zeros((64, 64, 3), np.uint8))\n"
        "except RuntimeError as e:\n"
        "    print('raised', 'rgb_array' in str(e))\n")
    env = {"DISPLAY": ":987", "PYGAME_HIDE_SUPPORT_PROMPT": "1", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=60)
    assert out.stdout.strip() == "raised True", (out.stdout, out.stderr)


def test_save_video_gif_roundtrip(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    r = Renderer(120, 100, bounds=BOUNDS)
    frames = [r.render(make_snap(prey_pos=np.array([x, 0.0]))) for x in (0.0, 2.0, 4.0)]
    path = save_video(frames, tmp_path / "clip.gif", fps=5)
    back = iio.imread(path)
    assert back.shape[0] == 3 and back.shape[1:3] == (100, 120)
    assert not np.array_equal(back[0], back[2])
    assert iio.immeta(path)["duration"] == pytest.approx(200)  # ms per frame at 5 frames/s
    with pytest.raises(ValueError, match="suffix"):
        save_video(frames, tmp_path / "clip.avi")
    with pytest.raises(ValueError, match="empty"):
        save_video([], tmp_path / "clip.gif")
    with pytest.raises(ValueError, match=r"frames\[1\]"):
        save_video([frames[0], frames[1][:50]], tmp_path / "clip.gif")


def test_save_video_mp4_without_ffmpeg_says_what_to_do(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_ffmpeg(name, *args, **kwargs):
        if name == "imageio_ffmpeg":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ffmpeg)
    frame = np.zeros((16, 16, 3), np.uint8)
    with pytest.raises(RuntimeError, match=r"imageio-ffmpeg.*\.gif"):
        save_video([frame], tmp_path / "clip.mp4")


def _in_frame(bounds, pts, pad=0.3):
    b = np.asarray(bounds)
    return bool(((pts >= b[:2] + pad) & (pts <= b[2:] - pad)).all())


def test_paper_scenario_stays_in_frame_until_enclosure(paper_traj):
    cfg = paper_traj.cfg
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    b = camera_bounds(cfg, sim.state)
    assert paper_traj.metrics["enclosed"]
    assert _in_frame(b, paper_traj.robot_pos.reshape(-1, 2))
    assert _in_frame(b, paper_traj.prey_pos)
    assert b[2] - b[0] == pytest.approx(b[3] - b[1])  # square: no distortion at 700×700
    assert b[2] - b[0] < 80  # not zoomed out needlessly (the run spans ~52 m)


@pytest.mark.parametrize("prey", ["straight", "sinusoid", "turn"])
def test_random_scenarios_stay_in_frame(prey):
    cfg = HuntingConfig(scenario="random", prey=prey)
    for seed in range(4):
        sim = HuntingSim(cfg, 1)
        sim.reset(seed=seed)
        b = camera_bounds(cfg, sim.state)
        traj = run_scripted(cfg, seed=seed)
        assert _in_frame(b, traj.robot_pos.reshape(-1, 2)), seed
        assert _in_frame(b, traj.prey_pos), seed


def test_camera_bounds_arena_batch_index_and_obstacles():
    arena = (-15.0, -10.0, 25.0, 20.0)
    cfg = HuntingConfig(scenario="random", arena=arena)
    sim = HuntingSim(cfg, 3)
    sim.reset(seed=1)
    assert camera_bounds(cfg, sim.state, 2) == arena
    cfg = HuntingConfig(obstacles=((30.0, 30.0, 2.0), (5000.0, 0.0, 1.0)))
    sim = HuntingSim(cfg, 2)
    sim.reset(seed=0)
    b = camera_bounds(cfg, sim.state, 1)
    assert b[2] >= 32.0 and b[3] >= 32.0  # the nearby obstacle is shown whole
    assert b[2] < 1000  # the one 5 km away is not part of the scene
    with pytest.raises(ValueError, match="b=2"):
        camera_bounds(cfg, sim.state, 2)


def test_env_style_snapshot_renders_with_modes(paper_traj):
    cfg = paper_traj.cfg
    sim = HuntingSim(cfg, 1)
    sim.reset(seed=0)
    r = Renderer(bounds=camera_bounds(cfg, sim.state))
    for _ in range(5):
        sim.step()
    f = r.render(snapshot(sim.state, cfg, mode=sim.memory.mode[0]))
    for k, xy in enumerate(sim.state.robot_pos[0]):
        assert tuple(f[pixel(r, xy)]) == MODE_COLOURS[int(sim.memory.mode[0, k])]


def test_render_trajectory_frames_and_fixed_camera(paper_traj):
    frames = render_trajectory(paper_traj, width=200, height=200, every=50, trail=20)
    n = len(paper_traj)
    assert len(frames) == len(range(0, n, 50)) + (0 if (n - 1) % 50 == 0 else 1)
    assert all(f.shape == (200, 200, 3) and f.dtype == np.uint8 for f in frames)
    assert not np.array_equal(frames[0], frames[-1])
    with pytest.raises(ValueError, match="every"):
        render_trajectory(paper_traj, every=0)


def test_renderer_imports_only_numpy_and_the_core():
    import ast

    import hunting_env.render as render_module

    package = Path(render_module.__file__).parent
    files = sorted(package.glob("*.py"))
    assert {f.stem for f in files} >= {"__init__", "camera", "raster", "renderer", "text",
                                        "legend", "style", "video", "window", "trails"}
    for path in files:
        top = set()
        for node in ast.parse(path.read_text()).body:  # module level: what importing pulls in
            if isinstance(node, ast.Import):
                top |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                top.add("." * node.level + (node.module or ""))
        siblings = {"." + f.stem for f in files}
        allowed = {"__future__", "math", "os", "collections.abc", "pathlib", "numpy", "functools",
                   "dataclasses", "typing", "importlib", "collections", "..extras"} | siblings
        assert all(m in allowed or m.startswith("..core.") for m in top), (path, top)
    code = ("import sys, hunting_env.render\n"
            "from hunting_env.render import *\n"
            "bad = [m for m in ('pettingzoo', 'pygame', 'imageio', 'hunting_env.envs.pettingzoo', "
            "'hunting_env.hunting_v2', 'hunting_env.envs.gym', 'hunting_env.envs.vector') "
            "if m in sys.modules]\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", (out.stdout, out.stderr)


def test_package_names_resolve_to_their_modules():
    """Every public name of the package is where its table says (loaded on first access), and
    importing the envs' trails does not load the rasteriser."""
    import hunting_env.render as render_module
    from hunting_env.render import camera, renderer, style, video

    homes = {"camera": camera, "renderer": renderer, "style": style, "video": video}
    assert set(render_module.__all__) == set(render_module._HOMES) | {
        "MODE_EXTERNAL", "MODE_LABELS", "MODE_NAMES"}
    for name, home in render_module._HOMES.items():
        assert getattr(render_module, name) is getattr(homes[home], name), name
    assert set(render_module.__all__) <= set(dir(render_module))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        render_module.nope  # noqa: B018
    code = ("import sys, hunting_env.render.trails, hunting_env.trails\n"
            "print([m for m in sys.modules if m.startswith('hunting_env.render.')])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "['hunting_env.render.trails']", (out.stdout, out.stderr)


# -- text, title, anti-aliasing, off-camera markers -----------------------------------------------
def _is_text(f: np.ndarray) -> np.ndarray:
    """Pixels with a grey of text (neutral, clearly darker than the grid)."""
    f = f.astype(int)
    return (f.max(-1) - f.min(-1) < 12) & (f.max(-1) < 200)


def test_time_is_antialiased_text_in_the_top_left():
    r = Renderer(bounds=BOUNDS, legend=False)
    f = r.render(make_snap(time=12.3))
    corner = f[:40, :120]
    assert _is_text(corner).sum() > 40  # the label is there
    grey = corner[_is_text(corner)].max(-1)
    assert len(np.unique(grey)) > 8  # anti-aliased: many grey levels, not one ink colour
    other = r.render(make_snap(time=45.6))
    assert not np.array_equal(f[:40, :120], other[:40, :120])  # it is the time


def test_title_strip_above_the_world():
    plain = Renderer(400, 400, bounds=BOUNDS)
    titled = Renderer(400, 400, bounds=BOUNDS, title="deviated × straight × paper")
    assert titled._top > 0 and titled.scale < plain.scale  # the world is drawn below the strip
    f = titled.render(make_snap())
    strip = f[:titled._top - 1]
    assert _is_text(strip).sum() > 60
    assert tuple(f[titled._top - 1, 5]) != tuple(f[titled._top + 5, 5])  # a rule under it
    i, j = pixel(titled, make_snap().robot_pos[0])
    assert i > titled._top and tuple(f[i, j]) == MODE_COLOURS[0]
    long = Renderer(200, 200, bounds=BOUNDS, title="x" * 500)  # cut to fit, not wrapped
    assert long.render(make_snap()).shape == (200, 200, 3)
    with pytest.raises(TypeError, match="title"):
        Renderer(bounds=BOUNDS, title=3)


def test_legend_lists_modes_prey_and_the_l0_circle():
    with_legend = Renderer(bounds=BOUNDS).render(make_snap())
    without = Renderer(bounds=BOUNDS, legend=False).render(make_snap())
    box = (slice(0, 200), slice(450, 700))
    assert _is_text(with_legend[box]).sum() > 300 > _is_text(without[box]).sum()
    for colour in (*[MODE_COLOURS[m] for m in range(4)], PREY_COLOUR):
        assert (with_legend[box] == colour).all(-1).any(), colour


def test_robot_discs_are_antialiased():
    r = Renderer(bounds=BOUNDS, legend=False, show_time=False)
    f = r.render(make_snap()).astype(int)
    i, j = pixel(r, make_snap().robot_pos[1])
    rad = int(0.3 * r.scale) + 2
    patch = f[i - rad:i + rad + 1, j - rad:j + rad + 1]
    blue, white = np.array(MODE_COLOURS[0]), np.array([255, 255, 255])
    # pixels part way between the fill and the background ring the disc
    t = ((patch - white) @ (blue - white)) / ((blue - white) @ (blue - white))
    assert ((t > 0.15) & (t < 0.85)).sum() >= 8


def test_prey_outside_the_camera_is_marked_on_the_edge():
    r = Renderer(400, 400, bounds=BOUNDS, legend=False)
    inside = r.render(make_snap())
    away = make_snap(prey_pos=np.array([40.0, 0.0]))  # 30 m beyond the right edge
    f = r.render(away)
    right = f[:, -30:]
    assert (np.abs(right.astype(int) - PREY_COLOUR).sum(-1) < 40).sum() > 10  # an arrowhead
    assert not (np.abs(inside[:, -30:].astype(int) - PREY_COLOUR).sum(-1) < 40).any()
    rows = np.flatnonzero((np.abs(right.astype(int) - PREY_COLOUR).sum(-1) < 40).any(1))
    prey_row = r.world_to_pixel([40.0, 0.0])[1]
    assert abs(rows.mean() - prey_row) < 15  # on the line towards the prey
    label = f[int(prey_row) - 30:int(prey_row) + 30, 150:370]
    assert _is_text(label).sum() > 80  # "prey 30 m off-camera"
    # below and left: the marker follows the prey round the frame
    f = r.render(make_snap(prey_pos=np.array([-30.0, -30.0])))
    corner = f[-40:, :40].astype(int)
    assert (np.abs(corner - PREY_COLOUR).sum(-1) < 40).sum() > 10
    # robots outside get (smaller) markers too
    f = r.render(make_snap(robot_pos=np.array([[-6.0, 0.0], [-6.0, 4.0], [0.0, 25.0]])))
    top = f[:30].astype(int)
    assert (np.abs(top - MODE_COLOURS[0]).sum(-1) < 40).sum() > 5


def test_glyph_atlas_covers_the_labels():
    from hunting_env.render import text as _font

    assert _font.ATLAS_PATH.is_file() and _font.ATLAS_PATH.parent.name == "render"
    face = _font.font(16)
    for text in ("t 12.3 s", "deviated × straight × paper", "l0 circle", "α = 15°"):
        m = face.mask(text)
        assert m.shape[0] == face.height and m.max() > 0.9 and m.min() == 0.0
    assert face.width("iiii") < face.width("MMMM")  # proportional, not a pixel font
    assert _font.font(5).size == _font.SIZES[0] and _font.font(1e4).size == _font.SIZES[-1]
    assert face.fit("a" * 200, 100).endswith("…") and face.width(face.fit("a" * 200, 100)) <= 100


@pytest.mark.parametrize("u,v,radius", [(100.3, 80.7, 23.4), (5.2, 190.9, 60.0),
                                        (100.0, 100.0, 0.4), (-40.0, 50.5, 70.2)])
def test_ring_coverage_matches_brute_force(u, v, radius):
    from hunting_env.render.raster import _ring_coverage

    shape, width = (200, 160), 1.5
    ii, jj = np.mgrid[:shape[0], :shape[1]]
    d = np.hypot(jj + 0.5 - u, ii + 0.5 - v)
    full = np.clip(width / 2 + 0.5 - np.abs(d - radius), 0, 1).ravel()
    cache: dict = {}
    for _ in range(2):  # per frame, then from the cached band (built on the first call)
        for c in (None, cache):
            idx, alpha = _ring_coverage(shape, u, v, radius, width, c)
            assert len(np.unique(idx)) == len(idx)  # each pixel once (blended once)
            got = np.zeros(full.size)
            got[idx] = alpha
            np.testing.assert_allclose(got, full, atol=1e-6)
    assert len(cache) == 1


def test_huge_ring_costs_no_more_than_the_frame():
    from hunting_env.render.raster import _ring_coverage

    idx, alpha = _ring_coverage((700, 700), 350.0, 1e6 + 300.0, 1e6, 1.5)  # zoomed far in
    assert 0 < idx.size <= 3 * 700 and (alpha > 0).all()
    r = Renderer(bounds=(0.0, 0.0, 0.5, 0.5), legend=False)  # 1400 px/m: the l0 ring is huge
    assert r.render(make_snap()).shape == (700, 700, 3)


def test_zoomed_far_in_stays_bounded():
    """Marks and rings of bodies hundreds of px wide: drawn, without huge temporary boxes."""
    r = Renderer(200, 200, bounds=(-6.05, -0.05, -5.95, 0.05), legend=False)  # 2000 px/m
    f = r.render(make_snap())
    i, j = pixel(r, make_snap().robot_pos[0])
    assert tuple(f[i + 60, j]) == MODE_COLOURS[0]  # (the prey's off-camera label is on row i)
    assert (f.reshape(-1, 3) == MODE_COLOURS[0]).all(-1).mean() > 0.5  # the disc fills the view


def test_render_trajectory_instants(paper_traj):
    every = render_trajectory(paper_traj, width=120, height=120, every=1, trail=20)
    picked = render_trajectory(paper_traj, width=120, height=120, trail=20, instants=[5, -1])
    np.testing.assert_array_equal(picked[0], every[5])
    np.testing.assert_array_equal(picked[1], every[-1])
    with pytest.raises(ValueError, match="instants"):
        render_trajectory(paper_traj, instants=[len(paper_traj)])


def test_legend_is_drawn_over_the_bodies():
    """A robot (and its trail) under the legend box is hidden by the legend, as in matplotlib:
    the legend's pixels are those of an empty scene."""
    r = Renderer(bounds=BOUNDS)
    r.render(make_snap())
    top, bottom, left, right = r._legend_box
    u, v = (left + right) / 2, (top + bottom) / 2
    # the world point under the legend's centre (inverse of world_to_pixel)
    x = BOUNDS[0] + (u - r.world_to_pixel([BOUNDS[0], 0.0])[0]) / r.scale
    y = BOUNDS[3] - (v - r.world_to_pixel([0.0, BOUNDS[3]])[1]) / r.scale
    snap = make_snap()
    robot_pos = snap.robot_pos.copy()
    robot_pos[0] = (x, y)
    covered = r.render(make_snap(robot_pos=robot_pos))
    empty = Renderer(bounds=BOUNDS).render(make_snap())
    i, j = pixel(r, robot_pos[0])
    assert top <= i < bottom and left <= j < right  # the robot is under the legend
    box = (slice(top, bottom), slice(left, right))
    assert np.array_equal(covered[box], empty[box])
    without = Renderer(bounds=BOUNDS, legend=False).render(make_snap(robot_pos=robot_pos))
    assert tuple(without[i, j]) == MODE_COLOURS[0]  # and is drawn there without a legend
