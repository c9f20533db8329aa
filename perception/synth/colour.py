"""Colour, the RGB half of the RGB-D camera: the albedo of furniture and rooms, and the registered colour
image (each surface's albedo lit by ambient light and a light at the camera, an exposure per frame and
Gaussian noise)."""

from __future__ import annotations

import colorsys
from collections.abc import Sequence

import numpy as np

# Albedo families, as HSV ranges (hue in degrees, saturation, value).  The paper names two categories by
# their material: a white chair and a white table are white (a little warm or cold, never saturated), a
# wooden chair is wood (light beech to dark walnut); the paper's stool is "a wooden beech stool", so most
# stools are wood too.  Armchairs, office chairs and bins come in any colour: colour alone never tells
# them apart, nor a wooden chair from a stool, nor a white chair from a white table.
WHITE = ((0.0, 360.0), (0.0, 0.08), (0.82, 1.0))
WOOD = ((18.0, 42.0), (0.3, 0.75), (0.25, 0.8))
ANY = ((0.0, 360.0), (0.0, 0.85), (0.08, 0.95))
COLOUR_FAMILIES: dict[str, tuple[tuple[tuple[float, float], ...], ...]] = {
    "white-chair": (WHITE,),
    "white-table": (WHITE,),
    "wooden-chair": (WOOD,),
    "stool": (WOOD, WOOD, ANY),  # two in three wood
    "armChair": (ANY,),
    "officeChair": (ANY,),
    "rubbishBin": (ANY,),
    # The furniture of ordinary rooms: upholstery in any colour, wood, white lacquer.
    "sofa": (ANY,),
    "diningChair": (WOOD, WOOD, WHITE, ANY),
    "diningTable": (WOOD, WOOD, WHITE, ANY),
    "coffeeTable": (WOOD, WHITE, ANY),
    "desk": (WOOD, WHITE, ANY),
    "cabinet": (WOOD, WHITE, ANY),
    "bed": (ANY, WOOD, WHITE),
}
AMBIENT = 0.35  # share of the light that does not depend on the surface's incidence
COLOUR_NOISE = 0.02  # standard deviation of the colour camera's noise, in [0, 1] units


def _hsv_to_rgb(hue_deg: float, saturation: float, value: float) -> np.ndarray:
    return np.array(colorsys.hsv_to_rgb((hue_deg % 360.0) / 360.0, saturation, value))


def object_colour(category: str, seed: int, given: Sequence[float] | None = None) -> np.ndarray:
    """(1, 3) albedo in [0, 1] of one piece of furniture: ``given`` (a layout's ``"colour": [r, g, b]``,
    0-255) or drawn from its category's families with the instance's seed (the same instance always has
    the same colour)."""
    if given is not None:
        try:
            rgb = np.asarray(given, dtype=float)
        except (TypeError, ValueError):
            rgb = np.full(0, np.nan)
        if rgb.shape != (3,) or not np.isfinite(rgb).all() or (rgb < 0).any() or (rgb > 255).any():
            raise ValueError(f"an object's colour is [r, g, b] with values 0-255, got {given!r}")
        return (rgb / 255.0)[None, :]
    rng = np.random.default_rng([int(seed), 0xC0102])
    families = COLOUR_FAMILIES[category]
    hue, saturation, value = families[int(rng.integers(len(families)))]
    return _hsv_to_rgb(rng.uniform(*hue), rng.uniform(*saturation), rng.uniform(*value))[None, :]


def room_colours(n_walls: int, seed: int) -> np.ndarray:
    """(1 + n_walls, 3): a floor (greys, wood, tiles) and walls (light, barely saturated) per frame."""
    rng = np.random.default_rng([int(seed), 0x500F])
    floor = _hsv_to_rgb(rng.uniform(0.0, 360.0), rng.uniform(0.0, 0.4), rng.uniform(0.2, 0.8))
    wall = _hsv_to_rgb(rng.uniform(0.0, 360.0), rng.uniform(0.0, 0.15), rng.uniform(0.7, 0.95))
    return np.vstack([floor, *([wall] * n_walls)])


def shaded(albedo: np.ndarray, mesh_index: np.ndarray, cos_incidence: np.ndarray, rng: np.random.Generator,
            noise: bool) -> np.ndarray:
    """(N, 3) uint8: each pixel's albedo lit by ambient light and a light at the camera (Lambert), with an
    exposure per frame and, with ``noise``, Gaussian sensor noise."""
    hit = mesh_index >= 0
    light = AMBIENT + (1.0 - AMBIENT) * np.clip(cos_incidence, 0.0, 1.0)
    exposure = rng.uniform(0.85, 1.15) if noise else 1.0
    colours = np.zeros((len(mesh_index), 3))
    colours[hit] = albedo[mesh_index[hit]] * (light[hit] * exposure)[:, None]
    if noise:
        colours[hit] += rng.normal(0.0, COLOUR_NOISE, size=(int(hit.sum()), 3))
    return np.round(np.clip(colours, 0.0, 1.0) * 255.0).astype(np.uint8)
