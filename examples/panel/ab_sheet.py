"""One blind A/B sheet, photo | A | B side by side at one height, for the
panels' sheet scripts (tone/sheets.py, paper/sheets.py). Needs Pillow."""
from PIL import Image, ImageDraw


def fit(image, height):
    """`image` flattened on white (a frame with alpha reads as on paper)
    and scaled to `height` px."""
    image = image.convert('RGBA')
    page = Image.new('RGBA', image.size, 'white')
    page.alpha_composite(image)
    image = page.convert('RGB')
    return image.resize((int(image.width * height / image.height), height), Image.LANCZOS)


def sheet(files, out, height):
    """The images `files` (photo, A, B) labelled and framed, saved as `out`."""
    images = [fit(Image.open(f), height) for f in files]
    page = Image.new('RGB', (sum(i.width for i in images) + 40, height + 40), 'white')
    draw = ImageDraw.Draw(page)
    x = 0
    for label, image in zip(['photo', 'A', 'B'], images):
        page.paste(image, (x, 40))
        draw.text((x + image.width // 2 - 10, 10), label, fill='black', font_size=24)
        draw.rectangle([x, 40, x + image.width - 1, 40 + height - 1], outline=(180, 180, 180))
        x += image.width + 20
    page.save(out)
