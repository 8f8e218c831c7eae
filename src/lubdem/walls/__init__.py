"""Walls (planes, boxes, rectangles, discs, cylinders and cones; fixed or moving) and the
periodic domain."""

from lubdem.walls.domain import Domain
from lubdem.walls.table import Walls, WallsAt

__all__ = ["Domain", "Walls", "WallsAt"]
