"""Procedural, seeded, tileable RGB textures (uint8, (S, S, 3)) and user image textures.

All procedural textures are periodic (they tile seamlessly under GL_REPEAT) because they are
built from FFT-filtered white noise and periodic patterns. Fractal (1/f^beta) noise gives
contrast at every scale, so that surfaces keep photometric texture from near to far once the
renderer's mipmaps average away the finest octaves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

Color = tuple[float, float, float]


def fractal_noise(size: int, seed: int, beta: float = 1.0, min_cycles: float = 1.0) -> np.ndarray:
    """Periodic noise with power spectrum ~ 1/f^(2 beta), (size, size) float64, zero mean, unit std.

    ``beta`` small -> grainy (high frequencies dominate), large -> smooth blobs;
    frequencies below ``min_cycles`` cycles per texture are removed.
    """
    rng = np.random.default_rng(seed)
    spectrum = np.fft.fft2(rng.standard_normal((size, size)))
    f = np.fft.fftfreq(size) * size
    radius = np.hypot(f[:, None], f[None, :])
    gain = np.where(radius >= min_cycles, np.maximum(radius, 1.0) ** -beta, 0.0)
    x = np.real(np.fft.ifft2(spectrum * gain))
    return (x - x.mean()) / (x.std() + 1e-12)


def colorize(noise: np.ndarray, dark: Color, light: Color, contrast: float = 0.2) -> np.ndarray:
    """Map zero-mean noise to colours between ``dark`` and ``light``; returns float (S, S, 3) in [0, 1]."""
    t = np.clip(0.5 + contrast * noise, 0.0, 1.0)[..., None]
    return np.asarray(dark) * (1 - t) + np.asarray(light) * t


def to_uint8(image: np.ndarray) -> np.ndarray:
    """float [0, 1] (S, S, 3) -> uint8, rounded."""
    return np.round(np.clip(image, 0.0, 1.0) * 255.0).astype(np.uint8)


def noise_texture(size: int, seed: int, dark: Color = (0.2, 0.2, 0.2),
                  light: Color = (0.85, 0.85, 0.85), beta: float = 1.0) -> np.ndarray:
    """Two-colour fractal noise."""
    return to_uint8(colorize(fractal_noise(size, seed, beta), dark, light, 0.22))


def asphalt(size: int, seed: int) -> np.ndarray:
    """Grey grainy road surface with darker patches and light aggregate speckles."""
    rng = np.random.default_rng(seed)
    grain = fractal_noise(size, seed, beta=0.55)
    patches = fractal_noise(size, seed + 1, beta=1.6)
    img = colorize(grain + 0.8 * patches, (0.12, 0.12, 0.13), (0.55, 0.55, 0.56), 0.17)
    speck = rng.random((size, size)) < 0.01
    img[speck] = np.clip(img[speck] + 0.3, 0, 1)
    return to_uint8(img)


def checker(size: int, seed: int, squares: int = 8, dark: Color = (0.1, 0.1, 0.1),
            light: Color = (0.9, 0.9, 0.9)) -> np.ndarray:
    """Checkerboard (``squares`` per side, must divide the period evenly) with light noise."""
    if squares % 2:
        raise ValueError("checker needs an even number of squares to tile")
    idx = (np.arange(size) * squares // size)
    board = ((idx[:, None] + idx[None, :]) % 2).astype(np.float64)[..., None]
    img = np.asarray(dark) * (1 - board) + np.asarray(light) * board
    img += 0.06 * fractal_noise(size, seed, beta=0.8)[..., None]
    return to_uint8(img)


def bricks(size: int, seed: int, rows: int = 8, cols: int = 4,
           base: Color = (0.55, 0.22, 0.15), mortar: Color = (0.75, 0.72, 0.66)) -> np.ndarray:
    """Running-bond brick wall: per-brick colour jitter, mortar joints, fine noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size] / size
    row = np.floor(y * rows).astype(int)
    xs = x * cols + 0.5 * (row % 2)
    col = np.floor(xs).astype(int) % cols
    jitter = rng.normal(0.0, 0.08, (rows, cols, 3))
    img = np.clip(np.asarray(base) + jitter[row, col], 0, 1)
    img = img + 0.07 * fractal_noise(size, seed, beta=0.7)[..., None]
    fy, fx = (y * rows) % 1.0, xs % 1.0
    joint = (fy < 0.08) | (fx < 0.04)
    img[joint] = np.asarray(mortar) + 0.05 * rng.standard_normal((joint.sum(), 1))
    return to_uint8(img)


