"""Curve geometry in the frame that rotates with the vehicle, and the body loads of a canted curve.

The frame has its origin on the track centre line below the car-body centre, x along the track, y to
the left in the canted track plane, z normal to it. The track centre line is an arc of signed
curvature κ through the origin; a point at arc length s sits at (sin κs, (1 − cos κs))/κ with the
local track heading κs. Bodies are placed at their true positions on this arc (not 6000 m away), so
the suspension carries the true curving pre-deflections.
"""
from __future__ import annotations

import math

import numpy as np

from .spec import G, Track

__all__ = ["arc_pose", "rotation_z", "place", "body_acceleration", "body_acceleration_terms"]


def arc_pose(s: float, curvature: float) -> tuple[np.ndarray, float]:
    """Position (m) of the track centre line at arc length s (m) and the track heading there (rad)."""
    heading = curvature * s
    if curvature == 0.0:
        return np.array([s, 0.0, 0.0]), 0.0
    return np.array([np.sin(heading) / curvature, (1.0 - np.cos(heading)) / curvature, 0.0]), heading


def rotation_z(angle: float) -> np.ndarray:
    """Rotation matrix about +z by ``angle`` (rad)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def place(point, curvature: float) -> tuple[np.ndarray, float]:
    """Bend a point of the straight reference layout (x, y, z) onto the arc: its position and heading."""
    x, y, z = point
    centre, heading = arc_pose(x, curvature)
    return centre + rotation_z(heading) @ np.array([0.0, y, z]), heading


def body_acceleration_terms(track: Track, heading: float) -> tuple[list[float], list[float]]:
    """The two parts of :func:`body_acceleration` on a body at track heading ``heading`` (rad): gravity
    (m/s²) and the centrifugal acceleration per (m/s)² of speed (1/m), so that the acceleration at speed V
    is gravity + V²·centrifugal (plain floats: a speed ramp asks at every time step)."""
    kappa = track.curvature
    tilt = -math.copysign(track.cant_angle, kappa) if kappa else 0.0  # track plane about x (outer rail up)
    c, s = math.cos(tilt), math.sin(tilt)
    ax, ay = kappa * math.sin(heading), -kappa * math.cos(heading)   # V²|κ| along (−sin h, cos h), per V²
    return [0.0, -G * s, -G * c], [ax, c * ay, -s * ay]


def body_acceleration(track: Track, speed: float, heading: float) -> np.ndarray:
    """Gravity plus centrifugal acceleration (m/s²) on a body at track heading ``heading`` (rad).

    Components in the rotating canted frame: gravity tilted by the cant angle θ (its in-plane part
    points to the inner rail), centrifugal V²·|κ| horizontally away from the curve centre, i.e. the
    in-plane part V²|κ|·cos θ towards the outer rail and V²|κ|·sin θ into the track.
    """
    gravity, centrifugal = body_acceleration_terms(track, heading)
    return np.array(gravity) + speed**2 * np.array(centrifugal)
