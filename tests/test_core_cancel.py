"""Cooperative cancellation (icr_regrasp.core.cancel): the library's long loops stop at their
checkpoints once the caller has gone, and only inside cancellable()."""

import threading

import pytest

import icr_regrasp as ir
from icr_regrasp.core.cancel import cancel_requested, cancellable, checkpoint


def _gone():
    ev = threading.Event()
    ev.set()
    return ev


def test_building_pieces_stops_at_its_checkpoint():
    P = ir.load_shape("builtin:star-64")
    with cancellable(_gone()), pytest.raises(ir.Cancelled, match="its caller has gone"):
        ir.switching_graph(P, 17.25)          # an angle no other test builds: nothing cached


def test_margins_stop_at_their_checkpoint():
    sg = ir.switching_graph("builtin:star-40", 20)
    with cancellable(_gone()), pytest.raises(ir.Cancelled, match="cancelled"):
        ir.switch_margins(sg, method="lp")


def test_a_planar_hands_reach_stops_at_its_checkpoint():
    from icr_regrasp.testing import planar_hand
    with cancellable(_gone()), pytest.raises(ir.Cancelled):
        planar_hand(ir.load_shape("builtin:star-40"), resolution=96)


def test_outside_cancellable_nothing_is_cancelled_and_the_token_is_per_thread():
    ev = threading.Event()
    seen = []
    with cancellable(ev):
        ev.set()
        assert cancel_requested()
        t = threading.Thread(target=lambda: seen.append(cancel_requested()))
        t.start()
        t.join()
    assert seen == [False] and not cancel_requested()
    checkpoint()
