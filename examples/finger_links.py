"""Finger–finger link collisions: what the hand planner avoids (docs/img/finger-links-cross.png).

    python examples/finger_links.py [OUT_DIR]

The reference planar hand (:func:`icr_regrasp.testing.planar_hand`) on star-128 at 20°,
the example query.  Left: the plan the switching graph alone gives (the same reach as
arcs, no links: an arcs hand with the planar hand's reach and separation) — at its first
crossing switch the placed finger's links cross another finger's in every pose.  Right:
the planar hand's own plan at the same step — the planner tested every state and moved
the switch, and the three fingers touching at once are drawn in poses whose links are
apart.  Writes ``finger-links-cross.png`` into OUT_DIR (default ``docs/img``).
"""

import itertools
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import icr_regrasp as ir  # noqa: E402
from icr_regrasp.hand.fingers import _chains, admissible_poses, segment_distances  # noqa: E402
from icr_regrasp.testing import planar_hand  # noqa: E402
from icr_regrasp.viz.hand import FINGER_COLORS, draw_hand  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/img")
out.mkdir(parents=True, exist_ok=True)
P = ir.load_shape("builtin:star-128")
hand = planar_hand(P, 0.0)
L = P.perimeter
sg = ir.switching_graph(P, 20, hand=hand)
query = ir.example_query(sg)
twin = ir.Hand({f: [tuple(a) for a in hand.reach_of(f)] for f in (1, 2, 3)},
               min_separation=hand.min_separation, perimeter=L)
plans = {"links": ir.plan_regrasp(sg, *query),
         "reach only": ir.plan_regrasp(ir.switching_graph(P, 20, hand=twin), *query)}


def switch_states(plan):
    """Per switch step: its index and the three contacts {finger: arc length}."""
    pos = {int(k): v for k, v in plan.start.items()}
    for i, st in enumerate(plan.steps):
        if st["kind"] == "align":
            f, g = st["fingers"]
            pos = {f: st["path"][-1][0] % L, g: st["path"][-1][1] % L}
        else:
            yield i, {**pos, st["place"]: st["at"]}
            pos = {st["keep"]: pos[st["keep"]], st["place"]: st["at"]}


chains = _chains(hand)


def poses(contacts):
    """A pose per finger, pairwise clear if any such triple exists (and whether it does)."""
    cand = {f: admissible_poses(chains, f, u) for f, u in contacts.items()}
    fs = sorted(cand)
    best, best_gap = None, -np.inf
    for combo in itertools.product(*(range(len(cand[f])) for f in fs)):
        ch = {f: cand[f][k] for f, k in zip(fs, combo)}
        gap = min(float(segment_distances(ch[f][:-1, None], ch[f][1:, None],
                                          ch[g][None, :-1], ch[g][None, 1:]).min())
                  for f, g in itertools.combinations(fs, 2))
        if gap > best_gap:
            best, best_gap = ch, gap
    return best, best_gap > chains.eps


crossing = next((i, c) for i, c in switch_states(plans["reach only"]) if not poses(c)[1])
step = crossing[0]
fig, axes = plt.subplots(1, 2, figsize=(8.4, 4.6))
for ax, (name, plan) in zip(axes, [("reach only", plans["reach only"]), ("links", plans["links"])]):
    i, contacts = next((i, c) for i, c in switch_states(plan) if i == step)
    chain, clear = poses(contacts)
    V = P.vertices
    ax.fill(V[:, 0], V[:, 1], color="0.88", zorder=0)
    ax.plot(np.r_[V[:, 0], V[0, 0]], np.r_[V[:, 1], V[0, 1]], color="0.2", linewidth=0.8)
    draw_hand(ax, P, hand)                               # the reach arcs and the bases
    for f, pts in chain.items():
        ax.plot(pts[:, 0], pts[:, 1], color=FINGER_COLORS[f], marker="o", markersize=3,
                linewidth=2, zorder=6, label=f"finger {f} at {contacts[f]:.1f}")
    st = plan.steps[i]
    verdict = ("its links cross finger {r}'s or {k}'s in every pose" if not clear else
               "the three fingers' links are apart")
    who = "graph alone (reach, separation)" if name == "reach only" else "planner with the link test"
    ax.set_title(f"{who}: step {i + 1}, place finger {st['place']} at {st['at']:.1f}\n"
                 + verdict.format(r=st["release"], k=st["keep"]), fontsize=8)
    pts = np.concatenate([V, *chain.values()])
    lo, hi = pts.min(0), pts.max(0)
    pad = 0.06 * float((hi - lo).max())
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - 3 * pad, hi[1] + pad)          # room for the legend below
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(fontsize=7, loc="lower left", frameon=False)
fig.tight_layout()
path = out / "finger-links-cross.png"
fig.savefig(path, dpi=110)
print(f"wrote {path} (step {step + 1}: crossing without the link test, clear with it)")
