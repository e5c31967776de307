"""The colour panel's opponent (issue 31): what a plotter artist does by hand
today to plot a photo in four pens. The photo is split into cyan, magenta,
yellow and black channels (the textbook separation with full black
replacement: K = 1 - max(R, G, B), C = (1 - R - K) / (1 - K) and so on, as
image editors' "decompose to CMYK" does), each channel is hatched with the
`hatched` package (0.2.0) at its own screen angle (C 15, M 75, Y 0, K 45
degrees, the printers' angles), and the four hatchings are laid in their
pens' colours, multiplying where they cross (translucent inks, as
scribgen's SVG layers are laid).

Run from the repository's root with the Python of
examples/panel/tone/hatched_opponent.md (hatched 0.2.0, numpy < 2):

    python examples/panel/colour/hatched_channels.py OUT NAME [NAME ...]

Writes OUT/NAME-hatched.png: long side 1024 px on a 256 mm page (4 px a
mm), cyan, magenta and yellow pens 0.5 mm wide and black 0.3 mm, as
examples/presets/cmyk.toml's.
"""
import io
import sys
from pathlib import Path

import cairosvg
import cv2
import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tone"))
import hatched_opponent as h  # noqa: E402  (its robust MultiLineString patch too)
from hatched.hatched import _build_hatch, _load_image  # noqa: E402

OUT = Path(sys.argv[1])
LONG_PX = 1024                       # 256 mm at 4 px a mm
PITCH_PX = 0.6 * 4                   # densest pitch 0.6 mm, as hatched_opponent's
LEVELS = (60, 130, 200)              # three densities: a channel's 0.2, 0.5, 0.75 of ink
PENS = [  # channel, angle, pen colour (linear-light multiply on render), width mm
    ("c", 15, (0, 255, 255), 0.5),
    ("m", 75, (255, 0, 255), 0.5),
    ("y", 0, (255, 255, 0), 0.5),
    ("k", 45, (0, 0, 0), 0.3),
]


def channels(rgb: np.ndarray) -> dict:
    """The textbook CMYK of an sRGB image (0..1 each), full black replacement."""
    k = 1.0 - rgb.max(axis=2)
    rest = np.maximum(1.0 - k, 1e-6)
    return {
        "c": (1.0 - rgb[..., 0] - k) / rest,
        "m": (1.0 - rgb[..., 1] - k) / rest,
        "y": (1.0 - rgb[..., 2] - k) / rest,
        "k": k,
    }


def hatch_mask(amount: np.ndarray, angle: float, pen_mm: float, blur: int) -> np.ndarray:
    """Where the hatching of `amount` (0..1 ink, at LONG_PX) lays its pen: 0..1."""
    tmp = OUT / "channel.png"
    Image.fromarray((255 * (1.0 - np.clip(amount, 0, 1))).astype(np.uint8)).save(tmp)
    img = _load_image(file_path=str(tmp), blur_radius=blur, image_scale=1.0,
                      interpolation=cv2.INTER_LINEAR, h_mirror=False, invert=False)
    rows, cols = img.shape
    mls, *_ = _build_hatch(img, hatch_pitch=PITCH_PX, levels=LEVELS, invert=False,
                           circular=False, hatch_angle=angle)
    lines = list(h.iter_lines(mls))
    svg = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{cols}" height="{rows}" '
           f'viewBox="0.5 0.5 {cols} {rows}"><rect x="0" y="0" width="{cols + 1}" '
           f'height="{rows + 1}" fill="white"/><path d="{h.path_d(lines)}" fill="none" '
           f'stroke="black" stroke-width="{pen_mm * 4}" stroke-linecap="round"/></svg>')
    png = cairosvg.svg2png(bytestring=svg.encode(), output_width=cols, output_height=rows)
    grey = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=np.float64) / 255.0
    return 1.0 - grey


def to_linear(v):
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def to_encoded(v):
    v = np.clip(v, 0, 1)
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1 / 2.4) - 0.055)


def make(name: str):
    photo = Image.open(h.find_photo(name)).convert("RGB")
    scale = LONG_PX / max(photo.size)
    photo = photo.resize((round(photo.width * scale), round(photo.height * scale)), Image.LANCZOS)
    rgb = np.asarray(photo, dtype=np.float64) / 255.0
    blur = h.SETTINGS.get(name, {"blur": 8})["blur"]
    light = np.ones(rgb.shape)
    for channel, amount in channels(rgb).items():
        _, angle, colour, pen_mm = next(p for p in PENS if p[0] == channel)
        mask = hatch_mask(amount, angle, pen_mm, blur)[: rgb.shape[0], : rgb.shape[1]]
        ink = to_linear(np.array(colour, dtype=np.float64) / 255.0)
        light *= 1.0 - mask[..., None] * (1.0 - ink)
    Image.fromarray((255 * to_encoded(light)).round().astype(np.uint8)).save(OUT / f"{name}-hatched.png")


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    for name in sys.argv[2:]:
        make(name)
        print(name, "done", flush=True)
