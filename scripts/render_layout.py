"""Draw a Foxglove layout's panels from a recorded MCAP log with matplotlib.

For documentation where no Foxglove app is at hand (docs/img/live-view.png): not the app, but
each panel of the layout as it is configured -- its topics and message paths, its arrangement
-- with the data of the log at its end (the 3D panel shows the latest message of each topic,
as the app does at the end of playback; plots show every message).

    python scripts/render_layout.py configs/foxglove/selfid-live.json RUN.mcap docs/img/live-view.png
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from selfid_cli.logs.writer import CHANNELS, iter_log  # noqa: E402

_TOKEN = re.compile(r"\.([A-Za-z_][A-Za-z0-9_]*)|\[(\d+|:)\]")
_LEVEL = {1: ("DEBUG", "#888888"), 2: ("INFO", "#333333"), 3: ("WARN", "#b8860b"), 4: ("ERROR", "#c0392b")}


def split_path(path: str) -> tuple[str, list]:
    """'/topic.a[0].b' -> ('/topic', ['a', 0, 'b']); '[:]' is a slice (every element)."""
    topics = [t for t in CHANNELS if path == t or path.startswith(t + ".") or path.startswith(t + "[")]
    if not topics:
        raise ValueError(f"{path}: no such topic in the log")
    topic = max(topics, key=len)
    rest, pos, tokens = path[len(topic):], 0, []
    while pos < len(rest):
        m = _TOKEN.match(rest, pos)
        if m is None:
            raise ValueError(f"{path}: cannot read {rest[pos:]!r}")
        name, index = m.groups()
        tokens.append(name if name is not None else (slice(None) if index == ":" else int(index)))
        pos = m.end()
    return topic, tokens


def evaluate(message, tokens: list) -> list:
    """The values a path's tokens select in a message (several where it slices)."""
    values = [message]
    for tok in tokens:
        values = [x for v in values for x in (v if isinstance(tok, slice) else [v[tok]])]
    return values


def _cells(node, rect, out):
    """The panels of a layout tree with their rectangles (x, y, w, h) in figure fractions."""
    if isinstance(node, str):
        out.append((node, rect))
        return out
    x, y, w, h = rect
    f = node.get("splitPercentage", 50) / 100
    if node["direction"] == "row":
        _cells(node["first"], (x, y, w * f, h), out)
        _cells(node["second"], (x + w * f, y, w * (1 - f), h), out)
    else:
        _cells(node["first"], (x, y + h * (1 - f), w, h * f), out)
        _cells(node["second"], (x, y, w, h * (1 - f)), out)
    return out


def _series(by_topic, path):
    topic, tokens = split_path(path)
    return [(ns, evaluate(m, tokens)) for ns, m in by_topic.get(topic, [])]


def _three_d(ax, cfg, by_topic):
    for topic, s in cfg.get("topics", {}).items():
        if not s.get("visible", False) or not by_topic.get(topic):
            continue
        latest = by_topic[topic][-1][1]
        if "poses" in latest:  # PosesInFrame, drawn as a line
            xs = [p["position"]["x"] * 1000 for p in latest["poses"]]
            ys = [p["position"]["y"] * 1000 for p in latest["poses"]]
            ax.plot(xs, ys, "-", color=s.get("gradient", ["#4e98e2"])[0][:7], lw=2, label=topic)
        else:  # PoseInFrame, drawn as its position
            p = latest["pose"]["position"]
            ax.plot(p["x"] * 1000, p["y"] * 1000, "o" if s.get("type") == "axis" else "^",
                    color=s.get("color", "#7c6bff")[:7], ms=8, label=topic)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, color="#dddddd")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize=7, loc="best")


