"""Quick start: the switching graph of a built-in star, its Table I row and a picture.

    python examples/quick_start.py [OUT_DIR]

Writes ``star-128-grasp-space.png`` (the force-closure pieces coloured by node)
and ``star-128-switching-graph.png`` into OUT_DIR (default: the current folder).
"""

import sys
from pathlib import Path

import icr_regrasp as ir
from icr_regrasp.viz import plot_grasp_space, plot_switching_graph
from icr_regrasp.viz.report import format_table


def main(out_dir="."):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    poly = ir.load_shape("builtin:star-128")
    sg = ir.switching_graph(poly, half_angle_deg=20)
    print(format_table([sg.table_row()], title="star-128, half-angle 20°"))
    print(f"{sg.grasps.num_pieces} convex force-closure pieces; "
          f"{sg.num_nodes} nodes, {sg.num_edges} switching edges, "
          f"{sg.num_components} connected component(s)")

    # the node of one grasp: first finger at u, second at w (arc lengths from v_0)
    k = int(sg.grasps.areas.argmax())
    u, w = sg.grasps.pieces[k].vertices.mean(axis=0)
    print(f"grasp (u, w) = ({u:.1f}, {w:.1f}) is in node {sg.node_at(u, w)}; "
          f"ICR half-side {float(ir.icr_size(sg, u, w)):.2f}")

    for name, fig in (("grasp-space", plot_grasp_space(sg, grasp=(u, w))),
                      ("switching-graph", plot_switching_graph(sg))):
        path = out / f"{poly.name}-{name}.png"
        fig.savefig(path, dpi=100)
        print(f"wrote {path}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
