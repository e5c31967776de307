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

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from ab_sheet import sheet  # noqa: E402

SUBJECTS = ['Bird', 'hand', 'hut']
GENERATIONS = [500, 1000, 2000]
HEIGHT = 600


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
            sheet([f'{frames}/{subject}/input.png', a, b],
                  f'{out}/judge{judge}/sheet-{i:02d}.png', HEIGHT)
            key.append({'sheet': i, 'subject': subject, 'generation': generation,
                        'variant': variant, 'published_is': 'A' if published_first else 'B'})
        with open(f'{out}/key{judge}.json', 'w') as f:
            json.dump(key, f, indent=1)


if __name__ == '__main__':
    main()