def _plot(ax, cfg, by_topic, t0):
    custom = cfg.get("xAxisVal") == "custom"
    for s in cfg.get("paths", []):
        if not s.get("enabled", True):
            continue
        ys = _series(by_topic, s["value"])
        if custom:
            xs = _series(by_topic, s.get("xValuePath") or cfg["xAxisPath"]["value"])
            x = [v for _, vals in xs for v in vals]
            y = [v for _, vals in ys for v in vals]
        else:
            x = [(ns - t0) / 1e9 for ns, vals in ys for _ in vals]
            y = [v for _, vals in ys for v in vals]
        ax.plot(x, y, "-" if s.get("showLine", True) else "o", ms=4, lw=1.5, color=s.get("color"),
                label=s.get("label", s["value"]))
    if custom:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
    else:
        ax.set_xlabel("time (s)")
        if cfg.get("minYValue") is not None:
            ax.set_ylim(bottom=cfg["minYValue"])
    ax.grid(True, color="#dddddd")
    ax.legend(fontsize=7, loc="upper right")


def _state_transitions(ax, cfg, by_topic, t0):
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    seen: dict = {}
    for row, s in enumerate(cfg.get("paths", [])):
        pts = [((ns - t0) / 1e9, vals[0]) for ns, vals in _series(by_topic, s["value"])]
        for (t, v), nxt in zip(pts, pts[1:] + [(pts[-1][0], None)] if pts else []):
            c = seen.setdefault(v, colors[len(seen) % len(colors)])
            ax.plot([t, nxt[0]], [row, row], "-", lw=10, color=c, solid_capstyle="butt")
    for v, c in seen.items():
        ax.plot([], [], "-", lw=6, color=c, label=str(v))
    ax.set_yticks(range(len(cfg.get("paths", []))), [s.get("label", s["value"]) for s in cfg.get("paths", [])],
                  fontsize=8)
    ax.set_ylim(-0.6, len(cfg.get("paths", [])) - 0.2)
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=7, ncol=len(seen), loc="upper right")


def _log(ax, cfg, by_topic, t0, lines=14):
    ax.axis("off")
    msgs = by_topic.get(cfg.get("topicToRender", "/log"), [])[-lines:]
    for i, (ns, m) in enumerate(msgs):
        level, color = _LEVEL.get(m.get("level", 2), ("INFO", "#333333"))
        ax.text(0.0, 1 - (i + 0.5) / lines, f"{(ns - t0) / 1e9:7.2f} s  {level:<5}  {m['message'][:90]}",
                fontsize=7, family="monospace", color=color, transform=ax.transAxes, va="center")


def render(layout_path: str | Path, log_path: str | Path, out_path: str | Path, size=(16, 10)) -> Path:
    layout = json.loads(Path(layout_path).read_text())
    by_topic: dict[str, list] = {}
    for topic, ns, msg in iter_log(log_path):
        by_topic.setdefault(topic, []).append((ns, msg))
    t0 = min(ns for msgs in by_topic.values() for ns, _ in msgs)
    fig = plt.figure(figsize=size)
    for panel_id, (x, y, w, h) in _cells(layout["layout"], (0.0, 0.0, 1.0, 1.0), []):
        kind = panel_id.split("!")[0]
        cfg = layout["configById"].get(panel_id, {})
        ax = fig.add_axes((x + 0.08 * w, y + 0.13 * h, w * 0.88, h * 0.75))
        ax.set_title(cfg.get("title") or {"3D": "3D (top view, frame camera, mm)"}.get(kind, kind),
                     fontsize=10, loc="left")
        if kind == "3D":
            _three_d(ax, cfg, by_topic)
        elif kind == "Plot":
            _plot(ax, cfg, by_topic, t0)
        elif kind == "StateTransitions":
            _state_transitions(ax, cfg, by_topic, t0)
        elif kind == "RosOut":
            _log(ax, cfg, by_topic, t0)
        else:
            ax.text(0.5, 0.5, f"({kind}: not drawn)", ha="center", transform=ax.transAxes)
    fig.savefig(out_path, dpi=90)
    plt.close(fig)
    return Path(out_path)


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    print(render(*sys.argv[1:]))
