"""The vision's cv2 resizes and float grey conversion, computed as this project's x86-64 cv2 computes
them, from arithmetic that gives the same bits on every CPU (docs/cross-architecture.md).

Why: four of the cv2 calls the vision makes are computed by CPU-specific code. On x86-64, Intel IPP
(inside opencv-python) does the float32 bilinear resize and the float32 RGB → grey conversion, and
OpenCV's own SSE2 code the uint8 bilinear resize and the float32 area resize; on aarch64 the
KleidiCV and carotene HALs or compiler-fused multiply-adds do them. Their results differ between the
two CPUs by one level in uint8 or in the last bits of a float, and the MB's kWTA turns such a
difference into another winner. The classes here reproduce the x86-64 results bit for bit (held to
it against cv2 over random and rendered frames of many shapes, and over every RGB triple:
tests/controller/test_portable_cv2.py) from operations that IEEE 754 and integer arithmetic define
exactly: numpy's elementwise integer operations and float32 +, −, ×, and a fused multiply-add built
from float64 (``fma32``). None of them calls a BLAS or a reduction whose order could vary.

What each reproduces (read off OpenCV's resize.cpp and matched to Intel IPP's results):

``LinearU8``   cv2.INTER_LINEAR on uint8 (OpenCV's own; IPP declines it as not bit-exact). Weights in
               11-bit fixed point: α = round(2048·t) of the float32 fraction t of the sample point
               (d + ½)·(n_in / n_out) − ½, clamped to the edge pixel in x (weight 0) and with the rows
               clamped in y (the fraction kept); the horizontal pass S₀α₀ + S₁α₁ exact in int32; the
               vertical pass as the SIMD code rounds it, ((S₀ >> 4)·β₀ >> 16) + ((S₁ >> 4)·β₁ >> 16),
               then (v + 2) >> 2. An exact 2× shrink is cv2's area average, (Σ₄ + 2) >> 2.
``LinearF32``  cv2.INTER_LINEAR on float32 (IPP, replicated borders): the fraction of the sample point
               in float64 rounded to float32, the horizontal pass first, each pass p + (q − p)·t as one
               fused multiply-add. Inputs one pixel wide or high (which IPP declines) take OpenCV's own
               S₀·(1 − t) + S₁·t; an exact 2× shrink is cv2's area average, as for AreaF32.
``AreaF32``    cv2.INTER_AREA on float32 (OpenCV's own; IPP declines it as not bit-exact). Shrinking:
               each output cell's sum of its source pixels times their float32 coverage, column tap by
               tap, then row tap by tap, each product and sum rounded to float32. Integer factors: the
               block's sum four pixels at a time, times 1/k² (2×: the SIMD columns add pairs of pairs).
               Growing (a frame smaller than the grid): OpenCV's bilinear with its area weights.
``GreyF32``    cv2.cvtColor(COLOR_RGB2GRAY) of a uint8 frame widened to float32 (IPP):
               fma(B, 0.114, fma(R, 0.299, G·0.587)) in float32, by table look-up.

An equal-size "resize" is a copy in all of them, as in cv2. Each class is a plan made once for an
input shape (index and weight tables) and applied per frame.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np

F32 = np.float32
F64 = np.float64
COEF_BITS = 11  # OpenCV's INTER_RESIZE_COEF_BITS: bilinear weights in 11-bit fixed point
COEF_ONE = 1 << COEF_BITS


def fma32(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """a·b + c for float32 arrays, rounded once to float32 (a fused multiply-add), on any CPU.

    a·b is exact in float64 (24 + 24 bits). Their sum is rounded to float64 "to odd" (rounded to
    nearest, then, when that was inexact and gave an even last bit, moved one step towards the
    exact sum, whose error TwoSum gives exactly); a float64 rounded to odd then rounds to float32
    as the exact sum would, because float64 has more than 24 + 1 bits (Boldo and Melquiond,
    "Emulation of FMA and correctly rounded sums: proved algorithms using rounding to odd", 2008)."""
    prod = a.astype(F64) * b
    s = prod + c
    back = s - prod
    err = (prod - (s - back)) + (c - back)  # s + err is the exact sum (TwoSum)
    bits = s.view(np.int64)
    even_and_inexact = ((bits & 1) == 0) & (err != 0)
    bits += even_and_inexact * (np.sign(err) * np.sign(s)).astype(np.int64)  # one step towards it
    return s.astype(F32)


def _opencv_fraction(n_in: int, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's bilinear sample points: fx = (float)((d + ½)·scale − ½), scale = 1 / (n_out / n_in);
    returns floor(fx) and the float32 fraction fx − floor(fx)."""
    scale = 1.0 / (n_out / n_in)
    f = ((np.arange(n_out) + 0.5) * scale - 0.5).astype(F32)
    first = np.floor(f).astype(np.int64)
    return first, (f - first.astype(F32)).astype(F32)


