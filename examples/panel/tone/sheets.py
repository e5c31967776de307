"""Blind A/B sheets of the tone style against its opponents (QUALITY.md,
rounds 24 and 25): photo | A | B, one folder per judge, each judge with
their own random order of sheets and their own random side for the tone
drawing, the key kept apart.

    python3 sheets.py DRAWINGS OUT ROUND_SEED JUDGES OPPONENT [OPPONENT ...]

DRAWINGS holds NAME-photo.png, NAME-tone.png and NAME-OPPONENT.png for
every photo of tests/data (the CLI's PNGs at --png-size 1024; the hatched
drawings from hatched_opponent.py); PHOTOS=a,b,c in the environment names
other photos instead (round 27: those of examples/panel/photos), HEIGHT=N
another height of the sheet in pixels (520), OURS=NAME another drawing
than NAME-tone.png as ours (the colour panel: OURS=colour). Writes OUT/judgeJ/sheet-NN.png and
OUT/keyJ.json. Needs Pillow.
"""
import json
import os
import random
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from ab_sheet import sheet  # noqa: E402

PHOTOS = ['astronaut', 'building', 'camera', 'chelsea', 'coffee', 'dog',
          'drums', 'flower', 'horse', 'kingfisher', 'panda']
HEIGHT = int(os.environ.get('HEIGHT', '520'))
OURS = os.environ.get('OURS', 'tone')


def main():
    drawings, out, seed, judges = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    opponents = sys.argv[5:]
    photos = os.environ['PHOTOS'].split(',') if 'PHOTOS' in os.environ else PHOTOS
    for judge in range(1, judges + 1):
        rng = random.Random(seed + judge)
        pairs = [(p, o) for p in photos for o in opponents]
        rng.shuffle(pairs)
        os.makedirs(f'{out}/judge{judge}', exist_ok=True)
        key = []
        for i, (photo, opponent) in enumerate(pairs, 1):
            tone_first = rng.random() < 0.5
            tone, other = f'{drawings}/{photo}-{OURS}.png', f'{drawings}/{photo}-{opponent}.png'
            a, b = (tone, other) if tone_first else (other, tone)
            sheet([f'{drawings}/{photo}-photo.png', a, b],
                  f'{out}/judge{judge}/sheet-{i:02d}.png', HEIGHT)
            key.append({'sheet': i, 'photo': photo, 'opponent': opponent,
                        'tone_is': 'A' if tone_first else 'B'})
        with open(f'{out}/key{judge}.json', 'w') as f:
            json.dump(key, f, indent=1)


if __name__ == '__main__':
    main()
