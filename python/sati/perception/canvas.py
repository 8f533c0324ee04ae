"""Drawing on an RGB numpy image: lines, filled dots and short labels (a 3x5 pixel font)."""

from __future__ import annotations

import numpy as np

#: 3x5 glyphs, one string of 5 rows of 3 bits per character.
_FONT = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001010010010",
    "8": "111101111101111", "9": "111101111001111", "-": "000000111000000", " ": "000000000000000",
    "o": "000111101101111", "b": "100100111101111", "j": "001000001101111", "t": "010111010010011",
    "a": "000111011101111", "l": "110010010010111", "e": "111101111100111", "c": "000111100100111",
    "m": "000111111101101", "r": "000111100100100", "p": "111101111100100", "d": "001001111101111",
    "n": "000110101101101", "f": "011010111010010", "s": "000111110011111", "i": "010000010010010",
    "w": "000101101111111", "v": "000101101101010", "h": "100100111101101", "u": "000101101101111",
    "g": "111101111001111", "y": "101101111001111", "k": "101110100110101", "x": "000101010101101",
    "z": "000111010100111", "q": "111101111001001", "(": "010100100100010", ")": "010001001001010",
    ",": "000000000010100", ".": "000000000000010", ":": "000010000010000", "%": "101001010100101",
}


class Canvas:
    """An (h, w, 3) uint8 image with clipped drawing primitives."""

    def __init__(self, image: np.ndarray) -> None:
        self.image = np.ascontiguousarray(image, dtype=np.uint8)
        self.height, self.width = self.image.shape[:2]

    def dots(self, uv: np.ndarray, colour: np.ndarray | tuple[int, int, int], radius: int = 0) -> None:
        """Sets the pixels at (n, 2) float (u, v) positions (and a square of radius around)."""
        uv = np.round(np.asarray(uv, dtype=float)).astype(np.int64).reshape(-1, 2)
        col = np.asarray(colour, dtype=np.uint8)
        for du in range(-radius, radius + 1):
            for dv in range(-radius, radius + 1):
                u, v = uv[:, 0] + du, uv[:, 1] + dv
                ok = (u >= 0) & (u < self.width) & (v >= 0) & (v < self.height)
                self.image[v[ok], u[ok]] = col if col.ndim == 1 else col[ok]

    def line(self, a: np.ndarray, b: np.ndarray, colour: tuple[int, int, int], width: int = 1) -> None:
        """A segment from (u, v) a to b, clipped to the image."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            return
        n = int(min(4000, max(2, np.abs(b - a).max() * 1.5)))
        t = np.linspace(0.0, 1.0, n)[:, None]
        self.dots(a + t * (b - a), colour, radius=width // 2)

    def polyline(self, pts: np.ndarray, colour: tuple[int, int, int], width: int = 1, closed: bool = True) -> None:
        """Segments through the (n, 2) points, closing the loop when closed."""
        pts = np.asarray(pts, dtype=float)
        for i in range(len(pts) - (0 if closed else 1)):
            self.line(pts[i], pts[(i + 1) % len(pts)], colour, width)

    def text(self, u: int, v: int, text: str, colour: tuple[int, int, int], scale: int = 2) -> None:
        """Writes text with its top-left corner at (u, v) on a dark backing (unknown characters
        are blanks)."""
        w, h = (4 * len(text) + 1) * scale, 7 * scale
        u0, v0 = max(0, u), max(0, v)
        self.image[v0:min(self.height, v + h), u0:min(self.width, u + w)] //= 3
        for k, ch in enumerate(text.lower()):
            bits = _FONT.get(ch, _FONT[" "])
            for r in range(5):
                for c in range(3):
                    if bits[3 * r + c] == "1":
                        y, x = v + (r + 1) * scale, u + (1 + 4 * k + c) * scale
                        if 0 <= y and y + scale <= self.height and 0 <= x and x + scale <= self.width:
                            self.image[y:y + scale, x:x + scale] = colour