def _ipp_fraction(n_in: int, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """IPP's bilinear sample points: the fraction of (d + ½)·(n_in / n_out) − ½ in float64, then float32."""
    f = (np.arange(n_out) + 0.5) * (n_in / n_out) - 0.5
    first = np.floor(f).astype(np.int64)
    return first, (f - first).astype(F32)


def _opencv_area_fraction(n_in: int, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's bilinear weights for INTER_AREA when growing: sx = floor(d·scale),
    fx = (float)((d + 1) − (sx + 1)·(n_out / n_in)), 0 if ≤ 0 else its fraction."""
    scale = 1.0 / (n_out / n_in)
    first = np.floor(np.arange(n_out) * scale).astype(np.int64)
    f = ((np.arange(n_out) + 1) - (first + 1) * (n_out / n_in)).astype(F32)
    f = np.where(f <= 0, F32(0), f - np.floor(f)).astype(F32)
    return first, f


def _clamp_x(first: np.ndarray, frac: np.ndarray, n_in: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """OpenCV's horizontal edge rule: a sample left of pixel 0 or right of the last is that pixel
    (weight 0 on its neighbour). Returns the two source columns and the fraction."""
    frac = frac.copy()
    first = first.copy()
    left = first < 0
    frac[left], first[left] = 0, 0
    right = first >= n_in - 1
    frac[right], first[right] = 0, n_in - 1
    return first, np.minimum(first + 1, n_in - 1), frac


class _BilinearTaps(NamedTuple):
    """Float32 bilinear taps: across = S[:, x0]·a0 + S[:, x1]·a1, then out = across[y0]·b0 + across[y1]·b1,
    each product and sum rounded to float32 (OpenCV's own float code)."""

    x0: np.ndarray
    x1: np.ndarray
    a0: np.ndarray
    a1: np.ndarray
    y0: np.ndarray
    y1: np.ndarray
    b0: np.ndarray
    b1: np.ndarray

    def apply(self, image: np.ndarray) -> np.ndarray:
        across = image[:, self.x0] * self.a0 + image[:, self.x1] * self.a1
        return across[self.y0] * self.b0 + across[self.y1] * self.b1


def _bilinear_taps(shape: tuple[int, int], size: tuple[int, int],
                   fraction: Callable[[int, int], tuple[np.ndarray, np.ndarray]]) -> _BilinearTaps:
    """The taps of a float32 bilinear resize of ``shape`` to ``size`` with the sample points of
    ``fraction`` (`_opencv_fraction`, `_opencv_area_fraction`): columns by OpenCV's edge rule
    (`_clamp_x`), rows clamped with their fraction kept."""
    h, w = shape
    out_h, out_w = size
    first, frac = fraction(w, out_w)
    x0, x1, fx = _clamp_x(first, frac, w)
    first, fy = fraction(h, out_h)
    return _BilinearTaps(x0, x1, F32(1) - fx, fx, np.clip(first, 0, h - 1), np.clip(first + 1, 0, h - 1),
                         (F32(1) - fy)[:, None], fy[:, None])


def _halving(h: int, w: int, size: tuple[int, int]) -> bool:
    """cv2 computes an exact 2× shrink in both directions with INTER_LINEAR as INTER_AREA."""
    return h == 2 * size[0] and w == 2 * size[1]


def _area_sum_pairs_columns(out_w: int) -> int:
    """OpenCV's 2× float area SIMD loop covers the columns of whole 4-lane (SSE) vectors."""
    return out_w // 4 * 4


def _area_fast_f32(img: np.ndarray, k_y: int, k_x: int) -> np.ndarray:
    """cv2.INTER_AREA for integer factors on float32: each block's pixels in row-major order, summed
    four at a time (sum += ((a + b) + c) + d), then the rest one by one, times (float)1/(k_y·k_x);
    with k = 2 the SIMD columns add (p + q) + (r + s)."""
    h, w = img.shape
    out_h, out_w = h // k_y, w // k_x
    pixels = [img[i::k_y, j::k_x][:out_h, :out_w] for i in range(k_y) for j in range(k_x)]
    total = np.zeros((out_h, out_w), F32)
    i = 0
    while i <= len(pixels) - 4:
        total = total + (((pixels[i] + pixels[i + 1]) + pixels[i + 2]) + pixels[i + 3])
        i += 4
    for p in pixels[i:]:
        total = total + p
    out = total * F32(1.0 / (k_y * k_x))
    if k_y == 2 and k_x == 2:
        n = _area_sum_pairs_columns(out_w)
        p, q, r, s = (a[:, :n] for a in pixels)
        out[:, :n] = ((p + q) + (r + s)) * F32(0.25)
    return out


class LinearU8:
    """cv2.resize(..., INTER_LINEAR) of a uint8 (h, w) image to ``size`` = (rows, columns), from its
    ``source_rows`` only (the rows the bilinear weights read; every row when halving or copying)."""

    def __init__(self, shape: tuple[int, int], size: tuple[int, int]) -> None:
        h, w = shape
        out_h, out_w = size
        self.size = (out_h, out_w)
        self._mode = "copy" if (h, w) == (out_h, out_w) else "halve" if _halving(h, w, size) else "bilinear"
        if self._mode != "bilinear":
            self.source_rows = np.arange(h)
            return
        first, frac = _opencv_fraction(w, out_w)
        self._x0, self._x1, fx = _clamp_x(first, frac, w)
        self._a0 = np.rint((F32(1) - fx) * F32(COEF_ONE)).astype(np.int32)
        self._a1 = np.rint(fx * F32(COEF_ONE)).astype(np.int32)
        first, fy = _opencv_fraction(h, out_h)  # rows: clamped, the fraction kept
        y0, y1 = np.clip(first, 0, h - 1), np.clip(first + 1, 0, h - 1)
        self.source_rows = np.unique(np.concatenate([y0, y1]))
        self._y0 = np.searchsorted(self.source_rows, y0)
        self._y1 = np.searchsorted(self.source_rows, y1)
        self._b0 = np.rint((F32(1) - fy) * F32(COEF_ONE)).astype(np.int32)[:, None]
        self._b1 = np.rint(fy * F32(COEF_ONE)).astype(np.int32)[:, None]

    def __call__(self, rows: np.ndarray) -> np.ndarray:
        """rows: (len(source_rows), w) uint8, the input's source rows in order → (rows, columns) uint8."""
        if self._mode == "copy":
            return rows.copy()
        s = rows.astype(np.int32)
        if self._mode == "halve":
            total = s[0::2, 0::2] + s[0::2, 1::2] + s[1::2, 0::2] + s[1::2, 1::2]
            return ((total + 2) >> 2).astype(np.uint8)
        across = s[:, self._x0] * self._a0 + s[:, self._x1] * self._a1  # exact: at most 255·2048
        # the SIMD rounding: both terms to 16 bits (>> 4), the high half of each product, then >> 2
        v = (((across[self._y0] >> 4) * self._b0) >> 16) + (((across[self._y1] >> 4) * self._b1) >> 16)
        return np.clip((v + 2) >> 2, 0, 255).astype(np.uint8)


class LinearF32:
    """cv2.resize(..., INTER_LINEAR) of a float32 (h, w) image to ``size`` = (rows, columns)."""

    def __init__(self, shape: tuple[int, int], size: tuple[int, int]) -> None:
        h, w = shape
        self.size = out_h, out_w = size
        if (h, w) == size:
            self._mode = "copy"
        elif _halving(h, w, size):
            self._mode = "halve"
        elif h == 1 or w == 1:  # IPP declines: OpenCV's own code
            self._mode = "opencv"
            self._taps = _bilinear_taps(shape, size, _opencv_fraction)
        else:  # IPP, replicated borders
            self._mode = "ipp"
            first, self._tx = _ipp_fraction(w, out_w)
            self._x0, self._x1 = np.clip(first, 0, w - 1), np.clip(first + 1, 0, w - 1)
            first, ty = _ipp_fraction(h, out_h)
            y0, y1 = np.clip(first, 0, h - 1), np.clip(first + 1, 0, h - 1)
            self._rows = np.unique(np.concatenate([y0, y1]))  # the rows the vertical pass reads
            self._y0 = np.searchsorted(self._rows, y0)
            self._y1 = np.searchsorted(self._rows, y1)
            self._ty = np.broadcast_to(ty[:, None], (out_h, out_w))
            self._tx_rows = np.broadcast_to(self._tx[None, :], (self._rows.size, out_w))

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """image: (h, w) float32 → (rows, columns) float32."""
        if self._mode == "copy":
            return image.copy()
        if self._mode == "halve":
            return _area_fast_f32(image, 2, 2)
        if self._mode == "opencv":
            return self._taps.apply(image)
        read = image[self._rows]
        p, q = read[:, self._x0], read[:, self._x1]
        across = fma32(q - p, self._tx_rows, p)
        p, q = across[self._y0], across[self._y1]
        return fma32(q - p, self._ty, p)


def _area_taps(n_in: int, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's area table (computeResizeAreaTab) as (n_out, taps) source indices and float32 weights,
    each output's taps in OpenCV's order; unused taps point at pixel 0 with weight 0."""
    scale = 1.0 / (n_out / n_in)
    cells: list[list[tuple[int, float]]] = []
    for d in range(n_out):
        start = d * scale
        end = start + scale
        width = min(scale, n_in - start)
        first, last = math.ceil(start), math.floor(end)
        last = min(last, n_in - 1)
        first = min(first, last)
        taps = []
        if first - start > 1e-3:
            taps.append((first - 1, (first - start) / width))
        taps += [(s, 1.0 / width) for s in range(first, last)]
        if end - last > 1e-3:
            taps.append((last, min(min(end - last, 1.0), width) / width))
        cells.append(taps)
    n_taps = max(len(c) for c in cells)
    index = np.zeros((n_out, n_taps), np.int64)
    weight = np.zeros((n_out, n_taps), F32)
    for d, taps in enumerate(cells):
        for j, (s, a) in enumerate(taps):
            index[d, j], weight[d, j] = s, F32(a)
    return index, weight


class AreaF32:
    """cv2.resize(..., INTER_AREA) of a float32 (h, w) image to ``size`` = (rows, columns)."""

    def __init__(self, shape: tuple[int, int], size: tuple[int, int]) -> None:
        h, w = shape
        self.size = out_h, out_w = size
        scale_y, scale_x = 1.0 / (out_h / h), 1.0 / (out_w / w)
        if (h, w) == size:
            self._mode = "copy"
        elif scale_x >= 1 and scale_y >= 1 and scale_x == round(scale_x) and scale_y == round(scale_y):
            self._mode, self._k = "fast", (round(scale_y), round(scale_x))
        elif scale_x >= 1 and scale_y >= 1:
            self._mode = "area"
            self._x_index, self._x_weight = _area_taps(w, out_w)
            self._y_index, self._y_weight = _area_taps(h, out_h)
            self._x_flat = self._x_index.reshape(-1)
            self._x_shape = (h, out_w, self._x_index.shape[1])
            self._y_w = self._y_weight[:, :, None]
        else:  # growing in some direction: OpenCV's bilinear with area weights
            self._mode = "bilinear"
            self._taps = _bilinear_taps(shape, size, _opencv_area_fraction)

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """image: (h, w) float32 → (rows, columns) float32."""
        if self._mode == "copy":
            return image.copy()
        if self._mode == "fast":
            return _area_fast_f32(image, *self._k)
        if self._mode == "bilinear":
            return self._taps.apply(image)
        # horizontal: buf[d] = 0 + S·α (first tap) + S·α (next) + ..., each step rounded
        products = np.take(image, self._x_flat, axis=1).reshape(self._x_shape) * self._x_weight
        across = np.zeros(products.shape[:2], F32)
        for j in range(products.shape[2]):
            across += products[:, :, j]
        # vertical: sum[d] = β·buf (first tap), then += β·buf
        products = across[self._y_index] * self._y_w
        out = products[:, 0].copy()
        for j in range(1, products.shape[1]):
            out += products[:, j]
        return out


_GREY_R, _GREY_G, _GREY_B = F32(0.299), F32(0.587), F32(0.114)


class GreyF32:
    """cv2.cvtColor(rgb.astype(float32), COLOR_RGB2GRAY) of a uint8 RGB frame.

    The inner product R·0.299 + G·0.587 (rounded) has at most 8 + 25 significant bits and so is
    exact in float64 before its one rounding to float32; the outer fma with B·0.114 likewise
    (8 + 27 bits): both are table look-ups of exact values, rounded where IPP rounds."""

    def __init__(self) -> None:
        levels = np.arange(256)
        g = (levels.astype(F32) * _GREY_G).astype(F64)  # G·0.587, rounded to float32
        r = levels.astype(F64) * F64(_GREY_R)
        self._rg = (r[:, None] + g[None, :]).astype(F32).astype(F64).reshape(-1)  # fma(R, 0.299, G·0.587)
        self._b = levels.astype(F64) * F64(_GREY_B)

    def new(self, rgb: np.ndarray) -> np.ndarray:
        """rgb: (h, w, 3) uint8 → grey levels 0..255, a new float32 (h, w) array."""
        return self(rgb, np.empty(rgb.shape[:2], F32))

    def __call__(self, rgb: np.ndarray, out: np.ndarray) -> np.ndarray:
        """rgb: (h, w, 3) uint8 → grey levels 0..255 in float32 ``out`` (h, w), returned."""
        rg = rgb[:, :, 0].astype(np.intp) << 8
        rg |= rgb[:, :, 1]
        grey = np.take(self._rg, rg)
        grey += np.take(self._b, rgb[:, :, 2])
        np.copyto(out, grey, casting="same_kind")
        return out
