#!/usr/bin/python3
"""Writes the target textures into textures/: public-domain and CC0 photographs from scikit-image's
data, cropped to the target's aspect ratio (0.6 x 0.43 m), and one seeded procedural texture.

Usage: tools/make_textures.py [OUT_DIR]   (default: textures/ next to this tool's folder)
"""
import os
import sys

import numpy as np
import skimage.data
import skimage.io
import skimage.transform

TARGET_ASPECT = 0.6 / 0.43  # width / height of the planar target


def crop_to_aspect(image):
    """Centre-crops an image to the target's aspect ratio."""
    rows, cols = image.shape[:2]
    if cols / rows > TARGET_ASPECT:
        new_cols = int(round(rows * TARGET_ASPECT))
        start = (cols - new_cols) // 2
        return image[:, start:start + new_cols]
    new_rows = int(round(cols / TARGET_ASPECT))
    start = (rows - new_rows) // 2
    return image[start:start + new_rows, :]


def procedural_texture(seed=2024, width=1200, height=860):
    """Multi-octave value noise plus a few discs: structure at every scale, so gradients exist at every
    resolution the camera sees and at every wavelet level."""
    rng = np.random.default_rng(seed)
    image = np.zeros((height, width))
    for octave in range(1, 9):
        cells = 2 ** octave
        grid = rng.random((int(cells * height / width) + 2, cells + 2))
        # Amplitude falls slowly with frequency, so fine octaves keep visible contrast.
        image += skimage.transform.resize(grid, (height, width), order=3, mode="reflect") / octave ** 0.5
    yy, xx = np.mgrid[0:height, 0:width]
    for _ in range(25):
        cx, cy, radius = rng.random() * width, rng.random() * height, 15 + rng.random() * 60
        image[(xx - cx) ** 2 + (yy - cy) ** 2 < radius ** 2] += rng.choice([-0.6, 0.6])
    image = (image - image.min()) / (image.max() - image.min())
    # Mid-gray exposure with headroom, so that brighter light does not saturate the target.
    gray = (30 + 190 * image).astype(np.uint8)
    return np.stack([gray, gray, gray], axis=-1)


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..",
                                                                 "textures")
    os.makedirs(out_dir, exist_ok=True)
    photos = {"coffee": skimage.data.coffee(), "chelsea": skimage.data.chelsea(),
              "astronaut": skimage.data.astronaut()}
    for name, image in photos.items():
        skimage.io.imsave(os.path.join(out_dir, name + ".png"), crop_to_aspect(image),
                          check_contrast=False)
    skimage.io.imsave(os.path.join(out_dir, "procedural.png"), procedural_texture(),
                      check_contrast=False)


if __name__ == "__main__":
    main()
