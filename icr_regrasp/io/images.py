"""Silhouette images: the outline of a binary image, resampled to ``n`` edges.

:func:`from_image` traces the outline of a binary silhouette image and resamples it to
``n`` edges of equal arc length.  Image coordinates have y pointing down; the tracer flips
y (``y -> -y``) so that the polygon looks like the picture.  Contours come from
scikit-image when it is installed (the optional extra ``image``) and otherwise from
contourpy, the marching-squares library that matplotlib ships with.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.errors import InvalidInputError, InvalidPolygonError, ShapeFileError
from ..core.tolerance import DEFAULT_TOLERANCE
from ..geometry.polygon import Polygon

__all__ = ["from_image", "resample_ring"]

def from_image(image, n=128, *, threshold=None, invert=None, pixel_size=1.0, name=None,
               tolerance=DEFAULT_TOLERANCE) -> Polygon:
    """A polygon with ``n`` edges tracing a binary silhouette image.

    The image is thresholded, the outer contour of its largest region is
    traced (marching squares at the 0.5 level of the mask, sub-pixel), and
    the contour is resampled to ``n`` points equally spaced in arc length.
    Holes and smaller regions are ignored.

    Parameters
    ----------
    image : path or array_like
        An image file (read with Pillow, converted to grey) or a 2-D array
        (bool or numbers; an RGB(A) array is averaged over its channels).
    n : int, default 128
        Number of edges of the polygon.
    threshold : float, optional
        Pixels above it are foreground (default: halfway between the
        image's minimum and maximum).
    invert : bool, optional
        Swap foreground and background.  By default the side that covers
        most of the image border is taken as the background, so dark-on-light
        and light-on-dark silhouettes both work.
    pixel_size : float, default 1
        Length of one pixel.  x is the column, y is minus the row (the picture's up is +y).

    Raises
    ------
    InvalidInputError
        If the image is not 2-D, is constant, or has no foreground.
    ShapeFileError
        If the image file cannot be read.
    InvalidPolygonError
        If the resampled ring is not simple (``n`` too small for a thin neck).

    Examples
    --------
    >>> yy, xx = np.mgrid[:80, :80]
    >>> disk = (xx - 40) ** 2 + (yy - 40) ** 2 < 30 ** 2
    >>> P = from_image(disk, n=64)
    >>> P.n, round(P.to_shapely().area / (np.pi * 30 ** 2), 2)
    (64, 0.99)
    """
    n = int(n)
    if n < 3:
        raise InvalidInputError(f"n must be an integer >= 3, got {n}")
    arr, label = _image_array(image)
    lo, hi = float(arr.min()), float(arr.max())
    if not hi > lo:
        raise InvalidInputError(f"{label}: the image is constant; no silhouette to trace")
    mask = arr > (0.5 * (lo + hi) if threshold is None else float(threshold))
    if invert is None:
        border = np.concatenate([mask[0], mask[-1], mask[1:-1, 0], mask[1:-1, -1]])
        invert = bool(border.mean() > 0.5)
    if invert:
        mask = ~mask
    if not mask.any():
        raise InvalidInputError(f"{label}: the silhouette is empty (no foreground pixel)")
    padded = np.pad(mask, 1).astype(float)
    contours = _contours(padded)  # (k, 2) arrays of (col, row) in the padded image
    areas = [abs(_area(c)) for c in contours]
    ring = contours[int(np.argmax(areas))]
    ring = ring - 1.0  # undo the padding
    xy = np.stack([ring[:, 0], -ring[:, 1]], axis=1) * float(pixel_size)
    verts = resample_ring(xy, n)
    try:
        return Polygon(verts, name=name or (label if label != "<array>" else "image"),
                       tolerance=tolerance)
    except InvalidPolygonError as err:
        raise InvalidPolygonError(f"{label}: the outline resampled to n={n} is not simple ({err}); "
                                  "try a larger n") from err


def resample_ring(points, n) -> np.ndarray:
    """``n`` points equally spaced in arc length along a closed ring, starting at its first point.

    Examples
    --------
    >>> resample_ring([[0, 0], [2, 0], [2, 2], [0, 2]], 8).tolist()
    [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0], [0.0, 2.0], [0.0, 1.0]]
    """
    p = np.asarray(points, dtype=float)
    if len(p) > 1 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    closed = np.vstack([p, p[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    t = s[-1] * np.arange(int(n)) / int(n)
    return np.stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])], axis=1)


def _image_array(image):
    if isinstance(image, (str, os.PathLike)):
        from PIL import Image, UnidentifiedImageError

        p = Path(os.fspath(image))
        try:
            with Image.open(p) as im:
                arr = np.asarray(im.convert("L"), dtype=float)
        except FileNotFoundError as err:
            raise ShapeFileError(f"image file not found: {str(p)!r}") from err
        except (OSError, UnidentifiedImageError) as err:
            raise ShapeFileError(f"cannot read image {str(p)!r}: {err}") from err
        return arr, p.stem
    arr = np.asarray(image)
    if arr.ndim == 3 and arr.shape[2] in (3, 4):
        arr = arr[..., :3].astype(float).mean(axis=2)
    if arr.ndim != 2 or min(arr.shape) < 2:
        raise InvalidInputError(f"an image must be a 2-D array (or RGB), got shape {arr.shape}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError("the image has non-finite values")
    return arr, "<array>"


def _contours(z) -> list[np.ndarray]:
    """Closed 0.5-level contours of a padded mask as (col, row) arrays."""
    try:
        from skimage import measure
    except ImportError:
        measure = None
    if measure is not None:
        return [c[:, ::-1] for c in measure.find_contours(z, 0.5) if len(c) >= 4]
    import contourpy

    gen = contourpy.contour_generator(z=z, line_type=contourpy.LineType.Separate)
    return [np.asarray(c, dtype=float) for c in gen.lines(0.5) if len(c) >= 4]


def _area(c):
    x, y = c[:, 0], c[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
