"""Draw docs/layout.png: the installed code's rooms (subpackages) and which imports which.

The import graph is the one ``tests/test_layout.py`` checks (read from the sources with
``ast``: top-level and deferred imports, relative imports resolved, old paths counted as the
modules they alias), so the picture cannot drift from what the tests hold. Each box is a room
with its modules and their line counts; an arrow A → B means some module of A imports one of
B. Rooms are stacked so every arrow points down: the compiled kernels at the bottom, the
command line and the training scripts at the top.

    python docs/make_layout.py            # writes docs/layout.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
import test_layout as layout  # noqa: E402  (the graph the tests check)

ROOMS = {
    "hunting_env.core.kernels": "compiled kernels (numba): physics, events, observations, laws",
    "hunting_env.core.config": "HuntingConfig: fields and their rules",
    "hunting_env.core.scenarios": "scenario families (start samplers)",
    "hunting_env.core": "the simulator: state, sim, guidance, prey, rewards, rollout",
    "hunting_env.registry": "the extension point (stdlib only)",
    "hunting_env.envs": "what a user imports: PettingZoo, batch, Gymnasium, SB3",
    "hunting_env.render": "frames, GIF/MP4 (never imports an env)",
    "hunting_env.analysis": "paper figures, plots, the seeded sweep",
    "hunting_env.policies": "shipped policies, code-free .npz formats, safe loading, set features",
    "hunting_env.baselines.evaluate": "hunting-env evaluate",
    "hunting_env.baselines.benchmark": "hunting-env benchmark (tiers, paired statistics)",
    "hunting_env.baselines": "scripted controllers and prey (predict())",
    "hunting_env.train": "SB3 and RLlib training scripts",
    "hunting_env": "package root, hunting_v2 (PettingZoo's versioned module), the CLI",
    "support": "hunting_env.extras, .outfiles, ._aliases (old paths)",
    "core base": "geometry, world state, kernel cache: what config and scenarios build on",
}
"""Room (a dotted prefix; a module goes to its longest matching one) → what it is for."""
BY_MODULE = {
    **{f"hunting_env.{m}": "support" for m in ("extras", "outfiles", "_aliases")},
    **{f"hunting_env.core.{m}": "core base" for m in ("geometry", "state", "_stack",
                                                       "_start_kernels", "_kernel_cache")},
    "hunting_env.core.starts": "hunting_env.core.scenarios",  # the starts a reset may set
}
"""Modules placed by name (small leaf modules that would otherwise sit in a room above the
rooms that import them)."""


def room_of(module: str) -> str:
    """The room of ``module``: BY_MODULE, else its longest matching prefix in ROOMS."""
    if module in BY_MODULE:
        return BY_MODULE[module]
    best = "hunting_env"
    for room in ROOMS:
        if (module == room or module.startswith(room + ".")) and len(room) > len(best):
            best = room
    return best


def rooms() -> tuple[dict[str, list[tuple[str, int]]], set[tuple[str, str]]]:
    """Room → [(module file name, lines)], and the room-to-room import edges."""
    members: dict[str, list[tuple[str, int]]] = {r: [] for r in ROOMS}
    for module, path in layout._modules().items():
        lines = len(path.read_text(encoding="utf-8").splitlines())
        members[room_of(module)].append((path.name if path.name != "__init__.py" else
                                         f"{path.parent.name}/__init__.py", lines))
    edges = {(room_of(a), room_of(b)) for a, deps in layout._graph().items() for b in deps}
    return {r: sorted(m) for r, m in members.items() if m}, {e for e in edges if e[0] != e[1]}


def levels(names: list[str], edges: set[tuple[str, str]]) -> dict[str, int]:
    """Each room's height: 0 for a room that imports none of ours, else 1 + the highest room
    it imports (a circle, which the tests forbid, would stop at its first revisit)."""
    out: dict[str, int] = {}

    def height(r: str, seen: frozenset[str]) -> int:
        if r not in out:
            below = [height(b, seen | {r}) for a, b in edges if a == r and b not in seen]
            out[r] = 1 + max(below) if below else 0
        return out[r]

    for name in names:
        height(name, frozenset())
    return out


def draw(path: Path) -> Path:
    members, edges = rooms()
    level = levels(list(members), edges)
    rows: dict[int, list[str]] = {}
    for name in members:
        rows.setdefault(level[name], []).append(name)
    width, box_w, gap_y = 16.0, 3.6, 0.5
    heights = {r: 0.55 + 0.17 * min(len(m), 14) for r, m in members.items()}
    row_h = {k: max(heights[r] for r in v) for k, v in rows.items()}
    y, pos = 0.0, {}
    for k in sorted(rows):
        names = sorted(rows[k])
        step = width / len(names)
        for i, name in enumerate(names):
            pos[name] = (step * (i + 0.5) - box_w / 2, y, box_w, heights[name])
        y += row_h[k] + gap_y
    fig, ax = plt.subplots(figsize=(width, y * 0.95))
    for a, b in sorted(edges):
        xa, ya, wa, _ = pos[a]
        xb, yb, wb, hb = pos[b]
        ax.add_patch(FancyArrowPatch((xa + wa / 2, ya), (xb + wb / 2, yb + hb),
                                     arrowstyle="-|>", mutation_scale=10, color="0.65",
                                     lw=0.8, shrinkA=2, shrinkB=2, zorder=1))
    for name, (x, y0, w, h) in pos.items():
        ax.add_patch(FancyBboxPatch((x, y0), w, h, boxstyle="round,pad=0.03", fc="#eef3fb",
                                    ec="#34568b", lw=1.2, zorder=2))
        total = sum(n for _, n in members[name])
        ax.text(x + 0.08, y0 + h - 0.08, f"{name}  ({total:,} lines)", va="top", fontsize=8.5,
                weight="bold", zorder=3)
        ax.text(x + 0.08, y0 + h - 0.3, ROOMS[name], va="top", fontsize=7, style="italic",
                color="0.25", zorder=3)
        files = members[name]
        shown = files[:13] + ([(f"… {len(files) - 13} more", 0)] if len(files) > 13 else [])
        for j, (fname, n) in enumerate(shown):
            ax.text(x + 0.12, y0 + h - 0.52 - 0.17 * j, f"{fname} {n}" if n else fname,
                    va="top", fontsize=6.5, family="monospace", zorder=3)
    ax.set_xlim(-0.2, width + 0.2)
    ax.set_ylim(-0.2, y)
    ax.axis("off")
    ax.set_title("hunting_env: rooms and imports (arrows point from importer to imported; "
                 "python docs/make_layout.py)", fontsize=10)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


if __name__ == "__main__":
    print(draw(HERE / "layout.png"))
