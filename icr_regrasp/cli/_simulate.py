"""``simulate``: run a plan in MuJoCo (exit 0 held, 1 dropped, 2 bad input)."""

from __future__ import annotations

import math
import os

from ..core.errors import InvalidInputError
from ..core.progress import progress_bar
from ..io.plan import read_plan
from ..sim.config import SimConfig
from ..sim.run import check_plan_shape, check_sim_hand, simulate_plan
from ..sim.scene import build_scene
from ..sim.video import RenderUnavailable, frame_indices, render_frames
from ..viz.sim import check_video_path, draw_frames, write_frames
from . import EXIT_OK, EXIT_PROBLEMS
from ._common import hand_of, load, read_plan_text

__all__ = ["cmd_simulate"]


def cmd_simulate(args):
    _check_numbers(args)
    if args.video:
        check_video_path(args.video)
    if args.trajectory and not args.trajectory.lower().endswith((".csv", ".json")):
        raise InvalidInputError(f"--trajectory needs a .csv or .json file name, got {args.trajectory!r}")
    for opt in ("csv", "trajectory", "video"):
        path = getattr(args, opt)
        if path and os.path.isdir(path):
            raise InvalidInputError(f"--{opt} needs a file name, {path!r} is a folder")
    poly = load(args)
    plan = read_plan(read_plan_text(args.plan))
    check_plan_shape(poly, plan)
    hand = check_sim_hand(poly, hand_of(args, poly))
    cfg = SimConfig(mu=args.mu, mu_palm=args.mu_palm, closed_loop=not args.open_loop,
                    disturb=not args.no_disturb)
    kw = dict(hand=hand, support=args.support, squeeze=args.squeeze, noise=args.noise, config=cfg)
    results = []
    bar = None if args.no_progress or args.trials < 2 else progress_bar(args.trials, "trials",
                                                                        unit="trial")
    try:
        for i in range(args.trials):
            results.append(simulate_plan(poly, plan, seed=args.seed + i, **kw))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    first = results[0]
    if args.csv:
        _write_csv(args.csv, results)
    if args.trajectory:
        first.trajectory.write(args.trajectory)
    if args.video and first.states:
        _write_video(args.video, poly, first, cfg, hand)
    print(first.summary())
    if len(results) > 1:
        held = sum(r.held for r in results)
        ws = [r.withstood for r in results if r.withstood is not None]
        print(f"{held} of {len(results)} trials held (noise {args.noise:g} of the perimeter, seeds "
              f"{args.seed}..{args.seed + len(results) - 1})"
              + (f"; disturbance withstood: median {sorted(ws)[len(ws) // 2]:.3g} x squeeze" if ws else ""))
    for path, what in ((args.csv, "step metrics"), (args.trajectory, "trajectory"),
                       (args.video if first.states else None, "video")):
        if path:
            print(f"wrote {what} to {path}")
    return EXIT_OK if all(r.held for r in results) else EXIT_PROBLEMS


def _check_numbers(args):
    for name in ("mu", "mu_palm", "squeeze", "noise"):
        v = getattr(args, name)
        if v is None:
            continue
        if not math.isfinite(v) or v < 0 or (v == 0 and name in ("mu", "squeeze")):
            what = "a finite number >= 0" if name in ("mu_palm", "noise") else "a finite positive number"
            raise InvalidInputError(f"--{name.replace('_', '-')} must be {what}, got {v:g}")


def _write_csv(path, results):
    rows = []
    for i, r in enumerate(results):
        text = r.to_csv().splitlines()
        if i == 0:
            rows.append("trial,seed,verdict," + text[0])
        rows += [f"{i},{r.options['seed']},{r.verdict},{line}" for line in text[1:]]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(rows) + "\n")


def _write_video(path, poly, result, cfg, hand, fps=25):
    o = result.options
    scene = build_scene(poly, mu=o["mu"], support=o["support"], config=cfg, hand=hand)
    try:
        frames = render_frames(scene, result, fps=fps)
    except RenderUnavailable:
        frames = draw_frames(poly, result.states, scene.scale, scene.centroid, scene.radius,
                             frame_indices(result, fps))
    write_frames(frames, path, fps=fps)