def foliage(size: int, seed: int) -> np.ndarray:
    """Dense leaves: high-frequency light/dark green blobs with dark gaps."""
    leaves = fractal_noise(size, seed, beta=0.45)
    light = fractal_noise(size, seed + 1, beta=1.5)
    img = colorize(leaves, (0.05, 0.18, 0.04), (0.35, 0.62, 0.2), 0.25)
    img *= np.clip(0.85 + 0.15 * light, 0.5, 1.2)[..., None]
    img[leaves < -0.9] *= 0.35
    return to_uint8(img)


def facade(size: int, seed: int, floors: int = 2, windows: int = 2,
           wall: Color = (0.78, 0.72, 0.6)) -> np.ndarray:
    """Plaster wall with a grid of dark framed windows (``floors`` x ``windows`` per tile)."""
    rng = np.random.default_rng(seed)
    img = colorize(fractal_noise(size, seed, beta=0.9), np.asarray(wall) * 0.7, wall, 0.25)
    y, x = np.mgrid[0:size, 0:size] / size
    fy, fx = (y * floors) % 1.0, (x * windows) % 1.0
    frame = (fy > 0.25) & (fy < 0.8) & (fx > 0.2) & (fx < 0.8)
    glass = (fy > 0.29) & (fy < 0.76) & (fx > 0.24) & (fx < 0.76)
    img[frame] = (0.92, 0.92, 0.9)
    glass_col = colorize(fractal_noise(size, seed + 7, beta=1.2), (0.05, 0.07, 0.1), (0.3, 0.35, 0.45), 0.3)
    img[glass] = glass_col[glass]
    mullion = glass & (np.abs(fx - 0.5) < 0.015)
    img[mullion] = (0.9, 0.9, 0.88)
    img += rng.normal(0.0, 0.01, img.shape)
    return to_uint8(img)


def planks(size: int, seed: int, boards: int = 6, base: Color = (0.55, 0.38, 0.22)) -> np.ndarray:
    """Wooden floor boards: per-board tone, grain along x, dark seams."""
    rng = np.random.default_rng(seed)
    y, _ = np.mgrid[0:size, 0:size] / size
    board = np.floor(y * boards).astype(int)
    grain = fractal_noise(size, seed, beta=0.8)
    img = colorize(grain, np.asarray(base) * 0.6, np.asarray(base) * 1.25, 0.25)
    img *= (1.0 + rng.normal(0, 0.1, boards))[board][..., None]
    img[(y * boards) % 1.0 < 0.04] *= 0.4
    return to_uint8(img)


def image_texture(path: str | Path, size: int | None = None) -> np.ndarray:
    """Load a user image file as an RGB uint8 texture, optionally resized to (size, size)."""
    import cv2

    path = Path(path)
    try:  # read by Python, decoded by OpenCV: cv2.imread crashed on a path that is not UTF-8
        data = np.fromfile(path, dtype=np.uint8)
    except OSError:
        data = np.zeros(0, np.uint8)
    try:
        bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    except cv2.error as e:  # e.g. a header claiming more than OpenCV's pixel limit
        raise ValueError(f"texture image {path} cannot be decoded: {str(e).strip().splitlines()[-1]}") from None
    if bgr is None:
        raise FileNotFoundError(f"texture image {path} is missing or not a readable image")
    if size is not None:
        bgr = cv2.resize(bgr, (size, size), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(bgr[..., ::-1])
