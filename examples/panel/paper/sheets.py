"""Blind A/B sheets of `--style paper` against the authors' published
ScribGA frames (issue 33; QUALITY.md, round 28): photo | A | B, one folder
per judge, each judge with their own random order of sheets and their own
random side for the published frame, the key kept apart.

    python3 sheets.py DRAWINGS FRAMES OUT ROUND_SEED JUDGES VARIANT [VARIANT ...]

DRAWINGS holds SUBJECT-VARIANT-GEN.png (the CLI's PNGs at --png-size 1024,
from calibrate.py); FRAMES is the calibration set (SUBJECT/input.png and
SUBJECT/GA-GEN.png, never copied into the repository). Writes
OUT/judgeJ/sheet-NN.png and OUT/keyJ.json. Needs Pillow.
"""
import json
import os
import random
import sys

from PIL import Image, ImageDraw

SUBJECTS = ['Bird', 'hand', 'hut']
GENERATIONS = [500, 1000, 2000]
HEIGHT = 600


def fit(image):
    # The published frames are greyscale with alpha: flatten on white.
    image = image.convert('RGBA')
    page = Image.new('RGBA', image.size, 'white')
    page.alpha_composite(image)
    image = page.convert('RGB')
    return image.resize((int(image.width * HEIGHT / image.height), HEIGHT), Image.LANCZOS)


def sheet(files, out):
    images = [fit(Image.open(f)) for f in files]
    page = Image.new('RGB', (sum(i.width for i in images) + 40, HEIGHT + 40), 'white')
    draw = ImageDraw.Draw(page)
    x = 0
    for label, image in zip(['photo', 'A', 'B'], images):
        page.paste(image, (x, 40))
        draw.text((x + image.width // 2 - 10, 10), label, fill='black', font_size=24)
        draw.rectangle([x, 40, x + image.width - 1, 40 + HEIGHT - 1], outline=(180, 180, 180))
        x += image.width + 20
    page.save(out)


def main():
    drawings, frames, out = sys.argv[1], sys.argv[2], sys.argv[3]
    seed, judges, variants = int(sys.argv[4]), int(sys.argv[5]), sys.argv[6:]
    for judge in range(1, judges + 1):
        rng = random.Random(seed + judge)
        pairs = [(s, g, v) for s in SUBJECTS for g in GENERATIONS for v in variants]
        rng.shuffle(pairs)
        os.makedirs(f'{out}/judge{judge}', exist_ok=True)
        key = []
        for i, (subject, generation, variant) in enumerate(pairs, 1):
            published_first = rng.random() < 0.5
            published = f'{frames}/{subject}/GA-{generation}.png'
            ours = f'{drawings}/{subject}-{variant}-{generation}.png'
            a, b = (published, ours) if published_first else (ours, published)
            sheet([f'{frames}/{subject}/input.png', a, b], f'{out}/judge{judge}/sheet-{i:02d}.png')
            key.append({'sheet': i, 'subject': subject, 'generation': generation,
                        'variant': variant, 'published_is': 'A' if published_first else 'B'})
        with open(f'{out}/key{judge}.json', 'w') as f:
            json.dump(key, f, indent=1)


if __name__ == '__main__':
    main()
