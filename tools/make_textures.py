#!/usr/bin/python3
"""Writes the target textures into textures/: public-domain and CC0 photographs from scikit-image's
data, cropped to the target's aspect ratio (0.6 x 0.43 m), and seeded procedural textures (multi-scale
noise, a printed text page, sparse marks on a uniform field). textures/README.md lists each one's
source and licence.

Usage: tools/make_textures.py [OUT_DIR]   (default: textures/ next to this tool's folder)
"""
import os
import sys

import numpy as np
import skimage.data
import skimage.filters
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


def gray_to_rgb(gray):
    gray = np.clip(np.round(gray), 0, 255).astype(np.uint8)
    return np.stack([gray, gray, gray], axis=-1)


def shrink(image, max_cols=600):
    """Area-resamples an image whose width exceeds max_cols (pvsim resamples to the target texture's
    480 x 344 texels anyway; the committed files stay small)."""
    rows, cols = image.shape[:2]
    if cols <= max_cols:
        return image
    size = (int(round(rows * max_cols / cols)), max_cols)
    resized = skimage.transform.resize(image, size, order=1, anti_aliasing=True, preserve_range=True)
    return np.round(resized).astype(np.uint8)


def text_page(seed=7, width=600, height=430):
    """A printed page: lines of seeded pseudo-words in black on white, a title, margins. Strong edges,
    a repeated line structure and large white regions between the lines and in the margins."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rng = np.random.default_rng(seed)
    figure = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    figure.patch.set_facecolor("white")
    letters = np.array(list("abcdefghijklmnopqrstuvwxyz"))

    def words(count):
        return " ".join("".join(rng.choice(letters, size=rng.integers(2, 9))) for _ in range(count))
    figure.text(0.08, 0.90, words(3).title(), fontsize=20, family="DejaVu Serif", weight="bold")
    y = 0.80
    while y > 0.06:
        line = words(int(rng.integers(7, 10)))
        if rng.random() < 0.12:
            line = line[:int(len(line) * rng.uniform(0.3, 0.7))]  # a paragraph's last line
        figure.text(0.08, y, line, fontsize=11, family="DejaVu Serif")
        y -= 0.058
    figure.canvas.draw()
    rgba = np.asarray(figure.canvas.buffer_rgba())
    plt.close(figure)
    return gray_to_rgb(rgba[..., :3].mean(axis=-1))


def sparse_marks(seed=11, width=600, height=430):
    """A uniform mid-gray field with a few small dark and bright marks: large regions without any
    gradient, the detail sparse (a label on a wall, a marker on a plain panel)."""
    rng = np.random.default_rng(seed)
    image = np.full((height, width), 128.0)
    yy, xx = np.mgrid[0:height, 0:width]
    for _ in range(14):
        cx, cy, radius = rng.random() * width, rng.random() * height, 4 + rng.random() * 12
        image[(xx - cx) ** 2 + (yy - cy) ** 2 < radius ** 2] = rng.choice([40.0, 215.0])
    for _ in range(4):  # a few thin strokes
        x0, y0 = rng.random() * width, rng.random() * height
        angle, length = rng.random() * np.pi, 40 + rng.random() * 80
        for step in np.linspace(0, length, int(length) * 2):
            x, y = int(x0 + step * np.cos(angle)), int(y0 + step * np.sin(angle))
            if 0 <= x < width - 2 and 0 <= y < height - 2:
                image[y:y + 3, x:x + 3] = 60.0
    return gray_to_rgb(skimage.filters.gaussian(image, sigma=0.8, preserve_range=True))


def low_contrast(image, low=105, high=150):
    """A gray image's levels compressed into [low, high] (a hazy, dim or flat-lit scene)."""
    gray = image.astype(float)
    gray = (gray - gray.min()) / (gray.max() - gray.min())
    return gray_to_rgb(low + (high - low) * gray)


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
    # The texture benchmark's further images (tools/run_texture_benchmark.sh).
    benchmark = {"camera": skimage.data.camera(), "brick": skimage.data.brick(),
                 "gravel": skimage.data.gravel(), "coins": skimage.data.coins(),
                 "rocket": skimage.data.rocket(),
                 "grass-low-contrast": low_contrast(skimage.data.grass())}
    for name, image in benchmark.items():
        skimage.io.imsave(os.path.join(out_dir, name + ".png"), shrink(crop_to_aspect(image)),
                          check_contrast=False)
    skimage.io.imsave(os.path.join(out_dir, "text-page.png"), text_page(), check_contrast=False)
    skimage.io.imsave(os.path.join(out_dir, "sparse.png"), sparse_marks(), check_contrast=False)


if __name__ == "__main__":
    main()
