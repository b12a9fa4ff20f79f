"""The JSON answers of ``icr-regrasp explore``, as plain functions (no server needed).

This is the explorer's public entry (the server and scripts import it); the work is
split by concern:

* :mod:`~icr_regrasp.explore.state` — :class:`Explorer`, the state of one server:
  shapes, hands and graphs in small caches keyed by content, one lock per graph;
* :mod:`~icr_regrasp.explore.specs` — shape and hand specs (:func:`polygon_from_spec`,
  :func:`hand_from_spec`, the content hashes :func:`shape_id_of`, :func:`hand_id_of`);
* :mod:`~icr_regrasp.explore.answers` — :func:`graph_answer`, :func:`grasp_answer`,
  :func:`example_answer`, one per answer for every switching graph;
* :mod:`~icr_regrasp.explore.plans` — :func:`plan_answer`, :func:`check_answer`,
  :func:`poses_answer`;
* :mod:`~icr_regrasp.explore.hand_view` — :func:`hand_answer` (reachable arcs as
  boundary polylines, bases and links of planar hands) and the links' poses along a
  plan (:func:`along_path`);
* :mod:`~icr_regrasp.explore.fields` — :class:`ExploreError` and the checks of a
  request's fields.

:class:`Explorer`'s methods take the decoded JSON body of a request (a dict) and return
a JSON-ready dict; bad input raises :class:`ExploreError` (or an
:class:`~icr_regrasp.core.errors.IcrRegraspError`), whose message is what the page
shows.  With a hand (:class:`~icr_regrasp.hand.model.Hand`, given on the command line
or uploaded as an ``icr-regrasp-hand/1`` file) the graph is the labelled
:class:`~icr_regrasp.graph.labelled.HandSwitchingGraph` and the answers carry a
``"hand"`` object; without one ``"hand"`` is null.

Examples
--------
>>> ex = Explorer()
>>> g = ex.graph({"shape": "builtin:rectangle", "half_angle_deg": 10})
>>> g["summary"]["num_nodes"], len(g["polygon"]["vertices"])
(4, 4)
>>> a = ex.grasp({"shape_id": g["shape_id"], "half_angle_deg": 10, "u": 1.0, "w": 4.0})
>>> a["force_closure"], a["node"], round(a["icr_size"], 6)
(True, 0, 0.088163)
"""

from __future__ import annotations

from . import DEFAULT_HALF_ANGLE, DEFAULT_SHAPE
from .answers import example_answer, graph_answer, grasp_answer
from .fields import ExploreError
from .hand_view import SAMPLE_STEP, SAMPLES, along_path, hand_answer
from .plans import check_answer, plan_answer, poses_answer
from .specs import BUILTINS, hand_from_spec, hand_id_of, polygon_from_spec, shape_id_of
from .state import Explorer

__all__ = [
    "BUILTINS",
    "SAMPLES",
    "SAMPLE_STEP",
    "DEFAULT_HALF_ANGLE",
    "DEFAULT_SHAPE",
    "ExploreError",
    "Explorer",
    "along_path",
    "check_answer",
    "example_answer",
    "graph_answer",
    "grasp_answer",
    "hand_answer",
    "hand_from_spec",
    "hand_id_of",
    "plan_answer",
    "poses_answer",
    "polygon_from_spec",
    "shape_id_of",
]
