"""
Put a block on a place, as the instructor (calls /pbd/world/place_block).

The observer records the placement for the demonstration; ``pbd finish`` ends it.
Exit status: 0 placed, 1 refused or failed (the reason is printed), 2 no world node.
"""
from __future__ import annotations

from pbd_msgs.msg import Placement
from pbd_msgs.srv import PlaceBlock
from pbd_tools import graph
from pbd_tools.api import add_wait_arguments, call_once


def add_arguments(parser) -> None:
    parser.add_argument("block_id", help="a block of the current scene, e.g. b0")
    parser.add_argument("place_id", help="a place of the current scene, e.g. p2")
    parser.add_argument("--arm", action="store_true", help="let the arm carry it")
    add_wait_arguments(parser, timeout=60.0)


def main(args) -> int:
    request = PlaceBlock.Request(block_id=args.block_id, place_id=args.place_id,
                                 placed_by=Placement.PLACED_BY_INSTRUCTOR, use_arm=args.arm)
    response = call_once("place", PlaceBlock, graph.WORLD_PLACE.path, request, args,
                         "is the world node running?")
    if response is None:
        return 2
    print(("placed: " if response.success else "refused: ") + response.message)
    return 0 if response.success else 1
