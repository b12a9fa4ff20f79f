"""The plan, check and poses answers: a regrasp plan as the page shows it and plays it back.

:func:`plan_answer` plans (:func:`icr_regrasp.plan_regrasp`), describes the plan as
the command line prints it, checks it independently (:func:`icr_regrasp.check_plan`)
and lists its moments (per step: the fingers' positions, the nodes and ICR sizes the
page shows, read from the graph's interface with ``pair=``); with a planar hand it
adds the links' poses (:func:`~icr_regrasp.explore.hand_view.plan_poses`).
:func:`check_answer` and :func:`poses_answer` give the verdict and the poses of a
plan alone, so that a page can show a plan before them.

Examples
--------
>>> import icr_regrasp as ir
>>> sg = ir.switching_graph("builtin:star-40", 15)
>>> a = plan_answer(sg, *ir.example_query(sg))
>>> a["check"]["ok"], len(a["moments"]) == len(a["plan"]["steps"]), a["hand"]
(True, True, None)
"""

from __future__ import annotations

import time

import numpy as np

from ..check.checker import check_plan
from ..hand.model import FINGERS
from ..io.plan import read_plan
from ..planning import plan_regrasp
from .hand_view import plan_poses

__all__ = ["check_answer", "plan_answer", "poses_answer"]


def plan_answer(sg, start, goal, objective="fewest", *, check=True, poses=True) -> dict:
    """Plan a regrasp, describe it as the CLI prints it and check it independently.

    Returns ``plan`` (the ``icr-regrasp-plan/1`` dict), ``text``
    (:meth:`Plan.describe`, the lines ``icr-regrasp plan`` prints), ``check``
    (the verdict of :func:`icr_regrasp.check_plan`: ``ok``, ``text``,
    ``problems``), ``moments`` (per step: the fingers' positions after it and,
    for a switch, the three contacts and the ICR sizes of the grasps before
    and after) and ``seconds``.  ``check=False`` leaves the check out
    (``check`` is null; ``POST /api/check`` gives it), so a page can show the
    plan before the verdict.

    On a hand's graph the start and goal may name their fingers
    (``{1: u, 3: w}``), the plan is ``icr-regrasp-plan/2`` (it records the
    hand), the checker also re-tests the hand's reach and separation, and for
    a planar hand ``hand`` holds the links' poses: ``start`` (the links of the
    start's fingers) and, per step, ``steps[k]`` with ``links`` (the fingers in
    contact at the end of the step, or at the switch's three-finger moment) and,
    for an align step, ``samples``: joint angles at up to ``SAMPLES`` evenly
    spaced fractions ``tau`` of its path (by L1 length, as the page plays it back).
    ``poses=False`` leaves them out (``hand.poses`` is null; ``POST
    /api/poses`` gives them: :func:`poses_answer`).
    """
    hand = sg.hand
    t0 = time.perf_counter()
    plan = plan_regrasp(sg, start, goal, objective=objective)
    t1 = time.perf_counter()
    report = check_plan(sg.polygon, sg.half_angle_deg, plan, hand=hand) if check else None
    t2 = time.perf_counter()
    d = plan.to_dict()
    moments = _moments(sg, d)
    t3 = time.perf_counter()
    planar = hand is not None and hand.kinematics is not None
    links = plan_poses(hand, d) if planar and poses else None
    t4 = time.perf_counter()
    return {"plan": d, "text": plan.describe(sg.polygon),
            "check": None if report is None else _report(report),
            "moments": moments, "num_switches": plan.num_switches,
            "travel": plan.travel,
            "seconds": {"plan": t1 - t0, "check": t2 - t1, "moments": t3 - t2, "poses": t4 - t3},
            "hand": None if hand is None else {"poses": links}}


def poses_answer(sg, plan) -> dict:
    """The links' poses of a planar hand along a plan (a dict or JSON text), as in :func:`plan_answer`.

    ``{"hand": {"poses": ...}}``; null poses for an arcs hand, ``"hand": null``
    without a hand.
    """
    if sg.hand is None:
        return {"hand": None}
    d = read_plan(plan).to_dict()
    return {"hand": {"poses": plan_poses(sg.hand, d) if sg.hand.kinematics is not None else None}}


def check_answer(sg, plan) -> dict:
    """The independent checker's verdict on a plan (a dict or JSON text); with the graph's hand."""
    return {"check": _report(check_plan(sg.polygon, sg.half_angle_deg, plan, hand=sg.hand))}


def _report(r):
    return {"ok": bool(r.ok), "text": str(r), "problems": list(r.problems),
            "num_steps": r.num_steps, "num_grasps_tested": r.num_grasps_tested,
            "num_square_points": r.num_square_points}


def _moments(sg, d):
    """Per step of plan dict ``d``: the fingers after it, and its node(s) and ICR sizes.

    Each probe is a grasp ``(pair, u, w)`` of the graph (``pair`` None on a free graph:
    its fingers are interchangeable); one per align (its path's middle), two per switch
    (the grasps before and after); they are looked up in one call per pair.
    """
    named = sg.hand is not None
    pos = {f: None for f in FINGERS}
    for f, x in d["start"].items():
        pos[int(f)] = float(x)
    out, probes = [], []

    def probe(f, xf, g, xg):
        if not named:
            return (None, xf, xg)
        return ((f, g), xf, xg) if f < g else ((g, f), xg, xf)

    for st in d["steps"]:
        if st["kind"] == "align":
            f, g = st["fingers"]
            pos[f], pos[g] = (float(x) for x in st["path"][-1])
            out.append({"kind": "align", "fingers": dict(_keys(pos))})
            mid = st["path"][len(st["path"]) // 2]
            probes.append(probe(f, mid[0], g, mid[1]))
        else:
            k, r, p = st["keep"], st["release"], st["place"]
            c, xr, xp = pos[k], pos[r], float(st["at"])
            out.append({"kind": "switch", "keep_at": c, "release_at": xr, "place_at": xp,
                        "three": {str(k): c, str(r): xr, str(p): xp}})
            probes += [probe(k, c, r, xr), probe(k, c, p, xp)]
            pos[p], pos[r] = xp, None
            out[-1]["fingers"] = dict(_keys(pos))
    if not probes:
        return out
    nodes = np.full(len(probes), -1, np.int64)
    sizes = np.zeros(len(probes))
    for pair in {q[0] for q in probes}:
        idx = [j for j, q in enumerate(probes) if q[0] == pair]
        u = np.array([probes[j][1] for j in idx], float)
        w = np.array([probes[j][2] for j in idx], float)
        nodes[idx] = sg.nodes_at(u, w, pair=pair)
        sizes[idx] = np.asarray(sg.icr(u, w, pair=pair), float).reshape(-1)
    j = 0
    for m in out:       # the probes, in order: one per align, two per switch
        if m["kind"] == "align":
            m["node"] = _node(nodes[j])
            j += 1
        else:
            m.update(from_node=_node(nodes[j]), to_node=_node(nodes[j + 1]),
                     size_before=float(sizes[j]), size_after=float(sizes[j + 1]))
            j += 2
    return out


def _node(v):
    return None if v < 0 else int(v)


def _keys(pos):
    return ((str(f), x) for f, x in pos.items())
